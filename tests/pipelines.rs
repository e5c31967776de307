//! Fitting into pipelines: streaming, presets, the library example.

mod common;

use common::{data, scratch_dir};
use std::io::Write;
use std::process::{Command, Stdio};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_scribgen"))
}

#[test]
fn stdin_to_stdout_gives_the_bytes_of_the_file_run() {
    let dir = scratch_dir("stream");
    let input = data("horse.png");
    for format in ["svg", "hpgl"] {
        let file = dir.join(format!("out.{format}"));
        let status = bin()
            .args([
                "draw",
                &input.display().to_string(),
                "-o",
                &file.display().to_string(),
                "--points",
                "300",
                "--margin",
                "20",
                "--quiet",
            ])
            .status()
            .unwrap();
        assert!(status.success());
        let mut child = bin()
            .args([
                "draw", "-", "-o", "-", "--format", format, "--points", "300", "--margin", "20",
                "--quiet",
            ])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        child
            .stdin
            .take()
            .unwrap()
            .write_all(&std::fs::read(&input).unwrap())
            .unwrap();
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(
            out.stdout,
            std::fs::read(&file).unwrap(),
            "{format}: stdout vs file"
        );
        assert!(
            out.stderr.is_empty(),
            "logs go to stderr, and --quiet silences them"
        );
    }
}

#[test]
fn every_bundled_preset_is_a_valid_config() {
    // The presets a user copies and the ones the panel's rounds redraw
    // from: a renamed or retired key must not leave one behind.
    let mut checked = 0;
    for dir in ["examples/presets", "examples/panel"] {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|x| x == "toml") {
                let config = scribgen::Config::from_file(&path, None)
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                config
                    .validate()
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                checked += 1;
            }
        }
    }
    assert!(checked >= 18, "{checked} presets found");
}

#[test]
fn a_preset_applies_and_flags_win() {
    let dir = scratch_dir("preset");
    let preset = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/presets/common-pens.toml"
    );
    let out = dir.join("p.svg");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "draw".to_string(),
            data("horse.png").display().to_string(),
            "-o".into(),
            out.display().to_string(),
        ];
        args.extend([
            "--config".into(),
            preset.into(),
            "--json".into(),
            "--quiet".into(),
        ]);
        args.extend(extra.iter().map(|s| s.to_string()));
        let o = bin().args(&args).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let from_preset = run(&[]);
    assert_eq!(from_preset["config"]["colour"], "separate");
    assert_eq!(from_preset["config"]["pens"].as_array().unwrap().len(), 4);
    assert_eq!(from_preset["config"]["page"], "a4");
    let svg = std::fs::read_to_string(&out).unwrap();
    assert_eq!(svg.matches(r#"inkscape:groupmode="layer""#).count(), 4);
    assert!(
        svg.contains(r#"width="297mm""#),
        "A4, landscape for the landscape horse"
    );
    let overridden = run(&["--points", "400", "--pens", "black:0.3,#d02828:0.5"]);
    assert_eq!(overridden["config"]["points"], 400);
    assert_eq!(overridden["config"]["pens"].as_array().unwrap().len(), 2);
    let svg = std::fs::read_to_string(&out).unwrap();
    assert_eq!(
        svg.matches(r#"inkscape:groupmode="layer""#).count(),
        2,
        "one layer per pen"
    );
    assert_eq!(
        overridden["config"]["page"], "a4",
        "the preset's other settings stay"
    );
    // A typo in a preset is an error that names the file and the line.
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "points = 100\npen_widht_px = 2\n").unwrap();
    let o = bin()
        .args([
            "draw",
            &data("horse.png").display().to_string(),
            "-o",
            &out.display().to_string(),
            "--config",
            &bad.display().to_string(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("line 2") && err.contains("pen_widht_px"),
        "{err}"
    );
}

#[test]
fn the_library_example_runs() {
    // Examples are built by `cargo test`; this one sits beside the tests.
    let exe = std::env::current_exe().unwrap();
    let example = exe
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .join("examples")
        .join("library");
    assert!(example.is_file(), "built example at {}", example.display());
    let dir = scratch_dir("library");
    let out = Command::new(&example)
        .args([
            &data("horse.png").display().to_string(),
            &dir.display().to_string(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("2 layers"));
    let hpgl = std::fs::read_to_string(dir.join("library.hpgl")).unwrap();
    assert!(hpgl.starts_with("IN;") && hpgl.contains("SP2;"));
    assert!(dir.join("library.svg").is_file());
}

#[test]
fn an_animation_alone_needs_no_other_output() {
    // Issue 30: `--animate FILE` was refused without an `-o` too.
    let dir = scratch_dir("animation-alone");
    let input = data("horse.png");
    let (status, _, stderr) = common::scribgen_in(
        &dir,
        &[
            "draw",
            input.to_str().unwrap(),
            "--animate",
            "growing.gif",
            "--points",
            "300",
            "--frames",
            "5",
            "--quiet",
        ],
    );
    assert_eq!(status, 0, "{stderr}");
    assert_eq!(common::files_in(&dir), ["growing.gif"]);
    let gif = std::fs::read(dir.join("growing.gif")).unwrap();
    assert!(gif.starts_with(b"GIF89a"));
}

#[test]
fn each_psnr_says_what_it_measures() {
    // Issue 30.5: the summary, the metadata and the chart gave three PSNRs
    // of one drawing, unlabelled: the written curves' and the polyline's.
    let dir = scratch_dir("psnr-labels");
    let input = data("horse.png");
    let (status, _, stderr) = common::scribgen_in(
        &dir,
        &[
            "draw",
            input.to_str().unwrap(),
            "-o",
            "a.svg",
            "--convergence",
            "c.svg",
            "--points",
            "200",
        ],
    );
    assert_eq!(status, 0, "{stderr}");
    assert!(stderr.contains("dB as written"), "{stderr}");
    let chart = std::fs::read_to_string(dir.join("c.svg")).unwrap();
    assert!(chart.contains("PSNR of the polyline (dB)"));
}
