//! Rendering documents and files back to rasters with resvg: for the PNG
//! writer, and for measuring what was actually written against the target.

use crate::Error;
use kurbo::Affine;
use resvg::tiny_skia;

/// Most XML nodes an SVG may have (scribgen writes one per stroke, and a
/// drawing has at most tens of thousands).
pub const MAX_SVG_NODES: u32 = 500_000;
/// Most path segments one rendering draws.
pub const MAX_RENDER_SEGMENTS: usize = 4_000_000;
/// Largest raster rendered, pixels (16384², 1 GiB of RGBA: the largest
/// `--png-size`, and `eval` at `--resolution 4096`).
pub const MAX_RENDER_PIXELS: u64 = 1 << 28;
/// Most rendering work, as a multiple of the raster's area: the strokes'
/// device-pixel length × (width + 2), summed, may cover the raster this many
/// times. Measured: default drawings cover it about once; a 50 000-point
/// random scribble (`--algo random --lookahead 0`) 104 times, which took
/// resvg 24 s to render at 256 px.
pub const MAX_RENDER_COVERS: f64 = 32.0;

/// Elements scribgen never writes whose rendering cost has no useful bound
/// (filters, masks, patterns), that reach outside the file (images) or that
/// multiply the tree (`use`): an SVG with any is refused before rendering.
/// Clip paths and markers are refused too: their geometry lies outside
/// the drawing's bounds, where the reach check cannot see it (a clip path
/// with an arc of radius 1e30 made resvg run for minutes), and markers
/// repeat geometry at every vertex. (Text is skipped by usvg as built here,
/// with no fonts.)
const REFUSED_ELEMENTS: [&str; 9] = [
    "filter",
    "mask",
    "pattern",
    "image",
    "use",
    "foreignObject",
    "feImage",
    "clipPath",
    "marker",
];

/// Parses SVG text with usvg, as untrusted input: at most [`MAX_SVG_NODES`]
/// nodes, none of the elements that pull in content or multiply work
/// (`filter`, `mask`, `pattern`, `image`, `use`, `foreignObject`,
/// `feImage`, `clipPath`, `marker`, nor any filter primitive),
/// and no external resource resolved at all (an `<image href>` is never
/// opened, whatever it names).
pub fn parse_svg(text: &str) -> Result<usvg::Tree, Error> {
    let xml = roxmltree::Document::parse_with_options(
        text,
        roxmltree::ParsingOptions {
            allow_dtd: true,
            nodes_limit: MAX_SVG_NODES,
            ..Default::default()
        },
    )
    .map_err(xml_error)?;
    if let Some(node) = xml.descendants().find(|n| {
        n.is_element()
            && (REFUSED_ELEMENTS.contains(&n.tag_name().name())
                || n.tag_name().name().starts_with("fe"))
    }) {
        return Err(Error::runtime(format!(
            "cannot render this SVG: it has a <{}> element, which scribgen never writes (only stroked paths are read)",
            node.tag_name().name()
        )));
    }
    for node in xml.descendants().filter(|n| n.has_tag_name("path")) {
        if let Some(d) = node.attribute("d") {
            check_arcs(d)?;
        }
    }
    let options = usvg::Options {
        resources_dir: None,
        image_href_resolver: usvg::ImageHrefResolver {
            resolve_data: Box::new(|_, _, _| None),
            resolve_string: Box::new(|_, _| None),
        },
        ..usvg::Options::default()
    };
    let tree = guarded(|| {
        usvg::Tree::from_xmltree(&xml, &options)
            .map_err(|e| Error::runtime(format!("cannot parse SVG: {e}")))
    })?;
    let segments = segment_count(tree.root());
    if segments > MAX_RENDER_SEGMENTS {
        return Err(Error::runtime(format!(
            "cannot render this SVG: it has {segments} path segments, more than the {MAX_RENDER_SEGMENTS} scribgen renders"
        )));
    }
    Ok(tree)
}

/// Largest radius an arc in path data may have, user units, after the SVG
/// rule that grows radii too small to reach the arc's end. usvg (svgtypes)
/// turns an arc into about (r / 0.1)^(1/6) cubics per turn, collected with
/// a quadratic cost: at 1e12 that is 150 cubics, at 1e30 about 150 000,
/// which ran for minutes.
pub const MAX_ARC_RADIUS: f64 = 1e12;

/// Refuses path data with an arc whose radius passes [`MAX_ARC_RADIUS`]
/// (or is not finite); malformed data is left for usvg to report.
fn check_arcs(d: &str) -> Result<(), Error> {
    use svgtypes::PathSegment as S;
    let (mut at, mut start) = ((0.0f64, 0.0f64), (0.0f64, 0.0f64));
    for segment in svgtypes::PathParser::from(d) {
        let Ok(segment) = segment else { break };
        let to = |abs: bool, x: f64, y: f64| if abs { (x, y) } else { (at.0 + x, at.1 + y) };
        match segment {
            S::MoveTo { abs, x, y } => {
                at = to(abs, x, y);
                start = at;
            }
            S::LineTo { abs, x, y }
            | S::SmoothQuadratic { abs, x, y }
            | S::Quadratic { abs, x, y, .. }
            | S::SmoothCurveTo { abs, x, y, .. }
            | S::CurveTo { abs, x, y, .. } => at = to(abs, x, y),
            S::HorizontalLineTo { abs, x } => at.0 = if abs { x } else { at.0 + x },
            S::VerticalLineTo { abs, y } => at.1 = if abs { y } else { at.1 + y },
            S::ClosePath { .. } => at = start,
            S::EllipticalArc {
                abs, rx, ry, x, y, ..
            } => {
                let end = to(abs, x, y);
                let chord = (end.0 - at.0).hypot(end.1 - at.1);
                let radius = rx.abs().max(ry.abs()).max(chord / 2.0);
                if !(radius.is_finite() && radius <= MAX_ARC_RADIUS) {
                    return Err(Error::runtime(format!(
                        "cannot render this SVG: it has an arc of radius {radius:e}, more than the {MAX_ARC_RADIUS:e} scribgen renders (is the file corrupt?)"
                    )));
                }
                at = end;
            }
        }
    }
    Ok(())
}

/// Runs `f` (usvg's parsing or resvg's rendering) turning a panic inside
/// it into an error ([`crate::limits::no_panic`]): upstream panics on
/// hostile geometry (tiny-skia asserts and unwraps on NaN and huge
/// coordinates, linebender/tiny-skia#167) must not end the process.
fn guarded<T>(f: impl FnOnce() -> Result<T, Error>) -> Result<T, Error> {
    crate::limits::no_panic(
        "cannot render this drawing: the SVG renderer failed on its geometry (is the file corrupt?)",
        f,
    )
}

/// The message of an XML parse failure of an SVG.
pub(crate) fn xml_error(e: roxmltree::Error) -> Error {
    match e {
        roxmltree::Error::NodesLimitReached => Error::runtime(format!(
            "cannot parse SVG: it has more than {MAX_SVG_NODES} XML nodes, more than any scribgen drawing"
        )),
        e => Error::runtime(format!("cannot parse SVG: {e}")),
    }
}

fn segment_count(group: &usvg::Group) -> usize {
    group
        .children()
        .iter()
        .map(|node| match node {
            usvg::Node::Group(g) => segment_count(g),
            usvg::Node::Path(p) => p.data().verbs().len(),
            _ => 0,
        })
        .sum()
}

/// The work of rendering `group`'s strokes through `transform`: per
/// segment, its control polygon's length in device pixels + 1, times the
/// stroke's device width + 2 (fills count their bounding box's area, and
/// groups drawn on a layer of their own the layer's area).
fn render_work(group: &usvg::Group, transform: Affine) -> f64 {
    let mut work = 0.0;
    for node in group.children() {
        match node {
            usvg::Node::Group(g) => {
                // A group with opacity, a clip or a blend mode is drawn on
                // a layer of its own and composited: its area again.
                if g.should_isolate()
                    && let Some(b) = g.abs_layer_bounding_box()
                {
                    let r = transform.transform_rect_bbox(kurbo::Rect::new(
                        b.left() as f64,
                        b.top() as f64,
                        b.right() as f64,
                        b.bottom() as f64,
                    ));
                    work += r.area();
                }
                work += render_work(g, transform);
            }
            usvg::Node::Path(p) => {
                let ts = p.abs_transform();
                let m = transform
                    * Affine::new([ts.sx, ts.ky, ts.kx, ts.sy, ts.tx, ts.ty].map(f64::from));
                let scale = m.determinant().abs().sqrt();
                if let Some(stroke) = p.stroke() {
                    let width = stroke.width().get() as f64 * scale + 2.0;
                    let points = p.data().points();
                    let length: f64 = points
                        .windows(2)
                        .map(|w| {
                            let a = m * kurbo::Point::new(w[0].x as f64, w[0].y as f64);
                            let b = m * kurbo::Point::new(w[1].x as f64, w[1].y as f64);
                            a.distance(b) + 1.0
                        })
                        .sum();
                    work += length * width;
                }
                if p.fill().is_some() {
                    let b = p.data().bounds();
                    let r = m.transform_rect_bbox(kurbo::Rect::new(
                        b.left() as f64,
                        b.top() as f64,
                        b.right() as f64,
                        b.bottom() as f64,
                    ));
                    work += r.area();
                }
            }
            _ => {}
        }
    }
    work
}

/// Geometry may reach this many raster sizes beyond the raster before a
/// rendering is refused.
const MAX_RENDER_REACH: f64 = 1000.0;

/// usvg lays out a page sized in mm at 96 CSS pixels per inch; this maps its
/// pixels back to millimetres.
const MM_PER_CSS_PX: f64 = 25.4 / 96.0;

/// Renders `tree` (a page sized in mm, as scribgen writes them) into a
/// `width × height` pixmap through `mm_to_pixels`, over `background`
/// (None = transparent).
pub fn render(
    tree: &usvg::Tree,
    width: u32,
    height: u32,
    mm_to_pixels: Affine,
    background: Option<tiny_skia::Color>,
) -> Result<tiny_skia::Pixmap, Error> {
    // usvg computes bounding boxes lazily, with tiny-skia's stroker: the
    // checks below can panic on hostile geometry as the rendering can.
    guarded(|| render_unguarded(tree, width, height, mm_to_pixels, background))
}

fn render_unguarded(
    tree: &usvg::Tree,
    width: u32,
    height: u32,
    mm_to_pixels: Affine,
    background: Option<tiny_skia::Color>,
) -> Result<tiny_skia::Pixmap, Error> {
    let transform = mm_to_pixels * Affine::scale(MM_PER_CSS_PX);
    // tiny-skia 0.12 panics on paths reaching ~1e9 device pixels
    // (linebender/tiny-skia#167): refuse such geometry first.
    if let Some(bounds) = tree.root().abs_stroke_bounding_box() {
        let r = transform.transform_rect_bbox(kurbo::Rect::new(
            bounds.left() as f64,
            bounds.top() as f64,
            bounds.right() as f64,
            bounds.bottom() as f64,
        ));
        let reach = MAX_RENDER_REACH * f64::from(width.max(height)).max(1.0);
        if ![r.x0, r.y0, r.x1, r.y1].iter().all(|v| v.abs() <= reach) {
            return Err(Error::runtime(
                "the drawing has coordinates far outside its page: it cannot be rendered (is the file corrupt?)",
            ));
        }
    }
    let area = f64::from(width.max(1)) * f64::from(height.max(1));
    if area > MAX_RENDER_PIXELS as f64 {
        return Err(Error::runtime(format!(
            "cannot render a {width}×{height} raster: scribgen renders at most {MAX_RENDER_PIXELS} pixels (16384 × 16384)"
        )));
    }
    let work = render_work(tree.root(), transform);
    // NaN work (a degenerate transform) is refused too.
    if work.is_nan() || work > MAX_RENDER_COVERS * area.max(1e6) {
        return Err(Error::runtime(format!(
            "cannot render this drawing: its strokes would cover the {width}×{height} raster {:.0} times, more than the {MAX_RENDER_COVERS} scribgen renders (is the file corrupt?)",
            work / area
        )));
    }
    let mut pixmap = tiny_skia::Pixmap::new(width.max(1), height.max(1))
        .ok_or_else(|| Error::runtime(format!("cannot allocate a {width}×{height} raster")))?;
    if let Some(color) = background {
        pixmap.fill(color);
    }
    let [a, b, c, d, e, f] = transform.as_coeffs();
    let ts =
        tiny_skia::Transform::from_row(a as f32, b as f32, c as f32, d as f32, e as f32, f as f32);
    resvg::render(tree, ts, &mut pixmap.as_mut());
    Ok(pixmap)
}

/// Ink coverage per pixel in \[0, 1\] (the alpha of a rendering over a
/// transparent page), so every pen colour counts as ink.
pub fn coverage(pixmap: &tiny_skia::Pixmap) -> Vec<f32> {
    pixmap
        .pixels()
        .iter()
        .map(|p| p.alpha() as f32 / 255.0)
        .collect()
}

/// Renders SVG text back onto a `width × height` working raster, where
/// `frame` maps working pixels to the SVG's user units (mm): the darkness the
/// metrics compare with the target.
///
/// tiny-skia draws strokes thinner than one device pixel as hairlines whose
/// alpha only approximates their area (a 1 px line comes out ~20 % light),
/// and working-raster pens are often that thin. So the page is rendered at
/// `SUPERSAMPLE`× and box-averaged down: each working pixel gets the area
/// fraction the ink covers, the quantity the ink model defines.
pub fn svg_darkness(text: &str, width: u32, height: u32, frame: Affine) -> Result<Vec<f32>, Error> {
    let tree = parse_svg(text)?;
    let k = SUPERSAMPLE;
    let fine = render(
        &tree,
        width * k,
        height * k,
        Affine::scale(k as f64) * frame.inverse(),
        None,
    )?;
    Ok(box_average_alpha(&fine, k as usize))
}

/// [`box_average`] of [`coverage`], read straight from the pixmap's alpha
/// (same sums in the same order, so the same floats) without the
/// full-size coverage copy.
fn box_average_alpha(fine: &tiny_skia::Pixmap, k: usize) -> Vec<f32> {
    let fine_width = fine.width() as usize;
    let (w, h) = (fine_width / k, fine.height() as usize / k);
    let mut out = vec![0.0f32; w * h];
    for (fy, row) in fine.pixels().chunks_exact(fine_width).enumerate() {
        if fy / k >= h {
            break;
        }
        let out_row = &mut out[(fy / k) * w..(fy / k + 1) * w];
        for (fx, p) in row.iter().enumerate().take(w * k) {
            out_row[fx / k] += p.alpha() as f32 / 255.0;
        }
    }
    let norm = 1.0 / (k * k) as f32;
    out.iter_mut().for_each(|v| *v *= norm);
    out
}

/// Supersampling factor of [`svg_darkness`].
pub const SUPERSAMPLE: u32 = 4;

/// Means of `k × k` blocks of a `fine_width`-wide raster.
pub fn box_average(fine: &[f32], fine_width: usize, k: usize) -> Vec<f32> {
    let (w, h) = (fine_width / k, fine.len() / fine_width / k);
    let mut out = vec![0.0f32; w * h];
    for (fy, row) in fine.chunks_exact(fine_width).enumerate() {
        let out_row = &mut out[(fy / k) * w..(fy / k + 1) * w];
        for (fx, &v) in row.iter().enumerate().take(w * k) {
            out_row[fx / k] += v;
        }
    }
    let norm = 1.0 / (k * k) as f32;
    out.iter_mut().for_each(|v| *v *= norm);
    out
}
