//! scribgen turns a photograph into scribble art for pen plotters, after
//! *ScribGen: Generating Scribble Art Through Metaheuristics* (Debnath,
//! Tiwari, Raman; SIGGRAPH Asia 2024 Art Papers).
//!
//! The pipeline reads top to bottom:
//! 1. [`target`]: the Laplacian-of-Gaussian edge map says where ink is wanted;
//! 2. [`canvas`]: accumulated ink and the exact running error, with
//!    O(segment) scoring of candidate strokes;
//! 3. [`optimize`]: a metaheuristic backbone proposes points, the progressive
//!    driver adds the best one per generation;
//! 4. [`compose`]: one run (continuous) or several (composite), each a pen;
//! 5. [`scribble`]: the point sequences become a [`document`] of pen layers on
//!    a page in mm ([`layout`], smoothing, joining, ordering in [`vector`]);
//! 6. [`output`]: writers for SVG, PNG, HPGL and G-code;
//! 7. [`metrics`], [`raster`] and [`eval`]: what was written, rendered back
//!    and measured.
//!
//! ```
//! let image = image::DynamicImage::ImageLuma8(image::GrayImage::from_fn(64, 64, |x, y| {
//!     image::Luma([if (16..48).contains(&x) && (16..48).contains(&y) { 0 } else { 255 }])
//! }));
//! let config = scribgen::Config { points: 200, ..Default::default() };
//! let drawing = scribgen::draw(&image, &config, &mut |_| {}).unwrap();
//! assert_eq!(drawing.point_count(), 200);
//! let svg = scribgen::output::svg::to_svg(&drawing.document);
//! assert!(svg.contains("inkscape:groupmode=\"layer\""));
//! ```

pub mod baseline;
pub mod batch;
pub mod budget;
pub mod canvas;
pub mod cli;
pub mod compare;
pub mod compose;
pub mod document;
mod error;
pub mod eval;
pub mod hpgl_reader;
pub mod input;
pub mod layout;
pub mod limits;
pub mod metrics;
pub mod optimize;
pub mod output;
pub mod profile;
pub mod raster;
pub mod scribble;
pub mod svg_reader;
pub mod target;
pub mod vector;

pub use error::{Error, ErrorKind};

use compose::{Common, CompositeMode, RunSpec};
use document::{Document, PenSpec};
use layout::{Layout, Orientation, PageSize};
use optimize::{BackboneParams, GenerationStats, Grow, RunResult};
use target::{Target, TargetParams};
use vector::smooth::Smoothing;

/// Everything that decides a drawing. Same config and image → same drawing,
/// byte for byte, on any number of threads: the seed covers the backbones'
/// initial populations and every random choice of their updates, the
/// immigrants, and (derived per run) each composite run.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    pub target: TargetParams,
    /// Backbone name, one of [`optimize::backbone_names`].
    pub algo: String,
    /// Backbones of the composite runs, used in turn; empty = `algo` for all.
    pub algos: Vec<String>,
    pub backbone: BackboneParams,
    /// Generations, and so points of the scribble (shared by composite runs).
    pub points: usize,
    /// Pen width in working pixels, used when no `pens` are given.
    pub pen_width_px: f64,
    pub grow: Grow,
    /// Lookahead weight (see [`optimize::ProgressiveParams::lookahead`]).
    pub lookahead: f64,
    /// Fraction of the population replaced by random immigrants each
    /// generation (see [`optimize::ProgressiveParams::immigrants`]).
    pub immigrants: f64,
    /// Seed of the run's random generator.
    pub seed: u64,
    /// Runs of a composite (1 = continuous generation); each is a pen layer.
    pub composite: usize,
    pub composite_mode: CompositeMode,
    /// Page: `a4`, `a3`, `a5`, `letter`, `tabloid`, `WxHmm` or `image`.
    pub page: String,
    /// `portrait`, `landscape` or `auto`.
    pub orientation: String,
    pub margin_mm: f64,
    /// Pens (colour, width in mm) the layers take in turn; empty = default
    /// colours at `pen_width_px`.
    pub pens: Vec<PenSpec>,
    /// `none`, `catmull-rom` or `fit`.
    pub smooth: String,
    /// Tolerance of the `fit` smoothing, mm; `None`: one working pixel on
    /// the page (the resolution the optimiser drew at; measured on default
    /// runs: 48–56 % fewer curves than Catmull-Rom, edge F1 within 0.02).
    pub tolerance_mm: Option<f64>,
    /// Strokes longer than this become pen-up moves (the optimiser knows
    /// they lay no ink), mm.
    pub max_jump_mm: Option<f64>,
    /// Break strokes after this much drawn length (ink refills), mm.
    pub split_dist_mm: Option<f64>,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            target: TargetParams::default(),
            algo: "ga".into(),
            algos: Vec::new(),
            backbone: BackboneParams::default(),
            points: 2000,
            pen_width_px: 1.0,
            grow: Grow::Append,
            lookahead: 0.1,
            immigrants: 0.3,
            seed: 1,
            composite: 1,
            composite_mode: CompositeMode::Independent,
            page: "image".into(),
            orientation: "auto".into(),
            margin_mm: layout::DEFAULT_MARGIN_MM,
            pens: Vec::new(),
            smooth: "none".into(),
            tolerance_mm: None,
            max_jump_mm: None,
            split_dist_mm: None,
        }
    }
}

/// Largest accepted values, so that memory and time stay bounded.
pub const MAX_POINTS: usize = 50_000;
pub const MAX_POPULATION: usize = 10_000;
pub const MAX_RESOLUTION: u32 = 4096;
/// Largest `points × population`: the candidate evaluations of one run.
pub const MAX_EVALUATIONS: usize = 50_000_000;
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

impl Config {
    /// Checks every value, with a message naming the flag and the valid range.
    pub fn validate(&self) -> Result<(), Error> {
        range("--points", self.points as f64, 1.0, MAX_POINTS as f64)?;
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
        range("--pen-width", self.pen_width_px, 0.05, MAX_PEN_WIDTH_PX)?;
        range("--lookahead", self.lookahead, 0.0, 100.0)?;
        range("--immigrants", self.immigrants, 0.0, 1.0)?;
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
        for algo in std::iter::once(&self.algo).chain(&self.algos) {
            if optimize::backbone(algo, &self.backbone).is_none() {
                return Err(Error::usage(format!(
                    "unknown backbone '{algo}': choose one of {}",
                    optimize::backbone_names().join(", ")
                )));
            }
        }
        if self.pens.len() > MAX_PENS {
            return Err(Error::usage(format!(
                "{} pens given: use at most {MAX_PENS}",
                self.pens.len()
            )));
        }
        for pen in &self.pens {
            pen.check()?;
        }
        if let PageSize::Custom {
            width_mm,
            height_mm,
        } = self.page_size()?
        {
            for side in [width_mm, height_mm] {
                range("--page (side in mm)", side, 1.0, MAX_PAGE_MM)?;
            }
        }
        self.orientation()?;
        // Only the name is checked here; the tolerance needs the layout.
        self.smoothing(1.0)?;
        Ok(())
    }

    /// Reads a preset: TOML with any of this struct's fields (the rest keep
    /// their defaults). Unknown keys are refused, so a typo is not ignored.
    ///
    /// ```
    /// let preset = std::env::temp_dir().join("scribgen-doc-preset.toml");
    /// std::fs::write(&preset, "points = 500\ncomposite = 2\npage = \"a4\"\n").unwrap();
    /// let config = scribgen::Config::from_file(&preset).unwrap();
    /// assert_eq!((config.points, config.composite, config.page.as_str()), (500, 2, "a4"));
    /// assert_eq!(config.seed, scribgen::Config::default().seed);
    /// ```
    pub fn from_file(path: &std::path::Path) -> Result<Self, Error> {
        let text = limits::read_text(
            path,
            limits::MAX_CONFIG_BYTES,
            &format!("--config '{}'", path.display()),
        )?;
        toml::from_str(&text).map_err(|e| {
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

    pub fn page_size(&self) -> Result<PageSize, Error> {
        self.page.parse()
    }

    pub fn orientation(&self) -> Result<Orientation, Error> {
        self.orientation.parse()
    }

    /// The smoothing, for a layout of `mm_per_px` millimetres per working
    /// pixel (the default tolerance of `fit` is one working pixel).
    pub fn smoothing(&self, mm_per_px: f64) -> Result<Smoothing, Error> {
        match self.smooth.to_ascii_lowercase().as_str() {
            "none" => Ok(Smoothing::None),
            "catmull-rom" => Ok(Smoothing::CatmullRom),
            "fit" => Ok(Smoothing::Fit {
                tolerance_mm: self.tolerance_mm.unwrap_or(mm_per_px),
            }),
            other => Err(Error::usage(format!(
                "unknown --smooth '{other}': use none, catmull-rom or fit"
            ))),
        }
    }

    /// The backbone of composite run `k`.
    pub fn algo_of_run(&self, k: usize) -> &str {
        if self.algos.is_empty() {
            &self.algo
        } else {
            &self.algos[k % self.algos.len()]
        }
    }

    /// The pen of layer `k` on `layout`: the given pens in turn, else the
    /// default colours at `pen_width_px`.
    pub fn pen_of_layer(&self, k: usize, layout: &Layout) -> document::Pen {
        match self.pens.len() {
            0 => document::Pen {
                number: k as u32 + 1,
                color: document::DEFAULT_COLORS[k % document::DEFAULT_COLORS.len()].into(),
                width_mm: self.pen_width_px * layout.mm_per_px(),
            },
            n => document::Pen {
                number: (k % n) as u32 + 1,
                color: self.pens[k % n].color.clone(),
                width_mm: self.pens[k % n].width_mm,
            },
        }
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
    range("target.high_percentile", t.high_percentile, 0.01, 1.0)?;
    range("target.low_fraction", t.low_fraction, 0.0, 0.99)
}

fn range(flag: &str, value: f64, lo: f64, hi: f64) -> Result<(), Error> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(Error::usage(format!(
            "{flag} {value} is out of range: use a value from {lo} to {hi}"
        )))
    }
}

/// A finished drawing: the target it was made for, the optimiser's runs, the
/// ink they laid and the document to write.
#[derive(Clone, Debug)]
pub struct Drawing {
    pub target: Target,
    pub layout: Layout,
    /// One run per pen layer (one for continuous generation).
    pub runs: Vec<RunResult>,
    /// The optimiser's own canvas darkness (all layers), working raster.
    pub darkness: Vec<f32>,
    /// Quality of the optimiser's canvas (the polylines it scored).
    pub quality: metrics::Quality,
    /// Quality of the smoothed document as resvg renders it, when smoothed.
    pub smoothed_quality: Option<metrics::Quality>,
    pub document: Document,
}

impl Drawing {
    /// Points of all runs.
    pub fn point_count(&self) -> usize {
        self.runs.iter().map(|r| r.points.len()).sum()
    }

    /// Per-generation statistics of all runs, generations counted across runs.
    pub fn stats(&self) -> Vec<GenerationStats> {
        let mut offset = 0;
        let mut out = Vec::new();
        for run in &self.runs {
            out.extend(run.stats.iter().map(|s| GenerationStats {
                generation: s.generation + offset,
                ..s.clone()
            }));
            offset += run.stats.len();
        }
        out
    }

    /// Candidate evaluations of all runs.
    pub fn evaluations(&self) -> u64 {
        self.runs
            .iter()
            .filter_map(|r| r.stats.last())
            .map(|s| s.evaluations)
            .sum()
    }
}

/// On the `image` page one working pixel is one millimetre.
pub const IMAGE_PAGE_MM_PER_PX: f64 = 1.0;

/// Turns `image` into a scribble. `progress` sees every generation.
pub fn draw(
    image: &image::DynamicImage,
    config: &Config,
    progress: &mut dyn FnMut(&GenerationStats),
) -> Result<Drawing, Error> {
    config.validate()?;
    let target = Target::from_image(image, &config.target);
    if target.is_blank() {
        return Err(Error::runtime(
            "nothing to draw: the image has no edges (it is flat or fully transparent)",
        ));
    }
    let layout = Layout::fit(
        target.width() as u32,
        target.height() as u32,
        config.page_size()?,
        config.orientation()?,
        config.margin_mm,
    )?;
    let specs = run_specs(config, &layout);
    if let Some(k) = (0..specs.len()).find(|&k| 2.0 * specs[k].pen_radius > MAX_PEN_WIDTH_PX) {
        let pen = config.pen_of_layer(k, &layout);
        return Err(Error::usage(format!(
            "the pen '{}:{}' is {:.0} working pixels wide on this page, more than the {MAX_PEN_WIDTH_PX} allowed: use a thinner pen, a larger page or a lower --resolution",
            pen.color,
            pen.width_mm,
            2.0 * specs[k].pen_radius
        )));
    }
    let common = Common {
        backbone: config.backbone.clone(),
        grow: config.grow,
        lookahead: config.lookahead,
        immigrants: (config.immigrants * config.backbone.population as f64).round() as usize,
        max_jump: config.max_jump_mm.map(|mm| mm / layout.mm_per_px()),
    };
    let composition = compose::compose(&target, &specs, config.composite_mode, &common, progress)?;
    let darkness = composition.canvas.darkness();
    let mut document = scribble::document(&composition.runs, &layout, config, &specs)?;
    let smoothed = config.smoothing(layout.mm_per_px())? != Smoothing::None;
    // The optimiser's own drawing and the smoothed one as resvg renders it
    // are scored independently, so on two threads at once.
    let (quality, smoothed_quality) = rayon::join(
        || metrics::quality(&target, &darkness),
        || -> Result<Option<metrics::Quality>, Error> {
            if !smoothed {
                return Ok(None);
            }
            let svg = output::svg::to_svg(&document);
            let rendered = raster::svg_darkness(
                &svg,
                target.width() as u32,
                target.height() as u32,
                layout.frame(),
            )?;
            Ok(Some(metrics::quality(&target, &rendered)))
        },
    );
    let smoothed_quality = smoothed_quality?;
    document.metadata = scribble::metadata(
        config,
        &target,
        &layout,
        &quality,
        smoothed_quality.as_ref(),
        &document,
    );
    Ok(Drawing {
        target,
        layout,
        runs: composition.runs,
        darkness,
        quality,
        smoothed_quality,
        document,
    })
}

/// The runs of `config`: `points` shared out over `composite` runs (the
/// first ones take the remainder), each with its backbone, pen and seed.
pub fn run_specs(config: &Config, layout: &Layout) -> Vec<RunSpec> {
    let k = config.composite.max(1);
    (0..k)
        .map(|i| RunSpec {
            algo: config.algo_of_run(i).to_string(),
            points: config.points / k + usize::from(i < config.points % k),
            pen_radius: layout.pen_width_px(config.pen_of_layer(i, layout).width_mm) / 2.0,
            seed: if k == 1 {
                config.seed
            } else {
                compose::derive_seed(config.seed, i)
            },
        })
        .collect()
}
