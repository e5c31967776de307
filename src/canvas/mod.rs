//! The ink canvas: accumulated pen strokes and the running error against the
//! target, with O(segment) scoring of candidate strokes.
//!
//! # Ink model
//! The pen is opaque with round caps: a stroke from `a` to `b` of radius `r`
//! inks the *capsule* of points within `r` of the segment. A pixel's darkness
//! is the fraction of its area covered by the **union** of all strokes so far,
//! measured on a 4 × 4 grid of sub-pixel centres. Crossing strokes do not
//! darken twice, and two thin strokes side by side in one pixel both count,
//! which is how ink behaves on paper and how resvg renders one stroked path.
//!
//! Each sub-pixel keeps a counter of the committed strokes that cover it, so
//! strokes can be erased exactly (the insert growth mode replaces `A→B` by
//! `A→P→B`). Each pixel also keeps a 16-bit coverage mask (bit = counter > 0),
//! which is all that scoring reads.
//!
//! # Scoring along the long axis
//! A stroke is rasterised row by row, and most of the cost is per row (the
//! chords of four sub-rows), so a steep stroke would pay for many rows of one
//! or two pixels. The canvas therefore keeps a second, transposed copy of
//! the masks, demand and weights, and walks every stroke along its longer axis: a
//! steep stroke is scored as a shallow one in the transposed frame. The
//! count of covered sub-pixels, and so the error, does not depend on the
//! frame; stamps are always returned in the upright frame.
//!
//! # Error
//! With darkness `D = c / 16` (c covered sub-pixels) and demand `T = t / 255`,
//! `(D − T)² = (255·c − 16·t)² / (16·255)²`, so the canvas keeps the error as
//! the exact integer `Σ (255·c − 16·t)²`. Incremental deltas therefore agree
//! with a full recompute bit for bit, and ties between candidates are exact.

use crate::target::Target;
mod capsule;
mod row_score;

use capsule::Capsule;
use kurbo::Point;
use row_score::{Kernel, RowSums};

/// Sub-pixels per pixel side.
pub const SUB: usize = 4;
/// Sub-pixels per pixel.
pub const SUB_PER_PIXEL: u32 = (SUB * SUB) as u32;
/// Divisor that turns the integer error into the squared error in \[0, 1\] units.
pub const ERROR_SCALE: f64 = (16.0 * 255.0) * (16.0 * 255.0);
/// Zeroed elements after the last pixel of every per-pixel array, so a SIMD
/// step (four pixels, after the last pixel at most three of them) may read
/// past a row's end.
const PADDING: usize = 8;

/// The pixels a stroke covers: `(pixel index, sub-pixel mask)` pairs, sorted by
/// pixel index, each pixel once. Bit `sy * 4 + sx` is sub-pixel column `sx`,
/// row `sy` of the pixel.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Stamp {
    cells: Vec<(u32, u16)>,
}

impl Stamp {
    /// An empty stamp, to be filled by [`InkCanvas::stamp_segment`].
    pub fn new() -> Self {
        Self::default()
    }

    #[cfg(any(test, feature = "internals"))]
    /// The covered pixels and their sub-pixel masks, sorted by pixel index.
    pub fn cells(&self) -> &[(u32, u16)] {
        &self.cells
    }

    /// Forgets all cells (a pen-up move lays no ink).
    pub fn clear(&mut self) {
        self.cells.clear();
    }

    /// Replaces `self` with the union of `a` and `b` (both sorted).
    pub fn set_union(&mut self, a: &Stamp, b: &Stamp) {
        self.cells.clear();
        let (mut i, mut j) = (0, 0);
        let (x, y) = (&a.cells, &b.cells);
        while i < x.len() && j < y.len() {
            match x[i].0.cmp(&y[j].0) {
                std::cmp::Ordering::Less => {
                    self.cells.push(x[i]);
                    i += 1;
                }
                std::cmp::Ordering::Greater => {
                    self.cells.push(y[j]);
                    j += 1;
                }
                std::cmp::Ordering::Equal => {
                    self.cells.push((x[i].0, x[i].1 | y[j].1));
                    i += 1;
                    j += 1;
                }
            }
        }
        self.cells.extend_from_slice(&x[i..]);
        self.cells.extend_from_slice(&y[j..]);
    }
}

/// The effect of a candidate stroke on the canvas.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Delta {
    /// Change of the integer error (negative = better).
    pub error: i64,
    /// Sub-pixels that would be newly inked.
    pub fresh: u32,
}

/// Accumulated ink on the working raster, with the exact running error.
#[derive(Clone, Debug)]
pub struct InkCanvas {
    width: usize,
    height: usize,
    /// Demand per pixel, 0..=255 (255 = full ink wanted), then `PADDING`
    /// zeros.
    demand: Vec<u8>,
    /// Covered sub-pixels per pixel (bit set = at least one stroke covers
    /// it), then `PADDING` zeros.
    coverage: Vec<u16>,
    /// `coverage` and `demand` transposed (pixel `(x, y)` at `x·height + y`,
    /// masks with sub-rows and sub-columns swapped), for steep strokes.
    coverage_t: Vec<u16>,
    demand_t: Vec<u8>,
    /// `510·c − 32·t` per pixel (`c` covered sub-pixels, `t` demand), then
    /// `PADDING` zeros, upright and transposed: the part of a pixel's error
    /// change that does not depend on the new ink, so that the SIMD scorers
    /// need one popcount per pixel and no demand (`row_score`).
    weight: Vec<i16>,
    weight_t: Vec<i16>,
    /// The stroke scorer for this raster and CPU.
    kernel: Kernel,
    /// Committed strokes covering each sub-pixel, `SUB_PER_PIXEL` per pixel,
    /// kept only once [`make_erasable`](Self::make_erasable) is called
    /// (empty before): a drawing that only adds ink never needs them, and
    /// at 32 bytes a pixel they were three quarters of the canvas, copied
    /// with every replica a run makes.
    counts: Vec<u16>,
    /// `Σ (255·c − 16·t)²` over all pixels.
    error: i64,
    /// `pixel_error[t][c]` = `(255·c − 16·t)²`.
    pixel_error: Box<[[i32; 17]; 256]>,
    /// `reachable[t][c]`: how much a pixel at coverage `c` can still lose by
    /// more ink, `pixel_error[t][c] − min over c' ≥ c of pixel_error[t][c']`.
    reachable: Box<[[i32; 17]; 256]>,
    /// Σ `reachable` per `UNMET_BLOCK`² block: where ink is still wanted.
    unmet: Vec<i64>,
    /// Σ `unmet`: all the error more ink can still win.
    unmet_total: i64,
    unmet_cols: usize,
    unmet_rows: usize,
}

/// Side of the blocks over which the unmet demand is summed, pixels.
pub const UNMET_BLOCK: usize = 8;

impl InkCanvas {
    /// A blank canvas for `target`.
    pub fn new(target: &Target) -> Self {
        Self::with_demand(target.width(), target.height(), target.demand().to_vec())
    }

    /// A blank canvas of `width` × `height` pixels that wants no ink: to
    /// lay strokes on and read their darkness back.
    pub fn blank(width: usize, height: usize) -> Self {
        Self::with_demand(width, height, vec![0; width * height])
    }

    fn with_demand(width: usize, height: usize, mut demand: Vec<u8>) -> Self {
        let mut pixel_error = Box::new([[0i32; 17]; 256]);
        for (t, row) in pixel_error.iter_mut().enumerate() {
            for (c, e) in row.iter_mut().enumerate() {
                let d = 255 * c as i32 - 16 * t as i32;
                *e = d * d;
            }
        }
        let mut reachable = Box::new([[0i32; 17]; 256]);
        for t in 0..256 {
            let mut best = i32::MAX;
            for c in (0..17).rev() {
                best = best.min(pixel_error[t][c]);
                reachable[t][c] = pixel_error[t][c] - best;
            }
        }
        let pixels = demand.len();
        let error = demand
            .iter()
            .map(|&t| pixel_error[t as usize][0] as i64)
            .sum();
        let unmet_cols = width.div_ceil(UNMET_BLOCK);
        let mut unmet = vec![0i64; unmet_cols * height.div_ceil(UNMET_BLOCK)];
        for (p, &t) in demand.iter().enumerate() {
            let block = (p / width / UNMET_BLOCK) * unmet_cols + (p % width) / UNMET_BLOCK;
            unmet[block] += reachable[t as usize][0] as i64;
        }
        let mut demand_t = vec![0; pixels + PADDING];
        for (p, &t) in demand.iter().enumerate() {
            demand_t[(p % width) * height + p / width] = t;
        }
        let blank_weight = |demand: &[u8]| -> Vec<i16> {
            let mut weight: Vec<i16> = demand.iter().map(|&t| pixel_weight(0, t)).collect();
            weight.resize(pixels + PADDING, 0);
            weight
        };
        let (weight, weight_t) = (blank_weight(&demand), blank_weight(&demand_t[..pixels]));
        demand.resize(pixels + PADDING, 0);
        Self {
            width,
            height,
            coverage: vec![0; pixels + PADDING],
            coverage_t: vec![0; pixels + PADDING],
            demand_t,
            weight,
            weight_t,
            counts: Vec::new(),
            kernel: Kernel::best(width.max(height)),
            demand,
            error,
            pixel_error,
            reachable,
            unmet_rows: unmet.len() / unmet_cols,
            unmet_total: unmet.iter().sum(),
            unmet,
            unmet_cols,
        }
    }

    /// The error still to be won by more ink in the 3 × 3 blocks of
    /// `UNMET_BLOCK` pixels around `p`: what a path standing at `p` could
    /// gain next. O(1).
    pub fn unmet_near(&self, p: Point) -> i64 {
        let rows = self.unmet_rows;
        let bx = ((p.x.max(0.0) as usize) / UNMET_BLOCK).min(self.unmet_cols - 1);
        let by = ((p.y.max(0.0) as usize) / UNMET_BLOCK).min(rows - 1);
        let mut sum = 0;
        for y in by.saturating_sub(1)..=(by + 1).min(rows - 1) {
            for x in bx.saturating_sub(1)..=(bx + 1).min(self.unmet_cols - 1) {
                sum += self.unmet[y * self.unmet_cols + x];
            }
        }
        sum
    }

    /// All the error more ink can still win, over the whole raster. O(1).
    pub fn unmet_total(&self) -> i64 {
        self.unmet_total
    }

    /// The demand still unmet at `p` (0..=255, the demand's scale): how
    /// much darker the pixel under `p` wants to be. 0 off the raster.
    pub fn unmet_at(&self, p: Point) -> u8 {
        if !(p.x >= 0.0 && p.y >= 0.0) {
            return 0;
        }
        let (x, y) = (p.x as usize, p.y as usize);
        if x >= self.width || y >= self.height {
            return 0;
        }
        let i = y * self.width + x;
        let laid = self.coverage[i].count_ones() * 255 / SUB_PER_PIXEL;
        (self.demand[i] as u32).saturating_sub(laid) as u8
    }

    /// Width of the working raster, pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height of the working raster, pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The exact integer error `Σ (255·c − 16·t)²`.
    pub fn error(&self) -> i64 {
        self.error
    }

    fn pixels(&self) -> usize {
        self.width * self.height
    }

    /// Darkness in \[0, 1\] of each block of `k` × `k` pixels, row-major:
    /// a canvas laid `k` times finer than the raster it is read back onto.
    pub fn darkness_pooled(&self, k: usize) -> Vec<f32> {
        let (w, h) = (self.width / k, self.height / k);
        let samples = (SUB_PER_PIXEL as usize * k * k) as f32;
        let mut out = Vec::with_capacity(w * h);
        for y in 0..h {
            for x in 0..w {
                let covered: u32 = (k * y..k * (y + 1))
                    .flat_map(|fy| {
                        &self.coverage[fy * self.width + k * x..fy * self.width + k * (x + 1)]
                    })
                    .map(|m| m.count_ones())
                    .sum();
                out.push(covered as f32 / samples);
            }
        }
        out
    }

    /// Darkness per pixel in \[0, 1\], row-major.
    pub fn darkness(&self) -> Vec<f32> {
        self.coverage[..self.pixels()]
            .iter()
            .map(|m| m.count_ones() as f32 / SUB_PER_PIXEL as f32)
            .collect()
    }

    /// Fills `stamp` with the sub-pixels covered by a round-capped stroke of
    /// radius `radius` from `a` to `b` (working pixels). Work is proportional
    /// to the stroke's pixel count.
    pub fn stamp_segment(&self, a: Point, b: Point, radius: f64, stamp: &mut Stamp) {
        stamp.cells.clear();
        let frame = self.frame(a, b);
        Capsule::new(frame.a, frame.b, radius).for_each_row(frame.width, frame.height, |spans| {
            for px in spans.first..=spans.last {
                let mask = spans.mask(px);
                if mask != 0 {
                    stamp.cells.push(if frame.transposed {
                        (
                            (px as usize * self.width + spans.row) as u32,
                            transpose(mask),
                        )
                    } else {
                        ((spans.row * self.width + px as usize) as u32, mask)
                    });
                }
            }
        });
        if frame.transposed {
            stamp.cells.sort_unstable_by_key(|c| c.0);
        }
    }

    /// The frame in which the stroke `a → b` has at most as many rows as
    /// columns, with the stroke's ends in that frame.
    #[inline]
    fn frame(&self, a: Point, b: Point) -> Frame<'_> {
        if (b.y - a.y).abs() > (b.x - a.x).abs() {
            Frame {
                coverage: &self.coverage_t,
                demand: &self.demand_t,
                weight: &self.weight_t,
                width: self.height,
                height: self.width,
                a: Point::new(a.y, a.x),
                b: Point::new(b.y, b.x),
                transposed: true,
            }
        } else {
            Frame {
                coverage: &self.coverage,
                demand: &self.demand,
                weight: &self.weight,
                width: self.width,
                height: self.height,
                a,
                b,
                transposed: false,
            }
        }
    }

    /// What committing the stroke `a → b` of radius `radius` would change:
    /// [`delta`](Self::delta) of its stamp, without building the stamp. This
    /// is the optimiser's hot path.
    pub fn score_segment(&self, a: Point, b: Point, radius: f64) -> Delta {
        self.score_segment_with(self.kernel, a, b, radius)
    }

    fn score_segment_with(&self, kernel: Kernel, a: Point, b: Point, radius: f64) -> Delta {
        let frame = self.frame(a, b);
        let capsule = Capsule::new(frame.a, frame.b, radius);
        let Some(walk) = capsule::RowWalk::new(&capsule, frame.width, frame.height) else {
            return Delta::default();
        };
        let (coverage, demand, width) = (frame.coverage, frame.demand, frame.width);
        Delta::of_sums(match kernel {
            Kernel::Scalar => {
                let mut sums = RowSums::default();
                walk.for_each_row(|spans| {
                    row_score::scalar(coverage, demand, width, spans, &mut sums)
                });
                sums
            }
            #[cfg(all(target_arch = "x86_64", target_feature = "sse4.1"))]
            Kernel::Sse41 => row_score::sse::stroke(&walk, coverage, frame.weight, width),
            // SAFETY: `Kernel::available` offers AVX2 only when the CPU has it.
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => unsafe {
                row_score::avx2::stroke(&walk, coverage, frame.weight, width)
            },
        })
    }

    #[cfg(any(test, feature = "internals"))]
    #[inline]
    fn accumulate(&self, delta: &mut Delta, p: u32, mask: u16) {
        let old = self.coverage[p as usize];
        let fresh = mask & !old;
        if fresh != 0 {
            let row = &self.pixel_error[self.demand[p as usize] as usize];
            let c0 = old.count_ones() as usize;
            let c1 = c0 + fresh.count_ones() as usize;
            delta.error += (row[c1] - row[c0]) as i64;
            delta.fresh += fresh.count_ones();
        }
    }

    #[cfg(any(test, feature = "internals"))]
    /// What committing `stamp` would change.
    pub fn delta(&self, stamp: &Stamp) -> Delta {
        let mut delta = Delta::default();
        for &(p, mask) in &stamp.cells {
            self.accumulate(&mut delta, p, mask);
        }
        delta
    }

    /// Starts counting the strokes over each sub-pixel, so that strokes
    /// committed from now on can be [erased](Self::erase). Ink already on
    /// the canvas counts once per covered sub-pixel: it is never erased, so
    /// only whether it is there matters.
    pub fn make_erasable(&mut self) {
        if self.is_erasable() {
            return;
        }
        self.counts = vec![0; self.pixels() * SUB_PER_PIXEL as usize];
        for p in 0..self.pixels() {
            let mask = self.coverage[p];
            for (b, count) in self.pixel_counts(p as u32).iter_mut().enumerate() {
                *count = mask >> b & 1;
            }
        }
    }

    /// Whether strokes can be [erased](Self::erase): [`make_erasable`](Self::make_erasable)
    /// has been called.
    pub fn is_erasable(&self) -> bool {
        !self.counts.is_empty()
    }

    /// What erasing the committed stroke `old` and committing `new` instead
    /// would change, without touching the canvas. Needs
    /// [`make_erasable`](Self::make_erasable) before `old` was committed.
    pub fn delta_replace(&self, old: &Stamp, new: &Stamp) -> Delta {
        assert!(self.is_erasable(), "delta_replace needs make_erasable");
        let mut delta = Delta::default();
        let (x, y) = (&old.cells, &new.cells);
        let (mut i, mut j) = (0, 0);
        while i < x.len() || j < y.len() {
            let (p, erased, added) = match (x.get(i), y.get(j)) {
                (Some(&(pa, ma)), Some(&(pb, mb))) if pa == pb => {
                    i += 1;
                    j += 1;
                    (pa, ma, mb)
                }
                (Some(&(pa, ma)), Some(&(pb, _))) if pa < pb => {
                    i += 1;
                    (pa, ma, 0)
                }
                (Some(&(pa, ma)), None) => {
                    i += 1;
                    (pa, ma, 0)
                }
                (_, Some(&(pb, mb))) => {
                    j += 1;
                    (pb, 0, mb)
                }
                (None, None) => unreachable!("loop condition"),
            };
            let cov = self.coverage[p as usize];
            let mut lost = 0u16;
            let counts = &self.counts[p as usize * SUB_PER_PIXEL as usize..];
            let mut bits = erased;
            while bits != 0 {
                let b = bits.trailing_zeros() as usize;
                if counts[b] == 1 {
                    lost |= 1 << b;
                }
                bits &= bits - 1;
            }
            let after = (cov & !lost) | added;
            if after != cov {
                let row = &self.pixel_error[self.demand[p as usize] as usize];
                delta.error +=
                    (row[after.count_ones() as usize] - row[cov.count_ones() as usize]) as i64;
                delta.fresh += (after & !cov).count_ones();
            }
        }
        delta
    }

    /// Adds the stroke's ink to the canvas.
    pub fn commit(&mut self, stamp: &Stamp) {
        let erasable = self.is_erasable();
        for &(p, mask) in &stamp.cells {
            if erasable {
                // All sixteen counters, branch-free: the compiler makes this
                // a few vector instructions, where a loop over the set bits
                // took a dependent step per bit.
                for (b, count) in self.pixel_counts(p).iter_mut().enumerate() {
                    *count = count.saturating_add(mask >> b & 1);
                }
            }
            let old = self.coverage[p as usize];
            self.set_coverage(p as usize, old | mask);
        }
    }

    /// The sub-pixel counters of pixel `p`.
    fn pixel_counts(&mut self, p: u32) -> &mut [u16; SUB_PER_PIXEL as usize] {
        let start = p as usize * SUB_PER_PIXEL as usize;
        (&mut self.counts[start..start + SUB_PER_PIXEL as usize])
            .try_into()
            .expect("sixteen counters a pixel")
    }

    /// Removes a stroke's ink from the canvas; the stroke must have been
    /// committed after [`make_erasable`](Self::make_erasable).
    pub fn erase(&mut self, stamp: &Stamp) {
        assert!(self.is_erasable(), "erase needs make_erasable");
        for &(p, mask) in &stamp.cells {
            let counts = self.pixel_counts(p);
            // Branch-free, as in `commit`: the sub-pixels whose last stroke
            // this was lose their ink.
            let mut lost = 0u16;
            for (b, count) in counts.iter_mut().enumerate() {
                let bit = mask >> b & 1;
                debug_assert!(*count >= bit, "erasing ink that was never committed");
                *count = count.saturating_sub(bit);
                lost |= (bit & u16::from(*count == 0)) << b;
            }
            let old = self.coverage[p as usize];
            self.set_coverage(p as usize, old & !lost);
        }
    }

    #[cfg(any(test, feature = "internals"))]
    /// Full-frame reference (the oracle for tests and benchmarks): the error
    /// the canvas would have with `stamp` committed, recomputed over every
    /// pixel. O(image) — never use it to score candidates.
    pub fn full_frame_error_with(&self, stamp: &Stamp) -> i64 {
        let mut coverage = self.coverage.clone();
        for &(p, mask) in &stamp.cells {
            coverage[p as usize] |= mask;
        }
        coverage[..self.pixels()]
            .iter()
            .zip(&self.demand)
            .map(|(m, &t)| self.pixel_error[t as usize][m.count_ones() as usize] as i64)
            .sum()
    }

    fn set_coverage(&mut self, p: usize, new: u16) {
        let old = self.coverage[p];
        if old != new {
            let t = self.demand[p] as usize;
            let (c0, c1) = (old.count_ones() as usize, new.count_ones() as usize);
            self.error += (self.pixel_error[t][c1] - self.pixel_error[t][c0]) as i64;
            let block =
                (p / self.width / UNMET_BLOCK) * self.unmet_cols + (p % self.width) / UNMET_BLOCK;
            let won = (self.reachable[t][c1] - self.reachable[t][c0]) as i64;
            self.unmet[block] += won;
            self.unmet_total += won;
            self.coverage[p] = new;
            let q = (p % self.width) * self.height + p / self.width;
            self.coverage_t[q] = transpose(new);
            self.weight[p] = pixel_weight(c1 as u32, t as u8);
            self.weight_t[q] = self.weight[p];
        }
    }
}

/// `510·c − 32·t`, in `[−8160, 8160]`: with `g` newly covered sub-pixels a
/// pixel's error changes by `255·g·(weight + 255·g)`.
fn pixel_weight(covered: u32, demand: u8) -> i16 {
    (510 * covered as i32 - 32 * demand as i32) as i16
}

/// A view of the canvas in which a stroke is walked along its long axis.
struct Frame<'a> {
    coverage: &'a [u16],
    demand: &'a [u8],
    /// Read by the SIMD kernels only.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    weight: &'a [i16],
    width: usize,
    height: usize,
    a: Point,
    b: Point,
    transposed: bool,
}

/// A 4 × 4 sub-pixel mask with rows and columns swapped (bit `sy·4 + sx`
/// moves to `sx·4 + sy`): two rounds of swapping bit blocks across the
/// diagonal.
#[inline]
fn transpose(mask: u16) -> u16 {
    let mut m = mask;
    let t = (m ^ (m >> 3)) & 0x0A0A;
    m ^= t ^ (t << 3);
    let t = (m ^ (m >> 6)) & 0x00CC;
    m ^ t ^ (t << 6)
}

impl Delta {
    /// A stroke's row sums as its change of the error and fresh sub-pixels.
    fn of_sums(sums: RowSums) -> Self {
        Self {
            error: 255 * sums.error_div_255,
            fresh: sums.fresh as u32,
        }
    }
}

/// MSE in \[0, 1\] units from the canvas's integer error over `pixels` pixels.
pub fn mse_from_error(error: i64, pixels: usize) -> f64 {
    error as f64 / ERROR_SCALE / pixels.max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use kurbo::ParamCurveNearest;
    use rand::{RngExt, SeedableRng, rngs::Xoshiro256PlusPlus};

    fn random_target(w: usize, h: usize, seed: u64) -> Target {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let demand = (0..w * h).map(|_| rng.random::<u8>()).collect();
        Target::from_demand(w, h, demand)
    }

    fn full_error(c: &InkCanvas) -> i64 {
        c.full_frame_error_with(&Stamp::new())
    }

    /// Brute-force coverage: every sub-pixel centre tested against the capsule.
    fn brute_stamp(c: &InkCanvas, a: Point, b: Point, r: f64) -> Stamp {
        let mut cells = Vec::new();
        for py in 0..c.height {
            for px in 0..c.width {
                let mut mask = 0u16;
                for sy in 0..SUB {
                    for sx in 0..SUB {
                        let p = Point::new(
                            px as f64 + (sx as f64 + 0.5) / SUB as f64,
                            py as f64 + (sy as f64 + 0.5) / SUB as f64,
                        );
                        let near = kurbo::Line::new(a, b).nearest(p, 1e-12);
                        if near.distance_sq <= r * r {
                            mask |= 1 << (sy * SUB + sx);
                        }
                    }
                }
                if mask != 0 {
                    cells.push(((py * c.width + px) as u32, mask));
                }
            }
        }
        Stamp { cells }
    }

    #[test]
    fn fused_scorer_equals_scalar_reference_on_long_and_wide_strokes() {
        // Long strokes (many rows without caps), wide pens (rows of many
        // pixel steps), strokes off the raster, on a canvas with ink.
        let target = random_target(97, 61, 5);
        let mut canvas = InkCanvas::new(&target);
        let kernels = Kernel::available(97);
        assert!(
            kernels.len() > 1 || !cfg!(target_arch = "x86_64"),
            "{kernels:?}"
        );
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(6);
        let mut stamp = Stamp::new();
        let point = |rng: &mut Xoshiro256PlusPlus| {
            Point::new(
                rng.random_range(-10.0..107.0),
                rng.random_range(-10.0..71.0),
            )
        };
        for step in 0..4000 {
            let (a, b) = (point(&mut rng), point(&mut rng));
            let r = if rng.random_bool(0.7) {
                rng.random_range(0.1..1.5)
            } else {
                rng.random_range(1.5..12.0)
            };
            let fused = canvas.score_segment(a, b, r);
            for &kernel in &kernels {
                let other = canvas.score_segment_with(kernel, a, b, r);
                assert_eq!(fused, other, "{kernel:?}, step {step}");
            }
            canvas.stamp_segment(a, b, r, &mut stamp);
            assert_eq!(fused, canvas.delta(&stamp), "step {step}");
            if step % 10 == 0 {
                canvas.commit(&stamp);
            }
        }
        assert!(
            canvas.darkness().iter().any(|&d| d > 0.0),
            "strokes were committed"
        );
    }

    #[test]
    fn transpose_swaps_sub_rows_and_columns() {
        for sy in 0..SUB {
            for sx in 0..SUB {
                assert_eq!(transpose(1 << (sy * SUB + sx)), 1 << (sx * SUB + sy));
            }
        }
        for m in [0u16, 0xFFFF, 0x1234, 0x8001, 0x0F0F] {
            assert_eq!(transpose(transpose(m)), m);
            assert_eq!(transpose(m).count_ones(), m.count_ones());
        }
    }

    #[test]
    fn stamp_matches_brute_force_capsule() {
        let target = random_target(23, 17, 1);
        let canvas = InkCanvas::new(&target);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let mut stamp = Stamp::new();
        let mut mismatched_bits = 0u32;
        let mut total_bits = 0u32;
        for _ in 0..400 {
            let a = Point::new(rng.random_range(-2.0..25.0), rng.random_range(-2.0..19.0));
            let b = if rng.random_bool(0.1) {
                a
            } else {
                Point::new(rng.random_range(-2.0..25.0), rng.random_range(-2.0..19.0))
            };
            let r = rng.random_range(0.05..3.0);
            canvas.stamp_segment(a, b, r, &mut stamp);
            let brute = brute_stamp(&canvas, a, b, r);
            // Sub-pixel centres exactly on the boundary may round either way.
            let mut union = Stamp::new();
            union.set_union(&stamp, &brute);
            for &(p, m) in union.cells() {
                let mine = stamp.cells.iter().find(|c| c.0 == p).map_or(0, |c| c.1);
                let theirs = brute.cells.iter().find(|c| c.0 == p).map_or(0, |c| c.1);
                mismatched_bits += (mine ^ theirs).count_ones();
                total_bits += m.count_ones();
            }
        }
        assert!(
            total_bits > 10_000,
            "strokes too small to test: {total_bits}"
        );
        assert!(
            mismatched_bits * 10_000 <= total_bits,
            "{mismatched_bits} of {total_bits} sub-pixels disagree with the brute-force capsule"
        );
    }

    #[test]
    fn incremental_error_equals_full_recompute() {
        let target = random_target(40, 31, 3);
        let mut canvas = InkCanvas::new(&target);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        let random_stroke = |canvas: &InkCanvas, rng: &mut Xoshiro256PlusPlus| {
            let a = Point::new(rng.random_range(-1.0..41.0), rng.random_range(-1.0..32.0));
            let b = Point::new(
                a.x + rng.random_range(-12.0..12.0),
                a.y + rng.random_range(-12.0..12.0),
            );
            let r = rng.random_range(0.1..2.5);
            let mut stamp = Stamp::new();
            canvas.stamp_segment(a, b, r, &mut stamp);
            (a, b, r, stamp)
        };
        // Permanent ink from before the canvas counts strokes (an earlier
        // layer): erasing later strokes over it must leave it.
        for _ in 0..20 {
            let (.., stamp) = random_stroke(&canvas, &mut rng);
            canvas.commit(&stamp);
        }
        let permanent = canvas.clone();
        assert!(!canvas.is_erasable());
        canvas.make_erasable();
        let mut committed: Vec<Stamp> = Vec::new();
        for step in 0..3000 {
            let (a, b, r, stamp) = random_stroke(&canvas, &mut rng);
            let before = canvas.error();
            if !committed.is_empty() && rng.random_bool(0.3) {
                // Score a replacement without touching the canvas, then do it.
                let k = rng.random_range(0..committed.len());
                let predicted = canvas.delta_replace(&committed[k], &stamp).error;
                let old = std::mem::replace(&mut committed[k], stamp);
                canvas.erase(&old);
                canvas.commit(&committed[k]);
                assert_eq!(canvas.error() - before, predicted, "replace, step {step}");
            } else if !committed.is_empty() && rng.random_bool(0.2) {
                let old = committed.swap_remove(rng.random_range(0..committed.len()));
                canvas.erase(&old);
            } else {
                // Every stroke scorer (scalar and SIMD) and the stamp's
                // delta agree exactly.
                for kernel in Kernel::available(40) {
                    let score = canvas.score_segment_with(kernel, a, b, r);
                    assert_eq!(score, canvas.delta(&stamp), "{kernel:?}, step {step}");
                }
                let predicted = canvas.delta(&stamp).error;
                assert_eq!(canvas.full_frame_error_with(&stamp) - before, predicted);
                canvas.commit(&stamp);
                committed.push(stamp);
                assert_eq!(canvas.error() - before, predicted, "append, step {step}");
            }
            assert_eq!(
                canvas.error(),
                full_error(&canvas),
                "running error, step {step}"
            );
        }
        for s in committed.drain(..) {
            canvas.erase(&s);
        }
        assert_eq!(canvas.error(), permanent.error());
        assert_eq!(canvas.coverage, permanent.coverage);
        assert_eq!(canvas.coverage_t, permanent.coverage_t);
        assert!(permanent.coverage.iter().any(|&m| m != 0));
    }
}
