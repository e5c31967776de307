//! Joining and ordering the paths of one layer, to cut pen-up travel.
//!
//! Written here because no crate does this well for pen plotters: general
//! TSP crates do not know that a path may be drawn either way, and vpype's
//! `linemerge` joins paths by concatenation, so every junction point appears
//! twice (a zero-length pen-down step the plotter executes).
//!
//! * [`join`] merges paths whose ends meet within a tolerance into one
//!   stroke, reversing them where needed, with each junction written once.
//! * [`order`] picks the drawing order and direction of every path: greedy
//!   nearest neighbour from the page origin, then 2-opt on the sequence.
//! * [`pen_up_mm`] is the travel both try to reduce.
//!
//! ## 2-opt on paths
//!
//! The sequence starts at the origin and ends wherever the last path ends.
//! A 2-opt move reverses a block of consecutive paths and flips each of them,
//! so the block is drawn backwards. Travel inside the block is unchanged
//! (each gap is crossed the other way); only the two gaps at the block's
//! edges change. With the gap before the block from `e` (the end of the
//! path before it, or the origin) to the block's first start `s₁`, and the
//! gap after it from the block's last end `eₖ` to the next start `n`, the
//! move gains
//!
//! ```text
//! |e s₁| + |eₖ n| − |e eₖ| − |s₁ n|
//! ```
//!
//! (with no next path the second and fourth terms are zero, and a block of
//! one path is just that path flipped). A move can only gain if one of the
//! new gaps is shorter than the old gap beside it, so, as usual for 2-opt,
//! only blocks whose new gap joins a point to one of its [`NEIGHBOURS`]
//! nearest path ends are tried: O(n·k) a pass instead of O(n²), plus the
//! reversals, each as long as its block. The best move for each block start
//! is applied at once; passes repeat until none improves or [`MAX_PASSES`]
//! is reached. Everything is deterministic: ties go to the earliest
//! candidate.
//!
//! Nearest ends come from a uniform grid over the path ends (the `grid`
//! module), so joining, the greedy tour and the neighbour lists take about
//! linear time. Measured on random short strokes over A4, ordering takes
//! 0.1 ms for 50 paths, 5 ms for 1000 and 45 ms for 5000 (the scale of a
//! plotter layer); at 20,000 the block reversals dominate and it takes
//! 0.4 s.

use super::grid::Grid;
use kurbo::{BezPath, PathEl, Point};

/// The most 2-opt passes [`order`] makes.
pub const MAX_PASSES: usize = 16;

/// How many nearest path ends 2-opt tries to join each point to.
pub const NEIGHBOURS: usize = 10;

/// A 2-opt move must gain more than this (mm) to count, so that rounding
/// cannot make passes cycle.
const MIN_GAIN_MM: f64 = 1e-9;

/// Pen-up travel in mm: from the page origin to the first path's start, and
/// from each path's end to the next one's start. (Unlike
/// [`Document::pen_up_mm`](crate::document::Document::pen_up_mm), this
/// counts the first move from the origin, which [`order`] also minimises.)
#[cfg(any(test, feature = "internals"))]
pub fn pen_up_mm(paths: &[BezPath]) -> f64 {
    let mut at = Point::ZERO;
    let mut travel = 0.0;
    for e in paths.iter().filter(|p| draws(p)).map(Ends::of) {
        travel += at.distance(e.start);
        at = e.end;
    }
    travel
}

/// `paths` with those whose ends meet within `tolerance_mm` merged into
/// single strokes.
///
/// Each stroke grows from the first path not yet used: at its end, by the
/// path with the nearest end within the tolerance (reversed if that is its
/// end point), until none is left; then the same at its start. The two ends
/// are not both written: the joined path continues from the stroke's end, so
/// a gap within the tolerance is closed by moving the start of the next
/// segment onto it. Closed paths are left as they are; paths that draw
/// nothing are dropped. A negative tolerance counts as zero: only ends that
/// coincide are joined.
pub fn join(paths: Vec<BezPath>, tolerance_mm: f64) -> Vec<BezPath> {
    let (open, closed): (Vec<BezPath>, Vec<BezPath>) =
        paths.into_iter().filter(draws).partition(is_open);
    let mut grid = Grid::new(end_points(&open));
    let mut free = vec![true; open.len()];
    let take = |i: usize, free: &mut [bool], grid: &mut Grid| {
        free[i] = false;
        grid.remove(2 * i);
        grid.remove(2 * i + 1);
    };
    let mut out = Vec::with_capacity(open.len() + closed.len());
    for seed in 0..open.len() {
        if !free[seed] {
            continue;
        }
        take(seed, &mut free, &mut grid);
        let mut stroke = open[seed].clone();
        // Grow at the end, then turn the stroke round and grow at its start.
        for _ in 0..2 {
            let mut at = stroke.current_position().expect("a stroke draws");
            while let Some(q) = grid.nearest(at, tolerance_mm.max(0.0)) {
                let (next, flip) = (q / 2, q % 2 == 1);
                take(next, &mut free, &mut grid);
                let next = if flip {
                    reversed(&open[next])
                } else {
                    open[next].clone()
                };
                at = next.current_position().expect("a stroke draws");
                stroke.extend(next.into_iter().skip(1));
            }
            stroke = reversed(&stroke);
        }
        out.push(stroke);
    }
    out.extend(closed);
    out
}

/// `paths` in drawing order, each in its drawing direction, so that the
/// pen-up travel ([`pen_up_mm`]) is short: greedy nearest neighbour from the
/// origin, improved by 2-opt (see the module documentation). Paths that draw
/// nothing are dropped; closed paths are never reversed.
pub fn order(paths: Vec<BezPath>) -> Vec<BezPath> {
    let paths: Vec<BezPath> = paths.into_iter().filter(draws).collect();
    let mut tour = nearest_neighbour(&paths);
    two_opt(&mut tour);
    let mut paths: Vec<Option<BezPath>> = paths.into_iter().map(Some).collect();
    tour.into_iter()
        .map(|stop| {
            let path = paths[stop.path].take().expect("each path is visited once");
            if stop.flipped { reversed(&path) } else { path }
        })
        .collect()
}

/// Where a path starts and ends, and whether it may be drawn backwards.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Ends {
    start: Point,
    end: Point,
    reversible: bool,
}

impl Ends {
    /// The ends of a path that draws (the end of a closed path is its start).
    fn of(path: &BezPath) -> Ends {
        Ends {
            start: path.elements()[0]
                .end_point()
                .expect("a path starts with a move"),
            end: path.current_position().expect("a path that draws"),
            reversible: is_open(path),
        }
    }
}

/// The start and end point of each path, in turn: point `2·i` starts path
/// `i`, point `2·i + 1` ends it.
fn end_points(paths: &[BezPath]) -> Vec<Point> {
    paths
        .iter()
        .map(Ends::of)
        .flat_map(|e| [e.start, e.end])
        .collect()
}

/// One path in the tour: which one, whether drawn backwards, and its ends
/// as drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Stop {
    path: usize,
    flipped: bool,
    ends: Ends,
}

impl Stop {
    fn flip(&mut self) {
        self.flipped = !self.flipped;
        std::mem::swap(&mut self.ends.start, &mut self.ends.end);
    }

    /// The id (as in [`end_points`]) of the point the path is entered at.
    fn start_id(&self) -> usize {
        2 * self.path + usize::from(self.flipped)
    }

    /// The id of the point the path is left at.
    fn end_id(&self) -> usize {
        2 * self.path + usize::from(!self.flipped)
    }
}

/// From the origin, always on to the nearest free path end (a closed path
/// only at its start).
fn nearest_neighbour(paths: &[BezPath]) -> Vec<Stop> {
    let mut grid = Grid::new(end_points(paths));
    for (i, path) in paths.iter().enumerate() {
        if !is_open(path) {
            grid.remove(2 * i + 1);
        }
    }
    let mut tour = Vec::with_capacity(paths.len());
    let mut at = Point::ZERO;
    while let Some(q) = grid.nearest(at, f64::INFINITY) {
        let path = q / 2;
        grid.remove(2 * path);
        grid.remove(2 * path + 1);
        let mut stop = Stop {
            path,
            flipped: false,
            ends: Ends::of(&paths[path]),
        };
        if q % 2 == 1 {
            stop.flip();
        }
        at = stop.ends.end;
        tour.push(stop);
    }
    tour
}

/// 2-opt with block reversal on neighbour lists (see the module
/// documentation). `tour` visits paths `0..tour.len()`. Blocks holding a
/// path that may not be reversed are never reversed, so such paths keep
/// their places.
fn two_opt(tour: &mut [Stop]) {
    let n = tour.len();
    let mut points = vec![Point::ZERO; 2 * n];
    for stop in tour.iter() {
        points[stop.start_id()] = stop.ends.start;
        points[stop.end_id()] = stop.ends.end;
    }
    let grid = Grid::new(points.clone());
    let near: Vec<Vec<usize>> = points
        .iter()
        .enumerate()
        .map(|(q, &p)| grid.k_nearest(p, NEIGHBOURS, |o| o / 2 != q / 2))
        .collect();
    let near_origin = grid.k_nearest(Point::ZERO, NEIGHBOURS, |_| true);
    // Fixed paths never move, so neither does this count.
    let fixed_before: Vec<usize> = std::iter::once(0)
        .chain(tour.iter().scan(0, |count, stop| {
            *count += usize::from(!stop.ends.reversible);
            Some(*count)
        }))
        .collect();
    let mut position = vec![0; n];
    for (k, stop) in tour.iter().enumerate() {
        position[stop.path] = k;
    }
    for _ in 0..MAX_PASSES {
        let mut improved = false;
        for first in 0..n {
            let (before, near_before) = match first {
                0 => (Point::ZERO, &near_origin),
                _ => (tour[first - 1].ends.end, &near[tour[first - 1].end_id()]),
            };
            let start = tour[first].ends.start;
            // Blocks whose new first gap runs from `before` to a near end,
            // or whose new last gap runs from `start` to a near start.
            let ends_near_before = near_before.iter().filter_map(|&q| {
                let k = position[q / 2];
                (k >= first && tour[k].end_id() == q).then_some(k)
            });
            let starts_near_start = near[tour[first].start_id()].iter().filter_map(|&q| {
                let k = position[q / 2];
                (k > first && tour[k].start_id() == q).then_some(k - 1)
            });
            let gain = |last: usize| {
                let end = tour[last].ends.end;
                before.distance(start) - before.distance(end)
                    + tour.get(last + 1).map_or(0.0, |next| {
                        end.distance(next.ends.start) - start.distance(next.ends.start)
                    })
            };
            let best = ends_near_before
                .chain(starts_near_start)
                .filter(|&last| fixed_before[last + 1] == fixed_before[first])
                .map(|last| (gain(last), last))
                .fold(None, |best: Option<(f64, usize)>, (g, last)| match best {
                    Some((bg, bl)) if bg > g || (bg == g && bl <= last) => Some((bg, bl)),
                    _ => Some((g, last)),
                });
            if let Some((g, last)) = best
                && g > MIN_GAIN_MM
            {
                tour[first..=last].reverse();
                for (k, stop) in tour[first..=last].iter_mut().enumerate() {
                    stop.flip();
                    position[stop.path] = first + k;
                }
                improved = true;
            }
        }
        if !improved {
            break;
        }
    }
}

/// Whether `path` has anything to draw.
fn draws(path: &BezPath) -> bool {
    path.segments().next().is_some()
}

/// Whether `path` has no closed subpath (and so can be drawn backwards or
/// extended).
fn is_open(path: &BezPath) -> bool {
    !path.elements().contains(&PathEl::ClosePath)
}

/// The open `path` drawn backwards: its subpaths in reverse order, each
/// reversed.
fn reversed(path: &BezPath) -> BezPath {
    let each_reversed = path.reverse_subpaths();
    let subpaths: Vec<&[PathEl]> = each_reversed.subpaths().collect();
    subpaths.into_iter().rev().flatten().copied().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::document::polyline;
    use kurbo::{ParamCurve, PathSeg, Vec2};

    /// A seeded generator of uniform numbers in [0, 1).
    fn uniform(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// `count` short wiggly strokes scattered over an A4 page.
    fn strokes(count: usize, seed: u64) -> Vec<BezPath> {
        let mut next = uniform(seed);
        (0..count)
            .map(|_| {
                let mut p = Point::new(10.0 + 190.0 * next(), 10.0 + 277.0 * next());
                let mut heading = std::f64::consts::TAU * next();
                let points: Vec<Point> = (0..2 + (next() * 8.0) as usize)
                    .map(|_| {
                        let here = p;
                        heading += next() - 0.5;
                        p += Vec2::from_angle(heading) * (1.0 + 3.0 * next());
                        here
                    })
                    .collect();
                polyline(&points)
            })
            .collect()
    }

    /// The drawn segments, each in a canonical direction, sorted: equal for
    /// two drawings that ink the same curves.
    fn drawn_segments(paths: &[BezPath]) -> Vec<[f64; 8]> {
        let mut out: Vec<[f64; 8]> = paths
            .iter()
            .flat_map(|p| p.segments())
            .map(|seg| {
                let key = |s: PathSeg| {
                    let c = s.to_cubic();
                    [c.p0, c.p1, c.p2, c.p3].map(|p| [p.x, p.y]).concat()
                };
                let (a, b) = (key(seg), key(seg.reverse()));
                let pick = if a.partial_cmp(&b).unwrap().is_le() {
                    a
                } else {
                    b
                };
                pick.try_into().unwrap()
            })
            .collect();
        out.sort_by(|a, b| a.partial_cmp(b).unwrap());
        out
    }

    fn materialise(paths: &[BezPath], tour: &[Stop]) -> Vec<BezPath> {
        tour.iter()
            .map(|s| {
                if s.flipped {
                    reversed(&paths[s.path])
                } else {
                    paths[s.path].clone()
                }
            })
            .collect()
    }

    #[test]
    fn ordering_cuts_travel_below_greedy_and_far_below_unordered() {
        let paths = strokes(200, 11);
        let unordered = pen_up_mm(&paths);
        let greedy = pen_up_mm(&materialise(&paths, &nearest_neighbour(&paths)));
        let ordered_paths = order(paths.clone());
        let ordered = pen_up_mm(&ordered_paths);
        let figures =
            format!("unordered {unordered:.0} mm, greedy {greedy:.0} mm, 2-opt {ordered:.0} mm");
        assert!(ordered <= greedy, "{figures}");
        assert!(ordered < 0.3 * unordered, "{figures}");
        assert!(ordered < greedy, "2-opt should find something: {figures}");
        assert_eq!(drawn_segments(&ordered_paths), drawn_segments(&paths));
        assert_eq!(order(paths.clone()), ordered_paths, "deterministic");
    }

    #[test]
    fn the_tour_starts_near_the_origin_and_flips_strokes() {
        let p = Point::new;
        // Three strokes along a line, each pointing away from the origin's
        // way through them.
        let paths = vec![
            polyline(&[p(20.0, 0.0), p(30.0, 0.0)]),
            polyline(&[p(10.0, 0.0), p(0.0, 0.0)]),
            polyline(&[p(40.0, 0.0), p(50.0, 0.0)]),
        ];
        let ordered = order(paths);
        assert_eq!(
            ordered,
            vec![
                polyline(&[p(0.0, 0.0), p(10.0, 0.0)]),
                polyline(&[p(20.0, 0.0), p(30.0, 0.0)]),
                polyline(&[p(40.0, 0.0), p(50.0, 0.0)]),
            ]
        );
        assert_eq!(pen_up_mm(&ordered), 20.0);
    }

    #[test]
    fn two_opt_never_loses_to_its_start() {
        for seed in 0..20 {
            let paths = strokes(60, seed);
            let greedy = nearest_neighbour(&paths);
            let mut improved = greedy.clone();
            two_opt(&mut improved);
            let (before, after) = (
                pen_up_mm(&materialise(&paths, &greedy)),
                pen_up_mm(&materialise(&paths, &improved)),
            );
            assert!(after <= before + 1e-9, "seed {seed}: {after} > {before}");
            // The stops' ends stay those of the paths as drawn.
            for (stop, path) in improved.iter().zip(materialise(&paths, &improved)) {
                assert_eq!(stop.ends, Ends::of(&path));
            }
        }
    }

    #[test]
    fn join_writes_each_junction_once() {
        let p = Point::new;
        let a = polyline(&[p(0.0, 0.0), p(1.0, 0.0), p(2.0, 1.0)]);
        let b = polyline(&[p(3.0, 3.0), p(2.0, 1.0)]); // meets a's end backwards
        let c = polyline(&[p(-1.0, 1.0), p(0.0, 0.0)]); // ends at a's start
        let d = polyline(&[p(3.0, 3.0), p(5.0, 3.0)]); // continues from b's start
        let far = polyline(&[p(50.0, 50.0), p(60.0, 50.0)]);
        let paths = vec![a, far.clone(), b, c, d];
        let joined = join(paths.clone(), 1e-9);
        assert_eq!(
            joined,
            vec![
                polyline(&[
                    p(-1.0, 1.0),
                    p(0.0, 0.0),
                    p(1.0, 0.0),
                    p(2.0, 1.0),
                    p(3.0, 3.0),
                    p(5.0, 3.0)
                ]),
                far
            ]
        );
        assert_eq!(drawn_segments(&joined), drawn_segments(&paths));
    }

    #[test]
    fn join_closes_gaps_within_the_tolerance_only() {
        let p = Point::new;
        let a = polyline(&[p(0.0, 0.0), p(10.0, 0.0)]);
        let b = polyline(&[p(10.05, 0.0), p(20.0, 0.0)]);
        let loose = join(vec![a.clone(), b.clone()], 0.1);
        assert_eq!(
            loose,
            vec![polyline(&[p(0.0, 0.0), p(10.0, 0.0), p(20.0, 0.0)])]
        );
        assert_eq!(join(vec![a.clone(), b.clone()], 0.01), vec![a, b]);
    }

    #[test]
    fn join_on_random_strokes_keeps_every_segment_and_no_zero_steps() {
        // Cut long strokes into pieces, shuffle and flip some: join must
        // put them back together.
        let long = strokes(40, 3);
        let mut next = uniform(5);
        let mut pieces: Vec<BezPath> = Vec::new();
        for path in &long {
            let els = path.elements();
            let mut start = 0;
            while start + 1 < els.len() {
                let end = (start + 1 + (next() * 3.0) as usize).min(els.len() - 1);
                let points: Vec<Point> = els[start..=end]
                    .iter()
                    .filter_map(PathEl::end_point)
                    .collect();
                let piece = polyline(&points);
                pieces.push(if next() < 0.5 {
                    reversed(&piece)
                } else {
                    piece
                });
                start = end;
            }
        }
        for i in (1..pieces.len()).rev() {
            pieces.swap(i, (next() * (i + 1) as f64) as usize);
        }
        let joined = join(pieces.clone(), 1e-9);
        assert_eq!(drawn_segments(&joined), drawn_segments(&pieces));
        for seg in joined.iter().flat_map(|p| p.segments()) {
            assert!(seg.start() != seg.end(), "zero-length step");
        }
        // Strokes that happen to touch may merge further, never less.
        assert!(
            joined.len() <= long.len(),
            "{} > {}",
            joined.len(),
            long.len()
        );
        let elements: usize = joined.iter().map(|p| p.elements().len()).sum();
        let segments = drawn_segments(&pieces).len();
        assert_eq!(
            elements,
            segments + joined.len(),
            "one move per stroke, no repeats"
        );
    }

    #[test]
    fn closed_and_empty_paths() {
        let p = Point::new;
        let mut closed = polyline(&[p(5.0, 5.0), p(6.0, 5.0), p(6.0, 6.0)]);
        closed.close_path();
        let open = polyline(&[p(6.0, 6.0), p(9.0, 9.0)]);
        let mut lone = BezPath::new();
        lone.move_to(p(1.0, 1.0));
        let joined = join(vec![closed.clone(), lone.clone(), open.clone()], 1.0);
        assert_eq!(joined, vec![open.clone(), closed.clone()]);
        let ordered = order(vec![open.clone(), lone, closed.clone()]);
        assert_eq!(ordered.len(), 2);
        assert!(ordered.contains(&closed), "closed paths are never reversed");
        assert_eq!(pen_up_mm(&[]), 0.0);
        assert!(order(Vec::new()).is_empty());
    }
}
