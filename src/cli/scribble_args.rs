//! The flags that decide a drawing: everything in [`Config`], shared by
//! `draw`, `batch`, `compare` and (the raster and the page) `eval`.
//!
//! Each flag is typed (clap parses it with the setting's own `FromStr`, so
//! a bad value is refused with the setting's message before anything runs)
//! and serialises under its setting's key in [`Config`]: the flags given
//! are laid over the style or the preset by the same merge a preset is laid
//! over a style with (`Config::merged`), and a new setting needs its flag
//! here and nothing else. The raster's and the page's flags, which `eval`
//! shares, are set by their own `apply`.

use crate::compose::CompositeMode;
use crate::document::PenSpec;
use crate::layout::{Orientation, PageSize};
use crate::optimize::{Algo, Grow};
use crate::separate::ColourMode;
use crate::target::TargetParams;
use crate::vector::smooth::Smooth;
use crate::{Config, Error, Style};
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;

/// The flags that decide a drawing, each overriding the style's or the
/// preset's value when given. Serialised, a flag not given is `null`, and
/// the merge leaves its setting alone.
#[derive(Args, Debug, Clone, Default, Serialize)]
pub struct ScribbleArgs {
    /// Drawing style: tone (light and dark by the spacing of a meandering
    /// line, the features drawn over it), contour (outlines only: a thin
    /// pen tracing the subject's contours) or paper (the paper's rule: a
    /// mesh of short strokes) [default: tone]. Every other setting
    /// defaults to the style's.
    #[arg(long, value_enum)]
    #[serde(skip)]
    pub style: Option<Style>,
    /// Lighter or denser shading (the tone style), 0.05 to 4 (2 = twice the
    /// share of paper under ink in the mid-tones, at most solid; the
    /// meander's line grows about as the square root) [default: 1].
    #[arg(long, value_parser = finite)]
    #[serde(skip)]
    pub density: Option<f64>,
    /// A preset: a TOML file with any draw settings (see examples/presets);
    /// flags given on the command line win.
    #[arg(long)]
    #[serde(skip)]
    pub config: Option<PathBuf>,
    /// Metaheuristic backbone: ga, de, pso, gsa, hho or random [default: ga].
    #[arg(long)]
    pub algo: Option<Algo>,
    /// Generations, and so points of the scribble (shared by composite
    /// runs) [default: 4000 for the features, over the shading's meander,
    /// more on a page larger than A4, where the raster grows; given, they
    /// are drawn on the raster of --resolution; contour and paper: 2000].
    #[arg(long)]
    pub points: Option<usize>,
    /// Seed of the random generator; same seed, same drawing [default: 1].
    #[arg(long)]
    pub seed: Option<u64>,
    /// The working raster: --resolution and --sigma (shared with `eval`,
    /// and so applied by their own `RasterArgs::apply`).
    #[command(flatten)]
    #[serde(skip)]
    pub raster: RasterArgs,
    /// Pen width in working pixels (it scales with --resolution), instead
    /// of the style's pen when --pens is not given [default: a 0.3 mm pen;
    /// paper style: 0.25 mm]; --pens gives widths in mm.
    #[arg(long, value_parser = finite)]
    #[serde(rename = "pen_width_px")]
    pub pen_width: Option<f64>,
    /// Pens as colour:width_mm, taken by the layers in turn, e.g. "black:0.3,#c02020:0.5".
    #[arg(long)]
    pub pens: Option<Pens>,
    /// How a new point joins the path [default: append; paper: insert].
    #[arg(long, value_enum)]
    pub grow: Option<Grow>,
    /// Weight of the lookahead: how much a candidate is worth for the unmet
    /// demand it moves the line towards; 0 = pure greedy [default: 0.1;
    /// paper: 0].
    #[arg(long, value_parser = finite)]
    pub lookahead: Option<f64>,
    /// Fraction of the population replaced each generation by random
    /// immigrants, half near the drawing's end, half where ink is wanted
    /// [default: 0.3; paper: 0].
    #[arg(long, value_parser = finite)]
    pub immigrants: Option<f64>,
    /// Composite generation: K runs of points/K generations, one pen layer
    /// each [default: 1].
    #[arg(long)]
    pub composite: Option<usize>,
    /// Whether composite runs see each other's ink [default: independent].
    #[arg(long, value_enum)]
    pub composite_mode: Option<CompositeMode>,
    /// How the pens share the photo: mono (one drawing of its light and
    /// dark) or separate (its colours separated among 2 to 8 --pens, one
    /// layer each, plotted light to dark; the tone style) [default: mono].
    #[arg(long, value_enum)]
    pub colour: Option<ColourMode>,
    /// The page: --page, --orientation and --margin (shared with `eval`,
    /// and so applied by their own `PageArgs::apply`).
    #[command(flatten)]
    #[serde(skip)]
    pub page: PageArgs,
    /// Smoothing of the strokes: none, catmull-rom or fit (curves fitted
    /// through the points) [default: fit; paper: none].
    #[arg(long)]
    pub smooth: Option<Smooth>,
    /// Tolerance of --smooth fit, mm [default: one working pixel on the page].
    #[arg(long, value_parser = finite)]
    #[serde(rename = "tolerance_mm")]
    pub tolerance: Option<f64>,
    /// Strokes longer than this become pen-up moves (laying no ink), mm
    /// [default: 12; paper: none]; 0 = never lift the pen.
    #[arg(long, value_parser = finite)]
    #[serde(skip)]
    pub max_jump: Option<f64>,
    /// Break strokes after this much drawn length (ink refills), mm.
    #[arg(long, value_parser = finite)]
    #[serde(rename = "split_dist_mm")]
    pub split_dist: Option<f64>,
    /// The backbone's population and ScribGA's own settings.
    #[command(flatten)]
    pub backbone: BackboneArgs,
}

/// The backbone's flags, under `backbone` in [`Config`].
#[derive(Args, Debug, Clone, Default, Serialize)]
pub struct BackboneArgs {
    /// Population size of the backbone [default: 100].
    #[arg(long)]
    pub population: Option<usize>,
    /// ScribGA's settings.
    #[command(flatten)]
    pub ga: GaArgs,
}

/// ScribGA's flags, under `backbone.ga` in [`Config`].
#[derive(Args, Debug, Clone, Default, Serialize)]
pub struct GaArgs {
    /// ScribGA: probability that a child blends its parents [default: 0.9].
    #[arg(long, value_parser = finite)]
    pub crossover_rate: Option<f64>,
    /// ScribGA: probability that a child is mutated [default: 0.3].
    #[arg(long, value_parser = finite)]
    pub mutation_rate: Option<f64>,
    /// ScribGA: mutation step as a fraction of the long side [default:
    /// 0.02; paper: 0.4].
    #[arg(long, value_parser = finite)]
    pub mutation_scale: Option<f64>,
    /// ScribGA: individuals carried unchanged into the next generation
    /// [default: 2].
    #[arg(long)]
    pub elite: Option<usize>,
}

/// `--pens`: colour:width_mm pens, in turn ([`PenSpec::parse_list`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Pens(pub Vec<PenSpec>);

impl std::str::FromStr for Pens {
    type Err = Error;

    fn from_str(text: &str) -> Result<Self, Error> {
        PenSpec::parse_list(text).map(Pens)
    }
}

/// A number flag: any finite number (the range is the setting's own check,
/// [`Config::validate`]). Not infinity or NaN, which would not survive the
/// merge (JSON has neither).
fn finite(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(value) if value.is_finite() => Ok(value),
        Ok(_) => Err("not a finite number: give one in the setting's range".into()),
        Err(e) => Err(e.to_string()),
    }
}

/// `value` without its `null`s: the flags not given.
fn given(value: serde_json::Value) -> serde_json::Value {
    match value {
        serde_json::Value::Object(map) => map
            .into_iter()
            .filter(|(_, v)| !v.is_null())
            .map(|(k, v)| (k, given(v)))
            .collect(),
        other => other,
    }
}

impl ScribbleArgs {
    /// The configuration these flags describe: the `--config` preset (its
    /// `style` key, or `--style`, gives the defaults of the keys it leaves
    /// out), else `--style`'s defaults, with every flag given on top.
    /// `paper_page` is the page when neither sets one (a plotter paper's
    /// size), `algos` the backbones of composite runs (`draw --algos`).
    pub fn config(&self, paper_page: Option<PageSize>, algos: &[Algo]) -> Result<Config, Error> {
        let base = match &self.config {
            Some(path) => Config::from_file(path, self.style)?,
            None => Config::for_style(self.style.unwrap_or_default()),
        };
        let mut flags = given(serde_json::to_value(self).expect("flags serialise"));
        match self.max_jump {
            // 0 on the command line: never lift the pen.
            Some(0.0) => flags["max_jump_mm"] = serde_json::Value::Null,
            Some(jump) => flags["max_jump_mm"] = jump.into(),
            None => {}
        }
        if !algos.is_empty() {
            flags["algos"] = serde_json::to_value(algos).expect("backbones serialise");
        }
        let mut config = base
            .merged(flags)
            .map_err(|e| Error::usage(format!("the flags do not make settings: {e}")))?;
        if self.points.is_some() {
            // Given, they are the points drawn on any page, on the raster
            // of `resolution` (the features do not grow with the page).
            config.target.pixel_pens = None;
        }
        self.raster.apply(&mut config.target);
        self.page.apply(&mut config, paper_page);
        if let Some(density) = self.density {
            let Some(tone) = config.target.tone.as_mut() else {
                return Err(Error::usage(
                    "--density sets the tone style's shading: add --style tone",
                ));
            };
            tone.density = density;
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
    /// [default: 384, growing on a page larger than A4 to keep a pixel at
    /// most 2.41 pen widths; contour and paper: 256; eval: an SVG from draw,
    /// and an HP-GL file with its FILE.scribgen.json, record their own].
    #[arg(long)]
    pub resolution: Option<u32>,
    /// Gaussian blur of the LoG the measures use (and the paper style's
    /// target), working pixels [default: 1; eval: recorded like
    /// --resolution].
    #[arg(long, value_parser = finite)]
    pub sigma: Option<f64>,
}

impl RasterArgs {
    /// Sets the flags given on `target`.
    pub fn apply(&self, target: &mut TargetParams) {
        if let Some(resolution) = self.resolution {
            // Given, it wins over a raster that follows the page and pen.
            target.resolution = resolution;
            target.pixel_pens = None;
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
    /// aspect, 256 mm on its long side, at any --resolution, the ink to
    /// its edge) [default: a4, turned to the photo, inside the margin;
    /// with a plotter, the plotter paper's size].
    #[arg(long)]
    pub page: Option<PageSize>,
    /// portrait, landscape or auto (the image's own) [default: auto].
    #[arg(long)]
    pub orientation: Option<Orientation>,
    /// Margin around the drawing on a paper page, mm; with a plotter the
    /// drawing also stays inside the paper's plottable area [default: 10].
    #[arg(long, value_parser = finite)]
    pub margin: Option<f64>,
}

impl PageArgs {
    /// Sets the flags given on `config`. `paper_page` is the page when
    /// `--page` is not given and `config` has none of its own (a plotter
    /// paper's size).
    pub fn apply(&self, config: &mut Config, paper_page: Option<PageSize>) {
        match (self.page, paper_page) {
            (Some(page), _) => config.page = Some(page),
            // A plotter's paper, unless the preset chose a page.
            (None, Some(paper)) if config.page.is_none() => config.page = Some(paper),
            _ => {}
        }
        if let Some(orientation) = self.orientation {
            config.orientation = orientation;
        }
        if let Some(margin) = self.margin {
            config.margin_mm = margin;
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{CommandFactory, Parser};

    #[derive(Parser)]
    struct Flags {
        #[command(flatten)]
        scribble: ScribbleArgs,
    }

    /// Every flag with a value other than the default's, and the key of the
    /// setting it must land on.
    const EVERY_FLAG: &[(&str, &str, &str)] = &[
        ("--algo", "de", "/algo"),
        ("--points", "300", "/points"),
        ("--seed", "7", "/seed"),
        ("--resolution", "128", "/target/resolution"),
        ("--sigma", "1.5", "/target/sigma"),
        ("--pen-width", "1.5", "/pen_width_px"),
        ("--pens", "red:0.5,blue:0.4", "/pens/0/width_mm"),
        ("--grow", "insert", "/grow"),
        ("--lookahead", "0.2", "/lookahead"),
        ("--immigrants", "0.1", "/immigrants"),
        ("--composite", "2", "/composite"),
        ("--composite-mode", "shared", "/composite_mode"),
        ("--colour", "separate", "/colour"),
        ("--page", "a4", "/page"),
        ("--orientation", "landscape", "/orientation"),
        ("--margin", "5", "/margin_mm"),
        ("--smooth", "catmull-rom", "/smooth"),
        ("--tolerance", "0.1", "/tolerance_mm"),
        ("--max-jump", "20", "/max_jump_mm"),
        ("--split-dist", "100", "/split_dist_mm"),
        ("--population", "50", "/backbone/population"),
        ("--crossover-rate", "0.5", "/backbone/ga/crossover_rate"),
        ("--mutation-rate", "0.4", "/backbone/ga/mutation_rate"),
        ("--mutation-scale", "0.05", "/backbone/ga/mutation_scale"),
        ("--elite", "3", "/backbone/ga/elite"),
    ];

    fn config_of(args: &[&str]) -> serde_json::Value {
        let flags = Flags::try_parse_from(std::iter::once("scribgen").chain(args.iter().copied()))
            .expect("flags parse");
        let config = flags
            .scribble
            .config(None, &[])
            .expect("flags make settings");
        serde_json::to_value(config).expect("a config serialises")
    }

    #[test]
    fn every_flag_lands_on_its_setting() {
        let defaults = serde_json::to_value(Config::default()).unwrap();
        let args: Vec<&str> = EVERY_FLAG.iter().flat_map(|&(f, v, _)| [f, v]).collect();
        let config = config_of(&args);
        for &(flag, value, key) in EVERY_FLAG {
            assert_ne!(
                config.pointer(key),
                defaults.pointer(key),
                "{flag} {value} sets {key}"
            );
            // Alone, the flag changes its setting and nothing else (a
            // separation needs its pens).
            let alone = match flag {
                "--colour" => config_of(&[flag, value, "--pens", "red:0.5,blue:0.4"]),
                _ => config_of(&[flag, value]),
            };
            let mut expected = defaults.clone();
            match flag {
                // The list grows from none to one pen; the page, left out
                // by default, is given.
                "--pens" => expected["pens"] = alone["pens"].clone(),
                // Left out in the default mode.
                "--colour" => {
                    expected["pens"] = alone["pens"].clone();
                    expected["colour"] = alone["colour"].clone();
                }
                "--page" => expected["page"] = alone["page"].clone(),
                // Given, they pin the points and the raster on any page.
                "--points" | "--resolution" => {
                    *expected.pointer_mut(key).unwrap() = alone.pointer(key).unwrap().clone();
                    expected["target"]
                        .as_object_mut()
                        .unwrap()
                        .remove("pixel_pens");
                }
                _ => {
                    *expected.pointer_mut(key).expect("a setting's key") =
                        alone.pointer(key).unwrap().clone()
                }
            }
            assert_eq!(alone, expected, "{flag} {value} sets only {key}");
        }
        // Every flag of the struct is in the table (--style and --config
        // choose the base, they set no one key; --density is the tone
        // style's, below).
        let named = Flags::command()
            .get_arguments()
            .filter_map(|a| a.get_long())
            .filter(|&long| !matches!(long, "style" | "config" | "help" | "density"))
            .count();
        assert_eq!(named, EVERY_FLAG.len(), "a flag missing from EVERY_FLAG");
    }

    #[test]
    fn density_sets_the_tone_and_needs_the_tone_style() {
        let tone = config_of(&["--density", "2"]);
        assert_eq!(tone["target"]["tone"]["density"], 2.0);
        let flags =
            Flags::try_parse_from(["scribgen", "--style", "contour", "--density", "2"]).unwrap();
        let refused = flags.scribble.config(None, &[]).unwrap_err();
        assert!(refused.message.contains("--style tone"), "{refused}");
    }

    #[test]
    fn given_points_are_drawn_on_any_page() {
        assert_eq!(config_of(&[])["target"]["pixel_pens"], 2.41);
        let given = config_of(&["--points", "4000"]);
        assert!(given["target"].get("pixel_pens").is_none(), "{given}");
    }

    #[test]
    fn an_explicit_resolution_wins_over_the_raster_that_follows_the_pen() {
        let preset =
            std::env::temp_dir().join(format!("scribgen-pixel-pens-{}.toml", std::process::id()));
        std::fs::write(&preset, "[target]\npixel_pens = 2.0\n").unwrap();
        let given = config_of(&["--config", preset.to_str().unwrap(), "--resolution", "300"]);
        std::fs::remove_file(&preset).unwrap();
        assert_eq!(given["target"]["resolution"], 300);
        assert!(given["target"].get("pixel_pens").is_none());
    }

    #[test]
    fn max_jump_zero_never_lifts_the_pen() {
        assert!(config_of(&["--max-jump", "0"])["max_jump_mm"].is_null());
    }

    #[test]
    fn a_non_finite_number_is_refused_by_its_flag() {
        for value in ["NaN", "inf", "-inf"] {
            let refused = Flags::try_parse_from(["scribgen", "--lookahead", value]);
            assert!(refused.is_err(), "--lookahead {value}");
        }
    }
}
