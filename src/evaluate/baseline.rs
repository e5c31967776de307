//! The fair baseline for quality claims: a random walk with the same number
//! of points and the same pen, drawn with the same ink model. Recall alone
//! rewards ink everywhere and precision alone one dot on an edge, so a
//! drawing's edge F1 means something only next to this walk's.

use crate::canvas::{InkCanvas, Stamp};
use crate::optimize::Rng;
use crate::target::Target;
use kurbo::Point;
use rand::{RngExt, SeedableRng};

/// Darkness of a random walk of `points` points on `target`'s raster: steps
/// of `step` pixels in uniformly random directions, reflected at the borders,
/// drawn with a pen of radius `pen_radius`.
pub fn random_walk(
    target: &Target,
    points: usize,
    step: f64,
    pen_radius: f64,
    seed: u64,
) -> Vec<f32> {
    let mut rng = Rng::seed_from_u64(seed);
    let mut canvas = InkCanvas::new(target);
    let (w, h) = (target.width() as f64, target.height() as f64);
    let mut at = Point::new(rng.random_range(0.0..w), rng.random_range(0.0..h));
    let mut stamp = Stamp::new();
    for _ in 1..points {
        let angle = rng.random_range(0.0..std::f64::consts::TAU);
        let next = Point::new(
            reflect(at.x + step * angle.cos(), w),
            reflect(at.y + step * angle.sin(), h),
        );
        canvas.stamp_segment(at, next, pen_radius, &mut stamp);
        canvas.commit(&stamp);
        at = next;
    }
    canvas.darkness()
}

/// A random walk whose ink mass (mean darkness) matches `ink` within a few
/// percent: the step length is searched by bisection.
pub fn random_walk_with_ink(
    target: &Target,
    points: usize,
    pen_radius: f64,
    ink: f64,
    seed: u64,
) -> Vec<f32> {
    let mass = |d: &[f32]| d.iter().map(|&v| v as f64).sum::<f64>() / d.len().max(1) as f64;
    let (mut lo, mut hi) = (0.05f64, target.width().max(target.height()) as f64 / 4.0);
    let mut best = random_walk(target, points, hi, pen_radius, seed);
    for _ in 0..20 {
        let mid = 0.5 * (lo + hi);
        let walk = random_walk(target, points, mid, pen_radius, seed);
        let m = mass(&walk);
        if (m - ink).abs() < (mass(&best) - ink).abs() {
            best = walk;
        }
        if m < ink { lo = mid } else { hi = mid }
    }
    best
}

fn reflect(v: f64, max: f64) -> f64 {
    if v < 0.0 {
        (-v).min(max)
    } else if v > max {
        (2.0 * max - v).max(0.0)
    } else {
        v
    }
}
