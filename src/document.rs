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
    /// The pen that draws the layer.
    pub pen: Pen,
    /// Each path is one pen-down stroke, in millimetres on the page.
    pub paths: Vec<BezPath>,
}

/// A page with layers.
#[derive(Clone, Debug, PartialEq)]
pub struct Document {
    /// Page width, mm.
    pub width_mm: f64,
    /// Page height, mm.
    pub height_mm: f64,
    /// One layer per pen, in plotting order.
    pub layers: Vec<Layer>,
    /// Maps the working raster (pixels) onto the page (mm).
    pub frame: Affine,
    /// Key/value facts kept in the SVG metadata (generator, seed, statistics).
    pub metadata: Vec<(String, String)>,
}

impl Document {
    /// How many pen colours its layers use (letter case aside).
    pub fn colour_count(&self) -> usize {
        let colours = self.layers.iter().map(|l| l.pen.color.to_ascii_lowercase());
        colours.collect::<std::collections::BTreeSet<_>>().len()
    }

    /// Total drawn length in millimetres.
    pub fn pen_down_mm(&self) -> f64 {
        use kurbo::ParamCurveArclen;
        self.layers
            .iter()
            .flat_map(|l| &l.paths)
            .flat_map(|p| p.segments())
            .map(|s| s.arclen(1e-3))
            // From +0: an empty sum of floats is -0, printed "-0".
            .fold(0.0, |total, length| total + length)
    }

    /// Cubic Bézier segments over all paths (what `--smooth fit` reduces).
    pub fn cubic_count(&self) -> usize {
        self.layers
            .iter()
            .flat_map(|l| &l.paths)
            .flat_map(|p| p.elements())
            .filter(|e| matches!(e, kurbo::PathEl::CurveTo(..)))
            .count()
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

/// Colours of the default pens, in layer order: distinct on paper and in
/// previews.
pub const DEFAULT_COLORS: [&str; 8] = [
    "black", "#c02020", "#2060c0", "#20a040", "#e08000", "#8040c0", "#00a0a0", "#806040",
];

/// A pen as the user asks for it: colour and width in mm.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PenSpec {
    /// An SVG colour: a CSS name, `#rgb` or `#rrggbb` ([`COLOR_FORMS`]).
    pub color: String,
    /// Line width, mm, from [`MIN_PEN_MM`] to [`MAX_PEN_MM`].
    pub width_mm: f64,
}

impl PenSpec {
    /// Parses `"black:0.3,#c02020:0.5"`: comma-separated `colour:width_mm`,
    /// each pen checked by [`PenSpec::check`].
    pub fn parse_list(text: &str) -> Result<Vec<PenSpec>, crate::Error> {
        let bad = |item: &str, why: &str| {
            crate::Error::usage(format!(
                "--pens '{item}': {why}; write pens as colour:width_mm, e.g. \"black:0.3,#c02020:0.5\""
            ))
        };
        text.split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|item| {
                let (color, width) = item.rsplit_once(':').ok_or_else(|| bad(item, "no width"))?;
                let width_mm: f64 = width
                    .trim()
                    .parse()
                    .map_err(|_| bad(item, "the width is not a number"))?;
                let pen = PenSpec {
                    color: color.trim().to_string(),
                    width_mm,
                };
                pen.check()?;
                Ok(pen)
            })
            .collect::<Result<Vec<_>, _>>()
            .and_then(|pens| {
                if pens.is_empty() {
                    Err(bad(text, "no pens given"))
                } else {
                    Ok(pens)
                }
            })
    }

    /// Checks a pen, from `--pens`, a preset or a library call alike: a
    /// width from [`MIN_PEN_MM`] to [`MAX_PEN_MM`] and a colour of one of
    /// the accepted forms ([`COLOR_FORMS`]).
    pub fn check(&self) -> Result<(), crate::Error> {
        let item = format!("{}:{}", self.color, self.width_mm);
        let bad = |why: String| crate::Error::usage(format!("--pens '{item}': {why}"));
        if !(self.width_mm.is_finite() && (MIN_PEN_MM..=MAX_PEN_MM).contains(&self.width_mm)) {
            return Err(bad(format!(
                "the width must be from {MIN_PEN_MM} to {MAX_PEN_MM} mm"
            )));
        }
        if !is_color(&self.color) {
            return Err(bad(format!(
                "unknown colour '{}': use {COLOR_FORMS}",
                self.color
            )));
        }
        Ok(())
    }
}

/// Narrowest and widest pen, mm.
pub const MIN_PEN_MM: f64 = 0.01;
/// Widest pen, mm.
pub const MAX_PEN_MM: f64 = 20.0;

/// The colour forms a pen accepts, for messages.
pub const COLOR_FORMS: &str =
    "a CSS colour name (such as black, navy or firebrick), #rgb or #rrggbb";

/// An SVG colour scribgen writes as is and every renderer reads alike: a
/// CSS colour name (the SVG/CSS named colours, any letter case;
/// `transparent` is no pen) or `#rgb` / `#rrggbb`.
pub fn is_color(s: &str) -> bool {
    match s.strip_prefix('#') {
        Some(hex) => {
            (hex.len() == 3 || hex.len() == 6) && hex.chars().all(|c| c.is_ascii_hexdigit())
        }
        None => {
            !s.is_empty()
                && s.chars().all(|c| c.is_ascii_alphabetic())
                && !s.eq_ignore_ascii_case("transparent")
                && s.parse::<svgtypes::Color>().is_ok()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pens_parse_and_refuse_nonsense() {
        let pens = PenSpec::parse_list("black:0.3, #c02020:0.5").unwrap();
        assert_eq!(pens.len(), 2);
        assert_eq!(
            pens[1],
            PenSpec {
                color: "#c02020".into(),
                width_mm: 0.5
            }
        );
        for bad in [
            "black",
            "black:x",
            "black:-1",
            "bl@ck:0.3",
            "#12:0.3",
            "",
            "notacolour:0.3",
            "blak:0.3",
            "transparent:0.3",
            ":0.3",
            "black:nan",
            "black:1e300",
        ] {
            let err = PenSpec::parse_list(bad).unwrap_err();
            assert!(err.message.contains("--pens"), "{bad}: {}", err.message);
        }
        let err = PenSpec::parse_list("notacolour:0.3").unwrap_err();
        assert!(err.message.contains(COLOR_FORMS), "{}", err.message);
        for good in ["black", "Navy", "FIREBRICK", "steelblue", "#abc", "#A0b1C2"] {
            assert!(is_color(good), "{good}");
        }
    }
}
