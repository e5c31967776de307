//! Refitting a smooth path with fewer cubics, the distance checked.
//!
//! The source is a sequence of cubics meeting with G1 continuity (the
//! Catmull-Rom spline of [`super::smooth`]). One fitted cubic replaces a run
//! of whole source cubics, so the result passes through the source's points
//! at every join and keeps its tangents there (G1 is kept).
//!
//! ## One cubic for a run
//!
//! The classic least-squares fit with fixed end tangents (Schneider, *An
//! Algorithm for Automatically Fitting Digitized Curves*, Graphics Gems,
//! 1990). With the run's end points `P₀`, `P₃` and unit tangents `t₀` (out
//! of `P₀`) and `t₃` (back into `P₃`), the cubic is
//!
//! ```text
//! B(u) = P₀·b₀(u) + (P₀ + α₀·t₀)·b₁(u) + (P₃ + α₃·t₃)·b₂(u) + P₃·b₃(u)
//! ```
//!
//! with Bernstein polynomials `bᵢ`, and the arm lengths `α₀`, `α₃` minimise
//! `Σ |B(uⱼ) − dⱼ|²` over samples `dⱼ` of the source: a 2 × 2 linear system.
//! The samples start with chord-length parameters `uⱼ`; one Newton step on
//! `(B(u) − d)·B′(u) = 0` moves each to its nearest point on the first fit,
//! and the system is solved again. A degenerate system or an arm that is not
//! positive falls back to arms of a third of the chord.
//!
//! ## The check
//!
//! A candidate is accepted only if its Hausdorff distance to the stretch it
//! replaces is within the tolerance, measured both ways between flattenings
//! of the two curves (each within [`FLATNESS`] of the tolerance of its curve,
//! so the polylines must agree to `(1 − 2·FLATNESS)·tolerance`).
//!
//! kurbo has curve fitting of its own, and it was measured first: on 2000
//! point wiggly walks at 0.1 mm, `kurbo::simplify::simplify_bezpath` strayed
//! up to 65 % beyond the accuracy asked for (its estimate looks along the
//! source's normals at 20 samples and misses bulges between them), and a
//! single `kurbo::fit_to_cubic` costs about 3.5 µs, several times this fit
//! and its check together; `fit_to_bezpath_opt` took 1–8 s per path.
//!
//! ## Runs
//!
//! Greedy: from the current join, the longest run that fits, searched by
//! galloping from the previous run's length (runs along a scribble are of
//! similar length, so this mostly costs two fits), then bisecting.

use kurbo::{BezPath, CubicBez, ParamCurve, ParamCurveDeriv, Point, Vec2};

/// Each flattening is within this fraction of the tolerance of its curve.
const FLATNESS: f64 = 0.05;

/// `source`, a path of cubics, refitted to within `tolerance` of itself.
pub(super) fn fit(source: &BezPath, tolerance: f64) -> BezPath {
    let cubics: Vec<CubicBez> = source.segments().map(|s| s.to_cubic()).collect();
    let Some(first) = cubics.first() else {
        return source.clone();
    };
    let fitter = Fitter::new(&cubics, tolerance);
    let mut path = BezPath::with_capacity(cubics.len() + 1);
    path.move_to(first.p0);
    let (mut start, mut guess) = (0, 1);
    while start < cubics.len() {
        let (run, c) = fitter.longest_run(start, guess);
        path.curve_to(c.p1, c.p2, c.p3);
        start += run;
        guess = run;
    }
    path
}

struct Fitter<'a> {
    cubics: &'a [CubicBez],
    /// The flattened source, and where each cubic's polyline starts in it
    /// (cubic `i` is `flat[starts[i]..=starts[i + 1]]`).
    flat: Vec<Point>,
    starts: Vec<usize>,
    /// Chord length along `flat` up to each of its points.
    along: Vec<f64>,
    tolerance: f64,
}

impl<'a> Fitter<'a> {
    fn new(cubics: &'a [CubicBez], tolerance: f64) -> Self {
        let mut flat = vec![cubics[0].p0];
        let mut starts = Vec::with_capacity(cubics.len() + 1);
        for c in cubics {
            starts.push(flat.len() - 1);
            flatten_cubic(*c, tolerance * FLATNESS, &mut flat);
        }
        starts.push(flat.len() - 1);
        let mut along = Vec::with_capacity(flat.len());
        let mut s = 0.0;
        along.push(s);
        for w in flat.windows(2) {
            s += w[0].distance(w[1]);
            along.push(s);
        }
        Fitter {
            cubics,
            flat,
            starts,
            along,
            tolerance,
        }
    }

    /// The longest run of cubics from `start` that one cubic replaces within
    /// the tolerance, and that cubic. Galloping search around `guess`: grow
    /// (or shrink) in doubling steps until the answer changes, then bisect.
    fn longest_run(&self, start: usize, guess: usize) -> (usize, CubicBez) {
        let left = self.cubics.len() - start;
        let guess = guess.clamp(1, left);
        // `good` fits, `bad` does not (`left + 1` stands for "past the end").
        let (mut good, mut bad) = match self.try_run(start, guess) {
            Some(c) => {
                let mut good = (guess, c);
                let mut step = 1;
                loop {
                    let next = (good.0 + step).min(left);
                    if next == good.0 {
                        return good;
                    }
                    match self.try_run(start, next) {
                        Some(c) => good = (next, c),
                        None => break (good, next),
                    }
                    step *= 2;
                }
            }
            None => {
                let mut bad = guess;
                let mut step = 1;
                loop {
                    let next = bad.saturating_sub(step).max(1);
                    if let Some(c) = self.try_run(start, next) {
                        break ((next, c), bad);
                    }
                    bad = next;
                    step *= 2;
                }
            }
        };
        while bad - good.0 > 1 {
            let mid = (good.0 + bad) / 2;
            match self.try_run(start, mid) {
                Some(c) => good = (mid, c),
                None => bad = mid,
            }
        }
        good
    }

    /// One cubic for cubics `start..start + run`, if one is within the
    /// tolerance of them. A single cubic is itself.
    fn try_run(&self, start: usize, run: usize) -> Option<CubicBez> {
        if run == 1 {
            return Some(self.cubics[start]);
        }
        TRIES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let end = start + run;
        let (first, last) = (self.cubics[start], self.cubics[end - 1]);
        let range = self.starts[start]..=self.starts[end];
        let samples = &self.flat[range.clone()];
        let along = &self.along[range];
        let (s0, length) = (along[0], along[along.len() - 1] - along[0]);
        let mut u: Vec<f64> = along.iter().map(|s| (s - s0) / length).collect();
        let (t0, t3) = (start_tangent(first), end_tangent(last));
        let limit = self.tolerance * (1.0 - 2.0 * FLATNESS);
        let mut candidate = Vec::new();
        let mode = std::env::var("MODE").map_or(0, |v| v.parse().unwrap());
        let rounds = iters();
        for round in 0..=rounds {
            if round > 0 {
                let c = least_squares(first.p0, t0, last.p3, t3, samples, &u);
                for (uj, &d) in u.iter_mut().zip(samples) {
                    *uj = newton_step(c, d, *uj);
                }
            }
            if mode == 0 && round < rounds { continue; }
            let c = least_squares(first.p0, t0, last.p3, t3, samples, &u);
            candidate.clear();
            candidate.push(c.p0);
            flatten_cubic(c, self.tolerance * FLATNESS, &mut candidate);
            if within(&candidate, samples, limit) && within(samples, &candidate, limit) {
                return Some(c);
            }
        }
        None
    }

}

/// The cubic from `p0` leaving along `t0` to `p3` arriving against `t3`
/// (both unit vectors) closest in least squares to points `d` at parameters
/// `u`.
fn least_squares(p0: Point, t0: Vec2, p3: Point, t3: Vec2, d: &[Point], u: &[f64]) -> CubicBez {
    let (mut c00, mut c01, mut c11, mut x0, mut x1) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (&dj, &uj) in d.iter().zip(u) {
        let v = 1.0 - uj;
        let (b0, b1, b2, b3) = (v * v * v, 3.0 * uj * v * v, 3.0 * uj * uj * v, uj * uj * uj);
        let a0 = t0 * b1;
        let a1 = t3 * b2;
        let rest = dj.to_vec2() - p0.to_vec2() * (b0 + b1) - p3.to_vec2() * (b2 + b3);
        c00 += a0.dot(a0);
        c01 += a0.dot(a1);
        c11 += a1.dot(a1);
        x0 += a0.dot(rest);
        x1 += a1.dot(rest);
    }
    let det = c00 * c11 - c01 * c01;
    let chord = p0.distance(p3);
    let floor = 1e-6 * chord;
    let (alpha0, alpha3) = if det.abs() > 1e-12 * c00 * c11 {
        ((x0 * c11 - x1 * c01) / det, (c00 * x1 - c01 * x0) / det)
    } else {
        (0.0, 0.0)
    };
    let (alpha0, alpha3) = if alpha0 > floor && alpha3 > floor {
        (alpha0, alpha3)
    } else {
        (chord / 3.0, chord / 3.0)
    };
    CubicBez::new(p0, p0 + t0 * alpha0, p3 + t3 * alpha3, p3)
}

/// One Newton step towards the parameter of the point of `c` nearest `d`.
fn newton_step(c: CubicBez, d: Point, u: f64) -> f64 {
    let q = c.eval(u) - d;
    let d1 = c.deriv();
    let q1 = d1.eval(u).to_vec2();
    let q2 = d1.deriv().eval(u).to_vec2();
    let denominator = q1.dot(q1) + q.dot(q2);
    if denominator.abs() > 0.0 {
        (u - q.dot(q1) / denominator).clamp(0.0, 1.0)
    } else {
        u
    }
}

/// The unit direction in which `c` leaves its start.
fn start_tangent(c: CubicBez) -> Vec2 {
    [c.p1, c.p2, c.p3]
        .into_iter()
        .map(|p| p - c.p0)
        .find(|v| v.hypot2() > 0.0)
        .map_or(Vec2::ZERO, Vec2::normalize)
}

/// The unit direction pointing back from `c`'s end along the curve.
fn end_tangent(c: CubicBez) -> Vec2 {
    start_tangent(CubicBez::new(c.p3, c.p2, c.p1, c.p0))
}

/// Appends the flattening of `c` to `out`, which ends at `c.p0`: uniform
/// parameter steps, as many as Wang's formula asks for the polyline to stay
/// within `tolerance` of the cubic. For a degree-3 curve with second
/// differences `Δ²` of its control points, `n = ⌈√(¾·max|Δ²|/tolerance)⌉`.
fn flatten_cubic(c: CubicBez, tolerance: f64, out: &mut Vec<Point>) {
    let bend = ((c.p0 - c.p1) + (c.p2 - c.p1))
        .hypot()
        .max(((c.p1 - c.p2) + (c.p3 - c.p2)).hypot());
    let n = (0.75 * bend / tolerance).sqrt().ceil().max(1.0) as usize;
    out.extend((1..n).map(|i| c.eval(i as f64 / n as f64)));
    out.push(c.p3);
}

/// Whether every point of `points` is within `limit` of the polyline
/// `line`. Both run the same way along nearby curves, so the search for a
/// close edge starts at the edge that served the previous point.
fn within(points: &[Point], line: &[Point], limit: f64) -> bool {
    let edges = line.len() - 1;
    let limit2 = limit * limit;
    let close = |p: Point, i: usize| segment_distance_sq(p, line[i], line[i + 1]) <= limit2;
    let mut hint = 0;
    points.iter().all(|&p| {
        let found = (hint..edges).chain((0..hint).rev()).find(|&i| close(p, i));
        if let Some(i) = found {
            hint = i;
        }
        found.is_some()
    })
}

/// Squared distance from `p` to the segment `a b`.
fn segment_distance_sq(p: Point, a: Point, b: Point) -> f64 {
    let ab = b - a;
    let len2 = ab.hypot2();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance_squared(a + ab * t)
}

pub static TRIES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

fn iters() -> usize {
    std::env::var("ITERS").map_or(1, |v| v.parse().unwrap())
}
