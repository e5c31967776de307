//! The progressive driver (the paper's method): one point per generation.
//!
//! Each generation the backbone's candidates are scored in one batch, spread
//! over the [scoring threads](super::scoring), by the error change of the
//! stroke each would add; the best is added to the path and its ink
//! committed.
//! Scores are exact integers and ties go to the lowest candidate index, so
//! the result is the same for any thread count.

use super::scoring::{self, Replica, ScoringPool};
use super::{Backbone, Generation, Rng, SearchSpace, best_index};
use crate::canvas::{Delta, InkCanvas, Stamp, mse_from_error};
use crate::evaluate::metrics::psnr_from_mse;
use kurbo::{Point, Vec2};
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

/// Where a new point may join the path.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Grow {
    /// The new point joins the last one (the paper's text).
    Append,
    /// The new point may instead split a nearby segment A→B into A→P→B when
    /// that scores better (the detours seen in the authors' frames).
    Insert,
}

/// Settings of one progressive run.
#[derive(Clone, Debug, PartialEq)]
pub struct ProgressiveParams {
    /// Generations G, and so the number of points; with `until_met`, the
    /// most.
    pub points: usize,
    /// Stop once the error more ink can win ([`InkCanvas::unmet_total`])
    /// is at most this fraction of what it was at the start, or once
    /// [`STALL`] generations in a row have not improved the drawing (what
    /// is left is out of the line's reach).
    pub until_met: Option<f64>,
    /// Pen radius in working pixels.
    pub pen_radius: f64,
    /// Where each new point may join the path.
    pub grow: Grow,
    /// Segments longer than this (working pixels) are pen-up moves: no ink.
    pub max_jump: Option<f64>,
    /// The longest stroke the pen draws, working pixels: a candidate
    /// farther from the end (but not a pen-up jump) is drawn towards it
    /// this far. Short strokes make the line meander in small loops, the
    /// scribble's own shading, instead of ruling long straight hatches
    /// across a dark region; `None`: no limit.
    pub max_step: Option<f64>,
    /// Weight of the lookahead term: a candidate's score is its stroke's
    /// error change minus `lookahead` × the error still to be won around it
    /// ([`InkCanvas::unmet_near`]). 0 is the pure greedy rule.
    pub lookahead: f64,
    /// Random immigrants per generation ([`Backbone::immigrate`]): half
    /// drawn near the end of the drawing (strokes that can continue it),
    /// half anywhere ink is wanted (new regions).
    pub immigrants: usize,
    /// Candidates that lay no fresh ink rank below all others; off is the
    /// paper's pure rule.
    pub fresh_ink: bool,
    /// Immigrants are drawn where demand is still unmet, not where the
    /// target wanted ink before the drawing began.
    pub seek_unmet: bool,
    /// How much of its gain a stroke that turns straight back on the last
    /// one loses (in proportion to how far it turns back beyond a right
    /// angle): 0 scores by the error alone.
    pub turn_penalty: f64,
    /// How much of its gain a stroke loses for not turning as the line
    /// turns: [`CURL_TURN`] further in the sense of the last turn. The line
    /// coils in small loops that drift where ink is wanted, the texture of
    /// circular scribble art (Chiu et al.); 0: none.
    pub curl: f64,
    /// Threads that score each generation's batch (1 = the calling thread
    /// alone); see [`scoring_threads`](super::scoring_threads).
    pub threads: usize,
}

impl ProgressiveParams {
    /// Whether the stroke `a → b` is a pen-up move.
    fn is_jump(&self, a: Point, b: Point) -> bool {
        self.max_jump.is_some_and(|jump| a.distance(b) > jump)
    }
}

/// Generations in a row without a gain after which a run with
/// [`ProgressiveParams::until_met`] stops: the line only hops about.
pub const STALL: usize = 200;

/// The turn per stroke that [`ProgressiveParams::curl`] asks for, radians
/// (50°): with strokes of 2.5 mm, loops about 3 mm across.
pub const CURL_TURN: f64 = 0.87;

/// Window of the local immigrants, as a fraction of the long side.
const LOCAL_REACH: f64 = 0.05;

/// What one generation did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GenerationStats {
    /// 0-based index of the generation in its run.
    pub generation: usize,
    /// MSE of the whole drawing after this generation's point.
    pub mse: f64,
    /// PSNR of the whole drawing after this generation's point, dB.
    pub psnr: f64,
    /// Candidate evaluations so far in this run.
    pub evaluations: u64,
    /// The chosen point, working pixels.
    pub x: f64,
    /// The chosen point's y, working pixels (down).
    pub y: f64,
}

/// The outcome of a run: the path in drawing order and its history.
#[derive(Clone, Debug, PartialEq)]
pub struct RunResult {
    /// The path in drawing order, working pixels.
    pub points: Vec<Point>,
    /// The generation that added each point (insertions put later points
    /// between earlier ones), so the path at any generation `g` is the
    /// points with `born ≤ g`, in this order.
    pub born: Vec<usize>,
    /// One entry per generation that placed a point.
    pub stats: Vec<GenerationStats>,
}

impl RunResult {
    /// The path as it was after generation `g`.
    pub fn points_at(&self, g: usize) -> Vec<Point> {
        self.points
            .iter()
            .zip(&self.born)
            .filter(|&(_, &b)| b <= g)
            .map(|(&p, _)| p)
            .collect()
    }
}

/// Grows a path of `params.points` points on `canvas` (which may already
/// hold ink, e.g. earlier composite layers), committing its ink as it goes.
pub fn progressive(
    canvas: &mut InkCanvas,
    space: &SearchSpace,
    backbone: &mut dyn Backbone,
    params: &ProgressiveParams,
    rng: &mut Rng,
    progress: &mut dyn FnMut(&GenerationStats),
) -> RunResult {
    let mut state = LineState {
        canvas: canvas.clone(),
        path: GrowingPath::new(canvas.width(), canvas.height(), params.grow == Grow::Insert),
        unmet_at_end: 0,
        heading: None,
        turning: 0.0,
        reach_out: false,
        params: ProgressiveParams {
            immigrants: if backbone.takes_immigrants() {
                params.immigrants
            } else {
                0
            },
            ..params.clone()
        },
        space,
    };
    // Insertion replaces strokes; appending only ever adds ink.
    if params.grow == Grow::Insert {
        state.canvas.make_erasable();
    }
    let mut evaluations = 0;
    // One replica of the drawing per helper thread; none on one thread.
    let replicas = (1..params.threads).map(|_| state.clone()).collect();
    let stats = scoring::with_pool(replicas, |pool| {
        let mut stats = Vec::new();
        // The error more ink can win at which the drawing is done.
        let met = params
            .until_met
            .map(|fraction| (state.canvas.unmet_total() as f64 * fraction) as i64);
        let mut stalled = 0;
        for index in 0..params.points {
            if met.is_some_and(|met| state.canvas.unmet_total() <= met || stalled >= STALL) {
                break;
            }
            let before = state.canvas.error();
            let step = generation(&mut state, pool, backbone, index, rng);
            stalled = if state.canvas.error() < before {
                0
            } else {
                stalled + 1
            };
            evaluations += step.evaluations;
            if let Some(mut record) = step.record {
                record.evaluations = evaluations;
                progress(&record);
                stats.push(record);
            }
        }
        stats
    });
    let LineState {
        canvas: done, path, ..
    } = state;
    *canvas = done;
    let order = path.in_order();
    RunResult {
        points: order.iter().map(|&id| path.point(id)).collect(),
        born: order.iter().map(|&id| id as usize).collect(),
        stats,
    }
}

/// What one generation did: its record when it placed a point (with the
/// run's evaluation count still to be filled in), and how many candidates
/// it scored.
struct Step {
    record: Option<GenerationStats>,
    evaluations: u64,
}

/// One generation: ask, score, choose and place, tell, immigrate.
fn generation<'a>(
    state: &mut LineState<'a>,
    pool: &mut ScoringPool<'_, LineState<'a>>,
    backbone: &mut dyn Backbone,
    index: usize,
    rng: &mut Rng,
) -> Step {
    let params = &state.params;
    let generation = Generation {
        index,
        total: params.points,
        space: state.space,
        immigrants: params.immigrants,
    };
    let mut candidates = backbone.ask(&generation, rng);
    if params.max_step.is_some() {
        for p in &mut candidates {
            *p = state.within_step(*p);
        }
    }
    let scores = pool.score(state, &candidates);
    // The pen lifts only when the line cannot improve where it is, and
    // then it does: a stroke that only makes the drawing worse is taken
    // only when no jump is on offer.
    let stuck = !scores.iter().any(Scored::improves);
    let lift = stuck && scores.iter().any(|s| s.jump);
    // A line that may never lift the pen and cannot improve where it is
    // reaches out with a long stroke next, instead of crawling.
    let reach_out = stuck && params.max_jump.is_none();
    let fitness: Vec<Option<f64>> = scores
        .iter()
        .map(|s| s.counts(stuck, lift).then_some(s.value))
        .collect();
    let fitness = rank_useless_last(&fitness);
    let choice = best_index(&fitness).map(|best| {
        (
            Choice {
                point: candidates[best],
                placement: scores[best].placement,
            },
            scores[best].delta.error,
        )
    });
    // The next immigrants' own stream (none for none): a helper draws them
    // from the new state while the backbone runs here.
    let immigrant_seed = if state.params.immigrants > 0 {
        rng.random()
    } else {
        0
    };
    let record = choice.map(|(change, delta)| {
        let before = state.canvas.error();
        state.apply(&change);
        debug_assert_eq!(state.canvas.error(), before + delta, "scores are exact");
        let mse = mse_from_error(
            state.canvas.error(),
            state.canvas.width() * state.canvas.height(),
        );
        GenerationStats {
            generation: index,
            mse,
            psnr: psnr_from_mse(mse),
            evaluations: 0,
            x: change.point.x,
            y: change.point.y,
        }
    });
    pool.changed(choice.map(|c| c.0), immigrant_seed);
    state.reach_out = reach_out;
    backbone.tell(&fitness, &generation, rng);
    if state.params.immigrants > 0 {
        backbone.immigrate(pool.prepared(state));
    }
    Step {
        record,
        evaluations: candidates.len() as u64,
    }
}

/// Fitness for the backbone: useless candidates (`None`) get one unit less
/// than the worst useful one, so they rank last without distorting any
/// fitness-proportional rule; the drawing takes one only when all are.
fn rank_useless_last(fitness: &[Option<f64>]) -> Vec<f64> {
    let worst = fitness
        .iter()
        .flatten()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let floor = if worst.is_finite() { worst - 1.0 } else { 0.0 };
    fitness.iter().map(|f| f.unwrap_or(floor)).collect()
}

/// How a scored candidate would join the path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Placement {
    /// The first point of the path.
    Start,
    /// After the last point.
    Append,
    /// Between point `after` and its successor.
    Insert { after: u32 },
}

/// Per-thread buffers, so scoring allocates nothing in steady state.
#[derive(Default)]
struct Scratch {
    first: Stamp,
    second: Stamp,
    both: Stamp,
}

/// The drawing state every scoring thread replicates: the canvas, the path
/// and the rules, and the search space all share.
#[derive(Clone)]
struct LineState<'a> {
    canvas: InkCanvas,
    path: GrowingPath,
    /// The error still to be won around the path's end
    /// ([`InkCanvas::unmet_near`]), for the lookahead: kept by `apply`.
    unmet_at_end: i64,
    /// The direction of the last stroke drawn up to the path's end (none
    /// at the start or after a pen-up jump), for the turn penalty.
    heading: Option<Vec2>,
    /// The signed angle the last stroke turned from the one before it
    /// (0 at the start or after a jump), for the curl.
    turning: f64,
    /// Whether the next stroke may be longer than `max_step`: the line
    /// was stuck and may not lift the pen (no `max_jump`), so a short
    /// stroke would only crawl across paper that wants no ink.
    reach_out: bool,
    params: ProgressiveParams,
    space: &'a SearchSpace,
}

/// A generation's choice, as every replica applies it.
#[derive(Clone, Copy, Debug)]
struct Choice {
    point: Point,
    placement: Placement,
}

impl Replica for LineState<'_> {
    type Change = Choice;
    type Candidate = Point;
    type Score = Scored;
    type Scratch = Scratch;

    /// The random immigrants ([`Backbone::immigrate`]) of stream `seed`:
    /// half near the end of the drawing, half anywhere ink is wanted.
    fn prepare(&self, seed: u64, out: &mut Vec<Point>) {
        let mut rng = Rng::seed_from_u64(seed);
        out.clear();
        out.extend(self.immigrants(&mut rng));
    }

    fn apply(&mut self, change: &Choice) {
        let from = self.end();
        self.path.place(
            &mut self.canvas,
            change.point,
            change.placement,
            &self.params,
        );
        // An insertion leaves the end, and so the heading, where they were.
        if !matches!(change.placement, Placement::Insert { .. }) {
            let before = self.heading;
            self.heading = from
                .filter(|&a| {
                    change.placement == Placement::Append && !self.params.is_jump(a, change.point)
                })
                .map(|a| change.point - a)
                .filter(|d| d.hypot2() > 0.0)
                .map(|d| d.normalize());
            self.turning = match (before, self.heading) {
                (Some(a), Some(b)) => a.cross(b).atan2(a.dot(b)),
                _ => 0.0,
            };
        }
        self.unmet_at_end = self.end().map_or(0, |end| self.canvas.unmet_near(end));
    }

    /// The error change of the best way to add `p`, that way, and the
    /// backbone's fitness (computed here because it is per candidate and
    /// this runs in parallel).
    fn score(&self, p: Point, s: &mut Scratch) -> Scored {
        let (delta, placement) = self.best_placement(p, s);
        let end = self.end();
        let jump = placement == Placement::Append && end.is_some_and(|a| self.params.is_jump(a, p));
        // The lookahead values moving the path's end towards unmet demand;
        // an insertion leaves the end where it is.
        let moved = match placement {
            Placement::Insert { .. } => 0,
            _ => self.canvas.unmet_near(p) - self.unmet_at_end,
        };
        // A stroke that turns back on the last one earns less of its gain:
        // zigzags across a contour hatch it instead of tracing it.
        let credit = match (placement, self.heading, end) {
            (Placement::Append, Some(heading), Some(end)) if !jump && delta.error < 0 => {
                let towards = (p - end).normalize();
                let turn = towards.dot(heading);
                // The curl's trigonometry only where it is on: this runs
                // for every candidate.
                let uncurled = if self.params.curl > 0.0 {
                    let wanted = CURL_TURN.copysign(self.turning);
                    let angle = heading.cross(towards).atan2(turn);
                    self.params.curl * (1.0 - (angle - wanted).cos()) / 2.0
                } else {
                    0.0
                };
                1.0 - self.params.turn_penalty * (-turn).max(0.0) - uncurled
            }
            _ => 1.0,
        };
        Scored {
            delta,
            placement,
            jump,
            inks: !self.params.fresh_ink || delta.fresh > 0 || placement == Placement::Start,
            value: self.params.lookahead * moved as f64 - credit * delta.error as f64,
        }
    }
}

/// A candidate's score: see [`LineState::score`].
#[derive(Clone, Copy, Debug)]
struct Scored {
    delta: Delta,
    placement: Placement,
    /// A pen-up move (longer than `max_jump`): it lays no ink.
    jump: bool,
    /// It lays fresh ink, or the fresh-ink rule is off.
    inks: bool,
    /// The candidate's fitness, if it [counts](Self::counts): the
    /// lookahead's value of moving the path's end minus the error change.
    value: f64,
}

impl Scored {
    /// Whether the candidate improves the drawing where the pen is.
    fn improves(&self) -> bool {
        self.delta.error < 0 && !self.jump
    }

    /// Whether the candidate may be drawn, when the line is `stuck` (no
    /// candidate improves it without a jump) or not, and when the pen is
    /// to `lift` (stuck, and a jump is on offer). A stroke over existing
    /// ink only changes nothing: taking it would let the drawing loiter on
    /// finished edges (unless the fresh-ink rule is off). A pen-up jump
    /// lays no ink either, but moves the pen: it counts when the line is
    /// stuck, and the lookahead must pay for it; then strokes that only
    /// make the drawing worse do not count (taken one after another, they
    /// pile into a knot where the line is stuck).
    fn counts(&self, stuck: bool, lift: bool) -> bool {
        if self.jump { stuck } else { self.inks && !lift }
    }
}

impl LineState<'_> {
    /// Where the path ends.
    fn end(&self) -> Option<Point> {
        self.path.tail().map(|t| self.path.point(t))
    }

    /// `p`, or the point `max_step` from the end towards it when it is
    /// farther and not a pen-up jump ([`ProgressiveParams::max_step`]),
    /// unless the line is to reach out ([`LineState::reach_out`]).
    fn within_step(&self, p: Point) -> Point {
        let (Some(step), Some(end)) = (self.params.max_step, self.end()) else {
            return p;
        };
        if self.reach_out {
            return p;
        }
        let reach = p - end;
        let length = reach.hypot();
        if length <= step || self.params.is_jump(end, p) {
            p
        } else {
            end + reach * (step / length)
        }
    }

    /// Random immigrants ([`Backbone::immigrate`]): half near the end of
    /// the drawing, half anywhere ink is wanted.
    fn immigrants(&self, rng: &mut Rng) -> Vec<Point> {
        let space = self.space;
        let anchor = self.end();
        let reach = LOCAL_REACH * space.extent();
        let unmet = |p: Point| self.canvas.unmet_at(p);
        (0..self.params.immigrants)
            .map(|i| match (anchor, self.params.seek_unmet) {
                (Some(a), false) if i % 2 == 0 => space.sample_near(a, reach, rng),
                (Some(a), true) if i % 2 == 0 => space.sample_near_by(a, reach, rng, unmet),
                (_, false) => space.sample(rng),
                (_, true) => space.sample_by(rng, unmet),
            })
            .collect()
    }

    /// The error change of the best way to add `p`, and that way.
    fn best_placement(&self, p: Point, s: &mut Scratch) -> (Delta, Placement) {
        let Some(tail) = self.path.tail() else {
            return (self.stroke_delta(p, p), Placement::Start);
        };
        let mut best = (
            self.stroke_delta(self.path.point(tail), p),
            Placement::Append,
        );
        if self.params.grow == Grow::Insert {
            for after in self.path.segments_near(p) {
                let (a, b) = self.path.segment(after);
                stroke(&self.canvas, a, p, &self.params, &mut s.first);
                stroke(&self.canvas, p, b, &self.params, &mut s.second);
                s.both.set_union(&s.first, &s.second);
                let delta = self
                    .canvas
                    .delta_replace(self.path.segment_stamp(after), &s.both);
                if delta.error < best.0.error {
                    best = (delta, Placement::Insert { after });
                }
            }
        }
        best
    }

    /// What the stroke `a → b` would change: nothing for a pen-up jump.
    fn stroke_delta(&self, a: Point, b: Point) -> Delta {
        if self.params.is_jump(a, b) {
            Delta::default()
        } else {
            self.canvas.score_segment(a, b, self.params.pen_radius)
        }
    }
}

/// The ink of the stroke `a → b`: none for a pen-up jump.
fn stroke(canvas: &InkCanvas, a: Point, b: Point, params: &ProgressiveParams, out: &mut Stamp) {
    if params.is_jump(a, b) {
        out.clear();
    } else {
        canvas.stamp_segment(a, b, params.pen_radius, out);
    }
}

const NONE: u32 = u32::MAX;

/// The path being grown: points in an arena linked in drawing order (so that
/// insertion is O(1)), the committed ink of each segment (so that a split
/// segment can be erased exactly), and a grid for finding segments near a
/// point.
#[derive(Clone)]
struct GrowingPath {
    points: Vec<Point>,
    next: Vec<u32>,
    prev: Vec<u32>,
    /// Whether segments can be split ([`Grow::Insert`]): only then are their
    /// stamps and the point grid kept (appending only ever adds ink, and
    /// every thread applies every choice).
    insertable: bool,
    /// `stamps[i]`: the ink of the segment from point `i` to its successor.
    stamps: Vec<Stamp>,
    /// Where each new stamp is built before it is stored at its exact
    /// size: growing a fresh stamp cell by cell reallocated it several
    /// times a generation, on every thread.
    building: Stamp,
    head: u32,
    tail: u32,
    grid: PointGrid,
}

impl GrowingPath {
    fn new(width: usize, height: usize, insertable: bool) -> Self {
        Self {
            insertable,
            points: Vec::new(),
            next: Vec::new(),
            prev: Vec::new(),
            stamps: Vec::new(),
            building: Stamp::new(),
            head: NONE,
            tail: NONE,
            grid: PointGrid::new(width, height),
        }
    }

    fn tail(&self) -> Option<u32> {
        (self.tail != NONE).then_some(self.tail)
    }

    fn point(&self, id: u32) -> Point {
        self.points[id as usize]
    }

    /// The segment starting at point `after`.
    fn segment(&self, after: u32) -> (Point, Point) {
        (self.point(after), self.point(self.next[after as usize]))
    }

    fn segment_stamp(&self, after: u32) -> &Stamp {
        &self.stamps[after as usize]
    }

    /// Starts of the segments that touch the points nearest to `p`.
    fn segments_near(&self, p: Point) -> impl Iterator<Item = u32> + '_ {
        let mut starts: Vec<u32> = Vec::with_capacity(2 * INSERT_NEIGHBOURS);
        let (nearest, found) = self.grid.nearest(p, &self.points);
        for &id in &nearest[..found] {
            for start in [self.prev[id as usize], id] {
                if start != NONE && self.next[start as usize] != NONE && !starts.contains(&start) {
                    starts.push(start);
                }
            }
        }
        starts.into_iter()
    }

    fn push_point(&mut self, p: Point) -> u32 {
        let id = self.points.len() as u32;
        self.points.push(p);
        self.next.push(NONE);
        self.prev.push(NONE);
        if self.insertable {
            self.stamps.push(Stamp::new());
            self.grid.insert(p, id);
        }
        id
    }

    /// Adds `p` as `placement` says and commits its ink to `canvas`.
    fn place(
        &mut self,
        canvas: &mut InkCanvas,
        p: Point,
        placement: Placement,
        params: &ProgressiveParams,
    ) {
        let id = self.push_point(p);
        match placement {
            Placement::Start => {
                stroke(canvas, p, p, params, &mut self.building);
                canvas.commit(&self.building);
                self.head = id;
                self.tail = id;
            }
            Placement::Append => {
                let tail = self.tail as usize;
                stroke(canvas, self.points[tail], p, params, &mut self.building);
                canvas.commit(&self.building);
                if self.insertable {
                    self.stamps[tail] = self.building.clone();
                }
                self.next[tail] = id;
                self.prev[id as usize] = tail as u32;
                self.tail = id;
            }
            Placement::Insert { after } => {
                let (a, b) = self.segment(after);
                let successor = self.next[after as usize];
                canvas.erase(&self.stamps[after as usize]);
                for (from, to, ink) in [(a, p, after), (p, b, id)] {
                    stroke(canvas, from, to, params, &mut self.building);
                    canvas.commit(&self.building);
                    self.stamps[ink as usize] = self.building.clone();
                }
                self.next[after as usize] = id;
                self.prev[id as usize] = after;
                self.next[id as usize] = successor;
                self.prev[successor as usize] = id;
            }
        }
    }

    /// Point ids in drawing order. Ids count generations: one point each.
    fn in_order(&self) -> Vec<u32> {
        let mut out = Vec::with_capacity(self.points.len());
        let mut id = self.head;
        while id != NONE {
            out.push(id);
            id = self.next[id as usize];
        }
        out
    }
}

/// How many nearby path points the insert mode considers.
const INSERT_NEIGHBOURS: usize = 3;
/// Cell side of the point grid, working pixels.
const GRID_CELL: f64 = 8.0;

/// A uniform grid of point ids for nearest-point queries.
#[derive(Clone)]
struct PointGrid {
    cols: usize,
    rows: usize,
    cells: Vec<Vec<u32>>,
}

impl PointGrid {
    fn new(width: usize, height: usize) -> Self {
        let cols = (width as f64 / GRID_CELL).ceil().max(1.0) as usize;
        let rows = (height as f64 / GRID_CELL).ceil().max(1.0) as usize;
        Self {
            cols,
            rows,
            cells: vec![Vec::new(); cols * rows],
        }
    }

    fn cell_of(&self, p: Point) -> (usize, usize) {
        let cx = ((p.x / GRID_CELL).floor().max(0.0) as usize).min(self.cols - 1);
        let cy = ((p.y / GRID_CELL).floor().max(0.0) as usize).min(self.rows - 1);
        (cx, cy)
    }

    fn insert(&mut self, p: Point, id: u32) {
        let (cx, cy) = self.cell_of(p);
        self.cells[cy * self.cols + cx].push(id);
    }

    /// The [`INSERT_NEIGHBOURS`] ids nearest to `p` among the points in
    /// the 3 × 3 cells around it (ties broken by id), nearest first, and
    /// how many there are. A running top few, not a sort of every point
    /// there: this runs for every candidate, and a long drawing puts
    /// hundreds of points in those cells. Sorting them all made `--grow
    /// insert` 45 times as slow as appending (20 000 points, population
    /// 200, on the camera: medians 28.5 s against 0.64 s); this makes it
    /// 11 (6.9 s), the rest being the scoring of up to six splits per
    /// candidate (BENCHMARKS.md).
    fn nearest(&self, p: Point, points: &[Point]) -> ([u32; INSERT_NEIGHBOURS], usize) {
        let (cx, cy) = self.cell_of(p);
        // The 3 × 3 cells nearest first, so that a cell none of whose
        // points can beat the few found is passed over unread (the same
        // few as reading them all: a point as far as the last of them is
        // still read, for its id).
        let mut cells = [(f64::INFINITY, 0usize); 9];
        let mut count = 0;
        let gap = |cell: usize, at: f64| {
            let lo = cell as f64 * GRID_CELL;
            (lo - at).max(at - (lo + GRID_CELL)).max(0.0)
        };
        for y in cy.saturating_sub(1)..=(cy + 1).min(self.rows - 1) {
            for x in cx.saturating_sub(1)..=(cx + 1).min(self.cols - 1) {
                let (gx, gy) = (gap(x, p.x), gap(y, p.y));
                cells[count] = (gx * gx + gy * gy, y * self.cols + x);
                count += 1;
            }
        }
        let cells = &mut cells[..count];
        cells.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let closer =
            |a: &(f64, u32), b: &(f64, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).is_lt();
        let mut best = [(f64::INFINITY, NONE); INSERT_NEIGHBOURS];
        let mut found = 0;
        for &(reach, cell) in cells.iter() {
            if found == INSERT_NEIGHBOURS && reach > best[INSERT_NEIGHBOURS - 1].0 {
                break;
            }
            for &id in &self.cells[cell] {
                let entry = (points[id as usize].distance_squared(p), id);
                if found < INSERT_NEIGHBOURS {
                    best[found] = entry;
                    found += 1;
                } else if closer(&entry, &best[INSERT_NEIGHBOURS - 1]) {
                    best[INSERT_NEIGHBOURS - 1] = entry;
                } else {
                    continue;
                }
                // Keep the few in order: one step of an insertion sort.
                let mut i = found - 1;
                while i > 0 && closer(&best[i], &best[i - 1]) {
                    best.swap(i, i - 1);
                    i -= 1;
                }
            }
        }
        (best.map(|b| b.1), found)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::{BackboneParams, backbone};

    #[test]
    fn the_nearest_points_are_those_a_sort_of_the_nine_cells_gives() {
        // The pruned running top few against the plain definition: every
        // point of the 3 × 3 cells sorted by distance, then id. Clustered
        // points (a long drawing's) and exact ties included.
        let mut rng = Rng::seed_from_u64(7);
        let mut grid = PointGrid::new(100, 60);
        let mut points = Vec::new();
        for i in 0..3000u32 {
            let p = if i % 3 == 0 {
                Point::new(rng.random_range(40.0..44.0), rng.random_range(20.0..22.0))
            } else {
                Point::new(
                    rng.random_range(0.0..100.0_f64).round(),
                    rng.random_range(0.0..60.0_f64).round(),
                )
            };
            grid.insert(p, i);
            points.push(p);
        }
        for _ in 0..2000 {
            let p = Point::new(
                rng.random_range(0.0..100.0_f64).round(),
                rng.random_range(0.0..60.0_f64).round(),
            );
            let (cx, cy) = grid.cell_of(p);
            let mut all: Vec<(f64, u32)> = Vec::new();
            for y in cy.saturating_sub(1)..=(cy + 1).min(grid.rows - 1) {
                for x in cx.saturating_sub(1)..=(cx + 1).min(grid.cols - 1) {
                    for &id in &grid.cells[y * grid.cols + x] {
                        all.push((points[id as usize].distance_squared(p), id));
                    }
                }
            }
            all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let expected: Vec<u32> = all.iter().take(INSERT_NEIGHBOURS).map(|a| a.1).collect();
            let (nearest, found) = grid.nearest(p, &points);
            assert_eq!(&nearest[..found], expected.as_slice(), "at {p:?}");
        }
    }
    use crate::target::Target;
    use rand::SeedableRng;

    /// A small run of `algo` on `threads` threads: its path, per-generation
    /// records and the final canvas error.
    fn run(algo: &str, grow: Grow, threads: usize) -> (RunResult, i64) {
        let (w, h) = (48, 40);
        let demand = (0..w * h)
            .map(|p| {
                let (x, y) = ((p % w) as i32, (p / w) as i32);
                // Two rings of edges: something to trace in every quadrant.
                let r = (x - 24).pow(2) + (y - 20).pow(2);
                if (100..160).contains(&r) || (300..380).contains(&r) {
                    255
                } else {
                    0
                }
            })
            .collect();
        let target = Target::from_demand(w, h, demand);
        let mut canvas = InkCanvas::new(&target);
        let space = SearchSpace::weighted(w, target.demand());
        let params = BackboneParams {
            population: 24,
            ..BackboneParams::default()
        };
        let mut backbone = backbone(algo, &params).unwrap();
        let params = ProgressiveParams {
            points: 150,
            pen_radius: 0.6,
            grow,
            max_jump: Some(12.0),
            max_step: None,
            until_met: None,
            lookahead: 0.1,
            immigrants: 6,
            fresh_ink: true,
            seek_unmet: false,
            turn_penalty: 0.0,
            curl: 0.0,
            threads,
        };
        let mut rng = Rng::seed_from_u64(11);
        let result = progressive(
            &mut canvas,
            &space,
            backbone.as_mut(),
            &params,
            &mut rng,
            &mut |_| {},
        );
        (result, canvas.error())
    }

    #[test]
    fn any_number_of_scoring_threads_gives_the_same_run() {
        // More threads than cores too: helpers then sleep while they wait.
        for (algo, grow) in [
            ("ga", Grow::Append),
            ("hho", Grow::Append),
            ("ga", Grow::Insert),
        ] {
            let (reference, error) = run(algo, grow, 1);
            assert_eq!(reference.points.len(), 150, "{algo} {grow:?}");
            for threads in [2, 3, 5] {
                let (other, other_error) = run(algo, grow, threads);
                assert_eq!(other, reference, "{algo} {grow:?}, {threads} threads");
                assert_eq!(other_error, error, "{algo} {grow:?}, {threads} threads");
            }
        }
    }
}
