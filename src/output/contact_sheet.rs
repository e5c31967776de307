//! The contact sheet of a comparison: the input, its target and one panel
//! per backbone, side by side, each labelled.

use crate::Error;
use crate::compare::Entry;
use image::{Rgba, RgbaImage, imageops};
use kurbo::Affine;
use resvg::tiny_skia;

/// Height of the label strip under each panel, pixels.
const LABEL_HEIGHT: u32 = 24;
/// Glyph scale of the 8 × 8 bitmap font.
const GLYPH_SCALE: u32 = 2;

/// A sheet of panels `panel_height` pixels tall: input, target, then each
/// entry's drawing as written (rendered from its document by resvg).
pub fn contact_sheet(
    input: &image::DynamicImage,
    entries: &[Entry],
    panel_height: u32,
) -> Result<RgbaImage, Error> {
    let first = entries
        .first()
        .ok_or_else(|| Error::usage("nothing to compare: give at least one backbone in --algos"))?;
    let target = &first.drawing.target;
    let aspect = target.width() as f64 / target.height() as f64;
    let panel_w = ((panel_height as f64 * aspect).round() as u32).max(1);
    let mut panels: Vec<(String, RgbaImage)> = vec![
        (
            "input".into(),
            imageops::resize(
                &input.to_rgba8(),
                panel_w,
                panel_height,
                imageops::FilterType::Triangle,
            ),
        ),
        (
            "LoG target".into(),
            imageops::resize(
                &image::DynamicImage::ImageLuma8(target.to_image()).to_rgba8(),
                panel_w,
                panel_height,
                imageops::FilterType::Triangle,
            ),
        ),
    ];
    for e in entries {
        let doc = &e.drawing.document;
        let tree = crate::raster::parse_svg(&super::svg::to_svg(doc))?;
        let scale = panel_w as f64 / doc.width_mm;
        let pixmap = crate::raster::render(
            &tree,
            panel_w,
            panel_height,
            Affine::scale(scale),
            Some(tiny_skia::Color::WHITE),
        )?;
        let img = RgbaImage::from_raw(panel_w, panel_height, pixmap.data().to_vec())
            .expect("pixmap size");
        let label = format!(
            "{} cov {:.2} prec {:.2}",
            e.algo, e.drawing.quality.coverage, e.drawing.quality.precision
        );
        panels.push((label, img));
    }
    let gap = 8;
    let sheet_w = panels.len() as u32 * (panel_w + gap) + gap;
    let sheet_h = panel_height + LABEL_HEIGHT + 2 * gap;
    let mut sheet = RgbaImage::from_pixel(sheet_w, sheet_h, Rgba([255, 255, 255, 255]));
    for (i, (label, img)) in panels.iter().enumerate() {
        let x = gap + i as u32 * (panel_w + gap);
        imageops::overlay(&mut sheet, img, x as i64, gap as i64);
        draw_text(&mut sheet, label, x, gap + panel_height + 4, panel_w);
    }
    Ok(sheet)
}

/// Draws `text` in the 8 × 8 bitmap font at (x, y), clipped to `max_width`.
fn draw_text(img: &mut RgbaImage, text: &str, x: u32, y: u32, max_width: u32) {
    let advance = 8 * GLYPH_SCALE;
    for (i, c) in text.chars().enumerate() {
        let gx = x + i as u32 * advance;
        if gx + advance > x + max_width {
            break;
        }
        let glyph = font8x8::legacy::BASIC_LEGACY
            .get(c as usize)
            .copied()
            .unwrap_or([0; 8]);
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) == 0 {
                    continue;
                }
                for dy in 0..GLYPH_SCALE {
                    for dx in 0..GLYPH_SCALE {
                        let (px, py) = (
                            gx + col * GLYPH_SCALE + dx,
                            y + row as u32 * GLYPH_SCALE + dy,
                        );
                        if px < img.width() && py < img.height() {
                            img.put_pixel(px, py, Rgba([0, 0, 0, 255]));
                        }
                    }
                }
            }
        }
    }
}
