//! The SSE4.1 stroke scorer: one pixel row at a time.

// SAFETY (every `unsafe` block below): the module is compiled only when
// SSE4.1 (and so SSSE3 and SSE2) is enabled for the whole build, so the
// intrinsics are available; the only memory accesses are the stores to
// local arrays and the bounds-checked loads in `score_row`.
use super::RowSums;
use crate::canvas::capsule::RowWalk;
use std::arch::x86_64::*;

/// Four-pixel steps added into the 32-bit lanes between flushes: a step
/// adds at most 2 · 16 · 12 240 per lane, and a row at most 1024 steps more.
const STEPS_PER_FLUSH: usize = 2048;

/// The error change of the whole stroke `walk` describes, in the frame
/// whose masks and pixel weights are `coverage` and `weight` (`width` pixels a
/// row, at least [`PADDING`](crate::canvas::PADDING) elements past the
/// last pixel, and `width · 4` within i16).
#[inline(always)]
pub fn stroke(walk: &RowWalk, coverage: &[u16], weight: &[i16], width: usize) -> RowSums {
    unsafe {
        let capsule = walk.capsule;
        let splat = |(c, s): (f32, f32)| (_mm_set1_ps(c), _mm_set1_ps(s));
        let (lo0, lo1) = (splat(capsule.lo[0]), splat(capsule.lo[1]));
        let (hi0, hi1) = (splat(capsule.hi[0]), splat(capsule.hi[1]));
        let line = |(c, s): (__m128, __m128), y| _mm_add_ps(c, _mm_mul_ps(s, y));
        let centres = _mm_setr_ps(0.125, 0.375, 0.625, 0.875);
        let (inf, neg_inf) = (_mm_set1_ps(f32::INFINITY), _mm_set1_ps(f32::NEG_INFINITY));
        let fraction = _mm_set1_ps(walk.fraction);
        let (min_rel, max_rel) = (_mm_set1_ps(walk.min_rel), _mm_set1_ps(walk.max_rel));
        let base = _mm_set1_epi32(walk.base);
        let max_col = _mm_set1_epi32(walk.max_col);
        let column = |x: __m128, rounding| {
            let x = _mm_min_ps(_mm_max_ps(_mm_add_ps(x, fraction), min_rel), max_rel);
            let x = match rounding {
                Rounding::Up => _mm_ceil_ps(x),
                Rounding::Down => _mm_floor_ps(x),
            };
            _mm_add_epi32(base, _mm_cvttps_epi32(x))
        };
        let r2 = _mm_set1_ps(capsule.r2);
        let discs = [
            (_mm_set1_ps(0.0), _mm_set1_ps(0.0)),
            (_mm_set1_ps(capsule.b.0 * 4.0), _mm_set1_ps(capsule.b.1)),
        ];
        let mut sums = RowSums::default();
        let mut lanes = Lanes::new();
        let mut pending = 0;
        for row in walk.rows.clone() {
            // As `Capsule::chords` and `RowWalk::spans`, operation for
            // operation.
            let y = _mm_add_ps(_mm_set1_ps(walk.top(row)), centres);
            let x0 = _mm_max_ps(line(lo0, y), line(lo1, y));
            let x1 = _mm_min_ps(line(hi0, y), line(hi1, y));
            let body = _mm_cmple_ps(x0, x1);
            let mut x0 = _mm_blendv_ps(inf, x0, body);
            let mut x1 = _mm_blendv_ps(neg_inf, x1, body);
            if walk.caps(row) {
                for (cx, cy) in discs {
                    let dy = _mm_sub_ps(y, cy);
                    let h2 = _mm_sub_ps(r2, _mm_mul_ps(dy, dy));
                    let h = _mm_mul_ps(
                        _mm_sqrt_ps(_mm_max_ps(h2, _mm_setzero_ps())),
                        _mm_set1_ps(4.0),
                    );
                    let inside = _mm_cmpge_ps(h2, _mm_setzero_ps());
                    x0 = _mm_min_ps(x0, _mm_blendv_ps(inf, _mm_sub_ps(cx, h), inside));
                    x1 = _mm_max_ps(x1, _mm_blendv_ps(neg_inf, _mm_add_ps(cx, h), inside));
                }
            }
            let c0 = _mm_max_epi32(column(x0, Rounding::Up), _mm_setzero_si128());
            let c1 = _mm_min_epi32(column(x1, Rounding::Down), max_col);
            let empty = _mm_cmpgt_epi32(c0, c1);
            let first = horizontal_min(_mm_blendv_epi8(c0, _mm_set1_epi32(i32::MAX), empty));
            let last = horizontal_max(_mm_blendv_epi8(c1, _mm_set1_epi32(-1), empty));
            if first <= last {
                let (first, last) = (first >> 2, last >> 2);
                score_row(
                    coverage, weight, width, row, c0, c1, first, last, &mut lanes,
                );
                pending += (last - first) as usize / 4 + 1;
            }
            if pending >= STEPS_PER_FLUSH {
                std::mem::replace(&mut lanes, Lanes::new()).finish(&mut sums);
                pending = 0;
            }
        }
        lanes.finish(&mut sums);
        sums
    }
}

#[derive(Clone, Copy)]
enum Rounding {
    Up,
    Down,
}

#[inline(always)]
fn horizontal_min(v: __m128i) -> i32 {
    unsafe {
        let v = _mm_min_epi32(v, _mm_shuffle_epi32(v, 0b01_00_11_10));
        _mm_cvtsi128_si32(_mm_min_epi32(v, _mm_shuffle_epi32(v, 0b10_11_00_01)))
    }
}

#[inline(always)]
fn horizontal_max(v: __m128i) -> i32 {
    unsafe {
        let v = _mm_max_epi32(v, _mm_shuffle_epi32(v, 0b01_00_11_10));
        _mm_cvtsi128_si32(_mm_max_epi32(v, _mm_shuffle_epi32(v, 0b10_11_00_01)))
    }
}

/// Lane sums, reduced by [`Lanes::finish`].
#[derive(Clone, Copy)]
struct Lanes {
    error: __m128i,
    fresh: __m128i,
}

impl Lanes {
    #[inline(always)]
    fn new() -> Self {
        unsafe {
            Self {
                error: _mm_setzero_si128(),
                fresh: _mm_setzero_si128(),
            }
        }
    }

    #[inline(always)]
    fn finish(self, sums: &mut RowSums) {
        let mut e = [0i32; 4];
        let mut f = [0i32; 4];
        unsafe {
            _mm_storeu_si128(e.as_mut_ptr().cast(), self.error);
            _mm_storeu_si128(f.as_mut_ptr().cast(), self.fresh);
        }
        sums.error_div_255 += e.iter().map(|&v| v as i64).sum::<i64>();
        sums.fresh += f.iter().map(|&v| v as i64).sum::<i64>();
    }
}

/// Per-lane bit counts of eight u16 lanes (nibble lookup).
#[inline(always)]
fn popcount16(v: __m128i) -> __m128i {
    unsafe {
        let table = _mm_setr_epi8(0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4);
        let low = _mm_set1_epi8(0x0F);
        let bytes = _mm_add_epi8(
            _mm_shuffle_epi8(table, _mm_and_si128(v, low)),
            _mm_shuffle_epi8(table, _mm_and_si128(_mm_srli_epi16(v, 4), low)),
        );
        _mm_add_epi16(
            _mm_and_si128(bytes, _mm_set1_epi16(0x00FF)),
            _mm_srli_epi16(bytes, 8),
        )
    }
}

/// Four bits per lane: sub-columns `lo..hi` of the lane's pixel
/// (offsets from its first sub-column), as `capsule::nibble` computes.
#[inline(always)]
fn nibbles(lo: __m128i, hi: __m128i) -> __m128i {
    unsafe {
        let low_bits = _mm_setr_epi8(0, 1, 3, 7, 15, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0);
        let (zero, four) = (_mm_setzero_si128(), _mm_set1_epi16(4));
        let lo = _mm_min_epi16(_mm_max_epi16(lo, zero), four);
        let hi = _mm_min_epi16(_mm_max_epi16(hi, zero), four);
        _mm_andnot_si128(
            _mm_shuffle_epi8(low_bits, lo),
            _mm_shuffle_epi8(low_bits, hi),
        )
    }
}

/// One pixel row: sub-row `s` covers columns `c0[s]..=c1[s]` (i32
/// lanes), pixels `first..=last`. Four pixels per step: lane
/// `4·k + s` of a vector is sub-row `s` of pixel `k` (two pixels a
/// vector), and a weighted horizontal add assembles each pixel's mask.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn score_row(
    coverage: &[u16],
    weight: &[i16],
    width: usize,
    row: usize,
    c0: __m128i,
    c1: __m128i,
    first: i32,
    last: i32,
    lanes: &mut Lanes,
) {
    unsafe {
        let origin = _mm_set1_epi32(4 * first);
        let lo = _mm_sub_epi32(c0, origin);
        let hi = _mm_sub_epi32(_mm_add_epi32(c1, _mm_set1_epi32(1)), origin);
        let (lo, hi) = (_mm_packs_epi32(lo, lo), _mm_packs_epi32(hi, hi));
        let pixel_cols = _mm_setr_epi16(0, 0, 0, 0, 4, 4, 4, 4);
        let next_pair = _mm_set1_epi16(8);
        let (mut lo_a, mut hi_a) = (_mm_sub_epi16(lo, pixel_cols), _mm_sub_epi16(hi, pixel_cols));
        let step = _mm_set1_epi16(16);
        let places = _mm_setr_epi16(1, 16, 256, 4096, 1, 16, 256, 4096);
        let (ones, full) = (_mm_set1_epi16(1), _mm_set1_epi16(255));
        let base = row * width;
        let mut px = first;
        while px <= last {
            let (lo_b, hi_b) = (
                _mm_sub_epi16(lo_a, next_pair),
                _mm_sub_epi16(hi_a, next_pair),
            );
            let pairs = _mm_hadd_epi16(
                _mm_mullo_epi16(nibbles(lo_a, hi_a), places),
                _mm_mullo_epi16(nibbles(lo_b, hi_b), places),
            );
            // Lanes 0..4: the masks of pixels px..px + 4; lanes 4..8: zero.
            let mask = _mm_move_epi64(_mm_hadd_epi16(pairs, pairs));
            let p = base + px as usize;
            assert!(p + 4 <= coverage.len() && p + 4 <= weight.len());
            let old = _mm_loadl_epi64(coverage.as_ptr().add(p).cast());
            let base = _mm_loadl_epi64(weight.as_ptr().add(p).cast());
            // g newly covered sub-pixels change the error by
            // 255·g·(base + 255·g).
            let gained = popcount16(_mm_andnot_si128(old, mask));
            let factor = _mm_add_epi16(base, _mm_mullo_epi16(gained, full));
            lanes.error = _mm_add_epi32(lanes.error, _mm_madd_epi16(gained, factor));
            lanes.fresh = _mm_add_epi32(lanes.fresh, _mm_madd_epi16(gained, ones));
            lo_a = _mm_sub_epi16(lo_a, step);
            hi_a = _mm_sub_epi16(hi_a, step);
            px += 4;
        }
    }
}
