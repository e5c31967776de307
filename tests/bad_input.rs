//! Bad input: one clear line naming the problem, the right exit code, no
//! panic, and no output file created or overwritten.

mod common;

use common::{data, files_in, scratch_dir, scribgen};
use std::path::Path;

/// Runs `draw` with `args`, writing to `out` in a fresh folder; checks the
/// exit code, that stderr is one line mentioning `needle`, and that the
/// folder holds exactly `before` afterwards.
fn refuses(test: &str, setup: impl FnOnce(&Path) -> Vec<String>, code: i32, needle: &str) {
    let dir = scratch_dir(test);
    let args = setup(&dir);
    let before = files_in(&dir);
    let contents: Vec<Vec<u8>> = before
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .collect();
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let (status, _, stderr) = scribgen(&argv);
    assert_eq!(status, code, "{test}: exit code; stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{test}: panic: {stderr}");
    assert!(
        stderr.to_lowercase().contains(&needle.to_lowercase()),
        "{test}: message {stderr:?} lacks {needle:?}"
    );
    if code == 1 {
        assert_eq!(
            stderr.trim_end().lines().count(),
            1,
            "{test}: one line: {stderr:?}"
        );
    }
    assert_eq!(files_in(&dir), before, "{test}: files changed");
    for (f, c) in before.iter().zip(contents) {
        assert_eq!(
            std::fs::read(dir.join(f)).unwrap(),
            c,
            "{test}: {f} was overwritten"
        );
    }
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

fn camera() -> String {
    s(&data("camera.png"))
}

#[test]
fn missing_input() {
    refuses(
        "missing",
        |d| {
            vec![
                "draw".into(),
                s(&d.join("nope.png")),
                "-o".into(),
                s(&d.join("out.svg")),
            ]
        },
        1,
        "cannot read",
    );
}

#[test]
fn undecodable_input() {
    refuses(
        "undecodable",
        |d| {
            std::fs::write(d.join("text.png"), "this is not an image").unwrap();
            vec![
                "draw".into(),
                s(&d.join("text.png")),
                "-o".into(),
                s(&d.join("out.svg")),
            ]
        },
        1,
        "cannot decode",
    );
}

#[test]
fn truncated_png() {
    refuses(
        "truncated",
        |d| {
            let bytes = std::fs::read(data("camera.png")).unwrap();
            std::fs::write(d.join("cut.png"), &bytes[..bytes.len() / 3]).unwrap();
            vec![
                "draw".into(),
                s(&d.join("cut.png")),
                "-o".into(),
                s(&d.join("out.svg")),
            ]
        },
        1,
        "cannot decode",
    );
}

#[test]
fn unknown_output_extension() {
    refuses(
        "ext",
        |d| vec!["draw".into(), camera(), "-o".into(), s(&d.join("out.bmp"))],
        2,
        ".svg, .png, .hpgl",
    );
}

#[test]
fn zero_points() {
    refuses(
        "points",
        |d| {
            vec![
                "draw".into(),
                camera(),
                "-o".into(),
                s(&d.join("out.svg")),
                "--points".into(),
                "0".into(),
            ]
        },
        2,
        "--points",
    );
}

#[test]
fn population_of_one() {
    refuses(
        "pop",
        |d| {
            vec![
                "draw".into(),
                camera(),
                "-o".into(),
                s(&d.join("out.svg")),
                "--population".into(),
                "1".into(),
            ]
        },
        2,
        "--population",
    );
}

#[test]
fn non_finite_number() {
    refuses(
        "nan",
        |d| {
            vec![
                "draw".into(),
                camera(),
                "-o".into(),
                s(&d.join("out.svg")),
                "--sigma".into(),
                "NaN".into(),
            ]
        },
        2,
        "--sigma",
    );
    refuses(
        "inf",
        |d| {
            vec![
                "draw".into(),
                camera(),
                "-o".into(),
                s(&d.join("out.svg")),
                "--pen-width".into(),
                "inf".into(),
            ]
        },
        2,
        "--pen-width",
    );
}

#[test]
fn unknown_algorithm() {
    refuses(
        "algo",
        |d| {
            vec![
                "draw".into(),
                camera(),
                "-o".into(),
                s(&d.join("out.svg")),
                "--algo".into(),
                "annealing".into(),
            ]
        },
        2,
        "choose one of",
    );
}

#[test]
fn output_folder_missing() {
    refuses(
        "nofolder",
        |d| {
            vec![
                "draw".into(),
                camera(),
                "-o".into(),
                s(&d.join("no/such/out.svg")),
            ]
        },
        1,
        "does not exist",
    );
}

#[test]
fn output_equal_to_input() {
    refuses(
        "same",
        |d| {
            std::fs::copy(data("camera.png"), d.join("in.png")).unwrap();
            vec![
                "draw".into(),
                s(&d.join("in.png")),
                "-o".into(),
                s(&d.join("in.png")),
            ]
        },
        2,
        "is the input",
    );
}

#[test]
fn flat_image_has_nothing_to_draw() {
    refuses(
        "flat",
        |d| {
            image::GrayImage::from_pixel(50, 40, image::Luma([128]))
                .save(d.join("flat.png"))
                .unwrap();
            vec![
                "draw".into(),
                s(&d.join("flat.png")),
                "-o".into(),
                s(&d.join("out.svg")),
            ]
        },
        1,
        "nothing to draw",
    );
}

#[test]
fn existing_output_is_kept_when_a_run_fails() {
    refuses(
        "keep",
        |d| {
            std::fs::write(d.join("out.svg"), "previous drawing").unwrap();
            std::fs::write(d.join("bad.png"), "garbage").unwrap();
            vec![
                "draw".into(),
                s(&d.join("bad.png")),
                "-o".into(),
                s(&d.join("out.svg")),
            ]
        },
        1,
        "cannot decode",
    );
}

#[test]
fn a_good_run_writes_every_output_and_no_temporary_file() {
    let dir = scratch_dir("good");
    let (code, _, stderr) = scribgen(&[
        "draw",
        &camera(),
        "-o",
        &s(&dir.join("a.svg")),
        "-o",
        &s(&dir.join("a.png")),
        "--target-out",
        &s(&dir.join("t.png")),
        "--points",
        "300",
        "--quiet",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(files_in(&dir), ["a.png", "a.svg", "t.png"]);
    assert!(image::open(dir.join("a.png")).is_ok());
    assert!(
        std::fs::read_to_string(dir.join("a.svg"))
            .unwrap()
            .starts_with("<svg")
    );
}
