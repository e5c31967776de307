//! `scribgen batch`: mirrored outputs, a manifest that records failures,
//! shards that add up to the whole run, resuming without redoing work, and
//! results independent of `--jobs`.

mod common;

use common::{data, scratch_dir, scribgen};
use scribgen::batch::{Shard, fnv1a64, item_seed, manifest_name, output_rel};
use scribgen::output::file::Format;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// Runs `batch IN -o OUT --points 200` with `extra` flags.
fn batch(input: &Path, out: &Path, extra: &[&str]) -> (i32, String) {
    let mut args = vec!["batch".to_string(), s(input), "-o".into(), s(out)];
    args.extend(["--points", "200"].map(String::from));
    args.extend(extra.iter().map(|a| a.to_string()));
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, _, stderr) = scribgen(&argv);
    assert!(!stderr.contains("panicked"), "{stderr}");
    (code, stderr)
}

/// A folder of good images: three at the top, two in subfolders.
fn dataset(dir: &Path) -> PathBuf {
    let input = dir.join("in");
    for (name, to) in [
        ("camera.png", "camera.png"),
        ("horse.png", "horse.png"),
        ("coffee.png", "zebra.png"),
        ("chelsea.png", "cats/chelsea.png"),
        ("astronaut.png", "cats/deep/astronaut.png"),
    ] {
        let to = input.join(to);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::copy(data(name), to).unwrap();
    }
    input
}

/// Every file under `dir` (relative path with `/` → bytes).
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(dir: &Path, rel: &str, out: &mut BTreeMap<String, Vec<u8>>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let entry = entry.unwrap();
            let name = entry.file_name().to_string_lossy().into_owned();
            let rel = if rel.is_empty() {
                name
            } else {
                format!("{rel}/{name}")
            };
            if entry.file_type().unwrap().is_dir() {
                walk(&entry.path(), &rel, out);
            } else {
                out.insert(rel, std::fs::read(entry.path()).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, "", &mut out);
    out
}

/// The outputs of a tree: everything but the manifests.
fn outputs(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut files = tree(dir);
    files.retain(|name, _| !name.starts_with("manifest"));
    files
}

fn mtimes(dir: &Path) -> BTreeMap<String, SystemTime> {
    outputs(dir)
        .into_keys()
        .map(|name| {
            let t = std::fs::metadata(dir.join(&name))
                .unwrap()
                .modified()
                .unwrap();
            (name, t)
        })
        .collect()
}

fn manifest(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Manifest lines without their timing, sorted by input.
fn timeless(mut lines: Vec<Value>) -> Vec<Value> {
    for line in &mut lines {
        line.as_object_mut().unwrap().remove("seconds");
    }
    lines.sort_by_key(|l| l["input"].as_str().unwrap().to_string());
    lines
}

/// The last line of stderr: the summary.
fn summary(stderr: &str) -> &str {
    stderr.trim_end().lines().last().unwrap_or("")
}

#[test]
fn good_images_are_drawn_into_mirrored_folders_and_bad_ones_recorded() {
    let dir = scratch_dir("batch-mixed");
    let input = dir.join("in");
    std::fs::create_dir_all(input.join("sub/deeper")).unwrap();
    std::fs::copy(data("camera.png"), input.join("camera.png")).unwrap();
    std::fs::copy(data("horse.png"), input.join("sub/horse.PNG")).unwrap();
    std::fs::copy(data("chelsea.png"), input.join("sub/deeper/chelsea.png")).unwrap();
    std::fs::write(
        input.join("sub/broken.jpg"),
        b"\xff\xd8\xff not really a JPEG",
    )
    .unwrap();
    image::RgbaImage::from_pixel(32, 32, image::Rgba([128, 128, 128, 255]))
        .save(input.join("flat.gif"))
        .unwrap();
    // Not listed: hidden, or not an image.
    std::fs::copy(data("camera.png"), input.join(".hidden.png")).unwrap();
    std::fs::create_dir_all(input.join(".cache")).unwrap();
    std::fs::copy(data("camera.png"), input.join(".cache/camera.png")).unwrap();
    std::fs::write(input.join("notes.txt"), "not an image").unwrap();
    let out = dir.join("out");

    let (code, stderr) = batch(&input, &out, &["--format", "svg,png"]);
    assert_eq!(code, 1, "a failure exits 1: {stderr}");
    let lines: Vec<&str> = stderr.trim_end().lines().collect();
    assert_eq!(
        lines.len(),
        10,
        "5 images, 3 not drawn, summary, error: {stderr}"
    );
    // What is not drawn is listed, with the reason (issue 17.11).
    assert_eq!(
        lines[5..8],
        [
            "not drawn: .cache: a hidden folder",
            "not drawn: .hidden.png: a hidden file",
            "not drawn: notes.txt: not an image name (.png, .jpg, .jpeg, .gif, .tif, .tiff, .webp, .bmp, .dib)",
        ]
    );
    let lines = [&lines[..5], &lines[8..]].concat();
    assert_eq!(
        lines[5],
        format!("5 images: 3 drawn, 2 failed, 0 skipped → {}", s(&out))
    );
    assert!(lines[6].contains("2 images failed"), "{stderr}");
    assert!(
        lines[..5]
            .iter()
            .any(|l| l.contains("sub/broken.jpg: failed: cannot decode")),
        "{stderr}"
    );
    assert!(
        lines[..5]
            .iter()
            .any(|l| l.contains("sub/horse.PNG: 200 points")),
        "{stderr}"
    );

    let files: Vec<String> = tree(&out).into_keys().collect();
    assert_eq!(
        files,
        [
            "camera.png",
            "camera.svg",
            "manifest.jsonl",
            "sub/deeper/chelsea.png",
            "sub/deeper/chelsea.svg",
            "sub/horse.png",
            "sub/horse.svg",
        ]
    );
    for f in files.iter().filter(|f| f.ends_with(".png")) {
        image::open(out.join(f)).unwrap();
    }
    let records = manifest(&out.join("manifest.jsonl"));
    let inputs: Vec<&str> = records
        .iter()
        .map(|r| r["input"].as_str().unwrap())
        .collect();
    assert_eq!(
        inputs,
        [
            "camera.png",
            "flat.gif",
            "sub/broken.jpg",
            "sub/deeper/chelsea.png",
            "sub/horse.PNG"
        ],
        "sorted by input"
    );
    for r in &records {
        let failed = matches!(r["input"].as_str(), Some("flat.gif" | "sub/broken.jpg"));
        if failed {
            assert!(r["metrics"].is_null() && r["points"].is_null(), "{r}");
            let error = r["error"].as_str().unwrap();
            assert!(!error.contains('\n'), "{error}");
        } else {
            assert!(r["error"].is_null(), "{r}");
            assert_eq!(r["points"], 200);
            for key in [
                "coverage",
                "precision",
                "psnr",
                "ssim",
                "edge_f1",
                "edge_recall",
                "edge_precision",
                "ink",
            ] {
                assert!(r["metrics"][key].as_f64().unwrap() > 0.0, "{key}: {r}");
            }
            for key in ["knots", "long_strokes"] {
                assert!(r["metrics"][key].as_f64().unwrap() >= 0.0, "{key}: {r}");
            }
        }
        assert!(r["seed"].is_u64() && r["seconds"].as_f64().unwrap() >= 0.0);
    }
    assert!(
        records[1]["error"]
            .as_str()
            .unwrap()
            .contains("nothing to draw"),
        "{}",
        records[1]
    );
    assert!(
        records[2]["error"]
            .as_str()
            .unwrap()
            .contains("cannot decode")
    );
    assert_eq!(
        records[4]["outputs"],
        serde_json::json!(["sub/horse.svg", "sub/horse.png"])
    );
}

#[test]
fn an_image_is_reproduced_alone_by_draw_with_its_manifest_seed() {
    let dir = scratch_dir("batch-draw");
    let input = dataset(&dir);
    let out = dir.join("out");
    let flags = [
        "--composite",
        "2",
        "--algos",
        "ga,de",
        "--margin",
        "20",
        "--hpgl-relative",
    ];
    let mut args = vec!["--format", "hpgl,svg"];
    args.extend(flags);
    let (code, stderr) = batch(&input, &out, &args);
    assert_eq!(code, 0, "{stderr}");
    let record = manifest(&out.join("manifest.jsonl"))
        .into_iter()
        .find(|r| r["input"] == "cats/chelsea.png")
        .unwrap();
    let seed = record["seed"].to_string();
    let alone = dir.join("alone");
    std::fs::create_dir_all(&alone).unwrap();
    let (hpgl, svg) = (alone.join("c.hpgl"), alone.join("c.svg"));
    let input_file = s(&input.join("cats/chelsea.png"));
    let (hpgl_s, svg_s) = (s(&hpgl), s(&svg));
    let mut draw = vec![
        "draw",
        &input_file,
        "-o",
        &hpgl_s,
        "-o",
        &svg_s,
        "--points",
        "200",
        "--seed",
        &seed,
        "-q",
    ];
    draw.extend(flags);
    let (code, _, stderr) = scribgen(&draw);
    assert_eq!(code, 0, "{stderr}");
    let hpgl_bytes = std::fs::read(out.join("cats/chelsea.hpgl")).unwrap();
    assert!(
        String::from_utf8_lossy(&hpgl_bytes).contains("PR"),
        "relative HPGL"
    );
    assert_eq!(std::fs::read(hpgl).unwrap(), hpgl_bytes);
    assert_eq!(
        std::fs::read(svg).unwrap(),
        std::fs::read(out.join("cats/chelsea.svg")).unwrap()
    );
    // The layout record draw writes beside an HP-GL file, batch writes
    // too: the same bytes, and eval needs no flags to place the plot.
    let record = out.join("cats/chelsea.hpgl.scribgen.json");
    assert_eq!(
        std::fs::read(&record).unwrap(),
        std::fs::read(alone.join("c.hpgl.scribgen.json")).unwrap()
    );
    let batch_hpgl = s(&out.join("cats/chelsea.hpgl"));
    let (code, stdout, stderr) =
        scribgen(&["eval", &batch_hpgl, "--target", &input_file, "--json"]);
    assert_eq!(code, 0, "{stderr}");
    let evaluated: Value = serde_json::from_str(&stdout).unwrap();
    assert!(
        evaluated["quality"]["coverage"].as_f64().unwrap() > 0.0,
        "{stdout}"
    );
}

#[test]
fn two_shards_make_the_files_and_manifest_of_the_whole_run() {
    let dir = scratch_dir("batch-shards");
    let input = dataset(&dir);
    let (whole, split) = (dir.join("whole"), dir.join("split"));
    let (code, stderr) = batch(&input, &whole, &["-q"]);
    assert_eq!(code, 0, "{stderr}");

    // Both shards at once, into the same folder.
    let shard = |i: &'static str| {
        let (input, split) = (input.clone(), split.clone());
        std::thread::spawn(move || batch(&input, &split, &["--shard", i]))
    };
    let (first, second) = (shard("1/2"), shard("2/2"));
    let (first, second) = (first.join().unwrap(), second.join().unwrap());
    assert_eq!(first.0, 0, "{}", first.1);
    assert_eq!(second.0, 0, "{}", second.1);
    assert_eq!(
        summary(&first.1),
        format!("3 images: 3 drawn, 0 failed, 0 skipped → {}", s(&split))
    );
    assert!(
        summary(&second.1).starts_with("2 images: 2 drawn"),
        "{}",
        second.1
    );

    assert_eq!(
        outputs(&split),
        outputs(&whole),
        "same files, byte for byte"
    );
    let shards: Vec<Value> = ["manifest-1-of-2.jsonl", "manifest-2-of-2.jsonl"]
        .iter()
        .flat_map(|m| manifest(&split.join(m)))
        .collect();
    let whole_manifest = manifest(&whole.join("manifest.jsonl"));
    assert_eq!(timeless(shards.clone()), timeless(whole_manifest));

    // An unsharded resume gathers the shards' lines, as they were.
    let (code, stderr) = batch(&input, &split, &["--resume", "-q"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(summary(&stderr).starts_with("5 images: 0 drawn, 0 failed, 5 skipped"));
    let mut gathered = shards;
    gathered.sort_by_key(|l| l["input"].as_str().unwrap().to_string());
    assert_eq!(manifest(&split.join("manifest.jsonl")), gathered);

    // More shards than images: an empty shard is not an error.
    let (code, stderr) = batch(&input, &split, &["--shard", "7/7"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        summary(&stderr).starts_with("0 images: 0 drawn"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(split.join("manifest-7-of-7.jsonl")).unwrap(),
        ""
    );
}

#[test]
fn resume_does_no_work_twice() {
    let dir = scratch_dir("batch-resume");
    let input = dataset(&dir);
    let out = dir.join("out");
    let formats = ["--format", "svg,png", "--png-size", "256"];
    let (code, stderr) = batch(&input, &out, &formats);
    assert_eq!(code, 0, "{stderr}");
    let (files, times) = (outputs(&out), mtimes(&out));
    let first_manifest = std::fs::read_to_string(out.join("manifest.jsonl")).unwrap();

    let mut resume = formats.to_vec();
    resume.extend(["--resume", "-q"]);
    let (code, stderr) = batch(&input, &out, &resume);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(
        stderr.trim_end(),
        format!("5 images: 0 drawn, 0 failed, 5 skipped → {}", s(&out))
    );
    assert_eq!(outputs(&out), files);
    assert_eq!(mtimes(&out), times, "nothing rewritten");
    assert_eq!(
        std::fs::read_to_string(out.join("manifest.jsonl")).unwrap(),
        first_manifest,
        "the previous lines kept"
    );

    std::fs::remove_file(out.join("cats/chelsea.png")).unwrap();
    let (code, stderr) = batch(&input, &out, &resume);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        summary(&stderr).starts_with("5 images: 1 drawn, 0 failed, 4 skipped"),
        "{stderr}"
    );
    assert_eq!(outputs(&out), files, "redrawn the same");
    let now = mtimes(&out);
    for (name, t) in &times {
        if !name.starts_with("cats/chelsea.") {
            assert_eq!(&now[name], t, "{name} rewritten");
        }
    }
    let lines = manifest(&out.join("manifest.jsonl"));
    let first: Vec<Value> = first_manifest
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(timeless(lines.clone()), timeless(first.clone()));
    let kept = |l: &Value| l["input"] != "cats/chelsea.png";
    assert_eq!(
        lines.into_iter().filter(kept).collect::<Vec<_>>(),
        first.into_iter().filter(kept).collect::<Vec<_>>(),
        "skipped images keep their lines, timing included"
    );
}

#[test]
fn two_jobs_give_the_bytes_of_one() {
    let dir = scratch_dir("batch-jobs");
    let input = dataset(&dir);
    let (one, two) = (dir.join("one"), dir.join("two"));
    let formats = ["--format", "svg,png,gcode", "--png-size", "256", "-q"];
    let mut args = formats.to_vec();
    args.extend(["--jobs", "1"]);
    assert_eq!(batch(&input, &one, &args).0, 0);
    let mut args = formats.to_vec();
    args.extend(["--jobs", "2"]);
    assert_eq!(batch(&input, &two, &args).0, 0);
    let files = outputs(&one);
    // Three formats and the G-code's layout record, for five images.
    assert_eq!(files.len(), 20);
    assert!(files.contains_key("cats/deep/astronaut.gcode"));
    assert!(files.contains_key("cats/deep/astronaut.gcode.scribgen.json"));
    assert_eq!(outputs(&two), files);
    assert_eq!(
        timeless(manifest(&two.join("manifest.jsonl"))),
        timeless(manifest(&one.join("manifest.jsonl")))
    );
}

#[test]
fn inputs_are_never_overwritten_and_outputs_never_shared() {
    let dir = scratch_dir("batch-conflicts");
    for name in ["cat.png", "cat.jpg", "dog.jpeg", "dog.jpg"] {
        std::fs::copy(data("horse.png"), dir.join(name)).unwrap();
    }
    let before = tree(&dir);
    let (code, stderr) = batch(&dir, &dir, &["--format", "svg,png", "-q"]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("4 images: 1 drawn, 3 failed, 0 skipped"),
        "{stderr}"
    );
    let after = tree(&dir);
    for (name, bytes) in &before {
        assert_eq!(&after[name], bytes, "{name} overwritten");
    }
    let new: Vec<&String> = after.keys().filter(|k| !before.contains_key(*k)).collect();
    assert_eq!(new, ["dog.png", "dog.svg", "manifest.jsonl"]);
    let errors: Vec<(String, Value)> = manifest(&dir.join("manifest.jsonl"))
        .into_iter()
        .map(|r| (r["input"].as_str().unwrap().to_string(), r["error"].clone()))
        .collect();
    assert_eq!(errors[0].0, "cat.jpg");
    assert_eq!(
        errors[0].1,
        "output 'cat.png' would overwrite an input image"
    );
    assert_eq!(
        errors[1].1,
        "output 'cat.png' would overwrite an input image"
    );
    assert_eq!(errors[2], ("dog.jpeg".to_string(), Value::Null));
    assert_eq!(
        errors[3].1,
        "output 'dog.svg' is also the output of 'dog.jpeg'"
    );
}

#[test]
fn an_output_folder_inside_the_input_is_not_read_as_input() {
    let dir = scratch_dir("batch-inside");
    std::fs::copy(data("horse.png"), dir.join("horse.png")).unwrap();
    let out = dir.join("drawn");
    for _ in 0..2 {
        let (code, stderr) = batch(&dir, &out, &["--format", "png", "--png-size", "64", "-q"]);
        assert_eq!(code, 0, "{stderr}");
        assert!(summary(&stderr).starts_with("1 image: 1 drawn"), "{stderr}");
    }
    let files: Vec<String> = tree(&dir).into_keys().collect();
    assert_eq!(
        files,
        ["drawn/horse.png", "drawn/manifest.jsonl", "horse.png"]
    );
}

#[test]
fn errors_that_stop_the_batch_before_any_work() {
    let dir = scratch_dir("batch-refused");
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let out = dir.join("out");
    let cases: [(&Path, &[&str], i32, &str); 6] = [
        (&empty, &[], 1, "no images in"),
        (&dir.join("missing"), &[], 1, "does not exist"),
        (
            &empty,
            &["--format", "svg,jpg"],
            2,
            "unknown --format 'jpg'",
        ),
        (&empty, &["--jobs", "0"], 2, "--jobs 0 is out of range"),
        (&empty, &["--shard", "3/2"], 2, "'3/2' is not a shard"),
        (
            &empty,
            &["--population", "1"],
            2,
            "--population 1 is out of range",
        ),
    ];
    for (input, flags, code, needle) in cases {
        let (status, stderr) = batch(input, &out, flags);
        assert_eq!(status, code, "{flags:?}: {stderr}");
        assert!(stderr.contains(needle), "{flags:?}: {stderr}");
    }
    assert!(!out.exists(), "nothing created");
}

#[test]
fn fnv1a64_matches_the_reference_values() {
    assert_eq!(fnv1a64(""), 0xcbf2_9ce4_8422_2325);
    assert_eq!(fnv1a64("a"), 0xaf63_dc4c_8601_ec8c);
    assert_eq!(fnv1a64("foobar"), 0x8594_4171_f739_67e8);
}

#[test]
fn item_seeds_depend_on_the_run_seed_and_the_path_only() {
    assert_ne!(item_seed(1, "a/cat.jpg"), item_seed(2, "a/cat.jpg"));
    assert_ne!(item_seed(1, "a/cat.jpg"), item_seed(1, "b/cat.jpg"));
    // Pinned: a change here changes every dataset ever made.
    assert_eq!(item_seed(1, "cat.png"), 5_186_542_901_441_066_347);
}

#[test]
fn shards_partition_the_positions() {
    let shards: Vec<Shard> = ["1/3", "2/3", "3/3"]
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    for position in 0..10 {
        let owners: Vec<usize> = (0..3).filter(|&k| shards[k].takes(position)).collect();
        assert_eq!(owners, [position % 3], "position {position}");
    }
    for bad in ["0/2", "3/2", "1", "a/b", "1/0", "-1/2", ""] {
        assert!(bad.parse::<Shard>().is_err(), "{bad}");
    }
    assert_eq!(manifest_name(None), "manifest.jsonl");
    assert_eq!(manifest_name(Some(shards[1])), "manifest-2-of-3.jsonl");
}

#[test]
fn outputs_replace_the_extension() {
    assert_eq!(output_rel("a/b/cat.jpg", Format::Svg), "a/b/cat.svg");
    assert_eq!(
        output_rel("x.y/cat.tar.GIF", Format::Hpgl),
        "x.y/cat.tar.hpgl"
    );
}

#[cfg(unix)]
#[test]
fn a_link_to_a_device_is_named_for_what_it_is() {
    // Issue 29.20: a link to /dev/zero was listed as "a broken link".
    let dir = scratch_dir("batch-device-link");
    let input = dir.join("in");
    std::fs::create_dir_all(&input).unwrap();
    std::fs::copy(data("horse.png"), input.join("horse.png")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", input.join("zero.png")).unwrap();
    std::os::unix::fs::symlink(dir.join("gone.png"), input.join("gone.png")).unwrap();
    let (code, stderr) = batch(&input, &dir.join("out"), &[]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stderr.contains("not drawn: zero.png: a link to something that is not a regular file"),
        "{stderr}"
    );
    assert!(
        stderr.contains("not drawn: gone.png: a broken link"),
        "{stderr}"
    );
}

#[test]
fn resume_draws_again_a_replaced_image_and_an_hpgl_file_without_its_record() {
    // Issue 29.7: an input replaced by another image of the same name was
    // "skipped (outputs complete, same settings)", its stale drawing
    // kept. Issue 29.8: with the HP-GL layout record deleted or damaged,
    // the image was skipped and `eval out/a.hpgl` then failed.
    let dir = scratch_dir("batch-resume-stale");
    let input = dir.join("in");
    std::fs::create_dir(&input).unwrap();
    std::fs::copy(data("camera.png"), input.join("a.png")).unwrap();
    std::fs::copy(data("horse.png"), input.join("b.png")).unwrap();
    let out = dir.join("out");
    let formats = ["--format", "svg,hpgl"];
    let (code, stderr) = batch(&input, &out, &formats);
    assert_eq!(code, 0, "{stderr}");
    let first = outputs(&out);
    let resume = ["--format", "svg,hpgl", "--resume", "-q"];
    let redrawn = |stderr: &str, n: usize| {
        assert!(
            summary(stderr)
                .starts_with(&format!("2 images: {n} drawn, 0 failed, {} skipped", 2 - n)),
            "{stderr}"
        );
    };

    std::fs::copy(data("coffee.png"), input.join("a.png")).unwrap();
    let (code, stderr) = batch(&input, &out, &resume);
    assert_eq!(code, 0, "{stderr}");
    redrawn(&stderr, 1);
    assert_ne!(
        outputs(&out)["a.svg"],
        first["a.svg"],
        "the new image drawn"
    );
    assert_eq!(outputs(&out)["b.svg"], first["b.svg"]);

    for damage in ["remove", "truncate"] {
        let record = out.join("b.hpgl.scribgen.json");
        match damage {
            "remove" => std::fs::remove_file(&record).unwrap(),
            _ => std::fs::write(&record, "{").unwrap(),
        }
        let (code, stderr) = batch(&input, &out, &resume);
        assert_eq!(code, 0, "{stderr}");
        redrawn(&stderr, 1);
        let (code, _, err) = scribgen(&[
            "eval",
            &s(&out.join("b.hpgl")),
            "--target",
            &s(&input.join("b.png")),
        ]);
        assert_eq!(code, 0, "{damage}: {err}");
    }
    let (code, stderr) = batch(&input, &out, &resume);
    assert_eq!(code, 0, "{stderr}");
    redrawn(&stderr, 0);
    // The manifest is untrusted when read back: a line naming a file
    // outside the image's own records is drawn again, that file unread.
    let secret = dir.join("secret.json");
    std::fs::copy(out.join("b.hpgl.scribgen.json"), &secret).unwrap();
    let manifest = out.join("manifest.jsonl");
    let lines: Vec<String> = std::fs::read_to_string(&manifest)
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: Value = serde_json::from_str(l).unwrap();
            if v["input"] == "b.png" {
                v["beside"][0]["path"] = "../secret.json".into();
            }
            v.to_string()
        })
        .collect();
    std::fs::write(&manifest, lines.join("\n") + "\n").unwrap();
    let (code, stderr) = batch(&input, &out, &["--format", "svg,hpgl", "--resume"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stderr.contains("none of its outputs' layout records"),
        "{stderr}"
    );
    assert!(
        summary(&stderr).starts_with("2 images: 1 drawn, 0 failed, 1 skipped"),
        "{stderr}"
    );
}
