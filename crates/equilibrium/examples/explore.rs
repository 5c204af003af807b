//! Exploration: fast vs reference on one arrangement's grid.
use cablespace_equilibrium::*;
use cablespace_model::Robot;
use std::time::Instant;

fn main() {
    let robot = Robot::preset("ls2n-psw").unwrap();
    let args: Vec<String> = std::env::args().collect();
    let id: u64 = args.get(1).map_or(1207608, |s| s.parse().unwrap());
    let arr = robot.arrangement(id).unwrap();
    let s = Setup::new(&robot, &arr).unwrap();
    let grid = &robot.workspace.grid;
    let mut fast = FastSolver::new();
    let mut reference = ReferenceSolver::new();
    let tol = 1e-5;
    let (mut tf, mut tr) = (0.0, 0.0);
    let (mut nf, mut nr, mut dis) = (0, 0, 0);
    let step: usize = args.get(2).map_or(1, |s| s.parse().unwrap());
    for i in (0..grid.len()).step_by(step) {
        let p = grid.point(i);
        let t0 = Instant::now();
        let a = fast.solve(&s, &p, tol).unwrap();
        tf += t0.elapsed().as_secs_f64();
        let t0 = Instant::now();
        let b = reference.solve(&s, &p, tol).unwrap();
        tr += t0.elapsed().as_secs_f64();
        nf += a.is_some() as usize;
        nr += b.is_some() as usize;
        let ta = a.map(|e| e.tilt.to_degrees());
        let tb = b.map(|e| e.tilt.to_degrees());
        let bad = match (ta, tb) {
            (Some(x), Some(y)) => (x - y).abs() > 0.05,
            (None, None) => false,
            _ => true,
        };
        if bad {
            dis += 1;
            println!(
                "point {i} {:?}: fast {:?} ref {:?} | fast eq {:?}",
                p.as_slice(),
                ta,
                tb,
                a.map(|e| (e.margin, e.curvature))
            );
        }
    }
    println!(
        "fast N_S {nf}, ref N_S {nr}, disagreements {dis}; time fast {:.1} us/pt, ref {:.1} ms/pt",
        tf * 1e6 / (grid.len() / step) as f64,
        tr * 1e3 / (grid.len() / step) as f64
    );
    println!("fast stats {:?}", fast.stats());
    println!("ref stats {:?}", reference.stats());
}
