//! Benchmarks of a drawing, printed as Markdown tables for BENCHMARKS.md.
//!
//! `cargo run --release --features internals --example bench [-- IMAGE]` (default
//! `examples/camera.png`)
//!
//! 1. **The job in process**: `scribgen::draw` in the contour style (the
//!    default before round 29; the tone style's jobs are `--tone`'s) and
//!    in the paper style, on 1 thread and on all cores; median of the runs
//!    after an untimed warm-up, the styles and thread counts taking turns so that a slow spell of the machine hits them alike;
//!    and a composite of four independent runs (side by side, one thread
//!    each, on all cores).
//! 2. **The whole process, on an idle and on a busy machine**: this
//!    program run as `scribgen draw IMAGE -o OUT.svg --style contour` (the binary's own
//!    code path, `scribgen::cli::run`), with the default threads and with
//!    `--threads 1`, while 0, 1 and 4 other processes spin on the CPU;
//!    medians, the two thread settings taking turns; then the large job
//!    (`--points 20000 --resolution 1024`) and a composite of four
//!    independent runs (`--composite 4 --points 8000`) the same way.
//! 3. **The scorer**: the incremental O(segment) score of 100 candidate
//!    strokes against the full-frame reference evaluator (the tests'
//!    oracle) on a canvas holding the first 1000 strokes of a contour
//!    drawing.
//!
//! `cargo run --release --features internals --example bench -- --tone`
//! measures the default (tone) style's jobs instead (issue 28), whole
//! process as in 2., from a 15-megapixel JPEG (`tests/data/panda.jpg`
//! enlarged to 4500 × 3000, as a phone photo is): an A4 drawing, an A3
//! poster at the defaults (about 140 m of line), a denser one (`--density
//! 2`, about 210 m) and, beside them, the
//! contour style's dense drawing (`--style contour --points 50000
//! --resolution 1024`).
//!
//! `cargo run --release --features internals --example bench -- --colour`
//! measures the colour separation (issue 31) the same way, from
//! `tests/data/kingfisher.jpg` enlarged to 4740 × 3160 (15 megapixels):
//! four pens (cyan, magenta, yellow, black) on A4 beside the monochrome
//! default.

use clap::Parser;
use kurbo::Point;
use rand::{RngExt, SeedableRng};
use scribgen::Config;
use scribgen::internals::{InkCanvas, Rng, Stamp};
use std::process::{Child, Command, Stdio};
use std::time::Instant;

/// Timed runs of the default job per thread count.
const RUNS: usize = 15;
/// Timed runs of the paper style (ten times slower) per thread count.
const PAPER_RUNS: usize = 5;
/// Timed whole-process runs per condition and thread setting, for the
/// default job and for the large one (20 000 points at 1024 px).
const PROCESS_RUNS: usize = 11;
const LARGE_RUNS: usize = 5;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    // The child modes: a competing CPU-bound process, or the command line.
    match args.get(1).map(String::as_str) {
        Some("--burn") => burn(),
        Some("--cli") => {
            let cli = scribgen::cli::Cli::parse_from(
                std::iter::once("scribgen".to_string()).chain(args[2..].iter().cloned()),
            );
            if let Err(e) = scribgen::cli::run(cli) {
                eprintln!("scribgen: error: {e}");
                std::process::exit(e.exit_code());
            }
            return;
        }
        Some("--tone") => return tone_jobs(),
        Some("--colour") => return colour_jobs(),
        _ => {}
    }
    let path = args
        .get(1)
        .cloned()
        .unwrap_or_else(|| "examples/camera.png".into());
    let image = image::open(&path).expect("readable image");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!("image: {path}, {cores} cores\n");
    in_process(&image, cores);
    // The contour style's jobs, by name: the tables of BENCHMARKS.md's
    // first section (the default style's are `--tone`'s).
    whole_process(&path, &["--style", "contour"], PROCESS_RUNS, cores);
    whole_process(
        &path,
        &[
            "--style",
            "contour",
            "--points",
            "20000",
            "--resolution",
            "1024",
        ],
        LARGE_RUNS,
        cores,
    );
    whole_process(
        &path,
        &["--style", "contour", "--composite", "4", "--points", "8000"],
        LARGE_RUNS,
        cores,
    );
    scorer(&image);
}

/// `source` enlarged to `width` × `height` and saved as a JPEG in the
/// temporary folder, as a phone photo is (the caller removes it), and the
/// cores; says so on stdout.
fn phone_photo(source: &str, width: u32, height: u32) -> (std::path::PathBuf, usize) {
    let photo = std::env::temp_dir().join(format!("scribgen-bench-{}.jpg", std::process::id()));
    image::open(source)
        .expect("a bundled photo")
        .resize_exact(width, height, image::imageops::FilterType::Triangle)
        .to_rgb8()
        .save(&photo)
        .expect("a writable temporary folder");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!("image: {source} at {width} × {height} px (JPEG), {cores} cores");
    (photo, cores)
}

/// The tone style's jobs from a 15-megapixel JPEG, whole process.
fn tone_jobs() {
    let (photo, cores) = phone_photo("tests/data/panda.jpg", 4500, 3000);
    let photo_name = photo.to_string_lossy().into_owned();
    for flags in [
        &["--style", "tone", "--page", "a4"][..],
        &["--style", "tone", "--page", "a3"],
        &["--style", "tone", "--page", "a3", "--density", "2"],
        &[
            "--style",
            "contour",
            "--points",
            "50000",
            "--resolution",
            "1024",
            "--page",
            "a4",
        ],
    ] {
        whole_process(&photo_name, flags, LARGE_RUNS, cores);
    }
    let _ = std::fs::remove_file(&photo);
}

/// The colour separation's job from a 15-megapixel JPEG, whole process,
/// beside the monochrome default of the same photo.
fn colour_jobs() {
    let (photo, cores) = phone_photo("tests/data/kingfisher.jpg", 4740, 3160);
    let photo_name = photo.to_string_lossy().into_owned();
    let cmyk = "cyan:0.5,magenta:0.5,yellow:0.5,black:0.3";
    for flags in [
        &["--page", "a4"][..],
        &["--page", "a4", "--colour", "separate", "--pens", cmyk],
    ] {
        whole_process(&photo_name, flags, LARGE_RUNS, cores);
    }
    let _ = std::fs::remove_file(&photo);
}

/// `scribgen::draw` on one scoring thread or on all cores: seconds.
fn time_draw(image: &image::DynamicImage, config: &Config, one_thread: bool) -> f64 {
    let timed = || {
        let started = Instant::now();
        scribgen::draw(image, config, &mut |_| {}).expect("drawable image");
        started.elapsed().as_secs_f64()
    };
    if one_thread {
        // On a worker of a one-thread pool, as `batch` runs each image.
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("a thread pool");
        pool.install(timed)
    } else {
        timed()
    }
}

fn in_process(image: &image::DynamicImage, cores: usize) {
    println!("| job (in process) | 1 thread (ms) | {cores} threads (ms) | speed-up |");
    println!("|---|---|---|---|");
    for (label, config, runs) in [
        ("contour style", Config::contour(), RUNS),
        ("paper style", Config::paper(), PAPER_RUNS),
        (
            "composite of 4 independent runs, 8000 points",
            Config {
                composite: 4,
                points: 8000,
                ..Config::contour()
            },
            PAPER_RUNS,
        ),
    ] {
        let mut times = [Vec::new(), Vec::new()];
        for run in 0..=runs {
            for (slot, one_thread) in [true, false].into_iter().enumerate() {
                let seconds = time_draw(image, &config, one_thread);
                if run > 0 {
                    times[slot].push(seconds);
                }
            }
        }
        let [one, all] = times.map(|t| median(t) * 1e3);
        println!("| {label} | {one:.1} | {all:.1} | {:.2}× |", one / all);
    }
}

/// Spins until killed: a competing CPU-bound process.
fn burn() -> ! {
    let mut x = 1u64;
    loop {
        x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
    }
}

/// `scribgen draw IMAGE -o OUT.svg FLAGS` on the default threads and on
/// one, `runs` times each, idle and beside 1 and 4 CPU-bound processes.
fn whole_process(image: &str, flags: &[&str], runs: usize, cores: usize) {
    let exe = std::env::current_exe().expect("this program's path");
    let out = std::env::temp_dir().join(format!("scribgen-bench-{}.svg", std::process::id()));
    let run = |threads: Option<usize>| {
        let mut command = Command::new(&exe);
        command.arg("--cli");
        if let Some(t) = threads {
            command.args(["--threads", &t.to_string()]);
        }
        command
            .args(["draw", image, "-o"])
            .arg(&out)
            .args(flags)
            .arg("--quiet");
        let started = Instant::now();
        let status = command.status().expect("the bench runs itself");
        assert!(status.success(), "scribgen draw failed");
        started.elapsed().as_secs_f64()
    };
    let flags_shown: String = flags.iter().map(|f| format!(" {f}")).collect();
    println!(
        "\n| whole process: `scribgen draw {image} -o out.svg{flags_shown}` | default threads (ms) | `--threads 1` (ms) | default ÷ one thread |"
    );
    println!("|---|---|---|---|");
    for busy in [0, 1, 4] {
        let burners: Vec<Child> = (0..busy)
            .map(|_| {
                Command::new(&exe)
                    .arg("--burn")
                    .stdout(Stdio::null())
                    .spawn()
                    .expect("a competing process")
            })
            .collect();
        let mut times = [Vec::new(), Vec::new()];
        for round in 0..=runs {
            for (slot, threads) in [None, Some(1)].into_iter().enumerate() {
                let seconds = run(threads);
                if round > 0 {
                    times[slot].push(seconds);
                }
            }
        }
        for mut b in burners {
            let _ = b.kill();
            let _ = b.wait();
        }
        let [default, one] = times.map(|t| median(t) * 1e3);
        let condition = match busy {
            0 => "idle".to_string(),
            n => format!(
                "{n} CPU-bound process{} beside it",
                if n > 1 { "es" } else { "" }
            ),
        };
        println!(
            "| {condition} ({cores} cores) | {default:.0} | {one:.0} | {:.2} |",
            default / one
        );
    }
    let _ = std::fs::remove_file(&out);
}

fn scorer(image: &image::DynamicImage) {
    let drawing = scribgen::draw(image, &Config::contour(), &mut |_| {}).expect("drawable image");
    let target = &drawing.target;
    let points = &drawing.runs[0].points;
    let radius = drawing
        .layout
        .pen_width_px(drawing.document.layers[0].pen.width_mm)
        / 2.0;
    let mut canvas = InkCanvas::new(target);
    let mut stamp = Stamp::new();
    for w in points[..1000].windows(2) {
        canvas.stamp_segment(w[0], w[1], radius, &mut stamp);
        canvas.commit(&stamp);
    }
    let anchor = points[999];
    let mut rng = Rng::seed_from_u64(3);
    let (w, h) = (target.width() as f64, target.height() as f64);
    // Half near the line's end, half anywhere, as the driver's immigrants.
    let candidates: Vec<Point> = (0..100)
        .map(|i| {
            if i % 2 == 0 {
                Point::new(
                    (anchor.x + rng.random_range(-12.8..12.8)).clamp(0.0, w),
                    (anchor.y + rng.random_range(-12.8..12.8)).clamp(0.0, h),
                )
            } else {
                Point::new(rng.random_range(0.0..w), rng.random_range(0.0..h))
            }
        })
        .collect();
    let (mut incremental, mut reference) = (Vec::new(), Vec::new());
    for _ in 0..7 {
        let t = Instant::now();
        let mut sum = 0i64;
        for _ in 0..100 {
            for &c in &candidates {
                sum += canvas.score_segment(anchor, c, radius).error;
            }
        }
        incremental.push(t.elapsed().as_secs_f64() / 10_000.0);
        let t = Instant::now();
        let mut check = 0i64;
        for &c in &candidates {
            canvas.stamp_segment(anchor, c, radius, &mut stamp);
            check += canvas.full_frame_error_with(&stamp) - canvas.error();
        }
        reference.push(t.elapsed().as_secs_f64() / 100.0);
        assert_eq!(sum, 100 * check, "incremental and full-frame scores agree");
    }
    let (inc, full) = (median(incremental), median(reference));
    let mean_len = candidates.iter().map(|c| c.distance(anchor)).sum::<f64>() / 100.0;
    println!(
        "\n| scorer (1 thread, mean candidate stroke {mean_len:.0} px, pen {:.2} px) | per candidate (µs) |",
        2.0 * radius
    );
    println!("|---|---|");
    println!("| incremental O(segment) | {:.3} |", inc * 1e6);
    println!("| full-frame reference | {:.1} |", full * 1e6);
    println!(
        "\nfull-frame ÷ incremental, per candidate: {:.0}×",
        full / inc
    );
}
