//! Rasterising a round-capped stroke onto the 4 × 4 sub-pixel grid.
//!
//! A stroke of radius `r` from `a` to `b` inks the capsule of points within
//! `r` of the segment. The capsule is convex, so each horizontal sub-row
//! meets it in one interval: the hull of the chords of its two end discs and
//! of its body rectangle. [`RowWalk`] holds what a stroke needs once per
//! raster (its rows, the conversion to absolute sub-pixel columns) and hands
//! out, per pixel row, the covered sub-pixel columns of its four sub-rows
//! ([`RowSpans`]); the stamp builder and the scalar scorer read those, and
//! the SIMD scorers compute the same columns, operation for operation.
//!
//! The chord computation has no branches inside a row: every sub-row
//! evaluates the body's four edge lines, and on the few rows an end disc can
//! reach also both discs (a square root each); empty pieces are infinities
//! that drop out of the hull. Coordinates are f32 relative to `a`. The work
//! per stroke is proportional to its pixel rows, never to the image.

use super::SUB;
use kurbo::Point;

/// A coefficient this small on `x` in a body condition is replaced by this
/// value with its sign, so that each condition is an `x` interval linear in
/// `y` without a division by zero. The condition's value changes by at most
/// `1e-7 × |x − a.x|`, far below a sub-pixel.
const MIN_COEFFICIENT: f64 = 1e-7;

/// Sub-row centres below a pixel row's top edge.
pub const SUB_ROW_CENTRES: [f32; SUB] = [0.125, 0.375, 0.625, 0.875];

/// A round-capped stroke, prepared for chord queries per sub-row. Lengths
/// are in sub-pixel columns and relative to `a`, which keeps them small
/// enough for f32 (four sub-rows fill one SIMD register).
pub struct Capsule {
    origin: Point,
    /// `b − a`, working pixels.
    pub b: (f32, f32),
    pub r2: f32,
    radius: f64,
    /// The body's chord at relative height `y` is `[max(lo), min(hi)]`
    /// with each bound `c + s·y` for `(c, s)` in the pairs below (relative
    /// sub-pixel columns); a dot has no body (`lo = +∞`).
    pub lo: [(f32, f32); 2],
    pub hi: [(f32, f32); 2],
}

/// The sub-pixel columns a stroke covers in one pixel row: sub-row `s`
/// covers columns `c0[s]..=c1[s]` (empty when `c0 > c1`). Columns are in
/// `[0, 4·width)`; column `4·px + sx` is sub-pixel `sx` of pixel `px`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RowSpans {
    pub row: usize,
    pub c0: [i32; SUB],
    pub c1: [i32; SUB],
    /// The first and last pixel column with any covered sub-pixel.
    pub first: i32,
    pub last: i32,
}

impl RowSpans {
    /// The 16-bit sub-pixel mask of pixel column `px` (bit `sy·4 + sx`).
    #[inline]
    pub fn mask(&self, px: i32) -> u16 {
        let mut mask = 0u16;
        for s in 0..SUB {
            mask |= (nibble(self.c0[s] - 4 * px, self.c1[s] + 1 - 4 * px) as u16) << (SUB * s);
        }
        mask
    }
}

/// `(1 << k) − 1` for `k` in `0..=4`: the low `k` sub-columns of a pixel.
pub const LOW_BITS: [u8; 5] = [0, 1, 3, 7, 15];

/// The sub-columns `lo..hi` of a pixel (offsets relative to its first
/// sub-column, clamped to the pixel), as four bits.
#[inline]
pub fn nibble(lo: i32, hi: i32) -> u8 {
    LOW_BITS[hi.clamp(0, 4) as usize] & !LOW_BITS[lo.clamp(0, 4) as usize]
}

/// A body condition `lo ≤ k·x + m·y ≤ hi` (relative coordinates) as the
/// interval `x ∈ [c_lo + s·y, c_hi + s·y]`.
fn x_interval(k: f64, m: f64, lo: f64, hi: f64) -> ((f64, f64), (f64, f64)) {
    let k = if k.abs() < MIN_COEFFICIENT {
        MIN_COEFFICIENT.copysign(k)
    } else {
        k
    };
    let inverse = 1.0 / k;
    let (c_lo, c_hi, slope) = (lo * inverse, hi * inverse, -m * inverse);
    if k > 0.0 {
        ((c_lo, slope), (c_hi, slope))
    } else {
        ((c_hi, slope), (c_lo, slope))
    }
}

/// A bound `x = c + s·y` in working pixels as the same bound in sub-pixel
/// columns, in f32.
fn columns((c, s): (f64, f64)) -> (f32, f32) {
    ((c * SUB as f64) as f32, (s * SUB as f64) as f32)
}

impl Capsule {
    pub fn new(a: Point, b: Point, radius: f64) -> Self {
        let d = b - a;
        let len = d.hypot2().sqrt();
        let (lo, hi) = if len > 1e-9 {
            let u = d / len;
            // Along the stroke: u·p ∈ [0, len]; across it: n·p ∈ [−r, r]
            // with n = (−u.y, u.x), p relative to a.
            let (lo0, hi0) = x_interval(u.x, u.y, 0.0, len);
            let (lo1, hi1) = x_interval(-u.y, u.x, -radius, radius);
            ([columns(lo0), columns(lo1)], [columns(hi0), columns(hi1)])
        } else {
            ([(f32::INFINITY, 0.0); 2], [(f32::NEG_INFINITY, 0.0); 2])
        };
        Self {
            origin: a,
            b: (d.x as f32, d.y as f32),
            r2: (radius * radius) as f32,
            radius,
            lo,
            hi,
        }
    }

    /// The covered columns (relative to `a`, in sub-pixel columns) of four
    /// sub-rows at relative heights `y`; `lo > hi` where a sub-row misses.
    /// `CAPS`: whether the end discs can reach these sub-rows at all (they
    /// only matter within the radius of an end; elsewhere the body's chord
    /// is the whole chord).
    #[inline(always)]
    pub fn chords<const CAPS: bool>(&self, y: [f32; SUB]) -> ([f32; SUB], [f32; SUB]) {
        let mut lo = [f32::INFINITY; SUB];
        let mut hi = [f32::NEG_INFINITY; SUB];
        for s in 0..SUB {
            let x0 = (self.lo[0].0 + self.lo[0].1 * y[s]).max(self.lo[1].0 + self.lo[1].1 * y[s]);
            let x1 = (self.hi[0].0 + self.hi[0].1 * y[s]).min(self.hi[1].0 + self.hi[1].1 * y[s]);
            let body = x0 <= x1;
            lo[s] = if body { x0 } else { f32::INFINITY };
            hi[s] = if body { x1 } else { f32::NEG_INFINITY };
            if CAPS {
                for (cx, cy) in [(0.0, 0.0), self.b] {
                    let dy = y[s] - cy;
                    let h2 = self.r2 - dy * dy;
                    let h = h2.max(0.0).sqrt() * SUB as f32;
                    let inside = h2 >= 0.0;
                    let cx = cx * SUB as f32;
                    lo[s] = lo[s].min(if inside { cx - h } else { f32::INFINITY });
                    hi[s] = hi[s].max(if inside { cx + h } else { f32::NEG_INFINITY });
                }
            }
        }
        (lo, hi)
    }

    /// Calls `visit` for every pixel row of a `width × height` raster in
    /// which the capsule covers at least one sub-pixel centre, top to
    /// bottom.
    #[inline(always)]
    pub fn for_each_row(&self, width: usize, height: usize, visit: impl FnMut(&RowSpans)) {
        if let Some(walk) = RowWalk::new(self, width, height) {
            walk.for_each_row(visit);
        }
    }
}

/// A capsule's walk over the rows of one raster: the row range and the
/// conversion of relative chords to absolute sub-pixel columns.
pub struct RowWalk<'a> {
    pub capsule: &'a Capsule,
    pub rows: std::ops::RangeInclusive<usize>,
    /// The relative height of the first row's top edge: row `first + k`
    /// has its top at `k + top` (`k` is exact in f32, so a vector of rows
    /// needs no conversion from f64).
    top: f32,
    /// Rows an end disc may reach, per end (inclusive; see `caps`).
    cap_rows: [(f64, f64); 2],
    /// A relative chord end `x` (sub-pixel columns) starts or ends at the
    /// absolute column `base + ⌈x + fraction⌉` or `base + ⌊x + fraction⌋`.
    pub base: i32,
    pub fraction: f32,
    /// Relative columns are clamped to `[min_rel, max_rel]` before
    /// conversion, which keeps them in range.
    pub min_rel: f32,
    pub max_rel: f32,
    pub max_col: i32,
}

impl<'a> RowWalk<'a> {
    /// `None` when the capsule misses the raster's rows (or is not finite).
    #[inline(always)]
    pub fn new(capsule: &'a Capsule, width: usize, height: usize) -> Option<Self> {
        let max_col = (width * SUB) as i32 - 1;
        let (ay, by) = (capsule.origin.y, capsule.origin.y + capsule.b.1 as f64);
        let y_lo = (ay.min(by) - capsule.radius).floor().max(0.0);
        let y_hi = (ay.max(by) + capsule.radius)
            .floor()
            .min(height as f64 - 1.0);
        let finite = [capsule.b.0, capsule.b.1, capsule.r2]
            .iter()
            .all(|v| v.is_finite())
            && capsule.origin.x.is_finite()
            && y_lo.is_finite()
            && y_hi.is_finite();
        if !finite || y_lo > y_hi {
            return None;
        }
        // Sub-column `c` has relative column `c + 0.5 − 4·a.x`; split the
        // offset into an integer and a small fraction.
        let origin = capsule.origin.x * SUB as f64 - 0.5;
        let base = origin.floor().clamp(-(1 << 24) as f64, (1 << 24) as f64) as i32;
        // A disc at height c reaches a sub-row centre of row r (at r + 0.125
        // to r + 0.875) when r + 0.125 ≤ c + reach and r + 0.875 ≥ c − reach,
        // with a margin far above f32 rounding.
        let reach = capsule.radius + 1e-3;
        let cap_rows = [ay, by].map(|c| ((c - reach - 0.875).ceil(), (c + reach - 0.125).floor()));
        Some(Self {
            capsule,
            rows: y_lo as usize..=y_hi as usize,
            top: (y_lo - ay) as f32,
            cap_rows,
            base,
            fraction: (origin - base as f64) as f32,
            min_rel: (-1 - base) as f32,
            max_rel: (max_col + 1 - base) as f32,
            max_col,
        })
    }

    /// Calls `visit` for every row with at least one covered sub-pixel
    /// centre, top to bottom.
    #[inline(always)]
    pub fn for_each_row(&self, mut visit: impl FnMut(&RowSpans)) {
        for row in self.rows.clone() {
            let spans = if self.caps(row) {
                self.spans::<true>(row)
            } else {
                self.spans::<false>(row)
            };
            if spans.first <= spans.last {
                visit(&spans);
            }
        }
    }

    /// The relative height of `row`'s top edge.
    #[inline(always)]
    pub fn top(&self, row: usize) -> f32 {
        (row - self.rows.start()) as f32 + self.first_top()
    }

    /// The relative height of the first row's top edge (see `top`).
    #[inline(always)]
    pub fn first_top(&self) -> f32 {
        self.top
    }

    /// The relative heights of the four sub-row centres of `row`: `top +
    /// c` for the centres `c` (the SIMD paths compute the same sums).
    #[inline(always)]
    pub fn sub_rows(&self, row: usize) -> [f32; SUB] {
        let top = self.top(row);
        SUB_ROW_CENTRES.map(|c| top + c)
    }

    /// Whether an end disc may reach a sub-row centre of `row` (one within
    /// `r` of an end's height, with a margin far above f32 rounding). Where
    /// it cannot, the discs' chords are empty and the body's chord is the
    /// whole chord, so skipping them changes nothing.
    #[inline(always)]
    pub fn caps(&self, row: usize) -> bool {
        let r = row as f64;
        self.cap_rows.iter().any(|&(lo, hi)| lo <= r && r <= hi)
    }

    /// The covered columns of `row` (`first > last` when none). `CAPS` as
    /// [`caps`](Self::caps) says for this row.
    #[inline(always)]
    pub fn spans<const CAPS: bool>(&self, row: usize) -> RowSpans {
        let (lo, hi) = self.capsule.chords::<CAPS>(self.sub_rows(row));
        let mut spans = RowSpans {
            row,
            c0: [0; SUB],
            c1: [0; SUB],
            first: 0,
            last: 0,
        };
        let (mut first, mut last) = (i32::MAX, -1);
        for s in 0..SUB {
            let c0 =
                self.base + ceil_column((lo[s] + self.fraction).clamp(self.min_rel, self.max_rel));
            let c1 =
                self.base + floor_column((hi[s] + self.fraction).clamp(self.min_rel, self.max_rel));
            spans.c0[s] = c0.max(0);
            spans.c1[s] = c1.min(self.max_col);
            let empty = spans.c0[s] > spans.c1[s];
            first = first.min(if empty { i32::MAX } else { spans.c0[s] });
            last = last.max(if empty { -1 } else { spans.c1[s] });
        }
        (spans.first, spans.last) = if first <= last {
            (first >> 2, last >> 2)
        } else {
            (1, 0)
        };
        spans
    }
}

/// ⌈x⌉ for a finite `x` well inside i32, without a libm call (x86-64's
/// baseline has no rounding instruction) or saturation checks.
#[inline(always)]
fn ceil_column(x: f32) -> i32 {
    // SAFETY: the caller clamped `x` to within ±2^25, far inside i32 (and
    // the walk refuses strokes with non-finite ends, so it is not NaN).
    let i = unsafe { x.to_int_unchecked::<i32>() };
    i + ((i as f32) < x) as i32
}

/// ⌊x⌋, as [`ceil_column`].
#[inline(always)]
fn floor_column(x: f32) -> i32 {
    // SAFETY: as in `ceil_column`.
    let i = unsafe { x.to_int_unchecked::<i32>() };
    i - ((i as f32) > x) as i32
}
