//! `scribgen eval`: a written file measured against its input's target.

use crate::Error;
use crate::eval::{Evaluation, Placement};
use crate::target::{Target, TargetParams};
use clap::Args;
use kurbo::Size;
use std::path::PathBuf;

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct EvalArgs {
    /// The drawing: .svg (rendered by resvg), .hpgl/.plt (the HPGL
    /// interpreter) or .png.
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
    /// The page given to draw (for HPGL, PNG and foreign SVG; default: the
    /// plotter paper's size with --profile, else image).
    #[arg(long)]
    pub page: Option<String>,
    /// The orientation given to draw.
    #[arg(long, default_value = "auto")]
    pub orientation: String,
    /// The margin given to draw, mm.
    #[arg(long, default_value_t = crate::layout::DEFAULT_MARGIN_MM)]
    pub margin: f64,
    /// The plotter profile given to draw (HPGL: default hp7475a).
    #[arg(long)]
    pub profile: Option<String>,
    /// The paper given to draw.
    #[arg(long)]
    pub paper: Option<String>,
    /// Print one JSON object on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `matches` (when given) tells which flags were typed: those win over an
/// SVG's metadata.
pub fn run(args: &EvalArgs, matches: Option<&clap::ArgMatches>) -> Result<(), Error> {
    let given = |id: &str| {
        matches.is_some_and(|m| m.value_source(id) == Some(clap::parser::ValueSource::CommandLine))
    };
    let explicit = crate::eval::Explicit {
        resolution: given("resolution"),
        sigma: given("sigma"),
    };
    let fallback = TargetParams {
        resolution: args.resolution,
        sigma: args.sigma,
        ..Default::default()
    };
    crate::Config {
        target: fallback.clone(),
        ..Default::default()
    }
    .validate()?;
    let kind = args
        .file
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let read_text = || {
        crate::limits::read_text(
            &args.file,
            crate::limits::MAX_EVAL_BYTES,
            &format!("'{}'", args.file.display()),
        )
    };
    // The memory of the whole evaluation is reserved before decoding: the
    // target image and its working raster, the rendering back onto it, and
    // a PNG drawing.
    let probe = crate::input::probe_file(&args.target)?;
    // An SVG's own target settings (checked, flags winning) decide the
    // working raster, so they are read first.
    let text = match kind.as_deref() {
        Some("svg" | "hpgl" | "plt") => Some(read_text()?),
        _ => None,
    };
    let params = match (&text, kind.as_deref()) {
        (Some(text), Some("svg")) => {
            crate::eval::target_params_from_svg_under(text, &fallback, explicit)?
        }
        _ => fallback.clone(),
    };
    let mut estimate = crate::budget::image_estimate(
        &probe,
        &crate::Config {
            target: params.clone(),
            ..Default::default()
        },
    );
    let (w, h) = probe.dimensions();
    estimate.add(
        "rendering the drawing onto the working raster",
        crate::budget::working_px(w, h, params.resolution) * crate::budget::BYTES_PER_RENDERED_PX,
    );
    let drawing_probe = match kind.as_deref() {
        Some("png") => Some(crate::input::probe_file(&args.file)?),
        _ => None,
    };
    if let Some(p) = &drawing_probe {
        let (dw, dh) = p.dimensions();
        estimate.add(
            "the PNG drawing, decoded and in gray",
            p.decoded_bytes() + 4 * u64::from(dw) * u64::from(dh),
        );
    }
    let _memory = crate::budget::reserve(
        &estimate,
        &format!("evaluating '{}'", args.file.display()),
        false,
    )?;
    let image = probe.decode()?;
    // With a plotter profile, draw's page defaults to the paper's size.
    let profile = match (&args.profile, kind.as_deref()) {
        (Some(name), _) => Some(super::profiles::load_profile(name)?),
        (None, Some("hpgl" | "plt")) => Some(super::profiles::load_profile("hp7475a")?),
        _ => None,
    };
    let paper = match &profile {
        Some(p) => Some(match &args.paper {
            Some(name) => p.paper(name)?.clone(),
            None => p.papers[0].clone(),
        }),
        None => None,
    };
    let paper_page = paper
        .as_ref()
        .map(|p| format!("{}x{}mm", p.size_mm[0], p.size_mm[1]));
    let mut plot_time = None;
    let evaluation = match kind.as_deref() {
        Some("svg") => {
            let text = read_text()?;
            let params = crate::eval::target_params_from_svg_under(&text, &fallback, explicit)?;
            let target = Target::from_image(&image, &params);
            let placement = match (&args.page, &paper_page) {
                (None, None) => None,
                _ => Some(placement(args, &target, paper_page.clone())?),
            };
            if let Some(p) = &profile {
                let doc = crate::svg_reader::document(&text)?;
                plot_time = Some(crate::profile::plot_time_s(&doc, p));
            }
            crate::eval::evaluate_svg(&text, &target, placement)?
        }
        Some("hpgl" | "plt") => {
            let text = text.expect("read above");
            let profile = profile.expect("HPGL always has a profile");
            let paper = paper.expect("a profile always has a paper");
            let target = Target::from_image(&image, &fallback);
            let place = placement(args, &target, paper_page.clone())?;
            let plot = crate::hpgl_reader::read_hpgl(&text)?;
            let frame = crate::output::plot::PlotterFrame::new(
                &profile,
                &paper,
                Size::new(place.page_mm.0, place.page_mm.1),
            );
            let mut doc = crate::hpgl_reader::to_document(&plot.strokes, &frame, 0.0);
            // HPGL carries no pen widths: the pen width is the one the
            // drawing's layout implies for the default pen.
            let width_mm = crate::Config::default().pen_width_px * place.frame.as_coeffs()[0];
            for layer in &mut doc.layers {
                layer.pen.width_mm = width_mm;
            }
            doc.width_mm = place.page_mm.0;
            doc.height_mm = place.page_mm.1;
            let svg = crate::output::svg::to_svg(&doc);
            let darkness = crate::raster::svg_darkness(
                &svg,
                target.width() as u32,
                target.height() as u32,
                place.frame,
            )?;
            plot_time = Some(crate::profile::plot_time_s(&doc, &profile));
            crate::eval::with_document(crate::metrics::quality(&target, &darkness), &doc)
        }
        Some("png") => {
            let drawing = drawing_probe.expect("probed above").decode()?;
            let target = Target::from_image(&image, &fallback);
            let place = placement(args, &target, paper_page.clone())?;
            crate::eval::evaluate_png(&drawing, &target, place)?
        }
        _ => {
            return Err(Error::usage(format!(
                "cannot evaluate '{}': use a .svg, .hpgl/.plt or .png file",
                args.file.display()
            )));
        }
    };
    if args.json {
        let mut value = serde_json::to_value(&evaluation).expect("evaluation serialises");
        value["plot_time_s"] = serde_json::json!(plot_time);
        super::write_stdout(format!("{value}\n").as_bytes())
    } else {
        super::write_stdout(table(&evaluation, plot_time).as_bytes())
    }
}

/// Where the page of a file without metadata sits on the target: the layout
/// flags as given to `draw`.
fn placement(
    args: &EvalArgs,
    target: &Target,
    paper_page: Option<String>,
) -> Result<Placement, Error> {
    let page = args
        .page
        .clone()
        .or(paper_page)
        .unwrap_or_else(|| "image".into());
    let layout = crate::layout::Layout::fit(
        target.width() as u32,
        target.height() as u32,
        page.parse()?,
        args.orientation.parse()?,
        args.margin,
    )?;
    Ok(Placement {
        frame: layout.frame(),
        page_mm: (layout.width_mm(), layout.height_mm()),
    })
}

fn table(e: &Evaluation, plot_time: Option<f64>) -> String {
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
    if let Some(t) = plot_time {
        row("plot time (estimate)", format!("{t:.0} s"));
    }
    out
}
