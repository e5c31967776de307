//! Readers, mirroring `output/`: the input image (decoded under limits),
//! and scribgen's own SVG and HP-GL files read back (for `eval`), each
//! treated as untrusted input.

pub mod hpgl;
pub mod image;
pub mod svg;
