//! Quality metrics of a drawing against its target, with the project's fixed
//! definitions (DESIGN.md, "Quality metrics"). All work on the working raster:
//! the drawing's darkness `D` in \[0, 1\] against the target's demand `T` and LoG
//! magnitude `M`.
//!
//! SSIM against an edge map rewards an empty page, so the headline figure is
//! edge F1: how much of the edge strength is reached by ink (recall) and how
//! much of the ink lies near edges (precision), each within a radius `r`.

use crate::target::Target;
use serde::Serialize;

/// Everything `eval` and the summaries report about one drawing.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Quality {
    pub mse: f64,
    pub psnr: f64,
    pub ssim: f64,
    /// Mean darkness.
    pub ink: f64,
    /// Edge scores at r = 1 px.
    pub edge_r1: EdgeScore,
    /// Edge scores at r = 2 px.
    pub edge_r2: EdgeScore,
}

/// Edge precision, recall and F1 at one radius.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EdgeScore {
    pub precision: f64,
    pub recall: f64,
    pub f1: f64,
}

/// Measures `darkness` (row-major, the target's size) against `target`.
pub fn quality(target: &Target, darkness: &[f32]) -> Quality {
    let demand = target.demand_unit();
    let mse = mse(&demand, darkness);
    Quality {
        mse,
        psnr: psnr_from_mse(mse),
        ssim: ssim(target.width(), target.height(), &demand, darkness),
        ink: darkness.iter().map(|&d| d as f64).sum::<f64>() / darkness.len().max(1) as f64,
        edge_r1: edge_score(target, darkness, 1.0),
        edge_r2: edge_score(target, darkness, 2.0),
    }
}

/// Mean squared difference.
pub fn mse(a: &[f32], b: &[f32]) -> f64 {
    assert_eq!(a.len(), b.len());
    let sum: f64 = a
        .iter()
        .zip(b)
        .map(|(&x, &y)| (x as f64 - y as f64).powi(2))
        .sum();
    sum / a.len().max(1) as f64
}

/// PSNR in dB for data range 1; infinite for a perfect match.
pub fn psnr_from_mse(mse: f64) -> f64 {
    if mse <= 0.0 {
        f64::INFINITY
    } else {
        10.0 * (1.0 / mse).log10()
    }
}

/// Edge precision / recall / F1 within Euclidean distance `radius` pixels.
///
/// Edge pixels are those with `M` ≥ the 95th percentile of `M` and `M` > 0,
/// weighted by `M`. Recall = Σ w over edge pixels within `radius` of any inked
/// pixel ÷ Σ w; precision = Σ D over pixels within `radius` of an edge pixel
/// ÷ Σ D.
pub fn edge_score(target: &Target, darkness: &[f32], radius: f64) -> EdgeScore {
    let (w, h) = (target.width(), target.height());
    let m = target.magnitude();
    assert_eq!(darkness.len(), w * h);
    let mut sorted: Vec<f32> = m.to_vec();
    sorted.sort_by(f32::total_cmp);
    let threshold = sorted[((sorted.len() - 1) as f64 * 0.95).round() as usize];
    let is_edge: Vec<bool> = m.iter().map(|&v| v > 0.0 && v >= threshold).collect();
    let inked: Vec<bool> = darkness.iter().map(|&d| d > 0.0).collect();
    let near_ink = dilate(&inked, w, h, radius);
    let near_edge = dilate(&is_edge, w, h, radius);

    let (mut reached, mut weight) = (0.0f64, 0.0f64);
    for i in 0..w * h {
        if is_edge[i] {
            weight += m[i] as f64;
            if near_ink[i] {
                reached += m[i] as f64;
            }
        }
    }
    let (mut good_ink, mut all_ink) = (0.0f64, 0.0f64);
    for i in 0..w * h {
        all_ink += darkness[i] as f64;
        if near_edge[i] {
            good_ink += darkness[i] as f64;
        }
    }
    let recall = if weight > 0.0 { reached / weight } else { 0.0 };
    let precision = if all_ink > 0.0 {
        good_ink / all_ink
    } else {
        0.0
    };
    let f1 = if precision + recall > 0.0 {
        2.0 * precision * recall / (precision + recall)
    } else {
        0.0
    };
    EdgeScore {
        precision,
        recall,
        f1,
    }
}

/// Pixels within Euclidean distance `radius` of a set pixel.
fn dilate(set: &[bool], w: usize, h: usize, radius: f64) -> Vec<bool> {
    let reach = radius.floor() as i64;
    let offsets: Vec<(i64, i64)> = (-reach..=reach)
        .flat_map(|dy| (-reach..=reach).map(move |dx| (dx, dy)))
        .filter(|&(dx, dy)| ((dx * dx + dy * dy) as f64) <= radius * radius)
        .collect();
    let mut out = vec![false; set.len()];
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            if !set[(y as usize) * w + x as usize] {
                continue;
            }
            for &(dx, dy) in &offsets {
                let (nx, ny) = (x + dx, y + dy);
                if nx >= 0 && ny >= 0 && nx < w as i64 && ny < h as i64 {
                    out[ny as usize * w + nx as usize] = true;
                }
            }
        }
    }
    out
}

/// Mean SSIM of `1 − D` against `1 − T` (paper white = 1): Gaussian window
/// 11 × 11, σ = 1.5, K1 = 0.01, K2 = 0.03, data range 1. The window is
/// truncated at the image border and renormalised.
pub fn ssim(w: usize, h: usize, target: &[f32], darkness: &[f32]) -> f64 {
    let x: Vec<f64> = target.iter().map(|&v| 1.0 - v as f64).collect();
    let y: Vec<f64> = darkness.iter().map(|&v| 1.0 - v as f64).collect();
    let xx: Vec<f64> = x.iter().map(|v| v * v).collect();
    let yy: Vec<f64> = y.iter().map(|v| v * v).collect();
    let xy: Vec<f64> = x.iter().zip(&y).map(|(a, b)| a * b).collect();
    let [mx, my, sxx, syy, sxy] = [&x, &y, &xx, &yy, &xy].map(|img| gaussian_filter(img, w, h));
    let (c1, c2) = (0.01f64.powi(2), 0.03f64.powi(2));
    let mut total = 0.0;
    for i in 0..w * h {
        let (ux, uy) = (mx[i], my[i]);
        let vx = sxx[i] - ux * ux;
        let vy = syy[i] - uy * uy;
        let cxy = sxy[i] - ux * uy;
        total +=
            ((2.0 * ux * uy + c1) * (2.0 * cxy + c2)) / ((ux * ux + uy * uy + c1) * (vx + vy + c2));
    }
    total / (w * h).max(1) as f64
}

/// Separable 11-tap Gaussian (σ = 1.5), normalised over the in-image taps.
fn gaussian_filter(img: &[f64], w: usize, h: usize) -> Vec<f64> {
    let kernel: Vec<f64> = (-5i64..=5)
        .map(|k| (-(k * k) as f64 / (2.0 * 1.5 * 1.5)).exp())
        .collect();
    let pass = |src: &[f64], horizontal: bool| -> Vec<f64> {
        let mut out = vec![0.0; src.len()];
        for y in 0..h {
            for x in 0..w {
                let (mut acc, mut norm) = (0.0, 0.0);
                for (k, &g) in kernel.iter().enumerate() {
                    let o = k as i64 - 5;
                    let (sx, sy) = if horizontal {
                        (x as i64 + o, y as i64)
                    } else {
                        (x as i64, y as i64 + o)
                    };
                    if sx >= 0 && sy >= 0 && (sx as usize) < w && (sy as usize) < h {
                        acc += g * src[sy as usize * w + sx as usize];
                        norm += g;
                    }
                }
                out[y * w + x] = acc / norm;
            }
        }
        out
    };
    pass(&pass(img, true), false)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line_target() -> Target {
        // A vertical edge line at x = 10 on a 21 × 21 raster.
        let demand = (0..21 * 21)
            .map(|i| if i % 21 == 10 { 255 } else { 0 })
            .collect();
        Target::from_demand(21, 21, demand)
    }

    #[test]
    fn empty_page_has_zero_recall_though_ssim_prefers_it() {
        let t = line_target();
        let empty = quality(&t, &vec![0.0; 21 * 21]);
        assert_eq!(empty.edge_r1.recall, 0.0);
        assert_eq!(empty.edge_r1.f1, 0.0);
        // A line drawn one pixel beside the edge is a fair drawing (F1 = 1 at
        // r = 1) yet SSIM ranks it below the empty page.
        let beside: Vec<f32> = (0..21 * 21)
            .map(|i| if i % 21 == 11 { 1.0 } else { 0.0 })
            .collect();
        let near = quality(&t, &beside);
        assert_eq!(near.edge_r1.f1, 1.0);
        assert!(empty.ssim > near.ssim, "{} vs {}", empty.ssim, near.ssim);
    }

    #[test]
    fn ink_on_the_edge_scores_perfectly_and_ink_everywhere_does_not() {
        let t = line_target();
        let exact: Vec<f32> = t.demand_unit();
        let q = quality(&t, &exact);
        assert_eq!(q.edge_r1.f1, 1.0);
        assert_eq!(q.mse, 0.0);
        assert!((q.ssim - 1.0).abs() < 1e-9);
        let everywhere = quality(&t, &vec![1.0; 21 * 21]);
        assert_eq!(everywhere.edge_r1.recall, 1.0);
        assert!(everywhere.edge_r1.precision < 0.2);
    }

    #[test]
    fn radius_counts_near_misses() {
        let t = line_target();
        let shifted: Vec<f32> = (0..21 * 21)
            .map(|i| if i % 21 == 12 { 1.0 } else { 0.0 })
            .collect();
        assert_eq!(edge_score(&t, &shifted, 1.0).f1, 0.0);
        assert_eq!(edge_score(&t, &shifted, 2.0).f1, 1.0);
    }
}
