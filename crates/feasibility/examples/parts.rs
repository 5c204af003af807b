//! Timing of the pieces (internal).
use cablespace_feasibility::testgen::{Mode, Rng, default_robot};
use cablespace_feasibility::{check_problem, internals};
use std::time::Instant;
fn main() {
    let robot = default_robot();
    let mut rng = Rng::new(7);
    let arr = robot.random_arrangement(&mut rng, 2);
    let mut v = Vec::new();
    for i in 0..2000 {
        let p = [-2.0 + 0.002 * i as f64, 0.1, 2.0];
        v.push(
            robot
                .problem(&arr, p, Mode::Hybrid(0.1), 1.0, 50.0)
                .unwrap(),
        );
    }
    let t0 = Instant::now();
    let mut s = 0;
    for _ in 0..50 {
        for p in &v {
            s += internals::eliminate_rank(p);
        }
    }
    println!(
        "eliminate {:.1} ns",
        t0.elapsed().as_secs_f64() * 1e9 / (50.0 * v.len() as f64)
    );
    let t0 = Instant::now();
    for _ in 0..50 {
        for p in &v {
            s += check_problem(p).is_ok() as usize;
        }
    }
    println!(
        "check_problem {:.1} ns {s}",
        t0.elapsed().as_secs_f64() * 1e9 / (50.0 * v.len() as f64)
    );
}
