//! The drawing as a plotter sees it: a page in millimetres, layers (one per
//! pen) and paths. Every writer (SVG, PNG, plotter languages) reads this one
//! model.

use kurbo::{Affine, BezPath, Point};
use serde::Serialize;

/// A pen: which slot it sits in, its colour and its line width.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Pen {
    /// 1-based pen number (the plotter's slot, the layer's leading number).
    pub number: u32,
    /// An SVG colour: a name such as `black` or `#rrggbb`.
    pub color: String,
    /// Line width in millimetres.
    pub width_mm: f64,
}

/// The paths one pen draws, in plotting order.
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    pub pen: Pen,
    /// Each path is one pen-down stroke, in millimetres on the page.
    pub paths: Vec<BezPath>,
}

/// A page with layers.
#[derive(Clone, Debug, PartialEq)]
pub struct Document {
    pub width_mm: f64,
    pub height_mm: f64,
    pub layers: Vec<Layer>,
    /// Maps the working raster (pixels) onto the page (mm).
    pub frame: Affine,
    /// Key/value facts kept in the SVG metadata (generator, seed, statistics).
    pub metadata: Vec<(String, String)>,
}

impl Document {
    /// Total drawn length in millimetres.
    pub fn pen_down_mm(&self) -> f64 {
        use kurbo::ParamCurveArclen;
        self.layers
            .iter()
            .flat_map(|l| &l.paths)
            .flat_map(|p| p.segments())
            .map(|s| s.arclen(1e-3))
            .sum()
    }

    /// Pen-up travel in millimetres: from the end of each path to the start
    /// of the next, within each layer and across layers.
    pub fn pen_up_mm(&self) -> f64 {
        let mut travel = 0.0;
        let mut at: Option<Point> = None;
        for path in self.layers.iter().flat_map(|l| &l.paths) {
            let (Some(start), Some(end)) = (first_point(path), last_point(path)) else {
                continue;
            };
            if let Some(p) = at {
                travel += p.distance(start);
            }
            at = Some(end);
        }
        travel
    }

    /// Number of pen-down strokes.
    pub fn path_count(&self) -> usize {
        self.layers.iter().map(|l| l.paths.len()).sum()
    }
}

/// The first point of a path.
pub fn first_point(path: &BezPath) -> Option<Point> {
    path.elements().first().and_then(|e| e.end_point())
}

/// The last point of a path.
pub fn last_point(path: &BezPath) -> Option<Point> {
    path.elements().last().and_then(|e| e.end_point())
}

/// A polyline through `points`, as a path.
pub fn polyline(points: &[Point]) -> BezPath {
    let mut path = BezPath::new();
    if let Some((&first, rest)) = points.split_first() {
        path.move_to(first);
        for &p in rest {
            path.line_to(p);
        }
    }
    path
}
