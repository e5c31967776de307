//! The fuzzers' kept inputs, replayed on every `cargo test` without
//! cargo-fuzz or nightly: each file under `tests/fuzz_regressions/<target>/`
//! goes through the same calls as the fuzz target `<target>` (the shared
//! `fuzz/src/lib.rs`, included below), and must not panic; every error it
//! meets must be a clean one-line message.
//!
//! File names say what is expected (see TESTING.md):
//! - `fuzz-err-*`: a refusal the fuzzer found; must give at least one error;
//! - `err-*`: a seed that must be refused (for `svg_eval`: drawn at another
//!   working size than the small target; for `cli_args`: a bad command line);
//! - `finding-N-*`: the input of finding N; skipped here while the finding is
//!   open (listed in [`OPEN`]), pinned by the `finding_N_*` test;
//! - anything else (`ok-*` for `cli_args`): a seed, which must be accepted.

#[allow(dead_code)]
#[path = "../fuzz/src/lib.rs"]
mod paths;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

/// Inputs of findings still open. [`every_kept_input_replays_cleanly`]
/// skips them; the `#[ignore]`d `finding_N_*` tests state the behaviour they
/// should have. When a finding is fixed, remove its files here and the
/// `#[ignore]` of its test.
const OPEN: &[&str] = &[];

fn dir(target: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz_regressions")
        .join(target)
}

/// The kept inputs of `target`, by name.
fn kept(target: &str) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir(target))
        .unwrap_or_else(|e| panic!("{target}: {e}"))
        .map(|entry| {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&path).unwrap())
        })
        .collect();
    files.sort();
    files
}

fn read(target: &str, name: &str) -> Vec<u8> {
    std::fs::read(dir(target).join(name)).unwrap_or_else(|e| panic!("{target}/{name}: {e}"))
}

fn text(target: &str, name: &str) -> String {
    String::from_utf8(read(target, name)).unwrap()
}

type Replay = fn(&[u8]) -> Vec<scribgen::Error>;

const LIBRARY_TARGETS: [(&str, Replay); 4] = [
    ("image_target", paths::image),
    ("svg_eval", paths::svg_eval),
    ("hpgl_reader", paths::hpgl),
    ("profile_toml", paths::profile),
];

#[test]
fn every_kept_input_replays_cleanly() {
    let mut problems = Vec::new();
    for (target, replay) in LIBRARY_TARGETS {
        let files = kept(target);
        assert!(
            files.len() >= 5,
            "{target}: only {} kept inputs",
            files.len()
        );
        for (name, bytes) in files {
            let id = format!("{target}/{name}");
            if OPEN.contains(&id.as_str()) {
                continue;
            }
            let Ok(errors) = catch_unwind(AssertUnwindSafe(|| replay(&bytes))) else {
                problems.push(format!("{id}: panicked"));
                continue;
            };
            for e in &errors {
                if e.message.contains('\n') {
                    problems.push(format!("{id}: a message of several lines: {:?}", e.message));
                }
            }
            if name.starts_with("finding-") {
                continue; // pinned by its own finding_N test
            }
            let refusal = name.starts_with("fuzz-err-") || name.starts_with("err-");
            if refusal && errors.is_empty() {
                problems.push(format!("{id}: kept as a refusal, but was accepted"));
            }
            if !refusal && let Some(e) = errors.first() {
                problems.push(format!("{id}: a seed, but refused: {e}"));
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn kept_argument_lists_parse_or_fail_as_named() {
    use clap::error::ErrorKind;
    let files = kept("cli_args");
    assert!(files.len() >= 5);
    for (name, bytes) in files {
        let outcome = catch_unwind(|| paths::cli(&bytes))
            .unwrap_or_else(|_| panic!("cli_args/{name}: panicked"));
        match name.as_str() {
            "err-help" => assert_eq!(outcome, Some(ErrorKind::DisplayHelp), "{name}"),
            "err-version" => assert_eq!(outcome, Some(ErrorKind::DisplayVersion), "{name}"),
            n if n.starts_with("err-") => assert!(outcome.is_some(), "{name} parsed"),
            n if n.starts_with("ok-") => assert_eq!(outcome, None, "{name} refused"),
            // fuzz-err-* and anything else: parsing must only not panic.
            _ => {}
        }
    }
}

/// Finding 1: `input::decode` does not enforce `MAX_ALLOC`. A 15-byte GIF
/// declaring a 30840 × 30840 canvas allocates 3.8 GB before failing (and
/// aborts the process where that much memory cannot be had).
#[test]
fn finding_1_a_huge_declared_canvas_is_refused_before_allocating() {
    let bytes = read("image_target", "finding-1-gif-canvas-declares-3.8GB.gif");
    let e = scribgen::read::image::decode(&bytes, "bomb.gif").unwrap_err();
    assert!(e.message.contains("too large to decode"), "{e}");
}

/// Finding 2: HP-GL coordinates of ~1e19 plotter units overflow the SVG
/// writer's 0.01 mm integer grid (`src/output/svg.rs`, `snap` saturates,
/// then `relative` subtracts): a panic with overflow checks on, silently
/// wrapped path data without. Expected: refused as malformed (HP-GL/2
/// coordinates lie within ±2^30 units), and no panic either way. A fix that
/// only hardens the writer should keep the no-panic half of this test.
#[test]
fn finding_2_huge_hpgl_coordinates_are_refused_without_a_panic() {
    let bytes = read(
        "hpgl_reader",
        "finding-2-coordinate-overflows-svg-grid.hpgl",
    );
    let replay = catch_unwind(|| paths::hpgl(&bytes));
    assert!(replay.is_ok(), "the replay panicked");
    let e = scribgen::read::hpgl::read_hpgl(std::str::from_utf8(&bytes).unwrap()).unwrap_err();
    assert!(e.message.starts_with("malformed HP-GL at byte"), "{e}");
}

/// Finding 3: a path reaching ~1e9 device pixels breaks tiny-skia 0.12's
/// scan converter (linebender/tiny-skia#167): a debug assertion, and in
/// release builds an out-of-bounds slice panic (`scribgen eval` on the SVG
/// exits 101).
#[test]
fn finding_3_extreme_coordinates_do_not_crash_the_renderer() {
    let svg = read("svg_eval", "finding-3-extreme-stroke-crashes-tiny-skia.svg");
    let hpgl = read(
        "hpgl_reader",
        "finding-3-extreme-coordinate-trips-tiny-skia.hpgl",
    );
    let svg_ok = catch_unwind(|| paths::svg_eval(&svg)).is_ok();
    let hpgl_ok = catch_unwind(|| paths::hpgl(&hpgl)).is_ok();
    assert!(svg_ok && hpgl_ok, "svg: {svg_ok}, hpgl: {hpgl_ok}");
}

/// Finding 4: messages quoted from a decoder or from toml can span lines,
/// where every refusal should be one line.
#[test]
fn finding_4_refusals_are_one_line() {
    let jpeg = read(
        "image_target",
        "finding-4-truncated-jpeg-two-line-error.jpg",
    );
    let e = scribgen::read::image::decode(&jpeg, "cut.jpg").unwrap_err();
    assert!(!e.message.contains('\n'), "{:?}", e.message);
    let toml = text("profile_toml", "finding-4-multiline-value-in-error.toml");
    let e = scribgen::profile::Profile::from_toml(&toml, "bad.toml").unwrap_err();
    assert!(!e.message.contains('\n'), "{:?}", e.message);
}

/// Finding 5: a paper name or alias with surrounding spaces passes the
/// profile check but can never be selected: lookups trim the name asked
/// for, not the profile's own.
#[test]
fn finding_5_every_accepted_paper_is_found_by_its_own_names() {
    let toml = text(
        "profile_toml",
        "finding-5-paper-alias-with-trailing-space.toml",
    );
    // Refusing the name is as good as finding it.
    if let Ok(profile) = scribgen::profile::Profile::from_toml(&toml, "spaces.toml") {
        for paper in &profile.papers {
            for name in std::iter::once(&paper.name).chain(&paper.aliases) {
                assert!(profile.paper(name).is_ok(), "paper {name:?} not found");
            }
        }
    }
}
