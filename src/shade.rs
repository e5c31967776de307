//! The photo's light and dark as a meander: one line wanders through the
//! dark parts of the picture, and its spacing sets the grey, as a scribble
//! artist shades (and as in TSP art, Kaplan and Bosch 2005, and the
//! circular scribbles of Chiu et al. 2015, which start from the same tour).
//!
//! Three steps, each linear in the points:
//! 1. **stipple** ([`stipple`]): the points a tour needs for the tone's
//!    share of paper under ink ([`crate::target::Target::tone`]), by error
//!    diffusion on a grid finer than the pen, each point jittered within its
//!    cell (blue noise: even spacing, no grid);
//! 2. **tour** ([`tour`]): greedy nearest neighbour through them, cut
//!    where the next point is much farther than the local spacing and no
//!    straight line through the dark reaches one ([`Links`]), so the pen
//!    lifts between regions, not inside them; then strokes whose ends
//!    meet are chained ([`join`]) and short ones taken into a longer one
//!    beside them ([`splice`]);
//! 3. **soften**: three passes of a binomial filter, so the tour's zigzag
//!    at the points' scale becomes a soft meander; the tour's stragglers
//!    (strokes of a few points) are dropped.
//!
//! Why here rather than by the optimiser: the pixel-by-pixel error cannot
//! see a grey made of line spacing (a third of a pen's pass on a pixel
//! ties with none), and the metaheuristic shaded dark regions in noisy
//! knots of uneven density that blind panels read as clutter (QUALITY.md,
//! rounds 24 to 29). The optimiser draws the features over the shading,
//! on a canvas that already holds its ink. Why hand-written: no crate
//! stipples a density field or tours a point set with pen lifts; the
//! bucket grid is the nearest-neighbour index a greedy tour needs (points
//! leave it as they are visited).

use crate::optimize::Rng;
use kurbo::Point;
use rand::{RngExt, SeedableRng};

/// Spacing of the meander's points where the paper is all ink, in pen
/// widths; elsewhere `SPACING_AT_FULL / coverage`. The tour lays about one
/// step of line per point, a step a little under the spacing, so the share
/// of paper under ink is about pen × step / spacing²; measured on flat
/// greys by the optimiser's ink model, the darkness is within 0.03 of the
/// coverage asked up to 0.4, and 0.54 at 0.6 (the loops overlap more as
/// they close up).
const SPACING_AT_FULL: f64 = 0.68;

/// The tour lifts the pen when the next point is more than this many local
/// spacings away, and more than [`JUMP_PENS`]: a gap the meander would
/// bridge with a visible straight line.
const JUMP_SPACINGS: f64 = 4.0;

/// The tour never lifts the pen for less than this many pen widths (2.4 mm
/// with a 0.3 mm pen): where the meander is dense, four spacings are a
/// millimetre, and half the greedy tour's dead ends were a step or two
/// beyond it. A link this short does not show in a dense shading; with
/// [`join`] it cut the camera's pen lifts from 1994 to 749 for 7 % more
/// ink (the stragglers it keeps), the tone measure unchanged (QUALITY.md,
/// round 30).
const JUMP_PENS: f64 = 8.0;

/// The fewest points a stroke of the meander keeps: shorter ones, left
/// after [`join`], are the stragglers the greedy tour leaves behind and
/// picks up later, specks that each cost a pen lift. Dropping them cut the camera's pen lifts from
/// 3036 to 1994 for 2 % of its ink, its tone measure unchanged and no
/// difference to the eye (QUALITY.md, round 29).
const MIN_STROKE_POINTS: usize = 8;

/// A link through the dark may be this many times the reach: inside a
/// dark region a dead end of the greedy tour is rarely more than a few
/// millimetres from unvisited points, and a straight link there is lost
/// in the shading, where a pen lift leaves a dot and costs time.
const DARK_LINK_REACH: f64 = 3.0;

/// Paper at least this dark all along a link hides it (a share under ink).
const DARK_LINK_COVERAGE: f32 = 0.3;

/// Passes of the binomial filter over each stroke.
const SOFTEN_PASSES: usize = 3;

/// The stipple grid's cell, in pen widths: where the paper is all ink a
/// cell asks for (0.4 / 0.68)² ≈ 0.35 points, under the half at which the
/// error diffusion would saturate.
const CELL_PENS: f64 = 0.4;

/// Most stipple cells: the grid coarsens beyond it (a huge page with a
/// thin pen), so that memory stays bounded.
const MAX_CELLS: f64 = 16.0e6;

/// Most points a meander may have: about 150 bytes each through the tour,
/// the document and the writers, so that a drawing stays within the
/// memory budget (an A3 poster at `--density 2` needs about a million).
pub const MAX_POINTS: f64 = 2.5e6;

/// About how many points the meander of `coverage` needs for a pen
/// `pen_px` wide (the stipple's density summed over the raster).
pub fn points_needed(coverage: &[f32], pen_px: f64) -> f64 {
    let per_unit = 1.0 / (SPACING_AT_FULL * pen_px).powi(2);
    coverage.iter().map(|&c| f64::from(c).powi(2)).sum::<f64>() * per_unit
}

/// The meander for `coverage` (the share of paper under ink per pixel of a
/// `width` × `height` raster): strokes in working pixels, for a pen
/// `pen_px` wide. `max_jump`: the pen never lifts for less; `None`, it
/// never lifts at all (one line). Same inputs and seed, same strokes.
pub fn meander(
    coverage: &[f32],
    width: usize,
    height: usize,
    pen_px: f64,
    max_jump: Option<f64>,
    seed: u64,
) -> Vec<Vec<Point>> {
    let points = stipple(coverage, width, height, pen_px, seed);
    let links = Links {
        coverage,
        width,
        height,
        pen_px,
        max_jump,
    };
    let strokes = splice(join(tour(&points, &links), &links), &links);
    match max_jump {
        Some(_) => strokes
            .into_iter()
            .filter(|s| s.len() >= MIN_STROKE_POINTS)
            .map(soften)
            .collect(),
        // One line: the strokes joined end to start, in order, nothing
        // dropped.
        None => vec![soften(strokes.concat())],
    }
}

/// Where the meander's pen may go next without lifting.
struct Links<'a> {
    coverage: &'a [f32],
    width: usize,
    height: usize,
    pen_px: f64,
    /// The longest link (`--max-jump`), px; `None`: any.
    max_jump: Option<f64>,
}

impl Links<'_> {
    /// How far the pen goes from `p` without lifting: [`JUMP_SPACINGS`]
    /// local spacings, at least [`JUMP_PENS`], at most the longest link.
    fn reach(&self, p: Point) -> f64 {
        let c = f64::from(sample(self.coverage, self.width, self.height, p)).max(1e-3);
        let step = (JUMP_SPACINGS * SPACING_AT_FULL * self.pen_px / c).max(JUMP_PENS * self.pen_px);
        self.max_jump.map_or(step, |most| step.min(most))
    }

    /// Whether the pen may go from `a` to `b` without lifting: within
    /// reach, or up to [`DARK_LINK_REACH`] times farther along a straight
    /// line that never leaves paper darker than [`DARK_LINK_COVERAGE`],
    /// where the shading hides it.
    fn links(&self, a: Point, b: Point) -> bool {
        let d = a.distance(b);
        d <= self.reach(a) || (d <= self.dark_reach(a) && self.through_dark(a, b))
    }

    fn dark_reach(&self, p: Point) -> f64 {
        let far = DARK_LINK_REACH * self.reach(p);
        self.max_jump.map_or(far, |most| far.min(most))
    }

    /// Whether the coverage, sampled every pen width from `a` to `b`, stays
    /// at least [`DARK_LINK_COVERAGE`].
    fn through_dark(&self, a: Point, b: Point) -> bool {
        let steps = (a.distance(b) / self.pen_px).ceil().max(1.0) as usize;
        (0..=steps).all(|k| {
            let p = a.lerp(b, k as f64 / steps as f64);
            sample(self.coverage, self.width, self.height, p) >= DARK_LINK_COVERAGE
        })
    }

    /// The nearest point of `buckets` the pen may go to from `p`: the
    /// nearest within reach, else the nearest within the dark reach when
    /// its line runs through the dark.
    fn next(
        &self,
        index: &Buckets,
        buckets: &[Vec<u32>],
        points: &[Point],
        p: Point,
    ) -> Option<usize> {
        index
            .nearest(buckets, points, p, self.reach(p))
            .or_else(|| {
                // A link from light paper cannot run through the dark, and the
                // reach there is long: no search.
                if sample(self.coverage, self.width, self.height, p) < DARK_LINK_COVERAGE {
                    return None;
                }
                index
                    .nearest(buckets, points, p, self.dark_reach(p))
                    .filter(|&n| self.through_dark(p, points[n]))
            })
    }
}

/// The coverage at `p` (working pixels), by the nearest pixel.
fn sample(coverage: &[f32], width: usize, height: usize, p: Point) -> f32 {
    let x = (p.x.max(0.0) as usize).min(width - 1);
    let y = (p.y.max(0.0) as usize).min(height - 1);
    coverage[y * width + x]
}

/// Points whose density follows `coverage` (a share of paper under ink
/// needs `(coverage / (SPACING_AT_FULL × pen))²` points per square pixel):
/// Floyd–Steinberg error diffusion in serpentine order on a grid of
/// [`CELL_PENS`] pen widths, each point placed at random within its cell.
/// In raster order of their cells.
pub fn stipple(
    coverage: &[f32],
    width: usize,
    height: usize,
    pen_px: f64,
    seed: u64,
) -> Vec<Point> {
    let area = (width * height) as f64;
    let cell = (pen_px * CELL_PENS).max((area / MAX_CELLS).sqrt());
    let (cols, rows) = (
        ((width as f64 / cell).ceil() as usize).max(1),
        ((height as f64 / cell).ceil() as usize).max(1),
    );
    let per_cell = |x: usize, y: usize| {
        let centre = Point::new((x as f64 + 0.5) * cell, (y as f64 + 0.5) * cell);
        let c = f64::from(sample(coverage, width, height, centre));
        (c * cell / (SPACING_AT_FULL * pen_px)).powi(2) as f32
    };
    let mut rng = Rng::seed_from_u64(seed);
    let mut points = Vec::new();
    let mut here = vec![0f32; cols];
    let mut below = vec![0f32; cols];
    for y in 0..rows {
        for (x, value) in here.iter_mut().enumerate() {
            *value += per_cell(x, y);
        }
        let forward = y % 2 == 0;
        for i in 0..cols {
            let x = if forward { i } else { cols - 1 - i };
            let value = here[x];
            let dot = value >= 0.5;
            if dot {
                points.push(Point::new(
                    (x as f64 + rng.random::<f64>()) * cell,
                    (y as f64 + rng.random::<f64>()) * cell,
                ));
            }
            let error = value - f32::from(u8::from(dot));
            let ahead = if forward { x + 1 } else { x.wrapping_sub(1) };
            let behind = if forward { x.wrapping_sub(1) } else { x + 1 };
            if ahead < cols {
                here[ahead] += error * 7.0 / 16.0;
                below[ahead] += error / 16.0;
            }
            if behind < cols {
                below[behind] += error * 3.0 / 16.0;
            }
            below[x] += error * 5.0 / 16.0;
        }
        std::mem::swap(&mut here, &mut below);
        below.fill(0.0);
    }
    // Raster order of cells: rows alternate in the diffusion, not here.
    points.sort_by(|a, b| {
        let key = |p: &Point| ((p.y / cell) as usize, (p.x / cell) as usize);
        key(a).cmp(&key(b))
    });
    points
}

/// A greedy nearest-neighbour tour through `points`, cut into strokes
/// where the nearest unvisited point is farther than `reach` (at the
/// current point); a new stroke starts at the first unvisited point in
/// `points`' order (the document's ordering cuts the pen-up travel between
/// strokes later).
fn tour(points: &[Point], links: &Links) -> Vec<Vec<Point>> {
    if points.is_empty() {
        return Vec::new();
    }
    let index = Buckets::new(points);
    let mut buckets = index.buckets.clone();
    let mut visited = vec![false; points.len()];
    let mut strokes = Vec::new();
    let mut stroke = Vec::new();
    let mut next_start = 0;
    let mut current: Option<usize> = None;
    let mut left = points.len();
    while left > 0 {
        let next = current.and_then(|c| {
            let here = points[c];
            links.next(&index, &buckets, points, here)
        });
        let at = match next {
            Some(n) => n,
            None => {
                if !stroke.is_empty() {
                    strokes.push(std::mem::take(&mut stroke));
                }
                while visited[next_start] {
                    next_start += 1;
                }
                next_start
            }
        };
        visited[at] = true;
        index.remove(&mut buckets, points[at], at);
        stroke.push(points[at]);
        current = Some(at);
        left -= 1;
    }
    strokes.push(stroke);
    strokes
}

/// `strokes` chained end to end wherever an end lies within `reach` (at
/// the chain's end) of another stroke's end, turned round as needed:
/// greedily, each chain grown at its tail and then at its head. The greedy
/// tour gets stuck where its neighbourhood is used up, and its later
/// strokes often start or end next to where an earlier one stopped; each
/// join is a pen lift saved for a step the tour could have taken.
fn join(strokes: Vec<Vec<Point>>, links: &Links) -> Vec<Vec<Point>> {
    if strokes.len() < 2 {
        return strokes;
    }
    // End 2k is stroke k's first point, 2k + 1 its last.
    let ends: Vec<Point> = strokes
        .iter()
        .flat_map(|s| [s[0], s[s.len() - 1]])
        .collect();
    let index = Buckets::new(&ends);
    let mut buckets = index.buckets.clone();
    let mut strokes: Vec<Option<Vec<Point>>> = strokes.into_iter().map(Some).collect();
    let mut take = |k: usize, buckets: &mut [Vec<u32>]| {
        index.remove(buckets, ends[2 * k], 2 * k);
        index.remove(buckets, ends[2 * k + 1], 2 * k + 1);
        strokes[k].take().expect("a stroke is taken once")
    };
    let mut chains = Vec::new();
    for first in 0..ends.len() / 2 {
        if !index.holds(&buckets, ends[2 * first], 2 * first) {
            continue;
        }
        let mut chain = take(first, &mut buckets);
        for _ in 0..2 {
            loop {
                let tail = chain[chain.len() - 1];
                let Some(end) = links.next(&index, &buckets, &ends, tail) else {
                    break;
                };
                let mut next = take(end / 2, &mut buckets);
                if end % 2 == 1 {
                    next.reverse();
                }
                chain.extend(next);
            }
            chain.reverse();
        }
        chains.push(chain);
    }
    chains
}

/// Strokes shorter than this are guests for [`splice`], longer ones its
/// hosts.
const HOST_POINTS: usize = 64;

/// Short strokes spliced into longer ones: a guest goes between two
/// consecutive points of a host that lie within `reach` of its two ends
/// (h → guest → h′ for the step h → h′), turned round as needed, greedily
/// in the strokes' order. What [`join`] leaves are mostly pockets the
/// greedy tour skipped and came back for later, next to a stroke that
/// passed them by: each splice is a pen lift saved for two links no longer
/// than the tour would take. A gap takes one guest, and the two steps
/// beside it none, so that no link runs from one guest to another.
fn splice(strokes: Vec<Vec<Point>>, links: &Links) -> Vec<Vec<Point>> {
    let is_host = |s: &[Point]| s.len() >= HOST_POINTS;
    // Every host point as a site, with its stroke and place in it.
    let mut sites = Vec::new();
    let mut site_of = Vec::new();
    let mut first_site = vec![usize::MAX; strokes.len()];
    for (k, s) in strokes.iter().enumerate().filter(|(_, s)| is_host(s)) {
        first_site[k] = sites.len();
        for (i, &p) in s.iter().enumerate() {
            sites.push(p);
            site_of.push((k, i));
        }
    }
    if sites.is_empty() {
        return strokes;
    }
    let index = Buckets::new(&sites);
    let mut buckets = index.buckets.clone();
    // (host, the step after point `after`, guest, turned round).
    let mut spliced: Vec<(usize, usize, usize, bool)> = Vec::new();
    for (g, guest) in strokes.iter().enumerate().filter(|(_, s)| !is_host(s)) {
        let (head, tail) = (guest[0], guest[guest.len() - 1]);
        for (near, far, near_is_head) in [(head, tail, true), (tail, head, false)] {
            let Some(site) = links.next(&index, &buckets, &sites, near) else {
                continue;
            };
            let (k, i) = site_of[site];
            let host_site = |j: usize| first_site[k] + j;
            let usable = |j: usize, buckets: &[Vec<u32>]| {
                j < strokes[k].len()
                    && index.holds(buckets, sites[host_site(j)], host_site(j))
                    && links.links(far, strokes[k][j])
            };
            // h_i → near … far → h_(i+1), or h_(i−1) → far … near → h_i.
            let step = if usable(i + 1, &buckets) {
                Some((i, !near_is_head))
            } else if i > 0 && usable(i - 1, &buckets) {
                Some((i - 1, near_is_head))
            } else {
                None
            };
            if let Some((after, turned)) = step {
                for j in [after, after + 1] {
                    index.remove(&mut buckets, sites[host_site(j)], host_site(j));
                }
                spliced.push((k, after, g, turned));
                break;
            }
        }
    }
    spliced.sort_unstable();
    let mut into: Vec<Vec<(usize, usize, bool)>> = vec![Vec::new(); strokes.len()];
    let mut is_guest_spliced = vec![false; strokes.len()];
    for &(k, after, g, turned) in &spliced {
        into[k].push((after, g, turned));
        is_guest_spliced[g] = true;
    }
    let mut strokes = strokes;
    let mut out = Vec::with_capacity(strokes.len() - spliced.len());
    for k in 0..strokes.len() {
        if is_guest_spliced[k] {
            continue;
        }
        if into[k].is_empty() {
            // Moved, not copied: a host may hold most of the meander. The
            // strokes read below are spliced guests, never moved.
            out.push(std::mem::take(&mut strokes[k]));
            continue;
        }
        let stroke = &strokes[k];
        let mut merged = Vec::with_capacity(stroke.len());
        let mut guests = into[k].iter().peekable();
        for (i, &p) in stroke.iter().enumerate() {
            merged.push(p);
            while let Some(&(_, g, turned)) = guests.next_if(|&&(after, _, _)| after == i) {
                if turned {
                    merged.extend(strokes[g].iter().rev());
                } else {
                    merged.extend(&strokes[g]);
                }
            }
        }
        out.push(merged);
    }
    out
}

/// A uniform grid of buckets over the points: the nearest unvisited point
/// within a radius is found by visiting the buckets ring by ring.
struct Buckets {
    size: f64,
    cols: usize,
    rows: usize,
    buckets: Vec<Vec<u32>>,
}

impl Buckets {
    fn new(points: &[Point]) -> Self {
        let (mut max_x, mut max_y) = (0f64, 0f64);
        for p in points {
            max_x = max_x.max(p.x);
            max_y = max_y.max(p.y);
        }
        // About two points a bucket.
        let size = ((max_x + 1.0) * (max_y + 1.0) * 2.0 / points.len() as f64)
            .sqrt()
            .max(1e-3);
        let cols = ((max_x / size) as usize + 1).max(1);
        let rows = ((max_y / size) as usize + 1).max(1);
        let mut buckets = vec![Vec::new(); cols * rows];
        let mut grid = Self {
            size,
            cols,
            rows,
            buckets: Vec::new(),
        };
        for (i, &p) in points.iter().enumerate() {
            buckets[grid.bucket_of(p)].push(i as u32);
        }
        grid.buckets = buckets;
        grid
    }

    fn cell_of(&self, p: Point) -> (usize, usize) {
        (
            ((p.x.max(0.0) / self.size) as usize).min(self.cols - 1),
            ((p.y.max(0.0) / self.size) as usize).min(self.rows - 1),
        )
    }

    fn bucket_of(&self, p: Point) -> usize {
        let (x, y) = self.cell_of(p);
        y * self.cols + x
    }

    fn remove(&self, buckets: &mut [Vec<u32>], p: Point, i: usize) {
        let bucket = &mut buckets[self.bucket_of(p)];
        if let Some(k) = bucket.iter().position(|&j| j as usize == i) {
            bucket.swap_remove(k);
        }
    }

    /// Whether point `i` (at `p`) is still in `buckets`.
    fn holds(&self, buckets: &[Vec<u32>], p: Point, i: usize) -> bool {
        buckets[self.bucket_of(p)].contains(&(i as u32))
    }

    /// The nearest point of `buckets` to `p` no farther than `radius`
    /// (ties to the lower index, so the tour is the same on every run).
    fn nearest(
        &self,
        buckets: &[Vec<u32>],
        points: &[Point],
        p: Point,
        radius: f64,
    ) -> Option<usize> {
        let (cx, cy) = self.cell_of(p);
        let most_rings = (radius / self.size)
            .ceil()
            .min(self.cols.max(self.rows) as f64) as usize;
        // Squared distances: the nearest is the same, without a root each.
        let radius_squared = radius * radius;
        let mut best: Option<(f64, usize)> = None;
        for ring in 0..=most_rings {
            // Every point of a farther ring is at least (ring − 1) buckets
            // away: once the best is nearer, the search is done.
            let ring_gap = (ring as f64 - 1.0).max(0.0) * self.size;
            if let Some((d, _)) = best
                && ring > 0
                && d < ring_gap * ring_gap
            {
                break;
            }
            for (x, y) in ring_cells(cx, cy, ring, self.cols, self.rows) {
                for &j in &buckets[y * self.cols + x] {
                    let d = points[j as usize].distance_squared(p);
                    let j = j as usize;
                    if d <= radius_squared
                        && best.is_none_or(|(bd, bj)| d < bd || (d == bd && j < bj))
                    {
                        best = Some((d, j));
                    }
                }
            }
        }
        best.map(|(_, j)| j)
    }
}

/// The cells of the square ring `ring` buckets from (`cx`, `cy`), inside
/// a `cols` × `rows` grid.
fn ring_cells(
    cx: usize,
    cy: usize,
    ring: usize,
    cols: usize,
    rows: usize,
) -> impl Iterator<Item = (usize, usize)> {
    let (cx, cy, r) = (cx as i64, cy as i64, ring as i64);
    let inside = move |(x, y): (i64, i64)| x >= 0 && y >= 0 && x < cols as i64 && y < rows as i64;
    let side = (-r..=r).flat_map(move |d| {
        let horizontal = [(cx + d, cy - r), (cx + d, cy + r)];
        let vertical = [(cx - r, cy + d), (cx + r, cy + d)];
        // The corners belong to the horizontal sides; ring 0 is one cell.
        let vertical_count = if d.abs() == r { 0 } else { 2 };
        let horizontal_count = if r == 0 { 1 } else { 2 };
        horizontal
            .into_iter()
            .take(horizontal_count)
            .chain(vertical.into_iter().take(vertical_count))
    });
    side.filter(move |&c| inside(c))
        .map(|(x, y)| (x as usize, y as usize))
}

/// `stroke` through [`SOFTEN_PASSES`] passes of the binomial filter
/// (¼, ½, ¼), its ends kept.
fn soften(mut stroke: Vec<Point>) -> Vec<Point> {
    for _ in 0..SOFTEN_PASSES {
        if stroke.len() < 3 {
            break;
        }
        let mut next = Vec::with_capacity(stroke.len());
        next.push(stroke[0]);
        for w in stroke.windows(3) {
            next.push(Point::new(
                0.25 * w[0].x + 0.5 * w[1].x + 0.25 * w[2].x,
                0.25 * w[0].y + 0.5 * w[1].y + 0.25 * w[2].y,
            ));
        }
        next.push(stroke[stroke.len() - 1]);
        stroke = next;
    }
    stroke
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stipple_follows_the_coverage() {
        // Left half a tenth under ink, right half three tenths: about nine
        // times the points (the square of the ratio; error diffusion
        // carries some of the sparse side's across the border), none on
        // white.
        let (w, h) = (200, 100);
        let coverage: Vec<f32> = (0..w * h)
            .map(|i| if i % w < w / 2 { 0.1 } else { 0.3 })
            .collect();
        let points = stipple(&coverage, w, h, 0.5, 1);
        let left = points.iter().filter(|p| p.x < w as f64 / 2.0).count() as f64;
        let right = points.len() as f64 - left;
        let expected = |c: f64| (w * h / 2) as f64 * (c / (SPACING_AT_FULL * 0.5)).powi(2);
        assert!(
            (left / expected(0.1) - 1.0).abs() < 0.25,
            "{left} points on the left"
        );
        assert!(
            (right / expected(0.3) - 1.0).abs() < 0.1,
            "{right} on the right"
        );
        let white = vec![0.0; w * h];
        assert!(stipple(&white, w, h, 0.5, 1).is_empty());
    }

    #[test]
    fn the_tour_lifts_the_pen_between_regions_not_inside_them() {
        // Two grey squares far apart: no stroke bridges the gap, and the
        // few strokes are the greedy tour's stragglers, not one per point.
        let (w, h) = (80, 20);
        let coverage: Vec<f32> = (0..w * h)
            .map(|i| {
                let x = i % w;
                if (20..60).contains(&x) { 0.0 } else { 0.4 }
            })
            .collect();
        let strokes = meander(&coverage, w, h, 0.5, Some(10.0), 3);
        let points: usize = strokes.iter().map(Vec::len).sum();
        assert!(
            strokes.len() * 20 < points,
            "{} strokes, {points} points",
            strokes.len()
        );
        for s in &strokes {
            let left = s[0].x < 40.0;
            assert!(
                s.iter().all(|p| (p.x < 40.0) == left),
                "a stroke crosses the gap"
            );
        }
        // --max-jump 0: one line through both.
        assert_eq!(meander(&coverage, w, h, 0.5, None, 3).len(), 1);
    }

    #[test]
    fn a_dense_grey_is_drawn_in_long_strokes() {
        // Where the meander is dense, four spacings are under two pen
        // widths, and the greedy tour's dead ends lifted the pen every 180
        // points or so; with the lift at eight pen widths at least and the
        // strokes joined end to end, every 800 (97 strokes here); with the
        // short strokes spliced in and links through the dark, every 6600.
        let (w, h) = (120, 120);
        let strokes = meander(&vec![0.8; w * h], w, h, 0.5, Some(20.0), 3);
        let points: usize = strokes.iter().map(Vec::len).sum();
        assert!(
            strokes.len() * 4000 < points,
            "{} strokes, {points} points",
            strokes.len()
        );
    }

    /// Links on white paper reaching `reach` px: none through the dark.
    fn on_white(reach: f64) -> Links<'static> {
        Links {
            coverage: &[0.0],
            width: 1,
            height: 1,
            pen_px: 0.1,
            max_jump: Some(reach),
        }
    }

    #[test]
    fn strokes_that_meet_end_to_end_are_joined() {
        let stroke = |x0: f64, x1: f64| vec![Point::new(x0, 0.0), Point::new(x1, 0.0)];
        // The second turned round, the third far away.
        let joined = join(
            vec![stroke(0.0, 1.0), stroke(3.0, 2.0), stroke(50.0, 51.0)],
            &on_white(1.5),
        );
        assert_eq!(joined.len(), 2);
        let xs: Vec<f64> = joined[0].iter().map(|p| p.x).collect();
        assert_eq!(xs, [0.0, 1.0, 2.0, 3.0]);
    }

    #[test]
    fn a_short_stroke_beside_a_long_one_is_spliced_into_it() {
        // A host along y = 0 and, beside its step from x = 40 to 41, a
        // guest from (41, 1) back to (40, 1): taken in turned round, so the
        // line runs 40 → (40, 1) → (41, 1) → 41. A guest far away stays.
        let host: Vec<Point> = (0..100).map(|x| Point::new(f64::from(x), 0.0)).collect();
        let guest = vec![
            Point::new(41.0, 1.0),
            Point::new(40.5, 1.2),
            Point::new(40.0, 1.0),
        ];
        let far = vec![Point::new(10.0, 30.0), Point::new(11.0, 30.0)];
        let out = splice(vec![host, guest, far.clone()], &on_white(1.5));
        assert_eq!(out.len(), 2);
        assert_eq!(out[0].len(), 103);
        assert_eq!(
            &out[0][40..45],
            &[
                Point::new(40.0, 0.0),
                Point::new(40.0, 1.0),
                Point::new(40.5, 1.2),
                Point::new(41.0, 1.0),
                Point::new(41.0, 0.0)
            ]
        );
        assert_eq!(out[1], far);
    }

    #[test]
    fn a_link_runs_through_the_dark_but_never_across_white() {
        // A dark square cut by a white stripe six pixels wide, wider than
        // the reach (eight pen widths, 4 px) and within the dark reach: the
        // pen links dead ends in the dark, and still lifts at the stripe.
        let (w, h) = (120, 60);
        let coverage: Vec<f32> = (0..w * h)
            .map(|i| {
                if (57..63).contains(&(i % w)) {
                    0.0
                } else {
                    0.8
                }
            })
            .collect();
        let strokes = meander(&coverage, w, h, 0.5, Some(20.0), 3);
        for s in &strokes {
            let left = s[0].x < 60.0;
            assert!(
                s.iter().all(|p| (p.x < 60.0) == left),
                "a stroke crosses the white stripe"
            );
        }
        let points: usize = strokes.iter().map(Vec::len).sum();
        assert!(
            strokes.len() * 3000 < points,
            "{} strokes for {points} points",
            strokes.len()
        );
    }

    /// The mean darkness of `strokes` laid with a pen `pen_px` wide on a
    /// blank `w` × `h` canvas, by the optimiser's ink model.
    fn laid(strokes: &[Vec<Point>], w: usize, h: usize, pen_px: f64) -> f32 {
        let mut canvas = crate::canvas::InkCanvas::blank(w, h);
        let mut stamp = crate::canvas::Stamp::new();
        for s in strokes {
            for pair in s.windows(2) {
                canvas.stamp_segment(pair[0], pair[1], pen_px / 2.0, &mut stamp);
                canvas.commit(&stamp);
            }
        }
        canvas.darkness().iter().sum::<f32>() / (w * h) as f32
    }

    #[test]
    fn a_flat_grey_is_drawn_about_as_dark_as_it_asks() {
        let (w, h, pen) = (120, 120, 0.45);
        for c in [0.2f32, 0.4, 0.6, 0.8] {
            let strokes = meander(&vec![c; w * h], w, h, pen, Some(20.0), 5);
            let dark = laid(&strokes, w, h, pen);
            let expected = if c <= 0.4 {
                c - 0.05..c + 0.05
            } else {
                c - 0.15..c
            };
            assert!(expected.contains(&dark), "coverage {c}: darkness {dark:.3}");
        }
    }

    #[test]
    fn the_separations_response_table_is_what_the_meander_lays() {
        let (w, h) = (160, 160);
        for want in [0.1f32, 0.3, 0.5, 0.7] {
            let asked = crate::separate::asked_for(want);
            let strokes = meander(&vec![asked; w * h], w, h, 0.5, Some(20.0), 5);
            let dark = laid(&strokes, w, h, 0.5);
            assert!(
                (dark - want).abs() < 0.02,
                "asked {asked:.3} for {want}: laid {dark:.3}"
            );
        }
    }

    #[test]
    fn the_nearest_point_is_found_ring_by_ring() {
        let points: Vec<Point> = (0..200)
            .map(|i| Point::new((i * 37 % 101) as f64 * 0.7, (i * 53 % 89) as f64 * 0.9))
            .collect();
        let grid = Buckets::new(&points);
        let q = Point::new(33.3, 41.1);
        let brute = (0..points.len())
            .min_by(|&a, &b| points[a].distance(q).total_cmp(&points[b].distance(q)))
            .unwrap();
        assert_eq!(grid.nearest(&grid.buckets, &points, q, 100.0), Some(brute));
        assert_eq!(grid.nearest(&grid.buckets, &points, q, 0.01), None);
    }
}
