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

/// Ink coverage per pixel in [0,1] (the alpha of a rendering over a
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
pub fn svg_darkness(text: &str, width: u32, height: u32, frame: Affine) -> Result<Vec<f32>, Error> {
    let tree = parse_svg(text)?;
    let pixmap = render(&tree, width, height, frame.inverse(), None)?;
    Ok(coverage(&pixmap))
}
