//! The plotters a run writes for, shared by `draw` and `batch`: one per
//! plotter language asked for (HP-GL, G-code), each with its profile and
//! paper. `--profile` applies to the outputs that speak its language; the
//! others take their language's default profile. An SVG profile (AxiDraw,
//! NextDraw) applies to the SVG, which its own software plots. The drawing
//! is laid out inside every chosen paper's plottable area (see
//! [`crate::layout::Layout::fit_within`]).

use crate::layout::PageSize;
use crate::output::file::Format;
use crate::output::plot::{PlotOptions, PlotterFrame, pen_slot};
use crate::profile::{Language, Paper, PlotterChoice, Profile};
use crate::{Config, Error};
use clap::Args;
use kurbo::{Rect, Size};

/// The flags of plotter outputs, shared by `draw` and `batch`.
#[derive(Args, Debug)]
pub struct PlotterArgs {
    /// Plotter profile: a built-in name (see `scribgen profiles`) or a TOML
    /// file. It applies to the outputs in its language; the others take
    /// their default [default: hp7475a for .hpgl, grbl-pen for .gcode]. An
    /// SVG plotter's (axidraw-v3, nextdraw-8511, …) applies to the .svg.
    #[arg(long)]
    pub profile: Option<String>,
    /// Paper of the plotter profile [default: the profile's first]. Without
    /// a profile or plotter output, it names the page (a4, letter, …).
    #[arg(long)]
    pub paper: Option<String>,
    /// Scale the drawing into the plottable area if it does not fit
    /// (otherwise a drawing that leaves it is refused, never clipped).
    #[arg(long)]
    pub fit_plottable: bool,
    /// HPGL with relative coordinates (shorter files for small buffers).
    #[arg(long)]
    pub hpgl_relative: bool,
    /// Curve flattening tolerance for plotter outputs, mm.
    #[arg(long, default_value_t = 0.1)]
    pub flatten: f64,
}

/// The default profile of each plotter language. An SVG is plotted for a
/// plotter only when its profile is asked for, so SVG has none.
pub fn default_profile(language: Language) -> Option<&'static str> {
    match language {
        Language::Hpgl => Some("hp7475a"),
        Language::Gcode => Some("grbl-pen"),
        Language::Svg => None,
    }
}

/// The language of a plotter format.
fn language_of(format: Format) -> Option<Language> {
    match format {
        Format::Hpgl => Some(Language::Hpgl),
        Format::Gcode => Some(Language::Gcode),
        Format::Svg | Format::Png => None,
    }
}

/// How a language is named to people.
pub fn language_name(language: Language) -> &'static str {
    match language {
        Language::Hpgl => "HP-GL",
        Language::Gcode => "G-code",
        Language::Svg => "SVG",
    }
}

/// The file extension of a language's output.
fn extension(language: Language) -> &'static str {
    match language {
        Language::Hpgl => "hpgl",
        Language::Gcode => "gcode",
        Language::Svg => "svg",
    }
}

/// The plotter languages of the outputs, in the order asked for; a
/// `given` profile with no output of its language adds its own (an SVG to
/// plot later) if there is no plotter output, else is refused. An SVG
/// profile's language is the SVG output's, and comes first: the SVG's
/// page is its paper.
fn languages(formats: &[Format], given: Option<&Profile>) -> Result<Vec<Language>, Error> {
    let mut languages: Vec<Language> = Vec::new();
    for language in formats.iter().filter_map(|&f| language_of(f)) {
        if !languages.contains(&language) {
            languages.push(language);
        }
    }
    if let Some(profile) = given {
        let svg_output = profile.language == Language::Svg && formats.contains(&Format::Svg);
        if svg_output {
            // The SVG is this plotter's file: its paper is the SVG's page,
            // so it comes first whatever else is written.
            languages.insert(0, Language::Svg);
        } else if languages.is_empty() {
            // No plotter output: the profile still lays the drawing out
            // (an SVG to plot later) and estimates the time.
            languages.push(profile.language);
        } else if !languages.contains(&profile.language) {
            let wanted = languages[0];
            let instead = default_profile(wanted)
                .map(|name| format!(" (such as {name})"))
                .unwrap_or_default();
            return Err(Error::usage(format!(
                "plotter profile '{}' speaks {}, but no output in {} is asked for: \
                 write a .{} file too, or choose a profile in {}{instead}",
                profile.name,
                language_name(profile.language),
                language_name(profile.language),
                extension(profile.language),
                language_name(wanted),
            )));
        }
    }
    Ok(languages)
}

/// `--paper` naming the page, when there is no plotter.
fn paper_page(args: &PlotterArgs) -> Result<Option<PageSize>, Error> {
    Ok(match &args.paper {
        Some(name) => {
            let page = name.parse::<PageSize>().map_err(|_| {
                    Error::usage(format!(
                        "--paper '{name}': without a plotter profile or output, --paper names the page: \
                         use a4, a3, a5, letter, tabloid or WxHmm, or give --profile"
                    ))
                })?;
            Some(page)
        }
        None => None,
    })
}

/// One plotter per language: the `given` profile for its own, each
/// language's default for the others, with the paper `--paper` names
/// where it applies.
fn plotters_of(
    args: &PlotterArgs,
    languages: &[Language],
    given: Option<&Profile>,
) -> Result<Vec<Plotter>, Error> {
    let mut list: Vec<(Profile, Option<String>, bool)> = Vec::new();
    for &language in languages {
        match given {
            Some(p) if p.language == language => {
                list.push((p.clone(), args.profile.clone(), true));
            }
            _ => {
                let name = default_profile(language).expect("only a given profile speaks SVG");
                list.push((Profile::builtin(name)?, None, args.profile.is_none()));
            }
        }
    }
    // `--paper` belongs to the `--profile`; without one, to every default
    // profile that has such a paper, and at least one must.
    if let Some(name) = &args.paper
        && !list
            .iter()
            .any(|(p, _, applies)| *applies && p.paper(name).is_ok())
    {
        let (first, _, _) = list
            .iter()
            .find(|l| l.2)
            .expect("--paper applies somewhere");
        first.paper(name)?;
    }
    list.into_iter()
        .map(|(profile, typed, applies)| {
            let paper = match &args.paper {
                Some(name) if applies && profile.paper(name).is_ok() => {
                    profile.paper(name)?.clone()
                }
                _ => profile.papers.first().cloned().ok_or_else(|| {
                    Error::usage(format!("plotter profile '{}' has no papers", profile.name))
                })?,
            };
            let choice = PlotterChoice {
                profile: typed.unwrap_or_else(|| profile.name.clone()),
                paper: paper.name.clone(),
            };
            Ok(Plotter {
                profile,
                paper,
                choice,
            })
        })
        .collect::<Result<Vec<_>, Error>>()
}

/// One plotter: a profile and the paper on it.
pub(super) struct Plotter {
    pub profile: Profile,
    pub paper: Paper,
    /// How the config names it (the name typed, or the built-in's).
    pub choice: PlotterChoice,
}

/// The plotters of a run, in the order their outputs were asked for.
pub(super) struct Plotters {
    list: Vec<Plotter>,
    options: PlotOptions,
    /// `--paper` naming the page, when there is no plotter.
    paper_page: Option<PageSize>,
}

impl Plotters {
    /// The plotters `args` and the output `formats` ask for.
    pub fn from_args(args: &PlotterArgs, formats: &[Format]) -> Result<Self, Error> {
        if !(args.flatten.is_finite() && (0.001..=10.0).contains(&args.flatten)) {
            return Err(Error::usage(format!(
                "--flatten {} is out of range: use a value from 0.001 to 10 mm",
                args.flatten
            )));
        }
        let options = PlotOptions {
            relative: args.hpgl_relative,
            flatten_mm: args.flatten,
            fit_plottable: args.fit_plottable,
        };
        let given = match &args.profile {
            Some(name) => Some(Profile::load(name)?),
            None => None,
        };
        let languages = languages(formats, given.as_ref())?;
        if languages.is_empty() {
            return Ok(Self {
                list: Vec::new(),
                options,
                paper_page: paper_page(args)?,
            });
        }
        let list = plotters_of(args, &languages, given.as_ref())?;
        Ok(Self {
            list,
            options,
            paper_page: None,
        })
    }

    /// Everything of the plotters that changes a file (for `batch
    /// --resume`'s settings hash).
    pub fn settings(&self) -> String {
        let plotters: Vec<String> = self
            .list
            .iter()
            .map(|p| format!("{:?} {:?}", p.profile, p.paper))
            .collect();
        format!("{plotters:?} {:?}", self.options)
    }

    /// Refuses `--paper` naming the page beside a `--page` (one would be
    /// ignored).
    pub fn check_page(&self, page: Option<PageSize>) -> Result<(), Error> {
        match (&self.paper_page, page) {
            (Some(paper), Some(page)) => Err(Error::usage(format!(
                "--paper {paper} and --page {page} both name the page: give one"
            ))),
            _ => Ok(()),
        }
    }

    /// Refuses a page larger than a plotter's paper. The plotter file is
    /// drawn on the paper, so the SVG of the same run would put the
    /// drawing in a paper-sized corner of the larger page: one rule for
    /// both, the page is the paper, and a larger paper is `--paper`'s to
    /// choose.
    /// The page the plotters give by default (the first one's paper) is
    /// not checked: the layout fits the drawing inside every plotter's
    /// plottable area anyway (HP-GL on A4 beside G-code on a 200 × 300 mm
    /// bed).
    pub fn check_page_fits(&self, page: Option<PageSize>) -> Result<(), Error> {
        let Some(page) = page.filter(|&page| Some(page) != self.page()) else {
            return Ok(());
        };
        let Some((w, h)) = page.sheet_mm() else {
            // `--page image`: the plottable area's own check places it.
            return Ok(());
        };
        let sorted = |a: f64, b: f64| (a.min(b), a.max(b));
        // Half a millimetre: letter is 215.9 mm, and a typed 216x279mm is it.
        let holds = |paper: &Paper, (short, long): (f64, f64)| {
            let (ps, pl) = sorted(paper.size_mm[0], paper.size_mm[1]);
            short <= ps + 0.5 && long <= pl + 0.5
        };
        let wanted = sorted(w, h);
        for p in &self.list {
            if holds(&p.paper, wanted) {
                continue;
            }
            let fix = match p.profile.papers.iter().find(|q| holds(q, wanted)) {
                Some(larger) => format!("choose that paper with --paper {}", larger.name),
                None => format!(
                    "{} has no paper that large; --page is for an SVG or PNG without a plotter",
                    p.profile.name
                ),
            };
            let (ps, pl) = sorted(p.paper.size_mm[0], p.paper.size_mm[1]);
            return Err(Error::usage(format!(
                "--page {page} ({} × {} mm) is larger than the {} paper {} ({ps} × {pl} mm): with a plotter the page is its paper; {fix}",
                wanted.0, wanted.1, p.profile.name, p.paper.name
            )));
        }
        Ok(())
    }

    /// The plotters, in order.
    pub fn list(&self) -> &[Plotter] {
        &self.list
    }

    /// The page `--page` defaults to: the first plotter's paper size, or the
    /// page `--paper` names when there is no plotter.
    pub fn page(&self) -> Option<PageSize> {
        match self.list.first() {
            Some(p) => Some(PageSize::Custom {
                width_mm: p.paper.size_mm[0],
                height_mm: p.paper.size_mm[1],
            }),
            None => self.paper_page,
        }
    }

    /// Sets the config's plotters (the layout keeps inside their
    /// plottable areas); with none, a preset's stay.
    pub fn apply(&self, config: &mut Config) -> Result<(), Error> {
        if !self.list.is_empty() {
            config.plotters = self.list.iter().map(|p| p.choice.clone()).collect();
        }
        config.validate()
    }

    /// The plotter that writes `format`.
    fn for_format(&self, format: Format) -> &Plotter {
        let language = language_of(format).expect("only plotter formats");
        self.list
            .iter()
            .find(|p| p.profile.language == language)
            .expect("every plotter format has a plotter")
    }

    /// The document in plotter `format`.
    pub fn write(&self, doc: &crate::document::Document, format: Format) -> Result<String, Error> {
        let p = self.for_format(format);
        match format {
            Format::Hpgl => crate::output::hpgl::to_hpgl(doc, &p.profile, &p.paper, &self.options),
            Format::Gcode => {
                crate::output::gcode::to_gcode(doc, &p.profile, &p.paper, &self.options)
            }
            _ => unreachable!("only plotter formats"),
        }
    }

    /// Refuses, before any optimisation, a layout whose image frame leaves
    /// a plottable area (unless fitting is allowed): the layout keeps inside
    /// the areas by itself, but a page chosen by hand (`--page image`, a
    /// sheet larger than the paper) may not.
    pub fn preflight(
        &self,
        config: &Config,
        image: &image::DynamicImage,
        formats: &[Format],
    ) -> Result<(), Error> {
        let (w, h) =
            crate::target::working_size(image.width(), image.height(), config.target.resolution);
        let layout = config.layout((w, h), (image.width(), image.height()))?;
        let frame = layout.frame();
        let corners = [
            (0.0, 0.0),
            (w as f64, 0.0),
            (w as f64, h as f64),
            (0.0, h as f64),
            (0.0, 0.0),
        ]
        .map(|(x, y)| frame * kurbo::Point::new(x, y));
        let doc = crate::document::Document {
            width_mm: layout.width_mm(),
            height_mm: layout.height_mm(),
            layers: vec![crate::document::Layer {
                pen: config.pen_of_layer(0, &layout),
                paths: vec![crate::document::polyline(&corners)],
            }],
            frame,
            metadata: Vec::new(),
        };
        for &format in formats.iter().filter(|f| f.is_plotter()) {
            self.write(&doc, format)?;
        }
        self.check_travel(&doc)
    }

    /// Refuses a finished drawing that leaves an SVG plotter's travel, as
    /// the plotter languages' writers refuse a coordinate outside their
    /// range (the layout keeps it inside; this is the gate).
    pub fn check_travel(&self, doc: &crate::document::Document) -> Result<(), Error> {
        self.list
            .iter()
            .filter(|p| p.profile.language == Language::Svg)
            .try_for_each(|p| within_travel(doc, p))
    }

    /// Records the profiles and the estimated plot time in `doc`'s
    /// metadata; returns each plotter's estimate, seconds.
    pub fn annotate(&self, doc: &mut crate::document::Document) -> Vec<(String, f64)> {
        let times: Vec<(String, f64)> = self
            .list
            .iter()
            .map(|p| {
                (
                    p.profile.name.clone(),
                    crate::profile::plot_time_s(doc, &p.profile),
                )
            })
            .collect();
        if let Some((_, t)) = times.first() {
            let names: Vec<String> = self
                .list
                .iter()
                .map(|p| format!("{} {}", p.profile.name, p.paper.name))
                .collect();
            doc.metadata.push(("profile".into(), names.join(", ")));
            doc.metadata.push(("plot_time_s".into(), format!("{t:.0}")));
        }
        times
    }

    /// The plottable area of `format`'s plotter in page mm, for previews.
    pub fn plottable_mm(&self, doc: &crate::document::Document, format: Format) -> Rect {
        let p = self.for_format(format);
        PlotterFrame::new(&p.profile, &p.paper, Size::new(doc.width_mm, doc.height_mm))
            .plottable_mm(&p.paper)
    }

    /// The plottable area of the first plotter, for previews of files that
    /// are not in a plotter language.
    pub fn first_plottable_mm(&self, doc: &crate::document::Document) -> Option<Rect> {
        self.list.first().map(|p| {
            PlotterFrame::new(&p.profile, &p.paper, Size::new(doc.width_mm, doc.height_mm))
                .plottable_mm(&p.paper)
        })
    }

    /// The layout record written beside a file in `format` (HP-GL or
    /// G-code), for
    /// `eval` ([`crate::output::record`]).
    pub fn record(&self, doc: &crate::document::Document, format: Format, file: &[u8]) -> String {
        let p = self.for_format(format);
        crate::output::record::to_json(
            doc,
            file,
            &p.choice.recorded().profile,
            &p.profile,
            &p.paper,
        )
    }

    /// The profile and paper of `format`'s plotter.
    pub fn of_format(&self, format: Format) -> (&Profile, &Paper) {
        let p = self.for_format(format);
        (&p.profile, &p.paper)
    }
}

/// Refuses a page whose drawing leaves an SVG plotter's travel: its own
/// software plots the SVG as it is, so nothing can scale the drawing into
/// the area afterwards (`--fit-plottable` is for the plotter languages).
fn within_travel(doc: &crate::document::Document, p: &Plotter) -> Result<(), Error> {
    let area = PlotterFrame::new(&p.profile, &p.paper, Size::new(doc.width_mm, doc.height_mm))
        .plottable_mm(&p.paper);
    // The layout keeps the drawing PLOTTABLE_INSET_MM inside the area; the
    // check allows as much beyond it, for rounding.
    let ink = doc
        .layers
        .iter()
        .flat_map(|l| &l.paths)
        .fold(None, |all: Option<Rect>, path| {
            let b = kurbo::Shape::bounding_box(path);
            Some(all.map_or(b, |a| a.union(b)))
        });
    match ink {
        Some(ink)
            if !area
                .inset(crate::layout::PLOTTABLE_INSET_MM)
                .contains_rect(ink) =>
        {
            Err(Error::usage(format!(
                "the drawing ({:.1} × {:.1} mm) leaves the travel of {} paper {} (x {:.1} to {:.1} mm, y {:.1} to {:.1} mm from the page's top-left): \
             leave out --page (the page is then the paper), or choose a larger --paper",
                ink.width(),
                ink.height(),
                p.profile.name,
                p.paper.name,
                area.x0,
                area.x1,
                area.y0,
                area.y1
            )))
        }
        _ => Ok(()),
    }
}

/// What happens to pens and layers that do not pair up, one sentence each,
/// for stderr: pens beyond the layers, layers beyond the pens, pen numbers
/// beyond an HP-GL plotter's slots, and the pauses of a G-code plot that
/// changes pen. Empty when every layer has its own pen and slot.
pub(super) fn pen_notes(config: &Config, plotters: &Plotters, formats: &[Format]) -> Vec<String> {
    let pens = config.pens.len();
    // A separation draws one layer per pen (Config::at_working_resolution).
    let layers = match config.colour {
        crate::ColourMode::Separate => pens,
        crate::ColourMode::Mono => config.composite.max(1),
    };
    let mut notes = Vec::new();
    if config.colour == crate::ColourMode::Separate {
        let order: Vec<String> = config
            .pens_light_to_dark()
            .iter()
            .enumerate()
            .map(|(k, pen)| format!("{} {} {} mm", k + 1, pen.color, pen.width_mm))
            .collect();
        notes.push(format!(
            "the pens are plotted light to dark, one layer each: {}",
            order.join(", ")
        ));
    }
    let range = |from: usize, to: usize| {
        if from == to {
            format!("{from}")
        } else {
            format!("{from}–{to}")
        }
    };
    if pens > layers {
        notes.push(format!(
            "{pens} pens for {layers} layer{}: pen{} {} {} unused (--composite {pens} draws one layer per pen)",
            if layers == 1 { "" } else { "s" },
            if pens - layers == 1 { "" } else { "s" },
            range(layers + 1, pens),
            if pens - layers == 1 { "is" } else { "are" },
        ));
    } else if pens > 0 && layers > pens {
        notes.push(format!(
            "{layers} layers share {pens} pen{} in turn: layer{} {} are drawn with pen{} {} again",
            if pens == 1 { "" } else { "s" },
            if layers - pens == 1 { "" } else { "s" },
            range(pens + 1, layers),
            if layers - pens == 1 { "" } else { "s" },
            if layers - pens >= pens {
                range(1, pens)
            } else {
                range(1, layers - pens)
            },
        ));
    }
    // Pen numbers of the document: one per layer, or the pens' in turn.
    let numbers = if pens == 0 { layers } else { pens.min(layers) } as u32;
    for p in plotters.list() {
        let wanted = formats.iter().any(|&f| {
            language_of(f) == Some(p.profile.language)
                || (f == Format::Svg && p.profile.language == Language::Svg)
        });
        if !wanted {
            continue;
        }
        match p.profile.language {
            Language::Hpgl if numbers > p.profile.pens => {
                let slots = p.profile.pens;
                let first = slots + 1;
                notes.push(format!(
                    "{} holds {slots} pen{}: pen{} {} {} plotted with pen{} {} (pen numbers wrap at {slots})",
                    p.profile.name,
                    if slots == 1 { "" } else { "s" },
                    if numbers - slots == 1 { "" } else { "s" },
                    range(first as usize, numbers as usize),
                    if numbers - slots == 1 { "is" } else { "are" },
                    if numbers - slots == 1 { "" } else { "s" },
                    (first..=numbers)
                        .map(|n| pen_slot(n, &p.profile).to_string())
                        .collect::<Vec<_>>()
                        .join(", "),
                ));
            }
            Language::Svg if numbers > p.profile.pens => {
                notes.push(format!(
                    "{} holds {} pen{}: to draw each of the {numbers} layers with its own pen, plot one layer at a time \
                     (the Layers tab of its Inkscape extension, or --mode layers --layer N on its command line) and change the pen between",
                    p.profile.name,
                    p.profile.pens,
                    if p.profile.pens == 1 { "" } else { "s" },
                ));
            }
            Language::Gcode if numbers > 1 => {
                // Consecutive layers always differ in pen when there are two
                // or more numbers.
                let changes = layers - 1;
                notes.push(format!(
                    "the G-code for {} pauses (M0) at {} pen change{}: put in the pen its comment names, then resume",
                    p.profile.name,
                    if changes == 1 { "its".to_string() } else { format!("each of its {changes}") },
                    if changes == 1 { "" } else { "s" },
                ));
            }
            _ => {}
        }
    }
    notes
}
