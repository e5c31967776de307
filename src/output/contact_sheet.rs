//! The contact sheet of a comparison: the input, its target and one panel
//! per backbone, side by side, each labelled in full: a label takes a line
//! per fact, and a column is widened (the panel centred in it) when a line
//! is wider than the panel.

use crate::Error;
use crate::evaluate::compare::Entry;
use image::{Rgba, RgbaImage, imageops};
use kurbo::Affine;
use resvg::tiny_skia;

/// Glyph scale of the 8 × 8 bitmap font.
const GLYPH_SCALE: u32 = 2;
/// Height of one label line, pixels.
const LINE_HEIGHT: u32 = 8 * GLYPH_SCALE + 2;
/// Lines of the label strip under each panel.
const LABEL_LINES: u32 = 2;

/// The label lines of a backbone's panel: at most 15 characters each, so
/// they fit a 256 px panel.
fn entry_label(algo: &str, coverage: f64, precision: f64) -> Vec<String> {
    vec![
        format!("{algo} cov {coverage:.2}"),
        format!("prec {precision:.2}"),
    ]
}

/// The width of a column: the panel's, or the widest label line's.
fn column_width(panel_w: u32, labels: &[Vec<String>]) -> u32 {
    labels
        .iter()
        .flatten()
        .map(|line| line.chars().count() as u32 * 8 * GLYPH_SCALE)
        .fold(panel_w, u32::max)
}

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
    let mut panels: Vec<(Vec<String>, RgbaImage)> = vec![
        (
            vec!["input".into()],
            imageops::resize(
                &input.to_rgba8(),
                panel_w,
                panel_height,
                imageops::FilterType::Triangle,
            ),
        ),
        (
            vec!["LoG target".into()],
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
        let tree = crate::evaluate::raster::parse_svg(&super::svg::to_svg(doc))?;
        let scale = panel_w as f64 / doc.width_mm;
        let pixmap = crate::evaluate::raster::render(
            &tree,
            panel_w,
            panel_height,
            Affine::scale(scale),
            Some(tiny_skia::Color::WHITE),
        )?;
        let img = RgbaImage::from_raw(panel_w, panel_height, pixmap.data().to_vec())
            .expect("pixmap size");
        let quality = e.drawing.written_quality();
        let label = entry_label(e.algo.name(), quality.coverage, quality.precision);
        panels.push((label, img));
    }
    let labels: Vec<Vec<String>> = panels.iter().map(|p| p.0.clone()).collect();
    let column_w = column_width(panel_w, &labels);
    let gap = 8;
    let sheet_w = panels.len() as u32 * (column_w + gap) + gap;
    let sheet_h = panel_height + LABEL_LINES * LINE_HEIGHT + 4 + 2 * gap;
    let mut sheet = RgbaImage::from_pixel(sheet_w, sheet_h, Rgba([255, 255, 255, 255]));
    for (i, (label, img)) in panels.iter().enumerate() {
        let x = gap + i as u32 * (column_w + gap);
        imageops::overlay(
            &mut sheet,
            img,
            (x + (column_w - panel_w) / 2) as i64,
            gap as i64,
        );
        for (k, line) in label.iter().enumerate() {
            let y = gap + panel_height + 4 + k as u32 * LINE_HEIGHT;
            draw_text(&mut sheet, line, x, y, column_w);
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Every label line fits its column, for the longest backbone name and
    /// the widest numbers, on a square and on a very narrow (1:4) panel.
    #[test]
    fn labels_are_never_cut() {
        for panel_w in [256, 64] {
            let labels: Vec<Vec<String>> = ["random", "hho", "pso"]
                .iter()
                .map(|algo| entry_label(algo, 0.903, 0.999))
                .chain([vec!["LoG target".to_string()]])
                .collect();
            let column = column_width(panel_w, &labels);
            assert!(column >= panel_w);
            if panel_w == 256 {
                assert_eq!(column, 256, "a square panel needs no widening");
            }
            for line in labels.iter().flatten() {
                assert!(
                    line.chars().count() as u32 * 8 * GLYPH_SCALE <= column,
                    "'{line}' is cut in a {column} px column"
                );
            }
            assert!(labels.iter().all(|l| l.len() as u32 <= LABEL_LINES));
        }
        // What the old one-line label needed: wider than a 256 px panel.
        assert!("random cov 0.90 prec 1.00".len() as u32 * 8 * GLYPH_SCALE > 256);
    }

    /// draw_text writes every glyph of a line that fits.
    #[test]
    fn a_line_that_fits_is_drawn_whole() {
        let line = "F1 0.903";
        let width = line.len() as u32 * 8 * GLYPH_SCALE;
        let mut img = RgbaImage::from_pixel(width, LINE_HEIGHT, Rgba([255, 255, 255, 255]));
        draw_text(&mut img, line, 0, 0, width);
        // The last glyph ('3') has ink in its cell.
        let cell = (line.len() as u32 - 1) * 8 * GLYPH_SCALE;
        let inked = (cell..width)
            .flat_map(|x| (0..LINE_HEIGHT).map(move |y| (x, y)))
            .any(|(x, y)| img.get_pixel(x, y).0[0] == 0);
        assert!(inked);
    }
}
