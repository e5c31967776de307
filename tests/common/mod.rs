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
