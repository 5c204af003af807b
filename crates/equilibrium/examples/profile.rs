//! The fast solver alone on 8 random arrangements' grids (time it with `perf stat`).
use cablespace_equilibrium::*;
use cablespace_model::Robot;

fn main() {
    let robot = Robot::preset("ls2n-psw").unwrap();
    let grid = &robot.workspace.grid;
    let mut rng = cablespace_equilibrium::agreement::Rng::new(3);
    let total = robot.arrangements().count();
    let mut fast = FastSolver::new();
    let mut n_s = 0;
    for _ in 0..8 {
        let arr = robot.arrangement(rng.below(total)).unwrap();
        let s = Setup::new(&robot, &arr).unwrap();
        for i in 0..grid.len() {
            n_s += fast.solve(&s, &grid.point(i), 1e-5).unwrap().is_some() as u32;
        }
    }
    println!("N_S total {n_s}; {:?}", fast.stats());
}
