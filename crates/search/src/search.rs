//! The parallel search over all arrangements (rayon), with exact top-K pruning, shards,
//! cancellation and checkpoints.
//!
//! Work is cut into chunks of consecutive ids ([`chunk_len`]: the arrangements that share
//! their anchors and a prefix of exits), evaluated as blocks ([`crate::block`]); rayon
//! hands chunks to threads one at a time, so both cores stay busy to the end. An
//! arrangement's N_S never depends on which thread ran it nor on what that thread ran
//! before (reused certificates never change an answer): the ranking is the same for any
//! thread count.

use crate::block::{BlockScratch, BlockStats};
use crate::eval::Evaluator;
use crate::tilt::evaluate_tilt;
use cablespace_equilibrium::{Setup, SolverStats, solver_by_name};
use cablespace_feasibility::{FeasibilityError, Stats, by_name};
use cablespace_model::{Mode, Robot, Symmetry, arrangement::falling};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// Largest work unit (arrangements).
pub const MAX_CHUNK: u64 = 1024;

/// Arrangements per work unit (and per checkpoint record) for `robot`: the number of exit
/// sequences that share their first k exits, for the smallest k that gives at most
/// [`MAX_CHUNK`] (720 for 8 cables on 8 exits: k = 2). It divides the number of sequences
/// per subset of singles, so a chunk never mixes two subsets: its arrangements share their
/// anchors and form a tree of exit prefixes.
pub fn chunk_len(robot: &Robot) -> u64 {
    let ne = robot.exits.len() as u64;
    let nc = robot.cable_count() as u64;
    (0..=nc)
        .map(|k| falling(ne.saturating_sub(k), nc - k))
        .find(|&n| n <= MAX_CHUNK)
        .unwrap_or(1)
        .max(1)
}

/// Marker of a pruned arrangement in [`SearchState::counts`].
pub const PRUNED: u32 = u32::MAX;

/// Marker of an arrangement not evaluated yet.
pub const PENDING: u32 = u32::MAX - 1;

/// Marker of an arrangement that is not its orbit's representative under the robot's
/// symmetry group: its N_S is its representative's, which answers for it (in whatever
/// shard the representative is).
pub const ORBIT: u32 = u32::MAX - 2;

/// The mean tilt as reported (`ranking.csv`, `summary.json`, Python): rounded to 10⁻⁶°, so
/// that it does not depend on the order in which the points' tilts were summed (an
/// arrangement and its mirror image visit their points in different orders).
pub fn round_tilt(deg: f64) -> f64 {
    (deg * 1e6).round() / 1e6
}

/// A deterministic 1/N of the arrangements: chunks `c` with `c mod N = I` (chunks of
/// [`chunk_len`] ids).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    /// I, 0-based.
    pub index: u32,
    /// N ≥ 1.
    pub count: u32,
}

impl Default for Shard {
    fn default() -> Self {
        Shard { index: 0, count: 1 }
    }
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("`{s}` is not a shard spec: expected I/N with 0 ≤ I < N, e.g. 0/4");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: u32 = i.trim().parse().map_err(|_| bad())?;
        let count: u32 = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// The chunk indices of this shard among `total` arrangements in chunks of `chunk`.
    pub fn chunks(&self, total: u64, chunk: u64) -> Vec<u64> {
        let n_chunks = total.div_ceil(chunk);
        (self.index as u64..n_chunks)
            .step_by(self.count as usize)
            .collect()
    }
}

/// The ids of chunk `c` among `total` arrangements in chunks of `chunk`.
pub fn chunk_ids(c: u64, total: u64, chunk: u64) -> std::ops::Range<u64> {
    c * chunk..((c + 1) * chunk).min(total)
}

/// The progress of a search: completed chunks and N_S of every arrangement of the shard.
/// This is what a checkpoint stores.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchState {
    /// Total number of arrangements of the robot (N_CL).
    pub total: u64,
    /// Arrangements per chunk ([`chunk_len`]).
    pub chunk: u64,
    /// The shard.
    pub shard: Shard,
    /// The shard's chunk indices.
    pub chunks: Vec<u64>,
    /// Whether each chunk is complete.
    pub done: Vec<bool>,
    /// N_S of each arrangement of the shard, chunk after chunk; [`PRUNED`] or [`PENDING`].
    pub counts: Vec<u32>,
    /// Work already spent (seconds), summed over interrupted runs.
    pub elapsed: f64,
    /// Feasibility tests already made.
    pub tests: u64,
    /// Equilibrium mode: the sum of θ* (degrees) over the feasible points of each
    /// arrangement, parallel to `counts`; empty in the other modes.
    pub tilt_sums: Vec<f64>,
    /// The symmetry group whose orbits the search evaluates once each (`None`: every
    /// arrangement is evaluated). Then the shard answers for the orbits of the
    /// representatives in its chunks, and the other arrangements of its chunks are
    /// [`ORBIT`].
    pub symmetry: Option<Arc<Symmetry>>,
}

impl SearchState {
    /// A fresh state of `total` arrangements in chunks of `chunk` ([`chunk_len`]).
    pub fn new(total: u64, chunk: u64, shard: Shard) -> SearchState {
        let chunk = chunk.max(1);
        let chunks = shard.chunks(total, chunk);
        let n: u64 = chunks
            .iter()
            .map(|&c| chunk_ids(c, total, chunk).count() as u64)
            .sum();
        SearchState {
            total,
            chunk,
            shard,
            done: vec![false; chunks.len()],
            chunks,
            counts: vec![PENDING; n as usize],
            elapsed: 0.0,
            tests: 0,
            tilt_sums: Vec::new(),
            symmetry: None,
        }
    }

    /// This state with the orbits of `symmetry` evaluated once each (a group of order 1, or
    /// `None`, evaluates every arrangement).
    pub fn with_symmetry(mut self, symmetry: Option<Arc<Symmetry>>) -> SearchState {
        self.symmetry = symmetry.filter(|s| s.order() > 1);
        self
    }

    /// Whether arrangement `id` is evaluated (it is its orbit's representative, or there is
    /// no symmetry).
    pub fn is_representative(&self, id: u64) -> bool {
        self.symmetry
            .as_ref()
            .is_none_or(|s| s.is_representative(id))
    }

    /// The arrangements that `id`'s result answers for: its orbit (`[id]` without symmetry).
    pub fn members(&self, id: u64) -> Vec<u64> {
        match &self.symmetry {
            Some(s) => s.orbit(id),
            None => vec![id],
        }
    }

    /// The index of arrangement `id` in `counts`, if it belongs to this shard.
    pub fn index_of(&self, id: u64) -> Option<usize> {
        let c = id / self.chunk;
        if id >= self.total || c % self.shard.count as u64 != self.shard.index as u64 {
            return None;
        }
        let i = ((c - self.shard.index as u64) / self.shard.count as u64) as usize;
        Some(i * self.chunk as usize + (id - c * self.chunk) as usize)
    }

    /// Equilibrium mode: the mean θ* (degrees) over the feasible points of arrangement `id`;
    /// `None` in the other modes, outside the shard, or without a feasible point.
    pub fn mean_tilt_deg(&self, id: u64) -> Option<f64> {
        if self.tilt_sums.is_empty() {
            return None;
        }
        let rep = self.symmetry.as_ref().map_or(id, |s| s.representative(id));
        let k = self.index_of(rep)?;
        let n = self.counts[k];
        (n != PRUNED && n != PENDING && n != ORBIT && n > 0)
            .then(|| round_tilt(self.tilt_sums[k] / n as f64))
    }

    /// Offsets of each chunk in `counts`.
    pub(crate) fn offsets(&self) -> Vec<usize> {
        let mut off = Vec::with_capacity(self.chunks.len() + 1);
        let mut o = 0usize;
        for &c in &self.chunks {
            off.push(o);
            o += chunk_ids(c, self.total, self.chunk).count();
        }
        off.push(o);
        off
    }

    /// Arrangements of the shard.
    pub fn len(&self) -> u64 {
        self.counts.len() as u64
    }

    /// Whether the shard has no arrangement.
    pub fn is_empty(&self) -> bool {
        self.counts.is_empty()
    }

    /// Arrangements completed (evaluated or pruned).
    pub fn completed(&self) -> u64 {
        self.counts.iter().filter(|&&c| c != PENDING).count() as u64
    }

    /// Whether every chunk is complete.
    pub fn is_complete(&self) -> bool {
        self.done.iter().all(|&d| d)
    }

    /// (id, N_S) of every evaluated (not pruned) arrangement this state answers for: with
    /// symmetry, every member of the orbit of each evaluated representative.
    pub fn evaluated(&self) -> impl Iterator<Item = (u64, u32)> + '_ {
        self.own()
            .filter(|&(_, c)| c != PRUNED && c != PENDING && c != ORBIT)
            .flat_map(|(id, c)| self.members(id).into_iter().map(move |m| (m, c)))
    }

    /// The arrangements this state answers for, evaluated and pruned: with symmetry, the
    /// members of the orbits of its representatives (which may lie in other shards).
    pub fn answered(&self) -> (u64, u64) {
        let (mut evaluated, mut pruned) = (0u64, 0u64);
        for (id, c) in self.own() {
            match c {
                PENDING | ORBIT => {}
                PRUNED => pruned += self.members(id).len() as u64,
                _ => evaluated += self.members(id).len() as u64,
            }
        }
        (evaluated, pruned)
    }

    /// [`SearchState::evaluated`] listed by `threads` at once (the orbits' members cost a
    /// decoding each); the same rows in the same order. The representatives are taken a
    /// group of batches at a time, so that little is held besides the rows themselves.
    pub fn evaluated_rows(&self, threads: usize) -> Vec<(u64, u32)> {
        let reps = self
            .own()
            .filter(|&(_, c)| c != PRUNED && c != PENDING && c != ORBIT);
        let mut out = Vec::new();
        let listed: Result<(), std::convert::Infallible> = crate::batches::map_in_order(
            reps,
            threads,
            1 << 14,
            |_, reps| {
                let mut rows = Vec::with_capacity(2 * reps.len());
                for &(id, c) in reps {
                    rows.extend(self.members(id).into_iter().map(|m| (m, c)));
                }
                rows
            },
            |rows| {
                out.extend(rows);
                Ok(())
            },
        );
        let Ok(()) = listed;
        out
    }

    /// The arrangements this state answers for that were pruned: [`SearchState::answered`]'s
    /// second count, listing only the pruned orbits.
    pub fn pruned(&self) -> u64 {
        self.own()
            .filter(|&(_, c)| c == PRUNED)
            .map(|(id, _)| self.members(id).len() as u64)
            .sum()
    }

    /// Representatives (or, without symmetry, arrangements) of the shard's chunks.
    pub fn representatives(&self) -> u64 {
        self.counts.iter().filter(|&&c| c != ORBIT).count() as u64
    }

    /// (id, value) of the shard's own arrangements, chunk after chunk.
    fn own(&self) -> impl Iterator<Item = (u64, u32)> + '_ {
        let (total, chunk) = (self.total, self.chunk);
        let mut k = 0usize;
        self.chunks
            .iter()
            .flat_map(move |&c| {
                let ids = chunk_ids(c, total, chunk);
                let start = k;
                k += ids.clone().count();
                ids.enumerate().map(move |(j, id)| (id, start + j))
            })
            .map(|(id, idx)| (id, self.counts[idx]))
    }
}

/// What the caller sets for a search.
#[derive(Debug, Clone)]
pub struct SearchOptions {
    /// Feasibility algorithm name (see `cablespace_feasibility::registry`).
    pub algorithm: String,
    /// Keep only the K best (exact; enables pruning).
    pub top: Option<usize>,
    /// Worker threads (None: all cores).
    pub threads: Option<usize>,
    /// Seconds between checkpoints.
    pub checkpoint_every: Duration,
    /// A test hook: cancel the run (as Ctrl-C does) once this many chunks of this run are
    /// complete, so that tests interrupt a search at a known point instead of after a
    /// sleep. With one thread exactly that many chunks are done; with more, the chunks
    /// already under way when it fires may complete too. `None` in normal use.
    pub stop_after_chunks: Option<u64>,
}

/// A snapshot for progress reports.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// Arrangements completed in this shard (including those of a resumed checkpoint).
    pub done: u64,
    /// Arrangements in this shard.
    pub total: u64,
    /// Completed in this run (for rates).
    pub done_this_run: u64,
    /// Seconds in this run.
    pub elapsed: f64,
}

/// Callbacks, all called on the caller's thread.
pub struct Hooks<'a> {
    /// Set to stop the search (Ctrl-C); completed chunks are kept.
    pub cancel: &'a AtomicBool,
    /// Called about every 100 ms. Returning `false` cancels.
    pub progress: &'a mut dyn FnMut(Progress) -> bool,
    /// Called every `checkpoint_every` and at the end with the current state.
    pub checkpoint: &'a mut dyn FnMut(&SearchState),
}

/// The outcome of [`run`].
#[derive(Debug, Clone)]
pub struct SearchRun {
    /// The state (complete unless cancelled).
    pub state: SearchState,
    /// Whether the run was cancelled before completion.
    pub cancelled: bool,
    /// Wall time of this run (s).
    pub wall: f64,
    /// Feasibility tests of this run.
    pub tests: u64,
    /// Tests that pruning saved in this run.
    pub tests_saved: u64,
    /// Algorithm counters of this run.
    pub stats: Stats,
    /// Certificate-pool counters of this run ([`crate::block`]).
    pub pool: BlockStats,
    /// Tilt-solver counters of this run (equilibrium mode).
    pub tilt: SolverStats,
    /// Threads used.
    pub threads: usize,
}

/// Errors of a search.
#[derive(Debug, thiserror::Error)]
pub enum SearchError {
    /// The algorithm failed (not a verdict).
    #[error("arrangement {id}: {source}")]
    Feasibility {
        /// The arrangement.
        id: u64,
        /// The failure.
        source: FeasibilityError,
    },
    /// The tilt solver failed (equilibrium mode; not a verdict).
    #[error("arrangement {id}, {source}")]
    Tilt {
        /// The arrangement.
        id: u64,
        /// The failure and its grid point.
        source: crate::tilt::TiltError,
    },
    /// Bad options.
    #[error("{0}")]
    Options(String),
    /// A bug: a worker panicked (the completed chunks are checkpointed).
    #[error("internal error in a search worker: {0}")]
    Internal(String),
}

/// Sets the flag when dropped during a panic (a worker's unwinding stops the others).
struct StopOnPanic<'a>(&'a AtomicBool);

impl Drop for StopOnPanic<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.store(true, Ordering::Relaxed);
        }
    }
}

/// Top-K threshold: the K-th best N_S among completed arrangements.
struct TopK {
    k: usize,
    heap: BinaryHeap<Reverse<u32>>,
}

impl TopK {
    fn push(&mut self, c: u32) -> Option<u32> {
        if self.heap.len() < self.k {
            self.heap.push(Reverse(c));
        } else if let Some(&Reverse(min)) = self.heap.peek()
            && c > min
        {
            self.heap.pop();
            self.heap.push(Reverse(c));
        }
        (self.heap.len() == self.k).then(|| self.heap.peek().map_or(0, |r| r.0))
    }

    /// Pushes `c` once for each of `times` arrangements (an orbit's members); the last
    /// threshold, if there is one.
    fn push_times(&mut self, c: u32, times: usize) -> Option<u32> {
        (0..times).filter_map(|_| self.push(c)).last()
    }
}

/// Refuses a resumed state whose values no search of `eval` could have given: an N_S above
/// the grid's points, a tilt sum outside [0, N_S·θ_max], an elapsed time that is not a
/// finite duration (the checkpoint's checksum catches damage; this catches the rest).
fn check_resumed(eval: &Evaluator, state: &SearchState) -> Result<(), SearchError> {
    let np = eval.grid().len() as u32;
    let theta = eval.robot().workspace.tilt_max_deg;
    let bad = |what: String| {
        Err(SearchError::Options(format!(
            "the checkpoint holds {what}: it is damaged; start afresh in another --out"
        )))
    };
    if !(state.elapsed.is_finite() && state.elapsed >= 0.0) {
        return bad(format!("an elapsed time of {} s", state.elapsed));
    }
    for (k, &c) in state.counts.iter().enumerate() {
        if c > np && c != PENDING && c != PRUNED && c != ORBIT {
            return bad(format!(
                "N_S = {c} at position {k}, above the grid's {np} points"
            ));
        }
        if let Some(&t) = state.tilt_sums.get(k) {
            // A pruned arrangement keeps the sum of the points it had solved.
            let n = if c <= np { c } else { np } as f64;
            if !(t >= 0.0 && t <= n * theta * (1.0 + 1e-9)) {
                return bad(format!(
                    "a tilt sum of {t}° at position {k} for N_S = {c} (θ_max = {theta}°)"
                ));
            }
        }
    }
    Ok(())
}

/// Runs (or continues) the search of `state` with `eval`.
pub fn run(
    eval: &Evaluator,
    opts: &SearchOptions,
    mut state: SearchState,
    hooks: Hooks<'_>,
) -> Result<SearchRun, SearchError> {
    // Refuse a bad algorithm name, or a robot the mode does not support, before spawning
    // anything.
    let equilibrium = eval.mode() == Mode::Equilibrium;
    if equilibrium {
        solver_by_name(&opts.algorithm).map_err(|e| SearchError::Options(e.to_string()))?;
        let arr = eval.robot().arrangement(0).map_err(SearchError::Options)?;
        Setup::for_search(eval.robot(), &arr).map_err(|e| SearchError::Options(e.to_string()))?;
        if state.tilt_sums.len() != state.counts.len() {
            if state.done.iter().any(|&d| d) {
                return Err(SearchError::Options(
                    "the checkpoint has no tilt sums, yet this is an equilibrium-mode search: it is \
                     damaged; start afresh in another --out"
                        .into(),
                ));
            }
            state.tilt_sums = vec![0.0; state.counts.len()];
        }
    } else {
        by_name(&opts.algorithm).map_err(|e| SearchError::Options(e.to_string()))?;
    }
    check_resumed(eval, &state)?;
    if opts.top == Some(0) {
        return Err(SearchError::Options("--top must be at least 1".into()));
    }
    if let Some(n) = opts.threads {
        crate::settings::check_threads(n)
            .map_err(|m| SearchError::Options(format!("threads: {m}")))?;
    }
    let threads = opts
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SearchError::Options(format!("cannot start {threads} threads: {e}")))?;
    let robot = eval.robot();
    let total = state.total;
    let offsets = state.offsets();
    let points = eval.grid().len() as u64;

    // Shared results: counts as atomics so a checkpoint can be taken at any moment.
    let counts: Vec<AtomicU32> = state.counts.iter().map(|&c| AtomicU32::new(c)).collect();
    let tilt_sums: Vec<AtomicU64> = state
        .tilt_sums
        .iter()
        .map(|&t| AtomicU64::new(t.to_bits()))
        .collect();
    let done: Vec<AtomicBool> = state.done.iter().map(|&d| AtomicBool::new(d)).collect();
    let threshold = AtomicU32::new(0);
    let topk = opts.top.map(|k| {
        let mut t = TopK {
            k,
            heap: BinaryHeap::new(),
        };
        for (id, c) in state.own() {
            if c != PRUNED
                && c != PENDING
                && c != ORBIT
                && let Some(th) = t.push_times(c, state.members(id).len())
            {
                threshold.store(th, Ordering::Relaxed);
            }
        }
        Mutex::new(t)
    });
    // A representative's N_S counts once for every member of its orbit.
    let push_orbit = |t: &Mutex<TopK>, st: &SearchState, id: u64, n: u32| {
        let members = st.members(id).len();
        if let Some(th) = t.lock().unwrap().push_times(n, members) {
            threshold.fetch_max(th, Ordering::Relaxed);
        }
    };
    let tests = AtomicU64::new(0);
    let saved = AtomicU64::new(0);
    let completed_run = AtomicU64::new(0);
    let chunks_run = AtomicU64::new(0);
    let cancel_flag = hooks.cancel;
    // Counts a completed chunk of this run; the test hook `stop_after_chunks` cancels the
    // run after its N-th.
    let count_chunk = || {
        let n = chunks_run.fetch_add(1, Ordering::Relaxed) + 1;
        if opts.stop_after_chunks.is_some_and(|k| n >= k) {
            cancel_flag.store(true, Ordering::Relaxed);
        }
    };
    let stats = Mutex::new(Stats::default());
    let pool_stats = Mutex::new(BlockStats::default());
    let tilt_stats = Mutex::new(SolverStats::default());
    let chunk = state.chunk;
    let failure: Mutex<Option<SearchError>> = Mutex::new(None);
    let stop = AtomicBool::new(false);
    let mut pending: Vec<usize> = (0..state.chunks.len())
        .filter(|&i| !state.done[i])
        .collect();
    if equilibrium && opts.top.is_some() {
        // Spread over the whole id range first (van der Corput order: the chunks at 0, 1/2,
        // 1/4, 3/4, … of the way), so that the threshold of the top K nears its final value
        // early and prunes the bulk of the run; the hybrid keeps the id order, which its
        // certificate pools rely on. The top K does not depend on the order.
        pending.sort_by_key(|&i| (i as u64).reverse_bits());
    }
    let already = state.completed();
    let start = Instant::now();
    let earlier_elapsed = state.elapsed;
    let earlier_tests = state.tests;

    let snapshot = |st: &mut SearchState, elapsed: f64| {
        // Chunks not done are pending in a checkpoint, whatever their partial results.
        for (i, d) in done.iter().enumerate() {
            let d = d.load(Ordering::Acquire);
            st.done[i] = d;
            for k in offsets[i]..offsets[i + 1] {
                st.counts[k] = if d {
                    counts[k].load(Ordering::Relaxed)
                } else {
                    PENDING
                };
                if let Some(t) = tilt_sums.get(k) {
                    st.tilt_sums[k] = if d {
                        f64::from_bits(t.load(Ordering::Relaxed))
                    } else {
                        0.0
                    };
                }
            }
        }
        st.elapsed = earlier_elapsed + elapsed;
        st.tests = earlier_tests + tests.load(Ordering::Relaxed);
    };

    std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            // One worker per pool thread, each with its own algorithm and certificate pools
            // for the whole run, taking the next pending chunk until none is left (both
            // cores busy to the end).
            let next = AtomicUsize::new(0);
            pool.broadcast(|_| {
                // A panic here stops the other workers too (rayon reports it only once
                // every worker has returned).
                let _stop_on_panic = StopOnPanic(&stop);
                let take = || pending.get(next.fetch_add(1, Ordering::Relaxed)).copied();
                // State allocated only by a worker that gets a chunk.
                let Some(mut ci) = take() else {
                    return;
                };
                if equilibrium {
                    let mut solver = solver_by_name(&opts.algorithm).expect("checked above");
                    let mut s0 = solver.stats();
                    loop {
                        if hooks.cancel.load(Ordering::Relaxed) || stop.load(Ordering::Relaxed) {
                            return;
                        }
                        let c = state.chunks[ci];
                        let ids = chunk_ids(c, total, chunk);
                        let mut local_tests = 0u64;
                        for (j, id) in ids.clone().enumerate() {
                            if !state.is_representative(id) {
                                counts[offsets[ci] + j].store(ORBIT, Ordering::Relaxed);
                                continue;
                            }
                            let arr = robot.arrangement(id).expect("id in range");
                            let th = topk.as_ref().map(|_| &threshold);
                            let (ev, tsum) = match evaluate_tilt(eval, &arr, solver.as_mut(), th) {
                                Ok(r) => r,
                                Err(source) => {
                                    failure
                                        .lock()
                                        .unwrap()
                                        .get_or_insert(SearchError::Tilt { id, source });
                                    stop.store(true, Ordering::Relaxed);
                                    return;
                                }
                            };
                            local_tests += ev.tested as u64;
                            saved.fetch_add(points - ev.tested as u64, Ordering::Relaxed);
                            let value = if ev.pruned { PRUNED } else { ev.n_feasible };
                            counts[offsets[ci] + j].store(value, Ordering::Relaxed);
                            tilt_sums[offsets[ci] + j].store(tsum.to_bits(), Ordering::Relaxed);
                            if !ev.pruned
                                && let Some(t) = &topk
                            {
                                push_orbit(t, &state, id, ev.n_feasible);
                            }
                            if hooks.cancel.load(Ordering::Relaxed) || stop.load(Ordering::Relaxed)
                            {
                                return;
                            }
                        }
                        tests.fetch_add(local_tests, Ordering::Relaxed);
                        done[ci].store(true, Ordering::Release);
                        completed_run.fetch_add(ids.count() as u64, Ordering::Relaxed);
                        count_chunk();
                        let s1 = solver.stats();
                        *tilt_stats.lock().unwrap() += s1 - s0;
                        s0 = s1;
                        match take() {
                            Some(c) => ci = c,
                            None => return,
                        }
                    }
                }
                let mut algo = by_name(&opts.algorithm).expect("checked above");
                let mut scratch = BlockScratch::new(eval);
                let (mut arrs, mut evs, mut slots) = (Vec::new(), Vec::new(), Vec::new());
                let cancel =
                    || hooks.cancel.load(Ordering::Relaxed) || stop.load(Ordering::Relaxed);
                loop {
                    if cancel() {
                        return;
                    }
                    let c = state.chunks[ci];
                    let ids = chunk_ids(c, total, chunk);
                    // Only the orbits' representatives are evaluated; `slots[i]` is the
                    // position in the chunk of the i-th evaluated arrangement.
                    slots.clear();
                    arrs.clear();
                    for (j, id) in ids.clone().enumerate() {
                        if state.is_representative(id) {
                            slots.push(j);
                            arrs.push(robot.arrangement(id).expect("id in range"));
                        } else {
                            counts[offsets[ci] + j].store(ORBIT, Ordering::Relaxed);
                        }
                    }
                    let s0 = algo.stats();
                    let b0 = scratch.stats;
                    let th = topk.as_ref().map(|_| &threshold);
                    match eval.evaluate_block(
                        &arrs,
                        algo.as_mut(),
                        &mut scratch,
                        th,
                        &mut evs,
                        &cancel,
                    ) {
                        Ok(true) => {}
                        Ok(false) => return,
                        Err(e) => {
                            // The first failure is the one reported.
                            failure
                                .lock()
                                .unwrap()
                                .get_or_insert(SearchError::Feasibility {
                                    id: ids.start + slots[e.index] as u64,
                                    source: e.source,
                                });
                            stop.store(true, Ordering::Relaxed);
                            return;
                        }
                    }
                    let mut local_tests = 0u64;
                    let mut local_saved = 0u64;
                    for (ev, &j) in evs.iter().zip(&slots) {
                        local_tests += ev.tested as u64;
                        local_saved += points - ev.tested as u64;
                        let value = if ev.pruned { PRUNED } else { ev.n_feasible };
                        counts[offsets[ci] + j].store(value, Ordering::Relaxed);
                        if !ev.pruned
                            && let Some(t) = &topk
                        {
                            push_orbit(t, &state, ids.start + j as u64, ev.n_feasible);
                        }
                    }
                    tests.fetch_add(local_tests, Ordering::Relaxed);
                    saved.fetch_add(local_saved, Ordering::Relaxed);
                    done[ci].store(true, Ordering::Release);
                    completed_run.fetch_add(ids.count() as u64, Ordering::Relaxed);
                    count_chunk();
                    // Counters of completed chunks only.
                    *stats.lock().unwrap() += algo.stats() - s0;
                    *pool_stats.lock().unwrap() += scratch.stats - b0;
                    match take() {
                        Some(c) => ci = c,
                        None => return,
                    }
                }
            });
        });
        let mut last_checkpoint = Instant::now();
        let mut scratch = state.clone();
        // Until the worker ends, normally or by a panic (turned into an error below).
        while !worker.is_finished() {
            std::thread::sleep(Duration::from_millis(100));
            let run_done = completed_run.load(Ordering::Relaxed);
            let keep = (hooks.progress)(Progress {
                done: already + run_done,
                total: state.len(),
                done_this_run: run_done,
                elapsed: start.elapsed().as_secs_f64(),
            });
            if !keep {
                hooks.cancel.store(true, Ordering::Relaxed);
            }
            if last_checkpoint.elapsed() >= opts.checkpoint_every && !worker.is_finished() {
                snapshot(&mut scratch, start.elapsed().as_secs_f64());
                (hooks.checkpoint)(&scratch);
                last_checkpoint = Instant::now();
            }
        }
        if let Err(panic) = worker.join() {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            failure
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .get_or_insert(SearchError::Internal(what));
        }
    });
    let wall = start.elapsed().as_secs_f64();
    snapshot(&mut state, wall);
    let failed = failure.into_inner().unwrap_or_else(|p| p.into_inner());
    if let Some(e) = failed {
        // Keep what was completed before the failure.
        (hooks.checkpoint)(&state);
        return Err(e);
    }
    let cancelled = !state.is_complete();
    (hooks.progress)(Progress {
        done: state.completed(),
        total: state.len(),
        done_this_run: completed_run.load(Ordering::Relaxed),
        elapsed: wall,
    });
    (hooks.checkpoint)(&state);
    Ok(SearchRun {
        state,
        cancelled,
        wall,
        tests: tests.load(Ordering::Relaxed),
        tests_saved: saved.load(Ordering::Relaxed),
        stats: stats.into_inner().unwrap(),
        pool: pool_stats.into_inner().unwrap(),
        tilt: tilt_stats.into_inner().unwrap(),
        threads,
    })
}

/// The ranking of a complete state: (id, N_S) sorted by N_S descending, then id ascending;
/// the first K with `top`.
pub fn ranking(state: &SearchState, top: Option<usize>) -> Vec<(u64, u32)> {
    rank_rows(state.evaluated().collect(), top)
}

/// [`ranking`] of rows already taken from [`SearchState::evaluated`] (listing the orbits'
/// members costs a decoding per arrangement: a caller that needs the rows twice lists them
/// once).
pub fn rank_rows(rows: Vec<(u64, u32)>, top: Option<usize>) -> Vec<(u64, u32)> {
    crate::merge::merge_rows(rows, |r| (r.1, r.0), top)
}

#[cfg(test)]
mod tests {
    use super::*;
    use cablespace_model::{Mode, Robot};

    /// A shard of the built-in robot's state with its mirror: representatives get a count
    /// of their own, their images [`ORBIT`], a few [`PRUNED`] or [`PENDING`].
    fn mirrored_state() -> SearchState {
        let robot = Robot::preset("ls2n-psw").unwrap();
        let sym = Arc::new(Symmetry::detect(
            &robot,
            Mode::Hybrid,
            &robot.workspace.grid,
        ));
        assert_eq!(sym.order(), 2);
        let total = robot.arrangements().count();
        let shard = Shard { index: 3, count: 4 };
        let mut st = SearchState::new(total, chunk_len(&robot), shard).with_symmetry(Some(sym));
        let ids: Vec<u64> = st.own().map(|(id, _)| id).collect();
        for (k, id) in ids.into_iter().enumerate() {
            st.counts[k] = if !st.is_representative(id) {
                ORBIT
            } else if id.is_multiple_of(101) {
                PRUNED
            } else if id.is_multiple_of(103) {
                PENDING
            } else {
                (id % 97) as u32
            };
        }
        st
    }

    /// The rows listed by several threads are the rows of the sequential listing, in its
    /// order (the ranking and the summary's histogram are built from them).
    #[test]
    fn evaluated_rows_are_the_same_for_any_thread_count() {
        let st = mirrored_state();
        let rows: Vec<(u64, u32)> = st.evaluated().collect();
        assert!(
            rows.len() > 300_000,
            "{} rows: several groups of batches",
            rows.len()
        );
        for threads in [1, 2, 3] {
            assert_eq!(st.evaluated_rows(threads), rows, "{threads} threads");
        }
        let pruned: u64 = st
            .own()
            .filter(|&(_, c)| c == PRUNED)
            .map(|(id, _)| st.members(id).len() as u64)
            .sum();
        assert!(pruned > 0);
        assert_eq!(st.pruned(), pruned);
        assert_eq!(st.answered().1, pruned);
    }
}
