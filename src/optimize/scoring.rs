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
//! Between two batches the caller publishes the generation's change as soon
//! as it is decided, with a request for the work that follows from the new
//! state alone ([`Replica::prepare`]: the next random immigrants), and runs
//! the backbone meanwhile; a helper applies the change and does that work.
//!
//! The caller never blocks on a helper: when no block is left to claim, or
//! when it needs the prepared work, it waits a few microseconds, then does
//! what is missing itself. A helper that was descheduled (the machine is
//! busy) costs that wait at most, not its whole time slice; when it runs
//! again it applies the changes it missed from a log and joins in. Between
//! batches a helper spins briefly (the caller's own work between two takes
//! microseconds), then sleeps on a condition variable, so an idle helper
//! does not burn a core another program wants. And every few hundred
//! generations the caller times a few generations alone and a few with the
//! helpers, and works the faster way until the next look ([`Schedule`]): on
//! a machine whose cores are taken by other work, handing work over costs
//! more than it brings.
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
    /// Candidates that follow from the state and `seed` alone, into `out`.
    fn prepare(&self, seed: u64, out: &mut Vec<Self::Candidate>);
}

/// Candidates claimed at a time: small, so that the caller seldom waits
/// long for a helper's last block, large enough that claims stay rare.
const BLOCK: usize = 4;
/// How long a helper spins for the next batch before it sleeps: longer than
/// the caller's own work between two batches on an idle machine.
const HELPER_SPIN: Duration = Duration::from_micros(30);
/// How long the caller waits for a helper's block or prepared work before
/// doing it itself: a block takes one to three microseconds.
const CALLER_WAIT: Duration = Duration::from_micros(6);
/// Generations timed each way when the caller looks again; how many it
/// then works the faster way, at first and at most (the span doubles each
/// time a look confirms the last, so a clear case is seldom re-timed).
const PROBE: usize = 12;
const RUN: usize = 200;
const MAX_RUN: usize = 3200;

/// When the caller hands work to the helpers: a cycle of [`PROBE`]
/// generations alone, [`PROBE`] with the helpers, then a run the faster
/// way (by the median generation), measured on the caller's clock.
struct Schedule {
    /// Generations done in this cycle.
    step: usize,
    /// Generations of this cycle's run, [`RUN`] to [`MAX_RUN`].
    run: usize,
    /// When the last generation began.
    last: Option<Instant>,
    alone: Vec<Duration>,
    shared: Vec<Duration>,
    share: bool,
}

impl Schedule {
    fn new() -> Self {
        Self {
            step: 0,
            run: RUN,
            last: None,
            alone: Vec::with_capacity(PROBE),
            shared: Vec::with_capacity(PROBE),
            share: true,
        }
    }

    /// A generation begins: the last one's time is counted, and whether
    /// this one hands work over is decided.
    fn next(&mut self) -> bool {
        let now = Instant::now();
        if let Some(last) = self.last.replace(now) {
            let spent = now - last;
            // Step s began when generation s − 1 ended.
            match self.step {
                s if (1..=PROBE).contains(&s) => self.alone.push(spent),
                s if (PROBE + 1..=2 * PROBE).contains(&s) => self.shared.push(spent),
                _ => {}
            }
        }
        if self.step == 2 * PROBE {
            let share = median(&mut self.shared) <= median(&mut self.alone);
            self.run = if share == self.share {
                (2 * self.run).min(MAX_RUN)
            } else {
                RUN
            };
            self.share = share;
            self.alone.clear();
            self.shared.clear();
        }
        let share = match self.step {
            s if s < PROBE => false,
            s if s < 2 * PROBE => true,
            _ => self.share,
        };
        self.step = (self.step + 1) % (2 * PROBE + self.run);
        share
    }
}

fn median(times: &mut [Duration]) -> Duration {
    times.sort_unstable();
    times.get(times.len() / 2).copied().unwrap_or_default()
}

/// What the caller has published: the latest batch, every change so far,
/// and the latest request for prepared work.
struct Published<C, K> {
    /// Counts every publication, for helpers to notice one.
    epoch: u64,
    /// The batch's number; 0 before the first.
    batch: u64,
    candidates: Vec<C>,
    changes: Vec<K>,
    /// The latest request to prepare (its number, 0 before the first; its
    /// seed), made once every change before it was published.
    request: (u64, u64),
    /// Helpers asleep on [`Shared::wake`].
    sleeping: usize,
    stop: bool,
}

/// The scores helpers made of one batch.
struct Results<S> {
    batch: u64,
    scores: Vec<Option<S>>,
}

struct Shared<R: Replica> {
    published: Mutex<Published<R::Candidate, R::Change>>,
    wake: Condvar,
    /// `Published::epoch`, read by spinning helpers without the lock.
    epoch: AtomicU64,
    /// The batch's number in the high 32 bits, the next block to claim in
    /// the low ones: a claim of an older batch fails.
    claims: AtomicU64,
    results: Mutex<Results<R::Score>>,
    /// The batch's number in the high 32 bits, the blocks helpers have
    /// written into `results` in the low ones (changed under its lock): the
    /// caller spins on this, not on the lock the helpers write under.
    done: AtomicU64,
    /// The highest request a thread has taken on, so one helper does it.
    request_taken: AtomicU64,
    /// The prepared work and the request it answers.
    prepared: Mutex<(u64, Vec<R::Candidate>)>,
    /// The request `prepared` answers, read by the waiting caller.
    prepared_for: AtomicU64,
}

/// The calling thread's side of the scoring threads.
pub struct ScoringPool<'a, R: Replica> {
    shared: Option<&'a Shared<R>>,
    /// Changes not yet published to the helpers.
    unsent: Vec<R::Change>,
    batch: u64,
    /// The latest request for prepared work and its seed.
    request: (u64, u64),
    /// Whether the caller kept the latest request to do itself.
    prepare_here: bool,
    scratch: R::Scratch,
    scores: Vec<Option<R::Score>>,
    out: Vec<R::Score>,
    prepared: Vec<R::Candidate>,
    schedule: Schedule,
    /// Whether this generation hands work to the helpers.
    share: bool,
}

/// Runs `body` with a pool of the caller plus one helper per replica.
/// A helper's panic ends the run (it is resumed when `body` returns); the
/// caller never waits for a helper, so it cannot hang on one.
pub fn with_pool<R: Replica, T>(
    replicas: Vec<R>,
    body: impl FnOnce(&mut ScoringPool<'_, R>) -> T,
) -> T {
    if replicas.is_empty() {
        return body(&mut ScoringPool::new(None));
    }
    let shared = Shared {
        published: Mutex::new(Published {
            epoch: 0,
            batch: 0,
            candidates: Vec::new(),
            changes: Vec::new(),
            request: (0, 0),
            sleeping: 0,
            stop: false,
        }),
        wake: Condvar::new(),
        epoch: AtomicU64::new(0),
        claims: AtomicU64::new(0),
        results: Mutex::new(Results {
            batch: 0,
            scores: Vec::new(),
        }),
        done: AtomicU64::new(0),
        request_taken: AtomicU64::new(0),
        prepared: Mutex::new((0, Vec::new())),
        prepared_for: AtomicU64::new(0),
    };
    std::thread::scope(|scope| {
        for replica in replicas {
            let shared = &shared;
            scope.spawn(move || helper(shared, replica));
        }
        // Stops the helpers however `body` ends, panics included.
        let _stop = StopOnDrop(&shared);
        body(&mut ScoringPool::new(Some(&shared)))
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
    fn new(shared: Option<&'a Shared<R>>) -> Self {
        Self {
            shared,
            unsent: Vec::new(),
            batch: 0,
            request: (0, 0),
            prepare_here: true,
            scratch: R::Scratch::default(),
            scores: Vec::new(),
            out: Vec::new(),
            prepared: Vec::new(),
            schedule: Schedule::new(),
            share: false,
        }
    }

    /// The helpers to hand work to now: none when there are none, or while
    /// the caller works alone.
    fn helpers(&self) -> Option<&'a Shared<R>> {
        self.shared.filter(|_| self.share)
    }

    /// Publishes under the lock, counting the publication, and wakes the
    /// helpers that sleep.
    fn publish(
        &mut self,
        shared: &Shared<R>,
        fill: impl FnOnce(&mut Published<R::Candidate, R::Change>),
    ) {
        let mut published = lock(&shared.published);
        published.changes.append(&mut self.unsent);
        fill(&mut published);
        published.epoch += 1;
        shared.epoch.store(published.epoch, Ordering::Release);
        if published.sleeping > 0 {
            shared.wake.notify_all();
        }
    }

    /// Records `change` (if any), which the caller has applied to its own
    /// state, and asks for the work [`prepared`](Self::prepared) will
    /// return: a helper applies the change and prepares from `seed` while
    /// the caller goes on.
    pub fn changed(&mut self, change: Option<R::Change>, seed: u64) {
        self.request = (self.request.0 + 1, seed);
        self.prepare_here = !self.share;
        let Some(shared) = self.shared else {
            return;
        };
        self.unsent.extend(change);
        if let Some(shared) = self.helpers() {
            let request = self.request;
            self.publish(shared, |p| p.request = request);
        } else {
            // Taken here: a helper that wakes later skips it.
            shared
                .request_taken
                .fetch_max(self.request.0, Ordering::AcqRel);
        }
    }

    /// What [`Replica::prepare`] makes of `state` (the caller's, with every
    /// recorded change applied) and the seed of the last
    /// [`changed`](Self::changed): a helper's, if it is ready within
    /// [`CALLER_WAIT`], else made here.
    pub fn prepared(&mut self, state: &R) -> &[R::Candidate] {
        let (number, seed) = self.request;
        if let Some(shared) = self.shared.filter(|_| !self.prepare_here) {
            let deadline = Instant::now() + CALLER_WAIT;
            let taken = shared.request_taken.load(Ordering::Acquire) >= number;
            while taken
                && shared.prepared_for.load(Ordering::Acquire) != number
                && Instant::now() < deadline
            {
                std::hint::spin_loop();
            }
            if shared.prepared_for.load(Ordering::Acquire) == number {
                let prepared = lock(&shared.prepared);
                if prepared.0 == number {
                    self.prepared.clone_from(&prepared.1);
                    return &self.prepared;
                }
            }
            shared.request_taken.fetch_max(number, Ordering::AcqRel);
        }
        state.prepare(seed, &mut self.prepared);
        &self.prepared
    }

    /// The scores of `candidates` against `state` (the caller's state,
    /// with every recorded change applied), in order.
    pub fn score(&mut self, state: &R, candidates: &[R::Candidate]) -> &[R::Score] {
        self.out.clear();
        if self.shared.is_some() {
            self.share = self.schedule.next();
        }
        let Some(shared) = self.helpers().filter(|_| candidates.len() > BLOCK) else {
            let scratch = &mut self.scratch;
            self.out
                .extend(candidates.iter().map(|&c| state.score(c, scratch)));
            return &self.out;
        };
        self.batch += 1;
        let batch = self.batch;
        let blocks = candidates.len().div_ceil(BLOCK);
        {
            let mut results = lock(&shared.results);
            results.batch = batch;
            results.scores.clear();
            results.scores.resize(candidates.len(), None);
            shared.done.store(batch << 32, Ordering::Release);
        }
        shared.claims.store(batch << 32, Ordering::Release);
        self.publish(shared, |p| {
            p.batch = batch;
            p.candidates.clear();
            p.candidates.extend_from_slice(candidates);
        });
        self.scores.clear();
        self.scores.resize(candidates.len(), None);
        let mut mine = 0;
        while let Some(block) = claim(&shared.claims, batch, blocks) {
            for i in block_range(block, candidates.len()) {
                self.scores[i] = Some(state.score(candidates[i], &mut self.scratch));
            }
            mine += 1;
        }
        let all = (batch << 32) + (blocks - mine) as u64;
        self.gather(shared, state, candidates, all);
        self.out
            .extend(self.scores.iter().map(|s| s.expect("gathered")));
        &self.out
    }

    /// Fills in the scores the helpers made, once `done` reads `all` (every
    /// block they claimed written) or [`CALLER_WAIT`] has passed; scores
    /// the rest here.
    fn gather(&mut self, shared: &Shared<R>, state: &R, candidates: &[R::Candidate], all: u64) {
        let deadline = Instant::now() + CALLER_WAIT;
        while shared.done.load(Ordering::Acquire) != all && Instant::now() < deadline {
            std::hint::spin_loop();
        }
        {
            let results = lock(&shared.results);
            for (mine, theirs) in self.scores.iter_mut().zip(&results.scores) {
                if mine.is_none() {
                    *mine = *theirs;
                }
            }
        }
        for (i, score) in self.scores.iter_mut().enumerate() {
            if score.is_none() {
                *score = Some(state.score(candidates[i], &mut self.scratch));
            }
        }
    }
}

/// Claims the next block of batch `batch`, if any is left.
fn claim(claims: &AtomicU64, batch: u64, blocks: usize) -> Option<usize> {
    let mut seen = claims.load(Ordering::Acquire);
    loop {
        let next = (seen & 0xFFFF_FFFF) as usize;
        if seen >> 32 != batch || next >= blocks {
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

/// A helper's life: wait for a publication, catch up on the changes, do
/// the prepared work if nobody has taken it, score blocks of a new batch.
fn helper<R: Replica>(shared: &Shared<R>, mut replica: R) {
    let (mut epoch, mut batch, mut applied) = (0u64, 0u64, 0usize);
    let (mut candidates, mut changes) = (Vec::new(), Vec::new());
    let mut scratch = R::Scratch::default();
    let mut block_scores = Vec::with_capacity(BLOCK);
    let mut prepared = Vec::new();
    loop {
        let spin_until = Instant::now() + HELPER_SPIN;
        while shared.epoch.load(Ordering::Acquire) == epoch && Instant::now() < spin_until {
            std::hint::spin_loop();
        }
        let (request, new_batch) = {
            let mut published = lock(&shared.published);
            while published.epoch == epoch && !published.stop {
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
            epoch = published.epoch;
            changes.extend_from_slice(&published.changes[applied..]);
            applied = published.changes.len();
            let new_batch = published.batch != batch;
            if new_batch {
                batch = published.batch;
                candidates.clone_from(&published.candidates);
            }
            (published.request, new_batch)
        };
        for change in changes.drain(..) {
            replica.apply(&change);
        }
        let (number, seed) = request;
        if shared.request_taken.fetch_max(number, Ordering::AcqRel) < number {
            replica.prepare(seed, &mut prepared);
            let mut slot = lock(&shared.prepared);
            if slot.0 < number {
                slot.0 = number;
                slot.1.clone_from(&prepared);
                shared.prepared_for.store(number, Ordering::Release);
            }
        }
        if !new_batch {
            continue;
        }
        let blocks = candidates.len().div_ceil(BLOCK);
        while let Some(block) = claim(&shared.claims, batch, blocks) {
            let range = block_range(block, candidates.len());
            block_scores.clear();
            block_scores.extend(
                candidates[range.clone()]
                    .iter()
                    .map(|&c| replica.score(c, &mut scratch)),
            );
            let mut results = lock(&shared.results);
            if results.batch != batch {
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
        fn prepare(&self, seed: u64, out: &mut Vec<i64>) {
            out.clear();
            out.extend((0..5).map(|k| (self.0 * 7 + seed as i64 + k) % 97));
            // Slow now and then, so that the caller makes it itself.
            if seed.is_multiple_of(3) {
                std::thread::sleep(Duration::from_micros(20));
            }
        }
    }

    /// 300 generations on `helpers` helpers, each choosing the best score
    /// (ties to the lower index) as the change: every batch's scores and
    /// every prepared set.
    fn run(helpers: usize) -> Vec<(Vec<i64>, Vec<i64>)> {
        with_pool(vec![Total(0); helpers], |pool| {
            let mut state = Total(0);
            let mut all = Vec::new();
            let mut prepared: Vec<i64> = Vec::new();
            for g in 0..300i64 {
                let mut candidates: Vec<i64> =
                    (0..(g % 41 + 1)).map(|i| (g * 5 + i * 3) % 97).collect();
                candidates.extend(&prepared);
                let scores = pool.score(&state, &candidates).to_vec();
                let best = (0..scores.len()).max_by_key(|&i| (scores[i], std::cmp::Reverse(i)));
                let change = best.map_or(1, |i| candidates[i] % 7 - 3);
                state.apply(&change);
                pool.changed(Some(change), g as u64);
                prepared = pool.prepared(&state).to_vec();
                all.push((scores, prepared.clone()));
            }
            all
        })
    }

    #[test]
    fn any_number_of_helpers_scores_and_prepares_alike() {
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
