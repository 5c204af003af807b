//! Rough timings of `counts` on grid sequences of the default robot (not a benchmark).
//! `cargo run -p cablespace-feasibility --release --example timing`

use cablespace_feasibility::testgen::{Mode, Rng, default_robot};
use cablespace_feasibility::{DEFAULT_TOL, Problem, by_name, registry};
use std::time::Instant;

fn main() {
    let robot = default_robot();
    let mut rng = Rng::new(7);
    for (label, mode) in [
        ("platform", Mode::Platform),
        ("hybrid μ=0.1", Mode::Hybrid(0.1)),
    ] {
        // 20 arrangements × 11³ grid points, in grid order.
        let mut seqs: Vec<Vec<Problem>> = Vec::new();
        for _ in 0..20 {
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
        let total: usize = seqs.iter().map(|s| s.len()).sum();
        for a in registry() {
            let mut alg = by_name(a.name).unwrap();
            let seqs_used = if a.name == "reference" {
                &seqs[..1]
            } else {
                &seqs[..]
            };
            let cnt: usize = seqs_used.iter().map(|s| s.len()).sum();
            let t0 = Instant::now();
            let mut feas = 0;
            for s in seqs_used {
                alg.reset();
                for p in s {
                    if alg.counts(p, DEFAULT_TOL).unwrap() {
                        feas += 1;
                    }
                }
            }
            let dt = t0.elapsed().as_secs_f64();
            let st = alg.stats();
            println!(
                "{label:<14} {:<14} {:>9.1} ns/test  ({cnt} tests, {feas} count) hits: feasible {:.1}% certificate {:.1}% full {:.1}% fallbacks {}",
                a.name,
                dt * 1e9 / cnt as f64,
                100.0 * st.feasible_hits as f64 / cnt as f64,
                100.0 * st.infeasible_hits as f64 / cnt as f64,
                100.0 * st.full_solves as f64 / cnt as f64,
                st.fallbacks
            );
        }
        let _ = total;
    }
}
