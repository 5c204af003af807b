//! Profiling driver: one algorithm on grid sequences of the default robot.
//! `cargo run -p cablespace-feasibility --release --example profile -- seidel2-reuse platform 20`
use cablespace_feasibility::testgen::{Mode, Rng, default_robot};
use cablespace_feasibility::{DEFAULT_TOL, Problem, by_name};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("seidel2-reuse");
    let mode = match args.get(2).map(String::as_str) {
        Some("hybrid") => Mode::Hybrid(0.1),
        _ => Mode::Platform,
    };
    let reps: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(20);
    let robot = default_robot();
    let mut rng = Rng::new(7);
    let mut seqs: Vec<Vec<Problem>> = Vec::new();
    for _ in 0..4 {
        let arr = robot.random_arrangement(&mut rng, 2);
        let mut v = Vec::new();
        for k in 0..=10 {
            for j in 0..=10 {
                for i in 0..=10 {
                    let p = [
                        -2.0 + 0.4 * i as f64,
                        -1.75 + 0.35 * j as f64,
                        0.4 * k as f64,
                    ];
                    if let Some(q) = robot.problem(&arr, p, mode, 1.0, 50.0) {
                        v.push(q);
                    }
                }
            }
        }
        seqs.push(v);
    }
    let mut alg = by_name(name).unwrap();
    let t0 = Instant::now();
    let mut feas = 0usize;
    let mut cnt = 0usize;
    for _ in 0..reps {
        for s in &seqs {
            alg.reset();
            for p in s {
                feas += alg.counts(std::hint::black_box(p), DEFAULT_TOL).unwrap() as usize;
                cnt += 1;
            }
        }
    }
    let st = alg.stats();
    println!(
        "{name}: {:.1} ns/test ({cnt} tests, {feas} count) feasible hits {:.1}% cert hits {:.1}% full {:.1}% fallbacks {}",
        t0.elapsed().as_secs_f64() * 1e9 / cnt as f64,
        100.0 * st.feasible_hits as f64 / cnt as f64,
        100.0 * st.infeasible_hits as f64 / cnt as f64,
        100.0 * st.full_solves as f64 / cnt as f64,
        st.fallbacks
    );
}
