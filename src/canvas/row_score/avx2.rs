//! The AVX2 stroke scorer: two pixel rows at a time.
//!
//! Each 128-bit half of a register does exactly what the SSE4.1 scorer does
//! for one row (the byte shuffles, packs and horizontal adds of AVX2 work
//! within halves), so a pair of rows costs about what one row costs there.
//! The halves may need different numbers of four-pixel steps; the shorter
//! row's extra steps have empty masks and read pixels that exist, adding
//! nothing. Selected at run time (`is_x86_feature_detected!`), so the build
//! still runs on any x86-64-v2 machine.

use super::RowSums;
use crate::canvas::capsule::RowWalk;
use std::arch::x86_64::*;
use std::mem::MaybeUninit;

/// Four-pixel steps added into the 32-bit lanes between flushes (checked
/// after each queue of at most [`QUEUE`] steps): a step adds at most
/// 2 · 16 · 12 240 per lane, so the lanes stay far inside i32.
const STEPS_PER_FLUSH: usize = 2048;

/// The span ends of a half with no covered sub-pixel: every nibble is empty
/// whatever the pixel.
const EMPTY: ([i32; 4], [i32; 4]) = ([1 << 20; 4], [-1; 4]);

/// As [`sse::stroke`](super::sse::stroke), two rows at a time.
///
/// Two phases, so that no branch waits on a long chain of arithmetic: the
/// geometry of every row pair (independent of the others, no branches but
/// the rare end-disc rows) queues the pair's four-pixel [`Step`]s, and one
/// loop with a known trip count scores the queue.
///
/// # Safety
/// The CPU must support AVX2.
#[target_feature(enable = "avx2")]
pub unsafe fn stroke(walk: &RowWalk, coverage: &[u16], weight: &[i16], width: usize) -> RowSums {
    let geometry = Geometry::new(walk);
    // The queue's storage lives here and is borrowed, never moved: moving
    // it cost a 2 KB copy per stroke.
    let mut storage = [MaybeUninit::uninit(); QUEUE];
    let mut queue = Queue::new(coverage, weight, &mut storage);
    let (mut row, last_row) = (*walk.rows.start(), *walk.rows.end());
    while row <= last_row {
        let pair = row < last_row;
        // A lone last row is paired with itself, its copy then emptied.
        let second = if pair { row + 1 } else { row };
        let (c0, c1) = geometry.columns(walk, [row, second]);
        let lone = _mm256_set1_epi32(if pair { 0 } else { -1 });
        let high = _mm256_and_si256(_mm256_setr_epi32(0, 0, 0, 0, -1, -1, -1, -1), lone);
        let c0 = _mm256_blendv_epi8(c0, _mm256_set1_epi32(EMPTY.0[0]), high);
        let c1 = _mm256_blendv_epi8(c1, _mm256_set1_epi32(EMPTY.1[0]), high);
        let empty = _mm256_cmpgt_epi32(c0, c1);
        let first = per_half_min(_mm256_blendv_epi8(c0, _mm256_set1_epi32(i32::MAX), empty));
        let last = per_half_max(_mm256_blendv_epi8(c1, _mm256_set1_epi32(-1), empty));
        // Per half: the first pixel and the number of steps (0 if empty).
        let half = |first: i32, last: i32| {
            let some = first <= last;
            let px = if some { first >> 2 } else { 0 };
            let steps = if some {
                ((last >> 2) - px) as usize / 4 + 1
            } else {
                0
            };
            (px, steps)
        };
        let (a, b) = (half(first.0, last.0), half(first.1, last.1));
        queue.push_pair(
            (c0, c1),
            [row * width + a.0 as usize, second * width + b.0 as usize],
            [a.0, b.0],
            a.1.max(b.1),
        );
        row += 2;
    }
    queue.finish()
}

/// The work of one four-pixel step of a row pair: its span ends relative
/// to the step's pixels (as `nibbles` wants them) and where its pixels are.
#[derive(Clone, Copy)]
struct Step {
    lo: __m256i,
    hi: __m256i,
    at: [usize; 2],
}

/// Steps queued at most before they are scored.
const QUEUE: usize = 32;

/// Queued steps and the running sums of the scored ones.
struct Queue<'a, 's> {
    coverage: &'a [u16],
    weight: &'a [i16],
    /// Loads start at most here, so the four pixels read always exist.
    limit: usize,
    /// `steps[..len]` are written (the rest may not be: zeroing the queue
    /// for every stroke cost more than the queue saved).
    steps: &'s mut [MaybeUninit<Step>; QUEUE],
    len: usize,
    lanes: Lanes,
    /// Steps in `lanes` since they were last added into `sums`.
    pending: usize,
    sums: RowSums,
}

impl<'a, 's> Queue<'a, 's> {
    #[target_feature(enable = "avx2")]
    #[inline]
    fn new(
        coverage: &'a [u16],
        weight: &'a [i16],
        steps: &'s mut [MaybeUninit<Step>; QUEUE],
    ) -> Self {
        Self {
            coverage,
            weight,
            limit: coverage.len().min(weight.len()) - 4,
            steps,
            len: 0,
            lanes: Lanes::new(),
            pending: 0,
            sums: RowSums::default(),
        }
    }

    /// Queues `count` steps of a row pair with span ends `columns`, whose
    /// first pixels are `first` (column) at `at` (index). The first two
    /// steps are written unconditionally and the length advanced by at
    /// most two, so the common pair needs no branch.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn push_pair(
        &mut self,
        (c0, c1): (__m256i, __m256i),
        at: [usize; 2],
        first: [i32; 2],
        count: usize,
    ) {
        if self.len + 2 > QUEUE {
            self.score();
        }
        let origin = _mm256_set_m128i(_mm_set1_epi32(4 * first[1]), _mm_set1_epi32(4 * first[0]));
        let lo = _mm256_sub_epi32(c0, origin);
        let hi = _mm256_sub_epi32(_mm256_add_epi32(c1, _mm256_set1_epi32(1)), origin);
        let (lo, hi) = (_mm256_packs_epi32(lo, lo), _mm256_packs_epi32(hi, hi));
        let pixel_cols = _mm256_setr_epi16(0, 0, 0, 0, 4, 4, 4, 4, 0, 0, 0, 0, 4, 4, 4, 4);
        let mut step = Step {
            lo: _mm256_sub_epi16(lo, pixel_cols),
            hi: _mm256_sub_epi16(hi, pixel_cols),
            at,
        };
        let next = |step: &Step| Step {
            lo: _mm256_sub_epi16(step.lo, _mm256_set1_epi16(16)),
            hi: _mm256_sub_epi16(step.hi, _mm256_set1_epi16(16)),
            at: [step.at[0] + 4, step.at[1] + 4],
        };
        self.steps[self.len].write(step);
        step = next(&step);
        self.steps[self.len + 1].write(step);
        self.len += count.min(2);
        // Rows wider than eight pixels: shallow strokes and wide pens.
        for _ in 2..count {
            if self.len == QUEUE {
                self.score();
            }
            step = next(&step);
            self.steps[self.len].write(step);
            self.len += 1;
        }
    }

    /// Scores the queued steps.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn score(&mut self) {
        for step in &self.steps[..self.len] {
            // SAFETY: the first `len` steps are written.
            let step = unsafe { step.assume_init_ref() };
            score_step(
                self.coverage,
                self.weight,
                self.limit,
                step,
                &mut self.lanes,
            );
        }
        self.pending += self.len;
        self.len = 0;
        if self.pending >= STEPS_PER_FLUSH {
            std::mem::replace(&mut self.lanes, Lanes::new()).finish(&mut self.sums);
            self.pending = 0;
        }
    }

    #[target_feature(enable = "avx2")]
    #[inline]
    fn finish(&mut self) -> RowSums {
        self.score();
        self.lanes.finish(&mut self.sums);
        self.sums
    }
}

/// The stroke's constants, broadcast to both halves.
struct Geometry {
    lo: [(__m256, __m256); 2],
    hi: [(__m256, __m256); 2],
    centres: __m256,
    first_top: __m256,
    /// The end discs' centres `(4·x, y)`, relative to `a`.
    discs: [(__m256, __m256); 2],
    r2: __m256,
    fraction: __m256,
    min_rel: __m256,
    max_rel: __m256,
    base: __m256i,
    max_col: __m256i,
}

impl Geometry {
    #[target_feature(enable = "avx2")]
    #[inline]
    fn new(walk: &RowWalk) -> Self {
        let splat = |(c, s): (f32, f32)| (_mm256_set1_ps(c), _mm256_set1_ps(s));
        let capsule = walk.capsule;
        Self {
            lo: [splat(capsule.lo[0]), splat(capsule.lo[1])],
            hi: [splat(capsule.hi[0]), splat(capsule.hi[1])],
            centres: _mm256_setr_ps(0.125, 0.375, 0.625, 0.875, 0.125, 0.375, 0.625, 0.875),
            first_top: _mm256_set1_ps(walk.first_top()),
            discs: [
                (_mm256_set1_ps(0.0), _mm256_set1_ps(0.0)),
                (
                    _mm256_set1_ps(capsule.b.0 * 4.0),
                    _mm256_set1_ps(capsule.b.1),
                ),
            ],
            r2: _mm256_set1_ps(capsule.r2),
            fraction: _mm256_set1_ps(walk.fraction),
            min_rel: _mm256_set1_ps(walk.min_rel),
            max_rel: _mm256_set1_ps(walk.max_rel),
            base: _mm256_set1_epi32(walk.base),
            max_col: _mm256_set1_epi32(walk.max_col),
        }
    }

    /// The span ends of `rows[0]` (low half) and `rows[1]` (high half): as
    /// `Capsule::chords` and `RowWalk::spans`, operation for operation.
    /// The end discs are computed for both rows when either needs them, and
    /// kept only for the row that does.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn columns(&self, walk: &RowWalk, rows: [usize; 2]) -> (__m256i, __m256i) {
        // As `RowWalk::top`: the exact row offset plus the first row's top.
        let offset = _mm256_cvtepi32_ps(_mm256_set_m128i(
            _mm_set1_epi32((rows[1] - walk.rows.start()) as i32),
            _mm_set1_epi32((rows[0] - walk.rows.start()) as i32),
        ));
        let y = _mm256_add_ps(_mm256_add_ps(offset, self.first_top), self.centres);
        let line = |(c, s): (__m256, __m256)| _mm256_add_ps(c, _mm256_mul_ps(s, y));
        let x0 = _mm256_max_ps(line(self.lo[0]), line(self.lo[1]));
        let x1 = _mm256_min_ps(line(self.hi[0]), line(self.hi[1]));
        let body = _mm256_cmp_ps::<_CMP_LE_OQ>(x0, x1);
        let (inf, neg_inf) = (
            _mm256_set1_ps(f32::INFINITY),
            _mm256_set1_ps(f32::NEG_INFINITY),
        );
        let mut x0 = _mm256_blendv_ps(inf, x0, body);
        let mut x1 = _mm256_blendv_ps(neg_inf, x1, body);
        let caps = [walk.caps(rows[0]), walk.caps(rows[1])];
        if caps[0] || caps[1] {
            let (mut c0, mut c1) = (x0, x1);
            for (cx, cy) in self.discs {
                let dy = _mm256_sub_ps(y, cy);
                let h2 = _mm256_sub_ps(self.r2, _mm256_mul_ps(dy, dy));
                let h = _mm256_mul_ps(
                    _mm256_sqrt_ps(_mm256_max_ps(h2, _mm256_setzero_ps())),
                    _mm256_set1_ps(4.0),
                );
                let inside = _mm256_cmp_ps::<_CMP_GE_OQ>(h2, _mm256_setzero_ps());
                c0 = _mm256_min_ps(c0, _mm256_blendv_ps(inf, _mm256_sub_ps(cx, h), inside));
                c1 = _mm256_max_ps(c1, _mm256_blendv_ps(neg_inf, _mm256_add_ps(cx, h), inside));
            }
            let half = |on: bool| if on { -1 } else { 0 };
            let keep = _mm256_castsi256_ps(_mm256_set_m128i(
                _mm_set1_epi32(half(caps[1])),
                _mm_set1_epi32(half(caps[0])),
            ));
            x0 = _mm256_blendv_ps(x0, c0, keep);
            x1 = _mm256_blendv_ps(x1, c1, keep);
        }
        let clamp = |x: __m256| {
            _mm256_min_ps(
                _mm256_max_ps(_mm256_add_ps(x, self.fraction), self.min_rel),
                self.max_rel,
            )
        };
        let c0 = _mm256_add_epi32(self.base, _mm256_cvttps_epi32(_mm256_ceil_ps(clamp(x0))));
        let c1 = _mm256_add_epi32(self.base, _mm256_cvttps_epi32(_mm256_floor_ps(clamp(x1))));
        (
            _mm256_max_epi32(c0, _mm256_setzero_si256()),
            _mm256_min_epi32(c1, self.max_col),
        )
    }
}

/// The minimum of each half's four i32 lanes.
#[target_feature(enable = "avx2")]
#[inline]
fn per_half_min(v: __m256i) -> (i32, i32) {
    let v = _mm256_min_epi32(v, _mm256_shuffle_epi32::<0b01_00_11_10>(v));
    let v = _mm256_min_epi32(v, _mm256_shuffle_epi32::<0b10_11_00_01>(v));
    (_mm256_cvtsi256_si32(v), _mm256_extract_epi32::<4>(v))
}

/// The maximum of each half's four i32 lanes.
#[target_feature(enable = "avx2")]
#[inline]
fn per_half_max(v: __m256i) -> (i32, i32) {
    let v = _mm256_max_epi32(v, _mm256_shuffle_epi32::<0b01_00_11_10>(v));
    let v = _mm256_max_epi32(v, _mm256_shuffle_epi32::<0b10_11_00_01>(v));
    (_mm256_cvtsi256_si32(v), _mm256_extract_epi32::<4>(v))
}

/// Lane sums, reduced by [`Lanes::finish`].
#[derive(Clone, Copy)]
struct Lanes {
    error: __m256i,
    fresh: __m256i,
}

impl Lanes {
    #[target_feature(enable = "avx2")]
    #[inline]
    fn new() -> Self {
        Self {
            error: _mm256_setzero_si256(),
            fresh: _mm256_setzero_si256(),
        }
    }

    #[target_feature(enable = "avx2")]
    #[inline]
    fn finish(self, sums: &mut RowSums) {
        sums.error_div_255 += horizontal_sum(self.error);
        sums.fresh += horizontal_sum(self.fresh);
    }
}

/// The sum of eight i32 lanes, as i64.
#[target_feature(enable = "avx2")]
#[inline]
fn horizontal_sum(v: __m256i) -> i64 {
    let wide = _mm256_add_epi64(
        _mm256_cvtepi32_epi64(_mm256_castsi256_si128(v)),
        _mm256_cvtepi32_epi64(_mm256_extracti128_si256::<1>(v)),
    );
    let half = _mm_add_epi64(
        _mm256_castsi256_si128(wide),
        _mm256_extracti128_si256::<1>(wide),
    );
    _mm_cvtsi128_si64(_mm_add_epi64(half, _mm_unpackhi_epi64(half, half)))
}

/// Per-lane bit counts of sixteen u16 lanes (nibble lookup).
#[target_feature(enable = "avx2")]
#[inline]
fn popcount16(v: __m256i) -> __m256i {
    let table = _mm256_setr_epi8(
        0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4, 0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3,
        3, 4,
    );
    let low = _mm256_set1_epi8(0x0F);
    let bytes = _mm256_add_epi8(
        _mm256_shuffle_epi8(table, _mm256_and_si256(v, low)),
        _mm256_shuffle_epi8(table, _mm256_and_si256(_mm256_srli_epi16::<4>(v), low)),
    );
    _mm256_add_epi16(
        _mm256_and_si256(bytes, _mm256_set1_epi16(0x00FF)),
        _mm256_srli_epi16::<8>(bytes),
    )
}

/// Four bits per lane: sub-columns `lo..hi` of the lane's pixel, as
/// `capsule::nibble` computes.
#[target_feature(enable = "avx2")]
#[inline]
fn nibbles(lo: __m256i, hi: __m256i) -> __m256i {
    let low_bits = _mm256_setr_epi8(
        0, 1, 3, 7, 15, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 3, 7, 15, 0, 0, 0, 0, 0, 0, 0, 0, 0,
        0, 0,
    );
    let (zero, four) = (_mm256_setzero_si256(), _mm256_set1_epi16(4));
    let lo = _mm256_min_epi16(_mm256_max_epi16(lo, zero), four);
    let hi = _mm256_min_epi16(_mm256_max_epi16(hi, zero), four);
    _mm256_andnot_si256(
        _mm256_shuffle_epi8(low_bits, lo),
        _mm256_shuffle_epi8(low_bits, hi),
    )
}

/// One step: per half, the masks of four pixels from the span ends, the
/// newly covered sub-pixels against the canvas and the error change, as
/// `sse::score_row` does for one row.
#[target_feature(enable = "avx2")]
#[inline]
fn score_step(coverage: &[u16], weight: &[i16], limit: usize, step: &Step, lanes: &mut Lanes) {
    let next_pair = _mm256_set1_epi16(8);
    let places = _mm256_setr_epi16(
        1, 16, 256, 4096, 1, 16, 256, 4096, 1, 16, 256, 4096, 1, 16, 256, 4096,
    );
    let low_quads = _mm256_setr_epi64x(-1, 0, -1, 0);
    let (ones, full) = (_mm256_set1_epi16(1), _mm256_set1_epi16(255));
    let (lo_b, hi_b) = (
        _mm256_sub_epi16(step.lo, next_pair),
        _mm256_sub_epi16(step.hi, next_pair),
    );
    let pairs = _mm256_hadd_epi16(
        _mm256_mullo_epi16(nibbles(step.lo, step.hi), places),
        _mm256_mullo_epi16(nibbles(lo_b, hi_b), places),
    );
    // Per half, lanes 0..4: the masks of the step's four pixels.
    let mask = _mm256_and_si256(_mm256_hadd_epi16(pairs, pairs), low_quads);
    // A step past its row's end (the other row of the pair is longer) has
    // empty masks; clamping keeps its loads on pixels that exist.
    let (pa, pb) = (step.at[0].min(limit), step.at[1].min(limit));
    // SAFETY: `pa, pb ≤ limit`, so each load reads four elements that exist.
    let (old, base) = unsafe {
        let (cov, wt) = (coverage.as_ptr(), weight.as_ptr());
        (
            _mm256_set_m128i(
                _mm_loadl_epi64(cov.add(pb).cast()),
                _mm_loadl_epi64(cov.add(pa).cast()),
            ),
            _mm256_set_m128i(
                _mm_loadl_epi64(wt.add(pb).cast()),
                _mm_loadl_epi64(wt.add(pa).cast()),
            ),
        )
    };
    // g newly covered sub-pixels change the error by 255·g·(base + 255·g).
    let gained = popcount16(_mm256_andnot_si256(old, mask));
    let factor = _mm256_add_epi16(base, _mm256_mullo_epi16(gained, full));
    lanes.error = _mm256_add_epi32(lanes.error, _mm256_madd_epi16(gained, factor));
    lanes.fresh = _mm256_add_epi32(lanes.fresh, _mm256_madd_epi16(gained, ones));
}
