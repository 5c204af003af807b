//! Exploration: g along rays.
use cablespace_equilibrium::*;
use cablespace_model::Robot;
use nalgebra::Vector3;

fn main() {
    let robot = Robot::preset("ls2n-psw").unwrap();
    let args: Vec<String> = std::env::args().collect();
    let id: u64 = args[1].parse().unwrap();
    let pt: usize = args[2].parse().unwrap();
    let arr = robot.arrangement(id).unwrap();
    let s = Setup::new(&robot, &arr).unwrap();
    let p = robot.workspace.grid.point(pt);
    for n in [
        Vector3::x(),
        Vector3::y(),
        Vector3::z(),
        Vector3::new(1.0, 1.0, 1.0).normalize(),
    ] {
        let mut line = String::new();
        for i in 0..=20 {
            let r = s.tilt_max * i as f64 / 20.0;
            let pose = Pose::new(&s, &p, &(n * r)).unwrap();
            let g = pose.g();
            let t = pose.tensions().map(|(t, res)| (t * s.force, res));
            line += &format!("{:+.2e} ", g);
            if i % 5 == 0 {
                println!(
                    "  r={r:.3} g={g:+.3e} t={:?}",
                    t.map(|(t, res)| (t.as_slice().to_vec(), res))
                );
            }
        }
        println!("{n:?}: {line}");
    }
}
