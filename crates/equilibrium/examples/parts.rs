//! Where the fast solver's time goes (rough, one thread).
use cablespace_equilibrium::*;
use cablespace_model::Robot;
use std::time::Instant;

fn main() {
    let robot = Robot::preset("ls2n-psw").unwrap();
    let grid = &robot.workspace.grid;
    let mut rng = cablespace_equilibrium::agreement::Rng::new(3);
    let total = robot.arrangements().count();
    let (mut t_ball, mut t_sqp, mut t_cells, mut t_all) = (0.0, 0.0, 0.0, 0.0);
    let (mut n, mut n_sqp, mut n_cells) = (0, 0, 0);
    let mut screen = Screen::new();
    let mut fast = FastSolver::new();

    for _ in 0..8 {
        let arr = robot.arrangement(rng.below(total)).unwrap();
        let s = Setup::new(&robot, &arr).unwrap();
        for i in 0..grid.len() {
            let p = grid.point(i);
            n += 1;
            let t0 = Instant::now();
            let rej = screen.rejects_ball(&s, &p, 1e-5);
            t_ball += t0.elapsed().as_secs_f64();
            if !rej {
                let t0 = Instant::now();
                let mut ev = 0;
                let _ = cablespace_equilibrium::sqp::solve(
                    &s,
                    &p,
                    &nalgebra::Vector3::zeros(),
                    &mut ev,
                );
                t_sqp += t0.elapsed().as_secs_f64();
                n_sqp += 1;
                let t0 = Instant::now();
                screen.rejects_cells(&s, &p, 1e-5, 2, 400);
                t_cells += t0.elapsed().as_secs_f64();
                n_cells += 1;
            }
            let t0 = Instant::now();
            fast.solve(&s, &p, 1e-5).unwrap();
            t_all += t0.elapsed().as_secs_f64();
        }
    }
    println!(
        "points {n}: ball screen {:.2} us/call; sqp {:.2} us/call ({n_sqp}); cells {:.2} us/call ({n_cells}); LPs {}",
        t_ball / n as f64 * 1e6,
        t_sqp / n_sqp as f64 * 1e6,
        t_cells / n_cells as f64 * 1e6,
        screen.lps
    );
    println!(
        "fast total {:.1} us/pt; share: ball {:.0}% sqp {:.0}% cells {:.0}%",
        t_all / n as f64 * 1e6,
        t_ball / t_all * 100.0,
        t_sqp / t_all * 100.0,
        t_cells / t_all * 100.0
    );
    println!("{:?}", fast.stats());
}
