//! The flags that decide a drawing: everything in [`Config`], shared by
//! `draw` and `compare`.

use crate::compose::CompositeMode;
use crate::document::PenSpec;
use crate::{Config, Error, optimize};
use clap::Args;

#[derive(Args, Debug, Clone)]
pub struct ScribbleArgs {
    /// Metaheuristic backbone: ga, de, pso, gsa, hho or random.
    #[arg(long, default_value = "ga")]
    pub algo: String,
    /// Generations, and so points of the scribble (shared by composite runs).
    #[arg(long, default_value_t = 2000)]
    pub points: usize,
    /// Population size of the backbone.
    #[arg(long, default_value_t = 100)]
    pub population: usize,
    /// Seed of the random generator; same seed, same drawing.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Long side of the working raster, pixels: a computation setting; the
    /// page, the drawing's size and the pens in mm do not depend on it.
    #[arg(long, default_value_t = 256)]
    pub resolution: u32,
    /// Gaussian blur of the LoG target, working pixels.
    #[arg(long, default_value_t = 1.0)]
    pub sigma: f64,
    /// Pen width in working pixels, scaling with --resolution (when --pens
    /// is not given) [default: 1 mm on the page; --pens gives widths in mm].
    #[arg(long)]
    pub pen_width: Option<f64>,
    /// Pens as colour:width_mm, taken by the layers in turn, e.g. "black:0.3,#c02020:0.5".
    #[arg(long)]
    pub pens: Option<String>,
    /// How a new point joins the path.
    #[arg(long, value_enum, default_value_t = optimize::Grow::Append)]
    pub grow: optimize::Grow,
    /// Weight of the lookahead: how much a candidate is worth for the unmet
    /// demand it moves the line towards (0 = pure greedy).
    #[arg(long, default_value_t = Config::default().lookahead)]
    pub lookahead: f64,
    /// Fraction of the population replaced each generation by random
    /// immigrants, half near the drawing's end, half where ink is wanted.
    #[arg(long, default_value_t = Config::default().immigrants)]
    pub immigrants: f64,
    /// Composite generation: K runs of points/K generations, one pen layer each.
    #[arg(long, default_value_t = 1)]
    pub composite: usize,
    /// Whether composite runs see each other's ink.
    #[arg(long, value_enum, default_value_t = CompositeMode::Independent)]
    pub composite_mode: CompositeMode,
    /// Page: a4, a3, a5, letter, tabloid, WxHmm or image (the photo's
    /// aspect, 256 mm on its long side, at any --resolution) [default:
    /// image; with a plotter output, the plotter paper's size].
    #[arg(long)]
    pub page: Option<String>,
    /// portrait, landscape or auto (the image's own).
    #[arg(long, default_value = "auto")]
    pub orientation: String,
    /// Margin around the drawing on a paper page, mm; with a plotter the
    /// drawing also stays inside the paper's plottable area.
    #[arg(long, default_value_t = crate::layout::DEFAULT_MARGIN_MM)]
    pub margin: f64,
    /// Smoothing of the strokes: none, catmull-rom or fit.
    #[arg(long, default_value = "none")]
    pub smooth: String,
    /// Tolerance of --smooth fit, mm [default: one working pixel on the page].
    #[arg(long)]
    pub tolerance: Option<f64>,
    /// Strokes longer than this become pen-up moves (laying no ink), mm.
    #[arg(long)]
    pub max_jump: Option<f64>,
    /// Break strokes after this much drawn length (ink refills), mm.
    #[arg(long)]
    pub split_dist: Option<f64>,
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
    /// The configuration these flags describe; `paper_page` is the page to
    /// use when `--page` is not given (a plotter paper's size), `algos` the
    /// backbones of composite runs (`draw --algos`).
    pub fn config(&self, paper_page: Option<String>, algos: &[String]) -> Result<Config, Error> {
        let mut config = Config {
            algo: self.algo.clone(),
            algos: algos.to_vec(),
            points: self.points,
            pen_width_px: self.pen_width,
            grow: self.grow,
            lookahead: self.lookahead,
            immigrants: self.immigrants,
            seed: self.seed,
            composite: self.composite,
            composite_mode: self.composite_mode,
            page: self
                .page
                .clone()
                .or(paper_page)
                .unwrap_or_else(|| "image".into()),
            orientation: self.orientation.clone(),
            margin_mm: self.margin,
            pens: match &self.pens {
                Some(text) => PenSpec::parse_list(text)?,
                None => Vec::new(),
            },
            smooth: self.smooth.clone(),
            tolerance_mm: self.tolerance,
            max_jump_mm: self.max_jump,
            split_dist_mm: self.split_dist,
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
        config.validate()?;
        Ok(config)
    }
}

/// `preset` with every setting whose flag was typed (`given(id)`, the flag's
/// field name) taken from `flags`: a `--config` file under command-line
/// flags.
pub fn overlay(mut preset: Config, flags: Config, given: &dyn Fn(&str) -> bool) -> Config {
    macro_rules! take {
        ($($id:literal => $($field:ident).+;)*) => {
            $(if given($id) { preset.$($field).+ = flags.$($field).+.clone(); })*
        };
    }
    take! {
        "algo" => algo;
        "points" => points;
        "population" => backbone.population;
        "seed" => seed;
        "resolution" => target.resolution;
        "sigma" => target.sigma;
        "pen_width" => pen_width_px;
        "pens" => pens;
        "grow" => grow;
        "lookahead" => lookahead;
        "immigrants" => immigrants;
        "composite" => composite;
        "composite_mode" => composite_mode;
        "page" => page;
        "orientation" => orientation;
        "margin" => margin_mm;
        "smooth" => smooth;
        "tolerance" => tolerance_mm;
        "max_jump" => max_jump_mm;
        "split_dist" => split_dist_mm;
        "crossover_rate" => backbone.ga.crossover_rate;
        "mutation_rate" => backbone.ga.mutation_rate;
        "mutation_scale" => backbone.ga.mutation_scale;
        "elite" => backbone.ga.elite;
        "algos" => algos;
    }
    preset
}
