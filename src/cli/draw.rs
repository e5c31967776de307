//! `scribgen draw`: one image to every requested output.

use super::plotter::{PlotterArgs, Plotters, pen_notes};
use super::progress::Progress;
use super::{ScribbleArgs, check_png_size, refuse_input_as_output, side_output_format};
use crate::optimize::Algo;
use crate::output::animation::{self, AnimationFormat};
use crate::output::file::{Format, check_writable, write_set_then};
use crate::output::plot::PlotterFrame;
use crate::{Config, Drawing, Error};
use clap::Args;
use kurbo::{Rect, Size};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The flags of `scribgen draw`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct DrawArgs {
    /// The input image (PNG, JPEG, GIF, TIFF, WebP or BMP); `-` reads it
    /// from stdin.
    pub input: PathBuf,
    /// Output file; the format follows the extension (.svg, .png, .hpgl/.plt,
    /// .gcode/.nc); `-` writes `--format` to stdout. Repeat for several. An
    /// HP-GL file gets FILE.scribgen.json beside it, its layout for eval.
    /// May be left out when --animate writes the one output wanted.
    #[arg(short, long = "output", required_unless_present = "animate")]
    pub outputs: Vec<PathBuf>,
    /// Format of the `-o -` output (stdout): svg, png, hpgl or gcode; files
    /// take the format of their extension [default: svg].
    #[arg(long)]
    pub format: Option<String>,
    /// The drawing settings.
    #[command(flatten)]
    pub scribble: ScribbleArgs,
    /// Backbones of the composite runs, used in turn (e.g. ga,de,pso,hho).
    #[arg(long, value_delimiter = ',')]
    pub algos: Vec<Algo>,
    /// The plotter outputs' profile and paper.
    #[command(flatten)]
    pub plotter: PlotterArgs,
    /// Worker threads (`--threads`).
    #[command(flatten)]
    pub threads: super::ThreadsArgs,
    /// Long side of PNG outputs, previews and animations, pixels.
    #[arg(long, default_value_t = 1024)]
    pub png_size: u32,
    /// Write FILE.preview.png next to each vector output: what was written,
    /// rendered, with the page outline and margins.
    #[arg(long)]
    pub preview: bool,
    /// The drawing process as an animation (.gif, or .apng/.png for lossless APNG).
    #[arg(long)]
    pub animate: Option<PathBuf>,
    /// Frames of the animation.
    #[arg(long, default_value_t = 40)]
    pub frames: usize,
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

/// `-` as a file name: standard input or output.
fn is_stdio(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// What a run will write, checked before any work: the main outputs with
/// their formats, the animation and the previews.
struct Plan<'a> {
    outputs: Vec<(&'a Path, Format)>,
    formats: Vec<Format>,
    animation: Option<(&'a Path, AnimationFormat)>,
    previews: Vec<PathBuf>,
}

/// Draws `args.input` into every output: plan the outputs, load the
/// settings, read the image, draw, render everything, write it as a set,
/// report.
pub fn run(args: &DrawArgs) -> Result<(), Error> {
    let plan = plan_outputs(args)?;
    let plotters = Plotters::from_args(&args.plotter, &plan.formats)?;
    plotters.check_page(args.scribble.page.page)?;
    let mut config = args.scribble.config(plotters.page(), &args.algos)?;
    plotters.check_page_fits(config.page)?;
    plotters.apply(&mut config)?;
    let (image, _memory) = read_input(args, &plan, &config)?;
    plotters.preflight(&config, &image, &plan.formats)?;
    for note in pen_notes(&config, &plotters, &plan.formats) {
        log_line!("scribgen: note: {note}");
    }

    let started = Instant::now();
    let mut bar = Progress::new(
        config
            .at_working_resolution((image.width(), image.height()))?
            .points,
        !args.quiet && std::io::stderr().is_terminal(),
    );
    let mut drawing = crate::draw(&image, &config, &mut |s| bar.update(s))?;
    bar.finish();
    let seconds = started.elapsed().as_secs_f64();
    plotters.check_travel(&drawing.document)?;
    let plot_times = plotters.annotate(&mut drawing.document);

    // Everything is rendered before anything is written: a failure leaves
    // every previous file as it was.
    let files = render_files(args, &plan, &drawing, &config, &plotters)?;
    let set: Vec<(&Path, &[u8])> = files
        .iter()
        .filter(|f| !is_stdio(&f.0))
        .map(|(p, b)| (p.as_path(), b.as_slice()))
        .collect();
    // Standard output is written before the files are renamed into
    // place, so that when it fails (a full pipe, /dev/full) no file is.
    let stdout = files.iter().find(|f| is_stdio(&f.0));
    write_set_then(&set, || match stdout {
        Some((_, bytes)) => super::write_stdout(bytes),
        None => Ok(()),
    })?;
    report(args, &drawing, &config, &files, &plot_times, seconds)
}

/// The outputs of `args` with their formats, every side output's kind
/// checked, and every file the run will write refused if it is the input,
/// names another output or cannot be written.
fn plan_outputs(args: &DrawArgs) -> Result<Plan<'_>, Error> {
    check_png_size(args.png_size)?;
    let stdout_format = args.format.as_deref().unwrap_or("svg");
    if let Some(f) = &args.format
        && !args.outputs.iter().any(|p| is_stdio(p))
    {
        return Err(Error::usage(format!(
            "--format {f} applies only to '-o -' (stdout); a file's format follows its extension: \
             drop --format, or name the file .{f}"
        )));
    }
    let mut outputs = Vec::new();
    for path in &args.outputs {
        let format = if is_stdio(path) {
            Format::from_name(stdout_format).ok_or_else(|| {
                Error::usage(format!(
                    "--format '{stdout_format}': use svg, png, hpgl or gcode"
                ))
            })?
        } else {
            Format::from_path(path)?
        };
        outputs.push((path.as_path(), format));
    }
    if args.outputs.iter().filter(|p| is_stdio(p)).count() > 1 {
        return Err(Error::usage("only one output can be '-' (stdout)"));
    }
    let formats: Vec<Format> = outputs.iter().map(|o| o.1).collect();
    if let Some(p) = &args.target_out {
        side_output_format(p, "--target-out", &["png"])?;
    }
    if let Some(p) = &args.stats {
        side_output_format(p, "--stats", &["json", "csv"])?;
    }
    if let Some(p) = &args.convergence {
        side_output_format(p, "--convergence", &["svg"])?;
    }
    let animation = match &args.animate {
        Some(p) => {
            if !(1..=animation::MAX_FRAMES).contains(&args.frames) {
                return Err(Error::usage(format!(
                    "--frames {} is out of range: use a value from 1 to {}",
                    args.frames,
                    animation::MAX_FRAMES
                )));
            }
            animation::check_size(args.frames, args.png_size)?;
            Some((p.as_path(), AnimationFormat::from_path(p)?))
        }
        None => None,
    };
    let previews: Vec<PathBuf> = if args.preview {
        outputs
            .iter()
            .filter(|o| o.1 != Format::Png && !is_stdio(o.0))
            .map(|o| preview_path(o.0))
            .collect()
    } else {
        Vec::new()
    };
    // Plotter files get their layout record beside them, for `eval`.
    let records: Vec<PathBuf> = outputs
        .iter()
        .filter(|o| o.1.is_plotter() && !is_stdio(o.0))
        .map(|o| crate::output::record::path_for(o.0))
        .collect();
    let side = [
        ("--target-out", &args.target_out),
        ("--stats", &args.stats),
        ("--convergence", &args.convergence),
        ("--animate", &args.animate),
    ];
    let all_outputs: Vec<(&str, &Path)> = args
        .outputs
        .iter()
        .map(|p| ("-o", p.as_path()))
        .chain(
            side.iter()
                .filter_map(|(flag, p)| p.as_deref().map(|p| (*flag, p))),
        )
        .chain(previews.iter().map(|p| ("--preview", p.as_path())))
        .chain(
            records
                .iter()
                .map(|p| ("-o (its layout record)", p.as_path())),
        )
        .filter(|(_, p)| !is_stdio(p))
        .collect();
    super::refuse_same_outputs(&all_outputs)?;
    for &(_, path) in &all_outputs {
        refuse_input_as_output(&args.input, path)?;
        check_writable(path)?;
    }
    Ok(Plan {
        outputs,
        formats,
        animation,
        previews,
    })
}

/// The input image (a file, or stdin up to its limit), decoded only once
/// the whole run's memory is reserved from the process's budget; the
/// reservation is held for as long as the run needs it.
fn read_input(
    args: &DrawArgs,
    plan: &Plan<'_>,
    config: &Config,
) -> Result<(image::DynamicImage, crate::budget::Reservation), Error> {
    let stdin_bytes = if is_stdio(&args.input) {
        Some(crate::limits::read_limited(
            std::io::stdin().lock(),
            crate::limits::MAX_STDIN_BYTES,
            "the image on stdin",
        )?)
    } else {
        None
    };
    let probe = match &stdin_bytes {
        Some(bytes) => crate::read::image::probe_bytes(bytes, "stdin")?,
        None => crate::read::image::probe_file(&args.input)?,
    };
    let mut estimate = crate::budget::image_estimate(&probe, config);
    if let Some(bytes) = &stdin_bytes {
        estimate.add("the image read from stdin", bytes.len() as u64);
    }
    let pngs = plan.formats.iter().filter(|&&f| f == Format::Png).count() + plan.previews.len();
    estimate.add(
        "the PNG outputs and previews (--png-size)",
        crate::budget::pngs_bytes(pngs, args.png_size),
    );
    if plan.animation.is_some() {
        let frame = crate::budget::png_bytes(args.png_size);
        estimate.add(
            "the animation (--frames, --png-size)",
            2 * frame + args.frames as u64 * frame / 8,
        );
    }
    let memory = crate::budget::reserve(
        &estimate,
        &format!("drawing '{}'", args.input.display()),
        false,
    )?;
    Ok((probe.decode()?, memory))
}

/// Every file of the run, in memory: each output (with its preview and
/// layout record), then the side outputs.
fn render_files(
    args: &DrawArgs,
    plan: &Plan<'_>,
    drawing: &Drawing,
    config: &Config,
    plotters: &Plotters,
) -> Result<Vec<(PathBuf, Vec<u8>)>, Error> {
    let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    for &(path, format) in &plan.outputs {
        let bytes = render(&drawing.document, format, args.png_size, plotters)?;
        if args.preview && format != Format::Png && !is_stdio(path) {
            let preview = preview_of(drawing, format, &bytes, plotters, config, args.png_size)?;
            files.push((preview_path(path), preview));
        }
        if format.is_plotter() && !is_stdio(path) {
            files.push((
                crate::output::record::path_for(path),
                plotters
                    .record(&drawing.document, format, &bytes)
                    .into_bytes(),
            ));
        }
        files.push((path.to_path_buf(), bytes));
    }
    if let Some(path) = &args.target_out {
        files.push((
            path.clone(),
            crate::output::png::encode_gray(&drawing.target.to_image())?,
        ));
    }
    let stats = drawing.stats();
    if let Some(path) = &args.stats {
        let csv = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
        let text = if csv {
            crate::output::stats::to_csv(&stats)
        } else {
            crate::output::stats::to_json(&stats)
        };
        files.push((path.clone(), text.into_bytes()));
    }
    if let Some(path) = &args.convergence {
        let name = if config.composite > 1 {
            format!("{} × {}", config.composite, config.algo)
        } else {
            config.algo.to_string()
        };
        let title = format!("{name} on {}", args.input.display());
        files.push((
            path.clone(),
            crate::output::chart::convergence_svg(&title, &[(&name, &stats)]).into_bytes(),
        ));
    }
    if let Some((path, format)) = plan.animation {
        files.push((
            path.to_path_buf(),
            animate(drawing, config, format, args.frames, args.png_size)?,
        ));
    }
    Ok(files)
}

/// The summary: JSON on stdout with `--json`, and the one line on stderr
/// unless `--quiet`.
fn report(
    args: &DrawArgs,
    drawing: &Drawing,
    config: &Config,
    files: &[(PathBuf, Vec<u8>)],
    plot_times: &[(String, f64)],
    seconds: f64,
) -> Result<(), Error> {
    let curves = curve_counts(drawing, config)?;
    if args.json {
        let summary = serde_json::json!({
            "input": args.input.display().to_string(),
            "outputs": args.outputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            "points": drawing.point_count(),
            "evaluations": drawing.evaluations(),
            "seconds": seconds,
            "quality": &drawing.quality,
            "smoothed_quality": &drawing.smoothed_quality,
            "pen_down_mm": drawing.document.pen_down_mm(),
            "pen_up_mm": drawing.document.pen_up_mm(),
            "paths": drawing.document.path_count(),
            "pen_lifts": drawing.document.path_count().saturating_sub(1),
            "plot_time_s": plot_times.first().map(|t| t.1),
            "curves": curves.map(|c| c.0),
            "catmull_rom_curves": curves.map(|c| c.1),
            "config": config.recorded(),
        });
        super::write_stdout(format!("{summary}\n").as_bytes())?;
    }
    if args.quiet {
        return Ok(());
    }
    // The measures of what was written (the fitted curves, if smoothed);
    // --json has the optimiser's polyline's too.
    let q = drawing.written_quality();
    let plot = match plot_times {
        [] => String::new(),
        [(_, t)] => format!(" · plot ≈ {}", minutes(*t)),
        many => format!(
            " · plot ≈ {}",
            many.iter()
                .map(|(name, t)| format!("{} ({name})", minutes(*t)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    // The colours, where there are several (a separation, a composite in
    // colours): as far from the photo's as the eye finds them.
    let colour = match (q.colour, q.paper_colour) {
        (Some(c), Some(paper)) if drawing.document.colour_count() > 1 => {
            format!(" · colour ΔE {c:.1} (blank paper {paper:.1})")
        }
        _ => String::new(),
    };
    let fitted = curves
        .map(|(fit, cr)| {
            format!(
                " · {fit} curves (catmull-rom: {cr}, {:+.0} %)",
                100.0 * (fit as f64 / cr.max(1) as f64 - 1.0)
            )
        })
        .unwrap_or_default();
    log_line!(
        "{} points · tone {:.2} · coverage {:.2} · edge coverage {:.2} · precision {:.2} · knots {:.2} · blots {:.2} · long strokes {:.2} · ink {:.3}{colour} · PSNR {:.2} dB as written · {:.1} m of ink, {} pen lifts, {:.1} m pen up{fitted}{plot} · {:.2} s → {}",
        drawing.point_count(),
        q.tone,
        q.coverage,
        q.edge_coverage,
        q.precision,
        q.knots,
        q.blots,
        q.long_strokes.unwrap_or(0.0),
        q.ink,
        q.psnr,
        drawing.document.pen_down_mm() / 1000.0,
        drawing.document.path_count().saturating_sub(1),
        drawing.document.pen_up_mm() / 1000.0,
        seconds,
        files
            .iter()
            .map(|f| f.0.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

/// The bytes of `doc` in `format`; PNGs `png_size` px on the long side,
/// plotter formats for their plotter in `plotters`.
pub(super) fn render(
    doc: &crate::document::Document,
    format: Format,
    png_size: u32,
    plotters: &Plotters,
) -> Result<Vec<u8>, Error> {
    Ok(match format {
        Format::Svg => crate::output::svg::to_svg(doc).into_bytes(),
        Format::Png => crate::output::png::to_png(doc, png_size)?,
        Format::Hpgl | Format::Gcode => plotters.write(doc, format)?.into_bytes(),
    })
}

/// With `--smooth fit`: the cubic count of the fitted document and of the
/// Catmull-Rom one it was fitted to.
fn curve_counts(drawing: &Drawing, config: &Config) -> Result<Option<(usize, usize)>, Error> {
    if config.smooth != crate::vector::smooth::Smooth::Fit {
        return Ok(None);
    }
    let spline = Config {
        smooth: crate::vector::smooth::Smooth::CatmullRom,
        ..config.clone()
    };
    let specs = crate::run_specs(config, &drawing.layout);
    let reference = crate::scribble::document(
        &drawing.runs,
        &drawing.shading,
        &drawing.layout,
        &spline,
        &specs,
    )?;
    Ok(Some((
        drawing.document.cubic_count(),
        reference.cubic_count(),
    )))
}

fn minutes(seconds: f64) -> String {
    if seconds < 90.0 {
        format!("{seconds:.0} s")
    } else {
        format!("{:.0} min", seconds / 60.0)
    }
}

/// `out.svg` → `out.svg.preview.png`.
fn preview_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_os_string();
    name.push(".preview.png");
    PathBuf::from(name)
}

/// The preview of one written vector file: read back where a reader exists
/// (SVG by usvg, HPGL by the interpreter), else the document it was written
/// from (G-code), with the page outline and the margins or plottable area.
fn preview_of(
    drawing: &Drawing,
    format: Format,
    bytes: &[u8],
    plotters: &Plotters,
    config: &Config,
    size: u32,
) -> Result<Vec<u8>, Error> {
    let doc = &drawing.document;
    let margins = if config.page == Some(crate::layout::PageSize::Image) {
        None
    } else {
        let m = config.margin_mm;
        Some(Rect::new(m, m, doc.width_mm - m, doc.height_mm - m))
    };
    match format {
        Format::Svg => {
            let text = std::str::from_utf8(bytes).expect("the SVG writer writes UTF-8");
            let mut written = crate::read::svg::document(text)?;
            written.metadata.clear();
            crate::output::preview::preview_png(&written, margins, size)
        }
        Format::Hpgl => {
            let (profile, paper) = plotters.of_format(format);
            let text = std::str::from_utf8(bytes).expect("the HPGL writer writes ASCII");
            let plot = crate::read::hpgl::read_hpgl(text)?;
            let frame = PlotterFrame::new(profile, paper, Size::new(doc.width_mm, doc.height_mm));
            let width = doc.layers.first().map_or(0.3, |l| l.pen.width_mm);
            let mut written = crate::read::hpgl::to_document(&plot.strokes, &frame, width);
            // HPGL has pen numbers, not colours: show each in its pen's.
            for layer in &mut written.layers {
                if let Some(pen) = doc.layers.iter().map(|l| &l.pen).find(|pen| {
                    crate::output::plot::pen_slot(pen.number, profile) == layer.pen.number
                }) {
                    layer.pen.color = pen.color.clone();
                    layer.pen.width_mm = pen.width_mm;
                }
            }
            crate::output::preview::preview_png(
                &written,
                Some(plotters.plottable_mm(doc, format)),
                size,
            )
        }
        Format::Gcode => {
            let area = plotters.plottable_mm(doc, format);
            crate::output::preview::preview_png(doc, Some(area), size)
        }
        Format::Png => {
            let area = plotters.first_plottable_mm(doc).or(margins);
            crate::output::preview::preview_png(doc, area, size)
        }
    }
}

/// Frames of the drawing growing, the last one the final drawing.
fn animate(
    drawing: &Drawing,
    config: &Config,
    format: AnimationFormat,
    frames: usize,
    size: u32,
) -> Result<Vec<u8>, Error> {
    let specs = crate::run_specs(config, &drawing.layout);
    let total = drawing.point_count();
    let generations = animation::frame_generations(total, frames);
    // One frame at a time: rendered, encoded, dropped.
    animation::encode_streaming(generations.len(), format, 80, &mut |i| {
        let doc = crate::scribble::document_at(
            &drawing.runs,
            &drawing.shading,
            generations[i],
            &drawing.layout,
            config,
            &specs,
        )?;
        crate::output::png::render_rgba(&doc, size)
    })
}
