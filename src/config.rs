//! The settings of a drawing: [`Config`] with its styles, its presets
//! (TOML over a style's defaults) and the one check every setting passes,
//! whatever its source (a flag, a preset, a library call, a file's
//! metadata).

use crate::compose::CompositeMode;
use crate::document::PenSpec;
use crate::error::Error;
use crate::layout::{Layout, Orientation, PageSize};
use crate::optimize::{BackboneParams, Grow};
use crate::separate::{ColourMode, MAX_SEPARATED_PENS};
use crate::target::TargetParams;
use crate::vector::smooth::{Smooth, Smoothing};
use crate::{document, layout, limits, optimize, profile};
use serde::Deserialize;

/// A drawing style: the defaults every other setting starts from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Style {
    /// Outlines only: a thin pen traces the subject's contours (the LoG's
    /// zero crossings) across the whole subject, demand already met is used
    /// up, the pen lifts instead of crossing empty paper (the default
    /// before QUALITY.md's round 29; see [`Config::contour`]).
    Contour,
    /// The paper's rule, as faithfully as its text allows (see
    /// [`Config::paper`]).
    Paper,
    /// The default: light and dark by the spacing of a meandering line,
    /// the features drawn over it (see [`Config::tone`]).
    #[default]
    Tone,
}

/// Everything that decides a drawing. Same config and image → same drawing,
/// byte for byte, on any number of threads: the seed covers the backbones'
/// initial populations and every random choice of their updates, the
/// immigrants, and (derived per run) each composite run.
///
/// [`Config::default`] is the default style's, the tone style
/// ([`Config::tone`]); [`Config::contour`] and [`Config::paper`] the others.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// The style these settings started from (a preset's `style` key picks
    /// the defaults of its other keys).
    pub style: Style,
    /// How the photo becomes the ink demand: resolution, blur and edge detector.
    pub target: TargetParams,
    /// The backbone: ga, de, pso, gsa, hho or random.
    pub algo: optimize::Algo,
    /// Backbones of the composite runs, used in turn; empty = `algo` for all.
    pub algos: Vec<optimize::Algo>,
    /// Settings every backbone understands: population size and ScribGA's own.
    pub backbone: BackboneParams,
    /// Generations, and so points of the scribble (shared by composite
    /// runs); with `until_met`, the most.
    pub points: usize,
    /// Stop a run before `points` once the error still to be won by more
    /// ink is at most this fraction of what it was at the start: the
    /// drawing is as long as its demand needs (a dark photo takes more
    /// line than a light one); `None`: always `points`. Left out of
    /// metadata while `None`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub until_met: Option<f64>,

    /// Pen width in mm when no `pens` are given.
    pub pen_width_mm: f64,
    /// Pen width in working pixels, when given: wins over `pen_width_mm`.
    pub pen_width_px: Option<f64>,
    /// Where each new point may join the path.
    pub grow: Grow,
    /// Weight of the lookahead term: a candidate's score is its stroke's
    /// error change minus this × the error still to be won around its end.
    /// 0 is the pure greedy rule.
    pub lookahead: f64,
    /// Fraction of the population replaced by random immigrants each
    /// generation: half drawn near the end of the drawing (strokes that can
    /// continue it), half anywhere ink is wanted (new regions).
    pub immigrants: f64,
    /// Candidates that lay no fresh ink rank below all others; off is the
    /// paper's pure rule.
    pub fresh_ink: bool,
    /// Immigrants are drawn where demand is still unmet, not where the
    /// target wanted ink before the drawing began.
    pub seek_unmet: bool,
    /// How much of its gain a stroke that turns straight back on the last
    /// one loses (in proportion to how far it turns back beyond a right
    /// angle): 0 scores by the error alone.
    pub turn_penalty: f64,
    /// How much of its gain a stroke loses for not coiling on as the line
    /// turns: small drifting loops, the circular scribble's texture; 0:
    /// none. Left out of metadata while 0.
    #[serde(skip_serializing_if = "is_off")]
    pub curl: f64,
    /// Seed of the run's random generator.
    pub seed: u64,
    /// Runs of a composite (1 = continuous generation); each is a pen layer.
    pub composite: usize,
    /// Whether the runs of a composite see each other's ink.
    pub composite_mode: CompositeMode,
    /// How the pens share the photo: one drawing of its tone, or its
    /// colours separated among the pens ([`ColourMode::Separate`]).
    #[serde(skip_serializing_if = "ColourMode::is_mono")]
    pub colour: ColourMode,
    /// The page: a named sheet, a custom one (`WxHmm`) or the image's frame
    /// (`image`), written as those names in presets and metadata; `None`
    /// (left out): the first plotter's paper, else A4 turned to the photo. A real
    /// sheet by default, so that the SVG plots as it is (an image-framed
    /// square page fits neither way round on A4).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub page: Option<PageSize>,
    /// `portrait`, `landscape` or `auto`.
    pub orientation: Orientation,
    /// Blank margin on every side of the page, mm, 0 to 1000.
    pub margin_mm: f64,
    /// Pens (colour, width in mm) the layers take in turn; empty = default
    /// colours at `pen_width_mm`.
    pub pens: Vec<PenSpec>,
    /// The plotters the drawing is made for: it is laid out inside the
    /// margins and every one's plottable area (see
    /// [`layout::Layout::fit_within`]). Set by the CLI from `--profile` and
    /// `--paper` for plotter outputs.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub plotters: Vec<profile::PlotterChoice>,
    /// How the strokes are smoothed.
    pub smooth: Smooth,
    /// Tolerance of the `fit` smoothing, mm; `None`: one working pixel on
    /// the page (the resolution the optimiser drew at; measured on default
    /// runs: about 60 % fewer curves than Catmull-Rom, coverage and
    /// precision within 0.02).
    pub tolerance_mm: Option<f64>,
    /// Strokes longer than this become pen-up moves (the optimiser knows
    /// they lay no ink), mm.
    pub max_jump_mm: Option<f64>,
    /// The longest stroke the pen draws before it turns, mm: short strokes
    /// meander in small loops; `None`: any length up to `max_jump_mm`.
    /// Left out of metadata while `None`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_step_mm: Option<f64>,
    /// Break strokes after this much drawn length (ink refills), mm.
    pub split_dist_mm: Option<f64>,
}

impl Default for Config {
    /// The default style's settings ([`Style::default`]).
    fn default() -> Self {
        Self::for_style(Style::default())
    }
}

impl Config {
    /// The contour style: outlines only, the base every other style's
    /// settings start from.
    pub fn contour() -> Self {
        Self {
            style: Style::Contour,
            target: TargetParams::contours(),
            algo: optimize::Algo::GA,
            algos: Vec::new(),
            backbone: BackboneParams::default(),
            points: 2000,
            until_met: None,
            pen_width_mm: 0.3,
            pen_width_px: None,
            grow: Grow::Append,
            lookahead: 0.1,
            immigrants: 0.3,
            fresh_ink: true,
            seek_unmet: true,
            turn_penalty: 1.0,
            curl: 0.0,
            seed: 1,
            composite: 1,
            composite_mode: CompositeMode::Independent,
            colour: ColourMode::Mono,
            page: None,
            orientation: Orientation::Auto,
            margin_mm: layout::DEFAULT_MARGIN_MM,
            pens: Vec::new(),
            plotters: Vec::new(),
            // Curves through the line's points: three judges preferred
            // them to the polyline on all 11 photographs (QUALITY.md,
            // round 8), and kurbo's fit makes fewer segments to plot.
            smooth: Smooth::Fit,
            tolerance_mm: None,
            max_jump_mm: Some(12.0),
            max_step_mm: None,
            split_dist_mm: None,
        }
    }

    /// The defaults of `style`.
    pub fn for_style(style: Style) -> Self {
        match style {
            Style::Contour => Self::contour(),
            Style::Paper => Self::paper(),
            Style::Tone => Self::tone(),
        }
    }

    /// The tone style: the photo's light and dark shaded by a meander
    /// whose spacing sets the grey ([`crate::target::Tone`],
    /// `crate::shade`), and the features drawn over it by the optimiser,
    /// on a canvas that already holds the shading (so it draws what the
    /// shading has not: a face's eyes and mouth, outlines on light ground).
    /// The features are the detailed preset's: 4000 points on a 384-pixel
    /// raster, the ground's contours faded (QUALITY.md, rounds 18 to 23);
    /// at the contour style's 2000 on 256 px a face kept no mouth. That is
    /// their least: on a page larger than A4 the raster grows to keep a
    /// pixel at most 2.41 pen widths across (`TONE_PIXEL_PENS`), and the
    /// features with it ([`TargetParams::pixel_pens`]), so that an A3
    /// poster has the detail of A4 a square millimetre, not the same
    /// drawing enlarged.
    ///
    /// The default style since QUALITY.md's round 29: blind panels on
    /// sixteen photographs preferred it to a hatching tool in 41 of 48
    /// votes and to the contour and paper styles in all 48 each; the tone
    /// style of rounds 24 to 27, whose optimiser shaded the tone itself,
    /// lost to it 4 to 29.
    pub fn tone() -> Self {
        Self {
            style: Style::Tone,
            target: TargetParams {
                resolution: 384,
                pixel_pens: Some(TONE_PIXEL_PENS),
                ground: 1.0,
                tone: Some(crate::target::Tone::default()),
                ..TargetParams::contours()
            },
            points: 4000,
            ..Self::contour()
        }
    }

    /// The paper's rule, as a style: fitness = the MSE of the whole drawing
    /// against the LoG edge map (dark edges on white), one point per
    /// generation, the best candidate joins the line, no fresh-ink rule, no
    /// lookahead, no immigrants, the paper's GA with population 100, 2000
    /// generations, and the paper's line: one pixel at four times the
    /// working raster (0.25 mm on the default 256 mm page).
    ///
    /// Where the text is silent, the choices bring the drawing closer to
    /// the published drawings (a thin mesh of short strokes that crawl
    /// along the contours, small triangles and loops, the whole subject
    /// reached): the LoG is normalised so that one pass of the pen meets
    /// the strongest tenth of it (the paper's one-pixel line on a raster
    /// four times finer meets a normalised LoG in one pass too; full ink
    /// per pixel keeps the line on one spot for passes on end);
    /// new points may be inserted between two earlier ones (the triangles
    /// and loops of the published frames); the GA's mutation step is 40 %
    /// of the long side (at 2 % the population never leaves the first
    /// edge it finds, and the drawing collapses there, as a literal port
    /// does).
    pub fn paper() -> Self {
        Self {
            style: Style::Paper,
            target: TargetParams::log(),
            backbone: BackboneParams {
                ga: optimize::ga::GaParams {
                    mutation_scale: 0.4,
                    ..Default::default()
                },
                ..Default::default()
            },
            pen_width_mm: 0.25,
            grow: Grow::Insert,
            lookahead: 0.0,
            immigrants: 0.0,
            fresh_ink: false,
            seek_unmet: false,
            turn_penalty: 0.0,
            max_jump_mm: None,
            // The published drawings are polylines.
            smooth: Smooth::None,
            ..Self::contour()
        }
    }
}

/// Whether a setting is off (0), so that it is left out of the metadata
/// and drawings made without it keep their bytes.
fn is_off(value: &f64) -> bool {
    *value == 0.0
}

/// The tone style's working pixel, at most, in pen widths: the widest
/// drawing A4 holds inside its margins (277 mm) at 384 px with the 0.3 mm
/// pen, so that every A4 drawing keeps its 384 px and a larger page grows.
const TONE_PIXEL_PENS: f64 = 2.41;

/// The page when neither the settings nor a plotter give one: A4, turned
/// to the photo ([`Orientation::Auto`]), inside the default 10 mm margin.
pub const DEFAULT_PAGE: PageSize = PageSize::A4;

/// Largest accepted values, so that memory and time stay bounded.
pub const MAX_POINTS: usize = 200_000;
/// Largest raster that [`TargetParams::pixel_pens`] grows to with the
/// page: about 0.8 GB with its measures (an A0 poster needs 1 620 px); a
/// larger one is asked for with `--resolution`, up to [`MAX_RESOLUTION`].
pub const MAX_GROWN_RESOLUTION: u32 = 2048;
/// Largest `--population`: candidates scored per generation.
pub const MAX_POPULATION: usize = 10_000;
/// Largest `--resolution`: the working raster's long side, pixels.
pub const MAX_RESOLUTION: u32 = 4096;
/// Largest `points × population`: the candidate evaluations of one run.
pub const MAX_EVALUATIONS: usize = 50_000_000;
/// Most runs, and so pen layers, of a composite (`--composite`).
pub const MAX_COMPOSITE: usize = 64;
/// Largest `--sigma`, working pixels.
pub const MAX_SIGMA: f64 = 20.0;
/// Most pens a drawing may list.
pub const MAX_PENS: usize = 64;
/// Longest side of a `WxHmm` page, mm (10 m).
pub const MAX_PAGE_MM: f64 = 10_000.0;
/// Widest pen in working pixels (`--pen-width`, and every `--pens` width
/// once the layout turns it into pixels): the scorer's work per candidate
/// grows with it.
pub const MAX_PEN_WIDTH_PX: f64 = 64.0;
/// Thinnest pen in working pixels (`--pen-width`, and every pen once the
/// layout turns its mm into pixels): half a sub-pixel of the scorer's
/// 4 × 4 coverage mask. A thinner line passes between the sub-pixel
/// centres most of the way and the drawing comes out faint or blank (on
/// the camera, coverage 0.63 at 0.128 px, 0.26 at 0.096 px, nothing at
/// 0.008 px, the 10 m page).
pub const MIN_PEN_WIDTH_PX: f64 = 0.125;

impl Config {
    /// Checks every value, with a message naming the flag and the valid range.
    pub fn validate(&self) -> Result<(), Error> {
        range("--points", self.points as f64, 1.0, MAX_POINTS as f64)?;
        if let Some(fraction) = self.until_met {
            range("until_met", fraction, 0.0, 1.0)?;
        }
        range(
            "--population",
            self.backbone.population as f64,
            2.0,
            MAX_POPULATION as f64,
        )?;
        if self.points * self.backbone.population > MAX_EVALUATIONS {
            return Err(Error::usage(format!(
                "--points {} × --population {} is {} candidate evaluations, more than the {MAX_EVALUATIONS} allowed: lower one of them",
                self.points,
                self.backbone.population,
                self.points * self.backbone.population
            )));
        }
        check_target_params(&self.target)?;
        if self.colour == ColourMode::Separate {
            if self.target.tone.is_none() {
                return Err(Error::usage(
                    "--colour separate shades each pen's share of the photo: use the tone style (the default; --style tone)",
                ));
            }
            if !(2..=MAX_SEPARATED_PENS).contains(&self.pens.len()) {
                return Err(Error::usage(format!(
                    "--colour separate shares the photo among 2 to {MAX_SEPARATED_PENS} pens, not {}: give them with --pens, such as --pens \"cyan:0.5,magenta:0.5,yellow:0.5,black:0.3\"",
                    self.pens.len()
                )));
            }
        }
        if let Some(px) = self.pen_width_px {
            range("--pen-width", px, MIN_PEN_WIDTH_PX, MAX_PEN_WIDTH_PX)?;
        }
        range("pen_width_mm", self.pen_width_mm, 0.01, 50.0)?;
        range("--lookahead", self.lookahead, 0.0, 100.0)?;
        range("--immigrants", self.immigrants, 0.0, 1.0)?;
        range("turn_penalty", self.turn_penalty, 0.0, 10.0)?;
        range("curl", self.curl, 0.0, 1.0)?;
        range(
            "--composite",
            self.composite as f64,
            1.0,
            MAX_COMPOSITE as f64,
        )?;
        if self.composite > self.points {
            return Err(Error::usage(format!(
                "--composite {} needs at least one point per run: give --points {} or more",
                self.composite, self.composite
            )));
        }
        range("--margin", self.margin_mm, 0.0, 1000.0)?;
        if let Some(tolerance) = self.tolerance_mm {
            range("--tolerance", tolerance, 0.001, 10.0)?;
        }
        if let Some(j) = self.max_jump_mm {
            range("--max-jump", j, 0.01, 10_000.0)?;
        }
        if let Some(step) = self.max_step_mm {
            range("max_step_mm", step, 0.01, 10_000.0)?;
        }
        if let Some(d) = self.split_dist_mm {
            range("--split-dist", d, 1.0, 1_000_000.0)?;
        }
        let ga = &self.backbone.ga;
        range("--crossover-rate", ga.crossover_rate, 0.0, 1.0)?;
        range("--mutation-rate", ga.mutation_rate, 0.0, 1.0)?;
        range("--mutation-scale", ga.mutation_scale, 0.0, 1.0)?;
        range(
            "--elite",
            ga.elite as f64,
            0.0,
            self.backbone.population as f64,
        )?;
        if self.pens.len() > MAX_PENS {
            return Err(Error::usage(format!(
                "{} pens given: use at most {MAX_PENS}",
                self.pens.len()
            )));
        }
        for pen in &self.pens {
            pen.check()?;
        }
        if let Some(PageSize::Custom {
            width_mm,
            height_mm,
        }) = self.page
        {
            for side in [width_mm, height_mm] {
                range("--page (side in mm)", side, 1.0, MAX_PAGE_MM)?;
            }
        }
        for plotter in &self.plotters {
            plotter.load()?;
        }
        Ok(())
    }

    /// Reads a preset: TOML with any of this struct's fields; the rest keep
    /// the defaults of `style`, else of the preset's own `style` key, else
    /// of the default style ([`Style::default`]). Unknown keys are refused, so a typo is not
    /// ignored.
    ///
    /// ```
    /// let preset = std::env::temp_dir().join("scribgen-doc-preset.toml");
    /// std::fs::write(&preset, "points = 500\ncomposite = 2\npage = \"a4\"\n").unwrap();
    /// let config = scribgen::Config::from_file(&preset, None).unwrap();
    /// assert_eq!((config.points, config.composite), (500, 2));
    /// assert_eq!(config.page, Some(scribgen::PageSize::A4));
    /// assert_eq!(config.seed, scribgen::Config::default().seed);
    /// // A preset of the paper style: its keys over that style's defaults.
    /// std::fs::write(&preset, "style = \"paper\"\npoints = 500\n").unwrap();
    /// let config = scribgen::Config::from_file(&preset, None).unwrap();
    /// assert_eq!(config.points, 500);
    /// assert_eq!(config.max_jump_mm, scribgen::Config::paper().max_jump_mm);
    /// ```
    pub fn from_file(path: &std::path::Path, style: Option<Style>) -> Result<Self, Error> {
        let text = limits::read_text(
            path,
            limits::MAX_CONFIG_BYTES,
            &format!("--config '{}'", path.display()),
        )?;
        Self::from_toml(&text, style).map_err(|e| {
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
            Error::usage(format!(
                "--config '{}'{}: {} (see examples/presets for the keys)",
                path.display(),
                line.map(|l| format!(", line {l}")).unwrap_or_default(),
                e.message().trim()
            ))
        })
    }

    /// Reads a preset from TOML text: `style`, else its `style` key (else
    /// the default style), gives the defaults of the keys it does not set.
    pub fn from_toml(text: &str, style: Option<Style>) -> Result<Self, toml::de::Error> {
        // Parsed once as it is, for the errors' line numbers and the style.
        let preset: Self = toml::from_str(text)?;
        let table: toml::Table = toml::from_str(text)?;
        // JSON, where the preset is merged, has no nan or infinity: such a
        // value is refused here, by the check of its setting where it has one.
        if let Some(key) = non_finite_key(&table, "") {
            let why = preset.validate().err().map_or_else(
                || format!("{key} is not a finite number: give one in its range"),
                |e| e.message,
            );
            return Err(serde::de::Error::custom(why));
        }
        let mut table = serde_json::to_value(table).expect("a TOML table is JSON");
        let style = style.unwrap_or(preset.style);
        table["style"] = serde_json::to_value(style).expect("a style serialises");
        Ok(Self::for_style(style)
            .merged(table)
            .expect("a merged preset is a preset"))
    }

    /// These settings with `over`'s keys on top, nested tables merged key
    /// by key, then read back as settings: the one way a preset and the
    /// command line's flags (`cli::ScribbleArgs`) are laid over defaults.
    /// An error is a key or value that no setting takes.
    pub(crate) fn merged(&self, over: serde_json::Value) -> Result<Self, serde_json::Error> {
        let mut merged = serde_json::to_value(self).expect("a config serialises");
        merge_json(&mut merged, over);
        Self::deserialize(merged)
    }

    /// These settings as a drawing's metadata, `--json` and the HP-GL
    /// layout record show them: a plotter profile file by its name and
    /// checksum, not its path ([`profile::PlotterChoice::recorded`]).
    pub fn recorded(&self) -> Self {
        Self {
            plotters: self
                .plotters
                .iter()
                .map(profile::PlotterChoice::recorded)
                .collect(),
            ..self.clone()
        }
    }

    /// The layout of a `raster` (working pixels, width and height) made from
    /// a photo of `photo` pixels: the page, margins and plotters of this
    /// config ([`Layout::fit_within`]).
    pub fn layout(&self, raster: (u32, u32), photo: (u32, u32)) -> Result<Layout, Error> {
        let loaded = self
            .plotters
            .iter()
            .map(profile::PlotterChoice::load)
            .collect::<Result<Vec<_>, Error>>()?;
        let plotters: Vec<(&profile::Profile, &profile::Paper)> = loaded
            .iter()
            .map(|(profile, paper)| (profile, paper))
            .collect();
        let page = self.page.unwrap_or_else(|| match plotters.first() {
            Some((_, paper)) => PageSize::Custom {
                width_mm: paper.size_mm[0],
                height_mm: paper.size_mm[1],
            },
            None => DEFAULT_PAGE,
        });
        Layout::fit_within(
            raster,
            photo,
            page,
            self.orientation,
            self.margin_mm,
            &plotters,
        )
    }

    /// The working raster's long side for a photo of `photo` pixels: the
    /// target's `resolution`, or, with [`TargetParams::pixel_pens`], the
    /// drawing's long side on the page over that many widths of the first
    /// pen where that is more (at most [`MAX_GROWN_RESOLUTION`] px). A pen given
    /// in working pixels (`pen_width_px`) scales with the raster, so it
    /// keeps `resolution`.
    pub fn working_resolution(&self, photo: (u32, u32)) -> Result<u32, Error> {
        let resolution = self.target.resolution;
        let Some(pens) = self
            .target
            .pixel_pens
            .filter(|_| self.pen_width_px.is_none())
        else {
            return Ok(resolution);
        };
        let raster = crate::target::working_size(photo.0, photo.1, resolution);
        let layout = self.layout(raster, photo)?;
        let long_mm = raster.0.max(raster.1) as f64 * layout.mm_per_px();
        let pen_mm = self.pen_of_layer(0, &layout).width_mm;
        Ok((long_mm / (pens * pen_mm))
            .round()
            .min(f64::from(MAX_GROWN_RESOLUTION))
            .max(f64::from(resolution)) as u32)
    }

    /// These settings with the working raster's long side resolved for a
    /// photo of `photo` pixels ([`Self::working_resolution`]). Where
    /// [`TargetParams::pixel_pens`] grows the raster past `resolution`, the
    /// features grow with it: `points` by the ratio of the areas, the
    /// contours' blur and spread (`contour_sigma`, `contour_spread`, in
    /// working pixels) by the ratio of the sides, so that the contours
    /// found are as large in mm as on the smaller page, drawn with as many
    /// points a square millimetre (QUALITY.md, round 32: with the raster's
    /// own finer contours, or fewer points, judges preferred the drawing
    /// enlarged). Resolving the result again changes nothing (the metadata
    /// records it).
    pub(crate) fn at_working_resolution(&self, photo: (u32, u32)) -> Result<Self, Error> {
        let mut resolved = self.clone();
        if self.colour == ColourMode::Separate {
            // The layers are plotted light to dark, one per pen, and each
            // is drawn knowing what the lighter ones laid.
            resolved.pens = self.pens_light_to_dark();
            resolved.composite = resolved.pens.len();
            resolved.composite_mode = CompositeMode::Independent;
        }
        let resolution = resolved.working_resolution(photo)?;
        if self.target.pixel_pens.is_some() && resolution > self.target.resolution {
            let grow = f64::from(resolution) / f64::from(self.target.resolution);
            let most = MAX_POINTS.min(MAX_EVALUATIONS / self.backbone.population.max(1));
            resolved.points = ((self.points as f64 * grow * grow).round() as usize).clamp(1, most);
            resolved.target.contour_sigma = (self.target.contour_sigma * grow).min(MAX_SIGMA);
            resolved.target.contour_spread = (self.target.contour_spread * grow).min(MAX_SIGMA);
        }
        resolved.target.resolution = resolution;
        Ok(resolved)
    }

    /// The pens, lightest ink first (stable among equals): the order a
    /// separation ([`ColourMode::Separate`]) draws and plots its layers in.
    pub(crate) fn pens_light_to_dark(&self) -> Vec<PenSpec> {
        let mut pens = self.pens.clone();
        let light = |pen: &PenSpec| crate::separate::luminance(crate::separate::ink_of(&pen.color));
        pens.sort_by(|a, b| light(b).total_cmp(&light(a)));
        pens
    }

    /// The smoothing, for a layout of `mm_per_px` millimetres per working
    /// pixel (the default tolerance of `fit` is one working pixel).
    pub(crate) fn smoothing(&self, mm_per_px: f64) -> Smoothing {
        match self.smooth {
            Smooth::None => Smoothing::None,
            Smooth::CatmullRom => Smoothing::CatmullRom,
            Smooth::Fit => Smoothing::Fit {
                tolerance_mm: self.tolerance_mm.unwrap_or(mm_per_px),
            },
        }
    }

    /// The backbone of composite run `k`.
    pub fn algo_of_run(&self, k: usize) -> optimize::Algo {
        if self.algos.is_empty() {
            self.algo
        } else {
            self.algos[k % self.algos.len()]
        }
    }

    /// The pen of layer `k` on `layout`: the given pens in turn, else the
    /// default colours at `pen_width_px` (if given) or `pen_width_mm`.
    pub fn pen_of_layer(&self, k: usize, layout: &Layout) -> document::Pen {
        match self.pens.len() {
            0 => document::Pen {
                number: k as u32 + 1,
                color: document::DEFAULT_COLORS[k % document::DEFAULT_COLORS.len()].into(),
                width_mm: self
                    .pen_width_px
                    .map_or(self.pen_width_mm, |px| px * layout.mm_per_px()),
            },
            n => document::Pen {
                number: (k % n) as u32 + 1,
                color: self.pens[k % n].color.clone(),
                width_mm: self.pens[k % n].width_mm,
            },
        }
    }
}

/// The first key of `table` (dotted, `prefix` before it) holding nan or an
/// infinity.
fn non_finite_key(table: &toml::Table, prefix: &str) -> Option<String> {
    fn find(value: &toml::Value, key: &str) -> Option<String> {
        match value {
            toml::Value::Float(x) if !x.is_finite() => Some(key.to_string()),
            toml::Value::Table(t) => non_finite_key(t, key),
            toml::Value::Array(items) => items.iter().find_map(|v| find(v, key)),
            _ => None,
        }
    }
    table.iter().find_map(|(k, v)| {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        find(v, &key)
    })
}

/// `over`'s keys set into `base`, objects merged key by key (in JSON,
/// where an unset option is `null`, not missing as in TOML).
fn merge_json(base: &mut serde_json::Value, over: serde_json::Value) {
    match (base, over) {
        (serde_json::Value::Object(base), serde_json::Value::Object(over)) => {
            for (key, value) in over {
                match base.get_mut(&key) {
                    Some(inner) => merge_json(inner, value),
                    None => {
                        base.insert(key, value);
                    }
                }
            }
        }
        (base, over) => *base = over,
    }
}

/// Checks the target's settings (from flags, a preset, a library call or
/// an SVG's metadata alike), naming the setting and its range.
pub fn check_target_params(t: &TargetParams) -> Result<(), Error> {
    range(
        "--resolution",
        t.resolution as f64,
        8.0,
        MAX_RESOLUTION as f64,
    )?;
    range("--sigma", t.sigma, 0.0, MAX_SIGMA)?;
    if let Some(pens) = t.pixel_pens {
        range("target.pixel_pens", pens, 0.5, 100.0)?;
    }
    range("target.high_percentile", t.high_percentile, 0.01, 1.0)?;
    range("target.low_fraction", t.low_fraction, 0.0, 0.99)?;
    if let Some(peak) = t.peak {
        range("target.peak", peak, 0.001, 1.0)?;
    }
    range("target.contour_sigma", t.contour_sigma, 0.1, MAX_SIGMA)?;
    range("target.structure", t.structure, 0.0, 4.0)?;
    range("target.contour_spread", t.contour_spread, 0.0, MAX_SIGMA)?;
    // At 10 a contour loses ten times its surround: all but the most
    // isolated lines are gone, and draw says so if none is left.
    range("target.inhibition", t.inhibition, 0.0, 10.0)?;
    range("target.colour", t.colour, 0.0, 4.0)?;
    range("target.ground", t.ground, 0.0, 10.0)?;
    // The ground prior works through the surround inhibition of the
    // contour target; without it the setting would do nothing.
    if t.ground > 0.0 && (t.inhibition == 0.0 || t.edges != crate::target::Edges::Contours) {
        return Err(Error::usage(format!(
            "target.ground {} needs the contour target's surround inhibition: set target.inhibition above 0 (and edges = \"contours\"), or leave ground at 0",
            t.ground
        )));
    }
    if let Some(tone) = &t.tone {
        range("target.tone.darkness", tone.darkness, 0.01, 1.0)?;
        range("target.tone.white", tone.white, 0.01, 1.0)?;
        range("target.tone.black", tone.black, 0.0, tone.white - 0.01)?;
        range("target.tone.gamma", tone.gamma, 0.1, 10.0)?;
        range("target.tone.halo", tone.halo, 0.0, 1.0)?;
        range("--density", tone.density, 0.05, 4.0)?;
        range("target.tone.levels", tone.levels as f64, 0.0, 64.0)?;
        range("target.tone.ground", tone.ground, 0.0, 1.0)?;
    }
    Ok(())
}

fn range(flag: &str, value: f64, lo: f64, hi: f64) -> Result<(), Error> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(Error::usage(format!(
            "{flag} {} is out of range: use a value from {lo} to {hi}",
            short(value)
        )))
    }
}

/// `value` as a person reads it in one line: in full when it is of a
/// usual size, else as `1e300` (in full, 1e300 is 301 digits).
fn short(value: f64) -> String {
    let magnitude = value.abs();
    if value == 0.0 || !value.is_finite() || (1e-4..1e9).contains(&magnitude) {
        value.to_string()
    } else {
        format!("{value:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tone style's raster and points for a 3:2 photo on `page`.
    fn resolved_on(page: PageSize, config: Config) -> Config {
        Config {
            page: Some(page),
            ..config
        }
        .at_working_resolution((4500, 3000))
        .unwrap()
    }

    #[test]
    fn the_tone_styles_detail_grows_with_a_page_larger_than_a4() {
        for small in [PageSize::A4, PageSize::Letter, PageSize::A5] {
            let on_small = resolved_on(small, Config::tone());
            assert_eq!(
                (on_small.target.resolution, on_small.points),
                (384, 4000),
                "{small:?}"
            );
        }
        let a3 = resolved_on(PageSize::A3, Config::tone());
        // 400 mm inside A3's margins at 2.41 widths of a 0.3 mm pen.
        assert_eq!(a3.target.resolution, 553);
        let grow: f64 = 553.0 / 384.0;
        assert_eq!(a3.points, (4000.0 * grow * grow).round() as usize);
        // The contours found as large in mm as on A4.
        assert_eq!(a3.target.contour_sigma, 1.5 * grow);
        assert_eq!(a3.target.contour_spread, 0.65 * grow);
        // Resolved, it is what the metadata records: resolving it again
        // (a recorded drawing redrawn) changes nothing.
        assert_eq!(
            a3.at_working_resolution((4500, 3000)).unwrap(),
            a3,
            "resolving twice"
        );
    }

    #[test]
    fn the_other_styles_do_not_grow() {
        for style in [Config::contour(), Config::paper()] {
            let a3 = resolved_on(PageSize::A3, style.clone());
            assert_eq!(
                (a3.target.resolution, a3.points),
                (style.target.resolution, style.points)
            );
        }
    }
}
