//! Benchmarks of the optimiser, printed as a Markdown table for BENCHMARKS.md.
//!
//! `cargo run --release --example bench [-- IMAGE]`
//!
//! 1. The default job (2000 points, population 100, 256 px), the
//!    optimisation alone, for every backbone and both growth modes of
//!    ScribGA, on 1 thread and on all cores: median of 15 runs after one
//!    untimed warm-up run each, jobs and thread counts taking turns so that
//!    a slow spell of the machine hits them all. The speed-up is given as
//!    the ratio of the medians and as the median of each round's ratio
//!    (the two runs of a round are back to back).
//! 2. The scoring kernel side by side with the full-frame reference
//!    evaluator (the oracle the tests use): the same 100 candidate strokes
//!    (half near the line's end, half anywhere, as the driver's immigrants)
//!    on a canvas holding the first 1000 strokes of a default drawing; and
//!    the default job against the same job's evaluations scored full-frame.

use kurbo::Point;
use rand::SeedableRng;
use scribgen::canvas::{InkCanvas, Stamp};
use scribgen::optimize::{self, Grow, ProgressiveParams, Rng, SearchSpace};
use scribgen::target::Target;
use scribgen::{Config, optimize::BackboneParams};
use std::time::Instant;

/// Timed runs per job and thread count, after one warm-up run.
const RUNS: usize = 15;
/// The default pen (1 mm) on the default page (256 mm for 256 px).
const DEFAULT_PEN_PX: f64 = 1.0;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Seconds, the path and the evaluation count of one run.
fn run_once(target: &Target, algo: &str, grow: Grow, threads: usize) -> (f64, Vec<Point>, u64) {
    let config = Config::default();
    let mut canvas = InkCanvas::new(target);
    let space = SearchSpace::weighted(target.width(), target.demand());
    let mut backbone = optimize::backbone(algo, &BackboneParams::default()).unwrap();
    let mut rng = Rng::seed_from_u64(config.seed);
    let params = ProgressiveParams {
        points: config.points,
        pen_radius: DEFAULT_PEN_PX / 2.0,
        grow,
        max_jump: None,
        lookahead: config.lookahead,
        immigrants: (config.immigrants * config.backbone.population as f64).round() as usize,
        threads,
    };
    let t = Instant::now();
    let run = optimize::progressive(
        &mut canvas,
        &space,
        backbone.as_mut(),
        &params,
        &mut rng,
        &mut |_| {},
    );
    let seconds = t.elapsed().as_secs_f64();
    let evaluations = run.stats.last().map_or(0, |s| s.evaluations);
    (seconds, run.points, evaluations)
}

fn main() {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "tests/data/camera.png".into());
    let image = image::open(&path).expect("readable image");
    let target = Target::from_image(&image, &Config::default().target);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "image: {path} ({}×{} working px), {cores} cores\n",
        target.width(),
        target.height()
    );

    println!("| job | 1 thread (ms) | {cores} threads (ms) | speed-up | speed-up, paired |");
    println!("|---|---|---|---|---|");
    let jobs: Vec<(String, &str, Grow)> = ["ga", "de", "pso", "gsa", "hho", "random"]
        .iter()
        .map(|&a| (format!("{a}, append"), a, Grow::Append))
        .chain(std::iter::once((
            "ga, insert".to_string(),
            "ga",
            Grow::Insert,
        )))
        .collect();
    // Round-robin over the jobs, so that a slow spell of the machine (its
    // speed drifts by up to a fifth) hits every job alike instead of one.
    let mut times = vec![[Vec::new(), Vec::new()]; jobs.len()];
    for run in 0..=RUNS {
        for ((_, algo, grow), job_times) in jobs.iter().zip(&mut times) {
            for (slot, threads) in [1, cores].into_iter().enumerate() {
                let seconds = run_once(&target, algo, *grow, threads).0;
                // Run 0 warms up the allocator, the caches and the cores.
                if run > 0 {
                    job_times[slot].push(seconds);
                }
            }
        }
    }
    let mut ga_job = (0.0, 0.0);
    for ((label, ..), job_times) in jobs.iter().zip(times) {
        // Each round times a job on 1 thread and then on all cores, back
        // to back: the median of those pairs' ratios is the speed-up least
        // moved by a slow spell that hits some rounds and not others.
        let [ones, alls] = &job_times;
        let paired = median(ones.iter().zip(alls).map(|(one, all)| one / all).collect());
        let [one, all] = job_times.map(|t| median(t) * 1e3);
        if label == "ga, append" {
            ga_job = (one, all);
        }
        println!(
            "| {label} | {one:.1} | {all:.1} | {:.2}× | {paired:.2}× |",
            one / all
        );
    }

    // Kernel side by side: incremental ΔE vs a full-frame recompute.
    let (_, points, evaluations) = run_once(&target, "ga", Grow::Append, 1);
    let radius = DEFAULT_PEN_PX / 2.0;
    let mut canvas = InkCanvas::new(&target);
    let mut stamp = Stamp::new();
    for w in points[..1000].windows(2) {
        canvas.stamp_segment(w[0], w[1], radius, &mut stamp);
        canvas.commit(&stamp);
    }
    let space = SearchSpace::weighted(target.width(), target.demand());
    let mut rng = Rng::seed_from_u64(3);
    let anchor = points[999];
    let candidates: Vec<Point> = (0..100)
        .map(|i| {
            if i % 2 == 0 {
                space.sample_near(anchor, 25.6, &mut rng)
            } else {
                space.sample(&mut rng)
            }
        })
        .collect();
    let mut incremental = Vec::new();
    let mut reference = Vec::new();
    for _ in 0..7 {
        // The optimiser's hot path: the fused scorer, no stamp built.
        let t = Instant::now();
        let mut sum = 0i64;
        for _ in 0..100 {
            for &c in &candidates {
                sum += canvas.score_segment(anchor, c, radius).error;
            }
        }
        incremental.push(t.elapsed().as_secs_f64() / 10_000.0);
        let t = Instant::now();
        let mut check = 0i64;
        for &c in &candidates {
            canvas.stamp_segment(anchor, c, radius, &mut stamp);
            check += canvas.full_frame_error_with(&stamp) - canvas.error();
        }
        reference.push(t.elapsed().as_secs_f64() / 100.0);
        assert_eq!(sum, 100 * check, "incremental and full-frame scores agree");
    }
    let (inc, full) = (median(incremental), median(reference));
    let mean_len = candidates.iter().map(|c| c.distance(anchor)).sum::<f64>() / 100.0;
    println!(
        "\n| scorer (1 thread, mean candidate stroke {mean_len:.0} px) | per candidate (µs) |"
    );
    println!("|---|---|");
    println!("| incremental O(segment) | {:.3} |", inc * 1e6);
    println!("| full-frame reference | {:.1} |", full * 1e6);
    println!(
        "\nratio full-frame / incremental, per candidate: {:.0}×",
        full / inc
    );
    let evaluations = evaluations as f64;
    println!(
        "default job ({evaluations} evaluations) scored full-frame: {:.1} s (extrapolated); \
         measured job: {:.0} ms on 1 thread ({:.0}×), {:.0} ms on {cores} ({:.0}×)",
        full * evaluations,
        ga_job.0,
        full * evaluations / (ga_job.0 * 1e-3),
        ga_job.1,
        full * evaluations / (ga_job.1 * 1e-3),
    );
}
