//! `scribgen eval`: a written file measured against its input's target.

use super::scribble_args::{PageArgs, Pens, RasterArgs};
use crate::Error;
use crate::document::PenSpec;
use crate::evaluate::metrics::frame_scale;
use crate::evaluate::{Evaluation, Placement};
use crate::layout::PageSize;
use crate::output::record::{self, Record, SlotPen};
use crate::profile::{Language, Paper, PlotterChoice, Profile};
use crate::target::{Target, TargetParams};
use clap::Args;
use kurbo::{Affine, Size};
use std::path::PathBuf;

/// The flags of `scribgen eval`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct EvalArgs {
    /// The drawing: .svg (rendered by resvg), .hpgl/.plt (the HPGL
    /// interpreter), .gcode/.nc (the G-code interpreter) or .png.
    pub file: PathBuf,
    /// The input image the drawing was made from.
    #[arg(long)]
    pub target: PathBuf,
    /// The raster the drawing was made on.
    #[command(flatten)]
    pub raster: RasterArgs,
    /// The page the drawing was laid out on (for HP-GL without its record,
    /// PNG and foreign SVG).
    #[command(flatten)]
    pub page: PageArgs,
    /// The plotter profile given to draw [default for a plotter file
    /// without its record: hp7475a for HP-GL, grbl-pen for G-code].
    #[arg(long)]
    pub profile: Option<String>,
    /// The paper given to draw [default: the profile's first].
    #[arg(long)]
    pub paper: Option<String>,
    /// The pens given to draw, colour:width_mm in turn (HP-GL has pen
    /// numbers, not widths) [default: the record's, else the default pen's].
    #[arg(long)]
    pub pens: Option<Pens>,
    /// Print one JSON object on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

impl EvalArgs {
    /// The layout flags typed, by name.
    fn layout_flags(&self) -> Vec<&'static str> {
        let plotter = [
            ("--profile", self.profile.is_some()),
            ("--paper", self.paper.is_some()),
        ]
        .into_iter()
        .filter_map(|(flag, given)| given.then_some(flag));
        self.raster
            .given()
            .chain(self.page.given())
            .chain(plotter)
            .collect()
    }

    fn target_params(&self) -> TargetParams {
        let mut params = TargetParams::default();
        self.raster.apply(&mut params);
        params
    }
}

pub fn run(args: &EvalArgs) -> Result<(), Error> {
    let fallback = args.target_params();
    // Typed flags win over a file's recorded settings.
    let explicit = crate::evaluate::Explicit {
        resolution: args.raster.resolution.is_some(),
        sigma: args.raster.sigma.is_some(),
    };
    crate::Config {
        target: fallback.clone(),
        ..crate::Config::contour()
    }
    .validate()?;
    let pens = args.pens.as_ref().map(|pens| pens.0.clone());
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
    let probe = crate::read::image::probe_file(&args.target)?;
    // An SVG's own target settings (checked, flags winning) decide the
    // working raster, so they are read first.
    let text = match kind.as_deref() {
        Some("svg" | "hpgl" | "plt" | "gcode" | "nc") => Some(read_text()?),
        _ => None,
    };
    let params = match (&text, kind.as_deref()) {
        (Some(text), Some("svg")) => {
            crate::evaluate::target_params_from_svg_under(text, &fallback, explicit)?
        }
        // An HP-GL file's layout record names the raster its target is
        // made on: the memory is reserved for that one, not the flags'.
        (Some(_), Some("hpgl" | "plt" | "gcode" | "nc")) => match read_record(args)? {
            Some(record) => record.target,
            None => fallback.clone(),
        },
        _ => fallback.clone(),
    };
    let drawing_probe = match kind.as_deref() {
        Some("png") => Some(crate::read::image::probe_file(&args.file)?),
        _ => None,
    };
    let _memory = reserve_memory(args, &probe, &params, drawing_probe.as_ref())?;
    let image = probe.decode()?;
    let mut plot_time = None;
    let evaluation = match kind.as_deref() {
        Some("svg") => {
            let text = text.as_deref().expect("read above");
            let target = Target::from_image(&image, &params);
            let plotter = plotter_of(args, None)?;
            let placement = match (args.page.page.is_some() || args.paper.is_some(), &plotter) {
                (false, None) => None,
                _ => Some(placement(args, &target, &image, plotter.as_ref())?),
            };
            if let Some((profile, _, _)) = &plotter {
                let doc = crate::read::svg::document(text)?;
                plot_time = Some(crate::profile::plot_time_s(&doc, profile));
            }
            // A record of another working raster (another photo) is placed
            // by a typed --page only, the way its refusal names to force
            // it: a profile given for the plot time is no such request.
            let other_raster = crate::read::svg::metadata(text)?
                .as_ref()
                .and_then(|m| crate::read::svg::frame_from_metadata(m).ok())
                .is_some_and(|(_, size)| size != (target.width() as u32, target.height() as u32));
            let placement = placement.filter(|_| !other_raster || args.page.page.is_some());
            crate::evaluate::evaluate_svg(text, &target, placement)?
        }
        Some(kind @ ("hpgl" | "plt" | "gcode" | "nc")) => {
            let text = text.as_deref().expect("read above");
            let language = match kind {
                "gcode" | "nc" => Language::Gcode,
                _ => Language::Hpgl,
            };
            let (evaluation, t) = evaluate_plot(args, text, language, &image, pens.as_deref())?;
            plot_time = Some(t);
            evaluation
        }
        Some("png") => {
            let drawing = drawing_probe.expect("probed above").decode()?;
            let target = Target::from_image(&image, &fallback);
            let plotter = plotter_of(args, None)?;
            let place = placement(args, &target, &image, plotter.as_ref())?;
            let target =
                Target::from_image(&image, &with_pen_peak(&fallback, &place, pens.as_deref()));
            let pen_px = first_pen_mm(pens.as_deref()) / frame_scale(place.frame);
            crate::evaluate::evaluate_png(&drawing, &target, place, Some(pen_px))?
        }
        _ => {
            return Err(Error::usage(format!(
                "cannot evaluate '{}': use a .svg, .hpgl/.plt, .gcode/.nc or .png file",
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

/// Reserves the whole evaluation's memory from the process's budget, before
/// anything is decoded: the target image and its working raster, the
/// rendering back onto it, and a PNG drawing.
fn reserve_memory(
    args: &EvalArgs,
    probe: &crate::read::image::Probe,
    params: &TargetParams,
    drawing: Option<&crate::read::image::Probe>,
) -> Result<crate::budget::Reservation, Error> {
    let mut estimate = crate::budget::image_estimate(
        probe,
        &crate::Config {
            target: params.clone(),
            ..crate::Config::contour()
        },
    );
    let (w, h) = probe.dimensions();
    estimate.add(
        "rendering the drawing onto the working raster",
        crate::budget::working_px(w, h, params.resolution) * crate::budget::BYTES_PER_RENDERED_PX,
    );
    if let Some(p) = drawing {
        let (dw, dh) = p.dimensions();
        estimate.add(
            "the PNG drawing, decoded and in gray",
            p.decoded_bytes() + 4 * u64::from(dw) * u64::from(dh),
        );
    }
    crate::budget::reserve(
        &estimate,
        &format!("evaluating '{}'", args.file.display()),
        false,
    )
}

/// The plotter of the flags (`default` when no `--profile` is typed), with
/// the choice that names it.
fn plotter_of(
    args: &EvalArgs,
    default: Option<&str>,
) -> Result<Option<(Profile, Paper, PlotterChoice)>, Error> {
    let Some(name) = args.profile.as_deref().or(default) else {
        // Without a plotter, --paper names the page, as for draw.
        return Ok(None);
    };
    let profile = Profile::load(name)?;
    let paper = match &args.paper {
        Some(p) => profile.paper(p)?.clone(),
        None => profile.papers[0].clone(),
    };
    let choice = PlotterChoice {
        profile: name.to_string(),
        paper: paper.name.clone(),
    };
    Ok(Some((profile, paper, choice)))
}

/// Where a plotter file sits on its image and what drew it.
struct PlotLayout {
    profile: Profile,
    paper: Paper,
    target: Target,
    place: Placement,
    /// The recorded pens by slot (none without a record).
    slot_pens: Vec<SlotPen>,
}

/// The layout record draw wrote beside the HP-GL file, if there is one.
fn read_record(args: &EvalArgs) -> Result<Option<Record>, Error> {
    let path = record::path_for(&args.file);
    if std::fs::symlink_metadata(&path).is_err_and(|e| e.kind() == std::io::ErrorKind::NotFound) {
        return Ok(None);
    }
    let shown = path.display().to_string();
    let json = crate::limits::read_text(
        &path,
        crate::limits::MAX_CONFIG_BYTES,
        &format!("'{shown}'"),
    )?;
    Ok(Some(record::parse(&json, &shown)?))
}

/// The layout of a plotter file: by its record (typed layout flags must
/// agree with it), else by the layout flags, which must then be given.
fn plot_layout(
    args: &EvalArgs,
    text: &str,
    language: Language,
    image: &image::DynamicImage,
    pens: Option<&[PenSpec]>,
) -> Result<PlotLayout, Error> {
    let record_path = record::path_for(&args.file);
    let flags = args.layout_flags();
    let Some(r) = read_record(args)? else {
        if flags.is_empty() {
            return Err(Error::usage(format!(
                "cannot place '{}' on the image: it has no layout record ('{}', which draw writes beside it); \
                 give the --profile, --paper, --page, --orientation, --margin and --resolution used to draw it",
                args.file.display(),
                record_path.display()
            )));
        }
        let default = match language {
            Language::Gcode => "grbl-pen",
            _ => "hp7475a",
        };
        let (profile, paper, choice) = plotter_of(args, Some(default))?.expect("a default profile");
        let params = args.target_params();
        let place = placement(
            args,
            &Target::from_image(image, &params),
            image,
            Some(&(profile.clone(), paper.clone(), choice)),
        )?;
        let params = with_pen_peak(&params, &place, pens);
        return Ok(PlotLayout {
            profile,
            paper,
            target: Target::from_image(image, &params),
            place,
            slot_pens: Vec::new(),
        });
    };
    r.check_belongs_to(
        text.as_bytes(),
        &args.file.display().to_string(),
        &record_path.display().to_string(),
    )?;
    let (profile, paper) = recorded_plotter(args, &r)?;
    let target = Target::from_image(image, &r.target);
    if (target.width() as u32, target.height() as u32) != r.working_size {
        return Err(Error::usage(format!(
            "'{}' was drawn from an image of another size or aspect than '{}': give the input it was drawn from",
            args.file.display(),
            args.target.display()
        )));
    }
    let place = Placement {
        frame: r.frame,
        page_mm: r.page_mm,
    };
    if !flags.is_empty() {
        agree_with_record(args, &r, &profile, &target, image, &place, &flags)?;
    }
    Ok(PlotLayout {
        profile,
        paper,
        target,
        place,
        slot_pens: r.pens.clone(),
    })
}

/// A plotter file (HP-GL or G-code, as `language` says) placed by
/// [`plot_layout`], drawn with its pens' widths: its evaluation and plot
/// time.
fn evaluate_plot(
    args: &EvalArgs,
    text: &str,
    language: Language,
    image: &image::DynamicImage,
    pens: Option<&[PenSpec]>,
) -> Result<(Evaluation, f64), Error> {
    let PlotLayout {
        profile,
        paper,
        target,
        place,
        slot_pens,
    } = plot_layout(args, text, language, image, pens)?;
    let plot = match (language, &profile.gcode) {
        (Language::Gcode, Some(gcode)) => crate::read::gcode::read_gcode(text, gcode)?,
        (Language::Gcode, None) => {
            return Err(Error::usage(format!(
                "plotter profile '{}' does not speak G-code: give the G-code profile the file was drawn for as --profile",
                profile.name
            )));
        }
        _ => crate::read::hpgl::read_hpgl(text)?,
    };
    let frame = crate::output::plot::PlotterFrame::new(
        &profile,
        &paper,
        Size::new(place.page_mm.0, place.page_mm.1),
    );
    let mut doc = crate::read::hpgl::to_document(&plot.strokes, &frame, 0.0);
    // HP-GL carries pen numbers, not widths or colours: the --pens in turn,
    // else the record's pen of each slot, else the default pen in the
    // slot's default colour (each slot is a pen of its own).
    for layer in &mut doc.layers {
        let slot = layer.pen.number;
        let recorded = slot_pens.iter().find(|p| p.slot == slot);
        (layer.pen.width_mm, layer.pen.color) = match (pens, recorded) {
            (Some(pens), _) if !pens.is_empty() => {
                let pen = &pens[(slot as usize - 1) % pens.len()];
                (pen.width_mm, pen.color.clone())
            }
            (_, Some(pen)) => (pen.width_mm, pen.color.clone()),
            _ => (
                crate::Config::contour().pen_width_mm,
                crate::document::DEFAULT_COLORS
                    [(slot as usize - 1) % crate::document::DEFAULT_COLORS.len()]
                .into(),
            ),
        };
    }
    doc.width_mm = place.page_mm.0;
    doc.height_mm = place.page_mm.1;
    let svg = crate::output::svg::to_svg(&doc);
    let darkness = crate::evaluate::raster::svg_darkness(
        &svg,
        target.width() as u32,
        target.height() as u32,
        place.frame,
    )?;
    let plot_time = crate::profile::plot_time_s(&doc, &profile);
    let quality = crate::evaluate::document_quality(
        &crate::evaluate::metrics::Judge::new(&target),
        &darkness,
        &doc,
        place.frame,
        crate::evaluate::rendered,
    )?;
    Ok((crate::evaluate::with_document(quality, &doc), plot_time))
}

/// The width of the first of `pens`, else of the default pen, mm.
fn first_pen_mm(pens: Option<&[PenSpec]>) -> f64 {
    pens.and_then(|p| p.first())
        .map_or(crate::Config::contour().pen_width_mm, |p| p.width_mm)
}

/// `params` with the demand's peak draw would have set for the first of
/// `pens` (else the default pen) on `place`: what one pass of it lays, in
/// working pixels (MSE and PSNR compare with that demand).
fn with_pen_peak(
    params: &TargetParams,
    place: &Placement,
    pens: Option<&[PenSpec]>,
) -> TargetParams {
    let pen_mm = first_pen_mm(pens);
    let mm_per_px = frame_scale(place.frame);
    TargetParams {
        peak: params.peak.or(Some((pen_mm / mm_per_px).min(1.0))),
        ..params.clone()
    }
}

/// The plotter a record names. The record is untrusted input beside the
/// file, so eval never opens a path it names (it could name any file, a
/// FIFO, a secret): a built-in profile by name, else the profile file the
/// user typed as `--profile`.
fn recorded_plotter(args: &EvalArgs, record: &Record) -> Result<(Profile, Paper), Error> {
    let profile = match (Profile::builtin(&record.profile), &args.profile) {
        (Ok(builtin), _) => builtin,
        (Err(_), Some(typed)) => Profile::load(typed)?,
        (Err(_), None) => {
            return Err(Error::usage(format!(
                "the layout record of '{}' names the profile file '{}', not a built-in profile: eval opens no file a record names; give that profile as --profile FILE.toml",
                args.file.display(),
                crate::limits::quoted(&record.profile)
            )));
        }
    };
    let paper = profile.paper(&record.paper)?.clone();
    Ok((profile, paper))
}

/// Layout flags typed beside a record must say what the record says, so
/// none is silently overruled.
fn agree_with_record(
    args: &EvalArgs,
    record: &Record,
    recorded_profile: &Profile,
    target: &Target,
    image: &image::DynamicImage,
    recorded: &Placement,
    flags: &[&str],
) -> Result<(), Error> {
    let same_target = args.raster.resolution.unwrap_or(record.resolution) == record.resolution
        && args.raster.sigma.unwrap_or(record.sigma) == record.sigma;
    let (name, profile) = match &args.profile {
        Some(typed) => (typed.clone(), Profile::load(typed)?),
        None => (recorded_profile.name.clone(), recorded_profile.clone()),
    };
    let paper = profile
        .paper(args.paper.as_deref().unwrap_or(&record.paper))?
        .clone();
    let same_plotter = profile.name == recorded_profile.name
        && profile
            .paper(&record.paper)
            .is_ok_and(|p| p.name == paper.name);
    let choice = PlotterChoice {
        profile: name,
        paper: paper.name.clone(),
    };
    let plotter = Some((profile, paper, choice));
    let agrees = same_target
        && same_plotter
        && placement(args, target, image, plotter.as_ref()).is_ok_and(|p| {
            same_or_shrunk(p.frame, recorded.frame)
                && (p.page_mm.0 - recorded.page_mm.0).abs() < 1e-9
                && (p.page_mm.1 - recorded.page_mm.1).abs() < 1e-9
        });
    if agrees {
        Ok(())
    } else {
        Err(Error::usage(format!(
            "{} disagree{} with the layout recorded in '{}' (profile {} paper {}, resolution {}): drop {}",
            flags.join(", "),
            if flags.len() == 1 { "s" } else { "" },
            record::path_for(&args.file).display(),
            record.profile,
            record.paper,
            record.resolution,
            if flags.len() == 1 { "it" } else { "them" },
        )))
    }
}

/// Whether `recorded` is the frame the flags give, or it shrunk uniformly
/// by at most 2 % (draw shrinks a smoothed drawing whose curves bulge past
/// the room about the room's centre: `Layout::shrunk_to_hold`). The page,
/// the profile and the paper are compared apart.
fn same_or_shrunk(flags: Affine, recorded: Affine) -> bool {
    let ([a, b, c, d, e, f], [ra, rb, rc, rd, re, rf]) = (flags.as_coeffs(), recorded.as_coeffs());
    let same = |x: f64, y: f64| (x - y).abs() < 1e-9;
    if same(a, ra) && same(d, rd) {
        return same(e, re) && same(f, rf) && same(b, rb) && same(c, rc);
    }
    let shrink = ra / a;
    (0.98..1.0).contains(&shrink) && same(rd / d, shrink) && same(b, rb) && same(c, rc)
}

/// Where the page of a file without a record sits on the target: the
/// layout flags as given to `draw`, inside the plotter's plottable area
/// when there is one, as draw lays it out.
fn placement(
    args: &EvalArgs,
    target: &Target,
    image: &image::DynamicImage,
    plotter: Option<&(Profile, Paper, PlotterChoice)>,
) -> Result<Placement, Error> {
    let paper_page = match plotter {
        Some((_, p, _)) => Some(PageSize::Custom {
            width_mm: p.size_mm[0],
            height_mm: p.size_mm[1],
        }),
        None => args.paper.as_deref().map(str::parse).transpose()?,
    };
    if let (None, Some(paper), Some(page)) = (plotter, &args.paper, &args.page.page) {
        return Err(Error::usage(format!(
            "--paper {paper} and --page {page} both name the page: give one"
        )));
    }
    let mut config = crate::Config {
        plotters: plotter.map(|(_, _, c)| c.clone()).into_iter().collect(),
        ..crate::Config::contour()
    };
    args.page.apply(&mut config, paper_page);
    let layout = config.layout(
        (target.width() as u32, target.height() as u32),
        (image.width(), image.height()),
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
    row("tone", format!("{:.3}", q.tone));
    row("coverage", format!("{:.3}", q.coverage));
    row("edge coverage", format!("{:.3}", q.edge_coverage));
    row("precision", format!("{:.3}", q.precision));
    row("knots", format!("{:.3}", q.knots));
    row("blots", format!("{:.3}", q.blots));
    if let Some(long) = q.long_strokes {
        row("long strokes", format!("{long:.3}"));
    }
    row("ink (mean darkness)", format!("{:.4}", q.ink));
    row("MSE", format!("{:.6}", q.mse));
    row("PSNR", format!("{:.2} dB", q.psnr));
    row("SSIM", format!("{:.4}", q.ssim));
    for (r, s) in [(1, &q.edge_r1), (2, &q.edge_r2)] {
        row(
            &format!("edge P / R / F1 (r={r})"),
            format!("{:.3} / {:.3} / {:.3}", s.precision, s.recall, s.f1),
        );
    }
    if let (Some(down), Some(up), Some(paths)) = (e.pen_down_mm, e.pen_up_mm, e.paths) {
        row("pen down / up", format!("{down:.1} mm / {up:.1} mm"));
        row("paths", paths.to_string());
    }
    if let Some(t) = plot_time {
        row("plot time (estimate)", format!("{t:.0} s"));
    }
    out
}
