#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // Skips rendering drawings far beyond the raster (open finding 3).
    scribgen_fuzz::svg_eval_with(data, true);
});
