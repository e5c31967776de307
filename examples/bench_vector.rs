//! Benchmark of the vector stage, printed as Markdown lines for
//! BENCHMARKS.md.
//!
//! `cargo run --release --features internals --example bench_vector`
//!
//! A seeded drawing of 20,000 points in 50 strokes on A4 (a 256 × 256 px
//! working raster inside 10 mm margins): each stroke is smoothed and fitted
//! at 0.1 mm, the strokes are joined and ordered, and the document is
//! written as SVG. Median of 11 runs, on one thread. Two drawings: a wiggly
//! walk (about 0.7 mm steps, gentle turns) and a scribble like the
//! optimiser's (about 5 mm steps, sharp zigzags), where fitting can merge
//! little.

use kurbo::{Point, Vec2};
use scribgen::document::{Document, Layer, Pen};
use scribgen::internals::{Smoothing, join, order, pen_up_mm, smooth};
use scribgen::output::svg::to_svg;
use scribgen::{Layout, Orientation, PageSize};
use std::time::Instant;

const STROKES: usize = 50;
const POINTS_PER_STROKE: usize = 400;
const RUNS: usize = 11;
const RASTER_PX: u32 = 256;

/// A seeded generator of uniform numbers in [0, 1).
fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `STROKES` walks in working pixels, bouncing off the raster's edges: steps
/// of `step_px` (± half), heading turning by up to `max_turn` radians a step.
fn drawing(step_px: f64, max_turn: f64, seed: u64) -> Vec<Vec<Point>> {
    let mut next = uniform(seed);
    let size = f64::from(RASTER_PX);
    (0..STROKES)
        .map(|_| {
            let mut p = Point::new(size * next(), size * next());
            let mut heading = std::f64::consts::TAU * next();
            (0..POINTS_PER_STROKE)
                .map(|_| {
                    heading += (2.0 * next() - 1.0) * max_turn;
                    p += Vec2::from_angle(heading) * step_px * (0.5 + next());
                    p.x = bounce(p.x, size);
                    p.y = bounce(p.y, size);
                    p
                })
                .collect()
        })
        .collect()
}

fn bounce(v: f64, size: f64) -> f64 {
    if v < 0.0 {
        -v
    } else if v > size {
        2.0 * size - v
    } else {
        v
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Times per stage (ms) of one pass, and what it made.
struct Pass {
    smooth_ms: f64,
    join_ms: f64,
    order_ms: f64,
    svg_ms: f64,
    cubics: usize,
    pen_up_before: f64,
    pen_up_after: f64,
    svg_bytes: usize,
}

fn pass(strokes_mm: &[Vec<Point>], layout: &Layout, smoothing: Smoothing) -> Pass {
    let t = Instant::now();
    let smoothed: Vec<_> = strokes_mm.iter().map(|s| smooth(s, smoothing)).collect();
    let smooth_ms = t.elapsed().as_secs_f64() * 1e3;
    let cubics = smoothed.iter().map(|p| p.segments().count()).sum();
    let pen_up_before = pen_up_mm(&smoothed);
    let t = Instant::now();
    let joined = join(smoothed, 0.1);
    let join_ms = t.elapsed().as_secs_f64() * 1e3;
    let t = Instant::now();
    let ordered = order(joined);
    let order_ms = t.elapsed().as_secs_f64() * 1e3;
    let pen_up_after = pen_up_mm(&ordered);
    let t = Instant::now();
    let doc = Document {
        width_mm: layout.width_mm(),
        height_mm: layout.height_mm(),
        layers: vec![Layer {
            pen: Pen {
                number: 1,
                color: "black".into(),
                width_mm: 0.3,
            },
            paths: ordered,
        }],
        frame: layout.frame(),
        metadata: vec![("generator".into(), "bench_vector".into())],
    };
    let svg = to_svg(&doc);
    let svg_ms = t.elapsed().as_secs_f64() * 1e3;
    Pass {
        smooth_ms,
        join_ms,
        order_ms,
        svg_ms,
        cubics,
        pen_up_before,
        pen_up_after,
        svg_bytes: svg.len(),
    }
}

fn main() {
    let layout = Layout::fit(
        RASTER_PX,
        RASTER_PX,
        PageSize::A4,
        Orientation::Portrait,
        10.0,
    )
    .expect("A4 has room");
    let frame = layout.frame();
    println!(
        "{} points in {STROKES} strokes on A4 ({RASTER_PX} px raster, {:.3} mm/px), median of {RUNS} runs (ms)\n",
        STROKES * POINTS_PER_STROKE,
        layout.mm_per_px()
    );
    println!(
        "| drawing | smooth + fit 0.1 mm | join | order | SVG | total | Catmull-Rom → fitted cubics | pen-up before → after order | SVG size |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (label, step_px, max_turn, seed) in [
        ("wiggly walk", 1.0, 0.5, 1),
        ("zigzag scribble", 7.0, 2.5, 2),
    ] {
        let strokes_mm: Vec<Vec<Point>> = drawing(step_px, max_turn, seed)
            .into_iter()
            .map(|s| s.into_iter().map(|p| frame * p).collect())
            .collect();
        let catmull_rom = pass(&strokes_mm, &layout, Smoothing::CatmullRom).cubics;
        let fit = Smoothing::Fit { tolerance_mm: 0.1 };
        let passes: Vec<Pass> = (0..RUNS).map(|_| pass(&strokes_mm, &layout, fit)).collect();
        let stage = |f: fn(&Pass) -> f64| median(passes.iter().map(f).collect());
        let total = |p: &Pass| p.smooth_ms + p.join_ms + p.order_ms + p.svg_ms;
        let fastest = passes.iter().map(total).fold(f64::INFINITY, f64::min);
        let last = &passes[RUNS - 1];
        println!(
            "| {label} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} (fastest {fastest:.2}) | {catmull_rom} → {} ({:.0} % fewer) | {:.0} → {:.0} mm | {:.0} kB |",
            stage(|p| p.smooth_ms),
            stage(|p| p.join_ms),
            stage(|p| p.order_ms),
            stage(|p| p.svg_ms),
            stage(total),
            last.cubics,
            100.0 * (1.0 - last.cubics as f64 / catmull_rom as f64),
            last.pen_up_before,
            last.pen_up_after,
            last.svg_bytes as f64 / 1e3,
        );
    }
}
