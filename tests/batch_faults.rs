//! Batch faults (issue 18, and 17.9 / 17.11): a stopped batch leaves a
//! manifest that agrees with its files, `--resume` trusts only complete
//! outputs made with the same settings, names are kept byte for byte, one
//! folder takes one run at a time, and outputs never leave the output
//! folder.

mod common;

use common::{data, scratch_dir};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn s(p: &Path) -> String {
    p.display().to_string()
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_scribgen"))
}

/// `batch IN -o OUT extra…` (with `--points 200` unless `extra` says):
/// (exit code, stderr).
fn batch(input: &Path, out: &Path, extra: &[&str]) -> (i32, String) {
    let points: &[&str] = if extra.contains(&"--points") {
        &[]
    } else {
        &["--points", "200"]
    };
    let o = bin()
        .args(["batch", &s(input), "-o", &s(out)])
        .args(points)
        .args(extra)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!err.contains("panicked"), "{err}");
    (o.status.code().unwrap_or(-1), err)
}

fn dataset(dir: &Path, copies: usize) -> PathBuf {
    let input = dir.join("in");
    std::fs::create_dir_all(&input).unwrap();
    let names = [
        "camera.png",
        "horse.png",
        "coffee.png",
        "chelsea.png",
        "astronaut.png",
    ];
    for i in 0..copies {
        let name = names[i % names.len()];
        std::fs::copy(data(name), input.join(format!("{i:02}-{name}"))).unwrap();
    }
    input
}

fn lines(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn sha256(bytes: &[u8]) -> String {
    scribgen::batch::sha256_hex(bytes)
}

/// Every drawn record's outputs exist with the recorded size and hash.
fn consistent(out: &Path, records: &[Value]) {
    for r in records.iter().filter(|r| r["error"].is_null()) {
        let outputs = r["outputs"].as_array().unwrap();
        let files = r["files"].as_array().unwrap();
        assert_eq!(outputs.len(), files.len(), "{r}");
        for (o, f) in outputs.iter().zip(files) {
            let bytes = std::fs::read(out.join(o.as_str().unwrap())).unwrap();
            assert_eq!(bytes.len() as u64, f["bytes"].as_u64().unwrap(), "{r}");
            assert_eq!(sha256(&bytes), f["sha256"].as_str().unwrap(), "{r}");
        }
        assert!(!r["metrics"].is_null(), "{r}");
    }
}

#[cfg(unix)]
#[test]
fn a_killed_batch_leaves_a_manifest_that_agrees_with_its_files() {
    let dir = scratch_dir("faults-kill");
    let input = dataset(&dir, 8);
    let out = dir.join("out");
    for signal in ["KILL", "TERM", "INT"] {
        let _ = std::fs::remove_dir_all(&out);
        let mut child = bin()
            .args([
                "batch",
                &s(&input),
                "-o",
                &s(&out),
                "--points",
                "3000",
                "--population",
                "300",
            ])
            .args(["--format", "svg,png", "--png-size", "256", "-q"])
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let manifest = out.join("manifest.jsonl");
        let started = std::time::Instant::now();
        while lines(&manifest).len() < 2 {
            assert!(started.elapsed().as_secs() < 60, "no image finished");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        Command::new("kill")
            .args([format!("-{signal}"), child.id().to_string()])
            .status()
            .unwrap();
        let status = child.wait().unwrap();
        assert!(!status.success(), "SIG{signal}");
        let records = lines(&manifest);
        assert!(
            records.len() >= 2 && records.len() < 8,
            "SIG{signal}: {}",
            records.len()
        );
        consistent(&out, &records);
        // No temporary left behind by a handled signal.
        if signal != "KILL" {
            let temps: Vec<_> = std::fs::read_dir(&out)
                .unwrap()
                .filter_map(|e| e.ok())
                .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
                .collect();
            assert!(temps.is_empty(), "SIG{signal}: {temps:?}");
        }
        // Resume keeps the finished images (with their metrics) and draws
        // the rest.
        let (code, err) = batch(
            &input,
            &out,
            &[
                "--points",
                "3000",
                "--population",
                "300",
                "--format",
                "svg,png",
                "--png-size",
                "256",
                "--resume",
                "-q",
            ],
        );
        assert_eq!(code, 0, "{err}");
        assert!(
            err.trim_end().ends_with(&format!(
                "8 images: {} drawn, 0 failed, {} skipped → {}",
                8 - records.len(),
                records.len(),
                s(&out)
            )),
            "SIG{signal}: {err}"
        );
        let after = lines(&manifest);
        assert_eq!(after.len(), 8);
        consistent(&out, &after);
    }
}

#[test]
fn resume_redraws_incomplete_outputs_and_says_why() {
    let dir = scratch_dir("faults-truncated");
    let input = dataset(&dir, 3);
    let out = dir.join("out");
    let flags = ["--format", "svg,png", "--png-size", "256", "-q"];
    assert_eq!(batch(&input, &out, &flags).0, 0);
    let first = std::fs::read(out.join("00-camera.svg")).unwrap();
    std::fs::write(out.join("00-camera.svg"), &first[..100]).unwrap();
    std::fs::write(out.join("01-horse.png"), b"").unwrap();
    // Same size, other bytes: caught by the hash.
    let mut coffee = std::fs::read(out.join("02-coffee.svg")).unwrap();
    let at = coffee.len() / 2;
    coffee[at] ^= 1;
    std::fs::write(out.join("02-coffee.svg"), &coffee).unwrap();
    let mut resume = flags.to_vec();
    resume.push("--resume");
    let (code, err) = batch(&input, &out, &resume);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("3 images drawn again"), "{err}");
    assert!(
        err.trim_end().ends_with(&format!(
            "3 images: 3 drawn, 0 failed, 0 skipped → {}",
            s(&out)
        )),
        "{err}"
    );
    assert_eq!(std::fs::read(out.join("00-camera.svg")).unwrap(), first);
    consistent(&out, &lines(&out.join("manifest.jsonl")));
    // Without -q each image says why.
    std::fs::write(out.join("00-camera.svg"), b"<svg/>").unwrap();
    let (code, err) = batch(
        &input,
        &out,
        &["--format", "svg,png", "--png-size", "256", "--resume"],
    );
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("00-camera.png: 200 points"), "{err}");
    assert!(
        err.contains("(again: '00-camera.svg' is incomplete or changed"),
        "{err}"
    );
    assert!(
        err.contains("01-horse.png: skipped (outputs complete, same settings)"),
        "{err}"
    );
}

#[test]
fn resume_redraws_images_made_with_other_settings() {
    // Issue 17.9.
    let dir = scratch_dir("faults-settings");
    let input = dataset(&dir, 2);
    let out = dir.join("out");
    assert_eq!(batch(&input, &out, &["-q"]).0, 0);
    let before = std::fs::read(out.join("00-camera.svg")).unwrap();
    for (changed, expect_redrawn) in [
        (vec!["--points", "150"], true),
        (vec!["--seed", "7"], true),
        (vec!["--format", "svg", "--pens", "navy:0.4"], true),
        (vec![], true),
        (vec![], false),
    ] {
        let mut args = changed.clone();
        args.extend(["--resume"]);
        let (code, err) = batch(&input, &out, &args);
        assert_eq!(code, 0, "{err}");
        if expect_redrawn {
            assert!(
                err.contains("(again: drawn before with other settings"),
                "{changed:?}: {err}"
            );
            assert!(err.contains("2 images drawn again"), "{changed:?}: {err}");
        } else {
            assert!(
                err.trim_end().ends_with(&format!(
                    "2 images: 0 drawn, 0 failed, 2 skipped → {}",
                    s(&out)
                )),
                "{err}"
            );
        }
    }
    // Back at the first settings: the first bytes again.
    assert_eq!(std::fs::read(out.join("00-camera.svg")).unwrap(), before);
}

#[cfg(target_os = "linux")]
#[test]
fn names_that_are_not_utf8_are_kept_apart() {
    use std::os::unix::ffi::OsStrExt;
    let dir = scratch_dir("faults-names");
    let input = dir.join("in");
    std::fs::create_dir_all(&input).unwrap();
    let fe = input.join(std::ffi::OsStr::from_bytes(b"x\xfe.png"));
    let ff = input.join(std::ffi::OsStr::from_bytes(b"x\xff.png"));
    std::fs::copy(data("camera.png"), &fe).unwrap();
    std::fs::copy(data("horse.png"), &ff).unwrap();
    let out = dir.join("out");
    assert_eq!(batch(&input, &out, &["-q"]).0, 0);
    let records = lines(&out.join("manifest.jsonl"));
    assert_eq!(records.len(), 2);
    assert_eq!(records[0]["input_hex"], "78fe2e706e67");
    assert_eq!(records[1]["input_hex"], "78ff2e706e67");
    assert_ne!(records[0]["seed"], records[1]["seed"]);
    assert_ne!(records[0]["metrics"], records[1]["metrics"]);
    assert_eq!(
        records[0]["seed"].as_u64().unwrap(),
        scribgen::batch::item_seed_bytes(1, b"x\xfe.png")
    );
    let (code, err) = batch(&input, &out, &["--resume"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.trim_end().ends_with(&format!(
            "2 images: 0 drawn, 0 failed, 2 skipped → {}",
            s(&out)
        )),
        "{err}"
    );
    let after = lines(&out.join("manifest.jsonl"));
    assert_eq!(after, records, "each keeps its own record");
}

#[test]
fn one_folder_takes_one_run_of_a_shard_at_a_time() {
    let dir = scratch_dir("faults-lock");
    let input = dataset(&dir, 4);
    let out = dir.join("out");
    let mut first = bin()
        .args([
            "batch",
            &s(&input),
            "-o",
            &s(&out),
            "--points",
            "20000",
            "--population",
            "200",
            "-q",
        ])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let manifest = out.join("manifest.jsonl");
    let started = std::time::Instant::now();
    while !manifest.exists() {
        assert!(started.elapsed().as_secs() < 30);
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    std::thread::sleep(std::time::Duration::from_millis(200));
    let (code, err) = batch(&input, &out, &["--resume"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("another scribgen batch is writing"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    // Another shard into the same folder is not blocked.
    let (code, err) = batch(&input, &out, &["--shard", "2/2", "-q"]);
    assert_eq!(code, 0, "{err}");
    first.kill().unwrap();
    first.wait().unwrap();
}

#[cfg(unix)]
#[test]
fn a_folder_link_inside_the_output_folder_is_not_followed() {
    let dir = scratch_dir("faults-link");
    let input = dir.join("in");
    std::fs::create_dir_all(input.join("sub")).unwrap();
    std::fs::copy(data("horse.png"), input.join("sub/horse.png")).unwrap();
    std::fs::copy(data("camera.png"), input.join("camera.png")).unwrap();
    let outside = dir.join("outside");
    std::fs::create_dir_all(&outside).unwrap();
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::os::unix::fs::symlink(&outside, out.join("sub")).unwrap();
    let (code, err) = batch(&input, &out, &[]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("sub/horse.png: failed:") && err.contains("symbolic link"),
        "{err}"
    );
    assert!(
        std::fs::read_dir(&outside).unwrap().next().is_none(),
        "wrote outside"
    );
    assert!(out.join("camera.svg").is_file());
}

#[cfg(unix)]
#[test]
fn a_manifest_that_is_a_link_is_refused_and_its_target_untouched() {
    // Issue 29.1: appending to a linked manifest wrote outside the output
    // folder (and a fresh run emptied the file the link named).
    let dir = scratch_dir("faults-manifest-link");
    let input = dir.join("in");
    std::fs::create_dir_all(&input).unwrap();
    std::fs::copy(data("horse.png"), input.join("horse.png")).unwrap();
    let victim = dir.join("victim.txt");
    for (name, extra) in [
        ("manifest.jsonl", &[][..]),
        ("manifest-1-of-2.jsonl", &["--shard", "1/2"][..]),
    ] {
        std::fs::write(&victim, "keep me\n").unwrap();
        let out = dir.join(format!("out-{name}"));
        std::fs::create_dir_all(&out).unwrap();
        std::os::unix::fs::symlink(&victim, out.join(name)).unwrap();
        let (code, err) = batch(&input, &out, extra);
        assert_eq!(code, 1, "{name}: {err}");
        assert!(
            err.contains("is a link") && err.trim_end().lines().count() == 1,
            "{err}"
        );
        assert_eq!(
            std::fs::read_to_string(&victim).unwrap(),
            "keep me\n",
            "{name}"
        );
        assert!(!out.join("horse.svg").exists(), "{name}: drew anyway");
    }
}

#[test]
fn tiff_webp_and_bmp_are_drawn_and_the_rest_listed() {
    // Issue 17.11.
    let dir = scratch_dir("faults-formats");
    let input = dir.join("in");
    std::fs::create_dir_all(&input).unwrap();
    let img = image::open(data("horse.png")).unwrap().to_rgb8();
    for name in ["a.tif", "b.tiff", "c.webp", "d.bmp"] {
        img.save(input.join(name)).unwrap();
    }
    std::fs::write(input.join("e.xcf"), b"gimp").unwrap();
    let out = dir.join("out");
    let (code, err) = batch(&input, &out, &[]);
    assert_eq!(code, 0, "{err}");
    for name in ["a", "b", "c", "d"] {
        assert!(out.join(format!("{name}.svg")).is_file(), "{name}: {err}");
    }
    assert!(err.contains("not drawn: e.xcf: not an image name"), "{err}");
    assert!(
        err.trim_end().ends_with(&format!(
            "4 images: 4 drawn, 0 failed, 0 skipped → {}",
            s(&out)
        )),
        "{err}"
    );
    // draw reads them too.
    let o = bin()
        .args([
            "draw",
            &s(&input.join("c.webp")),
            "-o",
            &s(&dir.join("c.svg")),
            "--points",
            "50",
            "-q",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A full disk (a 400 KB tmpfs) never leaves an image's outputs half
/// written, and the manifest holds every image that was written. Mounting
/// needs root, so this runs with `--ignored` (as root).
#[cfg(target_os = "linux")]
#[test]
#[ignore = "mounts a tmpfs: needs root; run with --ignored"]
fn a_full_disk_leaves_whole_images_and_a_manifest() {
    let dir = scratch_dir("faults-full");
    let input = dataset(&dir, 10);
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let ok = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=400k", "tmpfs", &s(&out)])
        .status()
        .unwrap();
    assert!(ok.success(), "mount needs root");
    let (code, err) = batch(
        &input,
        &out,
        // Outlines only: a few of their small files fit on the 400 kB disk
        // (a tone drawing's SVG is larger than all of it).
        &[
            "--style",
            "contour",
            "--format",
            "svg,png",
            "--png-size",
            "1024",
            "-q",
        ],
    );
    let listing: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let records = lines(&out.join("manifest.jsonl"));
    Command::new("umount").arg(&out).status().unwrap();
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("No space left") || err.contains("failed"),
        "{err}"
    );
    // Each image has both outputs or neither, and no temporary is left.
    for i in 0..10 {
        let svg = listing
            .iter()
            .any(|f| f.starts_with(&format!("{i:02}-")) && f.ends_with(".svg"));
        let png = listing
            .iter()
            .any(|f| f.starts_with(&format!("{i:02}-")) && f.ends_with(".png"));
        assert_eq!(svg, png, "image {i}: {listing:?}");
    }
    assert!(!listing.iter().any(|f| f.ends_with(".tmp")), "{listing:?}");
    let drawn = records.iter().filter(|r| r["error"].is_null()).count();
    let svgs = listing.iter().filter(|f| f.ends_with(".svg")).count();
    assert!(
        drawn >= 1 && drawn <= svgs,
        "{drawn} drawn, {svgs} SVGs: {listing:?}"
    );
}
