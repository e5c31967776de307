//! Benchmarks of the optimiser, printed as a Markdown table for BENCHMARKS.md.
//!
//! `cargo run --release --example bench [-- IMAGE]`
//!
//! 1. The default job (2000 points, population 100, 256 px), the
//!    optimisation alone, for every backbone and both growth modes of
//!    ScribGA, on 1 thread and on all cores: median of 5 runs.
//! 2. The scoring kernel side by side with the full-frame reference
//!    evaluator (the oracle the tests use): the same 100 candidate strokes
//!    on a canvas holding the first 1000 strokes of a default drawing.

use kurbo::Point;
use rand::SeedableRng;
use scribgen::canvas::{InkCanvas, Stamp};
use scribgen::optimize::{self, Grow, ProgressiveParams, Rng, SearchSpace};
use scribgen::target::Target;
use scribgen::{Config, optimize::BackboneParams};
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn run_once(target: &Target, algo: &str, grow: Grow, threads: usize) -> (f64, Vec<Point>) {
    let config = Config::default();
    let mut canvas = InkCanvas::new(target);
    let space = SearchSpace::weighted(target.width(), target.demand());
    let mut backbone = optimize::backbone(algo, &BackboneParams::default()).unwrap();
    let mut rng = Rng::seed_from_u64(config.seed);
    let params = ProgressiveParams {
        points: config.points,
        pen_radius: config.pen_width_px / 2.0,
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
    (t.elapsed().as_secs_f64(), run.points)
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

    println!("| job | 1 thread (ms) | {cores} threads (ms) | speed-up |");
    println!("|---|---|---|---|");
    let jobs: Vec<(String, &str, Grow)> = ["ga", "de", "pso", "gsa", "hho", "random"]
        .iter()
        .map(|&a| (format!("{a}, append"), a, Grow::Append))
        .chain(std::iter::once((
            "ga, insert".to_string(),
            "ga",
            Grow::Insert,
        )))
        .collect();
    for (label, algo, grow) in &jobs {
        let mut medians = Vec::new();
        for threads in [1, cores] {
            let times: Vec<f64> = (0..5)
                .map(|_| run_once(&target, algo, *grow, threads).0)
                .collect();
            medians.push(median(times) * 1e3);
        }
        println!(
            "| {label} | {:.0} | {:.0} | {:.2}× |",
            medians[0],
            medians[1],
            medians[0] / medians[1]
        );
    }

    // Kernel side by side: incremental ΔE vs a full-frame recompute.
    let (_, points) = run_once(&target, "ga", Grow::Append, 1);
    let radius = Config::default().pen_width_px / 2.0;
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
        let t = Instant::now();
        let mut sum = 0i64;
        for _ in 0..100 {
            for &c in &candidates {
                canvas.stamp_segment(anchor, c, radius, &mut stamp);
                sum += canvas.delta(&stamp).error;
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
        "\n| scorer (1 thread, mean candidate stroke {mean_len:.0} px) | per candidate (µs) | default job, 200 000 candidates (s) |"
    );
    println!("|---|---|---|");
    println!(
        "| incremental O(segment) | {:.3} | {:.3} |",
        inc * 1e6,
        inc * 2e5
    );
    println!(
        "| full-frame reference | {:.1} | {:.1} (extrapolated) |",
        full * 1e6,
        full * 2e5
    );
    println!("\nratio full-frame / incremental: {:.0}×", full / inc);
}
