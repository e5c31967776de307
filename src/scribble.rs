//! From the optimiser's point sequences to the plotter's document: each run
//! becomes a pen layer on the laid-out page; its points are cut at pen-up
//! jumps, mapped to millimetres, smoothed, joined where strokes meet,
//! ordered to cut pen-up travel, and split for ink refills.

use crate::Error;
use crate::compose::{RunSpec, Strokes};
use crate::config::Config;
use crate::document::{Document, Layer};
use crate::evaluate::metrics::Quality;
use crate::layout::Layout;
use crate::optimize::RunResult;
use crate::target::Target;
use crate::vector::order::{join, order};
use crate::vector::smooth::{Smoothing, smooth};
use crate::vector::split::{split_by_length, split_jumps};
use kurbo::{BezPath, Point};

/// Strokes whose ends lie this close are joined into one, mm.
pub const JOIN_TOLERANCE_MM: f64 = 0.1;

/// The document of `runs` (one layer each) on `layout`, each with its
/// layer of the tone's `shading` ([`crate::shade`]).
pub fn document(
    runs: &[RunResult],
    shading: &[Strokes],
    layout: &Layout,
    config: &Config,
    specs: &[RunSpec],
) -> Result<Document, Error> {
    document_of(
        runs.iter().map(|r| r.points.clone()).collect(),
        shading,
        layout,
        config,
        specs,
    )
}

/// The document as it was after global generation `g` (generations counted
/// across runs): for animation frames. The shading grows with the
/// generations, point by point along its strokes in their order (a stroke
/// may hold most of it), so a frame shows as much of it as of the line.
#[cfg(feature = "cli")]
pub fn document_at(
    runs: &[RunResult],
    shading: &[Strokes],
    g: usize,
    layout: &Layout,
    config: &Config,
    specs: &[RunSpec],
) -> Result<Document, Error> {
    // Generation g is the (g + 1)-th: after the last, all of the shading.
    let total: usize = runs.iter().map(|r| r.stats.len()).sum();
    let all: usize = shading.iter().flatten().map(Vec::len).sum();
    let mut left = match total {
        0 => all,
        _ => all * (g + 1).min(total) / total,
    };
    // The layers' shading in layer order, as the plotter draws it.
    let mut shown = Vec::with_capacity(shading.len());
    for layer in shading {
        let mut strokes = Vec::new();
        for stroke in layer {
            if left == 0 {
                break;
            }
            let take = stroke.len().min(left);
            strokes.push(stroke[..take].to_vec());
            left -= take;
        }
        shown.push(strokes);
    }
    let shading = &shown[..];
    let mut offset = 0;
    let mut paths = Vec::with_capacity(runs.len());
    for run in runs {
        paths.push(match g.checked_sub(offset) {
            Some(local) => run.points_at(local),
            None => Vec::new(),
        });
        offset += run.stats.len();
    }
    document_of(paths, shading, layout, config, specs)
}

/// Most strokes (paths) a document may have after `--split-dist`.
pub const MAX_PATHS: usize = 1_000_000;

/// The length of `path`'s control polygon, mm: at least its arc length.
fn polygon_mm(path: &BezPath) -> f64 {
    let mut at: Option<Point> = None;
    let mut length = 0.0;
    let mut visit = |p: Point, at: &mut Option<Point>| {
        if let Some(q) = *at {
            length += q.distance(p);
        }
        *at = Some(p);
    };
    for el in path.elements() {
        match *el {
            kurbo::PathEl::MoveTo(p) => at = Some(p),
            kurbo::PathEl::LineTo(p) => visit(p, &mut at),
            kurbo::PathEl::QuadTo(a, b) => {
                visit(a, &mut at);
                visit(b, &mut at);
            }
            kurbo::PathEl::CurveTo(a, b, c) => {
                visit(a, &mut at);
                visit(b, &mut at);
                visit(c, &mut at);
            }
            kurbo::PathEl::ClosePath => {}
        }
    }
    length
}

fn document_of(
    runs: Vec<Vec<Point>>,
    shading: &[Strokes],
    layout: &Layout,
    config: &Config,
    specs: &[RunSpec],
) -> Result<Document, Error> {
    let smoothing = config.smoothing(layout.mm_per_px());
    let frame = layout.frame();
    let max_jump_px = config.max_jump_mm.map(|mm| mm / layout.mm_per_px());
    let to_path = |stroke: &[Point], smoothing: Smoothing| {
        let mm: Vec<Point> = stroke.iter().map(|&p| frame * p).collect();
        smooth(&mm, smoothing)
    };
    let layers = runs
        .iter()
        .zip(specs)
        .enumerate()
        .map(|(k, (points, _))| -> Result<Layer, Error> {
            let shading = shading.get(k).map_or(&[][..], |s| &s[..]);
            let pen_mm = config.pen_of_layer(k, layout).width_mm;
            let fine = shading_smoothing(smoothing, pen_mm);
            let strokes: Vec<BezPath> = match max_jump_px {
                // One line: the features' line goes on from the shading's.
                None if !shading.is_empty() => {
                    vec![to_path(&[shading.concat(), points.clone()].concat(), fine)]
                }
                _ => shading
                    .iter()
                    .map(|stroke| to_path(stroke, fine))
                    .chain(
                        split_jumps(points, max_jump_px.unwrap_or(f64::INFINITY))
                            .iter()
                            .map(|stroke| to_path(stroke, smoothing)),
                    )
                    .filter(|p| p.elements().len() > 1)
                    .collect(),
            };
            // Join strokes that meet, order them to cut pen-up travel, and
            // only then cut them for refills (joining would undo the cuts).
            let ordered = order(join(strokes, JOIN_TOLERANCE_MM));
            let paths = match config.split_dist_mm {
                Some(d) => {
                    // Refills cut a stroke every d mm: bound the pieces
                    // first (by the control polygons, at least the length).
                    let reach: f64 = ordered.iter().map(polygon_mm).sum();
                    let pieces = reach / d + ordered.len() as f64;
                    if pieces > MAX_PATHS as f64 {
                        return Err(Error::usage(format!(
                            "--split-dist {d} mm would cut the drawing into about {pieces:.0} strokes, more than the {MAX_PATHS} allowed: use a longer --split-dist"
                        )));
                    }
                    ordered.iter().flat_map(|p| split_by_length(p, d)).collect()
                }
                None => ordered,
            };
            Ok(Layer {
                pen: config.pen_of_layer(k, layout),
                paths,
            })
        })
        .collect::<Result<Vec<_>, Error>>()?;
    Ok(Document {
        width_mm: layout.width_mm(),
        height_mm: layout.height_mm(),
        layers,
        frame,
        metadata: Vec::new(),
    })
}

/// The smoothing of the shading's strokes: the line's own, a fit no
/// looser than a quarter of the pen (a working pixel, the line's
/// tolerance, is wider than the meander's spacing, and would iron its
/// loops flat).
fn shading_smoothing(line: Smoothing, pen_mm: f64) -> Smoothing {
    match line {
        Smoothing::Fit { tolerance_mm } => Smoothing::Fit {
            tolerance_mm: tolerance_mm.min(pen_mm / 4.0),
        },
        other => other,
    }
}

/// The facts kept in the SVG's metadata: enough to reproduce the drawing and
/// to place it back on the image (`eval`), plus its statistics.
pub fn metadata(
    config: &Config,
    target: &Target,
    layout: &Layout,
    quality: &Quality,
    smoothed: Option<&Quality>,
    doc: &Document,
) -> Vec<(String, String)> {
    let frame = layout.frame().as_coeffs().map(|c| c.to_string()).join(" ");
    let mut facts = vec![
        (
            "generator".into(),
            format!("scribgen {}", env!("CARGO_PKG_VERSION")),
        ),
        ("seed".into(), config.seed.to_string()),
        (
            "config".into(),
            serde_json::to_string(&config.recorded()).expect("config serialises"),
        ),
        (
            "working_size".into(),
            format!("{}x{}", target.width(), target.height()),
        ),
        ("frame".into(), frame),
        ("resolution".into(), config.target.resolution.to_string()),
        ("sigma".into(), config.target.sigma.to_string()),
        ("peak".into(), target.peak().to_string()),
        (
            "style".into(),
            serde_json::to_string(&config.style)
                .expect("a style serialises")
                .trim_matches('"')
                .to_string(),
        ),
        ("coverage".into(), format!("{:.4}", quality.coverage)),
        ("precision".into(), format!("{:.4}", quality.precision)),
        ("knots".into(), format!("{:.4}", quality.knots)),
        ("ink".into(), format!("{:.5}", quality.ink)),
        ("psnr".into(), format!("{:.3}", quality.psnr)),
        ("edge_f1_r1".into(), format!("{:.4}", quality.edge_r1.f1)),
        ("pen_down_mm".into(), format!("{:.1}", doc.pen_down_mm())),
        ("pen_up_mm".into(), format!("{:.1}", doc.pen_up_mm())),
        ("paths".into(), doc.path_count().to_string()),
    ];
    if let Some(s) = smoothed {
        facts.push(("coverage_smoothed".into(), format!("{:.4}", s.coverage)));
        facts.push(("edge_f1_r1_smoothed".into(), format!("{:.4}", s.edge_r1.f1)));
    }
    facts
}
