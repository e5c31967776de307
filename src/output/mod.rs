//! Writers: each turns the [`Document`](crate::document::Document) into one
//! file format.

pub mod file;
pub mod png;
pub mod svg;
