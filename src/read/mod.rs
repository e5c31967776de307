//! Readers, mirroring `output/`: the input image (decoded under limits),
//! and scribgen's own SVG, HP-GL and G-code files read back (for `eval`), each
//! treated as untrusted input.

pub mod gcode;
pub mod hpgl;
pub mod image;
pub mod svg;
