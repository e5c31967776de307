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

/// The capsule's body rectangle: `0 ≤ u·(p − a) ≤ len` and
/// `|n·(p − a)| ≤ r` with `u` the unit direction and `n = (−u.y, u.x)`.
/// For `p = (x, y)` each condition is an interval of `x` whose ends move
/// linearly with `y`; `None` when the condition does not depend on `x`.
struct Body {
    along: Slab,
    across: Slab,
}

/// `lo ≤ k·x + m(y) ≤ hi` with `m(y) = m0 + m1·y`.
enum Slab {
    /// k ≠ 0: `x ∈ [(lo − m)/k, (hi − m)/k]` (ends swapped when k < 0).
    Sloped {
        inv_k: f64,
        m0: f64,
        m1: f64,
        lo: f64,
        hi: f64,
    },
    /// k = 0: every x or none, depending on `m(y)` alone.
    Level { m0: f64, m1: f64, lo: f64, hi: f64 },
}

impl Slab {
    fn new(k: f64, m0: f64, m1: f64, lo: f64, hi: f64) -> Self {
        if k.abs() < 1e-12 {
            Slab::Level { m0, m1, lo, hi }
        } else {
            Slab::Sloped {
                inv_k: 1.0 / k,
                m0,
                m1,
                lo,
                hi,
            }
        }
    }

    #[inline]
    fn at(&self, y: f64) -> Option<(f64, f64)> {
        match *self {
            Slab::Sloped {
                inv_k,
                m0,
                m1,
                lo,
                hi,
            } => {
                let m = m0 + m1 * y;
                let (x0, x1) = ((lo - m) * inv_k, (hi - m) * inv_k);
                Some(if x0 <= x1 { (x0, x1) } else { (x1, x0) })
            }
            Slab::Level { m0, m1, lo, hi } => {
                let m = m0 + m1 * y;
                (lo <= m && m <= hi).then_some((f64::NEG_INFINITY, f64::INFINITY))
            }
        }
    }
}

impl Capsule {
    pub fn new(a: Point, b: Point, radius: f64) -> Self {
        let d = b - a;
        let len = d.hypot();
        let body = (len > 1e-9).then(|| {
            let u = d / len;
            // u·(p − a) = u.x·x + (u.y·y − u.x·a.x − u.y·a.y)
            let along = Slab::new(u.x, -u.x * a.x - u.y * a.y, u.y, 0.0, len);
            // n·(p − a) = −u.y·x + (u.x·y + u.y·a.x − u.x·a.y)
            let across = Slab::new(-u.y, u.y * a.x - u.x * a.y, u.x, -radius, radius);
            Body { along, across }
        });
        Self { a, b, radius, body }
    }

    /// The x interval where the horizontal line at `y` meets the capsule.
    #[inline]
    pub fn span(&self, y: f64) -> Option<(f64, f64)> {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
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
        if let Some(body) = &self.body
            && let (Some((a0, a1)), Some((b0, b1))) = (body.along.at(y), body.across.at(y))
        {
            let (x0, x1) = (a0.max(b0), a1.min(b1));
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
        for py in y_lo..=y_hi {
            // Covered sub-pixel columns [c0, c1] on each of the row's sub-rows.
            let mut spans = [(0i64, -1i64); SUB];
            let (mut first, mut last) = (i64::MAX, i64::MIN);
            for (sy, span) in spans.iter_mut().enumerate() {
                let yc = py as f64 + (sy as f64 + 0.5) / sub;
                if let Some((x0, x1)) = self.span(yc) {
                    let c0 = ((x0 * sub - 0.5).ceil().max(0.0)) as i64;
                    let c1 = ((x1 * sub - 0.5).floor().min(max_col as f64)) as i64;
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
