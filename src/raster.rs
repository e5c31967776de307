//! Rendering documents and files back to rasters with resvg: for the PNG
//! writer, and for measuring what was actually written against the target.

use crate::Error;
use kurbo::Affine;
use resvg::tiny_skia;

/// Parses SVG text with usvg.
pub fn parse_svg(text: &str) -> Result<usvg::Tree, Error> {
    usvg::Tree::from_str(text, &usvg::Options::default())
        .map_err(|e| Error::runtime(format!("cannot parse SVG: {e}")))
}

/// Geometry may reach this many raster sizes beyond the raster before a
/// rendering is refused.
const MAX_RENDER_REACH: f64 = 1000.0;

/// usvg lays out a page sized in mm at 96 CSS pixels per inch; this maps its
/// pixels back to millimetres.
const MM_PER_CSS_PX: f64 = 25.4 / 96.0;

/// Renders `tree` (a page sized in mm, as scribgen writes them) into a
/// `width × height` pixmap through `mm_to_pixels`, over `background`
/// (None = transparent).
pub fn render(
    tree: &usvg::Tree,
    width: u32,
    height: u32,
    mm_to_pixels: Affine,
    background: Option<tiny_skia::Color>,
) -> Result<tiny_skia::Pixmap, Error> {
    let transform = mm_to_pixels * Affine::scale(MM_PER_CSS_PX);
    // tiny-skia 0.12 panics on paths reaching ~1e9 device pixels
    // (linebender/tiny-skia#167): refuse such geometry first.
    if let Some(bounds) = tree.root().abs_stroke_bounding_box() {
        let r = transform.transform_rect_bbox(kurbo::Rect::new(
            bounds.left() as f64,
            bounds.top() as f64,
            bounds.right() as f64,
            bounds.bottom() as f64,
        ));
        let reach = MAX_RENDER_REACH * f64::from(width.max(height)).max(1.0);
        if ![r.x0, r.y0, r.x1, r.y1].iter().all(|v| v.abs() <= reach) {
            return Err(Error::runtime(
                "the drawing has coordinates far outside its page: it cannot be rendered (is the file corrupt?)",
            ));
        }
    }
    let mut pixmap = tiny_skia::Pixmap::new(width.max(1), height.max(1))
        .ok_or_else(|| Error::runtime(format!("cannot allocate a {width}×{height} raster")))?;
    if let Some(color) = background {
        pixmap.fill(color);
    }
    let [a, b, c, d, e, f] = transform.as_coeffs();
    let ts =
        tiny_skia::Transform::from_row(a as f32, b as f32, c as f32, d as f32, e as f32, f as f32);
    resvg::render(tree, ts, &mut pixmap.as_mut());
    Ok(pixmap)
}

/// Ink coverage per pixel in \[0, 1\] (the alpha of a rendering over a
/// transparent page), so every pen colour counts as ink.
pub fn coverage(pixmap: &tiny_skia::Pixmap) -> Vec<f32> {
    pixmap
        .pixels()
        .iter()
        .map(|p| p.alpha() as f32 / 255.0)
        .collect()
}

/// Renders SVG text back onto a `width × height` working raster, where
/// `frame` maps working pixels to the SVG's user units (mm): the darkness the
/// metrics compare with the target.
///
/// tiny-skia draws strokes thinner than one device pixel as hairlines whose
/// alpha only approximates their area (a 1 px line comes out ~20 % light),
/// and working-raster pens are often that thin. So the page is rendered at
/// `SUPERSAMPLE`× and box-averaged down: each working pixel gets the area
/// fraction the ink covers, the quantity the ink model defines.
pub fn svg_darkness(text: &str, width: u32, height: u32, frame: Affine) -> Result<Vec<f32>, Error> {
    let tree = parse_svg(text)?;
    let k = SUPERSAMPLE;
    let fine = render(
        &tree,
        width * k,
        height * k,
        Affine::scale(k as f64) * frame.inverse(),
        None,
    )?;
    Ok(box_average(
        &coverage(&fine),
        (width * k) as usize,
        k as usize,
    ))
}

/// Supersampling factor of [`svg_darkness`].
pub const SUPERSAMPLE: u32 = 4;

/// Means of `k × k` blocks of a `fine_width`-wide raster.
pub fn box_average(fine: &[f32], fine_width: usize, k: usize) -> Vec<f32> {
    let (w, h) = (fine_width / k, fine.len() / fine_width / k);
    let mut out = vec![0.0f32; w * h];
    for (fy, row) in fine.chunks_exact(fine_width).enumerate() {
        let out_row = &mut out[(fy / k) * w..(fy / k + 1) * w];
        for (fx, &v) in row.iter().enumerate().take(w * k) {
            out_row[fx / k] += v;
        }
    }
    let norm = 1.0 / (k * k) as f32;
    out.iter_mut().for_each(|v| *v *= norm);
    out
}
