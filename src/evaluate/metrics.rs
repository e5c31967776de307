//! Quality measures of a drawing against its target, with the project's
//! fixed definitions (QUALITY.md, "Definitions"). All but one work on the
//! working raster: the drawing's darkness `D` in \[0, 1\] against the LoG
//! magnitude `M` (and the target's demand `T` for MSE, PSNR and SSIM); long
//! strokes are measured on the paths.
//!
//! The measures that follow the eye are coverage (how much of the subject is
//! drawn), precision (how much of the ink is on it), knots (ink piled into
//! solid black) and long strokes (straight bundles across the page), judged
//! together at a stated ink mass. None is a goal on its own: SSIM against an
//! edge map rewards an empty page, and edge F1 on the strongest 5 % of `M`
//! rewards filling the strongest texture solid black (the defaults tuned to
//! it drew knots every judge rejected). They are guards beside looking at
//! the drawing and a blind panel.

use crate::document::Document;
use crate::separate::{Rgb, delta_e, lab_of};
use crate::target::Target;
use kurbo::Affine;
use serde::Serialize;

/// The share of `M`'s pixels that make the subject: the top 15 %.
pub const SUBJECT_PERCENTILE: f64 = 0.85;
/// Distance (working pixels) within which ink counts as on the subject.
pub const NEAR_PX: f64 = 2.0;
/// Darkness above which a pixel counts as inked, for coverage.
pub const INKED: f32 = 0.05;
/// Darkness from which a cell counts as a knot.
pub const KNOT: f32 = 0.75;
/// How many pen widths a knot's cell is across: one clean pass of the pen
/// darkens it by 0.3, so a cell three-quarters black holds about two and a
/// half passes. The default pen (0.3 mm) on the default raster (1 mm
/// pixels) has cells of one pixel; a pen that fills its pixels (0.3 mm on
/// the 0.25 mm pixels of `--resolution 1024`, a 0.5 mm pen on an A4 page)
/// is judged on cells of several.
pub const KNOT_CELL_PENS: f64 = 10.0 / 3.0;
/// The long side, in cells, of the raster knots are judged on when the
/// pen is not known (a PNG): the default working raster's.
pub const KNOT_RASTER: usize = 256;
/// A stroke longer than this fraction of the drawing's long side is long.
pub const LONG_STROKE: f64 = 0.10;
/// A piece of a curve is straight when it keeps within this fraction of
/// the drawing's long side of its chord (0.5 mm on the default 256 mm page,
/// half a working pixel).
pub const STRAIGHT_WITHIN: f64 = 0.002;

/// How far apart the eye reads tone, as a fraction of the drawing's long
/// side: the Gaussian both darknesses are blurred by before [`tone`]
/// compares them (about 5 mm on a 256-mm page).
pub const TONE_BLUR: f64 = 0.02;
/// The photo's darkness, blurred as for [`tone`], below which a dark cell
/// is a blot ([`blots`]): a light part of the photo.
pub const BLOT_LIGHT: f32 = 0.5;

/// Everything `eval` and the summaries report about one drawing.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Quality {
    /// The fraction of the subject's pixels (the top 15 % of `M`) within
    /// 2 px of ink.
    pub coverage: f64,
    /// The fraction of the subject's edges (the top 15 % of the image's
    /// gradient at twice the LoG's σ) within 2 px of ink: coverage of the
    /// outlines rather than of the finest texture.
    pub edge_coverage: f64,
    /// The fraction of the ink mass within 2 px of the subject's pixels.
    pub precision: f64,
    /// The fraction of the ink mass in cells ([`knot_cell`]: 10/3 pen
    /// widths across) darker than 0.75; in a drawing of several pen
    /// colours, each colour's ink judged alone ([`KnotsByColour`]).
    pub knots: f64,
    /// The fraction of the pen-down length in strokes longer than 10 % of
    /// the drawing's long side; `None` without paths (a PNG).
    pub long_strokes: Option<f64>,
    /// How well the drawing's light and dark follow the photo's: the
    /// correlation of the drawing's darkness with the photo's, both
    /// blurred as the eye reads tone ([`tone`]); 0 for an outline drawing
    /// that ignores the photo's dark masses, near 1 for shading that
    /// follows them.
    pub tone: f64,
    /// The fraction of the ink piled into knots where the photo is light
    /// ([`blots`]): a soaked blot on a small bright spot.
    pub blots: f64,
    /// How far the drawing's colours are from the photo's: the mean
    /// CIEDE2000 difference of the two, both blurred by [`TONE_BLUR`] of
    /// the long side (the colours of the pens' lines mixed as the eye mixes
    /// them from a step back; [`Judge::colour`]); `None` where it was not
    /// measured (the optimiser's own canvas, which knows no colour).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub colour: Option<f64>,
    /// The same difference for blank paper, which `colour` is read
    /// against: a drawing that draws the photo's colours is well under it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub paper_colour: Option<f64>,
    /// Ink mass: the mean darkness.
    pub ink: f64,
    /// Mean squared difference of the darkness against the demand.
    pub mse: f64,
    /// PSNR from `mse`, dB; infinite for a perfect match.
    pub psnr: f64,
    /// Mean SSIM of the darkness against the demand (paper white = 1).
    pub ssim: f64,
    /// Edge scores at r = 1 px.
    pub edge_r1: EdgeScore,
    /// Edge scores at r = 2 px.
    pub edge_r2: EdgeScore,
}

/// Edge precision, recall and F1 at one radius.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EdgeScore {
    /// The fraction of the ink mass within the radius of an edge pixel (`M`
    /// in its top 5 %).
    pub precision: f64,
    /// The fraction of the edge pixels' weight (`M`) within the radius of ink.
    pub recall: f64,
    /// Harmonic mean of `precision` and `recall`.
    pub f1: f64,
}

/// Measures `darkness` (row-major, the target's size) against `target`;
/// long strokes are measured on `paths` when given: the document and the
/// frame that maps the target's raster onto its page (see [`long_strokes`]).
/// To measure several drawings of one target, make its [`Judge`] once.
pub fn quality(target: &Target, darkness: &[f32], paths: Option<(&Document, Affine)>) -> Quality {
    Judge::new(target).quality(darkness, paths)
}

/// What the measures need of one target, worked out once: its subject and
/// the pixels near it, its edges, the strong edges of edge F1 and the
/// target's side of SSIM. A drawing measured twice (the optimiser's
/// polyline and the fitted curves written) shares them, so only the work
/// that depends on the ink is done per drawing.
#[derive(Debug)]
pub struct Judge<'a> {
    target: &'a Target,
    demand: Vec<f32>,
    subject: Vec<bool>,
    near_subject: Vec<bool>,
    edges: Vec<bool>,
    strong: [StrongEdges; 2],
    ssim: SsimReference,
    /// The photo's darkness blurred as [`tone`] reads it.
    photo_tone: Vec<f32>,
    /// The photo's colours blurred as [`Judge::colour`] reads them, in
    /// CIELAB.
    photo_lab: Vec<lab::Lab>,
    /// Blank paper's [`Quality::paper_colour`].
    paper_colour: f64,
}

impl<'a> Judge<'a> {
    /// The judge of drawings of `target`.
    pub fn new(target: &'a Target) -> Self {
        let (w, h) = (target.width(), target.height());
        let demand = target.demand_unit();
        // SSIM's blurs of the target are about half of it: beside the rest.
        let ((ssim, photo_tone, photo_lab), (subject, near_subject, edges, strong)) = rayon::join(
            || {
                (
                    SsimReference::new(w, h, &demand),
                    tone_blurred(target.photo_darkness(), w, h),
                    colour_blurred(target.photo_colour(), w, h)
                        .into_iter()
                        .map(lab_of)
                        .collect::<Vec<_>>(),
                )
            },
            || {
                let subject = subject_pixels(target);
                let near_subject = dilate(&subject, w, h, NEAR_PX);
                let strong = [1.0, 2.0].map(|radius| StrongEdges::new(target, radius));
                (subject, near_subject, edge_pixels(target), strong)
            },
        );
        let white = lab_of([1.0; 3]);
        let paper_colour = mean_f64(photo_lab.iter().map(|&p| delta_e(p, white)));
        Self {
            target,
            demand,
            subject,
            near_subject,
            edges,
            strong,
            ssim,
            photo_tone,
            photo_lab,
            paper_colour,
        }
    }

    /// The mean colour difference ([`Quality::colour`]) of a drawing whose
    /// pens each lay `darkness` (row-major, the target's size) of their
    /// ink's colour (linear RGB), laid over one another subtractively
    /// (overlapping pens multiply), and blank paper's beside it.
    pub fn colour(&self, inks: &[(Rgb, &[f32])]) -> (f64, f64) {
        let (w, h) = (self.target.width(), self.target.height());
        let pens: Vec<Rgb> = inks.iter().map(|(ink, _)| *ink).collect();
        let colours: Vec<Rgb> = (0..w * h)
            .map(|i| crate::separate::mixed(&pens, inks.iter().map(|(_, d)| d[i].clamp(0.0, 1.0))))
            .collect();
        let drawn = colour_blurred(&colours, w, h);
        let distance = mean_f64(
            drawn
                .into_iter()
                .zip(&self.photo_lab)
                .map(|(c, &p)| delta_e(lab_of(c), p)),
        );
        (distance, self.paper_colour)
    }

    /// The target this judge measures drawings of.
    pub fn target(&self) -> &'a Target {
        self.target
    }

    /// Measures `darkness` (row-major, the target's size); long strokes on
    /// `paths` when given, as [`quality`] does.
    pub fn quality(&self, darkness: &[f32], paths: Option<(&Document, Affine)>) -> Quality {
        let (w, h) = (self.target.width(), self.target.height());
        assert_eq!(darkness.len(), w * h, "darkness must cover the raster");
        let mse = mse(&self.demand, darkness);
        // SSIM is half the work: beside the rest, on two threads when there
        // are two.
        let knot_cell = knot_cell(
            paths.and_then(|(doc, frame)| widest_pen_px(doc, frame)),
            w,
            h,
        );
        let ((ssim, tone, blots), ((coverage, edge_coverage), precision, [edge_r1, edge_r2])) =
            rayon::join(
                || {
                    let drawn_tone = tone_blurred(darkness, w, h);
                    (
                        self.ssim.score(darkness),
                        correlation(&drawn_tone, &self.photo_tone),
                        blots(darkness, &self.photo_tone, w, h, knot_cell),
                    )
                },
                || {
                    // One dilation of the ink for both coverages.
                    let near = near_ink(darkness, w, h);
                    (
                        (reached(&self.subject, &near), reached(&self.edges, &near)),
                        ink_within(&self.near_subject, darkness),
                        self.strong
                            .each_ref()
                            .map(|edges| edges.score(darkness, w, h)),
                    )
                },
            );
        Quality {
            coverage,
            edge_coverage,
            precision,
            knots: knots(darkness, w, h, knot_cell),
            long_strokes: paths
                .map(|(doc, frame)| long_strokes(doc, w.max(h) as f64 * frame_scale(frame))),
            tone,
            blots,
            colour: None,
            paper_colour: None,
            ink: mean(darkness),
            mse,
            psnr: psnr_from_mse(mse),
            ssim,
            edge_r1,
            edge_r2,
        }
    }
}

/// The subject: pixels with `M` at or above its 85th percentile (and
/// `M` > 0), unweighted, so thin contours count as much as dense texture.
pub fn subject_pixels(target: &Target) -> Vec<bool> {
    top_share(target.magnitude())
}

/// The pixels of `values` at or above their [`SUBJECT_PERCENTILE`] (and
/// above 0).
fn top_share(values: &[f32]) -> Vec<bool> {
    if values.is_empty() {
        return Vec::new();
    }
    let threshold = percentile(values, SUBJECT_PERCENTILE);
    values.iter().map(|&v| v > 0.0 && v >= threshold).collect()
}

/// The value at quantile `q` of `values` (the nearest rank), found by
/// selection: a sort of the whole raster cost more than the rest of the
/// measures together.
pub(crate) fn percentile(values: &[f32], q: f64) -> f32 {
    let mut copy = values.to_vec();
    let rank = ((copy.len() - 1) as f64 * q).round() as usize;
    *copy.select_nth_unstable_by(rank, f32::total_cmp).1
}

/// The fraction of `subject` within [`NEAR_PX`] of a pixel darker than
/// [`INKED`]: how much of the subject is drawn.
pub fn coverage(subject: &[bool], darkness: &[f32], w: usize, h: usize) -> f64 {
    reached(subject, &near_ink(darkness, w, h))
}

/// The fraction of `subject` in `near_ink`.
fn reached(subject: &[bool], near_ink: &[bool]) -> f64 {
    let total = subject.iter().filter(|&&s| s).count();
    let reached = subject
        .iter()
        .zip(near_ink)
        .filter(|&(&s, &n)| s && n)
        .count();
    ratio(reached as f64, total as f64)
}

/// The pixels within [`NEAR_PX`] of a pixel darker than [`INKED`].
fn near_ink(darkness: &[f32], w: usize, h: usize) -> Vec<bool> {
    let inked: Vec<bool> = darkness.iter().map(|&d| d > INKED).collect();
    dilate(&inked, w, h, NEAR_PX)
}

/// The pixels of `subject` farther than [`NEAR_PX`] from ink: what
/// [`coverage`] counts as not drawn, as a map to look at beside the drawing
/// (`examples/coverage_map.rs`).
pub fn missed(subject: &[bool], darkness: &[f32], w: usize, h: usize) -> Vec<bool> {
    subject
        .iter()
        .zip(&near_ink(darkness, w, h))
        .map(|(&s, &n)| s && !n)
        .collect()
}

/// The fraction of the subject's edges within [`NEAR_PX`] of ink, the edges
/// being the pixels with the image's gradient magnitude at twice the LoG's
/// σ at or above its 85th percentile (and above 0).
///
/// Why beside [`coverage`]: the top 15 % of |LoG| at σ = 1 counts the finest
/// texture (a flower's veins, lichen on a branch) as much as an outline, so
/// a dense mesh that crosses the texture scores above a drawing that traces
/// every outline, and the blind panels preferred the latter on every such
/// photograph (QUALITY.md). The gradient peaks on the edge itself, where a
/// contour drawing puts its line, and at twice the scale fine texture
/// merges while outlines hold.
pub fn edge_coverage(target: &Target, darkness: &[f32]) -> f64 {
    coverage(
        &edge_pixels(target),
        darkness,
        target.width(),
        target.height(),
    )
}

/// The edges [`edge_coverage`] counts: pixels with the image's gradient
/// magnitude at twice the LoG's σ at or above its 85th percentile (and
/// above 0).
pub fn edge_pixels(target: &Target) -> Vec<bool> {
    top_share(target.gradient())
}

/// The fraction of the ink mass within [`NEAR_PX`] of `subject`: how much
/// of the ink is on structure (a random scribble gets the share of the
/// image near the subject).
pub fn precision(subject: &[bool], darkness: &[f32], w: usize, h: usize) -> f64 {
    ink_within(&dilate(subject, w, h, NEAR_PX), darkness)
}

/// The fraction of the ink mass on the pixels of `near`.
fn ink_within(near: &[bool], darkness: &[f32]) -> f64 {
    let on: f64 = darkness
        .iter()
        .zip(near)
        .filter(|&(_, &n)| n)
        .map(|(&d, _)| d as f64)
        .sum();
    ratio(on, darkness.iter().map(|&d| d as f64).sum())
}

/// The side, in pixels, of the cells knots are judged on: the fewest whole
/// pixels at least [`KNOT_CELL_PENS`] widths of the pen (`pen_px` working
/// pixels wide) across, at least 1;
/// without a pen, 1/[`KNOT_RASTER`] of the raster's long side.
pub fn knot_cell(pen_px: Option<f64>, w: usize, h: usize) -> usize {
    match pen_px {
        // Up, not to the nearest: a cell narrower than the pen's share
        // counts two crossing lines as a knot (a 0.3 mm pen on A4's
        // 0.72 mm pixels rounded to one-pixel cells, and the kingfisher's
        // blots read 0.07 where the eye sees none). The thousandth keeps a
        // product that is a whole number in exact arithmetic from rising.
        Some(px) if px.is_finite() => ((px * KNOT_CELL_PENS - 1e-3).ceil() as usize).max(1),
        _ => (w.max(h) / KNOT_RASTER).max(1),
    }
}

/// The fraction of the ink mass in cells at least [`KNOT`] dark: ink piled
/// into solid black (the paper's published drawings: about 0.06). A cell is
/// a square of `cell` × `cell` pixels ([`knot_cell`]), its darkness their
/// mean; cells cut by the border average the pixels they hold.
pub fn knots(darkness: &[f32], w: usize, h: usize, cell: usize) -> f64 {
    let (piled, ink) = piled(darkness, w, h, cell);
    ratio(piled, ink)
}

/// [`knots`] of a drawing in several pen colours, each colour's darkness
/// added alone with its cell: the ink piled within each colour over all
/// the ink. Pens of different colours over one outline are a many-coloured
/// line, not a solid black knot (the blind panel of composite modes
/// preferred four runs retracing the outlines, QUALITY.md). Colours are
/// added one at a time, so that only one colour's raster need exist at
/// once.
#[derive(Clone, Copy, Debug, Default)]
pub struct KnotsByColour {
    piled: f64,
    ink: f64,
}

impl KnotsByColour {
    /// Adds one colour's darkness, judged on cells of `cell` pixels.
    pub fn add(&mut self, darkness: &[f32], w: usize, h: usize, cell: usize) {
        let (piled, ink) = piled(darkness, w, h, cell);
        self.piled += piled;
        self.ink += ink;
    }

    /// The fraction of all the colours' ink piled within its own colour.
    pub fn knots(&self) -> f64 {
        ratio(self.piled, self.ink)
    }
}

/// The widest pen of `doc`, in the working pixels `frame` maps onto its
/// page; `None` without layers.
pub fn widest_pen_px(doc: &Document, frame: Affine) -> Option<f64> {
    doc.layers
        .iter()
        .map(|l| l.pen.width_mm / frame_scale(frame))
        .reduce(f64::max)
}

/// Each channel of `colours` (linear RGB, row-major, `w` × `h`) blurred
/// as [`tone_blurred`] blurs darkness: in linear light, where the eye
/// mixes the light of lines and paper.
pub fn colour_blurred(colours: &[Rgb], w: usize, h: usize) -> Vec<Rgb> {
    let [r, g, b] = [0, 1, 2].map(|c| {
        let channel: Vec<f32> = colours.iter().map(|p| p[c]).collect();
        tone_blurred(&channel, w, h)
    });
    (0..colours.len()).map(|i| [r[i], g[i], b[i]]).collect()
}

/// The mean of `values`, 0 for none.
fn mean_f64(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { 0.0 } else { sum / n as f64 }
}

/// `values` (row-major, `w` × `h`) blurred by [`TONE_BLUR`] of the long
/// side: darkness as the eye reads tone from a step back.
pub fn tone_blurred(values: &[f32], w: usize, h: usize) -> Vec<f32> {
    let sigma = (TONE_BLUR * w.max(h) as f64) as f32;
    let image = image::ImageBuffer::<image::Luma<f32>, Vec<f32>>::from_raw(
        w as u32,
        h as u32,
        values.to_vec(),
    )
    .expect("one value per pixel");
    image::imageops::blur(&image, sigma).into_raw()
}

/// The tone measure: Pearson's correlation of the drawing's darkness
/// with the photo's, each blurred by [`tone_blurred`]. An outline drawing
/// scores about 0 on a photo with dark masses, shading that follows the
/// photo's light and dark near 1. 0 when either is flat (no tone to
/// follow, or none drawn).
pub fn tone(darkness: &[f32], photo_darkness: &[f32], w: usize, h: usize) -> f64 {
    correlation(
        &tone_blurred(darkness, w, h),
        &tone_blurred(photo_darkness, w, h),
    )
}

/// Pearson's correlation of `a` and `b`; 0 when either is constant.
fn correlation(a: &[f32], b: &[f32]) -> f64 {
    let n = a.len().max(1) as f64;
    let (mean_a, mean_b) = (mean(a), mean(b));
    let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
    for (&x, &y) in a.iter().zip(b) {
        let (dx, dy) = (x as f64 - mean_a, y as f64 - mean_b);
        ab += dx * dy;
        aa += dx * dx;
        bb += dy * dy;
    }
    let spread = (aa / n).sqrt() * (bb / n).sqrt();
    if spread < 1e-9 { 0.0 } else { ab / n / spread }
}

/// The fraction of the ink in cells of `cell` pixels at least [`KNOT`]
/// dark where the photo's darkness, blurred ([`tone_blurred`], given as
/// `photo_tone`), is below [`BLOT_LIGHT`] at the cell's centre: ink piled
/// on a light part of the photo, such as a star or a lamp, which a fibre
/// pen soaks into a blot. A dark drawing of a dark photo has none.
pub fn blots(darkness: &[f32], photo_tone: &[f32], w: usize, h: usize, cell: usize) -> f64 {
    let k = cell.max(1);
    let (mut blotted, mut all) = (0.0, 0.0);
    for cell_y in (0..h).step_by(k) {
        for cell_x in (0..w).step_by(k) {
            let (rows, cols) = (cell_y..(cell_y + k).min(h), cell_x..(cell_x + k).min(w));
            let area = rows.len() * cols.len();
            let centre = (rows.start + rows.len() / 2) * w + cols.start + cols.len() / 2;
            let ink: f64 = rows
                .flat_map(|y| darkness[y * w + cols.start..y * w + cols.end].iter())
                .map(|&d| d as f64)
                .sum();
            all += ink;
            if ink >= KNOT as f64 * area as f64 && photo_tone[centre] < BLOT_LIGHT {
                blotted += ink;
            }
        }
    }
    ratio(blotted, all)
}

/// The ink in cells at least [`KNOT`] dark, and all the ink.
fn piled(darkness: &[f32], w: usize, h: usize, k: usize) -> (f64, f64) {
    assert_eq!(darkness.len(), w * h, "darkness must cover the raster");
    let k = k.max(1);
    let mut piled = 0.0;
    for cell_y in (0..h).step_by(k) {
        for cell_x in (0..w).step_by(k) {
            let (rows, cols) = (cell_y..(cell_y + k).min(h), cell_x..(cell_x + k).min(w));
            let ink: f64 = rows
                .flat_map(|y| darkness[y * w + cols.start..y * w + cols.end].iter())
                .map(|&d| d as f64)
                .sum();
            let area = ((cell_y + k).min(h) - cell_y) * cols.len();
            if ink >= KNOT as f64 * area as f64 {
                piled += ink;
            }
        }
    }
    (piled, darkness.iter().map(|&d| d as f64).sum())
}

/// The fraction of the pen-down length of `doc` in straight strokes longer
/// than [`LONG_STROKE`] × the drawing's long side, `long_side` in the
/// document's units (mm). Curves are judged by their straight pieces: each
/// path is flattened to within [`STRAIGHT_WITHIN`] × the long side, so a
/// smoothed long stroke counts as the straight one does, and a curve
/// fitted along a contour (one cubic for many short strokes round a cup's
/// rim) does not.
pub fn long_strokes(doc: &Document, long_side: f64) -> f64 {
    let limit = LONG_STROKE * long_side;
    let (mut long, mut all) = (0.0, 0.0);
    for path in doc.layers.iter().flat_map(|l| &l.paths) {
        let mut at = kurbo::Point::ZERO;
        let mut start = at;
        kurbo::flatten(path, STRAIGHT_WITHIN * long_side, |element| {
            let to = match element {
                kurbo::PathEl::MoveTo(p) => {
                    (at, start) = (p, p);
                    return;
                }
                kurbo::PathEl::LineTo(p) => p,
                kurbo::PathEl::ClosePath => start,
                kurbo::PathEl::QuadTo(..) | kurbo::PathEl::CurveTo(..) => {
                    unreachable!("flattened")
                }
            };
            let length = at.distance(to);
            all += length;
            if length > limit {
                long += length;
            }
            at = to;
        });
    }
    ratio(long, all)
}

/// The length scale of a frame (its uniform scale factor): millimetres per
/// working pixel of a layout's frame.
pub(crate) fn frame_scale(frame: Affine) -> f64 {
    frame.determinant().abs().sqrt()
}

fn mean(values: &[f32]) -> f64 {
    values.iter().map(|&d| d as f64).sum::<f64>() / values.len().max(1) as f64
}

/// `a / b`, 0 when `b` is 0 (never −0: an empty sum of floats is −0).
fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 { a / b + 0.0 } else { 0.0 }
}

/// Mean squared difference.
pub fn mse(a: &[f32], b: &[f32]) -> f64 {
    assert_eq!(a.len(), b.len());
    let sum: f64 = a
        .iter()
        .zip(b)
        .map(|(&x, &y)| (x as f64 - y as f64).powi(2))
        .sum();
    sum / a.len().max(1) as f64
}

/// PSNR in dB for data range 1; infinite for a perfect match.
pub fn psnr_from_mse(mse: f64) -> f64 {
    if mse <= 0.0 {
        f64::INFINITY
    } else {
        10.0 * (1.0 / mse).log10()
    }
}

/// Edge precision / recall / F1 within Euclidean distance `radius` pixels.
///
/// Edge pixels are those with `M` ≥ the 95th percentile of `M` and `M` > 0,
/// weighted by `M`. Recall = Σ w over edge pixels within `radius` of any inked
/// pixel ÷ Σ w; precision = Σ D over pixels within `radius` of an edge pixel
/// ÷ Σ D.
pub fn edge_score(target: &Target, darkness: &[f32], radius: f64) -> EdgeScore {
    let (w, h) = (target.width(), target.height());
    assert_eq!(darkness.len(), w * h);
    StrongEdges::new(target, radius).score(darkness, w, h)
}

/// The target's side of [`edge_score`] at one radius: the strong edge
/// pixels with their weights, and the pixels within the radius of one.
#[derive(Debug)]
struct StrongEdges {
    radius: f64,
    /// `M` of each strong edge pixel, 0 elsewhere.
    weight: Vec<f32>,
    near: Vec<bool>,
}

impl StrongEdges {
    fn new(target: &Target, radius: f64) -> Self {
        let (w, h) = (target.width(), target.height());
        let m = target.magnitude();
        let threshold = percentile(m, 0.95);
        let is_edge: Vec<bool> = m.iter().map(|&v| v > 0.0 && v >= threshold).collect();
        let weight = m
            .iter()
            .zip(&is_edge)
            .map(|(&v, &e)| if e { v } else { 0.0 })
            .collect();
        Self {
            radius,
            weight,
            near: dilate(&is_edge, w, h, radius),
        }
    }

    fn score(&self, darkness: &[f32], w: usize, h: usize) -> EdgeScore {
        let inked: Vec<bool> = darkness.iter().map(|&d| d > 0.0).collect();
        let near_ink = dilate(&inked, w, h, self.radius);
        let (mut reached, mut weight) = (0.0f64, 0.0f64);
        for (&m, &near) in self.weight.iter().zip(&near_ink) {
            if m > 0.0 {
                weight += m as f64;
                if near {
                    reached += m as f64;
                }
            }
        }
        let (mut good_ink, mut all_ink) = (0.0f64, 0.0f64);
        for (&d, &near) in darkness.iter().zip(&self.near) {
            all_ink += d as f64;
            if near {
                good_ink += d as f64;
            }
        }
        EdgeScore::of(ratio(good_ink, all_ink), ratio(reached, weight))
    }
}

impl EdgeScore {
    /// The score of `precision` and `recall`, with their F1.
    fn of(precision: f64, recall: f64) -> Self {
        let f1 = if precision + recall > 0.0 {
            2.0 * precision * recall / (precision + recall)
        } else {
            0.0
        };
        Self {
            precision,
            recall,
            f1,
        }
    }
}

/// Pixels within Euclidean distance `radius` of a set pixel.
fn dilate(set: &[bool], w: usize, h: usize, radius: f64) -> Vec<bool> {
    let reach = radius.floor() as i64;
    let offsets: Vec<(i64, i64)> = (-reach..=reach)
        .flat_map(|dy| (-reach..=reach).map(move |dx| (dx, dy)))
        .filter(|&(dx, dy)| ((dx * dx + dy * dy) as f64) <= radius * radius)
        .collect();
    let mut out = vec![false; set.len()];
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            if !set[(y as usize) * w + x as usize] {
                continue;
            }
            for &(dx, dy) in &offsets {
                let (nx, ny) = (x + dx, y + dy);
                if nx >= 0 && ny >= 0 && nx < w as i64 && ny < h as i64 {
                    out[ny as usize * w + nx as usize] = true;
                }
            }
        }
    }
    out
}

/// Mean SSIM of `1 − D` against `1 − T` (paper white = 1): Gaussian window
/// 11 × 11, σ = 1.5, K1 = 0.01, K2 = 0.03, data range 1. The window is
/// truncated at the image border and renormalised.
pub fn ssim(w: usize, h: usize, target: &[f32], darkness: &[f32]) -> f64 {
    SsimReference::new(w, h, target).score(darkness)
}

/// The target's side of [`ssim`]: `x = 1 − T` and its blurred mean and
/// second moment.
#[derive(Debug)]
struct SsimReference {
    w: usize,
    h: usize,
    x: Vec<f64>,
    mx: Vec<f64>,
    sxx: Vec<f64>,
}

impl SsimReference {
    fn new(w: usize, h: usize, target: &[f32]) -> Self {
        let x: Vec<f64> = target.iter().map(|&v| 1.0 - v as f64).collect();
        let xx: Vec<f64> = x.iter().map(|v| v * v).collect();
        let [mx, sxx] = [&x, &xx].map(|img| gaussian_filter(img, w, h));
        Self { w, h, x, mx, sxx }
    }

    fn score(&self, darkness: &[f32]) -> f64 {
        let (w, h) = (self.w, self.h);
        let y: Vec<f64> = darkness.iter().map(|&v| 1.0 - v as f64).collect();
        let yy: Vec<f64> = y.iter().map(|v| v * v).collect();
        let xy: Vec<f64> = self.x.iter().zip(&y).map(|(a, b)| a * b).collect();
        let [my, syy, sxy] = [&y, &yy, &xy].map(|img| gaussian_filter(img, w, h));
        let (mx, sxx) = (&self.mx, &self.sxx);
        let (c1, c2) = (0.01f64.powi(2), 0.03f64.powi(2));
        let mut total = 0.0;
        for i in 0..w * h {
            let (ux, uy) = (mx[i], my[i]);
            let vx = sxx[i] - ux * ux;
            let vy = syy[i] - uy * uy;
            let cxy = sxy[i] - ux * uy;
            total += ((2.0 * ux * uy + c1) * (2.0 * cxy + c2))
                / ((ux * ux + uy * uy + c1) * (vx + vy + c2));
        }
        total / (w * h).max(1) as f64
    }
}

/// Separable 11-tap Gaussian (σ = 1.5), normalised over the in-image taps.
fn gaussian_filter(img: &[f64], w: usize, h: usize) -> Vec<f64> {
    const RADIUS: usize = 5;
    let kernel: Vec<f64> = (0..=2 * RADIUS)
        .map(|k| {
            let d = k as f64 - RADIUS as f64;
            (-d * d / (2.0 * 1.5 * 1.5)).exp()
        })
        .collect();
    // The taps of position `i` of `n` that fall inside: `lo..hi` of the
    // signal, starting at kernel index `lo + RADIUS - i`, and their weight.
    let span = |i: usize, n: usize| {
        let lo = i.saturating_sub(RADIUS);
        let hi = (i + RADIUS + 1).min(n);
        let first = lo + RADIUS - i;
        let norm: f64 = kernel[first..first + hi - lo].iter().sum();
        (lo, hi, first, norm)
    };
    // Along each row: near the ends tap by tap per pixel; inside, where
    // every tap falls in the row, a tap at a time over the whole stretch
    // (the same sums in the same order, so the same floats, and the loop
    // vectorises: this pass was most of SSIM's time).
    let mut across = vec![0.0; img.len()];
    let inside = if w > 2 * RADIUS {
        RADIUS..w - RADIUS
    } else {
        0..0
    };
    let norm_inside: f64 = kernel.iter().sum();
    for (row, out) in img.chunks_exact(w).zip(across.chunks_exact_mut(w)) {
        for x in (0..w).filter(|x| !inside.contains(x)) {
            let (lo, hi, first, norm) = span(x, w);
            out[x] = row[lo..hi]
                .iter()
                .zip(&kernel[first..first + hi - lo])
                .map(|(v, k)| v * k)
                .sum::<f64>()
                / norm;
        }
        if inside.is_empty() {
            continue;
        }
        let dst = &mut out[inside.clone()];
        let n = dst.len();
        for (k, &tap) in kernel.iter().enumerate() {
            for (d, s) in dst.iter_mut().zip(&row[k..k + n]) {
                *d += tap * s;
            }
        }
        for d in dst.iter_mut() {
            *d /= norm_inside;
        }
    }
    // Down each column, a whole row at a time.
    let mut out = vec![0.0; img.len()];
    for y in 0..h {
        let (lo, hi, first, norm) = span(y, h);
        let dst = &mut out[y * w..(y + 1) * w];
        for (k, src) in kernel[first..first + hi - lo]
            .iter()
            .zip(across[lo * w..hi * w].chunks_exact(w))
        {
            for (d, s) in dst.iter_mut().zip(src) {
                *d += k * s;
            }
        }
        for d in dst.iter_mut() {
            *d /= norm;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line_target() -> Target {
        // A vertical edge line at x = 10 on a 21 × 21 raster.
        let demand = (0..21 * 21)
            .map(|i| if i % 21 == 10 { 255 } else { 0 })
            .collect();
        Target::from_demand(21, 21, demand)
    }

    #[test]
    fn empty_page_has_zero_recall_though_ssim_prefers_it() {
        let t = line_target();
        let empty = quality(&t, &vec![0.0; 21 * 21], None);
        assert_eq!(empty.edge_r1.recall, 0.0);
        assert_eq!(empty.edge_r1.f1, 0.0);
        // A line drawn one pixel beside the edge is a fair drawing (F1 = 1 at
        // r = 1) yet SSIM ranks it below the empty page.
        let beside: Vec<f32> = (0..21 * 21)
            .map(|i| if i % 21 == 11 { 1.0 } else { 0.0 })
            .collect();
        let near = quality(&t, &beside, None);
        assert_eq!(near.edge_r1.f1, 1.0);
        assert!(empty.ssim > near.ssim, "{} vs {}", empty.ssim, near.ssim);
    }

    #[test]
    fn ink_on_the_edge_scores_perfectly_and_ink_everywhere_does_not() {
        let t = line_target();
        let exact: Vec<f32> = t.demand_unit();
        let q = quality(&t, &exact, None);
        assert_eq!(q.edge_r1.f1, 1.0);
        assert_eq!(q.mse, 0.0);
        assert!((q.ssim - 1.0).abs() < 1e-9);
        let everywhere = quality(&t, &vec![1.0; 21 * 21], None);
        assert_eq!(everywhere.edge_r1.recall, 1.0);
        assert!(everywhere.edge_r1.precision < 0.2);
    }

    /// A 64 × 64 raster whose subject is the outline of a square from 16
    /// to 47, one pixel wide.
    fn square_target() -> Target {
        Target::from_demand(
            64,
            64,
            square_outline(255.0).iter().map(|&d| d as u8).collect(),
        )
    }

    fn square_outline(value: f32) -> Vec<f32> {
        (0..64 * 64)
            .map(|i| {
                let (x, y) = (i % 64, i / 64);
                let on_side = (x == 16 || x == 47) && (16..=47).contains(&y)
                    || (y == 16 || y == 47) && (16..=47).contains(&x);
                if on_side { value } else { 0.0 }
            })
            .collect()
    }

    fn document(paths: Vec<kurbo::BezPath>) -> Document {
        Document {
            width_mm: 64.0,
            height_mm: 64.0,
            layers: vec![crate::document::Layer {
                pen: crate::document::Pen {
                    number: 1,
                    color: "black".into(),
                    width_mm: 0.3,
                },
                paths,
            }],
            frame: Affine::IDENTITY,
            metadata: Vec::new(),
        }
    }

    #[test]
    fn a_clean_trace_of_a_square_covers_it_precisely_without_knots_or_long_strokes() {
        let target = square_target();
        let q = quality(&target, &square_outline(0.3), None);
        assert_eq!((q.coverage, q.precision, q.knots), (1.0, 1.0, 0.0));
        // Traced in steps of 4 mm, each under a tenth of the 64 mm side.
        let corners = [
            (16.0, 16.0),
            (47.0, 16.0),
            (47.0, 47.0),
            (16.0, 47.0),
            (16.0, 16.0),
        ];
        let points: Vec<kurbo::Point> = corners
            .windows(2)
            .flat_map(|c| {
                let (a, b) = (kurbo::Point::from(c[0]), kurbo::Point::from(c[1]));
                (0..8).map(move |i| a.lerp(b, i as f64 / 8.0))
            })
            .chain([kurbo::Point::new(16.0, 16.0)])
            .collect();
        let trace = document(vec![crate::document::polyline(&points)]);
        assert_eq!(long_strokes(&trace, 64.0), 0.0);
    }

    #[test]
    fn a_knot_holds_all_its_ink_and_covers_little() {
        let target = square_target();
        let mut knot = vec![0.0f32; 64 * 64];
        for y in 14..20 {
            for x in 14..20 {
                knot[y * 64 + x] = 1.0;
            }
        }
        let q = quality(&target, &knot, None);
        assert_eq!(q.knots, 1.0);
        assert!(q.coverage < 0.1, "a knot at one corner: {}", q.coverage);
    }

    #[test]
    fn a_bundle_across_blank_paper_is_long_and_imprecise() {
        let target = square_target();
        // Five diagonals from corner to corner of the page, mostly off the
        // square's outline.
        let mut bundle = vec![0.0f32; 64 * 64];
        let mut paths = Vec::new();
        for offset in 0..5 {
            for x in 0..64 - offset {
                bundle[(x + offset) * 64 + x] = 0.3;
            }
            let a = kurbo::Point::new(0.0, offset as f64);
            let b = kurbo::Point::new(63.0 - offset as f64, 63.0);
            paths.push(crate::document::polyline(&[a, b]));
        }
        let q = quality(&target, &bundle, Some((&document(paths), Affine::IDENTITY)));
        assert_eq!(q.long_strokes, Some(1.0));
        assert!(q.precision < 0.3, "{}", q.precision);
        assert_eq!(q.knots, 0.0);
    }

    #[test]
    fn edge_coverage_counts_outlines_and_not_fine_texture() {
        // Dark squares of 16 px at a pitch of 28 px on white (so that the
        // top 15 % of either edge map is the edges' core), and a patch of
        // fine texture (a checkerboard of 2-px cells) at the right.
        const N: usize = 128;
        let square = |v: usize| v % 28 >= 6 && v % 28 < 22 && v < 84;
        let border = |v: usize| v % 28 == 6 || v % 28 == 21;
        let img = image::GrayImage::from_fn(N as u32, N as u32, |x, y| {
            let (x, y) = (x as usize, y as usize);
            let texture = x >= 96 && (x / 2 + y / 2) % 2 == 0;
            image::Luma([if (square(x) && square(y)) || texture {
                40
            } else {
                230
            }])
        });
        let params = crate::target::TargetParams {
            resolution: N as u32,
            ..crate::target::TargetParams::log()
        };
        let target = Target::from_image(&image::DynamicImage::ImageLuma8(img), &params);
        let outline: Vec<f32> = (0..N * N)
            .map(|i| {
                let (x, y) = (i % N, i / N);
                let on = (border(x) && square(y)) || (border(y) && square(x));
                if on { 0.3 } else { 0.0 }
            })
            .collect();
        let texture: Vec<f32> = (0..N * N)
            .map(|i| if i % N >= 96 { 0.3 } else { 0.0 })
            .collect();
        let (traced, hatched) = (
            quality(&target, &outline, None),
            quality(&target, &texture, None),
        );
        let (t, h) = (&traced, &hatched);
        let seen = format!(
            "traced: edges {:.3}, LoG {:.3}; hatched: edges {:.3}, LoG {:.3}",
            t.edge_coverage, t.coverage, h.edge_coverage, h.coverage
        );
        // Tracing the outlines draws the edges, though the |LoG| at σ = 1
        // counts the untouched texture as subject too; hatching the
        // texture covers that part of the LoG's subject but few edges.
        assert!(t.edge_coverage > 0.9, "{seen}");
        assert!(t.edge_coverage > t.coverage + 0.2, "{seen}");
        assert!(h.edge_coverage < 0.2, "{seen}");
        assert!(h.coverage > h.edge_coverage + 0.2, "{seen}");
    }

    #[test]
    fn two_colours_over_one_line_are_not_a_knot_and_one_colour_twice_is() {
        // Two pens, each laying 0.5 on the same column: together solid.
        let (w, h) = (16, 16);
        let pen: Vec<f32> = (0..w * h)
            .map(|i| if i % w == 8 { 0.5 } else { 0.0 })
            .collect();
        let union: Vec<f32> = pen.iter().map(|d| 2.0 * d).collect();
        assert_eq!(knots(&union, w, h, 1), 1.0);
        let mut two = KnotsByColour::default();
        two.add(&pen, w, h, 1);
        two.add(&pen, w, h, 1);
        assert_eq!(two.knots(), 0.0);
        let mut one = KnotsByColour::default();
        one.add(&union, w, h, 1);
        assert_eq!(one.knots(), knots(&union, w, h, 1));
    }

    #[test]
    fn knots_are_judged_on_cells_a_few_pen_widths_across() {
        // One clean line, one pixel wide (a 0.3 mm pen on the 0.25 mm
        // pixels of --resolution 1024: 1.2 px), is not a knot; a solid
        // patch is.
        let (w, h) = (1024, 1024);
        let cell = knot_cell(Some(1.2), w, h);
        assert_eq!(cell, 4);
        assert_eq!(
            knot_cell(None, w, h),
            4,
            "without a pen: 1/256 of the long side"
        );
        let line: Vec<f32> = (0..w * h)
            .map(|i| if i % w == 500 { 1.0 } else { 0.0 })
            .collect();
        assert_eq!(knots(&line, w, h, cell), 0.0);
        let mut patch = line;
        for y in 100..120 {
            for x in 100..120 {
                patch[y * w + x] = 1.0;
            }
        }
        let patch_ink = 400.0;
        let expected = patch_ink / (patch_ink + 1024.0);
        assert!((knots(&patch, w, h, cell) - expected).abs() < 1e-9);
        // The default pen on the default raster: cells are pixels, and a
        // line laid solid black there is a knot.
        assert_eq!(knot_cell(Some(0.3), 256, 256), 1);
        // A 0.3 mm pen on the tone style's A4 pixels (0.72 mm: 0.415 px):
        // two pixels, where a cell of one would count two crossing lines
        // as a knot.
        assert_eq!(knot_cell(Some(0.415), 384, 256), 2);
        let small: Vec<f32> = (0..256 * 256)
            .map(|i| if i % 256 == 50 { 1.0 } else { 0.0 })
            .collect();
        assert_eq!(knots(&small, 256, 256, 1), 1.0);
    }

    #[test]
    fn a_judge_measures_as_the_measures_do_each_on_its_own() {
        // A photo-like target and a scribble across it: the judge's shared
        // work must not change a single float of any measure.
        let img = image::GrayImage::from_fn(48, 40, |x, y| {
            image::Luma([((x * 7 + y * 13) % 61 * 4 + if x > 20 { 10 } else { 0 }) as u8])
        });
        let target = Target::from_image(
            &image::DynamicImage::ImageLuma8(img),
            &crate::target::TargetParams {
                resolution: 48,
                ..crate::target::TargetParams::log()
            },
        );
        let (w, h) = (target.width(), target.height());
        let darkness: Vec<f32> = (0..w * h)
            .map(|i| {
                if (i * 31) % 7 < 2 {
                    ((i % 5) as f32) / 4.0
                } else {
                    0.0
                }
            })
            .collect();
        let judge = Judge::new(&target);
        let subject = subject_pixels(&target);
        // Two drawings by one judge: its shared work is not changed by a
        // measure.
        for drawing in [darkness.clone(), darkness.iter().map(|d| 1.0 - d).collect()] {
            let q = judge.quality(&drawing, None);
            assert!(q.coverage > 0.0 && q.coverage <= 1.0, "{q:?}");
            // Against the measures written out pixel by pixel, as they were
            // before the judge shared their work.
            let near_ink = dilate(
                &drawing.iter().map(|&d| d > INKED).collect::<Vec<_>>(),
                w,
                h,
                NEAR_PX,
            );
            let reached = |set: &[bool]| {
                let n = set.iter().filter(|&&s| s).count();
                ratio(
                    (0..w * h).filter(|&i| set[i] && near_ink[i]).count() as f64,
                    n as f64,
                )
            };
            assert_eq!(q.coverage, reached(&subject));
            assert_eq!(q.edge_coverage, reached(&edge_pixels(&target)));
            let near_subject = dilate(&subject, w, h, NEAR_PX);
            let on: f64 = (0..w * h)
                .filter(|&i| near_subject[i])
                .map(|i| drawing[i] as f64)
                .sum();
            let all: f64 = drawing.iter().map(|&d| d as f64).sum();
            assert_eq!(q.precision, ratio(on, all));
            assert_eq!(q.edge_r1, reference_edge_score(&target, &drawing, 1.0));
            assert_eq!(q.edge_r2, reference_edge_score(&target, &drawing, 2.0));
            assert_eq!(
                q.ssim,
                reference_ssim(w, h, &target.demand_unit(), &drawing)
            );
        }
    }

    /// [`edge_score`] as one pass over the pixels.
    fn reference_edge_score(target: &Target, darkness: &[f32], radius: f64) -> EdgeScore {
        let (w, h) = (target.width(), target.height());
        let m = target.magnitude();
        let threshold = percentile(m, 0.95);
        let is_edge: Vec<bool> = m.iter().map(|&v| v > 0.0 && v >= threshold).collect();
        let inked: Vec<bool> = darkness.iter().map(|&d| d > 0.0).collect();
        let (near_ink, near_edge) = (dilate(&inked, w, h, radius), dilate(&is_edge, w, h, radius));
        let (mut reached, mut weight, mut good_ink, mut all_ink) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..w * h {
            if is_edge[i] {
                weight += m[i] as f64;
                if near_ink[i] {
                    reached += m[i] as f64;
                }
            }
            all_ink += darkness[i] as f64;
            if near_edge[i] {
                good_ink += darkness[i] as f64;
            }
        }
        EdgeScore::of(ratio(good_ink, all_ink), ratio(reached, weight))
    }

    /// [`ssim`] with all five blurs of its own.
    fn reference_ssim(w: usize, h: usize, target: &[f32], darkness: &[f32]) -> f64 {
        let x: Vec<f64> = target.iter().map(|&v| 1.0 - v as f64).collect();
        let y: Vec<f64> = darkness.iter().map(|&v| 1.0 - v as f64).collect();
        let products =
            |a: &[f64], b: &[f64]| -> Vec<f64> { a.iter().zip(b).map(|(p, q)| p * q).collect() };
        let [mx, my, sxx, syy, sxy] = [
            x.clone(),
            y.clone(),
            products(&x, &x),
            products(&y, &y),
            products(&x, &y),
        ]
        .map(|img| gaussian_filter(&img, w, h));
        let (c1, c2) = (0.01f64.powi(2), 0.03f64.powi(2));
        let total: f64 = (0..w * h)
            .map(|i| {
                let (ux, uy) = (mx[i], my[i]);
                let (vx, vy, cxy) = (sxx[i] - ux * ux, syy[i] - uy * uy, sxy[i] - ux * uy);
                ((2.0 * ux * uy + c1) * (2.0 * cxy + c2))
                    / ((ux * ux + uy * uy + c1) * (vx + vy + c2))
            })
            .sum();
        total / (w * h) as f64
    }

    #[test]
    fn radius_counts_near_misses() {
        let t = line_target();
        let shifted: Vec<f32> = (0..21 * 21)
            .map(|i| if i % 21 == 12 { 1.0 } else { 0.0 })
            .collect();
        assert_eq!(edge_score(&t, &shifted, 1.0).f1, 0.0);
        assert_eq!(edge_score(&t, &shifted, 2.0).f1, 1.0);
    }

    #[test]
    fn missed_marks_the_subject_beyond_two_pixels_of_ink() {
        // A subject row across a 9 × 1 strip, ink on its first pixel: the
        // pixels 0..=2 are reached, 3.. are missed.
        let subject = vec![true; 9];
        let mut ink = vec![0.0f32; 9];
        ink[0] = 1.0;
        let missed = missed(&subject, &ink, 9, 1);
        assert_eq!(missed.iter().position(|&m| m), Some(3));
        assert_eq!(missed.iter().filter(|&&m| m).count(), 6);
        assert_eq!(coverage(&subject, &ink, 9, 1), 3.0 / 9.0);
    }

    #[test]
    fn the_gaussian_filter_gives_the_same_floats_as_tap_by_tap_per_pixel() {
        // The reference: every pixel summed tap by tap over the taps that
        // fall inside, then normalised, both ways.
        fn reference(img: &[f64], w: usize, h: usize) -> Vec<f64> {
            let kernel: Vec<f64> = (0..11)
                .map(|k| (-((k as f64 - 5.0).powi(2)) / (2.0 * 1.5 * 1.5)).exp())
                .collect();
            let pass = |get: &dyn Fn(usize) -> f64, i: usize, n: usize| {
                let (lo, hi) = (i.saturating_sub(5), (i + 6).min(n));
                let taps = &kernel[lo + 5 - i..hi + 5 - i];
                let sum: f64 = (lo..hi).zip(taps).map(|(j, k)| get(j) * k).sum();
                sum / taps.iter().sum::<f64>()
            };
            let mut across = vec![0.0; w * h];
            for y in 0..h {
                for x in 0..w {
                    across[y * w + x] = pass(&|j| img[y * w + j], x, w);
                }
            }
            let mut out = vec![0.0; w * h];
            for y in 0..h {
                for x in 0..w {
                    let (lo, hi) = (y.saturating_sub(5), (y + 6).min(h));
                    let taps = &kernel[lo + 5 - y..hi + 5 - y];
                    let mut sum = 0.0;
                    for (j, k) in (lo..hi).zip(taps) {
                        sum += k * across[j * w + x];
                    }
                    out[y * w + x] = sum / taps.iter().sum::<f64>();
                }
            }
            out
        }
        let mut seed = 7u64;
        for (w, h) in [(1, 1), (3, 17), (10, 10), (11, 4), (12, 12), (40, 23)] {
            let img: Vec<f64> = (0..w * h)
                .map(|_| {
                    seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
                    (seed >> 11) as f64 / (1u64 << 53) as f64
                })
                .collect();
            let (fast, slow) = (gaussian_filter(&img, w, h), reference(&img, w, h));
            assert!(
                fast.iter()
                    .zip(&slow)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{w}×{h}"
            );
        }
    }
}
