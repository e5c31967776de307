//! The command line: parse flags, call the library, report. All printing
//! happens here (the library never prints).

use crate::output::file::{Format, check_writable, write_atomic};
use crate::{Config, Drawing, Error, optimize};
use clap::{Args, Parser, Subcommand};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Parser, Debug)]
#[command(
    name = "scribgen",
    version,
    about = "Scribble art for pen plotters from photographs"
)]
pub struct Cli {
    /// Worker threads for scoring candidates (default: all cores, or
    /// RAYON_NUM_THREADS when set). Results do not depend on it.
    #[arg(long, global = true)]
    pub threads: Option<usize>,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Draw a scribble of INPUT.
    Draw(DrawArgs),
    /// Draw INPUT with several backbones and compare them side by side.
    Compare(CompareArgs),
    /// Measure a written drawing (.svg or .png) against the LoG target of its input.
    Eval(EvalArgs),
}

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// The drawing: .svg (rendered by resvg) or .png.
    pub file: PathBuf,
    /// The input image the drawing was made from.
    #[arg(long)]
    pub target: PathBuf,
    /// Long side of the working raster (an SVG from draw records its own).
    #[arg(long, default_value_t = 256)]
    pub resolution: u32,
    /// Gaussian blur of the target (an SVG from draw records its own).
    #[arg(long, default_value_t = 1.0)]
    pub sigma: f64,
    /// Print one JSON object on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct DrawArgs {
    /// The input image (PNG or JPEG).
    pub input: PathBuf,
    /// Output file; the format follows the extension (.svg, .png). Repeat for several.
    #[arg(short, long = "output", required = true)]
    pub outputs: Vec<PathBuf>,
    #[command(flatten)]
    pub scribble: ScribbleArgs,
    /// Long side of PNG outputs, pixels.
    #[arg(long, default_value_t = 1024)]
    pub png_size: u32,
    /// Also write the LoG target (black = ink wanted) as a PNG.
    #[arg(long)]
    pub target_out: Option<PathBuf>,
    /// Per-generation statistics (best MSE, PSNR, evaluations, chosen point) as .json or .csv.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// The convergence curve (PSNR per generation) as an SVG chart.
    #[arg(long)]
    pub convergence: Option<PathBuf>,
    /// No progress bar and no summary.
    #[arg(long, short)]
    pub quiet: bool,
    /// Print one JSON summary object on stdout (logs stay on stderr).
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// The input image (PNG or JPEG).
    pub input: PathBuf,
    /// Output folder (created if missing).
    #[arg(short, long = "output")]
    pub out_dir: PathBuf,
    /// Backbones to compare, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "ga,de,pso,gsa,hho")]
    pub algos: Vec<String>,
    #[command(flatten)]
    pub scribble: ScribbleArgs,
    /// Long side of the PNG outputs, pixels.
    #[arg(long, default_value_t = 1024)]
    pub png_size: u32,
    /// No summary on stderr.
    #[arg(long, short)]
    pub quiet: bool,
}

/// The flags that decide a drawing (everything in [`Config`]).
#[derive(Args, Debug)]
pub struct ScribbleArgs {
    /// Metaheuristic backbone.
    #[arg(long, default_value = "ga")]
    pub algo: String,
    /// Generations, and so points of the scribble.
    #[arg(long, default_value_t = 2000)]
    pub points: usize,
    /// Population size of the backbone.
    #[arg(long, default_value_t = 100)]
    pub population: usize,
    /// Seed of the random generator; same seed, same drawing.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Long side of the working raster, pixels.
    #[arg(long, default_value_t = 256)]
    pub resolution: u32,
    /// Gaussian blur of the LoG target, working pixels.
    #[arg(long, default_value_t = 1.0)]
    pub sigma: f64,
    /// Pen width in working pixels.
    #[arg(long, default_value_t = 1.0)]
    pub pen_width: f64,
    /// How a new point joins the path.
    #[arg(long, value_enum, default_value_t = optimize::Grow::Append)]
    pub grow: optimize::Grow,
    /// Weight of the lookahead: how much a candidate is worth for the unmet
    /// demand around it (0 = pure greedy).
    #[arg(long, default_value_t = Config::default().lookahead)]
    pub lookahead: f64,
    /// Fraction of the population replaced each generation by random
    /// immigrants, half near the drawing's end, half where ink is wanted.
    #[arg(long, default_value_t = Config::default().immigrants)]
    pub immigrants: f64,
    /// ScribGA: probability that a child blends its parents.
    #[arg(long, default_value_t = optimize::ga::GaParams::default().crossover_rate)]
    pub crossover_rate: f64,
    /// ScribGA: probability that a child is mutated.
    #[arg(long, default_value_t = optimize::ga::GaParams::default().mutation_rate)]
    pub mutation_rate: f64,
    /// ScribGA: mutation step as a fraction of the long side.
    #[arg(long, default_value_t = optimize::ga::GaParams::default().mutation_scale)]
    pub mutation_scale: f64,
    /// ScribGA: individuals carried unchanged into the next generation.
    #[arg(long, default_value_t = optimize::ga::GaParams::default().elite)]
    pub elite: usize,
}

impl ScribbleArgs {
    fn config(&self) -> Config {
        let mut config = Config {
            algo: self.algo.clone(),
            points: self.points,
            pen_width_px: self.pen_width,
            grow: self.grow,
            lookahead: self.lookahead,
            immigrants: self.immigrants,
            seed: self.seed,
            ..Config::default()
        };
        config.target.resolution = self.resolution;
        config.target.sigma = self.sigma;
        config.backbone.population = self.population;
        let ga = &mut config.backbone.ga;
        ga.crossover_rate = self.crossover_rate;
        ga.mutation_rate = self.mutation_rate;
        ga.mutation_scale = self.mutation_scale;
        ga.elite = self.elite;
        config
    }
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<(), Error> {
    if let Some(threads) = cli.threads {
        if !(1..=1024).contains(&threads) {
            return Err(Error::usage(format!(
                "--threads {threads} is out of range: use a value from 1 to 1024"
            )));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build_global()
            .map_err(|e| Error::runtime(format!("cannot start {threads} threads: {e}")))?;
    }
    match cli.command {
        Command::Draw(args) => draw(&args),
        Command::Compare(args) => compare(&args),
        Command::Eval(args) => eval(&args),
    }
}

fn check_png_size(size: u32) -> Result<(), Error> {
    if (16..=16384).contains(&size) {
        Ok(())
    } else {
        Err(Error::usage(format!(
            "--png-size {size} is out of range: use a value from 16 to 16384"
        )))
    }
}

/// Checks the optional side outputs' extensions.
fn side_output_format(path: &Path, flag: &str, allowed: &[&str]) -> Result<(), Error> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if ext.as_deref().is_some_and(|e| allowed.contains(&e)) {
        Ok(())
    } else {
        Err(Error::usage(format!(
            "{flag} '{}': use a file ending in .{}",
            path.display(),
            allowed.join(" or .")
        )))
    }
}

fn draw(args: &DrawArgs) -> Result<(), Error> {
    let config = args.scribble.config();
    config.validate()?;
    check_png_size(args.png_size)?;
    let mut outputs = Vec::new();
    for path in &args.outputs {
        outputs.push((path.as_path(), Format::from_path(path)?));
    }
    if let Some(p) = &args.target_out {
        side_output_format(p, "--target-out", &["png"])?;
    }
    if let Some(p) = &args.stats {
        side_output_format(p, "--stats", &["json", "csv"])?;
    }
    if let Some(p) = &args.convergence {
        side_output_format(p, "--convergence", &["svg"])?;
    }
    let side = [&args.target_out, &args.stats, &args.convergence];
    let all_outputs = args
        .outputs
        .iter()
        .chain(side.iter().copied().flatten())
        .map(PathBuf::as_path);
    for path in all_outputs {
        refuse_input_as_output(&args.input, path)?;
        check_writable(path)?;
    }
    let image = load_image(&args.input)?;

    let started = Instant::now();
    let mut bar = Progress::new(
        config.points,
        !args.quiet && std::io::stderr().is_terminal(),
    );
    let drawing = crate::draw(&image, &config, &mut |s| bar.update(s))?;
    bar.finish();
    let seconds = started.elapsed().as_secs_f64();

    for &(path, format) in &outputs {
        write_atomic(path, &render(&drawing, format, args.png_size)?)?;
    }
    if let Some(path) = &args.target_out {
        let bytes = crate::output::png::encode_gray(&drawing.target.to_image())?;
        write_atomic(path, &bytes)?;
    }
    if let Some(path) = &args.stats {
        let csv = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
        let text = if csv {
            crate::output::stats::to_csv(&drawing.run.stats)
        } else {
            crate::output::stats::to_json(&drawing.run.stats)
        };
        write_atomic(path, text.as_bytes())?;
    }
    if let Some(path) = &args.convergence {
        let title = format!("{} on {}", config.algo, args.input.display());
        let chart =
            crate::output::chart::convergence_svg(&title, &[(&config.algo, &drawing.run.stats)]);
        write_atomic(path, chart.as_bytes())?;
    }
    if args.json {
        let summary = serde_json::json!({
            "input": args.input.display().to_string(),
            "outputs": args.outputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            "points": drawing.run.points.len(),
            "evaluations": drawing.run.stats.last().map_or(0, |s| s.evaluations),
            "seconds": seconds,
            "quality": &drawing.quality,
            "pen_down_mm": drawing.document.pen_down_mm(),
            "pen_up_mm": drawing.document.pen_up_mm(),
            "paths": drawing.document.path_count(),
            "config": &config,
        });
        println!("{summary}");
    }
    if !args.quiet {
        let q = &drawing.quality;
        eprintln!(
            "{} points · PSNR {:.2} dB · edge F1 {:.3} (r=1) · SSIM {:.3} · {:.2} s → {}",
            drawing.run.points.len(),
            q.psnr,
            q.edge_r1.f1,
            q.ssim,
            seconds,
            args.outputs
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(())
}

fn compare(args: &CompareArgs) -> Result<(), Error> {
    let config = args.scribble.config();
    config.validate()?;
    check_png_size(args.png_size)?;
    for algo in &args.algos {
        Config {
            algo: algo.clone(),
            ..config.clone()
        }
        .validate()?;
    }
    std::fs::create_dir_all(&args.out_dir).map_err(|e| {
        Error::runtime(format!(
            "cannot create folder '{}': {e}",
            args.out_dir.display()
        ))
    })?;
    check_writable(&args.out_dir.join("summary.md"))?;
    let image = load_image(&args.input)?;
    let entries = crate::compare::compare(&image, &config, &args.algos)?;
    let dir = &args.out_dir;
    for e in &entries {
        write_atomic(
            &dir.join(format!("{}.svg", e.algo)),
            &render(&e.drawing, Format::Svg, args.png_size)?,
        )?;
        write_atomic(
            &dir.join(format!("{}.png", e.algo)),
            &render(&e.drawing, Format::Png, args.png_size)?,
        )?;
    }
    let sheet = crate::output::contact_sheet::contact_sheet(&image, &entries, 256)?;
    let bytes = crate::output::png::encode_rgba(sheet.as_raw(), sheet.width(), sheet.height())?;
    write_atomic(&dir.join("contact-sheet.png"), &bytes)?;
    let series: Vec<(&str, &[optimize::GenerationStats])> = entries
        .iter()
        .map(|e| (e.algo.as_str(), e.drawing.run.stats.as_slice()))
        .collect();
    let title = format!("convergence on {}", args.input.display());
    write_atomic(
        &dir.join("convergence.svg"),
        crate::output::chart::convergence_svg(&title, &series).as_bytes(),
    )?;
    let input = args.input.display().to_string();
    write_atomic(
        &dir.join("summary.md"),
        crate::compare::summary_markdown(&input, &config, &entries).as_bytes(),
    )?;
    write_atomic(
        &dir.join("summary.json"),
        crate::compare::summary_json(&config, &entries).as_bytes(),
    )?;
    if !args.quiet {
        eprint!(
            "{}",
            crate::compare::summary_markdown(&input, &config, &entries)
        );
        eprintln!("→ {}", dir.display());
    }
    Ok(())
}

fn eval(args: &EvalArgs) -> Result<(), Error> {
    let fallback = crate::target::TargetParams {
        resolution: args.resolution,
        sigma: args.sigma,
        ..Default::default()
    };
    Config {
        target: fallback.clone(),
        ..Config::default()
    }
    .validate()?;
    let kind = args
        .file
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let image = load_image(&args.target)?;
    let evaluation = match kind.as_deref() {
        Some("svg") => {
            let text = std::fs::read_to_string(&args.file).map_err(|e| {
                Error::runtime(format!("cannot read '{}': {e}", args.file.display()))
            })?;
            let params = crate::eval::target_params_from_svg(&text, &fallback)?;
            let target = crate::target::Target::from_image(&image, &params);
            crate::eval::evaluate_svg(&text, &target, None)?
        }
        Some("png") => {
            let drawing = load_image(&args.file)?;
            let target = crate::target::Target::from_image(&image, &fallback);
            let placement = crate::eval::Placement::image_page(&target);
            crate::eval::evaluate_png(&drawing, &target, placement)?
        }
        _ => {
            return Err(Error::usage(format!(
                "cannot evaluate '{}': use a .svg or .png file",
                args.file.display()
            )));
        }
    };
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&evaluation).expect("evaluation serialises")
        );
    } else {
        print!("{}", evaluation_table(&evaluation));
    }
    Ok(())
}

fn evaluation_table(e: &crate::eval::Evaluation) -> String {
    let q = &e.quality;
    let mut out = String::new();
    let mut row = |k: &str, v: String| out.push_str(&format!("{k:<24} {v}\n"));
    row("MSE", format!("{:.6}", q.mse));
    row("PSNR", format!("{:.2} dB", q.psnr));
    row("SSIM", format!("{:.4}", q.ssim));
    for (r, s) in [(1, &q.edge_r1), (2, &q.edge_r2)] {
        row(
            &format!("edge P / R / F1 (r={r})"),
            format!("{:.3} / {:.3} / {:.3}", s.precision, s.recall, s.f1),
        );
    }
    row("ink (mean darkness)", format!("{:.4}", q.ink));
    if let (Some(down), Some(up), Some(paths)) = (e.pen_down_mm, e.pen_up_mm, e.paths) {
        row("pen down / up", format!("{down:.1} mm / {up:.1} mm"));
        row("paths", paths.to_string());
    }
    out
}

fn render(drawing: &Drawing, format: Format, png_size: u32) -> Result<Vec<u8>, Error> {
    Ok(match format {
        Format::Svg => crate::output::svg::to_svg(&drawing.document).into_bytes(),
        Format::Png => crate::output::png::to_png(&drawing.document, png_size)?,
    })
}

fn refuse_input_as_output(input: &Path, output: &Path) -> Result<(), Error> {
    let same = match (input.canonicalize(), output.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => input == output,
    };
    if same {
        return Err(Error::usage(format!(
            "output '{}' is the input image: choose another output name",
            output.display()
        )));
    }
    Ok(())
}

/// Reads and decodes an image ([`crate::input::open`]).
pub fn load_image(path: &Path) -> Result<image::DynamicImage, Error> {
    crate::input::open(path)
}

/// A progress bar on stderr with ETA and the current PSNR, drawn at most
/// every 100 ms and only when stderr is a terminal.
struct Progress {
    total: usize,
    enabled: bool,
    started: Instant,
    last_draw: Option<Instant>,
}

impl Progress {
    fn new(total: usize, enabled: bool) -> Self {
        Self {
            total,
            enabled,
            started: Instant::now(),
            last_draw: None,
        }
    }

    fn update(&mut self, s: &optimize::GenerationStats) {
        if !self.enabled {
            return;
        }
        let now = Instant::now();
        if self
            .last_draw
            .is_some_and(|t| now - t < std::time::Duration::from_millis(100))
        {
            return;
        }
        self.last_draw = Some(now);
        let done = s.generation + 1;
        let fraction = done as f64 / self.total.max(1) as f64;
        let elapsed = self.started.elapsed().as_secs_f64();
        let eta = if fraction > 0.0 {
            elapsed * (1.0 - fraction) / fraction
        } else {
            0.0
        };
        let filled = (fraction * 30.0) as usize;
        eprint!(
            "\r[{}{}] {done}/{} · PSNR {:.2} dB · ETA {eta:.1} s ",
            "=".repeat(filled),
            " ".repeat(30 - filled),
            self.total,
            s.psnr
        );
    }

    fn finish(&self) {
        if self.enabled && self.last_draw.is_some() {
            eprint!("\r{}\r", " ".repeat(72));
        }
    }
}
