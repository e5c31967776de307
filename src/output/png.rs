//! PNG output: the SVG rendered by resvg, pens in their colours on white.

use crate::Error;
use crate::document::Document;
use image::{ImageEncoder, codecs::png::PngEncoder};
use kurbo::Affine;
use resvg::tiny_skia;

/// The document rendered with its long side `long_side` pixels, as PNG bytes.
pub fn to_png(doc: &Document, long_side: u32) -> Result<Vec<u8>, Error> {
    let image = render_rgba(doc, long_side)?;
    encode_rgba(image.as_raw(), image.width(), image.height())
}

/// The document rendered by resvg on white, long side `long_side` pixels.
pub fn render_rgba(doc: &Document, long_side: u32) -> Result<image::RgbaImage, Error> {
    svg_text_rgba(
        &super::svg::to_svg(doc),
        doc.width_mm,
        doc.height_mm,
        long_side,
    )
}

/// SVG text of a `width_mm × height_mm` page rendered on white, long side
/// `long_side` pixels.
pub fn svg_text_rgba(
    svg: &str,
    width_mm: f64,
    height_mm: f64,
    long_side: u32,
) -> Result<image::RgbaImage, Error> {
    let tree = crate::evaluate::raster::parse_svg(svg)?;
    let scale = long_side as f64 / width_mm.max(height_mm);
    let width = ((width_mm * scale).round() as u32).max(1);
    let height = ((height_mm * scale).round() as u32).max(1);
    let pixmap = crate::evaluate::raster::render(
        &tree,
        width,
        height,
        Affine::scale(scale),
        Some(tiny_skia::Color::WHITE),
    )?;
    Ok(image::RgbaImage::from_raw(width, height, pixmap.take()).expect("pixmap matches its size"))
}

/// PNG bytes of opaque RGBA pixels (premultiplied equals straight when every
/// alpha is 255, as over a white page).
pub fn encode_rgba(data: &[u8], width: u32, height: u32) -> Result<Vec<u8>, Error> {
    let mut bytes = Vec::new();
    PngEncoder::new(&mut bytes)
        .write_image(data, width, height, image::ExtendedColorType::Rgba8)
        .map_err(|e| Error::runtime(format!("cannot encode PNG: {e}")))?;
    Ok(bytes)
}

/// PNG bytes of an 8-bit grayscale image.
pub fn encode_gray(image: &image::GrayImage) -> Result<Vec<u8>, Error> {
    let mut bytes = Vec::new();
    PngEncoder::new(&mut bytes)
        .write_image(
            image.as_raw(),
            image.width(),
            image.height(),
            image::ExtendedColorType::L8,
        )
        .map_err(|e| Error::runtime(format!("cannot encode PNG: {e}")))?;
    Ok(bytes)
}
