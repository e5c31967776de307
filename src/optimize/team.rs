//! Scoring a generation's candidates on several threads.
//!
//! A generation's batch is small (100 strokes, some 30 µs of work), so the
//! usual tools cost as much as they save: a rayon call per generation wakes
//! a sleeping worker through the kernel (measured: a fifth of a
//! single-threaded run went to futex wake-ups), and so does a
//! `std::sync::Barrier`. Instead every helper thread keeps its own replica
//! of the drawing state and spins briefly between hand-overs. The caller
//! publishes each generation's choice as soon as it is made (from a
//! summary of the scores each thread made, [`Replica::Summary`]; the scores
//! themselves are gathered after), so helpers apply it to their replicas
//! while the caller runs the backbone; then it
//! publishes the next batch, applies the choice to its own replica, and
//! every thread, the caller included, claims small blocks of candidates,
//! first from its own share of the batch, then from the others' (a thread
//! that started late simply scores fewer). Every score is a pure function
//! of the (identical) state, so the results do not depend on the thread
//! count or on who scored what.
//!
//! The first helper also does the work that follows from a change alone
//! ([`Replica::prepare`]) while the caller runs the backbone, and hands the
//! result over ([`Team::prepared`]). Those are candidates of the next batch
//! (random immigrants), so then, until the batch comes, it scores them
//! ahead: a backbone update that takes longer than the helper's own work
//! no longer leaves the helper idle.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Mutex, PoisonError};

/// What a helper needs from the drawing state it replicates.
pub trait Replica: Clone + Send {
    /// The record of one generation's choice, applied to every replica.
    type Change: Clone + Send;
    /// A candidate and its score.
    type Candidate: Copy + Send + Sync;
    type Score: Copy + Send;
    /// Per-thread scratch space for scoring.
    type Scratch: Default;

    /// What [`prepare`](Self::prepare) makes, into a buffer that is reused:
    /// candidates that the next batch will hold.
    type Prepared: Default + Send + AsRef<[Self::Candidate]>;

    /// What the caller needs of a batch's scores to make its choice: each
    /// thread summarises the candidates it scores and the caller merges
    /// the summaries, so that it can publish the choice before it gathers
    /// the scores themselves ([`Team::scores`]).
    type Summary: Default + Copy + Send;

    fn apply(&mut self, change: &Self::Change);
    /// Work that follows from `change` alone: done by a helper while the
    /// caller runs the backbone, before the helper applies `change` (the
    /// caller alone does it after), so the result must not depend on
    /// whether `change` has been applied.
    fn prepare(&self, change: &Self::Change, out: &mut Self::Prepared);
    fn score(&self, candidate: Self::Candidate, scratch: &mut Self::Scratch) -> Self::Score;
    /// Adds the score of candidate `index` to `summary`.
    fn summarise(summary: &mut Self::Summary, index: usize, score: &Self::Score);
    /// Adds `other`, a summary of other candidates, to `summary`: the
    /// result must not depend on which candidates each summary held.
    fn merge(summary: &mut Self::Summary, other: &Self::Summary);
}

/// The calling thread's side of a running team.
pub struct Team<'a, R: Replica> {
    shared: &'a Shared<R>,
    helpers: usize,
    /// Changes published so far.
    published: usize,
    /// The last change, published but not yet applied to the caller's own
    /// replica: [`score`](Self::score) applies it once the next batch is
    /// out, so that the helpers start scoring while the caller catches up
    /// (the caller's apply is off the path to the batch).
    pending: Option<R::Change>,
    scratch: R::Scratch,
    /// The last [`Replica::prepare`] result handed over; its buffer goes
    /// back to the helper with the next hand-over.
    prepared: R::Prepared,
    /// The caller's own scores of a batch, then all of them in order
    /// (reused: a batch's buffers are a few kilobytes, past the
    /// allocator's per-thread caches).
    mine: Indexed<R>,
    merged: Vec<Option<R::Score>>,
    /// The last batch's size, and its scores in order once
    /// [`scores`](Self::scores) gathered them.
    batch_len: usize,
    scores: Vec<R::Score>,
    /// Which candidates of the batch are scored ahead.
    is_ahead: Vec<bool>,
}

/// What the caller has published.
struct Job<R: Replica> {
    /// Every change so far, in order (helpers keep their place in it).
    changes: Vec<R::Change>,
    /// The current batch and its number (0: none yet).
    candidates: Vec<R::Candidate>,
    /// Where the batch holds the last [`Replica::prepare`] result's
    /// candidates, in their order (empty: it holds none).
    ahead: Vec<usize>,
    batch: u64,
    stop: bool,
}

/// Candidates claimed at a time: small, so that the last block a helper
/// takes ends soon after the caller's.
const BLOCK: usize = 4;

/// A value alone on its cache lines (two, for the adjacent-line
/// prefetcher): the claim counter, which both threads update while scoring,
/// would otherwise drag the other shared fields between the cores.
#[repr(align(128))]
struct Padded<T>(T);

impl<T> std::ops::Deref for Padded<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}

/// Scores with the indices of their candidates.
type Indexed<R> = Vec<(usize, <R as Replica>::Score)>;

/// A thread's scores of a batch, and their summary.
struct Results<R: Replica> {
    scores: Indexed<R>,
    summary: R::Summary,
}

impl<R: Replica> Default for Results<R> {
    fn default() -> Self {
        Self {
            scores: Vec::new(),
            summary: R::Summary::default(),
        }
    }
}

struct Shared<R: Replica> {
    job: Mutex<Job<R>>,
    /// Bumped by the caller after each publication.
    epoch: Padded<AtomicU64>,
    /// The next unclaimed candidate of each thread's share of the current
    /// batch (the caller's first, then each helper's).
    next: Vec<Padded<AtomicUsize>>,
    /// Helpers done with the current batch.
    done: Padded<AtomicUsize>,
    /// The next unclaimed candidate of the last `prepare` result: reset
    /// with each change, claimed by the first helper ahead of the batch,
    /// then by every thread as the batch's last share.
    ahead_next: Padded<AtomicUsize>,
    /// The first helper's [`Replica::prepare`] result.
    prepared: Mutex<R::Prepared>,
    /// The number of changes the latest `prepared` followed.
    prepared_after: Padded<AtomicUsize>,
    /// Set when a helper panics, so the caller stops waiting.
    failed: AtomicBool,
    /// Each helper's scores of the current batch.
    results: Vec<Mutex<Results<R>>>,
}

/// Runs `body` with a team of the caller and one helper thread per replica
/// in `replicas` (copies of the caller's state) and returns what `body`
/// returns. Without replicas there are no helpers and no synchronisation at
/// all.
pub fn with_team<R: Replica, T>(replicas: Vec<R>, body: impl FnOnce(&mut Team<'_, R>) -> T) -> T {
    let helpers = replicas.len();
    // On the heap, with the flags helpers spin on on lines of their own, so
    // that spinning never shares a cache line with the caller's stack.
    let shared = Box::new(Shared::<R> {
        job: Mutex::new(Job {
            changes: Vec::new(),
            candidates: Vec::new(),
            ahead: Vec::new(),
            batch: 0,
            stop: false,
        }),
        epoch: Padded(AtomicU64::new(0)),
        next: (0..=helpers).map(|_| Padded(AtomicUsize::new(0))).collect(),
        done: Padded(AtomicUsize::new(0)),
        ahead_next: Padded(AtomicUsize::new(0)),
        prepared: Mutex::new(R::Prepared::default()),
        prepared_after: Padded(AtomicUsize::new(0)),
        failed: AtomicBool::new(false),
        results: (0..helpers).map(|_| Mutex::default()).collect(),
    });
    std::thread::scope(|scope| {
        for (index, replica) in replicas.into_iter().enumerate() {
            let shared = &shared;
            scope.spawn(move || helper(shared, replica, index));
        }
        // Dismisses the helpers however `body` ends, so that the scope,
        // which waits for them, cannot hang on a panic.
        let _dismiss = Dismiss(&shared);
        body(&mut Team {
            shared: &shared,
            helpers,
            published: 0,
            pending: None,
            scratch: R::Scratch::default(),
            prepared: R::Prepared::default(),
            mine: Vec::new(),
            merged: Vec::new(),
            batch_len: 0,
            scores: Vec::new(),
            is_ahead: Vec::new(),
        })
    })
}

struct Dismiss<'a, R: Replica>(&'a Shared<R>);

impl<R: Replica> Drop for Dismiss<'_, R> {
    fn drop(&mut self) {
        self.0.lock_job().stop = true;
        self.0.epoch.fetch_add(1, Ordering::Release);
    }
}

impl<R: Replica> Shared<R> {
    /// Spins until `counter` reaches `target` (a helper's signal), or
    /// panics when a helper has.
    fn wait_for(&self, counter: &AtomicUsize, target: usize) {
        let mut spins = Backoff::default();
        while counter.load(Ordering::Acquire) < target {
            assert!(
                !self.failed.load(Ordering::Relaxed),
                "a scoring thread panicked"
            );
            spins.wait();
        }
    }

    /// The candidates of `share` (0: the caller's) in a batch of `len`.
    fn share(&self, share: usize, len: usize) -> std::ops::Range<usize> {
        let shares = self.next.len();
        share * len / shares..(share + 1) * len / shares
    }

    fn lock_job(&self) -> std::sync::MutexGuard<'_, Job<R>> {
        self.job.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl<R: Replica> Team<'_, R> {
    /// Scores `candidates` against `state` (the caller's replica, with
    /// every change so far [published](Self::changed)) and returns the
    /// summary of all their scores; [`scores`](Self::scores) then gives
    /// the scores themselves. `ahead[k]` is where `candidates` holds the
    /// `k`-th candidate [prepared](Self::prepared) for the last change,
    /// which the first helper may have scored already (empty: the batch
    /// holds none of them, or they were not prepared by a helper).
    pub fn score(
        &mut self,
        state: &mut R,
        candidates: &[R::Candidate],
        ahead: &[usize],
    ) -> R::Summary {
        let mut summary = R::Summary::default();
        self.batch_len = candidates.len();
        if self.helpers == 0 {
            self.scores.clear();
            for (i, &c) in candidates.iter().enumerate() {
                let score = state.score(c, &mut self.scratch);
                R::summarise(&mut summary, i, &score);
                self.scores.push(score);
            }
            return summary;
        }
        let shared = self.shared;
        {
            // The counters are reset under the lock, so a helper that sees
            // the new batch also sees them fresh.
            let mut job = shared.lock_job();
            for (share, next) in shared.next.iter().enumerate() {
                next.store(
                    shared.share(share, candidates.len()).start,
                    Ordering::Relaxed,
                );
            }
            shared.done.store(0, Ordering::Relaxed);
            job.candidates.clear();
            job.candidates.extend_from_slice(candidates);
            job.ahead.clear();
            job.ahead.extend_from_slice(ahead);
            job.batch += 1;
        }
        shared.epoch.fetch_add(1, Ordering::Release);
        self.catch_up(state);
        self.mine.clear();
        mark_ahead(&mut self.is_ahead, candidates.len(), ahead);
        claim(
            shared,
            0,
            state,
            Batch {
                candidates,
                ahead,
                is_ahead: &self.is_ahead,
            },
            &mut self.scratch,
            &mut self.mine,
            &mut summary,
        );
        shared.wait_for(&shared.done, self.helpers);
        for result in &shared.results {
            let result = result.lock().unwrap_or_else(PoisonError::into_inner);
            R::merge(&mut summary, &result.summary);
        }
        self.scores.clear();
        summary
    }

    /// The scores of the last batch, in candidate order: gathered from the
    /// helpers on the first call after [`score`](Self::score) (which may
    /// come after the choice is [published](Self::changed): the helpers
    /// leave their scores alone until the next batch).
    pub fn scores(&mut self) -> &[R::Score] {
        if self.scores.len() < self.batch_len {
            let merged = &mut self.merged;
            merged.clear();
            merged.resize(self.batch_len, None);
            for &(i, score) in &self.mine {
                merged[i] = Some(score);
            }
            for result in &self.shared.results {
                let result = result.lock().unwrap_or_else(PoisonError::into_inner);
                for &(i, score) in &result.scores {
                    merged[i] = Some(score);
                }
            }
            self.scores.extend(
                merged
                    .iter()
                    .map(|s| s.expect("every candidate is claimed once")),
            );
        }
        &self.scores
    }

    /// Publishes the generation's choice for the helpers to apply before
    /// the next batch. `state`, the caller's replica, gets it at once when
    /// there are no helpers, else once the next batch is published (see
    /// [`pending`](Self::pending); [`catch_up`](Self::catch_up) applies it
    /// at the end).
    pub fn changed(&mut self, state: &mut R, change: R::Change) {
        if self.helpers == 0 {
            state.apply(&change);
            return;
        }
        {
            let mut job = self.shared.lock_job();
            job.changes.push(change.clone());
            // Under the lock: a helper that sees the change sees this too.
            self.shared.ahead_next.store(0, Ordering::Relaxed);
        }
        self.published += 1;
        self.shared.epoch.fetch_add(1, Ordering::Release);
        self.catch_up(state);
        self.pending = Some(change);
    }

    /// The last change, if the caller's replica has yet to apply it.
    pub fn pending(&self) -> Option<&R::Change> {
        self.pending.as_ref()
    }

    /// Applies the pending change, if any, to `state`.
    pub fn catch_up(&mut self, state: &mut R) {
        if let Some(change) = self.pending.take() {
            state.apply(&change);
        }
    }

    /// [`Replica::prepare`] for `change`, the last change published (and
    /// applied to `state`): from the first helper, which started on it when
    /// the change was published, or made here when there are no helpers.
    pub fn prepared(&mut self, state: &R, change: &R::Change) -> &R::Prepared {
        if self.helpers == 0 {
            state.prepare(change, &mut self.prepared);
        } else {
            let shared = self.shared;
            shared.wait_for(&shared.prepared_after, self.published);
            // A swap, not a move: each buffer is allocated once and freed
            // by the thread that made it. (Freeing another thread's memory
            // took glibc's arena locks, and now and then a futex call.)
            std::mem::swap(
                &mut *shared
                    .prepared
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner),
                &mut self.prepared,
            );
        }
        &self.prepared
    }
}

/// Sets `failed` if the helper unwinds, so the caller does not wait forever.
struct PanicFlag<'a>(&'a AtomicBool);

impl Drop for PanicFlag<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.store(true, Ordering::Relaxed);
        }
    }
}

/// A batch as the scoring threads see it.
#[derive(Clone, Copy)]
struct Batch<'a, C> {
    candidates: &'a [C],
    /// See [`Team::score`].
    ahead: &'a [usize],
    /// `is_ahead[i]`: `i` is in `ahead`.
    is_ahead: &'a [bool],
}

/// Sets `is_ahead` to mark the candidates `ahead` in a batch of `len`.
fn mark_ahead(is_ahead: &mut Vec<bool>, len: usize, ahead: &[usize]) {
    is_ahead.clear();
    is_ahead.resize(len, false);
    for &i in ahead {
        is_ahead[i] = true;
    }
}

/// Scores the batch until nothing is left: first the prepared candidates
/// that nobody has scored ahead yet, one at a time, then blocks of the
/// thread's own share, then of the others'. A counter that only its owner
/// touches stays in that core's cache; one counter for all threads cost a
/// cache-line transfer per block (measured: scoring ran about 4 % slower).
fn claim<R: Replica>(
    shared: &Shared<R>,
    own: usize,
    state: &R,
    batch: Batch<'_, R::Candidate>,
    scratch: &mut R::Scratch,
    out: &mut Indexed<R>,
    summary: &mut R::Summary,
) {
    let candidates = batch.candidates;
    let mut score = |i: usize, out: &mut Indexed<R>| {
        let score = state.score(candidates[i], scratch);
        R::summarise(summary, i, &score);
        out.push((i, score));
    };
    // The prepared candidates first: they are long strokes (immigrants,
    // half of them anywhere on the page), and a batch that ends on short
    // ones leaves the threads less apart at its end.
    loop {
        let k = shared.ahead_next.fetch_add(1, Ordering::Relaxed);
        let Some(&i) = batch.ahead.get(k) else {
            break;
        };
        score(i, out);
    }
    let shares = shared.next.len();
    for share in (own..shares).chain(0..own) {
        let end = shared.share(share, candidates.len()).end;
        loop {
            let start = shared.next[share].fetch_add(BLOCK, Ordering::Relaxed);
            if start >= end {
                break;
            }
            for i in start..(start + BLOCK).min(end) {
                if !batch.is_ahead[i] {
                    score(i, out);
                }
            }
        }
    }
}

fn helper<R: Replica>(shared: &Shared<R>, mut replica: R, index: usize) {
    let _flag = PanicFlag(&shared.failed);
    let mut scratch = R::Scratch::default();
    let (mut seen, mut applied, mut scored) = (0, 0, 0);
    let mut changes = Vec::new();
    let mut candidates = Vec::new();
    let mut ahead = Vec::new();
    let mut is_ahead = Vec::new();
    // The first helper's copy of the last `prepare` result, and the scores
    // (by position in it) of those it scored ahead of the batch.
    let mut prepared = Vec::new();
    let mut early: Indexed<R> = Vec::new();
    loop {
        let mut spins = Backoff::default();
        while shared.epoch.load(Ordering::Acquire) == seen {
            spins.wait();
        }
        seen = shared.epoch.load(Ordering::Acquire);
        let batch = {
            let job = shared.lock_job();
            if job.stop {
                return;
            }
            changes.extend_from_slice(&job.changes[applied..]);
            applied = job.changes.len();
            if job.batch != scored {
                candidates.clear();
                candidates.extend_from_slice(&job.candidates);
                ahead.clear();
                ahead.extend_from_slice(&job.ahead);
            }
            job.batch
        };
        let last = changes.pop();
        for change in changes.drain(..) {
            replica.apply(&change);
        }
        if let Some(change) = last {
            // Prepared first: the caller may be waiting for it, and a
            // change's apply is the longer job.
            if index == 0 {
                let mut out = shared
                    .prepared
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner);
                replica.prepare(&change, &mut out);
                prepared.clear();
                prepared.extend_from_slice(out.as_ref());
                drop(out);
                shared.prepared_after.store(applied, Ordering::Release);
            }
            replica.apply(&change);
            if index == 0 {
                // Ahead of the batch, until it comes.
                early.clear();
                while shared.epoch.load(Ordering::Relaxed) == seen {
                    let k = shared.ahead_next.fetch_add(1, Ordering::Relaxed);
                    let Some(&c) = prepared.get(k) else {
                        break;
                    };
                    early.push((k, replica.score(c, &mut scratch)));
                }
            }
        }
        if batch != scored {
            scored = batch;
            let mut guard = shared.results[index]
                .lock()
                .unwrap_or_else(PoisonError::into_inner);
            let result = &mut *guard;
            result.scores.clear();
            result.summary = R::Summary::default();
            // Scores made ahead count only if the batch holds them.
            for (k, score) in early.drain(..) {
                if let Some(&i) = ahead.get(k) {
                    R::summarise(&mut result.summary, i, &score);
                    result.scores.push((i, score));
                }
            }
            mark_ahead(&mut is_ahead, candidates.len(), &ahead);
            claim(
                shared,
                index + 1,
                &replica,
                Batch {
                    candidates: &candidates,
                    ahead: &ahead,
                    is_ahead: &is_ahead,
                },
                &mut scratch,
                &mut result.scores,
                &mut result.summary,
            );
            drop(guard);
            shared.done.fetch_add(1, Ordering::Release);
        }
    }
}

/// Busy-waits briefly (a hand-over takes microseconds), then yields the
/// core so an oversubscribed machine still makes progress.
#[derive(Default)]
struct Backoff {
    spins: u32,
}

impl Backoff {
    fn wait(&mut self) {
        if self.spins < 1 << 14 {
            self.spins += 1;
            std::hint::spin_loop();
        } else {
            std::thread::yield_now();
        }
    }
}
