//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// A bundled test image.
pub fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

pub fn load(name: &str) -> image::DynamicImage {
    image::open(data(name)).expect("bundled test image")
}

/// A fresh empty folder for a test's outputs.
pub fn scratch_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("scribgen-test-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the binary with `args`; returns (exit code, stdout, stderr).
pub fn scribgen(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_scribgen"))
        .args(args)
        .output()
        .expect("run scribgen");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs the binary with `args` in `dir` (stdin empty); returns (exit code,
/// stdout, stderr).
pub fn scribgen_in(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_scribgen"))
        .args(args)
        .current_dir(dir)
        .stdin(std::process::Stdio::null())
        .output()
        .expect("run scribgen");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The bad-input contract (TESTING.md, "Bad input"): `args`, run in `dir`,
/// exit with `code` (2 usage, 1 runtime), print one line on stderr that
/// contains `needle` (case aside) and no panic, and leave every file in
/// `dir` as it was: none created, none changed.
pub fn refused(dir: &Path, args: &[&str], code: i32, needle: &str) {
    let before = snapshot(dir);
    let (status, _, stderr) = scribgen_in(dir, args);
    assert_eq!(status, code, "{args:?}: exit code; stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr:?}");
    assert!(
        stderr.to_lowercase().contains(&needle.to_lowercase()),
        "{args:?}: {stderr:?} lacks {needle:?}"
    );
    assert_eq!(snapshot(dir), before, "{args:?}: files changed");
}

/// Every file in `dir` with its bytes; links and other files that are not
/// plain (a FIFO, a link to /dev/zero) are named, not read.
pub fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    files_in(dir)
        .into_iter()
        .map(|f| {
            let path = dir.join(&f);
            let plain = path
                .symlink_metadata()
                .is_ok_and(|m| m.file_type().is_file());
            let bytes = if plain {
                std::fs::read(&path).unwrap_or_default()
            } else {
                Vec::new()
            };
            (f, bytes)
        })
        .collect()
}

/// Every file name in `dir`.
pub fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// PSNR of the drawing's SVG, rendered by resvg onto the working raster,
/// against the optimiser's own canvas: what was written vs what was scored.
pub fn written_vs_scored_psnr(d: &scribgen::Drawing) -> f64 {
    let svg = scribgen::output::svg::to_svg(&d.document);
    let (w, h) = (d.target.width() as u32, d.target.height() as u32);
    let rendered = scribgen::evaluate::raster::svg_darkness(&svg, w, h, d.document.frame).unwrap();
    scribgen::evaluate::metrics::psnr_from_mse(scribgen::evaluate::metrics::mse(
        &rendered,
        &d.darkness,
    ))
}

/// `PATH` with the built `scribgen` first, for shell command lines.
pub fn path_with_scribgen() -> std::ffi::OsString {
    let bin = Path::new(env!("CARGO_BIN_EXE_scribgen")).parent().unwrap();
    let mut paths = vec![bin.to_path_buf()];
    if let Some(old) = std::env::var_os("PATH") {
        paths.extend(std::env::split_paths(&old));
    }
    std::env::join_paths(paths).unwrap()
}
