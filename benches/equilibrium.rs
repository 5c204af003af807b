#![allow(missing_docs)]
//! Criterion benchmark of equilibrium mode (docs/model.md §9): the tilt solvers per grid
//! point, on the grids of random arrangements of the `ls2n-psw` preset in grid order (as the
//! search solves them), and the sound screen of the whole tilt ball alone.
//!
//! - `equilibrium/screen-sqp`: the fast solver over one arrangement's whole grid (1,331
//!   points); the throughput is per point, so criterion reports the mean time per point.
//! - `equilibrium/screen-ball`: the first stage alone (one LP per point).
//! - `equilibrium/reference`: the reference on the first 40 points of the same grid.
//!
//! The fast solver's median per point and its agreement with the reference are reported by
//! `cablespace bench equilibrium`; this bench tracks the mean, which the search pays.
//!
//! `cargo bench --bench equilibrium`.

use cablespace::equilibrium::{FastSolver, ReferenceSolver, Screen, Setup, TiltSolver};
use cablespace::feasibility::DEFAULT_TOL;
use cablespace::model::Robot;
use cablespace::model::rng::Rng;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::Vector3;
use std::hint::black_box;
use std::time::Duration;

const SEED: u64 = 20261217;

/// The setups of `n` random arrangements and the grid's points.
fn workload(robot: &Robot, n: usize) -> (Vec<Setup>, Vec<Vector3<f64>>) {
    let total = robot.arrangements().count();
    let mut rng = Rng::new(SEED);
    let setups = (0..n)
        .map(|_| {
            let arr = robot.arrangement(rng.below(total)).expect("arrangement");
            Setup::new(robot, &arr).expect("setup")
        })
        .collect();
    let g = &robot.workspace.grid;
    (setups, (0..g.len()).map(|i| g.point(i)).collect())
}

fn bench_equilibrium(c: &mut Criterion) {
    let robot = Robot::preset("ls2n-psw").expect("preset");
    let tol = DEFAULT_TOL * robot.tension_max;
    let (setups, points) = workload(&robot, 2);
    let mut group = c.benchmark_group("equilibrium");
    group.throughput(Throughput::Elements(points.len() as u64));
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(5));
    for (k, s) in setups.iter().enumerate() {
        group.bench_function(format!("screen-sqp/arrangement-{k}"), |b| {
            let mut fast = FastSolver::new();
            b.iter(|| {
                let mut n = 0u32;
                for p in &points {
                    n += fast.solve(s, p, tol).expect("solve").is_some() as u32;
                }
                black_box(n)
            });
        });
    }
    group.bench_function("screen-ball", |b| {
        let mut screen = Screen::new();
        b.iter(|| {
            let mut n = 0u32;
            for p in &points {
                n += screen.rejects_ball(&setups[0], p, tol) as u32;
            }
            black_box(n)
        });
    });
    let few = &points[..40];
    group.throughput(Throughput::Elements(few.len() as u64));
    group.bench_function("reference", |b| {
        let mut reference = ReferenceSolver::new();
        b.iter(|| {
            let mut n = 0u32;
            for p in few {
                n += reference
                    .solve(&setups[0], p, tol)
                    .expect("solve")
                    .is_some() as u32;
            }
            black_box(n)
        });
    });
    group.finish();
}

criterion_group!(benches, bench_equilibrium);
criterion_main!(benches);
