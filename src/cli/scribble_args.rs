//! The flags that decide a drawing: everything in [`Config`], shared by
//! `draw` and `compare`.

use crate::compose::CompositeMode;
use crate::document::PenSpec;
use crate::layout::PageSize;
use crate::target::TargetParams;
use crate::{Config, Error, Style, optimize};
use clap::Args;
use std::path::PathBuf;

/// The flags that decide a drawing, each overriding the style's or the
/// preset's value when given.
#[derive(Args, Debug, Clone, Default)]
pub struct ScribbleArgs {
    /// Drawing style: contour (scribgen's: a thin pen tracing the subject's
    /// contours) or paper (the paper's rule: a mesh of short strokes)
    /// [default: contour]. Every other setting defaults to the style's.
    #[arg(long, value_enum)]
    pub style: Option<Style>,
    /// A preset: a TOML file with any draw settings (see examples/presets);
    /// flags given on the command line win.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Metaheuristic backbone: ga, de, pso, gsa, hho or random [default: ga].
    #[arg(long)]
    pub algo: Option<String>,
    /// Generations, and so points of the scribble (shared by composite
    /// runs) [default: 2000].
    #[arg(long)]
    pub points: Option<usize>,
    /// Population size of the backbone [default: 100].
    #[arg(long)]
    pub population: Option<usize>,
    /// Seed of the random generator; same seed, same drawing [default: 1].
    #[arg(long)]
    pub seed: Option<u64>,
    /// The working raster: --resolution and --sigma.
    #[command(flatten)]
    pub raster: RasterArgs,
    /// Pen width in working pixels (it scales with --resolution), instead
    /// of the style's pen when --pens is not given [default: a 0.3 mm pen;
    /// paper style: 0.25 mm]; --pens gives widths in mm.
    #[arg(long)]
    pub pen_width: Option<f64>,
    /// Pens as colour:width_mm, taken by the layers in turn, e.g. "black:0.3,#c02020:0.5".
    #[arg(long)]
    pub pens: Option<String>,
    /// How a new point joins the path [default: append; paper: insert].
    #[arg(long, value_enum)]
    pub grow: Option<optimize::Grow>,
    /// Weight of the lookahead: how much a candidate is worth for the unmet
    /// demand it moves the line towards; 0 = pure greedy [default: 0.1;
    /// paper: 0].
    #[arg(long)]
    pub lookahead: Option<f64>,
    /// Fraction of the population replaced each generation by random
    /// immigrants, half near the drawing's end, half where ink is wanted
    /// [default: 0.3; paper: 0].
    #[arg(long)]
    pub immigrants: Option<f64>,
    /// Composite generation: K runs of points/K generations, one pen layer
    /// each [default: 1].
    #[arg(long)]
    pub composite: Option<usize>,
    /// Whether composite runs see each other's ink [default: independent].
    #[arg(long, value_enum)]
    pub composite_mode: Option<CompositeMode>,
    /// The page: --page, --orientation and --margin.
    #[command(flatten)]
    pub page: PageArgs,
    /// Smoothing of the strokes: none, catmull-rom or fit [default: none].
    #[arg(long)]
    pub smooth: Option<String>,
    /// Tolerance of --smooth fit, mm [default: one working pixel on the page].
    #[arg(long)]
    pub tolerance: Option<f64>,
    /// Strokes longer than this become pen-up moves (laying no ink), mm
    /// [default: 12; paper: none]; 0 = never lift the pen.
    #[arg(long)]
    pub max_jump: Option<f64>,
    /// Break strokes after this much drawn length (ink refills), mm.
    #[arg(long)]
    pub split_dist: Option<f64>,
    /// ScribGA: probability that a child blends its parents [default: 0.9].
    #[arg(long)]
    pub crossover_rate: Option<f64>,
    /// ScribGA: probability that a child is mutated [default: 0.3].
    #[arg(long)]
    pub mutation_rate: Option<f64>,
    /// ScribGA: mutation step as a fraction of the long side [default:
    /// 0.02; paper: 0.15].
    #[arg(long)]
    pub mutation_scale: Option<f64>,
    /// ScribGA: individuals carried unchanged into the next generation
    /// [default: 2].
    #[arg(long)]
    pub elite: Option<usize>,
}

impl ScribbleArgs {
    /// The configuration these flags describe: the `--config` preset (its
    /// `style` key, or `--style`, gives the defaults of the keys it leaves
    /// out), else `--style`'s defaults, with every flag given on top.
    /// `paper_page` is the page when neither sets one (a plotter paper's
    /// size), `algos` the backbones of composite runs (`draw --algos`).
    pub fn config(&self, paper_page: Option<String>, algos: &[String]) -> Result<Config, Error> {
        let mut config = match &self.config {
            Some(path) => Config::from_file(path, self.style)?,
            None => Config::for_style(self.style.unwrap_or_default()),
        };
        fn set<T: Clone>(field: &mut T, flag: &Option<T>) {
            if let Some(value) = flag {
                *field = value.clone();
            }
        }
        if let Some(name) = &self.algo {
            config.algo = name.parse()?;
        }
        set(&mut config.points, &self.points);
        set(&mut config.backbone.population, &self.population);
        set(&mut config.seed, &self.seed);
        self.raster.apply(&mut config.target);
        if self.pen_width.is_some() {
            config.pen_width_px = self.pen_width;
        }
        if let Some(text) = &self.pens {
            config.pens = PenSpec::parse_list(text)?;
        }
        set(&mut config.grow, &self.grow);
        set(&mut config.lookahead, &self.lookahead);
        set(&mut config.immigrants, &self.immigrants);
        set(&mut config.composite, &self.composite);
        set(&mut config.composite_mode, &self.composite_mode);
        self.page.apply(&mut config, paper_page)?;
        if let Some(text) = &self.smooth {
            config.smooth = text.parse()?;
        }
        if self.tolerance.is_some() {
            config.tolerance_mm = self.tolerance;
        }
        match self.max_jump {
            Some(0.0) => config.max_jump_mm = None,
            Some(jump) => config.max_jump_mm = Some(jump),
            None => {}
        }
        if self.split_dist.is_some() {
            config.split_dist_mm = self.split_dist;
        }
        let ga = &mut config.backbone.ga;
        set(&mut ga.crossover_rate, &self.crossover_rate);
        set(&mut ga.mutation_rate, &self.mutation_rate);
        set(&mut ga.mutation_scale, &self.mutation_scale);
        set(&mut ga.elite, &self.elite);
        if !algos.is_empty() {
            config.algos = algos
                .iter()
                .map(|name| name.parse())
                .collect::<Result<_, _>>()?;
        }
        config.validate()?;
        Ok(config)
    }
}

/// The flags of the working raster, shared by `draw`, `batch`, `compare`
/// and `eval` (which needs the raster the drawing was made on).
#[derive(Args, Debug, Clone, Default)]
pub struct RasterArgs {
    /// Long side of the working raster, pixels: a computation setting; the
    /// page, the drawing's size and the pens in mm do not depend on it
    /// [default: 256; eval: an SVG from draw, and an HP-GL file with its
    /// FILE.scribgen.json, record their own].
    #[arg(long)]
    pub resolution: Option<u32>,
    /// Gaussian blur of the LoG the measures use (and the paper style's
    /// target), working pixels [default: 1; eval: recorded like
    /// --resolution].
    #[arg(long)]
    pub sigma: Option<f64>,
}

impl RasterArgs {
    /// Sets the flags given on `target`.
    pub fn apply(&self, target: &mut TargetParams) {
        if let Some(resolution) = self.resolution {
            target.resolution = resolution;
        }
        if let Some(sigma) = self.sigma {
            target.sigma = sigma;
        }
    }

    /// The flags given, by name.
    pub fn given(&self) -> impl Iterator<Item = &'static str> {
        [
            ("--resolution", self.resolution.is_some()),
            ("--sigma", self.sigma.is_some()),
        ]
        .into_iter()
        .filter_map(|(flag, given)| given.then_some(flag))
    }
}

/// The flags of the page, shared by `draw`, `batch`, `compare` and `eval`
/// (which needs the page the drawing was laid out on).
#[derive(Args, Debug, Clone, Default)]
pub struct PageArgs {
    /// Page: a4, a3, a5, letter, tabloid, WxHmm or image (the photo's
    /// aspect, 256 mm on its long side, at any --resolution) [default:
    /// image; with a plotter, the plotter paper's size].
    #[arg(long)]
    pub page: Option<String>,
    /// portrait, landscape or auto (the image's own) [default: auto].
    #[arg(long)]
    pub orientation: Option<String>,
    /// Margin around the drawing on a paper page, mm; with a plotter the
    /// drawing also stays inside the paper's plottable area [default: 10].
    #[arg(long)]
    pub margin: Option<f64>,
}

impl PageArgs {
    /// Sets the flags given on `config`. `paper_page` is the page when
    /// `--page` is not given and `config` has none of its own (a plotter
    /// paper's size).
    pub fn apply(&self, config: &mut Config, paper_page: Option<String>) -> Result<(), Error> {
        match (&self.page, paper_page) {
            (Some(page), _) => config.page = page.parse()?,
            // A plotter's paper, unless the preset chose a page.
            (None, Some(paper)) if config.page == PageSize::Image => config.page = paper.parse()?,
            _ => {}
        }
        if let Some(text) = &self.orientation {
            config.orientation = text.parse()?;
        }
        if let Some(margin) = self.margin {
            config.margin_mm = margin;
        }
        Ok(())
    }

    /// The flags given, by name.
    pub fn given(&self) -> impl Iterator<Item = &'static str> {
        [
            ("--page", self.page.is_some()),
            ("--orientation", self.orientation.is_some()),
            ("--margin", self.margin.is_some()),
        ]
        .into_iter()
        .filter_map(|(flag, given)| given.then_some(flag))
    }
}
