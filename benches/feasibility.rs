#![allow(missing_docs)]
//! Criterion benchmark of the feasibility algorithms on the real workload: the problems of
//! random arrangements of the `ls2n-psw` preset over its whole grid, in grid order (so that
//! certificate reuse sees the same sequence as the search), in both modes.
//!
//! Each registry algorithm runs `counts` over one arrangement's grid (after `reset`, as the
//! search does at the start of every arrangement); the throughput is per test, so criterion
//! reports the time per test. `reference` (clarabel) runs with a small sample size.
//!
//! A second group times the search path: work units evaluated as blocks with the per-point
//! certificate pools (`search-path/{platform,hybrid}`).
//!
//! Before both, `search_heuristics` checks the speed figures that the search relies on
//! but that are not correctness (the tests only check that pools and pruning are used):
//! the per-point pools decide more than half of a block's tests, and `--top` pruning stops
//! more than 600 of a block's 720 arrangements when the threshold is the block's 10th best.
//! It panics when one of them regresses.
//!
//! `cargo bench --bench feasibility` (filter e.g. `-- platform/seidel-2d-n8-reuse`).

use cablespace::feasibility::{DEFAULT_TOL, Feasibility, Problem, registry};
use cablespace::model::{Mode, Robot};
use cablespace::search::Evaluator;
use cablespace::search::cases::Rng;
use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;

/// Arrangements whose problems are built (the first is benched per algorithm; all of them
/// in the `mixed` group).
const ARRANGEMENTS: usize = 3;
const SEED: u64 = 20240611;

/// The problems of `ARRANGEMENTS` random arrangements, each over the whole grid in grid
/// order (zero-length poses left out, as the search skips them).
fn workload(robot: &Robot, mode: Mode) -> Vec<Vec<Problem>> {
    let grid = robot.workspace.grid.clone();
    let eval = Evaluator::new(robot, mode, &grid, DEFAULT_TOL);
    let total = robot.arrangements().count();
    let mut rng = Rng::new(SEED);
    (0..ARRANGEMENTS)
        .map(|_| {
            let id = rng.next_u64() % total;
            let arr = robot.arrangement(id).expect("arrangement");
            let mut p = *eval.template();
            let mut v = Vec::with_capacity(grid.len());
            for i in 0..grid.len() {
                if eval.fill(&mut p, &arr, i) {
                    v.push(p);
                }
            }
            v
        })
        .collect()
}

/// `counts` over one arrangement's grid after `reset`; errors (a reference status without
/// a verdict) count as "does not count" so that the bench always completes.
fn run(alg: &mut dyn Feasibility, problems: &[Problem]) -> usize {
    alg.reset();
    let mut k = 0;
    for p in problems {
        if alg.counts(black_box(p), DEFAULT_TOL).unwrap_or(false) {
            k += 1;
        }
    }
    k
}

fn bench_feasibility(c: &mut Criterion) {
    let robot = Robot::preset("ls2n-psw").expect("preset ls2n-psw");
    for (label, mode) in [("platform", Mode::Platform), ("hybrid", Mode::Hybrid)] {
        let sets = workload(&robot, mode);
        let one = &sets[0];
        let mut group = c.benchmark_group(format!("feasibility/{label}"));
        group.throughput(Throughput::Elements(one.len() as u64));
        for info in registry() {
            let mut alg = (info.make)();
            if info.name == "reference" {
                group.sample_size(10);
                group.warm_up_time(Duration::from_millis(500));
                group.measurement_time(Duration::from_secs(2));
            } else {
                group.sample_size(40);
                group.warm_up_time(Duration::from_secs(1));
                group.measurement_time(Duration::from_secs(3));
            }
            group.bench_function(info.name, |b| {
                b.iter(|| run(alg.as_mut(), one));
            });
        }
        group.finish();
        // All arrangements in turn (reset between them), fast algorithms only.
        let mut group = c.benchmark_group(format!("feasibility-mixed/{label}"));
        let total: usize = sets.iter().map(Vec::len).sum();
        group.throughput(Throughput::Elements(total as u64));
        group.sample_size(20);
        group.warm_up_time(Duration::from_secs(1));
        group.measurement_time(Duration::from_secs(3));
        for info in registry().iter().filter(|i| i.name != "reference") {
            let mut alg = (info.make)();
            group.bench_function(info.name, |b| {
                b.iter_batched_ref(
                    || (),
                    |_| sets.iter().map(|s| run(alg.as_mut(), s)).sum::<usize>(),
                    BatchSize::SmallInput,
                );
            });
        }
        group.finish();
    }
}

/// The search path: work units (blocks of 720 arrangements sharing anchors and two exits)
/// evaluated grid point by grid point with the per-point certificate pools, as the search
/// runs them. Each iteration is the next of eight consecutive blocks (cycling), so the pools
/// are warm as in a running search, without replaying one block's own certificates.
/// Throughput per test (arrangement × grid point).
fn bench_search_path(c: &mut Criterion) {
    use cablespace::search::BlockScratch;
    use cablespace::search::search::{chunk_ids, chunk_len};
    let robot = Robot::preset("ls2n-psw").expect("preset ls2n-psw");
    let (chunk, total) = (chunk_len(&robot), robot.arrangements().count());
    // From the block of the best arrangement of the default search on.
    let blocks: Vec<Vec<_>> = (1677..1685)
        .map(|c: u64| {
            chunk_ids(c, total, chunk)
                .map(|id| robot.arrangement(id).expect("arrangement"))
                .collect()
        })
        .collect();
    let never = || false;
    for (label, mode) in [("platform", Mode::Platform), ("hybrid", Mode::Hybrid)] {
        let eval = Evaluator::new(&robot, mode, &robot.workspace.grid, DEFAULT_TOL);
        let mut group = c.benchmark_group(format!("search-path/{label}"));
        group.throughput(Throughput::Elements(
            (blocks[0].len() * eval.grid().len()) as u64,
        ));
        group.sample_size(10);
        group.warm_up_time(Duration::from_secs(1));
        group.measurement_time(Duration::from_secs(4));
        let mut alg = cablespace::feasibility::by_name(cablespace::feasibility::DEFAULT_ALGORITHM)
            .expect("default algorithm");
        let mut scratch = BlockScratch::new(&eval);
        let mut out = Vec::new();
        let mut next = 0;
        group.bench_function(cablespace::feasibility::DEFAULT_ALGORITHM, |b| {
            b.iter(|| {
                next = (next + 1) % blocks.len();
                eval.evaluate_block(
                    black_box(&blocks[next]),
                    alg.as_mut(),
                    &mut scratch,
                    None,
                    &mut out,
                    &never,
                )
                .expect("block");
                out.iter().map(|e| e.n_feasible).sum::<u32>()
            });
        });
        group.finish();
    }
}

/// The speed figures of the search's blocks (see the crate doc), on the setups that
/// `tests/workspace.rs` uses for the correctness of pools and pruning.
fn search_heuristics() {
    use cablespace::feasibility::{DEFAULT_ALGORITHM, by_name};
    use cablespace::search::BlockScratch;
    use cablespace::search::search::chunk_len;
    use std::sync::atomic::AtomicU32;
    let never = || false;
    let with_divisions = |n: u32| {
        Robot::preset("ls2n-psw")
            .expect("preset ls2n-psw")
            .with_overrides(&[format!("workspace.divisions=[{n}, {n}, {n}]")
                .parse()
                .expect("override")])
            .expect("robot")
    };
    // Pools: blocks 3 (other anchors, fills the pools), 1677 and 1678 on 7×7×7 points.
    let robot = with_divisions(6);
    let chunk = chunk_len(&robot);
    for mode in [Mode::Hybrid, Mode::Platform] {
        let eval = Evaluator::new(&robot, mode, &robot.workspace.grid, DEFAULT_TOL);
        let mut scratch = BlockScratch::new(&eval);
        let mut algo = by_name(DEFAULT_ALGORITHM).expect("default algorithm");
        let mut out = Vec::new();
        for c in [3u64, 1677, 1678] {
            let arrs: Vec<_> = (c * chunk..(c + 1) * chunk)
                .map(|id| robot.arrangement(id).expect("arrangement"))
                .collect();
            let before = scratch.stats;
            eval.evaluate_block(&arrs, algo.as_mut(), &mut scratch, None, &mut out, &never)
                .expect("block");
            let decided = scratch.stats.tests - before.tests;
            let pool = scratch.stats.pool_hits - before.pool_hits;
            eprintln!(
                "search-heuristics/{mode}: block {c}: pools decided {pool} of {decided} tests ({:.1} %)",
                100.0 * pool as f64 / decided as f64
            );
            assert!(
                pool * 2 > decided,
                "performance heuristic: {mode} block {c}: pools decided only {pool} of {decided}"
            );
        }
    }
    // Pruning: the block of ids 1,206,720..1,207,440 on 6×6×6 points, hybrid.
    let robot = with_divisions(5);
    let eval = Evaluator::new(&robot, Mode::Hybrid, &robot.workspace.grid, DEFAULT_TOL);
    let arrs: Vec<_> = (1_206_720..1_207_440)
        .map(|id| robot.arrangement(id).expect("arrangement"))
        .collect();
    let mut algo = by_name(DEFAULT_ALGORITHM).expect("default algorithm");
    let mut scratch = BlockScratch::new(&eval);
    let (mut full, mut pruned) = (Vec::new(), Vec::new());
    eval.evaluate_block(&arrs, algo.as_mut(), &mut scratch, None, &mut full, &never)
        .expect("block");
    let mut sorted: Vec<u32> = full.iter().map(|e| e.n_feasible).collect();
    sorted.sort_unstable();
    let threshold = AtomicU32::new(sorted[sorted.len() - 10]);
    eval.evaluate_block(
        &arrs,
        algo.as_mut(),
        &mut scratch,
        Some(&threshold),
        &mut pruned,
        &never,
    )
    .expect("block");
    let n_pruned = pruned.iter().filter(|e| e.pruned).count();
    eprintln!(
        "search-heuristics/pruning: {n_pruned} of {} arrangements pruned",
        arrs.len()
    );
    assert!(
        n_pruned > 600,
        "performance heuristic: pruning stopped only {n_pruned} of {} arrangements",
        arrs.len()
    );
}

fn bench_search_heuristics(_: &mut Criterion) {
    search_heuristics();
}

criterion_group!(
    benches,
    bench_search_heuristics,
    bench_feasibility,
    bench_search_path
);
criterion_main!(benches);
