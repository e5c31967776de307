//! The core pipeline end to end: what is written is what was optimised, the
//! drawing traces the subject, and runs are reproducible.

mod common;

use common::load;
use scribgen::Config;
use scribgen::evaluate::metrics;

fn default_drawing(name: &str) -> scribgen::Drawing {
    scribgen::draw(&load(name), &Config::contour(), &mut |_| {}).unwrap()
}

#[test]
fn svg_rendered_by_resvg_matches_the_optimisers_canvas() {
    // The polyline the optimiser scored, written unsmoothed (smoothed
    // curves are held to it in tests/vector_output.rs).
    let polyline = Config {
        smooth: scribgen::Smooth::None,
        ..Config::contour()
    };
    for name in ["camera.png", "horse.png"] {
        let d = scribgen::draw(&load(name), &polyline, &mut |_| {}).unwrap();
        let psnr = common::written_vs_scored_psnr(&d);
        assert!(psnr >= 30.0, "{name}: resvg vs canvas PSNR {psnr:.2} dB");
    }
}

#[test]
fn default_drawings_put_their_ink_on_the_subject_unlike_a_same_ink_random_walk() {
    for name in ["camera.png", "chelsea.png"] {
        let d = default_drawing(name);
        let pen_px = d.layout.pen_width_px(d.document.layers[0].pen.width_mm);
        let walk = scribgen::evaluate::baseline::random_walk_with_ink(
            &d.target,
            d.point_count(),
            pen_px / 2.0,
            d.quality.ink,
            99,
        );
        let walk_quality = metrics::quality(&d.target, &walk, None);
        assert!(
            (walk_quality.ink - d.quality.ink).abs() < 0.1 * d.quality.ink,
            "{name}: walk ink {} vs drawing ink {}",
            walk_quality.ink,
            d.quality.ink
        );
        let (q, w) = (&d.quality, &walk_quality);
        eprintln!(
            "{name}: coverage {:.3} / precision {:.3}, random walk {:.3} / {:.3}",
            q.coverage, q.precision, w.coverage, w.precision
        );
        assert!(
            q.precision >= w.precision + 0.2,
            "{name}: precision {:.3} vs walk {:.3}",
            q.precision,
            w.precision
        );
        assert!(
            q.coverage >= w.coverage + 0.2,
            "{name}: coverage {:.3} vs walk {:.3}",
            q.coverage,
            w.coverage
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
            ..Config::contour()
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
        grow: scribgen::Grow::Insert,
        ..Config::contour()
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

/// A library caller tells failures apart by their kind, not their message.
#[test]
fn library_callers_can_tell_failures_apart() {
    use scribgen::ErrorKind;
    let flat =
        image::DynamicImage::ImageLuma8(image::GrayImage::from_pixel(64, 64, image::Luma([200])));
    let e = scribgen::draw(&flat, &scribgen::Config::contour(), &mut |_| {}).unwrap_err();
    assert_eq!(e.kind, ErrorKind::NothingToDraw);
    let e = scribgen::read::image::probe_bytes(b"not an image", "x")
        .err()
        .unwrap();
    assert_eq!(e.kind, ErrorKind::Decode);
    let missing = std::path::Path::new("/nonexistent/scribgen/x.png");
    let e = scribgen::read::image::probe_file(missing).err().unwrap();
    assert_eq!(
        e.kind,
        ErrorKind::Io {
            path: missing.into()
        }
    );
    assert!(std::error::Error::source(&e).is_some(), "the I/O error");
    let e = scribgen::Config {
        points: 0,
        ..scribgen::Config::contour()
    }
    .validate()
    .unwrap_err();
    assert_eq!((e.exit_code(), e.kind), (2, ErrorKind::Usage));
}
