#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // Skips rendering pages beyond any paper (open findings 2 and 3).
    scribgen_fuzz::hpgl_with(data, true);
});
