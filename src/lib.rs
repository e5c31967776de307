//! scribgen turns a photograph into scribble art for pen plotters, after
//! *ScribGen: Generating Scribble Art Through Metaheuristics* (Debnath,
//! Tiwari, Raman; SIGGRAPH Asia 2024 Art Papers).
//!
//! The pipeline reads top to bottom (the modules without links are behind
//! the facade):
//! 1. [`target`]: the Laplacian-of-Gaussian edge map says where ink is wanted
//!    (and, in the tone style, [`Style::Tone`], how much of the paper the
//!    photo's tone asks to cover);
//! 2. `shade`: the tone drawn as a meander whose spacing sets the grey
//!    (the tone style only); with [`ColourMode::Separate`], `separate`
//!    first shares the photo's colours among the pens, one meander each;
//! 3. `canvas`: accumulated ink and the exact running error, with
//!    O(segment) scoring of candidate strokes;
//! 4. `optimize`: a metaheuristic backbone ([`Algo`]) proposes points, the
//!    progressive driver adds the best one per generation;
//! 5. composition: one run (continuous) or several (composite), each a pen
//!    ([`CompositeMode`]);
//! 6. the point sequences become a [`Document`] of pen layers on a page in
//!    mm ([`Layout`]; smoothing, joining and ordering in `vector`);
//! 7. [`output`]: writers for SVG, PNG, HPGL and G-code;
//! 8. [`evaluate`]: what was written, rendered back and measured
//!    ([`evaluate::metrics`], [`evaluate::raster`]).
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

// Nothing prints but the command line, and that only through its
// never-panicking writers (`cli::write_stdout`, `log_line!`): the library
// reports through its return values.
#![deny(clippy::print_stdout, clippy::print_stderr)]
// Issue 19: the public API is documented, and stays so.
#![warn(missing_docs)]
// Every type a caller meets (a field, a return value) can be named from
// the facade: the modules behind it are private.
#![warn(unnameable_types)]

pub mod batch;
pub(crate) mod budget;
mod canvas;
#[cfg(feature = "cli")]
pub mod cli;
pub(crate) mod compose;
mod config;
pub mod document;
mod error;
pub mod evaluate;
mod layout;
pub(crate) mod limits;
mod optimize;
pub mod output;
pub mod profile;
pub mod read;
pub(crate) mod scribble;
mod separate;
mod shade;
pub mod target;
mod vector;

pub use compose::CompositeMode;
pub use config::{
    Config, MAX_COMPOSITE, MAX_EVALUATIONS, MAX_GROWN_RESOLUTION, MAX_PAGE_MM, MAX_PEN_WIDTH_PX,
    MAX_PENS, MAX_POINTS, MAX_POPULATION, MAX_RESOLUTION, MAX_SIGMA, MIN_PEN_WIDTH_PX, Style,
    check_target_params,
};
pub use error::{Error, ErrorKind};
pub use separate::ColourMode;
// The facade: the types a caller fills a Config with or gets back from
// draw, at the root, as kurbo and usvg do; the modules hold the rest.
pub use document::{Document, PenSpec};
pub use layout::{Layout, Orientation, PageSize};
pub use optimize::ga::GaParams;
pub use optimize::{Algo, BackboneParams, GenerationStats, Grow, RunResult};
pub use profile::Profile;
pub use target::TargetParams;
pub use vector::smooth::Smooth;

/// The parts behind the facade that the benches measure on their own: the
/// scorer beside its full-frame reference, the vector passes. Only with
/// the `internals` feature; not part of the API, free to change.
#[cfg(feature = "internals")]
#[doc(hidden)]
pub mod internals {
    pub use crate::canvas::{Delta, InkCanvas, Stamp};
    pub use crate::optimize::Rng;
    pub use crate::vector::order::{join, order, pen_up_mm};
    pub use crate::vector::smooth::{Smoothing, smooth};
}

use compose::{Common, RunSpec};
use evaluate::metrics;
use target::Target;
use vector::smooth::Smoothing;

/// A finished drawing: the target it was made for, the optimiser's runs, the
/// ink they laid and the document to write.
#[derive(Clone, Debug)]
pub struct Drawing {
    /// The ink demand the drawing was made for, on the working raster.
    pub target: Target,
    /// Where the working raster sits on the page (shrunk, if need be, so that
    /// smoothed curves stay inside the plotters' areas).
    pub layout: Layout,
    /// One run per pen layer (one for continuous generation).
    pub runs: Vec<RunResult>,
    /// The tone's meander of each layer, strokes in working pixels, in
    /// the layer's pen: in the first layer alone, or with
    /// [`ColourMode::Separate`] in every layer (each pen's share of the
    /// photo's colours); empty without tone ([`Style::Tone`]).
    pub shading: Vec<Vec<Vec<kurbo::Point>>>,
    /// The optimiser's own canvas darkness (all layers), working raster.
    pub darkness: Vec<f32>,
    /// Quality of the optimiser's canvas (the polylines it scored).
    pub quality: metrics::Quality,
    /// Quality of the smoothed document, when smoothed: its curves laid by
    /// the optimiser's ink model on a raster twice as fine, averaged back
    /// (within 0.02 of resvg's rendering of the written file).
    pub smoothed_quality: Option<metrics::Quality>,
    /// The pen layers on the page in mm, as the writers take them (smoothed
    /// when `smooth` asks for it).
    pub document: Document,
}

impl Drawing {
    /// The measures of the drawing as written: the smoothed document's
    /// when the strokes are smoothed (the contour style's default), else
    /// the optimiser's own.
    pub fn written_quality(&self) -> &metrics::Quality {
        self.smoothed_quality.as_ref().unwrap_or(&self.quality)
    }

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

/// Turns `image` into a scribble. `progress` sees every generation.
pub fn draw(
    image: &image::DynamicImage,
    config: &Config,
    progress: &mut dyn FnMut(&GenerationStats),
) -> Result<Drawing, Error> {
    config.validate()?;
    let config = &config.at_working_resolution((image.width(), image.height()))?;
    let (w, h) = target::working_size(image.width(), image.height(), config.target.resolution);
    let layout = config.layout((w, h), (image.width(), image.height()))?;
    let target = target_for(image, config, &layout)?;
    let specs = run_specs(config, &layout);
    check_pen_widths(config, &layout, &specs)?;
    let common = Common {
        backbone: config.backbone.clone(),
        grow: config.grow,
        lookahead: config.lookahead,
        immigrants: (config.immigrants * config.backbone.population as f64).round() as usize,
        max_jump: config.max_jump_mm.map(|mm| mm / layout.mm_per_px()),
        max_step: config.max_step_mm.map(|mm| mm / layout.mm_per_px()),
        until_met: config.until_met,
        fresh_ink: config.fresh_ink,
        seek_unmet: config.seek_unmet,
        turn_penalty: config.turn_penalty,
        curl: config.curl,
    };
    let shading = shading_of_layers(&target, &specs, config, common.max_jump)?;
    let composition = compose::compose(
        &target,
        &specs,
        config.composite_mode,
        &common,
        shading,
        progress,
    )?;
    let darkness = composition.canvas.darkness();
    let (mut document, layout) = document_within(
        &composition.runs,
        &composition.shading,
        layout,
        config,
        &specs,
    )?;
    check_readable(&document)?;
    let (quality, smoothed_quality) = measure(
        &target,
        &darkness,
        &document,
        &composition,
        &layout,
        config,
        &specs,
    )?;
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
        shading: composition.shading,
        darkness,
        quality,
        smoothed_quality,
        document,
    })
}

/// Each layer's shading ([`compose::Strokes`]): the tone's meander in the
/// first layer's pen, or with [`ColourMode::Separate`] each pen's share of
/// the photo's colours, lightest pen first, each share solved knowing what
/// the lighter pens' meanders laid ([`separate`]); nothing without tone.
fn shading_of_layers(
    target: &Target,
    specs: &[RunSpec],
    config: &Config,
    max_jump: Option<f64>,
) -> Result<Vec<compose::Strokes>, Error> {
    let mut layers = vec![Vec::new(); specs.len()];
    let Some(coverage) = target.tone() else {
        return Ok(layers);
    };
    let pen_px = |k: usize| 2.0 * specs[k].pen_radius;
    // The memory budget holds for all the layers' meanders together.
    let mut used = 0.0;
    if config.colour == ColourMode::Mono {
        layers[0] = meander_within_budget(
            target,
            coverage,
            pen_px(0),
            max_jump,
            config.seed,
            &mut used,
        )?;
        return Ok(layers);
    }
    let (w, h) = (target.width(), target.height());
    let inks: Vec<separate::Rgb> = specs.iter().map(|s| separate::ink_of(&s.colour)).collect();
    let tone = config.target.tone.clone().unwrap_or_default();
    let density = tone.density as f32;
    let photo = separate::toned(target.photo_colour(), tone.gamma as f32);
    let mut laid: Vec<Option<Vec<f32>>> = vec![None; specs.len()];
    for (k, layer) in layers.iter_mut().enumerate() {
        let seen: Vec<Option<&[f32]>> = laid.iter().map(Option::as_deref).collect();
        let share =
            separate::separate(&photo, &inks, &seen, separate::MOST_COVERAGE).swap_remove(k);
        let share: Vec<f32> = share
            .into_iter()
            .map(|x| separate::asked_for(x * density))
            .collect();
        *layer = meander_within_budget(
            target,
            &share,
            pen_px(k),
            max_jump,
            compose::derive_seed(config.seed, k),
            &mut used,
        )?;
        if k + 1 < specs.len() {
            let mut canvas = canvas::InkCanvas::new(target);
            compose::lay_strokes(&mut canvas, layer, specs[k].pen_radius);
            laid[k] = Some(evaluate::metrics::tone_blurred(&canvas.darkness(), w, h));
        }
    }
    Ok(layers)
}

/// The meander of `coverage` in a pen `pen_px` wide ([`shade`]), its
/// points added to the layers' `used` so far. Meanders too large for the
/// memory budget together (a huge page with a thin pen) are refused
/// before the one that passes it is made.
fn meander_within_budget(
    target: &Target,
    coverage: &[f32],
    pen_px: f64,
    max_jump: Option<f64>,
    seed: u64,
    used: &mut f64,
) -> Result<compose::Strokes, Error> {
    *used += shade::points_needed(coverage, pen_px);
    if *used > shade::MAX_POINTS {
        return Err(Error::usage(format!(
            "the shading would need about {:.0} points on this page, more than the {:.0} allowed: use a wider pen, a smaller page or a lower --density",
            *used,
            shade::MAX_POINTS
        )));
    }
    Ok(shade::meander(
        coverage,
        target.width(),
        target.height(),
        pen_px,
        max_jump,
        seed,
    ))
}

/// The demand of `image` on `layout`: full demand asks for what one pass
/// of the (first) pen lays, unless the settings say otherwise (more, and
/// the line lingers in knots). A blank target is nothing to draw.
fn target_for(
    image: &image::DynamicImage,
    config: &Config,
    layout: &Layout,
) -> Result<Target, Error> {
    let pen_px = layout.pen_width_px(config.pen_of_layer(0, layout).width_mm);
    let params = TargetParams {
        peak: Some(config.target.peak.unwrap_or(pen_px.min(1.0))),
        ..config.target.clone()
    };
    let target = Target::from_image(image, &params);
    if !target.is_blank() {
        return Ok(target);
    }
    // A strong inhibition can leave nothing of the edges a photo has: a
    // thin contour is part of its own surround.
    let uninhibited = TargetParams {
        inhibition: 0.0,
        ..params.clone()
    };
    if params.inhibition > 0.0 && !Target::from_image(image, &uninhibited).is_blank() {
        return Err(Error::nothing_to_draw(format!(
            "nothing to draw: target.inhibition = {} leaves none of the image's edges: lower it (the default is {})",
            params.inhibition,
            TargetParams::default().inhibition
        )));
    }
    Err(Error::nothing_to_draw(
        "nothing to draw: the image has no edges (it is flat or fully transparent)",
    ))
}

/// Refuses a pen wider than the scorer's limit on this page, or thinner
/// than the working raster can see ([`MIN_PEN_WIDTH_PX`]; a 0.3 mm pen on
/// a 10 m page is 0.008 px at 256, and its drawing was blank).
fn check_pen_widths(config: &Config, layout: &Layout, specs: &[RunSpec]) -> Result<(), Error> {
    let width = |k: usize| 2.0 * specs[k].pen_radius;
    if let Some(k) = (0..specs.len()).find(|&k| width(k) > MAX_PEN_WIDTH_PX) {
        let pen = config.pen_of_layer(k, layout);
        return Err(Error::usage(format!(
            "the pen '{}:{}' is {:.0} working pixels wide on this page, more than the {MAX_PEN_WIDTH_PX} allowed: use a thinner pen, a larger page or a lower --resolution",
            pen.color,
            pen.width_mm,
            width(k)
        )));
    }
    if let Some(k) = (0..specs.len()).find(|&k| width(k) < MIN_PEN_WIDTH_PX) {
        let pen = config.pen_of_layer(k, layout);
        // The pen's width in pixels grows with the raster's side.
        let enough = (f64::from(config.target.resolution) * MIN_PEN_WIDTH_PX / width(k)).ceil();
        let finer = if enough <= f64::from(MAX_RESOLUTION) {
            format!("--resolution {enough} or more")
        } else {
            "a higher --resolution".to_string()
        };
        return Err(Error::usage(format!(
            "the pen '{}:{}' is {:.3} working pixels wide on this page, too thin for the working raster to lay ink (at least {MIN_PEN_WIDTH_PX}): use a wider pen, a smaller page or {finer}",
            pen.color,
            pen.width_mm,
            width(k)
        )));
    }
    Ok(())
}

/// XML nodes of the SVG besides its strokes (the root, the metadata's
/// facts and their text, a group per layer), with room to spare.
const SVG_OVERHEAD_NODES: usize = 1000;

/// Refuses a drawing scribgen could not read back: eval, the previews and
/// the PNG writer read and render what draw writes with the limits they
/// keep for untrusted files ([`evaluate::raster::MAX_SVG_NODES`] and
/// [`evaluate::raster::MAX_RENDER_SEGMENTS`]). `--split-dist` on a huge
/// page can cut a line into half a million strokes.
fn check_readable(document: &Document) -> Result<(), Error> {
    use evaluate::raster::{MAX_RENDER_SEGMENTS, MAX_SVG_NODES};
    let strokes = document.path_count();
    let most_strokes = MAX_SVG_NODES as usize - SVG_OVERHEAD_NODES - document.layers.len();
    if strokes > most_strokes {
        return Err(Error::usage(format!(
            "the drawing has {strokes} strokes, more than the {most_strokes} scribgen reads back (eval, previews): raise --split-dist or lower --points"
        )));
    }
    let segments: usize = document
        .layers
        .iter()
        .flat_map(|l| &l.paths)
        .map(|p| p.elements().len())
        .sum();
    if segments > MAX_RENDER_SEGMENTS {
        return Err(Error::usage(format!(
            "the drawing has {segments} path segments, more than the {MAX_RENDER_SEGMENTS} scribgen renders: lower --points"
        )));
    }
    Ok(())
}

/// The runs as a document on `layout`. Smoothed curves may bulge a
/// fraction of a pixel past the raster's frame, out of the margins (where
/// a plotter's limit would refuse the file, and an editor's image box
/// ends), so the drawing is made that much smaller about the room's centre
/// instead: the curves are mapped by the same shrink as the layout (not
/// fitted again, which moved them again and cost a fit a pass), and the
/// layout it ends on is returned with it.
fn document_within(
    runs: &[RunResult],
    shading: &[compose::Strokes],
    layout: Layout,
    config: &Config,
    specs: &[RunSpec],
) -> Result<(Document, Layout), Error> {
    let mut document = scribble::document(runs, shading, &layout, config, specs)?;
    let bounds = document
        .layers
        .iter()
        .flat_map(|l| &l.paths)
        .map(kurbo::Shape::bounding_box)
        .reduce(|a, b| a.union(b));
    let Some(shrunk) = bounds.and_then(|b| layout.shrunk_to_hold(b)) else {
        return Ok((document, layout));
    };
    let shrink = shrunk.frame() * layout.frame().inverse();
    for path in document.layers.iter_mut().flat_map(|l| &mut l.paths) {
        path.apply_affine(shrink);
    }
    document.frame = shrunk.frame();
    Ok((document, shrunk))
}

/// The measures of the optimiser's own drawing (its canvas, its polyline)
/// and, when the strokes are smoothed, of `document` laid by the same ink
/// model ([`compose::lay_document`]).
/// In more than one pen colour, knots are judged per colour.
fn measure(
    target: &Target,
    darkness: &[f32],
    document: &Document,
    composition: &compose::Composition,
    layout: &Layout,
    config: &Config,
    specs: &[RunSpec],
) -> Result<(metrics::Quality, Option<metrics::Quality>), Error> {
    let runs = &composition.runs;
    let smoothed = config.smoothing(layout.mm_per_px()) != Smoothing::None;
    // The optimiser's own drawing is its polyline: a fitted curve that
    // stands for many short strokes along a contour is not a long stroke.
    let polyline = match smoothed {
        true => Some(scribble::document(
            runs,
            &composition.shading,
            layout,
            &Config {
                smooth: vector::smooth::Smooth::None,
                ..config.clone()
            },
            specs,
        )?),
        false => None,
    };
    // One judge of the target for both; the two are scored independently,
    // so on two threads at once.
    let judge = metrics::Judge::new(target);
    let (quality, smoothed_quality) = rayon::join(
        || {
            let own = polyline.as_ref().unwrap_or(document);
            let mut quality = judge.quality(darkness, Some((own, layout.frame())));
            if let Some(knots) = composition.knots_by_colour {
                quality.knots = knots;
            }
            quality
        },
        || -> Result<Option<metrics::Quality>, Error> {
            if !smoothed {
                return Ok(None);
            }
            let laid = compose::lay_document(target, document, layout.frame());
            let by_ink_model: evaluate::Renderer =
                |doc, target, frame| Ok(compose::lay_document(target, doc, frame));
            evaluate::document_quality(&judge, &laid, document, layout.frame(), by_ink_model)
                .map(Some)
        },
    );
    Ok((quality, smoothed_quality?))
}

/// The runs of `config`: `points` shared out over `composite` runs (the
/// first ones take the remainder), each with its backbone, pen and seed.
pub(crate) fn run_specs(config: &Config, layout: &Layout) -> Vec<RunSpec> {
    let k = config.composite.max(1);
    let separate = config.colour == ColourMode::Separate;
    (0..k)
        .map(|i| RunSpec {
            algo: config.algo_of_run(i),
            // Separated, the features are the darkest pen's, the last.
            points: match separate {
                true => config.points * usize::from(i + 1 == k),
                false => config.points / k + usize::from(i < config.points % k),
            },
            pen_radius: layout.pen_width_px(config.pen_of_layer(i, layout).width_mm) / 2.0,
            colour: config.pen_of_layer(i, layout).color,
            seed: if k == 1 {
                config.seed
            } else {
                compose::derive_seed(config.seed, i)
            },
        })
        .collect()
}
