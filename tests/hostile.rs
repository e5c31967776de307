//! Hostile input and faults (issue 18): every class of defect the outside
//! test found, each with cases beyond the one reported. A refusal is one
//! line on stderr with exit 2 (usage) or 1 (runtime), never a panic (101)
//! or an abort (134), and leaves no file created or changed.

mod common;

use common::{data, files_in, refused, scratch_dir, scribgen_in, snapshot};
use std::path::Path;
use std::process::{Command, Stdio};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_scribgen"))
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

fn horse() -> String {
    s(&data("horse.png"))
}

#[test]
fn preset_values_are_checked_like_their_flags() {
    let dir = scratch_dir("hostile-presets");
    let cases: &[(&str, &str)] = &[
        ("[target]\nhigh_percentile = 2.0\n", "high_percentile"),
        ("[target]\nhigh_percentile = inf\n", "high_percentile"),
        ("[target]\nhigh_percentile = 1e20\n", "high_percentile"),
        ("[target]\nlow_fraction = nan\n", "low_fraction"),
        ("[target]\nlow_fraction = 1e30\n", "low_fraction"),
        ("[target]\nsigma = -1.0\n", "--sigma"),
        ("[target]\nresolution = 100000\n", "--resolution"),
        ("[target]\nhigh_percentil = 0.5\n", "unknown field"),
        ("[target]\nground = -1.0\n", "target.ground"),
        (
            "[target]\nground = 1.0\ninhibition = 0.0\n",
            "target.inhibition above 0",
        ),
        (
            "style = \"paper\"\n[target]\nground = 1.0\n",
            "target.ground",
        ),
        ("[[pens]]\ncolor = \"black\"\nwidth_mm = nan\n", "width"),
        ("[[pens]]\ncolor = \"black\"\nwidth_mm = -1.0\n", "width"),
        ("[[pens]]\ncolor = \"black\"\nwidth_mm = 0.0\n", "width"),
        ("[[pens]]\ncolor = \"black\"\nwidth_mm = 1e300\n", "width"),
        ("[[pens]]\ncolor = \"black\"\nwidth_mm = 5000.0\n", "width"),
        ("[[pens]]\ncolor = \"\"\nwidth_mm = 0.3\n", "colour"),
        ("[[pens]]\ncolor = \"blak\"\nwidth_mm = 0.3\n", "colour"),
        ("[[pens]]\ncolor = \"url(#x)\"\nwidth_mm = 0.3\n", "colour"),
        ("points = 0\n", "--points"),
        ("lookahead = nan\n", "--lookahead"),
        ("margin_mm = -5.0\n", "--margin"),
        ("page = \"1e300x1e300mm\"\n", "--page"),
        ("[backbone]\npopulation = 1\n", "--population"),
        ("[backbone.ga]\nmutation_rate = 2.0\n", "--mutation-rate"),
    ];
    for (i, (preset, needle)) in cases.iter().enumerate() {
        let name = format!("p{i}.toml");
        std::fs::write(dir.join(&name), preset).unwrap();
        refused(
            &dir,
            &[
                "draw",
                &horse(),
                "-o",
                "out.svg",
                "--config",
                &name,
                "--points",
                "20",
            ][..if preset.starts_with("points") { 6 } else { 8 }],
            2,
            needle,
        );
    }
    // A flag given on the command line wins over the preset's bad value.
    std::fs::write(dir.join("bad-sigma.toml"), "[target]\nsigma = -1.0\n").unwrap();
    let (code, _, err) = scribgen_in(
        &dir,
        &[
            "draw",
            &horse(),
            "-o",
            "ok.svg",
            "--config",
            "bad-sigma.toml",
            "--sigma",
            "1",
            "--points",
            "20",
            "-q",
        ],
    );
    assert_eq!(code, 0, "{err}");
}

#[test]
fn library_calls_are_checked_by_the_same_path() {
    let image = common::load("horse.png");
    let mut config = scribgen::Config {
        points: 20,
        ..scribgen::Config::contour()
    };
    config.target.high_percentile = 2.0;
    let e = scribgen::draw(&image, &config, &mut |_| {}).unwrap_err();
    assert!(e.message.contains("high_percentile"), "{e}");
    config.target.high_percentile = 0.98;
    config.pens = vec![scribgen::document::PenSpec {
        color: "notacolour".into(),
        width_mm: 0.3,
    }];
    let e = scribgen::draw(&image, &config, &mut |_| {}).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.message.contains("CSS colour name"), "{e}");
}

#[test]
fn unknown_pen_colours_are_usage_errors_naming_the_accepted_forms() {
    // Issue 17.2.
    let dir = scratch_dir("hostile-colours");
    for pens in [
        "notacolour:0.3",
        "blak:0.3",
        "black:0.3,reed:0.5",
        "#12345:0.3",
        "#ggg:0.3",
    ] {
        refused(
            &dir,
            &[
                "draw",
                &horse(),
                "-o",
                "out.png",
                "--pens",
                pens,
                "--points",
                "20",
            ],
            2,
            "CSS colour name",
        );
    }
    let (code, _, err) = scribgen_in(
        &dir,
        &[
            "draw",
            &horse(),
            "-o",
            "ok.svg",
            "--pens",
            "SteelBlue:0.3,#c02020:0.5,#abc:0.4",
            "--composite",
            "3",
            "--points",
            "30",
            "-q",
        ],
    );
    assert_eq!(code, 0, "{err}");
}

#[test]
fn a_pen_wider_than_the_scorer_takes_is_refused() {
    let dir = scratch_dir("hostile-wide-pen");
    refused(
        &dir,
        &[
            "draw",
            &horse(),
            "-o",
            "out.svg",
            "--page",
            "20x20mm",
            "--margin",
            "0",
            "--pens",
            "black:19",
        ],
        2,
        "working pixels wide",
    );
}

/// An SVG drawn by scribgen with `key`'s metadata value replaced.
fn svg_with(dir: &Path, key: &str, value: &str) -> String {
    let path = dir.join("h.svg");
    if !path.exists() {
        let (code, _, err) = scribgen_in(
            dir,
            &["draw", &horse(), "-o", "h.svg", "--points", "50", "-q"],
        );
        assert_eq!(code, 0, "{err}");
    }
    let text = std::fs::read_to_string(&path).unwrap();
    let from = format!("\"{key}\":\"");
    let at = text
        .find(&from)
        .unwrap_or_else(|| panic!("{key} in metadata"))
        + from.len();
    let end = at + text[at..].find('"').unwrap();
    let name = format!("edited-{key}-{}.svg", value.replace(['/', '.'], "_"));
    std::fs::write(
        dir.join(&name),
        format!("{}{value}{}", &text[..at], &text[end..]),
    )
    .unwrap();
    name
}

#[test]
fn eval_metadata_is_untrusted_and_explicit_flags_win() {
    let dir = scratch_dir("hostile-eval-meta");
    let (_, reference, _) = {
        svg_with(&dir, "sigma", "1");
        scribgen_in(&dir, &["eval", "h.svg", "--target", &horse(), "--json"])
    };
    for (key, value) in [
        ("sigma", "inf"),
        ("sigma", "1e9"),
        ("sigma", "NaN"),
        ("sigma", "-1"),
        ("sigma", "x"),
        ("resolution", "1e30"),
        ("resolution", "-1"),
        ("resolution", "NaN"),
        ("resolution", "4097"),
        ("resolution", "25.5"),
    ] {
        let name = svg_with(&dir, key, value);
        refused(
            &dir,
            &["eval", &name, "--target", &horse()],
            1,
            &format!("--{key}"),
        );
    }
    // The flag overrides the metadata, and scores equal the untouched file's.
    let name = svg_with(&dir, "sigma", "inf");
    let (code, out, err) = scribgen_in(
        &dir,
        &[
            "eval",
            &name,
            "--target",
            &horse(),
            "--json",
            "--sigma",
            "1",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let quality =
        |json: &str| serde_json::from_str::<serde_json::Value>(json).unwrap()["quality"].clone();
    assert_eq!(quality(&out), quality(&reference));
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_or_closed_stdout_is_an_error_not_a_panic() {
    let dir = scratch_dir("hostile-stdout");
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    let cases: Vec<Vec<String>> = vec![
        vec![
            "draw".into(),
            horse(),
            "-o".into(),
            "x.svg".into(),
            "--points".into(),
            "20".into(),
            "--json".into(),
            "-q".into(),
        ],
        vec![
            "draw".into(),
            horse(),
            "-o".into(),
            "-".into(),
            "--points".into(),
            "20".into(),
            "-q".into(),
        ],
        vec!["profiles".into()],
        vec!["profiles".into(), "hp7475a".into()],
        vec!["--help".into()],
        vec!["draw".into(), "--help".into()],
        vec!["--version".into()],
    ];
    for args in &cases {
        let out = bin()
            .args(args)
            .current_dir(&dir)
            .stdout(full())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("cannot write to stdout"), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        // A reader that is gone (closed before the child starts): a quiet
        // exit 1.
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let out = bin()
            .args(args)
            .current_dir(&dir)
            .stdout(writer)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?} | true: {err}");
        assert!(
            !err.contains("panicked") && !err.contains("error"),
            "{args:?}: {err}"
        );
    }
}

#[cfg(unix)]
#[test]
fn every_read_has_a_size_limit() {
    let dir = scratch_dir("hostile-read-limits");
    std::os::unix::fs::symlink("/dev/zero", dir.join("zero.toml")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", dir.join("zero.svg")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", dir.join("zero.hpgl")).unwrap();
    let started = std::time::Instant::now();
    refused(
        &dir,
        &["draw", &horse(), "-o", "o.svg", "--config", "zero.toml"],
        1,
        "1 MiB",
    );
    refused(
        &dir,
        &["draw", &horse(), "-o", "o.hpgl", "--profile", "zero.toml"],
        1,
        "1 MiB",
    );
    refused(&dir, &["profiles", "zero.toml"], 1, "1 MiB");
    refused(
        &dir,
        &["eval", "zero.svg", "--target", &horse()],
        1,
        "32 MiB",
    );
    refused(
        &dir,
        &[
            "eval",
            "zero.hpgl",
            "--target",
            &horse(),
            "--profile",
            "hp7475a",
        ],
        1,
        "32 MiB",
    );
    // An HP-GL file's layout record is read with a limit too.
    std::fs::write(dir.join("p.hpgl"), "IN;SP1;PU0,0;PD100,100;").unwrap();
    std::os::unix::fs::symlink("/dev/zero", dir.join("p.hpgl.scribgen.json")).unwrap();
    refused(&dir, &["eval", "p.hpgl", "--target", &horse()], 1, "1 MiB");
    let before = snapshot(&dir);
    let out = bin()
        .args(["draw", "-", "-o", "o.svg"])
        .current_dir(&dir)
        .stdin(std::fs::File::open("/dev/zero").unwrap())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("256 MiB"), "{err}");
    assert_eq!(snapshot(&dir), before);
    assert!(started.elapsed().as_secs() < 30, "{:?}", started.elapsed());
}

#[test]
fn two_outputs_of_one_run_never_name_the_same_file() {
    let dir = scratch_dir("hostile-same-output");
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    let cases: &[&[&str]] = &[
        &["-o", "d.png", "--target-out", "d.png"],
        &["-o", "e.svg", "--convergence", "e.svg"],
        &["-o", "e.svg", "--convergence", "./e.svg"],
        &["-o", "sub/f.svg", "--convergence", "sub/../sub/f.svg"],
        &["-o", "g.svg", "-o", "g.svg"],
        &["-o", "h.png", "--animate", "h.png"],
        &[
            "-o",
            "i.json.svg",
            "--stats",
            "i.json",
            "--convergence",
            "i.json.svg",
        ],
        &["-o", "j.svg", "-o", "j.svg.preview.png", "--preview"],
    ];
    for case in cases {
        let mut args = vec![
            "draw",
            &*Box::leak(horse().into_boxed_str()),
            "--points",
            "20",
        ];
        args.extend_from_slice(case);
        refused(&dir, &args, 2, "name the same file");
    }
}

#[cfg(unix)]
#[test]
fn sigterm_and_sighup_clean_up_and_exit_128_plus_the_signal() {
    let dir = scratch_dir("hostile-signals");
    for (signal, number) in [("TERM", 15), ("HUP", 1), ("INT", 2)] {
        let child = bin()
            .args([
                "draw",
                &horse(),
                "-o",
                "out.svg",
                "--points",
                "50000",
                "--population",
                "1000",
                "--grow",
                "insert",
            ])
            .current_dir(&dir)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(700));
        let status = Command::new("kill")
            .args([format!("-{signal}"), child.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(128 + number), "SIG{signal}: {err}");
        assert!(err.contains("scribgen:"), "SIG{signal}: {err}");
        assert!(
            files_in(&dir).is_empty(),
            "SIG{signal}: {:?}",
            files_in(&dir)
        );
    }
}

#[test]
fn output_names_of_up_to_255_bytes_can_be_written() {
    let dir = scratch_dir("hostile-long-names");
    for len in [234, 250, 255] {
        let name = "n".repeat(len - 4) + ".svg";
        let (code, _, err) = scribgen_in(
            &dir,
            &["draw", &horse(), "-o", &name, "--points", "20", "-q"],
        );
        assert_eq!(code, 0, "{len}: {err}");
        assert!(dir.join(&name).is_file());
    }
    assert_eq!(files_in(&dir).len(), 3, "{:?}", files_in(&dir));
}

/// A 100 × 80 mm SVG page with `body`.
fn page(body: &str) -> String {
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\" width=\"100mm\" height=\"80mm\" viewBox=\"0 0 100 80\">{body}</svg>"
    )
}

#[test]
fn svg_rendering_work_is_bounded_and_nothing_external_is_opened() {
    let dir = scratch_dir("hostile-svg-work");
    let crossing: String = (0..100_000)
        .map(|i| format!("L{} {} ", (i % 2) * 100, (i * 7) % 80))
        .collect();
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "turbulence",
            page(
                "<filter id=\"f\"><feTurbulence baseFrequency=\"0.05\" numOctaves=\"1000000\"/></filter><rect width=\"100\" height=\"80\" filter=\"url(#f)\"/>",
            ),
            "<filter>",
        ),
        (
            "morphology",
            page(
                "<filter id=\"f\" x=\"-1e6\" y=\"-1e6\" width=\"2e6\" height=\"2e6\"><feMorphology radius=\"1000\"/></filter><path d=\"M1 1L9 9\" stroke=\"black\" filter=\"url(#f)\"/>",
            ),
            "<filter>",
        ),
        (
            "bare-primitive",
            page("<feGaussianBlur stdDeviation=\"9\"/>"),
            "<feGaussianBlur>",
        ),
        (
            "mask",
            page(
                "<mask id=\"m\"><rect width=\"9\" height=\"9\"/></mask><path d=\"M1 1L9 9\" stroke=\"black\" mask=\"url(#m)\"/>",
            ),
            "<mask>",
        ),
        (
            "pattern",
            page(
                "<pattern id=\"p\" width=\"0.001\" height=\"0.001\"><rect width=\"1\" height=\"1\"/></pattern><rect width=\"100\" height=\"80\" fill=\"url(#p)\"/>",
            ),
            "<pattern>",
        ),
        (
            "use",
            page(
                "<path id=\"a\" d=\"M1 1L9 9\" stroke=\"black\"/><use href=\"#a\"/><use href=\"#a\"/>",
            ),
            "<use>",
        ),
        (
            "image-zero",
            page("<image href=\"/dev/zero\" width=\"10\" height=\"10\"/>"),
            "<image>",
        ),
        (
            "image-passwd",
            page("<image xlink:href=\"/etc/passwd\" width=\"10\" height=\"10\"/>"),
            "<image>",
        ),
        (
            "image-fifo",
            page("<image href=\"fifo.png\" width=\"10\" height=\"10\"/>"),
            "<image>",
        ),
        (
            "crossing",
            page(&format!(
                "<path stroke=\"black\" fill=\"none\" d=\"M0 0 {crossing}\"/>"
            )),
            "cover the",
        ),
        (
            // tiny-skia's stroker unwraps a NaN while usvg measures this
            // (found by a random-SVG sweep): a panic turned into an error.
            "stroker-nan",
            "<svg xmlns=\"http://www.w3.org/2000/svg\" height=\"1e9mm\" viewBox=\"0 0 1e-9 1e-9\"><g transform=\"rotate(100)\" stroke=\"black\"><path d=\"M0 0l1 -1e4Q50 1 1e6 -1e4L1e4 nanq1 100 -1e4 3.5\"/></g></svg>".to_string(),
            "renderer failed",
        ),
        (
            "clip-arc",
            page("<clipPath id=\"c\"><path d=\"M0.0001 0h-1e9A0.0001 1e30 0 1 1 1e30 1e30Z\"/></clipPath><rect width=\"1\" height=\"100\" clip-path=\"url(#c)\"/>"),
            "<clipPath>",
        ),
        (
            "huge-arc",
            page("<path d=\"M1e6 1e9v0A1e30 100 0.0001 0 0 -1 1Zl0.0001 -1e9V1e30h3.5\"/>"),
            "an arc of radius",
        ),
        (
            "grown-arc",
            page("<path d=\"M0 0A1 1 0 0 1 1e30 0\" stroke=\"black\"/>"),
            "an arc of radius",
        ),
        (
            "markers",
            page("<marker id=\"m\" markerWidth=\"9\" markerHeight=\"9\"><path d=\"M0 0L9 9\" stroke=\"black\"/></marker><path d=\"M1 1L2 2L3 3\" stroke=\"black\" marker-mid=\"url(#m)\"/>"),
            "<marker>",
        ),
        (
            "nested-layers",
            page(&format!(
                "{}<path d=\"M1 1L99 79\" stroke=\"black\" stroke-width=\"200\"/>{}",
                "<g opacity=\"0.99\">".repeat(1000),
                "</g>".repeat(1000)
            )),
            "cover the",
        ),
        (
            "paths",
            page(&"<path d=\"M1 1L2 2\" stroke=\"black\"/>".repeat(600_000)),
            "XML nodes",
        ),
    ];
    #[cfg(unix)]
    assert!(
        Command::new("mkfifo")
            .arg(dir.join("fifo.png"))
            .status()
            .unwrap()
            .success()
    );
    for (name, svg, needle) in cases {
        let file = format!("{name}.svg");
        std::fs::write(dir.join(&file), svg).unwrap();
        let started = std::time::Instant::now();
        refused(
            &dir,
            &["eval", &file, "--target", &horse(), "--page", "image"],
            1,
            needle,
        );
        assert!(
            started.elapsed().as_secs() < 10,
            "{name}: {:?}",
            started.elapsed()
        );
    }
}

#[test]
fn hpgl_points_and_strokes_are_bounded() {
    let dir = scratch_dir("hostile-hpgl-work");
    std::fs::write(
        dir.join("points.hpgl"),
        "IN;SP1;PD".to_string() + &"1,1,".repeat(1_100_000) + "1,1;",
    )
    .unwrap();
    std::fs::write(
        dir.join("strokes.hpgl"),
        "IN;SP1;".to_string() + &"PD;PU;".repeat(250_000),
    )
    .unwrap();
    for file in ["points.hpgl", "strokes.hpgl"] {
        // The layout given explicitly, as it is where no record says it.
        refused(
            &dir,
            &["eval", file, "--target", &horse(), "--profile", "hp7475a"],
            1,
            "more than",
        );
    }
    // A real 7475A file's device-control prefix and DT are read.
    std::fs::write(
        dir.join("real.hpgl"),
        "\x1b.(\x1b.I81;;17:\x1b.N;19:IN;DT*;LBscribgen*SP1;PU4000,3000;PD5000,4000,6000,3000;PU;SP0;\x1b.)",
    )
    .unwrap();
    let (code, out, err) = scribgen_in(
        &dir,
        &[
            "eval",
            "real.hpgl",
            "--target",
            &horse(),
            "--profile",
            "hp7475a",
        ],
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("paths                    1"), "{out}");
}

/// Runs `args` in `dir` with environment `env`; (exit code, stderr).
fn run_env(dir: &Path, env: &[(&str, &str)], args: &[&str]) -> (i32, String) {
    let mut cmd = bin();
    cmd.args(args).current_dir(dir).stdin(Stdio::null());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    (out.status.code().unwrap_or(-1), err)
}

#[test]
fn one_memory_budget_is_enforced_before_allocating() {
    let dir = scratch_dir("hostile-budget");
    let small = [("SCRIBGEN_MEMORY_MIB", "100")];
    // A 2048-px working raster needs about 600 MiB: refused at once, naming
    // what takes the memory; nothing written.
    let started = std::time::Instant::now();
    let (code, err) = run_env(
        &dir,
        &small,
        &[
            "draw",
            &horse(),
            "-o",
            "o.svg",
            "--resolution",
            "2048",
            "--points",
            "20",
        ],
    );
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("needs about") && err.contains("the working raster (--resolution)"),
        "{err}"
    );
    assert!(err.contains("100 MiB of scribgen's memory budget"), "{err}");
    assert!(started.elapsed().as_secs() < 5);
    assert!(files_in(&dir).is_empty());
    // PNG outputs count too.
    let (code, err) = run_env(
        &dir,
        &small,
        &[
            "draw",
            &horse(),
            "-o",
            "o.png",
            "--png-size",
            "16384",
            "--points",
            "20",
        ],
    );
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("--png-size"), "{err}");
    // eval reserves its rendering.
    let (code, err) = run_env(
        &dir,
        &small,
        &[
            "eval",
            &horse(),
            "--target",
            &horse(),
            "--resolution",
            "4096",
        ],
    );
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("needs about"), "{err}");
    // Within the budget, the same run works.
    let (code, err) = run_env(
        &dir,
        &small,
        &["draw", &horse(), "-o", "o.svg", "--points", "20", "-q"],
    );
    assert_eq!(code, 0, "{err}");
    // A budget out of range is a usage error.
    for bad in ["0", "12", "abc", "99999999999"] {
        let (code, err) = run_env(&dir, &[("SCRIBGEN_MEMORY_MIB", bad)], &["profiles"]);
        assert_eq!(code, 2, "{bad}: {err}");
        assert!(err.contains("SCRIBGEN_MEMORY_MIB"), "{err}");
    }
}

#[test]
fn batch_jobs_share_the_one_budget() {
    let dir = scratch_dir("hostile-budget-jobs");
    let input = dir.join("in");
    std::fs::create_dir_all(&input).unwrap();
    for i in 0..4 {
        std::fs::copy(data("camera.png"), input.join(format!("{i}.png"))).unwrap();
    }
    // About 60 MiB an image: one at a time fits 100 MiB, two do not, so
    // four jobs wait for each other and make the bytes of one job.
    let budget = [("SCRIBGEN_MEMORY_MIB", "100")];
    let mut outputs = Vec::new();
    for jobs in ["1", "4"] {
        let out = dir.join(format!("out{jobs}"));
        let (code, err) = run_env(
            &dir,
            &budget,
            &[
                "batch",
                &s(&input),
                "-o",
                &s(&out),
                "--points",
                "100",
                "--jobs",
                jobs,
                "-q",
            ],
        );
        assert_eq!(code, 0, "--jobs {jobs}: {err}");
        outputs.push(
            (0..4)
                .map(|i| std::fs::read(out.join(format!("{i}.svg"))).unwrap())
                .collect::<Vec<_>>(),
        );
    }
    assert_eq!(outputs[0], outputs[1]);
    // An image too large for the whole budget fails alone, whatever --jobs.
    let out = dir.join("big");
    let (code, err) = run_env(
        &dir,
        &budget,
        &[
            "batch",
            &s(&input),
            "-o",
            &s(&out),
            "--resolution",
            "1024",
            "--jobs",
            "4",
            "-q",
        ],
    );
    assert_eq!(code, 1, "{err}");
    let manifest = std::fs::read_to_string(out.join("manifest.jsonl")).unwrap();
    assert_eq!(manifest.matches("needs about").count(), 4, "{manifest}");
}

#[test]
fn threads_jobs_and_animations_are_bounded() {
    let dir = scratch_dir("hostile-threads");
    let h = horse();
    for (env, args, needle) in [
        (
            vec![("RAYON_NUM_THREADS", "100000")],
            vec!["profiles"],
            "RAYON_NUM_THREADS=100000",
        ),
        (
            vec![("RAYON_NUM_THREADS", "-3")],
            vec!["profiles"],
            "RAYON_NUM_THREADS",
        ),
        (
            vec![("RAYON_NUM_THREADS", "two")],
            vec!["profiles"],
            "RAYON_NUM_THREADS",
        ),
        (vec![], vec!["--threads", "1025", "profiles"], "--threads"),
        (
            vec![],
            vec!["batch", ".", "-o", "out", "--jobs", "1024"],
            "--jobs",
        ),
        (
            vec![],
            vec![
                "draw",
                &h,
                "-o",
                "o.svg",
                "--animate",
                "a.gif",
                "--frames",
                "100",
                "--png-size",
                "4096",
            ],
            "--frames or --png-size",
        ),
        (
            vec![],
            vec![
                "draw",
                &h,
                "-o",
                "o.svg",
                "--animate",
                "a.png",
                "--frames",
                "500",
                "--png-size",
                "16384",
            ],
            "--frames or --png-size",
        ),
    ] {
        let before = snapshot(&dir);
        let started = std::time::Instant::now();
        let (code, err) = run_env(&dir, &env, &args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(started.elapsed().as_secs() < 5, "{args:?}");
        assert_eq!(snapshot(&dir), before);
    }
    // Accepted: a sane thread count from the environment, and rayon's 0.
    for n in ["1", "0"] {
        let (code, err) = run_env(
            &dir,
            &[("RAYON_NUM_THREADS", n)],
            &["draw", &h, "-o", "t.svg", "--points", "20", "-q"],
        );
        assert_eq!(code, 0, "{n}: {err}");
    }
    // An animation is encoded frame by frame: 500 small frames work.
    let (code, err) = run_env(
        &dir,
        &[("SCRIBGEN_MEMORY_MIB", "200")],
        &[
            "draw",
            &h,
            "-o",
            "o.svg",
            "--animate",
            "a.gif",
            "--frames",
            "500",
            "--png-size",
            "128",
            "--points",
            "500",
            "-q",
        ],
    );
    assert_eq!(code, 0, "{err}");
}

#[test]
fn outputs_that_would_replace_a_device_or_repeat_a_file_are_refused() {
    let dir = scratch_dir("hostile-special-outputs");
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        assert!(
            Command::new("mkfifo")
                .arg(dir.join("fifo.svg"))
                .status()
                .unwrap()
                .success()
        );
        std::os::unix::fs::symlink(dir.join("nowhere"), dir.join("broken.svg")).unwrap();
        for (link, to) in [
            ("null.svg", "/dev/null"),
            ("stdout.png", "/dev/stdout"),
            ("null.json", "/dev/null"),
        ] {
            std::os::unix::fs::symlink(to, dir.join(link)).unwrap();
        }
        for args in [
            vec!["-o", "null.svg"],
            vec!["-o", "stdout.png"],
            vec!["-o", "fifo.svg"],
            vec!["-o", "broken.svg"],
            vec!["-o", "ok.svg", "--stats", "null.json"],
        ] {
            let mut argv = vec![
                "draw",
                &*Box::leak(horse().into_boxed_str()),
                "--points",
                "20",
            ];
            argv.extend(args);
            refused(&dir, &argv, 2, "not a regular file");
        }
        // /dev/null is still the device (as root a rename would replace it).
        assert!(
            std::fs::metadata("/dev/null")
                .unwrap()
                .file_type()
                .is_char_device()
        );
    }
    refused(
        &dir,
        &[
            "compare",
            &horse(),
            "-o",
            "cmp",
            "--algos",
            "ga,de,GA",
            "--points",
            "20",
        ],
        2,
        "twice",
    );
    assert!(!dir.join("cmp").exists());
}

#[test]
fn split_dist_cannot_multiply_strokes_without_bound() {
    let dir = scratch_dir("hostile-split");
    refused(
        &dir,
        &[
            "draw",
            &horse(),
            "-o",
            "s.svg",
            "--page",
            "10000x10000mm",
            "--split-dist",
            "1",
            "--points",
            "5000",
            // A line the page's scale does not thin to nothing or lift.
            "--pen-width",
            "1",
            "--max-jump",
            "0",
        ],
        2,
        "--split-dist",
    );
}
