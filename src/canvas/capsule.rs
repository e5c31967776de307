//! Rasterising a round-capped stroke onto the 4 × 4 sub-pixel grid.
//!
//! A stroke of radius `r` from `a` to `b` inks the capsule of points within
//! `r` of the segment. The capsule is convex, so each horizontal line meets
//! it in one interval: the hull of the chords of its two end discs and of its
//! body rectangle. The body's chord ends are linear in `y`, so per sub-row
//! the work is a few multiply-adds (plus a square root on the rows of the
//! caps), and per pixel a few shifts: the cost is proportional to the pixels
//! the stroke touches, never to the image.

use super::SUB;
use kurbo::Point;

/// A round-capped stroke, prepared for row-by-row chord queries.
pub struct Capsule {
    a: Point,
    b: Point,
    radius: f64,
    /// The body, when the stroke is longer than a dot.
    body: Option<Body>,
}

/// The capsule's body rectangle, `0 ≤ u·(p − a) ≤ len` and
/// `|n·(p − a)| ≤ r` with `u` the unit direction and `n = (−u.y, u.x)`.
/// For `p = (x, y)` each condition is linear in `x`: when its `x`
/// coefficient is non-zero it bounds `x` between two lines in `y`;
/// otherwise it bounds `y` alone. So the chord of the body at height `y` is
/// `[max(lo lines), min(hi lines)]` for `y` in `[y_min, y_max]`.
struct Body {
    y_min: f64,
    y_max: f64,
    /// `x ≥ c + s·y` for both `(c, s)`.
    lo: [(f64, f64); 2],
    /// `x ≤ c + s·y` for both `(c, s)`.
    hi: [(f64, f64); 2],
}

/// A condition `lo ≤ k·x + m0 + m1·y ≤ hi`, folded into a [`Body`].
fn add_condition(body: &mut Body, slot: usize, k: f64, m0: f64, m1: f64, lo: f64, hi: f64) {
    if k.abs() > 1e-12 {
        let (c_lo, c_hi, slope) = ((lo - m0) / k, (hi - m0) / k, -m1 / k);
        let (low, high) = if k > 0.0 { (c_lo, c_hi) } else { (c_hi, c_lo) };
        body.lo[slot] = (low, slope);
        body.hi[slot] = (high, slope);
    } else if m1.abs() > 1e-12 {
        let (y0, y1) = ((lo - m0) / m1, (hi - m0) / m1);
        body.y_min = body.y_min.max(y0.min(y1));
        body.y_max = body.y_max.min(y0.max(y1));
    } else if !(lo <= m0 && m0 <= hi) {
        body.y_min = f64::INFINITY;
    }
}

impl Capsule {
    pub fn new(a: Point, b: Point, radius: f64) -> Self {
        let d = b - a;
        let len = d.hypot();
        let body = (len > 1e-9).then(|| {
            let u = d / len;
            let mut body = Body {
                y_min: f64::NEG_INFINITY,
                y_max: f64::INFINITY,
                lo: [(f64::NEG_INFINITY, 0.0); 2],
                hi: [(f64::INFINITY, 0.0); 2],
            };
            // u·(p − a) = u.x·x + (−u.x·a.x − u.y·a.y) + u.y·y ∈ [0, len]
            add_condition(&mut body, 0, u.x, -u.x * a.x - u.y * a.y, u.y, 0.0, len);
            // n·(p − a) = −u.y·x + (u.y·a.x − u.x·a.y) + u.x·y ∈ [−r, r]
            add_condition(
                &mut body,
                1,
                -u.y,
                u.y * a.x - u.x * a.y,
                u.x,
                -radius,
                radius,
            );
            body
        });
        Self { a, b, radius, body }
    }

    /// The x interval where the horizontal line at `y` meets the capsule.
    /// `caps`: whether `y` may be within the radius of an end (else the end
    /// discs are skipped, as they cannot reach past the body there).
    #[inline]
    pub fn span(&self, y: f64, caps: bool) -> Option<(f64, f64)> {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        if caps {
            let r2 = self.radius * self.radius;
            for c in [self.a, self.b] {
                let dy = y - c.y;
                let h2 = r2 - dy * dy;
                if h2 >= 0.0 {
                    let h = h2.sqrt();
                    lo = lo.min(c.x - h);
                    hi = hi.max(c.x + h);
                }
            }
        }
        if let Some(body) = &self.body
            && y >= body.y_min
            && y <= body.y_max
        {
            let x0 = (body.lo[0].0 + body.lo[0].1 * y).max(body.lo[1].0 + body.lo[1].1 * y);
            let x1 = (body.hi[0].0 + body.hi[0].1 * y).min(body.hi[1].0 + body.hi[1].1 * y);
            if x0 <= x1 {
                lo = lo.min(x0);
                hi = hi.max(x1);
            }
        }
        (lo <= hi).then_some((lo, hi))
    }

    /// Calls `visit(pixel index, sub-pixel mask)` for every pixel of a
    /// `width × height` raster whose sub-pixel centres the capsule covers,
    /// in increasing pixel order. Bit `sy·4 + sx` of the mask is sub-pixel
    /// column `sx`, row `sy`.
    #[inline]
    pub fn rasterise(&self, width: usize, height: usize, mut visit: impl FnMut(u32, u16)) {
        const S: i64 = SUB as i64;
        let sub = SUB as f64;
        let max_col = width as i64 * S - 1;
        let r = self.radius;
        let y_lo = (self.a.y.min(self.b.y) - r).floor().max(0.0) as i64;
        let y_hi = ((self.a.y.max(self.b.y) + r).floor() as i64).min(height as i64 - 1);
        let reach = r + 0.5;
        for py in y_lo..=y_hi {
            let mid = py as f64 + 0.5;
            let caps = (mid - self.a.y).abs() <= reach || (mid - self.b.y).abs() <= reach;
            // Covered sub-pixel columns [c0, c1] on each of the row's sub-rows.
            let mut spans = [(0i64, -1i64); SUB];
            let (mut first, mut last) = (i64::MAX, i64::MIN);
            for (sy, span) in spans.iter_mut().enumerate() {
                let yc = py as f64 + (sy as f64 + 0.5) / sub;
                if let Some((x0, x1)) = self.span(yc, caps) {
                    let c0 = ceil_column(x0 * sub - 0.5, max_col);
                    let c1 = floor_column(x1 * sub - 0.5, max_col);
                    if c0 <= c1 {
                        *span = (c0, c1);
                        first = first.min(c0 / S);
                        last = last.max(c1 / S);
                    }
                }
            }
            let row_base = (py as usize * width) as u32;
            // Sixteen pixels (64 sub-columns) at a time: one 64-bit run mask
            // per sub-row, from which each pixel takes its four bits.
            let mut chunk = first;
            while chunk <= last {
                let origin = chunk * S;
                let runs = spans.map(|(c0, c1)| run_mask(c0 - origin, c1 - origin));
                let end = last.min(chunk + 15);
                for px in chunk..=end {
                    let shift = ((px - chunk) * S) as u32;
                    let mut mask = 0u16;
                    for (sy, run) in runs.iter().enumerate() {
                        mask |= (((run >> shift) & 0xF) as u16) << (SUB * sy);
                    }
                    if mask != 0 {
                        visit(row_base + px as u32, mask);
                    }
                }
                chunk = end + 1;
            }
        }
    }
}

/// `x` (a sub-pixel column coordinate, possibly infinite) clamped to
/// `[-1, max_col + 1]`; NaN becomes -1. The result is in range for a plain
/// conversion.
#[inline]
fn clamp_column(x: f64, max_col: i64) -> f64 {
    x.max(-1.0).min(max_col as f64 + 1.0)
}

/// ⌈x⌉ as a column in `[0, max_col + 1]`, without a libm call (x86-64's
/// baseline has no rounding instruction) or saturation checks.
#[inline]
fn ceil_column(x: f64, max_col: i64) -> i64 {
    let x = clamp_column(x, max_col);
    // SAFETY: `x` is finite and within [-1, max_col + 1], far inside i32.
    let i = unsafe { x.to_int_unchecked::<i32>() } as i64;
    (i + ((i as f64) < x) as i64).max(0)
}

/// ⌊x⌋ as a column in `[-1, max_col]`, as [`ceil_column`].
#[inline]
fn floor_column(x: f64, max_col: i64) -> i64 {
    let x = clamp_column(x, max_col);
    // SAFETY: as in `ceil_column`.
    let i = unsafe { x.to_int_unchecked::<i32>() } as i64;
    (i - ((i as f64) > x) as i64).min(max_col)
}

/// Bits `lo..=hi` of a 64-bit word, clipped to the word.
#[inline]
fn run_mask(lo: i64, hi: i64) -> u64 {
    let (lo, hi) = (lo.max(0), hi.min(63));
    if lo > hi {
        0
    } else {
        (u64::MAX >> (63 - hi)) & (u64::MAX << lo)
    }
}
