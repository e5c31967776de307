//! Measuring a written file against the target of its input image: the file
//! is rendered back onto the working raster (SVG by resvg, PNG resampled)
//! and scored with the fixed metric definitions of [`crate::evaluate::metrics`].

pub mod baseline;
pub mod compare;
pub mod metrics;
pub mod raster;

use crate::Error;
use crate::document::Document;
use crate::evaluate::metrics::Quality;
use crate::read;
use crate::target::{Target, TargetParams};
use kurbo::Affine;
use serde::Serialize;

/// What `scribgen eval` reports.
#[derive(Clone, Debug, Serialize)]
pub struct Evaluation {
    /// The measures of the file rendered back onto the working raster.
    pub quality: Quality,
    /// Drawn length, mm (vector files only).
    pub pen_down_mm: Option<f64>,
    /// Pen-up travel in the file's order, mm (vector files only).
    pub pen_up_mm: Option<f64>,
    /// Pen-down strokes (vector files only).
    pub paths: Option<usize>,
}

/// How a file's page maps onto the working raster of the target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Working pixels → page mm.
    pub frame: Affine,
    /// Page size, mm.
    pub page_mm: (f64, f64),
}

impl Placement {
    /// The `image` page of the target's raster: its aspect, the long side
    /// 256 mm.
    pub fn image_page(target: &Target) -> Self {
        let (w, h) = (target.width() as f64, target.height() as f64);
        let s = crate::layout::IMAGE_PAGE_LONG_SIDE_MM / w.max(h).max(1.0);
        Self {
            frame: Affine::scale(s),
            page_mm: (w * s, h * s),
        }
    }
}

/// Target parameters recorded by `draw` in an SVG's metadata, else `fallback`.
pub fn target_params_from_svg(text: &str, fallback: &TargetParams) -> Result<TargetParams, Error> {
    target_params_from_svg_under(text, fallback, Explicit::default())
}

/// Which target settings the user gave explicitly: those win over a
/// drawing's recorded facts, which are then not even read for them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Explicit {
    /// `--resolution` was given.
    pub resolution: bool,
    /// `--sigma` was given.
    pub sigma: bool,
}

/// Target parameters for an SVG: `fallback`'s where `explicit` says so or
/// the metadata is silent, else the metadata's.
pub fn target_params_from_svg_under(
    text: &str,
    fallback: &TargetParams,
    explicit: Explicit,
) -> Result<TargetParams, Error> {
    match read::svg::metadata(text)? {
        Some(meta) => target_params_from_metadata(&meta, fallback, explicit),
        None => Ok(fallback.clone()),
    }
}

/// Target parameters recorded by `draw` among a drawing's facts (an SVG's
/// metadata, a plotter file's layout record), else `fallback`'s. The facts
/// are untrusted input (a file can say anything): their values are checked
/// with the same ranges as the flags ([`crate::check_target_params`]) and a
/// value out of range is refused, naming the flag that overrides it.
pub fn target_params_from_metadata(
    meta: &serde_json::Map<String, serde_json::Value>,
    fallback: &TargetParams,
    explicit: Explicit,
) -> Result<TargetParams, Error> {
    let mut params = fallback.clone();
    let bad = |key: &str, value: &str, e: &str| {
        Error::runtime(format!(
            "the drawing's scribgen metadata gives {key} = {value}, which scribgen never writes ({e}): was the file edited? give --{key} to override it"
        ))
    };
    let num = |key: &str| -> Result<Option<f64>, Error> {
        match meta.get(key) {
            None => Ok(None),
            Some(v) => {
                let text = v
                    .as_str()
                    .map(str::to_string)
                    .unwrap_or_else(|| v.to_string());
                match text.trim().parse::<f64>() {
                    Ok(x) => Ok(Some(x)),
                    Err(_) => Err(bad(key, &text, "not a number")),
                }
            }
        }
    };
    // The demand the drawing was made for: its style's, at the peak the
    // pen gave it (MSE and PSNR compare with it; the other measures need
    // only the LoG). An unknown style is ignored: the measures stand.
    if let Some(Ok(style)) = meta
        .get("style")
        .and_then(|v| v.as_str())
        .map(|s| serde_json::from_value(s.into()))
    {
        params = TargetParams {
            resolution: params.resolution,
            sigma: params.sigma,
            ..crate::config::Config::for_style(style).target
        };
    }
    if !explicit.resolution
        && let Some(r) = num("resolution")?
    {
        let max = crate::config::MAX_RESOLUTION as f64;
        if !(r.is_finite() && r.fract() == 0.0 && (8.0..=max).contains(&r)) {
            return Err(bad(
                "resolution",
                &r.to_string(),
                &format!("use a whole number from 8 to {max}"),
            ));
        }
        params.resolution = r as u32;
    }
    if !explicit.sigma
        && let Some(sigma) = num("sigma")?
    {
        params.sigma = sigma;
    }
    if let Some(peak) = num("peak")?.filter(|p| *p > 0.0 && *p <= 1.0) {
        params.peak = Some(peak);
    }
    crate::config::check_target_params(&params).map_err(|e| {
        let key = if e.message.starts_with("--sigma") {
            "sigma"
        } else {
            "resolution"
        };
        let value = if key == "sigma" {
            params.sigma.to_string()
        } else {
            params.resolution.to_string()
        };
        bad(key, &value, &e.message)
    })?;
    Ok(params)
}

/// Evaluates SVG text against `target`. The page is placed by the SVG's
/// scribgen metadata, else by `placement` (the layout flags given to
/// `draw`), else the call fails saying so. A record made on another
/// working raster (another image, or another resolution) is refused
/// saying which, unless `placement` is given: typed flags then place it.
pub fn evaluate_svg(
    text: &str,
    target: &Target,
    placement: Option<Placement>,
) -> Result<Evaluation, Error> {
    let recorded = read::svg::metadata(text)?
        .as_ref()
        .map(read::svg::frame_from_metadata);
    let here = (target.width() as u32, target.height() as u32);
    let frame = match (recorded, placement) {
        (Some(Ok((frame, size))), _) if size == here => frame,
        // Typed layout flags place a drawing made from another image on
        // this one: the way to score it there anyway.
        (Some(Ok(_)), Some(p)) => p.frame,
        (Some(Ok((_, size))), None) => return Err(not_this_target(size, here)),
        // Typed layout flags place a drawing whose record is unusable.
        (None | Some(Err(_)), Some(p)) => p.frame,
        (Some(Err(why)), None) => {
            return Err(Error::usage(format!(
                "cannot place this SVG on the image: its scribgen metadata has {why}; give the --page, --orientation and --margin used to draw it"
            )));
        }
        (None, None) => {
            return Err(Error::usage(
                "cannot place this SVG on the image: it has no scribgen metadata; give the --page, --orientation and --margin used to draw it",
            ));
        }
    };
    let darkness = crate::evaluate::raster::svg_darkness(
        text,
        target.width() as u32,
        target.height() as u32,
        frame,
    )?;
    let doc = read::svg::document(text)?;
    Ok(with_document(
        document_quality(
            &metrics::Judge::new(target),
            &darkness,
            &doc,
            frame,
            rendered,
        )?,
        &doc,
    ))
}

/// Why an SVG whose record gives a `drawn` working raster cannot be placed
/// on a target `here`: another image (the aspects differ by more than the
/// rounding of a pixel) or another resolution; and the way out of each.
fn not_this_target(drawn: (u32, u32), here: (u32, u32)) -> Error {
    let (dw, dh) = (f64::from(drawn.0), f64::from(drawn.1));
    let (hw, hh) = (f64::from(here.0), f64::from(here.1));
    // One pixel of rounding on the long side of either raster.
    let same_aspect = (dw * hh - hw * dh).abs() <= dw.max(dh).max(hw.max(hh));
    if same_aspect {
        Error::usage(format!(
            "the SVG was drawn on a {}×{} working raster, and this target makes {}×{}: the same aspect at another resolution; \
             leave out --resolution (the SVG records its own) or give the one it was drawn at",
            drawn.0, drawn.1, here.0, here.1
        ))
    } else {
        Error::usage(format!(
            "the SVG was drawn from a different image: its record says a {}×{} working raster (aspect {:.2}), this target makes {}×{} (aspect {:.2}); \
             give the photo it was drawn from as --target, or, to score it on this one anyway, give --page (with --orientation and --margin), which then places it instead of its record",
            drawn.0,
            drawn.1,
            dw / dh,
            here.0,
            here.1,
            hw / hh
        ))
    }
}

/// The measures of `darkness`, the rendering of `doc` through `frame`, by
/// `judge` (of the target), with knots judged per pen colour when it has
/// several.
pub fn document_quality(
    judge: &metrics::Judge,
    darkness: &[f32],
    doc: &Document,
    frame: Affine,
    render: Renderer,
) -> Result<Quality, Error> {
    let mut quality = judge.quality(darkness, Some((doc, frame)));
    let target = judge.target();
    let (w, h) = (target.width(), target.height());
    let (colour, paper) = match inks_by_colour(doc, target, frame, render)? {
        Some(inks) => {
            let mut knots = metrics::KnotsByColour::default();
            for ink in &inks {
                knots.add(&ink.darkness, w, h, ink.knot_cell);
            }
            quality.knots = knots.knots();
            let planes: Vec<_> = inks
                .iter()
                .map(|ink| (crate::separate::ink_of(ink.colour), &ink.darkness[..]))
                .collect();
            judge.colour(&planes)
        }
        None => {
            let pen = doc.layers.first().map_or("black", |l| &l.pen.color);
            judge.colour(&[(crate::separate::ink_of(pen), darkness)])
        }
    };
    quality.colour = Some(colour);
    quality.paper_colour = Some(paper);
    Ok(quality)
}

/// Evaluates a PNG rendering of the page (dark ink on light paper) placed by
/// `placement`, drawn with a pen `pen_px` working pixels wide when known
/// (knots are judged on cells a few pen widths across).
pub fn evaluate_png(
    image: &image::DynamicImage,
    target: &Target,
    placement: Placement,
    pen_px: Option<f64>,
) -> Result<Evaluation, Error> {
    let darkness = page_raster_darkness(image, target, placement)?;
    let mut quality = metrics::quality(target, &darkness, None);
    let (w, h) = (target.width(), target.height());
    quality.knots = metrics::knots(&darkness, w, h, metrics::knot_cell(pen_px, w, h));
    Ok(Evaluation {
        quality,
        pen_down_mm: None,
        pen_up_mm: None,
        paths: None,
    })
}

/// Knots of `doc` judged per pen colour ([`metrics::KnotsByColour`]),
/// each colour's layers rendered alone by resvg onto the working raster
/// through `frame`; `None` when the document has one colour (then knots of
/// the whole rendering are the same thing) or more colours than a drawing
/// has pens ([`crate::MAX_PENS`]: a foreign SVG with a colour per path
/// would otherwise cost a rendering per path).
/// How a document's ink becomes darkness on a target's raster through a
/// frame: [`rendered`] (resvg, as `eval` reads a written file) or the
/// optimiser's ink model (as `draw` measures its own drawing, ten times
/// faster on a dense one).
pub type Renderer = fn(&Document, &Target, Affine) -> Result<Vec<f32>, Error>;

/// The darkness of `doc` as resvg renders its SVG on `target`'s raster
/// through `frame`.
pub fn rendered(doc: &Document, target: &Target, frame: Affine) -> Result<Vec<f32>, Error> {
    let svg = crate::output::svg::to_svg(doc);
    raster::svg_darkness(&svg, target.width() as u32, target.height() as u32, frame)
}

/// One pen colour's ink alone, rendered.
struct ColourInk<'a> {
    colour: &'a str,
    darkness: Vec<f32>,
    /// The knots' cell for its widest pen ([`metrics::knot_cell`]).
    knot_cell: usize,
}

/// Each pen colour's ink of `doc` rendered alone through `frame` by
/// `render` (one rendering per colour), when it has two to [`crate::MAX_PENS`] colours;
/// `None` for one colour, or for a colour per path, as a foreign SVG may
/// have (judged as one ink).
fn inks_by_colour<'a>(
    doc: &'a Document,
    target: &Target,
    frame: Affine,
    render: Renderer,
) -> Result<Option<Vec<ColourInk<'a>>>, Error> {
    let mut colours: Vec<&str> = Vec::new();
    for layer in &doc.layers {
        if !colours
            .iter()
            .any(|c| c.eq_ignore_ascii_case(&layer.pen.color))
        {
            if colours.len() == crate::MAX_PENS {
                return Ok(None);
            }
            colours.push(&layer.pen.color);
        }
    }
    if colours.len() < 2 {
        return Ok(None);
    }
    let (w, h) = (target.width(), target.height());
    colours
        .into_iter()
        .map(|colour| {
            let alone = Document {
                layers: doc
                    .layers
                    .iter()
                    .filter(|l| l.pen.color.eq_ignore_ascii_case(colour))
                    .cloned()
                    .collect(),
                metadata: Vec::new(),
                ..*doc
            };
            let knot_cell = metrics::knot_cell(metrics::widest_pen_px(&alone, frame), w, h);
            Ok(ColourInk {
                colour,
                darkness: render(&alone, target, frame)?,
                knot_cell,
            })
        })
        .collect::<Result<Vec<_>, Error>>()
        .map(Some)
}

/// Attaches the vector facts of `doc` to a quality record.
pub fn with_document(quality: Quality, doc: &Document) -> Evaluation {
    Evaluation {
        quality,
        pen_down_mm: Some(doc.pen_down_mm()),
        pen_up_mm: Some(doc.pen_up_mm()),
        paths: Some(doc.path_count()),
    }
}

/// Darkness on the working raster of a raster image of the whole page:
/// each working pixel averages the page pixels it covers.
fn page_raster_darkness(
    image: &image::DynamicImage,
    target: &Target,
    placement: Placement,
) -> Result<Vec<f32>, Error> {
    let gray = image.to_luma32f();
    let (pw, ph) = (gray.width() as f64, gray.height() as f64);
    let (page_w, page_h) = placement.page_mm;
    let page_px = Affine::scale_non_uniform(pw / page_w, ph / page_h) * placement.frame;
    let (w, h) = (target.width(), target.height());
    let mut out = Vec::with_capacity(w * h);
    // 4 × 4 samples per working pixel, bilinear-free nearest sampling.
    for y in 0..h {
        for x in 0..w {
            let mut ink = 0.0f32;
            for sy in 0..4 {
                for sx in 0..4 {
                    let p = page_px
                        * kurbo::Point::new(
                            x as f64 + (sx as f64 + 0.5) / 4.0,
                            y as f64 + (sy as f64 + 0.5) / 4.0,
                        );
                    let (ix, iy) = (p.x.floor(), p.y.floor());
                    if ix >= 0.0 && iy >= 0.0 && ix < pw && iy < ph {
                        ink += 1.0 - gray.get_pixel(ix as u32, iy as u32).0[0].clamp(0.0, 1.0);
                    }
                }
            }
            out.push(ink / 16.0);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::document::{Layer, Pen};

    /// A 64 × 64 mm page whose layers are one short stroke each, in
    /// `colours` colours.
    fn page(colours: usize) -> Document {
        let layers = (0..colours)
            .map(|k| Layer {
                pen: Pen {
                    number: k as u32 + 1,
                    color: format!("#{:06x}", k * 997),
                    width_mm: 0.3,
                },
                paths: vec![crate::document::polyline(&[
                    kurbo::Point::new(10.0, 10.0 + (k % 40) as f64),
                    kurbo::Point::new(50.0, 10.0 + (k % 40) as f64),
                ])],
            })
            .collect();
        Document {
            width_mm: 64.0,
            height_mm: 64.0,
            layers,
            frame: Affine::IDENTITY,
            metadata: Vec::new(),
        }
    }

    #[test]
    fn inks_are_rendered_once_per_pen_colour() {
        let target = Target::from_demand(64, 64, vec![128; 64 * 64]);
        let two = page(2);
        let inks = inks_by_colour(&two, &target, Affine::IDENTITY, rendered).unwrap();
        assert_eq!(inks.map(|inks| inks.len()), Some(2));
        assert!(
            inks_by_colour(&page(1), &target, Affine::IDENTITY, rendered)
                .unwrap()
                .is_none()
        );
        // A colour per path, as a foreign SVG may have: judged as a whole.
        let many = page(crate::MAX_PENS + 1);
        assert!(
            inks_by_colour(&many, &target, Affine::IDENTITY, rendered)
                .unwrap()
                .is_none()
        );
    }
}
