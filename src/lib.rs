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
//! 4. [`document`]: the point sequence becomes pen layers on a page in mm;
//! 5. [`output`]: writers for SVG and PNG;
//! 6. [`metrics`] and [`raster`]: what was written, rendered back and measured.
//!
//! ```
//! let image = image::DynamicImage::ImageLuma8(image::GrayImage::from_fn(64, 64, |x, y| {
//!     image::Luma([if (16..48).contains(&x) && (16..48).contains(&y) { 0 } else { 255 }])
//! }));
//! let config = scribgen::Config { points: 200, ..Default::default() };
//! let drawing = scribgen::draw(&image, &config, &mut |_| {}).unwrap();
//! assert_eq!(drawing.run.points.len(), 200);
//! let svg = scribgen::output::svg::to_svg(&drawing.document);
//! assert!(svg.contains("inkscape:groupmode=\"layer\""));
//! ```

pub mod baseline;
pub mod canvas;
pub mod cli;
pub mod compare;
pub mod compose;
pub mod document;
mod error;
pub mod eval;
pub mod hpgl_reader;
pub mod input;
pub mod metrics;
pub mod optimize;
pub mod output;
pub mod profile;
pub mod raster;
pub mod svg_reader;
pub mod target;

pub use error::{Error, ErrorKind};

use canvas::InkCanvas;
use document::{Document, Layer, Pen};
use kurbo::{Affine, Point};
use optimize::{
    BackboneParams, GenerationStats, Grow, ProgressiveParams, Rng, RunResult, SearchSpace,
};
use rand::SeedableRng;
use target::{Target, TargetParams};

/// Everything that decides a drawing. Same config and image → same drawing.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Config {
    pub target: TargetParams,
    /// Backbone name, one of [`optimize::backbone_names`].
    pub algo: String,
    pub backbone: BackboneParams,
    /// Generations, and so points of the scribble.
    pub points: usize,
    /// Pen width in working pixels.
    pub pen_width_px: f64,
    pub grow: Grow,
    /// Lookahead weight (see [`ProgressiveParams::lookahead`]).
    pub lookahead: f64,
    /// Fraction of the population replaced by random immigrants each
    /// generation (see [`ProgressiveParams::immigrants`]).
    pub immigrants: f64,
    /// Seed of the run's random generator.
    pub seed: u64,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            target: TargetParams::default(),
            algo: "ga".into(),
            backbone: BackboneParams::default(),
            points: 2000,
            pen_width_px: 1.0,
            grow: Grow::Append,
            lookahead: 0.1,
            immigrants: 0.3,
            seed: 1,
        }
    }
}

/// Largest accepted values, so that memory and time stay bounded.
pub const MAX_POINTS: usize = 50_000;
pub const MAX_POPULATION: usize = 10_000;
pub const MAX_RESOLUTION: u32 = 4096;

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
        range(
            "--resolution",
            self.target.resolution as f64,
            8.0,
            MAX_RESOLUTION as f64,
        )?;
        range("--sigma", self.target.sigma, 0.0, 20.0)?;
        range("--pen-width", self.pen_width_px, 0.05, 64.0)?;
        range("--lookahead", self.lookahead, 0.0, 100.0)?;
        let ga = &self.backbone.ga;
        range("--crossover-rate", ga.crossover_rate, 0.0, 1.0)?;
        range("--mutation-rate", ga.mutation_rate, 0.0, 1.0)?;
        range("--mutation-scale", ga.mutation_scale, 0.0, 1.0)?;
        range("--immigrants", self.immigrants, 0.0, 1.0)?;
        range(
            "--elite",
            ga.elite as f64,
            0.0,
            self.backbone.population as f64,
        )?;
        if optimize::backbone(&self.algo, &self.backbone).is_none() {
            return Err(Error::usage(format!(
                "unknown --algo '{}': choose one of {}",
                self.algo,
                optimize::backbone_names().join(", ")
            )));
        }
        Ok(())
    }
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

/// A finished drawing: the target it was made for, the optimiser's run, the
/// ink it laid and the document to write.
#[derive(Clone, Debug)]
pub struct Drawing {
    pub target: Target,
    pub run: RunResult,
    /// The optimiser's own canvas darkness, working raster.
    pub darkness: Vec<f32>,
    pub quality: metrics::Quality,
    pub document: Document,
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
    let mut canvas = InkCanvas::new(&target);
    let space = SearchSpace::weighted(target.width(), target.demand());
    let mut backbone =
        optimize::backbone(&config.algo, &config.backbone).expect("validated backbone name");
    let mut rng = Rng::seed_from_u64(config.seed);
    let params = ProgressiveParams {
        points: config.points,
        pen_radius: config.pen_width_px / 2.0,
        grow: config.grow,
        max_jump: None,
        lookahead: config.lookahead,
        immigrants: (config.immigrants * config.backbone.population as f64).round() as usize,
    };
    let run = optimize::progressive(
        &mut canvas,
        &space,
        backbone.as_mut(),
        &params,
        &mut rng,
        progress,
    );
    let darkness = canvas.darkness();
    let quality = metrics::quality(&target, &darkness);
    let document = image_page_document(&target, &run.points, config, &quality);
    Ok(Drawing {
        target,
        run,
        darkness,
        quality,
        document,
    })
}

/// The scribble on a page the size of the image frame, one black pen.
fn image_page_document(
    target: &Target,
    points: &[Point],
    config: &Config,
    quality: &metrics::Quality,
) -> Document {
    let frame = Affine::scale(IMAGE_PAGE_MM_PER_PX);
    let mm: Vec<Point> = points.iter().map(|&p| frame * p).collect();
    let metadata = vec![
        (
            "generator".into(),
            format!("scribgen {}", env!("CARGO_PKG_VERSION")),
        ),
        ("seed".into(), config.seed.to_string()),
        ("algo".into(), config.algo.clone()),
        ("points".into(), config.points.to_string()),
        (
            "working_size".into(),
            format!("{}x{}", target.width(), target.height()),
        ),
        ("resolution".into(), config.target.resolution.to_string()),
        ("sigma".into(), config.target.sigma.to_string()),
        ("frame".into(), affine_to_string(frame)),
        ("psnr".into(), format!("{:.3}", quality.psnr)),
        ("edge_f1_r1".into(), format!("{:.4}", quality.edge_r1.f1)),
    ];
    Document {
        width_mm: target.width() as f64 * IMAGE_PAGE_MM_PER_PX,
        height_mm: target.height() as f64 * IMAGE_PAGE_MM_PER_PX,
        layers: vec![Layer {
            pen: Pen {
                number: 1,
                color: "black".into(),
                width_mm: config.pen_width_px * IMAGE_PAGE_MM_PER_PX,
            },
            paths: vec![document::polyline(&mm)],
        }],
        frame,
        metadata,
    }
}

fn affine_to_string(a: Affine) -> String {
    a.as_coeffs().map(|c| format!("{c}")).join(" ")
}
