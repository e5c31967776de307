//! From the optimiser's points to a smooth pen path.
//!
//! The progressive driver produces a polyline: each generation adds one point
//! and the pen moves to it in a straight line. Drawn as is, every point is a
//! corner. [`smooth`] replaces the polyline by a curve through the same points
//! (the same places get ink, so the image the optimiser scored is kept) and,
//! optionally, refits that curve with far fewer Bézier segments.
//!
//! ## Centripetal Catmull-Rom
//!
//! A Catmull-Rom spline interpolates points `P₀ … Pₙ₋₁`. The segment from
//! `P₁` to `P₂` is defined by its four neighbours `P₀ … P₃` and knots
//! `t₀ < t₁ < t₂ < t₃` through the Barry–Goldman pyramid (two levels of
//! linear interpolation between points, then one of blending). With knot
//! spacing `tᵢ₊₁ − tᵢ = |Pᵢ₊₁ − Pᵢ|^α`, α = ½ is the *centripetal* spline:
//! unlike the uniform (α = 0) spline it never forms cusps or self-intersections
//! within a segment and it follows sharp turns closely, which is what a
//! scribble of long jumps and tight wiggles needs.
//!
//! Each segment of the spline is exactly a cubic. Writing `dᵢ = tᵢ₊₁ − tᵢ`,
//! the derivative of the pyramid at the knots is
//!
//! ```text
//! M₁ = (P₁ − P₀)/d₀ − (P₂ − P₀)/(d₀ + d₁) + (P₂ − P₁)/d₁
//! M₂ = (P₂ − P₁)/d₁ − (P₃ − P₁)/(d₁ + d₂) + (P₃ − P₂)/d₂
//! ```
//!
//! and over `[t₁, t₂]` reparametrised to `\[0, 1\]` the Bézier control points
//! are `P₁ + M₁·d₁/3` and `P₂ − M₂·d₁/3`. Adjacent segments share the tangent
//! direction at their common point, so the curve is G1 throughout.
//!
//! Degenerate input is handled before the spline is built: consecutive
//! coincident points are merged (a zero knot interval would divide by zero,
//! and a zero-length step is a wasted pen-down command on a plotter), and the
//! missing outer neighbours of the first and last segment are the end points
//! reflected through their neighbour (`2·P₀ − P₁`), which makes the end
//! tangents point along the end chords. Two distinct points make a straight
//! line, one a lone move.
//!
//! ## Fitting
//!
//! [`Smoothing::Fit`] replaces runs of Catmull-Rom segments by single
//! cubics, each checked to stay within the tolerance of the run it replaces
//! (the `fit` module explains the method, and why it is not kurbo's own
//! fitting). The joins between fitted cubics are input points and keep the
//! spline's tangents; between them the curve passes within the tolerance of
//! the points.

use crate::document::polyline;
use kurbo::{BezPath, Point, Vec2};

/// The smoothing a user names, `none`, `catmull-rom` or `fit` (in any
/// case); `fit`'s tolerance is a setting of its own (`Config::tolerance_mm`),
/// resolved in mm once the page's scale is known.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Smooth {
    /// Straight lines between the points.
    #[default]
    None,
    /// A Catmull-Rom spline through every point.
    CatmullRom,
    /// The spline refitted with fewer cubics.
    Fit,
}

impl std::str::FromStr for Smooth {
    type Err = crate::Error;

    fn from_str(s: &str) -> Result<Self, crate::Error> {
        match s.trim().to_ascii_lowercase().as_str() {
            "none" => Ok(Self::None),
            "catmull-rom" => Ok(Self::CatmullRom),
            "fit" => Ok(Self::Fit),
            _ => Err(crate::Error::usage(format!(
                "unknown --smooth '{s}': use none, catmull-rom or fit"
            ))),
        }
    }
}

impl std::fmt::Display for Smooth {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::None => "none",
            Self::CatmullRom => "catmull-rom",
            Self::Fit => "fit",
        })
    }
}

impl TryFrom<String> for Smooth {
    type Error = crate::Error;

    fn try_from(s: String) -> Result<Self, crate::Error> {
        s.parse()
    }
}

impl From<Smooth> for String {
    fn from(s: Smooth) -> Self {
        s.to_string()
    }
}

/// How a point sequence becomes a path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Smoothing {
    /// Straight lines between the points.
    None,
    /// A centripetal Catmull-Rom spline through every point, one cubic per
    /// step.
    CatmullRom,
    /// The Catmull-Rom spline refitted with fewer cubics, staying within
    /// `tolerance_mm` of it (in the points' units, mm on the page). A
    /// tolerance of zero keeps the spline as it is.
    Fit {
        /// Largest distance of the fit from the spline, mm; 0 keeps the
        /// spline.
        tolerance_mm: f64,
    },
}

/// The path through `points` (in mm) with the given smoothing.
///
/// Consecutive coincident points are merged first, so the result never holds
/// a zero-length step. Fewer than two distinct points give a path with a
/// single move (nothing to draw).
pub fn smooth(points: &[Point], smoothing: Smoothing) -> BezPath {
    let points = distinct(points);
    match smoothing {
        Smoothing::None => polyline(&points),
        Smoothing::CatmullRom => catmull_rom(&points),
        Smoothing::Fit { tolerance_mm } => super::fit::fit(&catmull_rom(&points), tolerance_mm),
    }
}

/// `points` without consecutive repeats.
fn distinct(points: &[Point]) -> Vec<Point> {
    let mut out: Vec<Point> = Vec::with_capacity(points.len());
    for &p in points {
        if out.last() != Some(&p) {
            out.push(p);
        }
    }
    out
}

/// The centripetal Catmull-Rom spline through `points`, which hold no
/// consecutive repeats.
fn catmull_rom(points: &[Point]) -> BezPath {
    let n = points.len();
    if n < 3 {
        return polyline(points);
    }
    let mut path = BezPath::with_capacity(n);
    path.move_to(points[0]);
    for i in 0..n - 1 {
        let p1 = points[i];
        let p2 = points[i + 1];
        let p0 = if i > 0 { points[i - 1] } else { p1 + (p1 - p2) };
        let p3 = if i + 2 < n {
            points[i + 2]
        } else {
            p2 + (p2 - p1)
        };
        let d0 = knot_interval(p0, p1);
        let d1 = knot_interval(p1, p2);
        let d2 = knot_interval(p2, p3);
        // A sharp turn stays a corner (zero tangent): rounding it would
        // swing the pen past the point, off the edge it was drawn to.
        let m1 = if is_cusp(p0, p1, p2) {
            Vec2::ZERO
        } else {
            (p1 - p0) / d0 - (p2 - p0) / (d0 + d1) + (p2 - p1) / d1
        };
        let m2 = if is_cusp(p1, p2, p3) {
            Vec2::ZERO
        } else {
            (p2 - p1) / d1 - (p3 - p1) / (d1 + d2) + (p3 - p2) / d2
        };
        path.curve_to(p1 + m1 * (d1 / 3.0), p2 - m2 * (d1 / 3.0), p2);
    }
    path
}

/// Turns sharper than this (the angle between the incoming and outgoing
/// steps) are kept as corners.
pub const CUSP_TURN_DEGREES: f64 = 60.0;

/// Whether the path turns at `b` by more than [`CUSP_TURN_DEGREES`].
fn is_cusp(a: Point, b: Point, c: Point) -> bool {
    let (u, v) = (b - a, c - b);
    let norms = u.hypot() * v.hypot();
    norms > 0.0 && u.dot(v) < norms * CUSP_TURN_DEGREES.to_radians().cos()
}

/// Centripetal knot spacing: the square root of the chord length.
fn knot_interval(a: Point, b: Point) -> f64 {
    a.distance(b).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use kurbo::{ParamCurve, ParamCurveNearest, PathSeg};

    fn wiggly_walk(n: usize, step_mm: f64, max_turn: f64, seed: u64) -> Vec<Point> {
        crate::vector::test_walk(n, (step_mm, step_mm), max_turn, seed)
    }

    fn ends(path: &BezPath) -> Vec<Point> {
        path.segments().map(|s| s.end()).collect()
    }

    /// The largest distance from `samples_per_segment + 1` samples of each
    /// segment of `a` to the curve `b` (kurbo's nearest point on every
    /// segment of `b` whose control box could be nearer than the best so far).
    fn max_distance(a: &BezPath, b: &BezPath, samples_per_segment: usize) -> f64 {
        let b_segs: Vec<(PathSeg, kurbo::Rect)> = b
            .segments()
            .map(|s| (s, kurbo::Shape::bounding_box(&s.to_cubic())))
            .collect();
        let mut worst: f64 = 0.0;
        for seg in a.segments() {
            for k in 0..=samples_per_segment {
                let p = seg.eval(k as f64 / samples_per_segment as f64);
                let mut best = f64::INFINITY;
                for (s, bbox) in &b_segs {
                    let dx = (bbox.x0 - p.x).max(p.x - bbox.x1).max(0.0);
                    let dy = (bbox.y0 - p.y).max(p.y - bbox.y1).max(0.0);
                    if dx * dx + dy * dy < best {
                        best = best.min(s.nearest(p, 1e-9).distance_sq);
                    }
                }
                worst = worst.max(best.sqrt());
            }
        }
        worst
    }

    #[test]
    fn catmull_rom_passes_through_every_point() {
        let points = wiggly_walk(300, 0.8, 1.2, 7);
        let path = smooth(&points, Smoothing::CatmullRom);
        assert_eq!(path.elements()[0], kurbo::PathEl::MoveTo(points[0]));
        assert_eq!(ends(&path), points[1..]);
        assert_eq!(path.segments().count(), points.len() - 1);
    }

    #[test]
    fn sharp_turns_stay_corners() {
        // A hairpin at (10, 0): rounding it would overshoot past the point.
        let points = [
            Point::new(0.0, 0.0),
            Point::new(10.0, 0.0),
            Point::new(0.0, 1.0),
            Point::new(-10.0, 1.5),
        ];
        let path = smooth(&points, Smoothing::CatmullRom);
        let kurbo::PathEl::CurveTo(_, into, _) = path.elements()[1] else {
            panic!("a cubic")
        };
        let kurbo::PathEl::CurveTo(out, _, _) = path.elements()[2] else {
            panic!("a cubic")
        };
        assert_eq!(into, points[1], "no handle into the corner");
        assert_eq!(out, points[1], "no handle out of the corner");
        let bbox = kurbo::Shape::bounding_box(&path);
        assert!(
            bbox.x1 <= 10.0 + 1e-9,
            "no overshoot past the turn: {bbox:?}"
        );
    }

    #[test]
    fn segments_match_the_barry_goldman_pyramid() {
        // Direct evaluation of the pyramid at the middle of [t1, t2] must
        // match the cubic at t = 0.5 (the parametrisations are affine).
        // Gentle turns (under CUSP_TURN_DEGREES), so no corner is kept.
        let p = [
            Point::new(0.0, 0.0),
            Point::new(1.0, 1.0),
            Point::new(3.0, 1.5),
            Point::new(5.0, 1.0),
        ];
        let path = catmull_rom(&p);
        let cubic = path.segments().nth(1).unwrap();
        let t = [
            0.0,
            knot_interval(p[0], p[1]),
            knot_interval(p[0], p[1]) + knot_interval(p[1], p[2]),
            knot_interval(p[0], p[1]) + knot_interval(p[1], p[2]) + knot_interval(p[2], p[3]),
        ];
        let lerp = |a: Point, b: Point, ta: f64, tb: f64, u: f64| a.lerp(b, (u - ta) / (tb - ta));
        let u = 0.5 * (t[1] + t[2]);
        let a1 = lerp(p[0], p[1], t[0], t[1], u);
        let a2 = lerp(p[1], p[2], t[1], t[2], u);
        let a3 = lerp(p[2], p[3], t[2], t[3], u);
        let b1 = lerp(a1, a2, t[0], t[2], u);
        let b2 = lerp(a2, a3, t[1], t[3], u);
        let c = lerp(b1, b2, t[1], t[2], u);
        assert!(
            cubic.eval(0.5).distance(c) < 1e-12,
            "{:?} vs {c:?}",
            cubic.eval(0.5)
        );
    }

    #[test]
    fn degenerate_input_never_gives_zero_length_steps() {
        let a = Point::new(1.0, 1.0);
        let b = Point::new(4.0, 5.0);
        let c = Point::new(6.0, 1.0);
        for smoothing in [
            Smoothing::None,
            Smoothing::CatmullRom,
            Smoothing::Fit { tolerance_mm: 0.1 },
        ] {
            assert!(smooth(&[], smoothing).is_empty());
            assert_eq!(
                smooth(&[a, a, a], smoothing).elements(),
                [kurbo::PathEl::MoveTo(a)]
            );
            let line = smooth(&[a, a, b, b], smoothing);
            assert_eq!(line.segments().count(), 1);
            assert_eq!(ends(&line), [b]);
            let curve = smooth(&[a, a, b, b, c, c], smoothing);
            for seg in curve.segments() {
                assert!(seg.start() != seg.end(), "{smoothing:?}: zero-length step");
            }
            assert!(curve.is_finite(), "{smoothing:?}");
        }
        // No room to merge: the spline as it is.
        let points = wiggly_walk(50, 0.8, 0.5, 1);
        for tolerance_mm in [0.0, -1.0, f64::NAN] {
            assert_eq!(
                smooth(&points, Smoothing::Fit { tolerance_mm }),
                smooth(&points, Smoothing::CatmullRom)
            );
        }
        // Back-and-forth (P0 = P2) is regular too.
        let path = smooth(&[a, b, a, b], Smoothing::CatmullRom);
        assert!(path.is_finite());
        assert_eq!(ends(&path), [b, a, b]);
    }

    #[test]
    fn fit_has_at_least_40_percent_fewer_segments_within_tolerance() {
        let tolerance_mm = 0.1;
        let points = wiggly_walk(2000, 0.8, 0.5, 42);
        let spline = smooth(&points, Smoothing::CatmullRom);
        let fitted = smooth(&points, Smoothing::Fit { tolerance_mm });
        let (n_spline, n_fit) = (spline.segments().count(), fitted.segments().count());
        let fewer = 100.0 * (1.0 - n_fit as f64 / n_spline as f64);
        // Measured: 1999 → 788 cubics, 61 % fewer.
        assert!(
            fewer >= 40.0,
            "fit {n_fit} vs catmull-rom {n_spline} segments: only {fewer:.0} % fewer"
        );
        let there = max_distance(&fitted, &spline, 16);
        let back = max_distance(&spline, &fitted, 16);
        assert!(
            there <= tolerance_mm && back <= tolerance_mm,
            "fit strays {there:.4} mm from the spline, the spline {back:.4} mm from the fit"
        );
        // Joins fall exactly on input points, in order.
        let mut rest = points.iter();
        for end in ends(&fitted) {
            assert!(
                rest.any(|&p| p == end),
                "join {end:?} is not an input point"
            );
        }
        assert_eq!(ends(&fitted).last(), points.last());
    }
}
