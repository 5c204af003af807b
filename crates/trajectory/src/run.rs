//! A trajectory sampled at a rate: the commands (inverse kinematics with loop circulation)
//! and the settled pose under them (docs/model.md §10).

use crate::file::Trajectory;
use crate::settle::{Settled, Settler, Status};
use cablespace_equilibrium::EquilibriumError;
use cablespace_equilibrium::pose::Pose;
use cablespace_equilibrium::setup::{MAX_CABLES, Setup};
use cablespace_model::{Arrangement, Robot};
use nalgebra::Vector3;

/// One sample: the command and the settled pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Time (s).
    pub t: f64,
    /// Commanded plate position (F0), the plate commanded at R0.
    pub position: Vector3<f64>,
    /// Wheel angles ψ (rad), zero at t = 0: A ω = r_o ψ̇ integrated.
    pub psi: [f64; 3],
    /// Commanded winch-side lengths λ (m), cable order: λ_a = ℓ_a − r_d ψ, λ_b = ℓ_b + r_d ψ,
    /// λ_s = ℓ_s, ℓ at the commanded pose.
    pub lengths: [f64; MAX_CABLES],
    /// The settled pose under these commands.
    pub settled: Settled,
}

/// The wheel angles after the sphere's rotations `turns` relative to the plate: for a
/// rotation by α about a fixed axis a (F1), ω = a α̇, so ψ = A a α / r_o.
pub fn wheel_angles(robot: &Robot, turns: &[(Vector3<f64>, f64)]) -> [f64; 3] {
    let a = robot.wrist.a();
    let mut psi = Vector3::zeros();
    for (axis, angle) in turns {
        psi += a * axis * (*angle / robot.wrist.omniwheel_radius);
    }
    [psi.x, psi.y, psi.z]
}

/// The commanded winch-side lengths λ with the plate at `p`, R0, and wheel angles `psi`.
pub fn winch_lengths(
    robot: &Robot,
    s: &Setup,
    p: &Vector3<f64>,
    psi: &[f64; 3],
) -> Option<([f64; MAX_CABLES], Pose)> {
    let pose = Pose::at(s, p, &s.r0)?;
    let mut l = [0.0; MAX_CABLES];
    l[..s.n].copy_from_slice(&pose.len[..s.n]);
    let rd = robot.wrist.drum_radius;
    for i in 0..s.n_loops.min(3) {
        l[2 * i] -= rd * psi[i];
        l[2 * i + 1] += rd * psi[i];
    }
    Some((l, pose))
}

/// Samples of `traj` at `rate` Hz (t = 0, 1/rate, …, and the end), each with its commands
/// and the rest pose reached from the previous sample's (the commanded pose at t = 0).
pub fn run(
    robot: &Robot,
    arr: &Arrangement,
    traj: &Trajectory,
    rate: f64,
) -> Result<Vec<Row>, EquilibriumError> {
    let s = Setup::new(robot, arr)?;
    if s.n_eff != 5 {
        // The settled pose solves n_eff + 6 equations for the 6 pose coordinates and the
        // n_eff tensions with M 6×5 (docs/model.md §10).
        return Err(EquilibriumError::Unsupported(format!(
            "trajectories need exactly 5 effective cables (3 loops + 2 singles); this robot \
             has {} (`cables.singles` = {})",
            s.n_eff, robot.singles
        )));
    }
    let times = traj
        .sample_times(rate)
        .map_err(EquilibriumError::Unsupported)?;
    let mut rows = Vec::with_capacity(times.len());
    let mut prev: Option<(Vector3<f64>, nalgebra::Matrix3<f64>)> = None;
    for t in times {
        let sample = traj.sample(t);
        let psi = wheel_angles(robot, &sample.turns);
        let Some((lengths, pose)) = winch_lengths(robot, &s, &sample.position, &psi) else {
            return Err(EquilibriumError::Unsupported(format!(
                "t = {t} s: a cable has zero length at the commanded position {:?}",
                sample.position.as_slice()
            )));
        };
        let target = pose.effective_lengths(&s);
        let settler = Settler::new(&s, target);
        let (p0, r0) = prev.unwrap_or((sample.position, s.r0));
        let settled = settler
            .settle(&p0, &r0)
            .or_else(|| settler.settle(&sample.position, &s.r0))
            .unwrap_or(Settled {
                p: sample.position,
                rot: s.r0,
                phi: Vector3::zeros(),
                tensions: [0.0; MAX_CABLES],
                curvature: 0.0,
                residual: f64::INFINITY,
                status: Status::Lost,
            });
        let mut settled = settled;
        if let (Some(last), Some((pp, pr))) = (rows.last(), prev) {
            let last: &Row = last;
            // A rest pose that turns by more than 3° (or moves 10× the command) in one
            // sample has left its branch.
            let turn = cablespace_equilibrium::log_so3(&(settled.rot * pr.transpose())).norm();
            let moved = (settled.p - pp).norm();
            let cmd = (sample.position - last.position).norm();
            if settled.status != Status::Lost && (turn > 0.05 || moved > 10.0 * cmd + 1e-3) {
                settled.status = Status::Jump;
            }
        }
        if settled.status != Status::Lost {
            prev = Some((settled.p, settled.rot));
        }
        rows.push(Row {
            t,
            position: sample.position,
            psi,
            lengths,
            settled,
        });
    }
    Ok(rows)
}
