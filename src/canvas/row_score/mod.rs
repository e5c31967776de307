//! The error change of one pixel row of a candidate stroke: the inner loop
//! of the whole optimiser (about 200 000 strokes of some 20 rows each per
//! default run).
//!
//! Per pixel the work is: the 16-bit sub-pixel mask from the row's four
//! sub-column spans, the newly covered sub-pixels against the canvas, and
//! the exact integer error change
//! `(255·c₁ − 16·t)² − (255·c₀ − 16·t)² = 255·(c₁ − c₀)·(255·(c₁ + c₀) − 32·t)`
//! for coverage counts `c₀ → c₁` and demand `t`. The SIMD versions walk a
//! whole stroke: the chords of a row's four sub-rows are one f32 vector, and
//! the masks of four pixels come from two vectors of (pixel, sub-row) lanes,
//! with no branches inside a row (rows of a thin stroke along its long axis
//! are two to five pixels wide); AVX2 does two rows at once. The scalar
//! version is the reference they are tested against bit for bit, and the
//! fallback on other targets. No crate does this: it is specific to the
//! union ink model.

use super::capsule::RowSpans;

/// Running sums of a stroke's effect: `Σ (c₁ − c₀)·(255·(c₁ + c₀) − 32·t)`
/// (the error change ÷ 255) and the newly covered sub-pixels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RowSums {
    pub error_div_255: i64,
    pub fresh: i64,
}

/// The reference: one pixel at a time.
#[inline(always)]
pub fn scalar(coverage: &[u16], demand: &[u8], width: usize, spans: &RowSpans, sums: &mut RowSums) {
    let base = spans.row * width;
    for px in spans.first..=spans.last {
        let p = base + px as usize;
        let old = coverage[p];
        let new = old | spans.mask(px);
        let (c0, c1) = (old.count_ones() as i64, new.count_ones() as i64);
        sums.error_div_255 += (c1 - c0) * (255 * (c1 + c0) - 32 * demand[p] as i64);
        sums.fresh += c1 - c0;
    }
}

#[cfg(target_arch = "x86_64")]
pub mod avx2;
#[cfg(all(target_arch = "x86_64", target_feature = "sse4.1"))]
pub mod sse;

/// The stroke scorers, fastest last. Each gives exactly the reference's
/// sums; [`Kernel::best`] picks one per canvas.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// [`scalar`], one pixel at a time: any target, any raster size.
    Scalar,
    /// [`sse::stroke`], one row at a time (x86-64-v2 builds).
    #[cfg(all(target_arch = "x86_64", target_feature = "sse4.1"))]
    Sse41,
    /// [`avx2::stroke`], two rows at a time, when the CPU has AVX2.
    #[cfg(target_arch = "x86_64")]
    Avx2,
}

impl Kernel {
    /// Every kernel this build and CPU can run, for `width · 4` sub-columns
    /// a row (the SIMD kernels need them to fit in i16).
    pub fn available(width: usize) -> Vec<Kernel> {
        let mut kernels = vec![Kernel::Scalar];
        if width * super::SUB < i16::MAX as usize {
            let simd: Vec<Option<Kernel>> = vec![
                #[cfg(all(target_arch = "x86_64", target_feature = "sse4.1"))]
                Some(Kernel::Sse41),
                #[cfg(target_arch = "x86_64")]
                std::arch::is_x86_feature_detected!("avx2").then_some(Kernel::Avx2),
            ];
            kernels.extend(simd.into_iter().flatten());
        }
        kernels
    }

    /// The fastest available kernel.
    pub fn best(width: usize) -> Kernel {
        *Self::available(width).last().expect("the scalar kernel")
    }
}
