//! A uniform grid over points, for nearest-point queries on path ends.
//!
//! The points' bounding box is cut into square cells, about one point a
//! cell. A query looks at the cell nearest the query point, then at rings
//! of cells around it, ring `r` being the cells `r` steps away along either
//! axis. Along an axis whose cell index differs by `r`, a point is at least
//! `(r − 1)` cells away (the query point may sit anywhere in its own cell,
//! or outside the grid, clamped to its border), so the search stops as soon
//! as `(r − 1)·cell` reaches the best distance found, or the whole grid has
//! been seen. Points can be removed, so that "the nearest free end" stays a
//! query on the points left.

use kurbo::{Point, Rect};

pub(super) struct Grid {
    points: Vec<Point>,
    origin: Point,
    cell: f64,
    cols: usize,
    rows: usize,
    /// The ids of the points present, cell by cell (row-major).
    cells: Vec<Vec<u32>>,
}

impl Grid {
    /// A grid holding all of `points`, with ids their indices.
    pub(super) fn new(points: Vec<Point>) -> Grid {
        let bounds = match points.first() {
            Some(&p) => points
                .iter()
                .fold(Rect::from_points(p, p), |r, &q| r.union_pt(q)),
            None => Rect::ZERO,
        };
        let n = points.len().max(1);
        let (area, side) = (bounds.area(), bounds.width().max(bounds.height()));
        let cell = if area > 0.0 {
            (area / n as f64).sqrt()
        } else if side > 0.0 {
            side / n as f64
        } else {
            1.0
        };
        let count = |extent: f64| ((extent / cell) as usize + 1).min(n);
        let (cols, rows) = (count(bounds.width()), count(bounds.height()));
        let mut grid = Grid {
            points,
            origin: bounds.origin(),
            cell,
            cols,
            rows,
            cells: vec![Vec::new(); cols * rows],
        };
        for (id, &p) in grid.points.iter().enumerate() {
            let i = grid.cell_index(p);
            grid.cells[i].push(id as u32);
        }
        grid
    }

    /// Takes point `id` out of the grid (once).
    pub(super) fn remove(&mut self, id: usize) {
        let i = self.cell_index(self.points[id]);
        let cell = &mut self.cells[i];
        if let Some(k) = cell.iter().position(|&q| q as usize == id) {
            cell.swap_remove(k);
        }
    }

    /// The present point nearest `at` no further than `limit`; of equally
    /// near points, the lowest id.
    pub(super) fn nearest(&self, at: Point, limit: f64) -> Option<usize> {
        let limit2 = limit * limit;
        let mut best: Option<(f64, usize)> = None;
        self.search(at, limit, |id, d2| {
            if d2 <= limit2 && best.is_none_or(|b| (d2, id) < b) {
                best = Some((d2, id));
            }
            best.map_or(limit, |(d2, _)| d2.sqrt())
        });
        best.map(|(_, id)| id)
    }

    /// The `k` present points nearest `at` for which `keep` holds, nearest
    /// first (ties by id).
    pub(super) fn k_nearest(
        &self,
        at: Point,
        k: usize,
        keep: impl Fn(usize) -> bool,
    ) -> Vec<usize> {
        let mut found: Vec<(f64, usize)> = Vec::with_capacity(k + 1);
        self.search(at, f64::INFINITY, |id, d2| {
            if keep(id) && (found.len() < k || found.last().is_some_and(|&f| (d2, id) < f)) {
                let i = found.partition_point(|&f| f < (d2, id));
                found.insert(i, (d2, id));
                found.truncate(k);
            }
            if found.len() < k {
                f64::INFINITY
            } else {
                found[k - 1].0.sqrt()
            }
        });
        found.into_iter().map(|(_, id)| id).collect()
    }

    /// Offers the present points to `visit` ring by ring around `at`, with
    /// their squared distances, while a ring can hold a point within the
    /// radius of interest: `radius` at first, then what `visit` returns.
    fn search(&self, at: Point, mut radius: f64, mut visit: impl FnMut(usize, f64) -> f64) {
        let (cx, cy) = self.cell_of(at);
        let mut scan = |x: isize, y: isize, radius: &mut f64| {
            if (0..self.cols as isize).contains(&x) && (0..self.rows as isize).contains(&y) {
                for &id in &self.cells[y as usize * self.cols + x as usize] {
                    let id = id as usize;
                    *radius = visit(id, at.distance_squared(self.points[id]));
                }
            }
        };
        for r in 0..=self.cols.max(self.rows) as isize {
            if r > 0 && (r - 1) as f64 * self.cell > radius {
                return;
            }
            let last_col = self.cols as isize - 1;
            for y in (cy - r).max(0)..=(cy + r).min(self.rows as isize - 1) {
                if y == cy - r || y == cy + r {
                    for x in (cx - r).max(0)..=(cx + r).min(last_col) {
                        scan(x, y, &mut radius);
                    }
                } else {
                    scan(cx - r, y, &mut radius);
                    scan(cx + r, y, &mut radius);
                }
            }
        }
    }

    /// The cell of `p` as column and row, clamped to the grid.
    fn cell_of(&self, p: Point) -> (isize, isize) {
        let index =
            |v: f64, count: usize| ((v / self.cell).max(0.0) as usize).min(count - 1) as isize;
        (
            index(p.x - self.origin.x, self.cols),
            index(p.y - self.origin.y, self.rows),
        )
    }

    fn cell_index(&self, p: Point) -> usize {
        let (x, y) = self.cell_of(p);
        y as usize * self.cols + x as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scattered(n: usize, seed: u64) -> Vec<Point> {
        let mut state = seed;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| Point::new(200.0 * next(), 50.0 * next() * next()))
            .collect()
    }

    /// The brute-force answer: ids by (distance, id).
    fn by_distance(points: &[Point], at: Point, present: &[bool]) -> Vec<usize> {
        let mut ids: Vec<usize> = (0..points.len()).filter(|&i| present[i]).collect();
        ids.sort_by(|&a, &b| {
            (at.distance_squared(points[a]), a)
                .partial_cmp(&(at.distance_squared(points[b]), b))
                .unwrap()
        });
        ids
    }

    #[test]
    fn queries_match_brute_force() {
        let points = scattered(500, 3);
        let mut grid = Grid::new(points.clone());
        let mut present = vec![true; points.len()];
        let queries = scattered(60, 9).into_iter().chain([
            Point::ZERO,
            Point::new(-50.0, 300.0),
            Point::new(1e4, 1e4),
        ]);
        for (q, at) in queries.enumerate() {
            let expected = by_distance(&points, at, &present);
            assert_eq!(
                grid.nearest(at, f64::INFINITY),
                expected.first().copied(),
                "query {q}"
            );
            let d = at.distance(points[expected[3]]);
            assert_eq!(grid.nearest(at, d), Some(expected[0]));
            let inside = expected
                .iter()
                .filter(|&&i| at.distance(points[i]) <= 4.0)
                .count();
            assert_eq!(grid.nearest(at, 4.0).is_some(), inside > 0);
            assert_eq!(grid.k_nearest(at, 7, |_| true), expected[..7]);
            let odd: Vec<usize> = expected
                .iter()
                .copied()
                .filter(|i| i % 2 == 1)
                .take(5)
                .collect();
            assert_eq!(grid.k_nearest(at, 5, |i| i % 2 == 1), odd);
            // Take some points away as the queries go.
            for id in expected.into_iter().take(5) {
                grid.remove(id);
                present[id] = false;
            }
        }
    }

    #[test]
    fn degenerate_point_sets() {
        assert_eq!(
            Grid::new(Vec::new()).nearest(Point::ZERO, f64::INFINITY),
            None
        );
        let same = vec![Point::new(3.0, 3.0); 4];
        let mut grid = Grid::new(same);
        assert_eq!(grid.nearest(Point::ZERO, f64::INFINITY), Some(0));
        grid.remove(0);
        assert_eq!(grid.k_nearest(Point::ZERO, 10, |_| true), [1, 2, 3]);
        let line: Vec<Point> = (0..10).map(|i| Point::new(i as f64, 0.0)).collect();
        let grid = Grid::new(line);
        assert_eq!(grid.k_nearest(Point::new(4.2, 7.0), 3, |_| true), [4, 5, 3]);
        assert_eq!(grid.nearest(Point::new(4.2, 7.0), 6.9), None);
    }
}
