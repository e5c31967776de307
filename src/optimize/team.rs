//! Scoring a generation's candidates on several threads.
//!
//! A generation's batch is small (100 strokes, some 30 µs of work), so the
//! usual tools cost as much as they save: a rayon call per generation wakes
//! a sleeping worker through the kernel (measured: a fifth of a
//! single-threaded run went to futex wake-ups), and so does a
//! `std::sync::Barrier`. Instead every helper thread keeps its own replica
//! of the drawing state and spins briefly between hand-overs. Each thread
//! summarises the scores it made ([`Replica::Summary`]), and every thread
//! merges the summaries and decides the generation's change for itself
//! ([`Replica::decide`]), so that no thread waits for another's decision:
//! the helpers apply it to their replicas while the caller gathers the
//! scores and runs the backbone; then the caller
//! publishes the next batch, applies the change to its own replica, and
//! every thread, the caller included, claims the candidates of the batch
//! in small blocks, from its own share, then from the others' (a thread
//! that started late simply scores fewer). Every score is a pure function
//! of the (identical) state, so the results do not depend on the thread
//! count or on who scored what.
//!
//! The first helper also does the work that follows from a change alone
//! ([`Replica::prepare`]) while the caller runs the backbone, and hands the
//! result over ([`Team::prepared`]). Those are candidates of the next batch
//! (random immigrants), so then, until the batch comes, it scores them
//! ahead: a backbone update that takes longer than the helper's own work
//! no longer leaves the helper idle. Publishing the batch closes those
//! claims in one step; the shares skip what they took.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Mutex, PoisonError};

/// What a helper needs from the drawing state it replicates.
pub trait Replica: Clone + Send {
    /// The record of one generation's choice, applied to every replica.
    type Change: Clone + Send;
    /// A candidate and its score.
    type Candidate: Copy + Send + Sync;
    type Score: Copy + Send;
    /// What [`Team::scores`] gathers of a score ([`keep`](Self::keep)):
    /// only what the caller needs, since the helpers' part crosses between
    /// the cores.
    type Kept: Copy + Send;
    /// Per-thread scratch space for scoring.
    type Scratch: Default;

    /// What [`prepare`](Self::prepare) makes, into a buffer that is reused:
    /// candidates that the next batch will hold.
    type Prepared: Default + Send + AsRef<[Self::Candidate]>;

    /// What a batch's change needs of its scores: each thread summarises
    /// the candidates it scores, and each merges all the summaries and
    /// decides the change ([`decide`](Self::decide)) before the scores
    /// themselves are gathered ([`Team::scores`]).
    type Summary: Default + Copy + Send;
    /// What a batch's change needs besides its scores, published with the
    /// batch.
    type Context: Copy + Default + Send;

    fn apply(&mut self, change: &Self::Change);
    /// Work that follows from `change` alone: done by a helper while the
    /// caller runs the backbone, before the helper applies `change` (the
    /// caller alone does it after), so the result must not depend on
    /// whether `change` has been applied.
    fn prepare(&self, change: &Self::Change, out: &mut Self::Prepared);
    fn score(&self, candidate: Self::Candidate, scratch: &mut Self::Scratch) -> Self::Score;
    /// What the caller needs of `score` once the change is decided.
    fn keep(score: &Self::Score) -> Self::Kept;
    /// Adds `candidate`, number `index` of its batch, and its score to
    /// `summary`.
    fn summarise(
        summary: &mut Self::Summary,
        index: usize,
        candidate: Self::Candidate,
        score: &Self::Score,
    );
    /// Adds `other`, a summary of other candidates, to `summary`: the
    /// result must not depend on which candidates each summary held.
    fn merge(summary: &mut Self::Summary, other: &Self::Summary);
    /// The change a batch calls for, from the summary of all its scores.
    fn decide(summary: &Self::Summary, context: &Self::Context) -> Option<Self::Change>;
}

/// The calling thread's side of a running team.
pub struct Team<'a, R: Replica> {
    shared: &'a Shared<R>,
    helpers: usize,
    /// Changes decided so far.
    decided: usize,
    /// The last change, decided but not yet applied to the caller's own
    /// replica: [`score`](Self::score) applies it once the next batch is
    /// out, so that the helpers start scoring while the caller catches up
    /// (the caller's apply is off the path to the batch).
    pending: Option<R::Change>,
    scratch: R::Scratch,
    /// The last [`Replica::prepare`] result handed over; its buffer goes
    /// back to the helper with the next hand-over.
    prepared: R::Prepared,
    /// The changes decided when `prepared` was handed over: a batch may
    /// hold its candidates only if that is all of them (the first helper's
    /// claims ahead are reset with each change).
    prepared_after: usize,
    /// The caller's own scores of a batch, then all of them in order
    /// (reused: a batch's buffers are a few kilobytes, past the
    /// allocator's per-thread caches).
    mine: Indexed<R>,
    merged: Vec<Option<R::Kept>>,
    /// The last batch's size, and what is kept of its scores, in order,
    /// once [`scores`](Self::scores) gathered them.
    batch_len: usize,
    scores: Vec<R::Kept>,
    /// Which candidates of the current batch were scored ahead of it.
    is_ahead: Vec<bool>,
}

/// The batch the caller has published.
struct Job<R: Replica> {
    candidates: Vec<R::Candidate>,
    /// Where the batch holds those of the last [`Replica::prepare`]
    /// result's candidates that the first helper scored ahead of it, in
    /// their order.
    ahead: Vec<usize>,
    context: R::Context,
    /// The batch's number (0: none yet).
    batch: usize,
}

/// Candidates claimed at a time: small, so that the last block a helper
/// takes ends soon after the caller's.
const BLOCK: usize = 4;

/// `Shared::ahead_next` once a batch is out: every claim ahead fails.
const CLOSED: usize = usize::MAX / 2;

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

/// What is kept of scores, with the indices of their candidates.
type Indexed<R> = Vec<(usize, <R as Replica>::Kept)>;

/// A thread's summary of its scores of batch `n`, in
/// `summaries[n % 2]`, and the last batch it has summarised. Two, because
/// a thread may summarise the next batch while a slower one still reads
/// this one's (never two ahead: a batch is published only after every
/// thread has finished the one before).
#[repr(align(128))]
struct Summaries<R: Replica> {
    done: AtomicUsize,
    summaries: [Mutex<R::Summary>; 2],
}

impl<R: Replica> Summaries<R> {
    fn new() -> Self {
        Self {
            done: AtomicUsize::new(0),
            summaries: Default::default(),
        }
    }

    /// Publishes `summary` as that of batch `batch`.
    fn publish(&self, batch: usize, summary: R::Summary) {
        *lock(&self.summaries[batch % 2]) = summary;
        self.done.store(batch, Ordering::Release);
    }
}

fn lock<T>(mutex: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    mutex.lock().unwrap_or_else(PoisonError::into_inner)
}

struct Shared<R: Replica> {
    job: Mutex<Job<R>>,
    /// Bumped by the caller after each publication.
    epoch: Padded<AtomicU64>,
    /// The next unclaimed candidate of each thread's share of the current
    /// batch (the caller's first, then each helper's).
    next: Vec<Padded<AtomicUsize>>,
    /// Each thread's summaries (the caller's first, then each helper's).
    summaries: Vec<Summaries<R>>,
    /// The next unclaimed candidate of the last `prepare` result: reset
    /// with each change, claimed by the first helper ahead of the batch,
    /// and [closed](CLOSED) when the batch is published. (Claimed by every
    /// thread as part of the batch instead, one at a time, it cost a
    /// contended cache-line transfer per candidate: 4 % of the run.)
    ahead_next: Padded<AtomicUsize>,
    /// The first helper's [`Replica::prepare`] result.
    prepared: Mutex<R::Prepared>,
    /// The number of changes the latest `prepared` followed.
    prepared_after: Padded<AtomicUsize>,
    /// Set when a helper panics, so no thread waits for it forever.
    failed: AtomicBool,
    /// Set when the team is dismissed, so helpers stop (waiting or not).
    dismissed: AtomicBool,
    /// Each helper's scores of the current batch.
    results: Vec<Mutex<Indexed<R>>>,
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
            candidates: Vec::new(),
            ahead: Vec::new(),
            context: R::Context::default(),
            batch: 0,
        }),
        epoch: Padded(AtomicU64::new(0)),
        next: (0..=helpers).map(|_| Padded(AtomicUsize::new(0))).collect(),
        summaries: (0..=helpers).map(|_| Summaries::new()).collect(),
        ahead_next: Padded(AtomicUsize::new(0)),
        prepared: Mutex::new(R::Prepared::default()),
        prepared_after: Padded(AtomicUsize::new(0)),
        failed: AtomicBool::new(false),
        dismissed: AtomicBool::new(false),
        results: (0..helpers).map(|_| Mutex::new(Vec::new())).collect(),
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
            decided: 0,
            pending: None,
            scratch: R::Scratch::default(),
            prepared: R::Prepared::default(),
            prepared_after: 0,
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
        self.0.dismissed.store(true, Ordering::Release);
        self.0.epoch.fetch_add(1, Ordering::Release);
    }
}

impl<R: Replica> Shared<R> {
    /// Spins until `counter` reaches `target` (another thread's signal):
    /// false when a thread has panicked or the team is dismissed first.
    fn wait_for(&self, counter: &AtomicUsize, target: usize) -> bool {
        let mut spins = Backoff::default();
        while counter.load(Ordering::Acquire) < target {
            if self.failed.load(Ordering::Relaxed) || self.dismissed.load(Ordering::Acquire) {
                return false;
            }
            spins.wait();
        }
        true
    }

    /// [`wait_for`](Self::wait_for) on the caller, for a helper's signal
    /// (the caller dismisses the team itself, so only a panic ends it).
    fn wait_for_helper(&self, counter: &AtomicUsize, target: usize) {
        assert!(self.wait_for(counter, target), "a scoring thread panicked");
    }

    /// The candidates of `share` (0: the caller's) in a batch of `len`.
    fn share(&self, share: usize, len: usize) -> std::ops::Range<usize> {
        let shares = self.next.len();
        share * len / shares..(share + 1) * len / shares
    }

    fn lock_job(&self) -> std::sync::MutexGuard<'_, Job<R>> {
        lock(&self.job)
    }

    /// The summary of batch `batch` and its change, from every thread's
    /// summary (all published): each thread decides it for itself.
    fn decide(&self, batch: usize, context: &R::Context) -> (R::Summary, Option<R::Change>) {
        let mut summary = R::Summary::default();
        for thread in &self.summaries {
            R::merge(&mut summary, &lock(&thread.summaries[batch % 2]));
        }
        let change = R::decide(&summary, context);
        (summary, change)
    }
}

impl<R: Replica> Team<'_, R> {
    /// Scores `candidates` against `state` (the caller's replica, with
    /// every change so far) and returns the summary of all their scores
    /// and the change it calls for ([`Replica::decide`] with `context`),
    /// which every replica applies before the next batch (`state` once
    /// that batch is out: see [`pending`](Self::pending)).
    /// [`scores`](Self::scores) then gives the scores themselves.
    /// `ahead[k]` is where `candidates` holds the `k`-th candidate
    /// [prepared](Self::prepared) for the last change, which the first
    /// helper may have scored already (empty: the batch holds none of
    /// them, or they were not prepared by a helper).
    pub fn score(
        &mut self,
        state: &mut R,
        candidates: &[R::Candidate],
        ahead: &[usize],
        context: R::Context,
    ) -> (R::Summary, Option<R::Change>) {
        debug_assert!(
            ahead.is_empty() || self.prepared_after == self.decided,
            "a batch holds prepared candidates of an earlier change"
        );
        let mut summary = R::Summary::default();
        self.batch_len = candidates.len();
        if self.helpers == 0 {
            self.catch_up(state);
            self.scores.clear();
            for (i, &c) in candidates.iter().enumerate() {
                let score = state.score(c, &mut self.scratch);
                R::summarise(&mut summary, i, c, &score);
                self.scores.push(R::keep(&score));
            }
            let change = R::decide(&summary, &context);
            self.decided(&change);
            return (summary, change);
        }
        let shared = self.shared;
        let batch = {
            // The counters are reset under the lock, so a helper that sees
            // the new batch also sees them fresh.
            let mut job = shared.lock_job();
            for (share, next) in shared.next.iter().enumerate() {
                next.store(
                    shared.share(share, candidates.len()).start,
                    Ordering::Relaxed,
                );
            }
            job.candidates.clear();
            job.candidates.extend_from_slice(candidates);
            // Closes the prepared candidates to the first helper's claims
            // ahead: those it claimed are its to summarise, the rest the
            // batch's shares hold.
            let prescored = shared.ahead_next.swap(CLOSED, Ordering::AcqRel);
            let prescored = &ahead[..prescored.min(ahead.len())];
            job.ahead.clear();
            job.ahead.extend_from_slice(prescored);
            job.context = context;
            job.batch += 1;
            mark_ahead(&mut self.is_ahead, candidates.len(), prescored);
            job.batch
        };
        shared.epoch.fetch_add(1, Ordering::Release);
        self.catch_up(state);
        self.mine.clear();
        claim(
            shared,
            0,
            state,
            Batch {
                candidates,
                is_ahead: &self.is_ahead,
            },
            &mut self.scratch,
            &mut self.mine,
            &mut summary,
        );
        shared.summaries[0].publish(batch, summary);
        for thread in &shared.summaries[1..] {
            shared.wait_for_helper(&thread.done, batch);
        }
        let (summary, change) = shared.decide(batch, &context);
        self.decided(&change);
        self.scores.clear();
        (summary, change)
    }

    /// Notes `change` as pending for the caller's replica.
    fn decided(&mut self, change: &Option<R::Change>) {
        if let Some(change) = change {
            self.decided += 1;
            self.pending = Some(change.clone());
        }
    }

    /// What is kept of the last batch's scores ([`Replica::keep`]), in
    /// candidate order: gathered from the helpers on the first call after
    /// [`score`](Self::score) (the helpers leave their scores alone until
    /// the next batch).
    pub fn scores(&mut self) -> &[R::Kept] {
        if self.scores.len() < self.batch_len {
            let merged = &mut self.merged;
            merged.clear();
            merged.resize(self.batch_len, None);
            for &(i, score) in &self.mine {
                merged[i] = Some(score);
            }
            for result in &self.shared.results {
                for &(i, score) in lock(result).iter() {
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

    /// [`Replica::prepare`] for `change`, the last change decided: from the
    /// first helper, which started on it when it had decided it, or made
    /// here when there are no helpers.
    pub fn prepared(&mut self, state: &R, change: &R::Change) -> &R::Prepared {
        self.prepared_after = self.decided;
        if self.helpers == 0 {
            state.prepare(change, &mut self.prepared);
        } else {
            let shared = self.shared;
            shared.wait_for_helper(&shared.prepared_after, self.decided);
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
    /// `is_ahead[i]`: candidate `i` was scored ahead of the batch.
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

/// Scores the batch until nothing is left: blocks of the thread's own
/// share, then of the others', less those scored ahead. A counter that
/// only its owner touches stays in that core's cache; one counter for all
/// threads cost a cache-line transfer per block (measured: scoring ran
/// about 4 % slower).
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
        R::summarise(summary, i, candidates[i], &score);
        out.push((i, R::keep(&score)));
    };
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
    let (mut seen, mut scored, mut applied) = (0, 0, 0);
    let mut candidates = Vec::new();
    let mut ahead = Vec::new();
    let mut is_ahead = Vec::new();
    // The first helper's copy of the last `prepare` result, and the scores
    // (by position in it) of those it scored ahead of the batch.
    let mut prepared = Vec::new();
    let mut early: Vec<(usize, R::Score)> = Vec::new();
    let own = &shared.summaries[index + 1];
    loop {
        let mut spins = Backoff::default();
        while shared.epoch.load(Ordering::Acquire) == seen {
            spins.wait();
        }
        seen = shared.epoch.load(Ordering::Acquire);
        if shared.dismissed.load(Ordering::Acquire) {
            return;
        }
        let (batch, context) = {
            let job = shared.lock_job();
            if job.batch == scored {
                continue;
            }
            candidates.clear();
            candidates.extend_from_slice(&job.candidates);
            ahead.clear();
            ahead.extend_from_slice(&job.ahead);
            (job.batch, job.context)
        };
        scored = batch;
        let mut summary = R::Summary::default();
        {
            let mut result = lock(&shared.results[index]);
            result.clear();
            // Scores made ahead count only if the batch holds them.
            for (k, score) in early.drain(..) {
                if let Some(&i) = ahead.get(k) {
                    R::summarise(&mut summary, i, candidates[i], &score);
                    result.push((i, R::keep(&score)));
                }
            }
            mark_ahead(&mut is_ahead, candidates.len(), &ahead);
            claim(
                shared,
                index + 1,
                &replica,
                Batch {
                    candidates: &candidates,
                    is_ahead: &is_ahead,
                },
                &mut scratch,
                &mut result,
                &mut summary,
            );
        }
        own.publish(batch, summary);
        // Every thread decides the change for itself.
        for thread in &shared.summaries {
            if !shared.wait_for(&thread.done, batch) {
                return;
            }
        }
        let Some(change) = shared.decide(batch, &context).1 else {
            continue;
        };
        applied += 1;
        if index == 0 {
            // Prepared first: the caller may be waiting for it, and a
            // change's apply is the longer job.
            let mut out = lock(&shared.prepared);
            replica.prepare(&change, &mut out);
            prepared.clear();
            prepared.extend_from_slice(out.as_ref());
            drop(out);
            // Every thread is done with the batch's claims (each published
            // its summary after them).
            shared.ahead_next.store(0, Ordering::Relaxed);
            shared.prepared_after.store(applied, Ordering::Release);
        }
        replica.apply(&change);
        if index == 0 {
            // Ahead of the next batch, until it comes.
            while shared.epoch.load(Ordering::Relaxed) == seen {
                let k = shared.ahead_next.fetch_add(1, Ordering::Relaxed);
                let Some(&c) = prepared.get(k) else {
                    break;
                };
                early.push((k, replica.score(c, &mut scratch)));
            }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A toy drawing: a running total, and candidates scored against it.
    #[derive(Clone, Default)]
    struct Total(i64);

    /// The largest score, ties to the lower index: (score, index, candidate).
    #[derive(Clone, Copy, Default)]
    struct Best(Option<(i64, usize, i64)>);

    impl Best {
        fn add(&mut self, other: (i64, usize, i64)) {
            if self
                .0
                .is_none_or(|(s, i, _)| other.0 > s || (other.0 == s && other.1 < i))
            {
                self.0 = Some(other);
            }
        }
    }

    impl Replica for Total {
        type Change = i64;
        type Candidate = i64;
        type Score = i64;
        type Kept = i64;
        type Scratch = ();
        type Prepared = Vec<i64>;
        type Summary = Best;
        type Context = i64;

        fn apply(&mut self, change: &i64) {
            self.0 += change;
        }
        fn prepare(&self, change: &i64, out: &mut Vec<i64>) {
            out.clear();
            out.extend((1..=5).map(|k| (change * 7 + k * 13) % 101));
        }
        fn score(&self, c: i64, _: &mut ()) -> i64 {
            assert_ne!(c, -1, "the poisoned candidate");
            (c * 31 + self.0 * 17) % 1009
        }
        fn keep(score: &i64) -> i64 {
            *score
        }
        fn summarise(summary: &mut Best, index: usize, c: i64, score: &i64) {
            summary.add((*score, index, c));
        }
        fn merge(summary: &mut Best, other: &Best) {
            if let Some(o) = other.0 {
                summary.add(o);
            }
        }
        fn decide(summary: &Best, context: &i64) -> Option<i64> {
            summary.0.map(|(_, _, c)| c + context)
        }
    }

    /// Runs 200 generations on `helpers` helpers: the changes decided and
    /// every batch's scores.
    fn run(helpers: usize) -> (Vec<i64>, Vec<Vec<i64>>) {
        with_team(vec![Total(0); helpers], |team| {
            let mut state = Total(0);
            let (mut changes, mut scores) = (Vec::new(), Vec::new());
            let mut prepared: Vec<i64> = Vec::new();
            for g in 0..200i64 {
                // Some batches hold the last change's prepared candidates
                // (after their own), some do not; sizes vary.
                let mut candidates: Vec<i64> =
                    (0..(g % 23 + 1)).map(|i| (g * 5 + i * 3) % 97).collect();
                let ahead: Vec<usize> = (candidates.len()..).take(prepared.len()).collect();
                candidates.extend(&prepared);
                let (_, change) = team.score(&mut state, &candidates, &ahead, g % 3);
                scores.push(team.scores().to_vec());
                prepared.clear();
                if let Some(change) = change {
                    changes.push(change);
                    if g % 4 != 0 {
                        prepared = team.prepared(&state, &change).clone();
                    }
                }
                // A slow backbone now and then, so that the first helper
                // scores some prepared candidates ahead of the batch.
                if g % 3 == 0 {
                    let start = std::time::Instant::now();
                    while start.elapsed() < std::time::Duration::from_micros(50) {
                        std::hint::spin_loop();
                    }
                }
            }
            team.catch_up(&mut state);
            (changes, scores)
        })
    }

    #[test]
    fn any_number_of_helpers_decides_and_scores_alike() {
        let alone = run(0);
        assert_eq!(alone.0.len(), 200);
        for helpers in 1..=3 {
            assert!(run(helpers) == alone, "{helpers} helpers");
        }
    }

    #[test]
    fn a_panic_while_scoring_ends_the_run_instead_of_hanging() {
        for helpers in [1, 2] {
            let outcome = std::panic::catch_unwind(|| {
                with_team(vec![Total(0); helpers], |team| {
                    let mut state = Total(0);
                    for _ in 0..5 {
                        let candidates: Vec<i64> =
                            (0..40).map(|i| if i == 39 { -1 } else { i }).collect();
                        team.score(&mut state, &candidates, &[], 0);
                    }
                })
            });
            assert!(outcome.is_err(), "{helpers} helpers");
        }
    }
}
