//! One point in detail.
use cablespace_equilibrium::scan::ScanParams;
use cablespace_equilibrium::*;
use cablespace_model::Robot;

fn main() {
    let robot = Robot::preset("ls2n-psw").unwrap();
    let args: Vec<String> = std::env::args().collect();
    let id: u64 = args[1].parse().unwrap();
    let pt: usize = args[2].parse().unwrap();
    let arr = robot.arrangement(id).unwrap();
    let s = Setup::new(&robot, &arr).unwrap();
    let p = robot.workspace.grid.point(pt);
    let mut screen = Screen::new();
    println!("screen rejects: {}", screen.rejects(&s, &p, 1e-5));
    let o = examine(&s, &p, &nalgebra::Vector3::zeros());
    println!(
        "origin: {:?}",
        o.map(|e| (e.residual, e.margin, e.curvature))
    );
    let mut r = ReferenceSolver::new();
    let e = r.solve(&s, &p, 1e-5).unwrap();
    println!(
        "ref: {:?}",
        e.map(|e| (
            e.phi.as_slice().to_vec(),
            e.tilt.to_degrees(),
            e.margin,
            e.curvature,
            e.tensions[..8].to_vec()
        ))
    );
    for (d, st) in [(120, 12), (300, 12), (120, 40), (1000, 12)] {
        let mut r = ReferenceSolver::with(ScanParams {
            directions: d,
            steps: st,
            refine: 1,
        });
        let e = r.solve(&s, &p, 1e-5).unwrap();
        println!("scan {d}x{st}: {:?}", e.map(|e| e.tilt.to_degrees()));
    }
    let mut ev = 0;
    let l = cablespace_equilibrium::sqp::solve(&s, &p, &nalgebra::Vector3::zeros(), &mut ev);
    println!("sqp: {l:?}");
    let mut f = FastSolver::new();
    let e = f.solve(&s, &p, 1e-5).unwrap();
    println!(
        "fast: {:?} {:?}",
        e.map(|e| (e.tilt.to_degrees(), e.margin, e.curvature)),
        f.stats()
    );
}
#[allow(dead_code)]
fn unused() {}
