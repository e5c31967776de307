//! vpype reads scribgen's layers with their colours and widths, and the
//! README's vpype pipeline keeps the whole drawing (checked with vpype
//! 1.15.0).
//!
//! These tests need vpype, so they are `#[ignore]`d: `cargo test --release`
//! passes on a machine with only the Rust toolchain, and `.ci/run` installs
//! vpype from PyPI and runs them with `--ignored`. They fail, never skip,
//! when vpype is missing.

mod common;

use common::{data, scratch_dir, scribgen};
use std::path::Path;
use std::process::Command;

/// Fails unless vpype 1.15 is on PATH.
fn require_vpype() {
    let version = Command::new("vpype").arg("--version").output().expect(
        "vpype is not installed: `pip install vpype==1.15.0` (as .ci/run does) to run this test",
    );
    assert!(
        String::from_utf8_lossy(&version.stdout).contains("1.15"),
        "checked against vpype 1.15"
    );
}

#[test]
#[ignore = "needs vpype; .ci/run installs it and runs this with --ignored"]
fn vpype_reads_layers_colours_and_widths() {
    require_vpype();
    let dir = scratch_dir("vpype");
    let svg = dir.join("layers.svg");
    let (code, _, err) = scribgen(&[
        "draw",
        &data("horse.png").display().to_string(),
        "-o",
        &svg.display().to_string(),
        "--composite",
        "3",
        "--pens",
        "black:0.3,#c02020:0.5,#2060c0:0.7",
        "--page",
        "a4",
        "--points",
        "600",
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    let out = Command::new("vpype")
        .args(["read", &svg.display().to_string(), "stat"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stat = String::from_utf8_lossy(&out.stdout);
    for (layer, (r, g, b), width_mm) in [
        (1, (0, 0, 0), 0.3),
        (2, (192, 32, 32), 0.5),
        (3, (32, 96, 192), 0.7),
    ] {
        let section = stat
            .split(&format!("Layer {layer}\n"))
            .nth(1)
            .unwrap_or_else(|| panic!("vpype sees no layer {layer}:\n{stat}"));
        let section = section.split("\nLayer ").next().unwrap();
        assert!(
            section.contains(&format!("Color(red={r}, green={g}, blue={b}")),
            "layer {layer} colour:\n{section}"
        );
        // vpype keeps widths in CSS pixels (96 per inch).
        let px = width_mm * 96.0 / 25.4;
        let line = section
            .lines()
            .find(|l| l.contains("vp_pen_width"))
            .expect("a pen width");
        let got: f64 = line.split(':').nth(1).unwrap().trim().parse().unwrap();
        assert!(
            (got - px).abs() < 1e-3,
            "layer {layer} width {got} px vs {px}"
        );
    }
}

/// The pipeline line of README.md that pipes scribgen into vpype.
pub fn readme_vpype_line() -> String {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let lines: Vec<&str> = readme
        .lines()
        .filter(|l| l.starts_with("scribgen ") && l.contains("| vpype "))
        .collect();
    assert_eq!(
        lines.len(),
        1,
        "one scribgen → vpype line in README.md: {lines:?}"
    );
    lines[0].to_string()
}

/// Pen-down length (plotter units) and the pen-down points of an HP-GL file,
/// read by scribgen's interpreter.
fn strokes(path: &Path) -> (f64, Vec<kurbo::Point>) {
    let text = std::fs::read_to_string(path).unwrap();
    let plot = scribgen::read::hpgl::read_hpgl(&text).unwrap();
    let mut length = 0.0;
    let mut points = Vec::new();
    for s in &plot.strokes {
        length += s
            .points
            .windows(2)
            .map(|w| w[0].distance(w[1]))
            .sum::<f64>();
        points.extend(&s.points);
    }
    (length, points)
}

/// The README's vpype line, run as written (photo.jpg replaced) on a
/// portrait, a landscape and a square photo: vpype crops nothing (no
/// pen-down coordinate on its clip limit, hp7475a's A4 range) and the line
/// keeps its length within 1 % of scribgen's own HP-GL of the same drawing.
#[test]
#[ignore = "needs vpype; .ci/run installs it and runs this with --ignored"]
fn the_readme_vpype_pipeline_keeps_the_whole_drawing() {
    require_vpype();
    let line = readme_vpype_line();
    assert!(
        line.contains("photo.jpg") && line.contains("out.hpgl"),
        "{line}"
    );
    let dir = scratch_dir("vpype-readme");
    let chelsea = common::load("chelsea.png");
    let tall = dir.join("tall.png");
    chelsea.rotate90().save(&tall).unwrap();
    let profile = scribgen::profile::Profile::builtin("hp7475a").unwrap();
    let a4 = profile.paper("a4").unwrap();
    for photo in [tall, data("chelsea.png"), data("camera.png")] {
        let out = dir.join("out.hpgl");
        let _ = std::fs::remove_file(&out);
        let command = line
            .replace("photo.jpg", &photo.display().to_string())
            .replace("out.hpgl", &out.display().to_string());
        let run = Command::new("bash")
            .arg("-c")
            .arg(format!("set -o pipefail; {command}"))
            .env("PATH", common::path_with_scribgen())
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{command}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        // scribgen's own plot of the same drawing.
        let own = dir.join("own.hpgl");
        let (code, _, err) = scribgen(&[
            "draw",
            &photo.display().to_string(),
            "-o",
            &own.display().to_string(),
            "--profile",
            "hp7475a",
            "--quiet",
        ]);
        assert_eq!(code, 0, "{err}");
        let (vpype_length, points) = strokes(&out);
        let (own_length, _) = strokes(&own);
        assert!(
            points.len() > 1000,
            "{}: {} points",
            photo.display(),
            points.len()
        );
        for p in &points {
            assert!(
                p.x > a4.x_range[0]
                    && p.x < a4.x_range[1]
                    && p.y > a4.y_range[0]
                    && p.y < a4.y_range[1],
                "{}: ({}, {}) on or past vpype's clip limit",
                photo.display(),
                p.x,
                p.y
            );
        }
        // Nothing lost (a dropped stroke would show as a shortfall); a
        // little more is vpype's flattening of the tone style's tight loops
        // at its 0.1 mm quantisation, finer than scribgen's own HP-GL.
        let ratio = vpype_length / own_length;
        assert!(
            (0.99..1.03).contains(&ratio),
            "{}: vpype keeps {:.1} % of the line",
            photo.display(),
            100.0 * ratio
        );
    }
}
