//! Scoring a generation's candidates on several threads, without ever
//! waiting on a thread the operating system has put aside.
//!
//! Every helper thread keeps its own replica of the drawing state. Each
//! generation the caller publishes the batch of candidates, and every
//! thread, the caller included, claims blocks of it and scores them against
//! its replica. A score is a pure function of the state, and the replicas
//! are identical once they have applied the same changes, so who scores
//! what never changes a result.
//!
//! The caller never blocks on a helper: once no block is left to claim, it
//! waits a few microseconds for the blocks a helper is still scoring, then
//! scores those itself. A helper that was descheduled (the machine is busy)
//! costs that wait at most, not its whole time slice; when it runs again it
//! applies the changes it missed from a log and joins the current batch.
//! Between batches a helper spins briefly (the caller's own work between
//! two batches takes microseconds), then sleeps on a condition variable,
//! so an idle helper does not burn a core another program wants; and when
//! no helper has contributed to several batches in a row (every core is
//! busy with other work), the caller scores alone for a while instead of
//! paying for wake-ups that bring nothing.
//!
//! A spinning team that waited for every helper ran 14× slower than one
//! thread beside four CPU-bound processes on two cores (BENCHMARKS.md).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Condvar, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

/// What a helper needs from the drawing state it replicates.
pub trait Replica: Clone + Send {
    /// One generation's change, applied to every replica in order.
    type Change: Clone + Send;
    type Candidate: Copy + Send;
    type Score: Copy + Send;
    /// Per-thread buffers for scoring.
    type Scratch: Default;

    fn apply(&mut self, change: &Self::Change);
    fn score(&self, candidate: Self::Candidate, scratch: &mut Self::Scratch) -> Self::Score;
}

/// Candidates claimed at a time: small, so that the caller seldom waits
/// long for a helper's last block, large enough that claims stay rare.
const BLOCK: usize = 4;
/// How long a helper spins for the next batch before it sleeps: longer than
/// the caller's own work between two batches on an idle machine.
const HELPER_SPIN: Duration = Duration::from_micros(30);
/// How long the caller waits for a block a helper claimed before scoring
/// it itself: a block takes one to three microseconds.
const CALLER_WAIT: Duration = Duration::from_micros(6);

/// The batch the caller published last, and every change so far.
struct Published<C, K> {
    /// The batch's number; 0 before the first.
    number: u64,
    candidates: Vec<C>,
    changes: Vec<K>,
    /// Helpers asleep on [`Shared::wake`].
    sleeping: usize,
    stop: bool,
}

/// The scores helpers made of one batch.
struct Results<S> {
    number: u64,
    scores: Vec<Option<S>>,
}

struct Shared<R: Replica> {
    published: Mutex<Published<R::Candidate, R::Change>>,
    wake: Condvar,
    /// The latest batch's number, read by spinning helpers without the lock.
    latest: AtomicU64,
    /// The batch's number in the high 32 bits, the next block to claim in
    /// the low ones: a claim of an older batch fails.
    claims: AtomicU64,
    results: Mutex<Results<R::Score>>,
    /// The batch's number in the high 32 bits, the blocks helpers have
    /// written into `results` in the low ones (changed under its lock): the
    /// caller spins on this, not on the lock the helpers write under.
    done: AtomicU64,
}

/// The calling thread's side of the scoring threads.
pub struct ScoringPool<'a, R: Replica> {
    shared: Option<&'a Shared<R>>,
    /// Changes not yet published to the helpers.
    unsent: Vec<R::Change>,
    number: u64,
    scratch: R::Scratch,
    scores: Vec<Option<R::Score>>,
    out: Vec<R::Score>,
    /// Batches in a row to which no helper contributed a score.
    unhelped: u32,
    /// Batches still to score alone, without waking the helpers.
    alone_for: u32,
}

/// Batches in a row without a helper's score after which the caller scores
/// alone for a while ([`ALONE_BATCHES`]): on a machine whose cores are all
/// taken, handing a batch over only costs the wake-up.
const UNHELPED_LIMIT: u32 = 4;
const ALONE_BATCHES: u32 = 200;

/// Runs `body` with a pool of the caller plus one helper per replica.
/// A helper's panic ends the run (it is resumed when `body` returns); the
/// caller never waits for a helper, so it cannot hang on one.
pub fn with_pool<R: Replica, T>(
    replicas: Vec<R>,
    body: impl FnOnce(&mut ScoringPool<'_, R>) -> T,
) -> T {
    if replicas.is_empty() {
        return body(&mut ScoringPool::alone(None));
    }
    let shared = Shared {
        published: Mutex::new(Published {
            number: 0,
            candidates: Vec::new(),
            changes: Vec::new(),
            sleeping: 0,
            stop: false,
        }),
        wake: Condvar::new(),
        latest: AtomicU64::new(0),
        claims: AtomicU64::new(0),
        results: Mutex::new(Results {
            number: 0,
            scores: Vec::new(),
        }),
        done: AtomicU64::new(0),
    };
    std::thread::scope(|scope| {
        for replica in replicas {
            let shared = &shared;
            scope.spawn(move || helper(shared, replica));
        }
        // Stops the helpers however `body` ends, panics included.
        let _stop = StopOnDrop(&shared);
        body(&mut ScoringPool::alone(Some(&shared)))
    })
}

struct StopOnDrop<'a, R: Replica>(&'a Shared<R>);

impl<R: Replica> Drop for StopOnDrop<'_, R> {
    fn drop(&mut self) {
        lock(&self.0.published).stop = true;
        self.0.wake.notify_all();
    }
}

impl<'a, R: Replica> ScoringPool<'a, R> {
    fn alone(shared: Option<&'a Shared<R>>) -> Self {
        Self {
            shared,
            unsent: Vec::new(),
            number: 0,
            scratch: R::Scratch::default(),
            scores: Vec::new(),
            out: Vec::new(),
            unhelped: 0,
            alone_for: 0,
        }
    }

    /// Records `change`, which the caller has applied to its own state:
    /// the helpers apply it before they score the next batch.
    pub fn changed(&mut self, change: R::Change) {
        if self.shared.is_some() {
            self.unsent.push(change);
        }
    }

    /// The scores of `candidates` against `state` (the caller's state,
    /// with every recorded change applied), in order.
    pub fn score(&mut self, state: &R, candidates: &[R::Candidate]) -> &[R::Score] {
        self.out.clear();
        let alone = self.alone_for > 0;
        self.alone_for = self.alone_for.saturating_sub(1);
        let Some(shared) = self.shared.filter(|_| candidates.len() > BLOCK && !alone) else {
            let scratch = &mut self.scratch;
            self.out
                .extend(candidates.iter().map(|&c| state.score(c, scratch)));
            return &self.out;
        };
        self.number += 1;
        let number = self.number;
        let blocks = candidates.len().div_ceil(BLOCK);
        {
            let mut results = lock(&shared.results);
            results.number = number;
            results.scores.clear();
            results.scores.resize(candidates.len(), None);
            shared.done.store(number << 32, Ordering::Release);
        }
        {
            let mut published = lock(&shared.published);
            published.number = number;
            published.candidates.clear();
            published.candidates.extend_from_slice(candidates);
            published.changes.append(&mut self.unsent);
            shared.claims.store(number << 32, Ordering::Release);
            shared.latest.store(number, Ordering::Release);
            if published.sleeping > 0 {
                shared.wake.notify_all();
            }
        }
        self.scores.clear();
        self.scores.resize(candidates.len(), None);
        let mut mine = 0;
        while let Some(block) = claim(&shared.claims, number, blocks) {
            for i in block_range(block, candidates.len()) {
                self.scores[i] = Some(state.score(candidates[i], &mut self.scratch));
            }
            mine += 1;
        }
        let helped = self.gather(
            shared,
            state,
            candidates,
            (number << 32) + (blocks - mine) as u64,
        );
        self.unhelped = if helped { 0 } else { self.unhelped + 1 };
        if self.unhelped >= UNHELPED_LIMIT {
            self.unhelped = 0;
            self.alone_for = ALONE_BATCHES;
        }
        self.out
            .extend(self.scores.iter().map(|s| s.expect("gathered")));
        &self.out
    }

    /// Fills in the scores the helpers made, once `done` reads `all` (every
    /// block they claimed written) or [`CALLER_WAIT`] has passed; scores
    /// the rest here. Whether a helper contributed any.
    fn gather(
        &mut self,
        shared: &Shared<R>,
        state: &R,
        candidates: &[R::Candidate],
        all: u64,
    ) -> bool {
        let deadline = Instant::now() + CALLER_WAIT;
        while shared.done.load(Ordering::Acquire) != all && Instant::now() < deadline {
            std::hint::spin_loop();
        }
        let mut helped = false;
        {
            let results = lock(&shared.results);
            for (mine, theirs) in self.scores.iter_mut().zip(&results.scores) {
                if mine.is_none() {
                    *mine = *theirs;
                    helped |= theirs.is_some();
                }
            }
        }
        for (i, score) in self.scores.iter_mut().enumerate() {
            if score.is_none() {
                *score = Some(state.score(candidates[i], &mut self.scratch));
            }
        }
        helped
    }
}

/// Claims the next block of batch `number`, if any is left.
fn claim(claims: &AtomicU64, number: u64, blocks: usize) -> Option<usize> {
    let mut seen = claims.load(Ordering::Acquire);
    loop {
        let next = (seen & 0xFFFF_FFFF) as usize;
        if seen >> 32 != number || next >= blocks {
            return None;
        }
        match claims.compare_exchange_weak(seen, seen + 1, Ordering::AcqRel, Ordering::Acquire) {
            Ok(_) => return Some(next),
            Err(now) => seen = now,
        }
    }
}

fn block_range(block: usize, len: usize) -> std::ops::Range<usize> {
    block * BLOCK..((block + 1) * BLOCK).min(len)
}

fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    // A panicking helper is reported when the scope ends; the data behind
    // the lock is plain values, never left half-written.
    mutex.lock().unwrap_or_else(PoisonError::into_inner)
}

/// A helper's life: wait for a batch, catch up on the changes, score blocks.
fn helper<R: Replica>(shared: &Shared<R>, mut replica: R) {
    let (mut seen, mut applied) = (0u64, 0usize);
    let (mut candidates, mut changes) = (Vec::new(), Vec::new());
    let mut scratch = R::Scratch::default();
    let mut block_scores = Vec::with_capacity(BLOCK);
    loop {
        let spin_until = Instant::now() + HELPER_SPIN;
        while shared.latest.load(Ordering::Acquire) == seen && Instant::now() < spin_until {
            std::hint::spin_loop();
        }
        {
            let mut published = lock(&shared.published);
            while published.number == seen && !published.stop {
                published.sleeping += 1;
                published = shared
                    .wake
                    .wait(published)
                    .unwrap_or_else(PoisonError::into_inner);
                published.sleeping -= 1;
            }
            if published.stop {
                return;
            }
            seen = published.number;
            candidates.clone_from(&published.candidates);
            changes.extend_from_slice(&published.changes[applied..]);
            applied = published.changes.len();
        }
        for change in changes.drain(..) {
            replica.apply(&change);
        }
        let blocks = candidates.len().div_ceil(BLOCK);
        while let Some(block) = claim(&shared.claims, seen, blocks) {
            let range = block_range(block, candidates.len());
            block_scores.clear();
            block_scores.extend(
                candidates[range.clone()]
                    .iter()
                    .map(|&c| replica.score(c, &mut scratch)),
            );
            let mut results = lock(&shared.results);
            if results.number != seen {
                break;
            }
            for (slot, &score) in results.scores[range].iter_mut().zip(&block_scores) {
                *slot = Some(score);
            }
            shared.done.fetch_add(1, Ordering::AcqRel);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A toy drawing: a running total that candidates are scored against.
    #[derive(Clone, Default)]
    struct Total(i64);

    impl Replica for Total {
        type Change = i64;
        type Candidate = i64;
        type Score = i64;
        type Scratch = ();

        fn apply(&mut self, change: &i64) {
            self.0 += change;
        }
        fn score(&self, c: i64, _: &mut ()) -> i64 {
            assert_ne!(c, -1, "the poisoned candidate");
            // Slow now and then, so that helpers hold blocks the caller
            // must wait for or score itself.
            if c % 17 == 0 {
                std::thread::sleep(Duration::from_micros(20));
            }
            (c * 31 + self.0 * 17) % 1009
        }
    }

    /// 300 generations on `helpers` helpers, each choosing the best score
    /// (ties to the lower index) as the change: every batch's scores.
    fn run(helpers: usize) -> Vec<Vec<i64>> {
        with_pool(vec![Total(0); helpers], |pool| {
            let mut state = Total(0);
            let mut all = Vec::new();
            for g in 0..300i64 {
                let candidates: Vec<i64> =
                    (0..(g % 41 + 1)).map(|i| (g * 5 + i * 3) % 97).collect();
                let scores = pool.score(&state, &candidates).to_vec();
                let best = (0..scores.len()).max_by_key(|&i| (scores[i], std::cmp::Reverse(i)));
                let change = best.map_or(1, |i| candidates[i] % 7 - 3);
                state.apply(&change);
                pool.changed(change);
                all.push(scores);
            }
            all
        })
    }

    #[test]
    fn any_number_of_helpers_scores_alike() {
        let alone = run(0);
        assert_eq!(alone.len(), 300);
        for helpers in 1..=3 {
            assert!(run(helpers) == alone, "{helpers} helpers");
        }
    }

    #[test]
    fn a_panic_while_scoring_ends_the_run_instead_of_hanging() {
        for helpers in [1, 2] {
            let outcome = std::panic::catch_unwind(|| {
                with_pool(vec![Total(0); helpers], |pool| {
                    let state = Total(0);
                    for _ in 0..5 {
                        let candidates: Vec<i64> =
                            (0..40).map(|i| if i == 39 { -1 } else { i }).collect();
                        pool.score(&state, &candidates);
                    }
                })
            });
            assert!(outcome.is_err(), "{helpers} helpers");
        }
    }
}
