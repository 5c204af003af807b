//! Settle the plate under the commands of a level pose.
use cablespace_equilibrium::{Setup, pose::Pose};
use cablespace_model::Robot;
use cablespace_trajectory::Settler;
use nalgebra::Vector3;

fn main() {
    let robot = Robot::preset("ls2n-psw").unwrap();
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let arr = robot.arrangement(args[0] as u64).unwrap();
    let s = Setup::new(&robot, &arr).unwrap();
    let p = Vector3::new(args[1], args[2], args[3]);
    let pose = Pose::at(&s, &p, &s.r0).unwrap();
    let st = Settler::new(&s, pose.effective_lengths(&s));
    let r = st.settle(&p, &s.r0).unwrap();
    println!(
        "rest p {:?} tilt {:.3}° phi {:?} status {:?} curvature {:.4} tensions {:?} residual {:.1e}",
        r.p.as_slice(),
        r.phi.norm().to_degrees(),
        r.phi.as_slice(),
        r.status,
        r.curvature,
        &r.tensions[..8],
        r.residual
    );
}
