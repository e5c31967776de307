#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // Skips inputs that only reproduce open finding 1, to fuzz past it.
    scribgen_fuzz::image_with(data, true);
});
