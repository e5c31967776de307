//! Cutting strokes: at long jumps, and into pieces of bounded length.
//!
//! [`split_jumps`] works on the optimiser's points: a step longer than the
//! allowed jump is not drawn, the pen lifts instead, so the sequence is cut
//! there. [`split_by_length`] works on finished paths: a pen runs dry after
//! so many millimetres, so a long stroke becomes pieces a refill apart.
//!
//! Arc length is measured with lyon's [`PathMeasurements`], which flattens
//! curves once and then samples and splits by distance along the path. lyon
//! works in `f32`: on a page of a few hundred millimetres that rounds points
//! by about 10⁻⁵ mm, far below any plotter's step (0.025 mm for HPGL).

use kurbo::{BezPath, PathEl, Point};
use lyon::algorithms::measure::{PathMeasurements, SampleType};
use lyon::math::point;
use lyon::path::{Event, Path};

/// Flattening tolerance of the arc-length measurement, in mm.
const MEASURE_TOLERANCE_MM: f32 = 1e-3;

/// Elements whose points all lie this close to the current point are the
/// zero-length leftovers of a split at a segment's end, and are dropped.
const DEGENERATE_MM: f64 = 1e-4;

/// `points` cut wherever a step is longer than `max_jump` (in the points'
/// units): each piece is drawn, the cut steps are pen-up moves.
///
/// A piece of a single point draws nothing and is left out. A `max_jump`
/// of infinity (or NaN) cuts nothing.
pub fn split_jumps(points: &[Point], max_jump: f64) -> Vec<Vec<Point>> {
    let mut pieces = Vec::new();
    let mut start = 0;
    for i in 1..=points.len() {
        if i == points.len() || points[i - 1].distance(points[i]) > max_jump {
            if i - start >= 2 {
                pieces.push(points[start..i].to_vec());
            }
            start = i;
        }
    }
    pieces
}

/// `path` cut into the fewest pieces of equal drawn length that are at most
/// `max_len_mm` long. Each piece starts exactly where the previous one ends;
/// a path no longer than `max_len_mm` comes back whole.
///
/// # Panics
///
/// If `max_len_mm` is not positive (or is NaN).
pub fn split_by_length(path: &BezPath, max_len_mm: f64) -> Vec<BezPath> {
    assert!(
        max_len_mm > 0.0,
        "split_by_length needs a positive length, got {max_len_mm}"
    );
    let lyon_path = to_lyon(path);
    let measurements = PathMeasurements::from_path(&lyon_path, MEASURE_TOLERANCE_MM);
    let length = f64::from(measurements.length());
    let count = (length / max_len_mm).ceil();
    if count <= 1.0 {
        return vec![path.clone()];
    }
    let count = count as usize;
    let mut sampler = measurements.create_sampler(&lyon_path, SampleType::Distance);
    let mut pieces: Vec<BezPath> = Vec::with_capacity(count);
    for i in 0..count {
        let from = (length * i as f64 / count as f64) as f32;
        let to = if i + 1 == count {
            measurements.length()
        } else {
            (length * (i + 1) as f64 / count as f64) as f32
        };
        let mut builder = Path::builder();
        sampler.split_range(from..to, &mut builder);
        let start = match pieces.last() {
            Some(previous) => previous.current_position(),
            None => path.elements().first().and_then(PathEl::end_point),
        };
        pieces.push(from_lyon(&builder.build(), start));
    }
    if let (Some(last), Some(end)) = (pieces.last_mut(), path.current_position()) {
        set_end(last, end);
    }
    pieces
}

/// The kurbo path as a lyon path (in `f32`).
fn to_lyon(path: &BezPath) -> Path {
    let p = |q: Point| point(q.x as f32, q.y as f32);
    let mut builder = Path::builder();
    let mut open = false;
    for el in path.elements() {
        match *el {
            PathEl::MoveTo(a) => {
                if open {
                    builder.end(false);
                }
                builder.begin(p(a));
                open = true;
            }
            PathEl::LineTo(a) => {
                builder.line_to(p(a));
            }
            PathEl::QuadTo(a, b) => {
                builder.quadratic_bezier_to(p(a), p(b));
            }
            PathEl::CurveTo(a, b, c) => {
                builder.cubic_bezier_to(p(a), p(b), p(c));
            }
            PathEl::ClosePath => {
                builder.end(true);
                open = false;
            }
        }
    }
    if open {
        builder.end(false);
    }
    builder.build()
}

/// The lyon path as a kurbo path, starting exactly at `start` if given
/// (the `f32` round trip would move it slightly) and without zero-length
/// elements.
fn from_lyon(path: &Path, start: Option<Point>) -> BezPath {
    let p = |q: lyon::math::Point| Point::new(q.x.into(), q.y.into());
    let mut out = BezPath::new();
    let mut at = Point::ZERO;
    for event in path.iter() {
        let el = match event {
            Event::Begin { at: a } => {
                let a = match (out.is_empty(), start) {
                    (true, Some(s)) => s,
                    _ => p(a),
                };
                at = a;
                out.move_to(a);
                continue;
            }
            Event::Line { to, .. } => PathEl::LineTo(p(to)),
            Event::Quadratic { ctrl, to, .. } => PathEl::QuadTo(p(ctrl), p(to)),
            Event::Cubic {
                ctrl1, ctrl2, to, ..
            } => PathEl::CurveTo(p(ctrl1), p(ctrl2), p(to)),
            Event::End { close: true, .. } => PathEl::ClosePath,
            Event::End { close: false, .. } => continue,
        };
        let points: &[Point] = match &el {
            PathEl::LineTo(a) => &[*a],
            PathEl::QuadTo(a, b) => &[*a, *b],
            PathEl::CurveTo(a, b, c) => &[*a, *b, *c],
            _ => &[],
        };
        if !points.is_empty() && points.iter().all(|q| q.distance(at) <= DEGENERATE_MM) {
            continue;
        }
        if let Some(end) = el.end_point() {
            at = end;
        }
        out.push(el);
    }
    out
}

/// Moves the end point of `path`'s last element to `end`.
fn set_end(path: &mut BezPath, end: Point) {
    if let Some(el) = path.elements_mut().last_mut() {
        match el {
            PathEl::MoveTo(p)
            | PathEl::LineTo(p)
            | PathEl::QuadTo(_, p)
            | PathEl::CurveTo(_, _, p) => {
                *p = end;
            }
            PathEl::ClosePath => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vector::smooth::{Smoothing, smooth};
    use kurbo::{ParamCurveArclen, Shape};

    fn walk(n: usize, seed: u64) -> Vec<Point> {
        crate::vector::test_walk(n, (0.5, 2.5), 0.8, seed)
    }

    fn check_pieces(path: &BezPath, pieces: &[BezPath], max_len: f64) {
        let total = path.perimeter(1e-7);
        let mut sum = 0.0;
        for (i, piece) in pieces.iter().enumerate() {
            let len = piece.perimeter(1e-7);
            assert!(
                len <= max_len * (1.0 + 1e-4),
                "piece {i}: {len} > {max_len}"
            );
            for seg in piece.segments() {
                assert!(
                    seg.arclen(1e-9) > DEGENERATE_MM,
                    "piece {i}: zero-length {seg:?}"
                );
            }
            sum += len;
        }
        for pair in pieces.windows(2) {
            assert_eq!(
                pair[0].current_position(),
                crate::document::first_point(&pair[1])
            );
        }
        assert_eq!(
            crate::document::first_point(&pieces[0]),
            crate::document::first_point(path)
        );
        assert_eq!(
            pieces.last().unwrap().current_position(),
            path.current_position()
        );
        assert!((sum - total).abs() < 1e-4 * total, "{sum} vs {total}");
    }

    #[test]
    fn curves_split_into_equal_pieces() {
        let path = smooth(&walk(500, 3), Smoothing::CatmullRom);
        let total = path.perimeter(1e-7);
        let pieces = split_by_length(&path, 100.0);
        assert_eq!(pieces.len(), (total / 100.0).ceil() as usize);
        check_pieces(&path, &pieces, 100.0);
        let fitted = smooth(&walk(500, 4), Smoothing::Fit { tolerance_mm: 0.1 });
        check_pieces(&fitted, &split_by_length(&fitted, 37.0), 37.0);
    }

    #[test]
    fn polylines_split_at_vertices_without_zero_length_steps() {
        let square = crate::document::polyline(&[
            Point::new(0.0, 0.0),
            Point::new(10.0, 0.0),
            Point::new(10.0, 10.0),
            Point::new(0.0, 10.0),
            Point::new(0.0, 0.0),
        ]);
        let pieces = split_by_length(&square, 10.0);
        assert_eq!(pieces.len(), 4);
        check_pieces(&square, &pieces, 10.0);
        for piece in &pieces {
            assert_eq!(piece.elements().len(), 2, "{piece:?}");
        }
    }

    #[test]
    fn short_paths_come_back_whole() {
        let path = smooth(&walk(20, 5), Smoothing::CatmullRom);
        let len = path.perimeter(1e-7);
        assert_eq!(split_by_length(&path, len * 1.01), vec![path.clone()]);
        assert_eq!(split_by_length(&BezPath::new(), 5.0), vec![BezPath::new()]);
    }

    #[test]
    fn jumps_become_pen_up_moves() {
        let p = |x: f64| Point::new(x, 0.0);
        let points = [p(0.0), p(1.0), p(2.0), p(10.0), p(30.0), p(31.0), p(31.5)];
        let pieces = split_jumps(&points, 5.0);
        assert_eq!(
            pieces,
            [
                vec![p(0.0), p(1.0), p(2.0)],
                vec![p(30.0), p(31.0), p(31.5)]
            ]
        );
        // p(10) sat between two jumps: alone, it drew nothing.
        assert_eq!(split_jumps(&points, f64::INFINITY), [points.to_vec()]);
        assert_eq!(split_jumps(&points, 0.1), Vec::<Vec<Point>>::new());
        assert!(split_jumps(&[], 1.0).is_empty());
        // Every step that is kept is at most the jump long, and none is lost.
        let points = walk(1000, 9);
        let pieces = split_jumps(&points, 2.0);
        let kept: usize = pieces.iter().map(|piece| piece.len() - 1).sum();
        let short = points
            .windows(2)
            .filter(|w| w[0].distance(w[1]) <= 2.0)
            .count();
        assert_eq!(kept, short);
        assert!(pieces.len() > 1);
    }
}
