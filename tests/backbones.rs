//! Every backbone draws the subject (issue: all five metaheuristic
//! backbones), and threads never change a result.

mod common;

use common::{data, load, scratch_dir, scribgen};
use scribgen::Config;
use scribgen::evaluate::metrics;

#[test]
fn every_backbone_draws_the_subject_unlike_a_same_ink_random_walk() {
    for name in ["camera.png", "chelsea.png"] {
        let image = load(name);
        for algo in ["ga", "de", "pso", "gsa", "hho"] {
            let config = Config {
                algo: algo.parse().unwrap(),
                ..Config::contour()
            };
            let d = scribgen::draw(&image, &config, &mut |_| {}).unwrap();
            let pen_px = d.layout.pen_width_px(d.document.layers[0].pen.width_mm);
            let walk = scribgen::evaluate::baseline::random_walk_with_ink(
                &d.target,
                d.point_count(),
                pen_px / 2.0,
                d.quality.ink,
                99,
            );
            let w = metrics::quality(&d.target, &walk, None);
            let q = &d.quality;
            eprintln!(
                "{name} {algo}: coverage {:.3}, precision {:.3}, knots {:.3}, random walk {:.3} / {:.3}",
                q.coverage, q.precision, q.knots, w.coverage, w.precision
            );
            // A same-ink random walk covers 0.05–0.08 of the subject.
            assert!(
                q.coverage >= 0.70 && q.coverage >= w.coverage + 0.5,
                "{name} {algo}: coverage {:.3} vs walk {:.3}",
                q.coverage,
                w.coverage
            );
            assert!(
                q.precision >= 0.85,
                "{name} {algo}: precision {:.3}",
                q.precision
            );
            assert!(q.knots <= 0.10, "{name} {algo}: knots {:.3}", q.knots);
            assert!(
                q.precision >= w.precision + 0.2,
                "{name} {algo}: precision {:.3} vs walk {:.3}",
                q.precision,
                w.precision
            );
        }
    }
}

#[test]
fn every_backbone_beats_random_search_on_psnr() {
    let image = load("chelsea.png");
    let psnr = |algo: &str| {
        let config = Config {
            algo: algo.parse().unwrap(),
            points: 1000,
            ..Config::contour()
        };
        scribgen::draw(&image, &config, &mut |_| {})
            .unwrap()
            .quality
            .psnr
    };
    let random = psnr("random");
    for algo in ["ga", "de", "pso", "gsa", "hho"] {
        let p = psnr(algo);
        assert!(
            p > random + 0.5,
            "{algo}: PSNR {p:.2} vs random {random:.2}"
        );
    }
}

/// The SVG and the statistics of `scribgen --threads THREADS draw` of the
/// horse with `flags`, written in `dir` under `name`.
fn drawn_on(
    dir: &std::path::Path,
    name: &str,
    threads: &str,
    flags: &[&str],
) -> (Vec<u8>, Vec<u8>) {
    let out = dir.join(format!("{name}-{threads}.svg"));
    let stats = dir.join(format!("{name}-{threads}.csv"));
    let (out_s, stats_s, horse) = (
        out.display().to_string(),
        stats.display().to_string(),
        data("horse.png").display().to_string(),
    );
    let mut args = vec![
        "--threads",
        threads,
        "draw",
        &horse,
        "-o",
        &out_s,
        "--stats",
        &stats_s,
        "--quiet",
    ];
    args.extend_from_slice(flags);
    let (code, _, err) = scribgen(&args);
    assert_eq!(code, 0, "{err}");
    (std::fs::read(&out).unwrap(), std::fs::read(&stats).unwrap())
}

#[test]
fn one_and_two_threads_give_identical_bytes() {
    let dir = scratch_dir("threads");
    for algo in ["ga", "de", "pso", "gsa", "hho", "random"] {
        let flags = ["--algo", algo, "--points", "400"];
        assert_eq!(
            drawn_on(&dir, algo, "1", &flags),
            drawn_on(&dir, algo, "2", &flags),
            "{algo}: 1 vs 2 threads"
        );
    }
}

/// Independent composite runs go side by side on separate threads: the
/// layers, their order and the statistics are the same on any number.
#[test]
fn composite_runs_side_by_side_give_identical_bytes() {
    let dir = scratch_dir("threads-composite");
    let flags = [
        "--composite",
        "3",
        "--algos",
        "ga,de,pso",
        "--points",
        "600",
    ];
    let one = drawn_on(&dir, "c", "1", &flags);
    for threads in ["2", "3"] {
        assert_eq!(
            one,
            drawn_on(&dir, "c", threads, &flags),
            "1 vs {threads} threads"
        );
    }
}

/// A library caller's progress sees every generation of a composite once,
/// numbered 0, 1, 2, … however the runs were spread over threads.
#[test]
fn composite_progress_counts_every_generation_once() {
    let image = common::load("horse.png");
    let config = scribgen::Config {
        composite: 3,
        points: 300,
        ..scribgen::Config::contour()
    };
    let mut seen = Vec::new();
    scribgen::draw(&image, &config, &mut |s| seen.push(s.generation)).unwrap();
    assert_eq!(seen, (0..300).collect::<Vec<_>>());
}

#[test]
fn compare_writes_every_figure() {
    let dir = scratch_dir("compare");
    let (code, _, err) = scribgen(&[
        "compare",
        "--style",
        "contour",
        &data("horse.png").display().to_string(),
        "-o",
        &dir.display().to_string(),
        "--algos",
        "ga,pso",
        "--points",
        "300",
        "--png-size",
        "256",
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    for f in [
        "ga.svg",
        "ga.png",
        "pso.svg",
        "pso.png",
        "contact-sheet.png",
        "convergence.svg",
        "summary.md",
        "summary.json",
    ] {
        assert!(dir.join(f).is_file(), "missing {f}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let rows = summary["backbones"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[1]["algo"], "pso");
    assert!(rows[0]["edge_f1"].as_f64().unwrap() > 0.3);
    // The table measures the drawing as written: the smoothed measures
    // draw reports for the same settings, exactly (not the optimiser's
    // polyline), and eval of ga.svg agrees.
    let (code, out, err) = scribgen(&[
        "draw",
        "--style",
        "contour",
        &data("horse.png").display().to_string(),
        "-o",
        &dir.join("draw.svg").display().to_string(),
        "--points",
        "300",
        "--json",
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    let drawn: serde_json::Value = serde_json::from_str(&out).unwrap();
    let (written, polyline) = (&drawn["smoothed_quality"], &drawn["quality"]);
    for key in [
        "coverage",
        "edge_coverage",
        "precision",
        "knots",
        "long_strokes",
        "ink",
        "psnr",
        "ssim",
    ] {
        assert_eq!(rows[0][key], written[key], "{key}");
    }
    assert_ne!(rows[0]["psnr"], polyline["psnr"], "not the polyline's");
    let (code, out, err) = scribgen(&[
        "eval",
        &dir.join("ga.svg").display().to_string(),
        "--target",
        &data("horse.png").display().to_string(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let written: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in ["coverage", "edge_coverage", "precision"] {
        let (table, eval) = (
            rows[0][key].as_f64().unwrap(),
            written["quality"][key].as_f64().unwrap(),
        );
        assert!(
            (table - eval).abs() <= 0.01,
            "{key}: summary {table:.3}, eval of ga.svg {eval:.3}"
        );
    }
    let sheet = image::open(dir.join("contact-sheet.png")).unwrap();
    assert!(
        sheet.width() > 4 * sheet.height(),
        "four panels side by side"
    );
    let chart = std::fs::read_to_string(dir.join("convergence.svg")).unwrap();
    assert_eq!(
        chart.matches(r#"stroke-width="1.5""#).count(),
        2,
        "one curve per backbone"
    );
}
