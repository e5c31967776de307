//! Writers: each turns the [`Document`](crate::document::Document) into one
//! file format.

pub mod animation;
pub mod chart;
pub mod contact_sheet;
pub mod file;
pub mod gcode;
pub mod hpgl;
pub mod plot;
pub mod png;
pub mod preview;
pub mod record;
pub mod stats;
pub mod svg;
