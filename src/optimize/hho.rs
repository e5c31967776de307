//! Harris hawks optimisation (Heidari, Mirjalili, Faris, Aljarah, Mafarja &
//! Chen 2019, "Harris hawks optimization: Algorithm and applications", Future
//! Generation Computer Systems 97).
//!
//! The rabbit `X_rabbit` is the best position found so far, `X_m` the mean of
//! the hawks, `LB`/`UB` the bounds. Every generation each hawk draws
//! `E0 ~ U(−1, 1)` and its escaping energy
//!
//! ```text
//! E = 2 · E0 · (1 − t / T)
//! ```
//!
//! and moves by one of six rules (`r, q, r1 … r5 ~ U(0,1)`, one scalar per
//! hawk and rule, as in the reference code):
//!
//! ```text
//! |E| ≥ 1, exploration:
//!   q ≥ 0.5:  X ← X_rand − r1 · |X_rand − 2 · r2 · X|
//!   q < 0.5:  X ← (X_rabbit − X_m) − r3 · (LB + r4 · (UB − LB))
//! |E| < 1, exploitation, with J = 2 · (1 − r5) and ΔX = X_rabbit − X:
//!   r ≥ 0.5, |E| ≥ 0.5, soft besiege:  X ← ΔX − E · |J · X_rabbit − X|
//!   r ≥ 0.5, |E| < 0.5, hard besiege:  X ← X_rabbit − E · |ΔX|
//!   r < 0.5, |E| ≥ 0.5, soft besiege with progressive rapid dives:
//!     Y = X_rabbit − E · |J · X_rabbit − X|
//!     Z = Y + S ⊙ LF(D)
//!     X ← Y if f(Y) > f(X), else Z if f(Z) > f(X), else X
//!   r < 0.5, |E| < 0.5, hard besiege with progressive rapid dives:
//!     the same with Y = X_rabbit − E · |J · X_rabbit − X_m|
//! ```
//!
//! `X_rand` is a random hawk, `S ~ U(0,1)^D`, and `LF` is the Lévy flight
//! drawn by Mantegna's method with `β = 1.5`:
//!
//! ```text
//! LF = 0.01 · u · σ / |v|^(1/β),   u, v ~ N(0, 1)
//! σ  = ( Γ(1 + β) · sin(π β / 2) / ( Γ((1 + β) / 2) · β · 2^((β − 1) / 2) ) )^(1/β)
//! ```
//!
//! Every new position is clamped into the search space, as in the reference
//! code.
//!
//! In ask/tell form the dives' "if better" tests are resolved a generation
//! later with fresh scores: a diving hawk asks for its position `X` *and* its
//! candidates `Y`, `Z` in one batch, and `tell` keeps the winner. The rabbit,
//! a remembered position, is asked for again each generation and replaced by
//! a hawk only on fresh scores. So a batch is the `N` hawks, the rabbit (from
//! the second generation on) and two points per diving hawk: at most
//! `3N + 1`, in the order hawks, rabbit, dive candidates.

use super::{Backbone, BackboneParams, Generation, Rng, best_index, ga::gaussian, worst_indices};
use kurbo::{Point, Vec2};
use rand::RngExt;

/// Lévy exponent β.
pub const BETA: f64 = 1.5;
/// Scale of the Lévy step.
pub const LEVY_SCALE: f64 = 0.01;

/// A hawk's pending move, scored in the next batch.
#[derive(Clone, Copy, Debug)]
enum Move {
    /// Goes to the point (asked once).
    To(Point),
    /// Stays at `from` unless `y` (then `z`) scores better than it.
    Dive { from: Point, y: Point, z: Point },
}

impl Move {
    fn position(self) -> Point {
        match self {
            Move::To(p) => p,
            Move::Dive { from, .. } => from,
        }
    }
}

/// The `hho` backbone: Harris hawks optimisation.
pub struct HarrisHawks {
    size: usize,
    moves: Vec<Move>,
    rabbit: Option<Point>,
    /// Mantegna's σ for [`BETA`].
    sigma: f64,
    /// Fresh fitness of each hawk's resolved position, from the last `tell`.
    fitness: Vec<f64>,
}

impl HarrisHawks {
    /// A population of `params.population` hawks.
    pub fn new(params: &BackboneParams) -> Self {
        Self {
            size: params.population,
            moves: Vec::new(),
            rabbit: None,
            sigma: mantegna_sigma(BETA),
            fitness: Vec::new(),
        }
    }

    /// One Lévy-flight step per coordinate (Mantegna's method).
    fn levy(&self, rng: &mut Rng) -> Vec2 {
        let mut step = || {
            let u = gaussian(rng) * self.sigma;
            let v = gaussian(rng);
            LEVY_SCALE * u / v.abs().powf(1.0 / BETA)
        };
        Vec2::new(step(), step())
    }
}

/// σ_u of Mantegna's algorithm for a Lévy-stable step of exponent `beta`.
fn mantegna_sigma(beta: f64) -> f64 {
    let pi = std::f64::consts::PI;
    let num = gamma(1.0 + beta) * (pi * beta / 2.0).sin();
    let den = gamma((1.0 + beta) / 2.0) * beta * 2f64.powf((beta - 1.0) / 2.0);
    (num / den).powf(1.0 / beta)
}

/// Γ(x) for x > 0 by the Lanczos approximation (g = 7, 9 terms), accurate to
/// about 15 significant digits.
fn gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    let pi = std::f64::consts::PI;
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 − x) = π / sin(π x).
        return pi / ((pi * x).sin() * gamma(1.0 - x));
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, &c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    (2.0 * pi).sqrt() * t.powf(x + 0.5) * (-t).exp() * a
}

/// `|v|` per coordinate.
fn abs(v: Vec2) -> Vec2 {
    Vec2::new(v.x.abs(), v.y.abs())
}

impl Backbone for HarrisHawks {
    fn ask(&mut self, generation: &Generation, rng: &mut Rng) -> Vec<Point> {
        if self.moves.is_empty() {
            self.moves = (0..self.size)
                .map(|_| Move::To(generation.space.sample(rng)))
                .collect();
        }
        let mut asked: Vec<Point> = self.moves.iter().map(|m| m.position()).collect();
        asked.extend(self.rabbit);
        for m in &self.moves {
            if let Move::Dive { y, z, .. } = *m {
                asked.push(y);
                asked.push(z);
            }
        }
        asked
    }

    fn tell(&mut self, fitness: &[f64], generation: &Generation, rng: &mut Rng) {
        let n = self.moves.len();
        if n == 0 {
            return;
        }
        // Resolve the pending moves with this batch's scores.
        let rabbit_fitness = self.rabbit.map(|_| fitness[n]);
        let mut candidates = fitness[n + usize::from(self.rabbit.is_some())..].chunks_exact(2);
        let mut hawks = Vec::with_capacity(n);
        let mut hawk_fitness = Vec::with_capacity(n);
        for (i, m) in self.moves.iter().enumerate() {
            let here = fitness[i];
            let (p, f) = match *m {
                Move::To(p) => (p, here),
                Move::Dive { from, y, z } => {
                    let pair = candidates.next().expect("two scores per dive");
                    if pair[0] > here {
                        (y, pair[0])
                    } else if pair[1] > here {
                        (z, pair[1])
                    } else {
                        (from, here)
                    }
                }
            };
            hawks.push(p);
            hawk_fitness.push(f);
        }
        debug_assert!(candidates.next().is_none());

        // The rabbit: the best position so far, on fresh scores only.
        let best = best_index(&hawk_fitness).expect("non-empty flock");
        let rabbit = match (self.rabbit, rabbit_fitness) {
            (Some(r), Some(fr)) if fr >= hawk_fitness[best] => r,
            _ => hawks[best],
        };
        self.rabbit = Some(rabbit);
        self.fitness = hawk_fitness;

        // The next moves.
        let space = generation.space;
        let bounds = space.bounds();
        let (lb, ub) = (
            Point::new(bounds.x0, bounds.y0),
            Point::new(bounds.x1, bounds.y1),
        );
        let mean = hawks.iter().fold(Vec2::ZERO, |s, p| s + p.to_vec2()) / n as f64;
        let rabbit_v = rabbit.to_vec2();
        let decay = 1.0 - generation.progress();
        for i in 0..n {
            let x = hawks[i].to_vec2();
            let e0 = rng.random_range(-1.0..=1.0);
            let e = 2.0 * e0 * decay;
            let next = if e.abs() >= 1.0 {
                if rng.random::<f64>() >= 0.5 {
                    let x_rand = hawks[rng.random_range(0..n)].to_vec2();
                    let (r1, r2) = (rng.random::<f64>(), rng.random::<f64>());
                    Move::To((x_rand - r1 * abs(x_rand - 2.0 * r2 * x)).to_point())
                } else {
                    let (r3, r4) = (rng.random::<f64>(), rng.random::<f64>());
                    let span = ub - lb;
                    let offset = lb.to_vec2() + r4 * span;
                    Move::To((rabbit_v - mean - r3 * offset).to_point())
                }
            } else {
                let r = rng.random::<f64>();
                let jump = 2.0 * (1.0 - rng.random::<f64>());
                let soft = e.abs() >= 0.5;
                if r >= 0.5 {
                    let delta = rabbit_v - x;
                    if soft {
                        Move::To((delta - e * abs(jump * rabbit_v - x)).to_point())
                    } else {
                        Move::To((rabbit_v - e * abs(delta)).to_point())
                    }
                } else {
                    let from = if soft { x } else { mean };
                    let y = space.clamp((rabbit_v - e * abs(jump * rabbit_v - from)).to_point());
                    let s = Vec2::new(rng.random::<f64>(), rng.random::<f64>());
                    let lf = self.levy(rng);
                    let z = y + Vec2::new(s.x * lf.x, s.y * lf.y);
                    Move::Dive {
                        from: hawks[i],
                        y,
                        z: space.clamp(z),
                    }
                }
            };
            self.moves[i] = match next {
                Move::To(p) => Move::To(space.clamp(p)),
                dive => dive,
            };
        }
    }

    /// The hawks that ended worst in the last `tell` perch at the immigrants
    /// (asked first, in hawk order).
    fn immigrate(&mut self, points: &[Point]) -> Vec<usize> {
        let slots = worst_indices(&self.fitness, points.len());
        for (&i, &p) in slots.iter().zip(points) {
            self.moves[i] = Move::To(p);
        }
        slots
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_and_mantegna_sigma_match_known_values() {
        assert!((gamma(5.0) - 24.0).abs() < 1e-12);
        assert!((gamma(0.5) - std::f64::consts::PI.sqrt()).abs() < 1e-12);
        assert!((gamma(2.5) - 1.329_340_388_179_137).abs() < 1e-12);
        // σ for β = 1.5, as printed by the usual Cuckoo-search/HHO codes.
        assert!((mantegna_sigma(1.5) - 0.696_574_502_557_696_9).abs() < 1e-9);
    }
}
