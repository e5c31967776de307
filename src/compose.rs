//! Continuous and composite generation (the paper's two modes): one run of
//! G generations, or K runs of G/K generations blended, each run its own pen
//! layer.

use crate::Error;
use crate::canvas::{InkCanvas, Stamp};
use crate::document::Document;
use crate::evaluate::metrics::{self, KnotsByColour};
use crate::optimize::{
    self, BackboneParams, GenerationStats, Grow, ProgressiveParams, Rng, RunResult, SearchSpace,
};
use crate::target::Target;
use kurbo::{Affine, PathEl};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

/// How the runs of a composite see each other.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum CompositeMode {
    /// Each run draws on its own blank canvas (the paper's composite).
    Independent,
    /// Each run sees the ink of the earlier ones, so layers complement each
    /// other instead of retracing the same edges.
    Shared,
}

/// One run of a composite.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    /// The backbone.
    pub algo: optimize::Algo,
    /// Generations of this run, and so its points.
    pub points: usize,
    /// Pen radius, working pixels.
    pub pen_radius: f64,
    /// The pen's colour as written (`black`, `#c02020`): runs in one
    /// colour are one ink for the knots measure.
    pub colour: String,
    /// Seed of the run's random generator ([`derive_seed`] in a composite).
    pub seed: u64,
}

/// Settings every run shares.
#[derive(Clone, Debug, PartialEq)]
pub struct Common {
    /// Settings every backbone understands.
    pub backbone: BackboneParams,
    /// Where each new point may join the path.
    pub grow: Grow,
    /// Weight of the lookahead term ([`ProgressiveParams::lookahead`]).
    pub lookahead: f64,
    /// Random immigrants per generation.
    pub immigrants: usize,
    /// Pen-up jumps longer than this, working pixels.
    pub max_jump: Option<f64>,
    /// [`ProgressiveParams::max_step`], working pixels.
    pub max_step: Option<f64>,
    /// [`ProgressiveParams::until_met`].
    pub until_met: Option<f64>,
    /// The fresh-ink rule ([`ProgressiveParams::fresh_ink`]).
    pub fresh_ink: bool,
    /// [`ProgressiveParams::seek_unmet`].
    pub seek_unmet: bool,
    /// [`ProgressiveParams::turn_penalty`].
    pub turn_penalty: f64,
    /// [`ProgressiveParams::curl`].
    pub curl: f64,
}

/// The runs' results and the ink of all of them together.
pub struct Composition {
    /// One result per run, in run order (one per pen layer).
    pub runs: Vec<RunResult>,
    /// The tone's meander of each layer, working pixels
    /// ([`crate::shade`]; empty without tone).
    pub shading: Vec<Strokes>,
    /// The union of every run's strokes: what the page shows.
    pub canvas: InkCanvas,
    /// Knots judged per pen colour ([`KnotsByColour`]), when the runs use
    /// more than one colour.
    pub knots_by_colour: Option<f64>,
}

/// The seed of run `k` of a composite: SplitMix64 of the run's seed and
/// index, so runs are independent streams and run 0 is not the parent seed.
pub fn derive_seed(seed: u64, k: usize) -> u64 {
    splitmix64(seed ^ splitmix64(k as u64 + 1))
}

fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Polylines in working pixels: one layer's shading.
pub type Strokes = Vec<Vec<kurbo::Point>>;

/// Runs every spec on `target`, each on a canvas that already holds its
/// layer's `shading` (the tone's meander, [`crate::shade`], in the run's
/// pen), so that its line draws the features the shading has not.
/// `progress` sees each generation, on the calling thread, with its index
/// counted across all runs.
///
/// Independent runs share nothing, so with more than one scoring thread
/// they run side by side, one thread each, and `progress` sees their
/// generations in the order they finish, numbered by how many are done.
/// That is a coarser grain than sharing one run's scoring: a run hands
/// nothing over until it ends, so it holds on a busy machine too. Each
/// run's points depend only on its seed, so the drawing is the same on any
/// number of threads.
pub fn compose(
    target: &Target,
    specs: &[RunSpec],
    mode: CompositeMode,
    common: &Common,
    shading: Vec<Strokes>,
    progress: &mut dyn FnMut(&GenerationStats),
) -> Result<Composition, Error> {
    assert_eq!(shading.len(), specs.len(), "one layer of shading per run");
    let space = SearchSpace::weighted(target.width(), target.demand());
    let threads = crate::optimize::scoring_threads();
    let parallel = mode == CompositeMode::Independent && specs.len() > 1 && threads > 1;
    let lay_shading = |canvas: &mut InkCanvas, k: usize| {
        lay_strokes(canvas, &shading[k], specs[k].pen_radius);
    };
    let canvas_of_run = |k: usize| {
        let mut canvas = InkCanvas::new(target);
        lay_shading(&mut canvas, k);
        canvas
    };
    let runs = if parallel {
        side_by_side(&space, specs, common, threads, &canvas_of_run, progress)
    } else {
        let mut shared = canvas_of_run(0);
        let mut runs = Vec::with_capacity(specs.len());
        let mut offset = 0;
        for (k, spec) in specs.iter().enumerate() {
            let mut own;
            let canvas = match mode {
                CompositeMode::Shared => {
                    if k > 0 {
                        lay_shading(&mut shared, k);
                    }
                    &mut shared
                }
                CompositeMode::Independent => {
                    own = canvas_of_run(k);
                    &mut own
                }
            };
            runs.push(run(canvas, &space, spec, common, threads, &mut |s| {
                progress(&GenerationStats {
                    generation: s.generation + offset,
                    ..s.clone()
                })
            }));
            offset += spec.points;
        }
        if mode == CompositeMode::Shared {
            let knots_by_colour = knots_by_colour(target, &runs, specs, common.max_jump, &shading);
            return Ok(Composition {
                runs,
                shading,
                canvas: shared,
                knots_by_colour,
            });
        }
        runs
    };
    // The page shows the union of all layers.
    let mut union = InkCanvas::new(target);
    for (k, (run, spec)) in runs.iter().zip(specs).enumerate() {
        lay_shading(&mut union, k);
        lay(&mut union, &run.points, spec.pen_radius, common.max_jump);
    }
    let knots_by_colour = knots_by_colour(target, &runs, specs, common.max_jump, &shading);
    Ok(Composition {
        runs,
        shading,
        canvas: union,
        knots_by_colour,
    })
}

/// Knots judged per pen colour, each colour's ink laid on a canvas of its
/// own (one at a time), when the runs use more than one colour.
fn knots_by_colour(
    target: &Target,
    runs: &[RunResult],
    specs: &[RunSpec],
    max_jump: Option<f64>,
    shading: &[Strokes],
) -> Option<f64> {
    let mut colours: Vec<&str> = Vec::new();
    for spec in specs {
        if !colours.iter().any(|c| c.eq_ignore_ascii_case(&spec.colour)) {
            colours.push(&spec.colour);
        }
    }
    if colours.len() < 2 {
        return None;
    }
    let (w, h) = (target.width(), target.height());
    let mut knots = KnotsByColour::default();
    for colour in colours {
        let mut canvas = InkCanvas::new(target);
        let mut widest: f64 = 0.0;
        for ((run, spec), shading) in runs.iter().zip(specs).zip(shading) {
            if spec.colour.eq_ignore_ascii_case(colour) {
                lay_strokes(&mut canvas, shading, spec.pen_radius);
                lay(&mut canvas, &run.points, spec.pen_radius, max_jump);
                widest = widest.max(2.0 * spec.pen_radius);
            }
        }
        knots.add(
            &canvas.darkness(),
            w,
            h,
            metrics::knot_cell(Some(widest), w, h),
        );
    }
    Some(knots.knots())
}

/// One run of `spec` on `canvas`, scoring on `threads` threads.
fn run(
    canvas: &mut InkCanvas,
    space: &SearchSpace,
    spec: &RunSpec,
    common: &Common,
    threads: usize,
    progress: &mut dyn FnMut(&GenerationStats),
) -> RunResult {
    let mut backbone = spec.algo.build(&common.backbone);
    let params = ProgressiveParams {
        points: spec.points,
        pen_radius: spec.pen_radius,
        grow: common.grow,
        max_jump: common.max_jump,
        max_step: common.max_step,
        until_met: common.until_met,
        lookahead: common.lookahead,
        immigrants: common.immigrants,
        fresh_ink: common.fresh_ink,
        seek_unmet: common.seek_unmet,
        turn_penalty: common.turn_penalty,
        curl: common.curl,
        threads,
    };
    let mut rng = Rng::seed_from_u64(spec.seed);
    optimize::progressive(
        canvas,
        space,
        backbone.as_mut(),
        &params,
        &mut rng,
        progress,
    )
}

/// Independent runs on `threads` threads, the calling one among them: each
/// takes the next run not yet started and scores it alone. The helpers'
/// generations come back through a channel, and the caller passes them on
/// to `progress` between its own (so it never sleeps on the channel, or
/// wakes for every message, while there is a run to do).
fn side_by_side(
    space: &SearchSpace,
    specs: &[RunSpec],
    common: &Common,
    threads: usize,
    canvas_of_run: &(dyn Fn(usize) -> InkCanvas + Sync),
    progress: &mut dyn FnMut(&GenerationStats),
) -> Vec<RunResult> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let next = AtomicUsize::new(0);
    let next_run = || {
        let k = next.fetch_add(1, Ordering::Relaxed);
        specs.get(k).map(|spec| (k, spec))
    };
    let (sender, others) = std::sync::mpsc::channel::<GenerationStats>();
    let mut done = 0;
    let mut report = |s: &GenerationStats| {
        progress(&GenerationStats {
            generation: done,
            ..s.clone()
        });
        done += 1;
    };
    std::thread::scope(|scope| {
        let helpers: Vec<_> = (1..threads.min(specs.len()))
            .map(|_| {
                let sender = sender.clone();
                scope.spawn(move || {
                    let mut finished = Vec::new();
                    while let Some((k, spec)) = next_run() {
                        let mut own = canvas_of_run(k);
                        let result = run(&mut own, space, spec, common, 1, &mut |s| {
                            // The receiver outlives every helper.
                            let _ = sender.send(s.clone());
                        });
                        finished.push((k, result));
                    }
                    finished
                })
            })
            .collect();
        // From here only the helpers hold senders: the channel closes when
        // the last of them is done.
        drop(sender);
        let mut finished = Vec::new();
        while let Some((k, spec)) = next_run() {
            let mut own = canvas_of_run(k);
            let result = run(&mut own, space, spec, common, 1, &mut |s| {
                others.try_iter().for_each(|o| report(&o));
                report(s);
            });
            finished.push((k, result));
        }
        others.iter().for_each(|o| report(&o));
        for helper in helpers {
            // A helper's panic is the run's own bug: pass it on.
            finished.extend(
                helper
                    .join()
                    .unwrap_or_else(|e| std::panic::resume_unwind(e)),
            );
        }
        finished.sort_by_key(|&(k, _)| k);
        finished.into_iter().map(|(_, result)| result).collect()
    })
}

/// The darkness of `document` laid by the optimiser's own ink model on a
/// blank canvas [`LAY_SCALE`] times finer than `target`'s raster, averaged
/// back onto it: each path flattened to within [`FLATTEN_PX`] and stamped
/// with its layer's pen, `frame` mapping working pixels to the document's
/// mm.
///
/// Why not resvg, as `eval` renders the written file: on the default job
/// the SVG round trip (writing, usvg's parse, a 4× supersampled rendering)
/// cost 24 ms of a 110 ms run, this about 2 ms. Why finer: on the
/// optimiser's 16 sub-samples a pixel, a line thinner than a pixel darkens
/// its pixels by whole rows of samples, and more of them pass the knots'
/// 0.75 than in resvg's anti-aliasing (the camera on A4, a 0.4 px pen:
/// knots 0.153 against resvg's 0.093; laid twice as fine, 0.104). The two
/// agree on the measures to within 0.02 (tests/vector_output.rs).
pub(crate) fn lay_document(target: &Target, document: &Document, frame: Affine) -> Vec<f32> {
    let (w, h, k) = (target.width(), target.height(), LAY_SCALE);
    let mut canvas = InkCanvas::blank(k * w, k * h);
    let frame = frame * Affine::scale(1.0 / k as f64);
    let to_px = frame.inverse();
    let px_per_mm = 1.0 / metrics::frame_scale(frame);
    let mut points = Vec::new();
    for layer in &document.layers {
        let radius = layer.pen.width_mm * px_per_mm / 2.0;
        for path in &layer.paths {
            let tolerance = FLATTEN_PX * k as f64;
            kurbo::flatten(to_px * path.clone(), tolerance, |element| match element {
                PathEl::MoveTo(p) => {
                    lay(&mut canvas, &points, radius, None);
                    points.clear();
                    points.push(p);
                }
                PathEl::LineTo(p) => points.push(p),
                PathEl::ClosePath => points.extend(points.first().copied()),
                PathEl::QuadTo(..) | PathEl::CurveTo(..) => unreachable!("flattened"),
            });
            lay(&mut canvas, &points, radius, None);
            points.clear();
        }
    }
    canvas.darkness_pooled(k)
}

/// How many times finer than the working raster [`lay_document`] lays a
/// document (in each direction).
const LAY_SCALE: usize = 2;

/// How far a flattened curve may stray from the curve, working pixels.
const FLATTEN_PX: f64 = 0.1;

/// Lays each of `strokes` (polylines, working pixels) with a pen of
/// `radius`.
pub(crate) fn lay_strokes(canvas: &mut InkCanvas, strokes: &[Vec<kurbo::Point>], radius: f64) {
    for stroke in strokes {
        lay(canvas, stroke, radius, None);
    }
}

/// Commits the strokes of a path (pen-up jumps excepted) to `canvas`.
fn lay(canvas: &mut InkCanvas, points: &[kurbo::Point], radius: f64, max_jump: Option<f64>) {
    let mut stamp = Stamp::new();
    if let Some(&first) = points.first() {
        canvas.stamp_segment(first, first, radius, &mut stamp);
        canvas.commit(&stamp);
    }
    for w in points.windows(2) {
        if max_jump.is_some_and(|j| w[0].distance(w[1]) > j) {
            continue;
        }
        canvas.stamp_segment(w[0], w[1], radius, &mut stamp);
        canvas.commit(&stamp);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_seeds_differ_per_run_and_from_the_parent() {
        let seeds: Vec<u64> = (0..8).map(|k| derive_seed(42, k)).collect();
        for (i, a) in seeds.iter().enumerate() {
            assert_ne!(*a, 42);
            for b in &seeds[i + 1..] {
                assert_ne!(a, b);
            }
        }
        assert_eq!(derive_seed(42, 3), derive_seed(42, 3));
    }
}
