//! Previews: a rendering of exactly what was written, each pen layer in its
//! colour, with the page outline and the margins (or the plotter's
//! plottable area) drawn over it, so a user sees where the drawing sits on
//! the paper before the pen touches it.

use super::svg::number;
use crate::Error;
use crate::document::Document;
use kurbo::Rect;
use svg::node::element::Rectangle;

/// PNG bytes of `doc` (long side `long_side` px) with the page outline and
/// `frame_mm` (margins or plottable area) outlined.
pub fn preview_png(
    doc: &Document,
    frame_mm: Option<Rect>,
    long_side: u32,
) -> Result<Vec<u8>, Error> {
    let size = doc.width_mm.max(doc.height_mm);
    let outline = |r: Rect, stroke: &str, width: f64| {
        Rectangle::new()
            .set("x", number(r.x0))
            .set("y", number(r.y0))
            .set("width", number(r.width()))
            .set("height", number(r.height()))
            .set("fill", "none")
            .set("stroke", stroke)
            .set("stroke-width", number(width))
    };
    let mut svg = super::svg::svg_document(doc).add(outline(
        Rect::new(0.0, 0.0, doc.width_mm, doc.height_mm),
        "#888",
        size / 300.0,
    ));
    if let Some(r) = frame_mm {
        let dash = number(size / 100.0);
        svg = svg.add(
            outline(r, "#3080ff", size / 400.0).set("stroke-dasharray", format!("{dash} {dash}")),
        );
    }
    let image =
        super::png::svg_text_rgba(&svg.to_string(), doc.width_mm, doc.height_mm, long_side)?;
    super::png::encode_rgba(image.as_raw(), image.width(), image.height())
}
