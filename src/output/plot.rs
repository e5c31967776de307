//! A document placed on a plotter's paper, shared by the plotter-language
//! writers (and, inverted, by the HP-GL reader): the page→plotter mapping,
//! flattening to pen strokes on the writer's grid, and the safety rule that
//! no coordinate outside the paper's plottable range is ever written. A
//! drawing that does not fit is refused with the amount, or, when asked,
//! scaled into the range; never clipped, since silent clipping loses parts of
//! the drawing without a word.

use crate::Error;
use crate::document::Document;
use crate::profile::{Paper, Profile};
use kurbo::{Affine, BezPath, PathEl, Point, Rect, Size, Vec2};

/// How a document is turned into plotter commands.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotOptions {
    /// HP-GL only: relative coordinates (`PR`), which make smaller files for
    /// the plotter's small buffer.
    pub relative: bool,
    /// Largest distance (mm) between a curve and the straight segments that
    /// replace it.
    pub flatten_mm: f64,
    /// Scale a drawing that leaves the plottable range down, uniformly, and
    /// centre it there, instead of refusing it.
    pub fit_plottable: bool,
}

impl Default for PlotOptions {
    fn default() -> Self {
        Self {
            relative: false,
            flatten_mm: 0.1,
            fit_plottable: false,
        }
    }
}

/// Where the page lies in a plotter's coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlotterFrame {
    /// Page millimetres (origin top-left, y down) → plotter units.
    pub mm_to_plotter: Affine,
    /// The page placed.
    pub page_mm: Size,
}

impl PlotterFrame {
    /// Puts a `page_mm` page on `paper`, top-left corners together. A
    /// portrait page on landscape paper (or the reverse) is turned a quarter,
    /// its top to the paper's left, as vpype does; then the paper's
    /// `rotate_180`, origin, y direction and the profile's unit apply.
    pub fn new(profile: &Profile, paper: &Paper, page_mm: Size) -> Self {
        let [paper_w, paper_h] = paper.size_mm;
        // (landscape, portrait); a square is neither.
        let orientation = |w: f64, h: f64| (w > h, w < h);
        let (page_wide, page_tall) = orientation(page_mm.width, page_mm.height);
        let (paper_wide, paper_tall) = orientation(paper_w, paper_h);
        let turn = if (page_wide && paper_tall) || (page_tall && paper_wide) {
            // (x, y) → (y, paper_h − x)
            Affine::new([0.0, -1.0, 1.0, 0.0, 0.0, paper_h])
        } else {
            Affine::IDENTITY
        };
        let rotate_180 = if paper.rotate_180 {
            Affine::new([-1.0, 0.0, 0.0, -1.0, paper_w, paper_h])
        } else {
            Affine::IDENTITY
        };
        let [ox, oy] = paper.origin_mm;
        let y_sign = if paper.y_up { -1.0 } else { 1.0 };
        let to_units = Affine::scale_non_uniform(1.0 / profile.unit_mm, y_sign / profile.unit_mm);
        Self {
            mm_to_plotter: to_units * Affine::translate((-ox, -oy)) * rotate_180 * turn,
            page_mm,
        }
    }

    /// Plotter units → page millimetres.
    pub fn plotter_to_mm(&self) -> Affine {
        self.mm_to_plotter.inverse()
    }

    /// The paper's plottable range, in page millimetres.
    pub fn plottable_mm(&self, paper: &Paper) -> Rect {
        self.plotter_to_mm().transform_rect_bbox(range_rect(paper))
    }

    /// Which edge of the page lies in plotter direction `towards`.
    fn page_side(&self, towards: Vec2) -> &'static str {
        let [a, b, c, d, _, _] = self.plotter_to_mm().as_coeffs();
        let v = Affine::new([a, b, c, d, 0.0, 0.0]) * towards.to_point();
        match (v.x.abs() >= v.y.abs(), v.x > 0.0, v.y > 0.0) {
            (true, false, _) => "left",
            (true, true, _) => "right",
            (false, _, false) => "top",
            (false, _, true) => "bottom",
        }
    }
}

/// One pen-down stroke in plotter units.
#[derive(Clone, Debug, PartialEq)]
pub struct Stroke {
    /// The pen number (the document layer's, before any wrapping).
    pub pen: u32,
    /// The points the pen goes through; a single point is a dot.
    pub points: Vec<Point>,
}

/// Everything a writer puts on the plotter, in plotter units on its grid and
/// inside the paper's range.
#[derive(Clone, Debug, PartialEq)]
pub struct Placed {
    /// The pen-down strokes, in plotting order.
    pub strokes: Vec<Stroke>,
    /// Where the pen goes, up, at the end.
    pub park: Option<Point>,
}

/// The document's strokes and the park position in plotter units, on a grid
/// of `1 / steps_per_unit` units, consecutive equal points dropped, every
/// point inside the paper's range: or a usage error saying by how much and
/// where the drawing leaves it (unless `options.fit_plottable`). The one gate
/// every written coordinate passes.
pub fn place(
    doc: &Document,
    profile: &Profile,
    paper: &Paper,
    options: &PlotOptions,
    steps_per_unit: f64,
) -> Result<Placed, Error> {
    let park = paper
        .park
        .map(|[x, y]| snap_point(Point::new(x, y), steps_per_unit));
    // The range includes its limits (kurbo's `Rect::contains` does not).
    let inside = |p: Point| {
        (paper.x_range[0]..=paper.x_range[1]).contains(&p.x)
            && (paper.y_range[0]..=paper.y_range[1]).contains(&p.y)
    };
    if let Some(p) = park
        && !inside(p)
    {
        return Err(Error::usage(format!(
            "plotter profile '{}': paper {} parks the pen at {}, {}, outside its range: move park inside x_range and y_range",
            profile.name, paper.name, p.x, p.y
        )));
    }
    let strokes = strokes(doc, profile, paper, options, steps_per_unit)?;
    Ok(Placed { strokes, park })
}

fn strokes(
    doc: &Document,
    profile: &Profile,
    paper: &Paper,
    options: &PlotOptions,
    steps_per_unit: f64,
) -> Result<Vec<Stroke>, Error> {
    if !(options.flatten_mm.is_finite() && options.flatten_mm > 0.0) {
        return Err(Error::usage(format!(
            "flatten tolerance {} mm is not a positive length: use a value such as 0.1",
            options.flatten_mm
        )));
    }
    // Pen 0 is `SP0`, no pen at all: a layer drawn with it would be lost.
    if let Some(i) = doc.layers.iter().position(|l| l.pen.number == 0) {
        return Err(Error::usage(format!(
            "layer {} has pen number 0, which plotters read as 'no pen': number pens from 1",
            i + 1
        )));
    }
    let frame = PlotterFrame::new(profile, paper, Size::new(doc.width_mm, doc.height_mm));
    let mut strokes = Vec::new();
    for layer in &doc.layers {
        for path in &layer.paths {
            for line in flatten(path, options.flatten_mm) {
                strokes.push(Stroke {
                    pen: layer.pen.number,
                    points: line.into_iter().map(|p| frame.mm_to_plotter * p).collect(),
                });
            }
        }
    }
    if strokes
        .iter()
        .flat_map(|s| &s.points)
        .any(|p| !(p.x.is_finite() && p.y.is_finite()))
    {
        return Err(Error::runtime(
            "the drawing has a coordinate that is not a finite number: it cannot be plotted",
        ));
    }
    let snapped = snap(&strokes, steps_per_unit);
    match overflow(&snapped, paper) {
        None => Ok(snapped),
        Some(_) if options.fit_plottable => {
            let fitted = snap(&fit(&strokes, paper, steps_per_unit), steps_per_unit);
            match overflow(&fitted, paper) {
                None => Ok(fitted),
                Some(by) => Err(does_not_fit(&frame, profile, paper, by)),
            }
        }
        Some(by) => Err(does_not_fit(&frame, profile, paper, by)),
    }
}

/// The plotter's pen slot for document pen `pen` (1-based, as [`place`]
/// ensures): numbers wrap at the profile's pen count, so pen 7 on a six-pen
/// plotter is pen 1. A profile built by hand with no pens counts as one.
pub fn pen_slot(pen: u32, profile: &Profile) -> u32 {
    pen.saturating_sub(1) % profile.pens.max(1) + 1
}

/// `path` as polylines in mm, one per subpath; a closed subpath returns to
/// its start, a lone move draws nothing.
fn flatten(path: &BezPath, tolerance: f64) -> Vec<Vec<Point>> {
    let mut lines: Vec<Vec<Point>> = Vec::new();
    let mut current: Vec<Point> = Vec::new();
    kurbo::flatten(path.iter(), tolerance, |el| match el {
        PathEl::MoveTo(p) => {
            if current.len() > 1 {
                lines.push(std::mem::take(&mut current));
            }
            current = vec![p];
        }
        PathEl::LineTo(p) => current.push(p),
        PathEl::ClosePath => {
            if let Some(&start) = current.first() {
                current.push(start);
            }
        }
        // kurbo's flattening only emits moves, lines and closes.
        PathEl::QuadTo(..) | PathEl::CurveTo(..) => {}
    });
    if current.len() > 1 {
        lines.push(current);
    }
    lines
}

/// Rounds every point to the grid (before anything is differenced, so
/// relative output cannot drift) and drops repeats, which would be
/// zero-length pen moves.
fn snap(strokes: &[Stroke], steps_per_unit: f64) -> Vec<Stroke> {
    strokes
        .iter()
        .map(|s| {
            let mut points: Vec<Point> = s
                .points
                .iter()
                .map(|&p| snap_point(p, steps_per_unit))
                .collect();
            points.dedup();
            Stroke { pen: s.pen, points }
        })
        .collect()
}

fn snap_point(p: Point, steps_per_unit: f64) -> Point {
    let round = |v: f64| (v * steps_per_unit).round() / steps_per_unit;
    Point::new(round(p.x), round(p.y))
}

/// Scales `strokes` down (never up) and centres them in the range, shrunk to
/// the grid so that rounding cannot push a point out again.
fn fit(strokes: &[Stroke], paper: &Paper, steps_per_unit: f64) -> Vec<Stroke> {
    let Some(bounds) = bounds(strokes) else {
        return strokes.to_vec();
    };
    let range = range_rect(paper);
    let target = Rect::new(
        (range.x0 * steps_per_unit).ceil() / steps_per_unit,
        (range.y0 * steps_per_unit).ceil() / steps_per_unit,
        (range.x1 * steps_per_unit).floor() / steps_per_unit,
        (range.y1 * steps_per_unit).floor() / steps_per_unit,
    );
    let ratio = |room: f64, need: f64| {
        if need > 0.0 {
            room / need
        } else {
            f64::INFINITY
        }
    };
    let scale = 1f64
        .min(ratio(target.width(), bounds.width()))
        .min(ratio(target.height(), bounds.height()));
    let place = Affine::translate(target.center().to_vec2())
        * Affine::scale(scale)
        * Affine::translate(-bounds.center().to_vec2());
    strokes
        .iter()
        .map(|s| Stroke {
            pen: s.pen,
            points: s.points.iter().map(|&p| place * p).collect(),
        })
        .collect()
}

fn bounds(strokes: &[Stroke]) -> Option<Rect> {
    let mut points = strokes.iter().flat_map(|s| &s.points);
    let first = *points.next()?;
    Some(points.fold(Rect::from_points(first, first), |r, &p| r.union_pt(p)))
}

fn range_rect(paper: &Paper) -> Rect {
    Rect::new(
        paper.x_range[0],
        paper.y_range[0],
        paper.x_range[1],
        paper.y_range[1],
    )
}

/// How far (plotter units) the strokes leave the range past its low x, high
/// x, low y and high y limits; `None` when they stay inside.
fn overflow(strokes: &[Stroke], paper: &Paper) -> Option<[f64; 4]> {
    let b = bounds(strokes)?;
    let r = range_rect(paper);
    let by = [r.x0 - b.x0, b.x1 - r.x1, r.y0 - b.y0, b.y1 - r.y1].map(|v| v.max(0.0));
    by.iter().any(|&v| v > 0.0).then_some(by)
}

fn does_not_fit(frame: &PlotterFrame, profile: &Profile, paper: &Paper, by: [f64; 4]) -> Error {
    let directions = [
        Vec2::new(-1.0, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(0.0, -1.0),
        Vec2::new(0.0, 1.0),
    ];
    let sides: Vec<String> = by
        .iter()
        .zip(directions)
        .filter(|(units, _)| **units > 0.0)
        .map(|(units, towards)| {
            format!(
                "{:.2} mm past the {} edge",
                units * profile.unit_mm,
                frame.page_side(towards)
            )
        })
        .collect();
    let area = frame.plottable_mm(paper);
    Error::usage(format!(
        "the drawing leaves the plottable area of {} paper {} by {} of that area \
         (plottable: x {:.1} to {:.1} mm, y {:.1} to {:.1} mm from the page's top-left): \
         use --fit-plottable to scale it into the area, a larger margin, or another paper",
        profile.name,
        paper.name,
        sides.join(" and "),
        area.x0,
        area.x1,
        area.y0,
        area.y1
    ))
}

/// Drawings shared by the plotter writers' and reader's tests.
#[cfg(test)]
pub(crate) mod fixtures {
    use crate::document::{Document, Layer, Pen, polyline};
    use kurbo::{Affine, BezPath, Point};
    use rand::RngExt;

    pub fn pen(number: u32) -> Pen {
        Pen {
            number,
            color: "black".into(),
            width_mm: 0.3,
        }
    }

    /// The fixed drawing of the golden files: a right angle, a dot, and a
    /// closed cubic with a second pen.
    pub fn tiny(width_mm: f64, height_mm: f64) -> Document {
        let mut cubic = BezPath::new();
        cubic.move_to((40.0, 40.0));
        cubic.curve_to((45.0, 30.0), (55.0, 50.0), (60.0, 40.0));
        cubic.close_path();
        let p = |x: f64, y: f64| Point::new(x, y);
        Document {
            width_mm,
            height_mm,
            layers: vec![
                Layer {
                    pen: pen(1),
                    paths: vec![
                        polyline(&[p(20.0, 20.0), p(30.0, 20.0), p(30.0, 30.0)]),
                        polyline(&[p(35.0, 25.0), p(35.0, 25.0)]),
                    ],
                },
                Layer {
                    pen: pen(2),
                    paths: vec![cubic],
                },
            ],
            frame: Affine::IDENTITY,
            metadata: vec![],
        }
    }

    /// Polylines and cubics on a `w × h` page with every control point
    /// inside `margin`.
    pub fn random_drawing(
        rng: &mut rand::rngs::Xoshiro256PlusPlus,
        w: f64,
        h: f64,
        margin: f64,
    ) -> Document {
        let margin = margin.min(w / 2.0 - 1.0).min(h / 2.0 - 1.0);
        let mut at = || {
            Point::new(
                rng.random_range(margin..w - margin),
                rng.random_range(margin..h - margin),
            )
        };
        let mut paths = Vec::new();
        for _ in 0..3 {
            let line: Vec<Point> = (0..12).map(|_| at()).collect();
            paths.push(polyline(&line));
            let mut cubic = BezPath::new();
            cubic.move_to(at());
            cubic.curve_to(at(), at(), at());
            paths.push(cubic);
        }
        Document {
            width_mm: w,
            height_mm: h,
            layers: vec![Layer { pen: pen(1), paths }],
            frame: Affine::IDENTITY,
            metadata: vec![],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::document::{Layer, Pen, polyline};

    fn profile(name: &str) -> Profile {
        Profile::builtin(name).unwrap()
    }

    fn assert_near(a: Point, b: Point) {
        assert!(a.distance(b) < 1e-6, "{a:?} vs {b:?}");
    }

    /// One-layer document of `lines` on a `w × h` page.
    fn doc(w: f64, h: f64, lines: &[&[(f64, f64)]]) -> Document {
        Document {
            width_mm: w,
            height_mm: h,
            layers: vec![Layer {
                pen: Pen {
                    number: 1,
                    color: "black".into(),
                    width_mm: 0.3,
                },
                paths: lines
                    .iter()
                    .map(|l| {
                        polyline(&l.iter().map(|&(x, y)| Point::new(x, y)).collect::<Vec<_>>())
                    })
                    .collect(),
            }],
            frame: Affine::IDENTITY,
            metadata: vec![],
        }
    }

    #[test]
    fn hp_origin_is_at_the_lower_left_with_y_up() {
        let hp = profile("hp7475a");
        let a4 = hp.paper("a4").unwrap();
        let frame = PlotterFrame::new(&hp, a4, Size::new(297.0, 210.0));
        // The origin sits 10 mm from the left, 206 mm from the top.
        assert_near(frame.mm_to_plotter * Point::new(10.0, 206.0), Point::ZERO);
        // One unit right is 0.02488 mm right; one unit up is 0.02488 mm up.
        assert_near(
            frame.mm_to_plotter * Point::new(10.0 + 0.02488 * 100.0, 206.0 - 0.02488 * 50.0),
            Point::new(100.0, 50.0),
        );
        assert_near(
            frame.plotter_to_mm() * (frame.mm_to_plotter * Point::new(3.0, 4.0)),
            Point::new(3.0, 4.0),
        );
    }

    #[test]
    fn rotate_180_puts_the_origin_at_the_far_corner() {
        let sm = profile("roland-sketchmate");
        let a4 = sm.paper("a4").unwrap();
        let frame = PlotterFrame::new(&sm, a4, Size::new(297.0, 210.0));
        // Turned by 180° and flipped: x runs leftwards and y downwards from
        // the page's top-right corner.
        assert_near(frame.mm_to_plotter * Point::new(297.0, 0.0), Point::ZERO);
        assert_near(
            frame.mm_to_plotter * Point::new(10.0, 10.0),
            Point::new(11480.0, 400.0),
        );
        assert_near(
            frame.mm_to_plotter * Point::new(287.0, 200.0),
            Point::new(400.0, 8000.0),
        );
    }

    #[test]
    fn portrait_page_on_landscape_paper_turns_a_quarter() {
        let hp = profile("hp7550a");
        let a4 = hp.paper("a4").unwrap();
        let frame = PlotterFrame::new(&hp, a4, Size::new(210.0, 297.0));
        // Page (x, y) → paper (y, 210 − x) → minus origin (12, 206) → y up.
        let at = |x: f64, y: f64| frame.mm_to_plotter * Point::new(x, y);
        assert_near(at(4.0, 12.0), Point::ZERO);
        assert_near(at(4.0, 112.0), Point::new(4000.0, 0.0));
        assert_near(at(8.0, 12.0), Point::new(0.0, 160.0));
        // The page's top edge lies along the plotter's low x side, its left
        // edge along the low y side.
        assert_eq!(frame.page_side(Vec2::new(-1.0, 0.0)), "top");
        assert_eq!(frame.page_side(Vec2::new(0.0, -1.0)), "left");
        // A square page is never turned.
        let square = PlotterFrame::new(&hp, a4, Size::new(200.0, 200.0));
        assert_near(square.mm_to_plotter * Point::new(12.0, 206.0), Point::ZERO);
    }

    #[test]
    fn gcode_bed_maps_millimetres_with_y_up() {
        let grbl = profile("grbl-pen");
        let bed = grbl.paper("bed").unwrap();
        let frame = PlotterFrame::new(&grbl, bed, Size::new(300.0, 200.0));
        assert_near(frame.mm_to_plotter * Point::new(0.0, 200.0), Point::ZERO);
        assert_near(
            frame.mm_to_plotter * Point::new(30.5, 20.0),
            Point::new(30.5, 180.0),
        );
    }

    #[test]
    fn plottable_area_in_page_terms() {
        let hp = profile("hp7550a");
        let a4 = hp.paper("a4").unwrap();
        let area = PlotterFrame::new(&hp, a4, Size::new(297.0, 210.0)).plottable_mm(a4);
        let expected = Rect::new(12.0, 206.0 - 7600.0 * 0.025, 12.0 + 10870.0 * 0.025, 206.0);
        assert!((area.x0 - expected.x0).abs() < 1e-9 && (area.x1 - expected.x1).abs() < 1e-9);
        assert!((area.y0 - expected.y0).abs() < 1e-9 && (area.y1 - expected.y1).abs() < 1e-9);
    }

    #[test]
    fn strokes_are_snapped_deduplicated_and_curves_flattened() {
        let hp = profile("hp7550a");
        let a4 = hp.paper("a4").unwrap();
        let mut d = doc(
            297.0,
            210.0,
            &[&[(20.0, 100.0), (20.001, 100.0), (30.0, 100.0)]],
        );
        let mut curve = BezPath::new();
        curve.move_to((50.0, 100.0));
        curve.curve_to((60.0, 50.0), (90.0, 150.0), (100.0, 100.0));
        curve.close_path();
        d.layers[0].paths.push(curve);
        let mut lone_move = BezPath::new();
        lone_move.move_to((40.0, 40.0));
        d.layers[0].paths.push(lone_move);
        let strokes = place(&d, &hp, a4, &PlotOptions::default(), 1.0)
            .unwrap()
            .strokes;
        assert_eq!(strokes.len(), 2, "a lone move draws nothing");
        // (20, 100) and (20.001, 100) are the same plotter unit.
        assert_eq!(
            strokes[0].points,
            vec![Point::new(320.0, 4240.0), Point::new(720.0, 4240.0)]
        );
        let curve = &strokes[1].points;
        assert!(curve.len() > 8, "flattened into many segments");
        assert_eq!(
            curve.first(),
            curve.last(),
            "the closed path returns to its start"
        );
        assert!(
            curve
                .iter()
                .all(|p| p.x.fract() == 0.0 && p.y.fract() == 0.0)
        );
        assert!(curve.windows(2).all(|w| w[0] != w[1]));
    }

    #[test]
    fn out_of_range_is_refused_with_amount_and_side() {
        let hp = profile("hp7550a");
        let a4 = hp.paper("a4").unwrap();
        // The plottable area starts 12 mm from the left: 2 mm is 10 mm past.
        let d = doc(297.0, 210.0, &[&[(2.0, 100.0), (100.0, 100.0)]]);
        let e = place(&d, &hp, a4, &PlotOptions::default(), 1.0).unwrap_err();
        assert_eq!(e.kind, crate::ErrorKind::Usage);
        assert!(
            e.message
                .contains("hp7550a paper a4 by 10.00 mm past the left edge of that area"),
            "{e}"
        );
        assert!(
            e.message
                .contains("(plottable: x 12.0 to 283.8 mm, y 16.0 to 206.0 mm"),
            "{e}"
        );
        assert!(e.message.contains("--fit-plottable"), "{e}");
        assert!(
            e.message.contains("a larger margin, or another paper"),
            "{e}"
        );
        // 209 mm from the top is 3 mm below the origin (206 mm); 1 mm from
        // the top is 15 mm above the area's top (206 − 7600 × 0.025 = 16).
        let d = doc(297.0, 210.0, &[&[(100.0, 209.0), (100.0, 1.0)]]);
        let e = place(&d, &hp, a4, &PlotOptions::default(), 1.0).unwrap_err();
        assert!(
            e.message
                .contains("by 3.00 mm past the bottom edge and 15.00 mm past the top edge"),
            "{e}"
        );
    }

    #[test]
    fn fit_plottable_scales_down_and_centres() {
        let hp = profile("hp7475a");
        let a4 = hp.paper("a4").unwrap();
        let d = doc(
            297.0,
            210.0,
            &[&[(0.0, 0.0), (297.0, 210.0)], &[(0.0, 210.0), (297.0, 0.0)]],
        );
        let options = PlotOptions {
            fit_plottable: true,
            ..PlotOptions::default()
        };
        let strokes = place(&d, &hp, a4, &options, 1.0).unwrap().strokes;
        let b = bounds(&strokes).unwrap();
        assert!(b.x0 >= 0.0 && b.x1 <= 11040.0 && b.y0 >= 0.0 && b.y1 <= 7721.0);
        // Uniform: the 297 × 210 aspect ratio is kept, within rounding.
        assert!((b.width() / b.height() - 297.0 / 210.0).abs() < 1e-3);
        // It touches the range on the tighter axis and is centred on the other.
        let touches_x = b.x0 == 0.0 && b.x1 == 11040.0;
        let touches_y = b.y0 == 0.0 && b.y1 == 7721.0;
        assert!(touches_x || touches_y, "{b:?}");
        assert!(
            ((b.x0 + b.x1) / 2.0 - 5520.0).abs() <= 1.0
                && ((b.y0 + b.y1) / 2.0 - 3860.5).abs() <= 1.0
        );
        // A drawing that fits is left alone.
        let inside = doc(297.0, 210.0, &[&[(50.0, 50.0), (60.0, 60.0)]]);
        assert_eq!(
            place(&inside, &hp, a4, &options, 1.0).unwrap(),
            place(&inside, &hp, a4, &PlotOptions::default(), 1.0).unwrap()
        );
    }

    #[test]
    fn pen_numbers_wrap_at_the_pen_count() {
        let mut hp = profile("hp7475a");
        let slots: Vec<u32> = (1..=13).map(|n| pen_slot(n, &hp)).collect();
        assert_eq!(slots, [1, 2, 3, 4, 5, 6, 1, 2, 3, 4, 5, 6, 1]);
        hp.pens = 0;
        assert_eq!(pen_slot(5, &hp), 1);
    }

    #[test]
    fn park_is_on_the_grid_and_inside_the_range() {
        let hp = profile("hp7475a");
        let d = doc(297.0, 210.0, &[&[(50.0, 50.0), (60.0, 60.0)]]);
        let mut a4 = hp.paper("a4").unwrap().clone();
        let placed = place(&d, &hp, &a4, &PlotOptions::default(), 1.0).unwrap();
        assert_eq!(
            placed.park,
            Some(Point::new(11040.0, 7721.0)),
            "the limits are inside"
        );
        // A profile built by hand skips the file checks; the writer still
        // refuses to send the pen out of range.
        a4.park = Some([11040.4, 7721.6]);
        let e = place(&d, &hp, &a4, &PlotOptions::default(), 1.0).unwrap_err();
        assert!(
            e.message
                .contains("parks the pen at 11040, 7722, outside its range"),
            "{e}"
        );
        a4.park = None;
        assert_eq!(
            place(&d, &hp, &a4, &PlotOptions::default(), 1.0)
                .unwrap()
                .park,
            None
        );
    }

    #[test]
    fn bad_tolerance_and_non_finite_points_are_errors() {
        let hp = profile("hp7475a");
        let a4 = hp.paper("a4").unwrap();
        let d = doc(297.0, 210.0, &[&[(50.0, 50.0), (60.0, 60.0)]]);
        let options = PlotOptions {
            flatten_mm: 0.0,
            ..PlotOptions::default()
        };
        let e = place(&d, &hp, a4, &options, 1.0).unwrap_err();
        assert!(e.message.contains("flatten tolerance 0 mm"), "{e}");
        let d = doc(297.0, 210.0, &[&[(50.0, 50.0), (f64::NAN, 60.0)]]);
        let e = place(&d, &hp, a4, &PlotOptions::default(), 1.0).unwrap_err();
        assert!(e.message.contains("not a finite number"), "{e}");
    }
}
