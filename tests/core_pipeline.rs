//! The core pipeline end to end: what is written is what was optimised, the
//! drawing traces the subject, and runs are reproducible.

mod common;

use common::load;
use scribgen::{Config, metrics};

fn default_drawing(name: &str) -> scribgen::Drawing {
    scribgen::draw(&load(name), &Config::default(), &mut |_| {}).unwrap()
}

#[test]
fn svg_rendered_by_resvg_matches_the_optimisers_canvas() {
    for name in ["camera.png", "horse.png"] {
        let d = default_drawing(name);
        let psnr = common::written_vs_scored_psnr(&d);
        assert!(psnr >= 30.0, "{name}: resvg vs canvas PSNR {psnr:.2} dB");
    }
}

#[test]
fn default_drawings_beat_a_same_ink_random_walk_threefold() {
    for name in ["camera.png", "chelsea.png"] {
        let d = default_drawing(name);
        let f1 = d.quality.edge_r1.f1;
        let pen_px = d.layout.pen_width_px(d.document.layers[0].pen.width_mm);
        let walk = scribgen::baseline::random_walk_with_ink(
            &d.target,
            d.point_count(),
            pen_px / 2.0,
            d.quality.ink,
            99,
        );
        let walk_quality = metrics::quality(&d.target, &walk);
        assert!(
            (walk_quality.ink - d.quality.ink).abs() < 0.1 * d.quality.ink,
            "{name}: walk ink {} vs drawing ink {}",
            walk_quality.ink,
            d.quality.ink
        );
        let walk_f1 = walk_quality.edge_r1.f1;
        eprintln!(
            "{name}: F1 {f1:.3} (recall {:.3}), random walk {walk_f1:.3}",
            d.quality.edge_r1.recall
        );
        assert!(f1 >= 0.6, "{name}: edge F1 {f1:.3}");
        assert!(
            f1 >= 3.0 * walk_f1,
            "{name}: F1 {f1:.3} vs random walk {walk_f1:.3}"
        );
        // Covering the whole subject: most of the edge strength is reached.
        assert!(
            d.quality.edge_r2.recall >= 0.75,
            "{name}: recall(2) {:.3}",
            d.quality.edge_r2.recall
        );
    }
}

#[test]
fn same_seed_same_bytes_other_seed_other_drawing() {
    let image = load("horse.png");
    let svg = |seed| {
        let config = Config {
            seed,
            points: 600,
            ..Config::default()
        };
        let d = scribgen::draw(&image, &config, &mut |_| {}).unwrap();
        scribgen::output::svg::to_svg(&d.document)
    };
    let (a, b, c) = (svg(5), svg(5), svg(6));
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn insert_growth_lays_exactly_the_ink_it_scored() {
    let image = load("horse.png");
    let config = Config {
        points: 500,
        grow: scribgen::optimize::Grow::Insert,
        ..Config::default()
    };
    let d = scribgen::draw(&image, &config, &mut |_| {}).unwrap();
    assert_eq!(d.point_count(), 500);
    // The written path, rendered, is the optimiser's canvas: insertions were
    // placed in the path where they were scored.
    let psnr = common::written_vs_scored_psnr(&d);
    assert!(
        psnr >= 30.0,
        "insert mode: resvg vs canvas PSNR {psnr:.2} dB"
    );
    // The last stats record is the canvas's own error.
    let last = d.runs[0].stats.last().unwrap();
    assert!((last.mse - metrics::mse(&d.target.demand_unit(), &d.darkness)).abs() < 1e-6);
}
