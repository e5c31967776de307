//! The optimiser: a progressive driver plus an exchangeable metaheuristic
//! backbone.
//!
//! Every backbone speaks the same ask/tell protocol: each generation it
//! proposes the points to score ([`Backbone::ask`]), the driver scores all of
//! them against the *current* canvas in one batch, and hands the fitness back
//! ([`Backbone::tell`]). Because the driver re-scores everything a backbone
//! asks for, remembered positions (personal bests, parents) are never compared
//! by stale scores: a backbone that wants to keep one simply asks for it again.
//!
//! The same protocol runs the backbones on static test functions (see the
//! tests), which is how their update rules are checked in isolation.

pub mod de;
mod driver;
pub mod ga;
pub mod gsa;
pub mod hho;
pub mod pso;
pub mod random;
mod scoring;

pub use driver::{GenerationStats, Grow, ProgressiveParams, RunResult, progressive};

use kurbo::{Point, Rect};
use rand::RngExt;
use rand::rngs::Xoshiro256PlusPlus;
use rand_distr::weighted::WeightedAliasIndex;

/// Threads for scoring a run's batches: the rayon pool's size (`--threads`,
/// or `RAYON_NUM_THREADS`, or all cores) but at most one per core (scoring
/// threads spin between generations, so two on one core would take turns
/// waiting for each other), and 1 on a rayon worker thread, where runs are
/// already spread over the pool (`batch` draws several images at a time).
pub fn scoring_threads() -> usize {
    if rayon::current_thread_index().is_some() {
        1
    } else {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        rayon::current_num_threads().min(cores)
    }
}

/// The portable seeded generator every run uses.
pub type Rng = Xoshiro256PlusPlus;

/// Where candidates live and how fresh ones are drawn.
#[derive(Clone, Debug)]
pub struct SearchSpace {
    bounds: Rect,
    /// Draws a cell of a `cols`-wide grid over `bounds` with probability
    /// proportional to its weight (Walker's alias method: O(1) a draw), for
    /// points where the target wants ink. `None` means uniform sampling.
    cells: Option<WeightedAliasIndex<u32>>,
    cols: usize,
    /// The sampling weights themselves, for local rejection sampling.
    weights: Vec<u8>,
    /// The largest weight.
    peak: u8,
}

/// Draws a rejection sampler makes before it takes what it has.
const REJECTION_TRIES: usize = 32;

impl SearchSpace {
    /// Uniform sampling over `bounds`.
    pub fn uniform(bounds: Rect) -> Self {
        Self {
            bounds,
            cells: None,
            cols: 0,
            weights: Vec::new(),
            peak: 255,
        }
    }

    /// Sampling over a `cols`-wide raster (cells of one unit, from the
    /// origin) with probability proportional to `weights`; uniform when all
    /// weights are zero.
    pub fn weighted(cols: usize, weights: &[u8]) -> Self {
        let rows = weights.len() / cols.max(1);
        let bounds = Rect::new(0.0, 0.0, cols as f64, rows as f64);
        match WeightedAliasIndex::new(weights.iter().map(|&w| w as u32).collect()) {
            Ok(cells) => Self {
                bounds,
                cells: Some(cells),
                cols,
                weights: weights.to_vec(),
                peak: weights.iter().copied().max().unwrap_or(0),
            },
            // All weights zero (a blank target): uniform.
            Err(_) => Self::uniform(bounds),
        }
    }

    /// The rectangle candidates lie in, working pixels.
    pub fn bounds(&self) -> Rect {
        self.bounds
    }

    /// A fresh point: where ink is wanted (weighted) or anywhere (uniform).
    pub fn sample(&self, rng: &mut Rng) -> Point {
        match &self.cells {
            Some(cells) => {
                let cell = rng.sample(cells);
                let (cx, cy) = ((cell % self.cols) as f64, (cell / self.cols) as f64);
                Point::new(cx + rng.random::<f64>(), cy + rng.random::<f64>())
            }
            None => Point::new(
                rng.random_range(self.bounds.x0..=self.bounds.x1),
                rng.random_range(self.bounds.y0..=self.bounds.y1),
            ),
        }
    }

    /// A fresh point within `radius` (a square window) of `centre`, drawn
    /// with the same weighting as [`sample`](Self::sample) by rejection
    /// (a bounded number of tries, then uniform in the window).
    pub fn sample_near(&self, centre: Point, radius: f64, rng: &mut Rng) -> Point {
        self.sample_near_by(centre, radius, rng, |p| self.weight_at(p))
    }

    /// A fresh point within `radius` (a square window) of `centre`, drawn
    /// by rejection with probability `weight(p)` / the largest weight
    /// (a bounded number of tries, then the last one drawn).
    pub fn sample_near_by(
        &self,
        centre: Point,
        radius: f64,
        rng: &mut Rng,
        weight: impl Fn(Point) -> u8,
    ) -> Point {
        let mut p = centre;
        for _ in 0..REJECTION_TRIES {
            p = self.clamp(Point::new(
                centre.x + rng.random_range(-radius..=radius),
                centre.y + rng.random_range(-radius..=radius),
            ));
            if self.accepts(weight(p), rng) {
                break;
            }
        }
        p
    }

    /// A fresh point drawn as [`sample`](Self::sample) does, then kept
    /// with probability `weight(p)` / the target's weight there, so that
    /// points follow `weight` where it is below the target (e.g. the
    /// demand still unmet); a bounded number of tries.
    pub fn sample_by(&self, rng: &mut Rng, weight: impl Fn(Point) -> u8) -> Point {
        let mut p = self.sample(rng);
        for _ in 1..REJECTION_TRIES {
            let base = self.weight_at(p).max(1) as u32;
            if rng.random_range(0..base) < weight(p) as u32 {
                break;
            }
            p = self.sample(rng);
        }
        p
    }

    /// Rejection sampling's test: `weight` against the largest weight.
    fn accepts(&self, weight: u8, rng: &mut Rng) -> bool {
        self.weights.is_empty() || rng.random_range(0..self.peak.max(1) as u32) < weight as u32
    }

    /// The sampling weight of the cell under `p` (255 when uniform).
    fn weight_at(&self, p: Point) -> u8 {
        if self.weights.is_empty() {
            return 255;
        }
        let rows = self.weights.len() / self.cols;
        let (cx, cy) = (
            (p.x.max(0.0) as usize).min(self.cols - 1),
            (p.y.max(0.0) as usize).min(rows - 1),
        );
        self.weights[cy * self.cols + cx]
    }

    /// `p` moved to the nearest point inside the bounds.
    pub fn clamp(&self, p: Point) -> Point {
        Point::new(
            p.x.clamp(self.bounds.x0, self.bounds.x1),
            p.y.clamp(self.bounds.y0, self.bounds.y1),
        )
    }

    /// The longer side of the bounds, the natural scale for step sizes.
    pub fn extent(&self) -> f64 {
        self.bounds.width().max(self.bounds.height())
    }
}

/// What a backbone knows about the current generation.
#[derive(Clone, Copy, Debug)]
pub struct Generation<'a> {
    /// 0-based index of this generation.
    pub index: usize,
    /// Total generations `T` of the run, which drives every schedule.
    pub total: usize,
    /// Where candidates live and how fresh ones are drawn.
    pub space: &'a SearchSpace,
    /// How many members [`Backbone::immigrate`] will replace after this
    /// generation's `tell` (none on static problems): a backbone whose
    /// replaced members are known in advance need not produce them.
    pub immigrants: usize,
}

impl Generation<'_> {
    /// Progress `t / T` in [0,1).
    pub fn progress(&self) -> f64 {
        self.index as f64 / self.total.max(1) as f64
    }
}

/// A population-based metaheuristic in ask/tell form. Fitness is "higher is
/// better"; in the drawing it is the error reduction a point would bring.
pub trait Backbone: Send {
    /// The points to score this generation.
    fn ask(&mut self, generation: &Generation, rng: &mut Rng) -> Vec<Point>;
    /// The fitness of each asked point, in the same order, against the
    /// current landscape.
    fn tell(&mut self, fitness: &[f64], generation: &Generation, rng: &mut Rng);
    /// Random immigrants for a changing landscape (Grefenstette 1992): the
    /// members that scored worst in the last `tell` are replaced by
    /// `points`, forgetting their memory (velocity, personal best). The
    /// driver calls this for every backbone alike, after each `tell`.
    ///
    /// Returns where the next [`ask`](Self::ask) puts each point (`ask()[slots[k]]
    /// == points[k]`), so that the driver can score immigrants before the
    /// batch is asked for.
    fn immigrate(&mut self, points: &[Point]) -> Vec<usize>;
    /// Whether [`immigrate`](Self::immigrate) uses its points: the driver
    /// draws none for a backbone that would drop them.
    fn takes_immigrants(&self) -> bool {
        true
    }
}

/// Indices of the `k` lowest fitness values, worst first (ties to the
/// higher index, so that early members, e.g. elites, survive ties).
pub fn worst_indices(fitness: &[f64], k: usize) -> Vec<usize> {
    let last = fitness.len().wrapping_sub(1);
    first_in_order(fitness, k, |f, i| (order_key(f), last - i), |t| last - t)
}

/// The `k` best indices, best first; ties go to the lower index.
pub fn best_indices(fitness: &[f64], k: usize) -> Vec<usize> {
    first_in_order(fitness, k, |f, i| (!order_key(f), i), |t| t)
}

/// `f`'s place in [`f64::total_cmp`]'s order, as an integer.
fn order_key(f: f64) -> i64 {
    let bits = f.to_bits() as i64;
    bits ^ (((bits >> 63) as u64) >> 1) as i64
}

/// The `k` members first in the order of their (unique) keys, in that
/// order; `index` recovers a member from its key's tie-break. Integer keys
/// compare in a cycle or two, where `total_cmp` and a tie-break through a
/// closure took ten. A backbone asks this every generation (a few elites,
/// thirty immigrant slots out of a hundred).
fn first_in_order(
    fitness: &[f64],
    k: usize,
    key: impl Fn(f64, usize) -> (i64, usize),
    index: impl Fn(usize) -> usize,
) -> Vec<usize> {
    let mut keys: Vec<(i64, usize)> = fitness
        .iter()
        .enumerate()
        .map(|(i, &f)| key(f, i))
        .collect();
    let k = k.min(keys.len());
    if k < keys.len() {
        keys.select_nth_unstable(k);
        keys.truncate(k);
    }
    keys.sort_unstable();
    keys.into_iter().map(|(_, t)| index(t)).collect()
}

/// Settings every backbone understands.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BackboneParams {
    /// Population size N.
    pub population: usize,
    /// ScribGA's own settings (read by `ga` only).
    pub ga: ga::GaParams,
}

impl Default for BackboneParams {
    fn default() -> Self {
        Self {
            population: 100,
            ga: ga::GaParams::default(),
        }
    }
}

type Constructor = fn(&BackboneParams) -> Box<dyn Backbone>;

/// The registered backbones: name, one-line description, constructor.
/// Adding a backbone is one module plus one line here.
pub const BACKBONES: &[(&str, &str, Constructor)] = &[
    (
        "ga",
        "ScribGA: real-coded genetic algorithm (the paper's Algorithm 1)",
        |p| Box::new(ga::Ga::new(p)),
    ),
    (
        "de",
        "DE/rand/1/bin differential evolution (Storn & Price 1997)",
        |p| Box::new(de::DifferentialEvolution::new(p)),
    ),
    (
        "pso",
        "particle swarm with linearly decreasing inertia (Kennedy & Eberhart 1995; Shi & Eberhart 1998)",
        |p| Box::new(pso::ParticleSwarm::new(p)),
    ),
    (
        "gsa",
        "gravitational search algorithm (Rashedi et al. 2009)",
        |p| Box::new(gsa::GravitationalSearch::new(p)),
    ),
    (
        "hho",
        "Harris hawks optimisation (Heidari et al. 2019)",
        |p| Box::new(hho::HarrisHawks::new(p)),
    ),
    (
        "random",
        "uniform random candidates, the same evaluation budget (baseline)",
        |p| Box::new(random::RandomSearch::new(p)),
    ),
];

/// The names of all registered backbones.
pub fn backbone_names() -> Vec<&'static str> {
    BACKBONES.iter().map(|b| b.0).collect()
}

/// A backbone by the name presets and the command line use (ga, de, pso,
/// gsa, hho or random, read in any case); only a registered name can be
/// held, so building one cannot fail.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Algo(&'static str);

impl Algo {
    /// ScribGA, the paper's genetic algorithm and the default.
    pub const GA: Algo = Algo("ga");

    /// The backbone's name.
    pub fn name(self) -> &'static str {
        self.0
    }

    /// A fresh backbone of this kind.
    pub(crate) fn build(self, params: &BackboneParams) -> Box<dyn Backbone> {
        backbone(self.0, params).expect("an Algo names a registered backbone")
    }
}

impl std::str::FromStr for Algo {
    type Err = crate::Error;

    fn from_str(s: &str) -> Result<Self, crate::Error> {
        // In any case, as the other named settings.
        let name = s.trim().to_ascii_lowercase();
        BACKBONES
            .iter()
            .find(|b| b.0 == name)
            .map(|b| Algo(b.0))
            .ok_or_else(|| {
                crate::Error::usage(format!(
                    "unknown backbone '{name}': choose one of {}",
                    backbone_names().join(", ")
                ))
            })
    }
}

impl std::fmt::Display for Algo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.0)
    }
}

/// Written as its name in presets and metadata.
impl serde::Serialize for Algo {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.0)
    }
}

impl<'de> serde::Deserialize<'de> for Algo {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let name = String::deserialize(deserializer)?;
        name.parse().map_err(serde::de::Error::custom)
    }
}

/// Builds the backbone called `name`, or `None` when there is no such one.
pub fn backbone(name: &str, params: &BackboneParams) -> Option<Box<dyn Backbone>> {
    BACKBONES
        .iter()
        .find(|b| b.0 == name)
        .map(|b| (b.2)(params))
}

/// Index of the best fitness; ties go to the lowest index so that results do
/// not depend on evaluation order.
pub fn best_index(fitness: &[f64]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, &f) in fitness.iter().enumerate() {
        if best.is_none_or(|b| f > fitness[b]) {
            best = Some(i);
        }
    }
    best
}

#[cfg(test)]
pub(crate) mod test_functions {
    //! Static 2-D test functions for checking update rules in isolation.
    use super::*;
    use rand::SeedableRng;

    /// Runs `backbone` for `generations` on `f` (to be minimised) over
    /// [-5.12, 5.12]² and returns the best value found.
    pub fn minimise(
        backbone: &mut dyn Backbone,
        f: fn(Point) -> f64,
        generations: usize,
        seed: u64,
    ) -> f64 {
        let space = SearchSpace::uniform(Rect::new(-5.12, -5.12, 5.12, 5.12));
        let mut rng = Rng::seed_from_u64(seed);
        let mut best = f64::INFINITY;
        for index in 0..generations {
            let generation = Generation {
                index,
                total: generations,
                space: &space,
                immigrants: 0,
            };
            let points = backbone.ask(&generation, &mut rng);
            let fitness: Vec<f64> = points.iter().map(|&p| -f(p)).collect();
            for &v in &fitness {
                best = best.min(-v);
            }
            backbone.tell(&fitness, &generation, &mut rng);
        }
        best
    }

    /// The `random` baseline with `points` evaluations a generation, to
    /// match a backbone's budget (DE scores 2N, PSO up to 2N, HHO up to 3N + 1).
    pub fn random_search(points: usize) -> random::RandomSearch {
        random::RandomSearch::new(&BackboneParams {
            population: points,
            ..BackboneParams::default()
        })
    }

    /// Shifted sphere, minimum 0 at (1, -2).
    pub fn sphere(p: Point) -> f64 {
        (p.x - 1.0).powi(2) + (p.y + 2.0).powi(2)
    }

    /// Rastrigin, minimum 0 at the origin, many local minima.
    pub fn rastrigin(p: Point) -> f64 {
        let tau = std::f64::consts::TAU;
        20.0 + p.x * p.x - 10.0 * (tau * p.x).cos() + p.y * p.y - 10.0 * (tau * p.y).cos()
    }
}

/// Every backbone on the static test functions, from one table: each finds
/// the sphere's minimum and escapes Rastrigin's local minima, better than
/// the random baseline with its evaluation budget, and is deterministic.
#[cfg(test)]
mod backbones_on_test_functions {
    use super::test_functions::{minimise, random_search, rastrigin, sphere};
    use super::*;

    /// A backbone's expectations: generations for the sphere, the best
    /// value it must reach there and on Rastrigin (200 generations), and
    /// the evaluations a generation its random baseline gets.
    struct Case {
        name: &'static str,
        sphere_generations: usize,
        sphere_below: f64,
        rastrigin_below: f64,
        evaluations: usize,
    }

    /// Thresholds measured over seeds 0..20 (the tests use seeds 7 and 11):
    /// GA at most 3e-4 on the sphere and 0.02 on Rastrigin; DE 1.8e-22 and
    /// 0; PSO 1.5e-12 and 0; GSA 1.5e-17 in 200 generations (in 100, 11 of
    /// the seeds stall between 4e-4 and 6.7e-2: G(t) decays by e^-20 over
    /// the run) and 0 for 19 seeds (one stalls at 0.995); HHO 4e-10 and 0.
    const CASES: [Case; 5] = [
        Case {
            name: "ga",
            sphere_generations: 100,
            sphere_below: 1e-3,
            rastrigin_below: 0.05,
            evaluations: 100,
        },
        Case {
            name: "de",
            sphere_generations: 100,
            sphere_below: 1e-15,
            rastrigin_below: 1e-6,
            evaluations: 200,
        },
        Case {
            name: "pso",
            sphere_generations: 100,
            sphere_below: 1e-9,
            rastrigin_below: 1e-6,
            evaluations: 200,
        },
        Case {
            name: "gsa",
            sphere_generations: 200,
            sphere_below: 1e-15,
            rastrigin_below: 1e-6,
            evaluations: 100,
        },
        Case {
            name: "hho",
            sphere_generations: 100,
            sphere_below: 1e-6,
            rastrigin_below: 1e-6,
            evaluations: 301,
        },
    ];

    fn make(name: &str) -> Box<dyn Backbone> {
        backbone(name, &BackboneParams::default()).expect("a registered backbone")
    }

    #[test]
    fn every_backbone_finds_the_sphere_minimum_and_beats_random() {
        for c in &CASES {
            let found = minimise(make(c.name).as_mut(), sphere, c.sphere_generations, 7);
            let random = minimise(
                &mut random_search(c.evaluations),
                sphere,
                c.sphere_generations,
                7,
            );
            assert!(found < c.sphere_below, "{}: reached {found}", c.name);
            assert!(found < random, "{}: {found} vs random {random}", c.name);
        }
    }

    #[test]
    fn every_backbone_escapes_rastrigin_local_minima() {
        for c in &CASES {
            let found = minimise(make(c.name).as_mut(), rastrigin, 200, 11);
            let random = minimise(&mut random_search(c.evaluations), rastrigin, 200, 11);
            assert!(found < c.rastrigin_below, "{}: reached {found}", c.name);
            assert!(found < random, "{}: {found} vs random {random}", c.name);
        }
    }

    #[test]
    fn every_backbone_is_deterministic() {
        for name in backbone_names() {
            let a = minimise(make(name).as_mut(), rastrigin, 50, 3);
            let b = minimise(make(name).as_mut(), rastrigin, 50, 3);
            assert_eq!(a.to_bits(), b.to_bits(), "{name}");
        }
    }

    #[test]
    fn the_table_covers_every_backbone_but_the_baseline() {
        let mut names: Vec<&str> = CASES.iter().map(|c| c.name).collect();
        names.push("random");
        names.sort_unstable();
        let mut registered = backbone_names();
        registered.sort_unstable();
        assert_eq!(names, registered);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// The one-pass selection against a full sort, on fitness with many
    /// ties (which must go to the lower index for the best, the higher for
    /// the worst), for every `k`.
    #[test]
    fn best_and_worst_indices_match_a_full_sort() {
        let mut rng = Rng::seed_from_u64(5);
        for n in [0, 1, 7, 100] {
            let fitness: Vec<f64> = (0..n).map(|_| rng.random_range(0..6) as f64).collect();
            let mut by_best: Vec<usize> = (0..n).collect();
            by_best.sort_by(|&a, &b| fitness[b].total_cmp(&fitness[a]).then(a.cmp(&b)));
            let mut by_worst: Vec<usize> = (0..n).collect();
            by_worst.sort_by(|&a, &b| fitness[a].total_cmp(&fitness[b]).then(b.cmp(&a)));
            for k in 0..=n + 1 {
                assert_eq!(
                    best_indices(&fitness, k),
                    by_best[..k.min(n)],
                    "n {n} k {k}"
                );
                assert_eq!(
                    worst_indices(&fitness, k),
                    by_worst[..k.min(n)],
                    "n {n} k {k}"
                );
            }
        }
    }

    /// `immigrate`'s slots are where the next `ask` puts each immigrant,
    /// for every backbone and generations deep into a run.
    #[test]
    fn immigrants_are_asked_where_immigrate_says() {
        let space = SearchSpace::uniform(Rect::new(0.0, 0.0, 100.0, 100.0));
        for name in backbone_names() {
            let mut backbone = backbone(name, &BackboneParams::default()).unwrap();
            let mut rng = Rng::seed_from_u64(3);
            let total = 20;
            for index in 0..total {
                let generation = Generation {
                    index,
                    total,
                    space: &space,
                    immigrants: 30,
                };
                let asked = backbone.ask(&generation, &mut rng);
                let fitness: Vec<f64> = asked.iter().map(|p| -(p.x - 30.0).abs() - p.y).collect();
                backbone.tell(&fitness, &generation, &mut rng);
                let immigrants: Vec<Point> = (0..30).map(|_| space.sample(&mut rng)).collect();
                let slots = backbone.immigrate(&immigrants);
                if !backbone.takes_immigrants() {
                    assert!(slots.is_empty(), "{name}");
                    continue;
                }
                assert_eq!(slots.len(), 30, "{name}");
                let next = Generation {
                    index: index + 1,
                    ..generation
                };
                let asked = backbone.ask(&next, &mut rng);
                for (&slot, &p) in slots.iter().zip(&immigrants) {
                    assert_eq!(asked[slot], p, "{name}, generation {index}");
                }
                // The probe asked once more: answer it, as the driver would.
                let fitness: Vec<f64> = asked.iter().map(|p| -p.y).collect();
                backbone.tell(&fitness, &next, &mut rng);
            }
        }
    }
}
