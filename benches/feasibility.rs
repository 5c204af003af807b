#![allow(missing_docs)]
//! Criterion benchmark of the feasibility algorithms on the real workload: the problems of
//! random arrangements of the `ls2n-psw` preset over its whole grid, in grid order (so that
//! certificate reuse sees the same sequence as the search), in both modes.
//!
//! Each registry algorithm runs `counts` over one arrangement's grid (after `reset`, as the
//! search does at the start of every arrangement); the throughput is per test, so criterion
//! reports the time per test. `reference` (clarabel) runs with a small sample size.
//!
//! `cargo bench --bench feasibility` (filter e.g. `-- platform/seidel2-reuse`).

use cablespace::feasibility::testgen::Rng;
use cablespace::feasibility::{DEFAULT_TOL, Feasibility, Problem, registry};
use cablespace::model::{Mode, Robot};
use cablespace::search::Evaluator;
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
            let mut p = eval.template();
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

criterion_group!(benches, bench_feasibility);
criterion_main!(benches);
