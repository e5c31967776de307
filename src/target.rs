//! The target: where the drawing wants ink, from the Laplacian of Gaussian
//! (LoG) of the input image.
//!
//! Pipeline: grayscale (alpha composited over white) → resize so the long side
//! is `resolution` px → Gaussian blur (σ = `sigma` px) → 5-point Laplacian →
//! magnitude `M` → demand `T = clamp((M − lo) / (hi − lo), 0, 1)`, where `hi`
//! is a high percentile of the non-zero magnitudes (so the result does not
//! depend on image contrast) and `lo` a fraction of it (so faint texture wants
//! no ink and the ink goes to the subject's edges).

use image::{DynamicImage, GrayImage, ImageBuffer, Luma, imageops};

/// How the target is computed. In a preset every field may be left out
/// (it keeps its default); the ranges are checked by
/// [`crate::check_target_params`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TargetParams {
    /// Long side of the working raster in pixels.
    pub resolution: u32,
    /// Standard deviation of the Gaussian blur, in working pixels.
    pub sigma: f64,
    /// Percentile of the non-zero LoG magnitudes that maps to full ink.
    pub high_percentile: f64,
    /// Magnitudes below this fraction of the high percentile want no ink.
    pub low_fraction: f64,
}

impl Default for TargetParams {
    fn default() -> Self {
        Self {
            resolution: 256,
            sigma: 1.0,
            high_percentile: 0.98,
            low_fraction: 0.2,
        }
    }
}

/// Ink demand on the working raster.
#[derive(Clone, Debug)]
pub struct Target {
    width: usize,
    height: usize,
    /// Ink demand per pixel, 0..=255.
    demand: Vec<u8>,
    /// LoG magnitude per pixel (the metrics' edge strength).
    magnitude: Vec<f32>,
}

impl Target {
    /// Computes the target of `image`.
    pub fn from_image(image: &DynamicImage, params: &TargetParams) -> Self {
        // Shrink large photos in their own pixel type first, so a
        // 100-megapixel input never becomes a 1.6 GB float buffer.
        let limit = params.resolution.saturating_mul(2);
        let shrunk;
        let image = if image.width().max(image.height()) > limit {
            shrunk = image.resize(limit, limit, imageops::FilterType::Triangle);
            &shrunk
        } else {
            image
        };
        let gray = grayscale_over_white(image);
        let (w, h) = working_size(gray.width(), gray.height(), params.resolution);
        let resized = imageops::resize(&gray, w, h, imageops::FilterType::Triangle);
        let blurred = if params.sigma > 0.0 {
            imageops::blur(&resized, params.sigma as f32)
        } else {
            resized
        };
        let magnitude = laplacian_magnitude(&blurred);
        let demand = normalise(&magnitude, params.high_percentile, params.low_fraction);
        Self {
            width: w as usize,
            height: h as usize,
            demand,
            magnitude,
        }
    }

    /// A target with the given demand; its magnitude is the demand itself.
    /// For tests and synthetic targets.
    pub fn from_demand(width: usize, height: usize, demand: Vec<u8>) -> Self {
        assert_eq!(demand.len(), width * height, "demand must cover the raster");
        let magnitude = demand.iter().map(|&d| d as f32 / 255.0).collect();
        Self {
            width,
            height,
            demand,
            magnitude,
        }
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    /// Ink demand per pixel, 0..=255, row-major.
    pub fn demand(&self) -> &[u8] {
        &self.demand
    }

    /// Demand in \[0, 1\] per pixel.
    pub fn demand_unit(&self) -> Vec<f32> {
        self.demand.iter().map(|&d| d as f32 / 255.0).collect()
    }

    /// LoG magnitude per pixel, row-major.
    pub fn magnitude(&self) -> &[f32] {
        &self.magnitude
    }

    /// True when no pixel wants ink (a flat image): there is nothing to draw.
    pub fn is_blank(&self) -> bool {
        self.demand.iter().all(|&d| d == 0)
    }

    /// The demand as an 8-bit image, black = full ink, for inspection.
    pub fn to_image(&self) -> GrayImage {
        GrayImage::from_fn(self.width as u32, self.height as u32, |x, y| {
            Luma([255 - self.demand[y as usize * self.width + x as usize]])
        })
    }
}

/// The working raster size: the long side becomes `resolution`, aspect kept,
/// no side below one pixel.
pub fn working_size(width: u32, height: u32, resolution: u32) -> (u32, u32) {
    let long = width.max(height).max(1) as f64;
    let scale = resolution as f64 / long;
    let w = ((width as f64 * scale).round() as u32).max(1);
    let h = ((height as f64 * scale).round() as u32).max(1);
    (w, h)
}

/// Luminance in \[0, 1\] with transparency composited over white paper.
fn grayscale_over_white(image: &DynamicImage) -> ImageBuffer<Luma<f32>, Vec<f32>> {
    let rgba = image.to_rgba32f();
    ImageBuffer::from_fn(rgba.width(), rgba.height(), |x, y| {
        let [r, g, b, a] = rgba.get_pixel(x, y).0;
        let luma = 0.2126 * r + 0.7152 * g + 0.0722 * b;
        Luma([a * luma + (1.0 - a)])
    })
}

/// |∇²I| with the 5-point stencil, edges replicated.
fn laplacian_magnitude(img: &ImageBuffer<Luma<f32>, Vec<f32>>) -> Vec<f32> {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let at = |x: i64, y: i64| {
        img.get_pixel(x.clamp(0, w - 1) as u32, y.clamp(0, h - 1) as u32)
            .0[0]
    };
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let lap = at(x - 1, y) + at(x + 1, y) + at(x, y - 1) + at(x, y + 1) - 4.0 * at(x, y);
            out.push(lap.abs());
        }
    }
    out
}

/// Maps magnitudes to demand 0..=255: the `high` percentile of the non-zero
/// magnitudes to 255, `low_fraction` of it and below to 0.
fn normalise(magnitude: &[f32], high: f64, low_fraction: f64) -> Vec<u8> {
    let mut nonzero: Vec<f32> = magnitude.iter().copied().filter(|&m| m > 1e-6).collect();
    if nonzero.is_empty() {
        return vec![0; magnitude.len()];
    }
    nonzero.sort_by(f32::total_cmp);
    let pick = |q: f64| nonzero[((nonzero.len() - 1) as f64 * q).round() as usize];
    let hi = pick(high);
    let lo = hi * low_fraction as f32;
    let span = (hi - lo).max(1e-6);
    magnitude
        .iter()
        .map(|&m| (((m - lo) / span).clamp(0.0, 1.0) * 255.0).round() as u8)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn working_size_keeps_aspect() {
        assert_eq!(working_size(512, 512, 256), (256, 256));
        assert_eq!(working_size(451, 300, 256), (256, 170));
        assert_eq!(working_size(1, 1000, 256), (1, 256));
    }

    #[test]
    fn a_black_square_on_white_wants_ink_on_its_outline_only() {
        let img = GrayImage::from_fn(64, 64, |x, y| {
            let inside = (16..48).contains(&x) && (16..48).contains(&y);
            Luma([if inside { 0 } else { 255 }])
        });
        let params = TargetParams {
            resolution: 64,
            ..TargetParams::default()
        };
        let t = Target::from_image(&DynamicImage::ImageLuma8(img), &params);
        let at = |x: usize, y: usize| t.demand()[y * t.width() + x];
        assert!(at(16, 32) > 128 || at(15, 32) > 128, "edge wants ink");
        assert_eq!(at(32, 32), 0, "flat interior wants none");
        assert_eq!(at(2, 2), 0, "flat background wants none");
    }

    #[test]
    fn flat_and_transparent_images_are_blank() {
        let flat = DynamicImage::ImageLuma8(GrayImage::from_pixel(40, 30, Luma([90])));
        assert!(Target::from_image(&flat, &TargetParams::default()).is_blank());
        let clear = DynamicImage::ImageRgba8(image::RgbaImage::from_pixel(
            40,
            30,
            image::Rgba([0, 0, 0, 0]),
        ));
        assert!(Target::from_image(&clear, &TargetParams::default()).is_blank());
    }
}
