//! Faults and reproducibility: interrupts, threads, animation frames.

mod common;

use common::{data, files_in, scratch_dir, scribgen};
use std::process::Command;

#[test]
fn an_interrupted_run_leaves_no_partial_output_and_no_temporary_file() {
    let dir = scratch_dir("interrupt");
    let out = dir.join("out.svg");
    std::fs::write(&out, "previous drawing").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_scribgen"))
        .args([
            "draw",
            &data("camera.png").display().to_string(),
            "-o",
            &out.display().to_string(),
        ])
        .args([
            "-o",
            &dir.join("out.png").display().to_string(),
            "--points",
            "50000",
            "--population",
            "500",
            "--quiet",
        ])
        .spawn()
        .unwrap();
    // Let it get well into the optimisation, then Ctrl-C.
    std::thread::sleep(std::time::Duration::from_millis(700));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let code = child.wait().unwrap().code();
    assert_eq!(code, Some(130), "exit status after SIGINT");
    assert_eq!(files_in(&dir), ["out.svg"], "no new or temporary files");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "previous drawing");
}

#[test]
fn svg_png_and_hpgl_are_identical_on_one_and_two_threads() {
    let dir = scratch_dir("threads-all");
    let mut runs = Vec::new();
    for threads in ["1", "2"] {
        let files: Vec<_> = ["svg", "png", "hpgl"]
            .iter()
            .map(|e| dir.join(format!("t{threads}.{e}")))
            .collect();
        let mut args: Vec<String> = vec![
            "--threads".into(),
            threads.into(),
            "draw".into(),
            data("chelsea.png").display().to_string(),
        ];
        for f in &files {
            args.extend(["-o".into(), f.display().to_string()]);
        }
        args.extend(
            [
                "--composite",
                "3",
                "--algos",
                "pso,hho,de",
                "--smooth",
                "fit",
                "--profile",
                "hp7550a",
                "--paper",
                "a4",
                "--margin",
                "20",
                "--points",
                "900",
                "--png-size",
                "300",
                "--quiet",
            ]
            .map(String::from),
        );
        let argv: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, _, err) = scribgen(&argv);
        assert_eq!(code, 0, "{err}");
        runs.push(
            files
                .iter()
                .map(|f| std::fs::read(f).unwrap())
                .collect::<Vec<_>>(),
        );
    }
    for (k, ext) in ["svg", "png", "hpgl"].iter().enumerate() {
        assert_eq!(
            runs[0][k], runs[1][k],
            "{ext} differs between 1 and 2 threads"
        );
    }
}

#[test]
fn the_animation_has_the_asked_frames_and_ends_on_the_final_png() {
    use image::AnimationDecoder;
    let dir = scratch_dir("animate");
    let (anim, png) = (dir.join("grow.apng"), dir.join("final.png"));
    let (code, _, err) = scribgen(&[
        "draw",
        &data("horse.png").display().to_string(),
        "-o",
        &png.display().to_string(),
        "--animate",
        &anim.display().to_string(),
        "--frames",
        "12",
        "--points",
        "600",
        "--png-size",
        "256",
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    let file = std::io::BufReader::new(std::fs::File::open(&anim).unwrap());
    let frames: Vec<image::Frame> = image::codecs::png::PngDecoder::new(file)
        .unwrap()
        .apng()
        .unwrap()
        .into_frames()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(frames.len(), 12);
    let last = frames.last().unwrap().buffer();
    let final_png = image::open(&png).unwrap().to_rgba8();
    assert_eq!(last, &final_png, "the last frame is the final drawing");
    // The drawing grows: each frame has at least the ink of the one before.
    let ink = |f: &image::RgbaImage| f.pixels().map(|p| 255 - p.0[0] as u64).sum::<u64>();
    for w in frames.windows(2) {
        assert!(ink(w[1].buffer()) >= ink(w[0].buffer()));
    }
    assert!(
        ink(frames[0].buffer()) * 2 < ink(last),
        "the first frame is early in the drawing: {} vs {}",
        ink(frames[0].buffer()),
        ink(last)
    );
    // GIF too, with the frame count bounded.
    let gif = dir.join("grow.gif");
    let (code, _, err) = scribgen(&[
        "draw",
        &data("horse.png").display().to_string(),
        "-o",
        &dir.join("x.svg").display().to_string(),
        "--animate",
        &gif.display().to_string(),
        "--frames",
        "5",
        "--points",
        "300",
        "--png-size",
        "128",
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    let gif_frames = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(
        std::fs::File::open(&gif).unwrap(),
    ))
    .unwrap()
    .into_frames()
    .count();
    assert_eq!(gif_frames, 5);
}
