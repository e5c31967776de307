//! Previews: a rendering of exactly what was written, each pen layer in its
//! colour, with the page outline and the margins (or the plotter's
//! plottable area) drawn over it, so a user sees where the drawing sits on
//! the paper before the pen touches it.

use crate::Error;
use crate::document::Document;
use kurbo::Rect;

/// PNG bytes of `doc` (long side `long_side` px) with the page outline and
/// `frame_mm` (margins or plottable area) outlined.
pub fn preview_png(
    doc: &Document,
    frame_mm: Option<Rect>,
    long_side: u32,
) -> Result<Vec<u8>, Error> {
    let mut svg = super::svg::to_svg(doc);
    let end = svg.rfind("</svg>").expect("the writer closes the root");
    let mut overlay = format!(
        r##"<rect x="0" y="0" width="{w}" height="{h}" fill="none" stroke="#888" stroke-width="{t}"/>"##,
        w = super::svg::number(doc.width_mm),
        h = super::svg::number(doc.height_mm),
        t = super::svg::number(doc.width_mm.max(doc.height_mm) / 300.0),
    );
    if let Some(r) = frame_mm {
        overlay.push_str(&format!(
            r##"<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="#3080ff" stroke-width="{t}" stroke-dasharray="{d} {d}"/>"##,
            super::svg::number(r.x0),
            super::svg::number(r.y0),
            super::svg::number(r.width()),
            super::svg::number(r.height()),
            t = super::svg::number(doc.width_mm.max(doc.height_mm) / 400.0),
            d = super::svg::number(doc.width_mm.max(doc.height_mm) / 100.0),
        ));
    }
    svg.insert_str(end, &overlay);
    let image = super::png::svg_text_rgba(&svg, doc.width_mm, doc.height_mm, long_side)?;
    super::png::encode_rgba(image.as_raw(), image.width(), image.height())
}
