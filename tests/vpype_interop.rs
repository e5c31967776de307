//! vpype reads scribgen's layers with their colours and widths (checked
//! with vpype 1.15.0, installed by .ci/run from PyPI).

mod common;

use common::{data, scratch_dir, scribgen};
use std::process::Command;

#[test]
fn vpype_reads_layers_colours_and_widths() {
    let version = Command::new("vpype").arg("--version").output().expect(
        "vpype is not installed: `pip install vpype==1.15.0` (as .ci/run does) to run this test",
    );
    assert!(
        String::from_utf8_lossy(&version.stdout).contains("1.15"),
        "checked against vpype 1.15"
    );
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
