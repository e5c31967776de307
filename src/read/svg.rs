//! Reading SVG files back: scribgen's own metadata (with roxmltree) and the
//! drawn paths as a [`Document`] (with usvg, which resolves inheritance,
//! transforms and units), so that `eval`, previews and converters can work
//! from what was actually written.

use crate::Error;
use crate::document::{Document, Layer, Pen};
use kurbo::{Affine, BezPath, Point};
use serde_json::{Map, Value};

/// usvg lays out a page sized in mm at 96 CSS pixels per inch.
const MM_PER_CSS_PX: f64 = 25.4 / 96.0;

/// The facts scribgen keeps in `<metadata id="scribgen">`, if any.
pub fn metadata(text: &str) -> Result<Option<Map<String, Value>>, Error> {
    let doc = roxmltree::Document::parse_with_options(
        text,
        roxmltree::ParsingOptions {
            nodes_limit: crate::evaluate::raster::MAX_SVG_NODES,
            ..Default::default()
        },
    )
    .map_err(crate::evaluate::raster::xml_error)?;
    let Some(node) = doc
        .descendants()
        .find(|n| n.has_tag_name("metadata") && n.attribute("id") == Some("scribgen"))
    else {
        return Ok(None);
    };
    let json = node.text().unwrap_or("");
    match serde_json::from_str::<Value>(json) {
        Ok(Value::Object(map)) => Ok(Some(map)),
        _ => Err(Error::runtime(
            "the SVG's scribgen metadata is not a JSON object: was the file edited by hand?",
        )),
    }
}

/// The frame (working pixels → mm) and working raster size recorded in the
/// metadata by `draw`; else what is wrong with them, as a phrase that
/// follows "has" (the metadata is untrusted: a frame scribgen could have
/// written maps pixels to a page of sane size and can be inverted).
pub fn frame_from_metadata(meta: &Map<String, Value>) -> Result<(Affine, (u32, u32)), String> {
    let text = meta
        .get("frame")
        .and_then(Value::as_str)
        .ok_or("no frame")?;
    let coeffs: Vec<f64> = text
        .split_whitespace()
        .map(str::parse)
        .collect::<Result<_, _>>()
        .map_err(|_| "a frame that is not six numbers".to_string())?;
    let count = coeffs.len();
    let coeffs: [f64; 6] = coeffs
        .try_into()
        .map_err(|_| format!("a frame of {count} numbers, not 6"))?;
    let frame = Affine::new(coeffs);
    if !(coeffs.iter().all(|c| c.is_finite() && c.abs() <= 1e6)
        && frame.determinant().abs() > 1e-12)
    {
        return Err("a frame that is not finite, too large or maps no area".into());
    }
    let max = crate::config::MAX_RESOLUTION;
    let size = meta
        .get("working_size")
        .and_then(Value::as_str)
        .ok_or("no working_size")?
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)))
        .filter(|&(w, h)| (1..=max).contains(&w) && (1..=max).contains(&h))
        .ok_or_else(|| format!("a working_size that is not WxH with sides from 1 to {max} px"))?;
    Ok((frame, size))
}

/// The stroked paths of an SVG in page millimetres, one layer per distinct
/// (colour, width) pair in order of appearance, pens numbered from 1.
pub fn document(text: &str) -> Result<Document, Error> {
    let tree = crate::evaluate::raster::parse_svg(text)?;
    let size = tree.size();
    let mut layers: Vec<Layer> = Vec::new();
    collect(tree.root(), &mut layers);
    Ok(Document {
        width_mm: size.width() as f64 * MM_PER_CSS_PX,
        height_mm: size.height() as f64 * MM_PER_CSS_PX,
        layers,
        frame: Affine::IDENTITY,
        metadata: Vec::new(),
    })
}

fn collect(group: &usvg::Group, layers: &mut Vec<Layer>) {
    for node in group.children() {
        match node {
            usvg::Node::Group(g) => collect(g, layers),
            usvg::Node::Path(p) => {
                let Some(stroke) = p.stroke() else { continue };
                let color = match stroke.paint() {
                    usvg::Paint::Color(c) => format!("#{:02x}{:02x}{:02x}", c.red, c.green, c.blue),
                    _ => "black".into(),
                };
                let ts = p.abs_transform();
                let to_mm = Affine::scale(MM_PER_CSS_PX)
                    * Affine::new([ts.sx, ts.ky, ts.kx, ts.sy, ts.tx, ts.ty].map(f64::from));
                // Stroke widths scale with the transform's mean scale.
                let width_mm = stroke.width().get() as f64 * to_mm.determinant().abs().sqrt();
                let path = to_mm * bez_path(p.data());
                let layer = match layers
                    .iter_mut()
                    .find(|l| l.pen.color == color && (l.pen.width_mm - width_mm).abs() < 1e-6)
                {
                    Some(l) => l,
                    None => {
                        layers.push(Layer {
                            pen: Pen {
                                number: layers.len() as u32 + 1,
                                color,
                                width_mm,
                            },
                            paths: Vec::new(),
                        });
                        layers.last_mut().expect("just pushed")
                    }
                };
                layer.paths.extend(split_subpaths(path));
            }
            _ => {}
        }
    }
}

fn bez_path(data: &usvg::tiny_skia_path::Path) -> BezPath {
    use usvg::tiny_skia_path::PathSegment;
    let p = |q: usvg::tiny_skia_path::Point| Point::new(q.x as f64, q.y as f64);
    let mut out = BezPath::new();
    for seg in data.segments() {
        match seg {
            PathSegment::MoveTo(a) => out.move_to(p(a)),
            PathSegment::LineTo(a) => out.line_to(p(a)),
            PathSegment::QuadTo(a, b) => out.quad_to(p(a), p(b)),
            PathSegment::CubicTo(a, b, c) => out.curve_to(p(a), p(b), p(c)),
            PathSegment::Close => out.close_path(),
        }
    }
    out
}

/// One path per pen-down stroke.
fn split_subpaths(path: BezPath) -> Vec<BezPath> {
    let mut out: Vec<BezPath> = Vec::new();
    for el in path.elements() {
        if matches!(el, kurbo::PathEl::MoveTo(_)) || out.is_empty() {
            out.push(BezPath::new());
        }
        out.last_mut().expect("pushed above").push(*el);
    }
    out.retain(|p| p.elements().len() > 1);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_back_what_the_writer_wrote() {
        let pts = [
            Point::new(10.0, 10.0),
            Point::new(50.0, 20.0),
            Point::new(30.0, 60.0),
        ];
        let doc = Document {
            width_mm: 210.0,
            height_mm: 297.0,
            layers: vec![Layer {
                pen: Pen {
                    number: 1,
                    color: "#c02020".into(),
                    width_mm: 0.5,
                },
                paths: vec![
                    crate::document::polyline(&pts),
                    crate::document::polyline(&pts[..2]),
                ],
            }],
            frame: Affine::scale(0.5),
            metadata: vec![
                ("frame".into(), "0.5 0 0 0.5 0 0".into()),
                ("working_size".into(), "100x80".into()),
            ],
        };
        let text = crate::output::svg::to_svg(&doc);
        let back = document(&text).unwrap();
        assert!((back.width_mm - 210.0).abs() < 1e-3 && (back.height_mm - 297.0).abs() < 1e-3);
        assert_eq!(back.layers.len(), 1);
        assert_eq!(back.layers[0].pen.color, "#c02020");
        assert!((back.layers[0].pen.width_mm - 0.5).abs() < 1e-4);
        assert_eq!(back.path_count(), 2);
        assert!((back.pen_down_mm() - doc.pen_down_mm()).abs() < 0.05);
        let meta = metadata(&text).unwrap().unwrap();
        let (frame, size) = frame_from_metadata(&meta).unwrap();
        assert_eq!(frame, Affine::scale(0.5));
        assert_eq!(size, (100, 80));
    }
}
