//! Trajectories (docs/model.md §10): inverse kinematics, settled poses, continuity, files.

use cablespace_equilibrium::{Setup, exp_so3, pose::Pose};
use cablespace_model::Robot;
use cablespace_trajectory::{Settler, Status, Trajectory, run, winch_lengths};
use nalgebra::{Vector3, Vector6};

fn robot() -> Robot {
    Robot::preset("ls2n-psw").unwrap()
}

const ID: u64 = 1_207_608;

#[test]
fn loop_sums_match_the_commanded_pose_and_sphere_turns_change_only_differences() {
    let r = robot();
    let arr = r.arrangement(ID).unwrap();
    let s = Setup::new(&r, &arr).unwrap();
    let rows = run(
        &r,
        &arr,
        &Trajectory::builtin("paper-t1", &r).unwrap(),
        20.0,
    )
    .unwrap();
    let p = rows[0].position;
    let pose = Pose::at(&s, &p, &s.r0).unwrap();
    let mut moved = false;
    for row in &rows {
        assert_eq!(row.position, p, "T1 keeps the plate fixed");
        for i in 0..3 {
            let sum = row.lengths[2 * i] + row.lengths[2 * i + 1];
            assert!((sum - pose.len[2 * i] - pose.len[2 * i + 1]).abs() < 1e-12);
            // λ_b − λ_a = ℓ_b − ℓ_a + 2 r_d ψ.
            let diff = row.lengths[2 * i + 1] - row.lengths[2 * i];
            let want =
                pose.len[2 * i + 1] - pose.len[2 * i] + 2.0 * r.wrist.drum_radius * row.psi[i];
            assert!((diff - want).abs() < 1e-12);
            moved |= row.psi[i].abs() > 0.1;
        }
        for k in 6..8 {
            assert!(
                (row.lengths[k] - pose.len[k]).abs() < 1e-12,
                "singles unchanged"
            );
        }
    }
    assert!(moved, "the sphere turned the wheels");
    // A full turn about x0: ψ = A x α / r_o with α = 2π at the end of the first segment.
    let end1 = rows.iter().find(|row| (row.t - 10.0).abs() < 1e-9).unwrap();
    let want = r.wrist.a() * Vector3::x() * (2.0 * std::f64::consts::PI / r.wrist.omniwheel_radius);
    for i in 0..3 {
        assert!((end1.psi[i] - want[i]).abs() < 1e-9);
    }
}

#[test]
fn settled_poses_meet_the_commands_and_balance() {
    let r = robot();
    let arr = r.arrangement(ID).unwrap();
    let s = Setup::new(&r, &arr).unwrap();
    for name in ["paper-t1", "paper-t2", "paper-t3"] {
        let rows = run(&r, &arr, &Trajectory::builtin(name, &r).unwrap(), 10.0).unwrap();
        for row in &rows {
            let st = &row.settled;
            assert_ne!(st.status, Status::Lost, "{name} t = {}", row.t);
            let pose = Pose::at(&s, &st.p, &st.rot).unwrap();
            let target = Pose::at(&s, &row.position, &s.r0)
                .unwrap()
                .effective_lengths(&s);
            let have = pose.effective_lengths(&s);
            for k in 0..5 {
                assert!(
                    (have[k] - target[k]).abs() < 1e-9,
                    "{name} t = {}: L{k}",
                    row.t
                );
            }
            assert!(
                st.residual < 1e-9,
                "{name} t = {}: residual {}",
                row.t,
                st.residual
            );
            // The plate's equilibrium with the model's own columns.
            let mut w = Vector6::zeros();
            for (i, (&e, &a)) in arr.exits.iter().zip(&arr.anchors).enumerate() {
                w += r.cable_column_rotated(e, a, &st.p, &st.rot).unwrap() * st.tensions[i];
            }
            let f = r.gravity * r.mass;
            let m = (st.rot * r.center_of_mass).cross(&f);
            w += Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z);
            assert!(w.norm() < 1e-7, "{name} t = {}: {w:?}", row.t);
            assert!(st.curvature > 0.0, "a rest pose is stable");
            if st.status == Status::Ok {
                for t in &st.tensions[..8] {
                    assert!(*t >= r.tension_min && *t <= r.tension_max);
                }
            }
        }
    }
}

#[test]
fn stable_level_pose_stays_level_and_unstable_one_falls_to_its_rest_pose() {
    let r = robot();
    let arr = r.arrangement(ID).unwrap();
    let s = Setup::new(&r, &arr).unwrap();
    // T1 at (0, −0.875, 1): the level orientation is a stable equilibrium.
    let rows = run(
        &r,
        &arr,
        &Trajectory::builtin("paper-t1", &r).unwrap(),
        10.0,
    )
    .unwrap();
    for row in &rows {
        assert!(row.settled.phi.norm() < 1e-9, "t = {}", row.t);
        assert_eq!(row.settled.status, Status::Ok);
    }
    // At (0, 0, 1.6) the level pose balances but is unstable: the plate comes to rest about
    // 65° away, at a stable pose of lower potential.
    let p = Vector3::new(0.0, 0.0, 1.6);
    let level = Pose::at(&s, &p, &s.r0).unwrap();
    let st = Settler::new(&s, level.effective_lengths(&s))
        .settle(&p, &s.r0)
        .unwrap();
    let tilt = st.phi.norm().to_degrees();
    assert!((tilt - 65.0).abs() < 2.0, "rest tilt {tilt}°");
    assert!(st.curvature > 0.0 && st.status == Status::Ok);
    let rest = Pose::at(&s, &st.p, &st.rot).unwrap();
    assert!(rest.potential(&s, &st.p) < level.potential(&s, &p));
    assert!((exp_so3(&st.phi) * s.r0 - st.rot).norm() < 1e-9);
}

#[test]
fn settled_pose_moves_continuously_where_the_branch_is_smooth() {
    let r = robot();
    let arr = r.arrangement(ID).unwrap();
    let rows = run(
        &r,
        &arr,
        &Trajectory::builtin("paper-t3", &r).unwrap(),
        100.0,
    )
    .unwrap();
    for w in rows.windows(2) {
        let dp = (w[1].settled.p - w[0].settled.p).norm();
        let dc = (w[1].position - w[0].position).norm();
        let dphi = (w[1].settled.phi - w[0].settled.phi).norm();
        // 0.8 m in 10 s: at most ~1.5 mm per sample at the quintic's peak speed.
        assert!(
            dp <= 3.0 * dc + 1e-6 && dphi < 0.01,
            "t = {}: {dp} m, {dphi} rad",
            w[1].t
        );
    }
}

#[test]
fn trajectory_files_are_validated() {
    let r = robot();
    let ok = "start = [0.0, 0.0, 1.0]\n[[segment]]\nduration = 2.0\nto = [0.1, 0.0, 1.0]\n";
    let t = Trajectory::from_toml(ok, &r).unwrap();
    assert_eq!(t.duration(), 2.0);
    let (q, dq) = cablespace_trajectory::file::quintic(1.0);
    assert!((q - 1.0).abs() < 1e-15 && dq.abs() < 1e-15);
    for (text, key) in [
        (
            "start = [0.0, 0.0, 1.0]\nspeed = 3\n[[segment]]\nduration = 2.0\nto = [0.1, 0.0, 1.0]\n",
            "speed",
        ),
        (
            "start = [0.0, 0.0, 1.0]\n[[segment]]\nduration = 0.0\nto = [0.1, 0.0, 1.0]\n",
            "segment[0].duration",
        ),
        (
            "start = [0.0, 0.0, 1.0]\n[[segment]]\nduration = 1.0\nto = [9.0, 0.0, 1.0]\n",
            "segment[0].to",
        ),
        (
            "start = [0.0, 0.0, 1.0]\n[[segment]]\nduration = 1.0\nto = [0.0, 0.0, 1.0]\nsphere_angle_deg = 90.0\n",
            "segment[0].sphere_axis",
        ),
        (
            "start = [0.0, 0.0, 1.0]\n[[segment]]\nduration = 1.0\nto = [0.0, 0.0, 1.0]\nsphere_axis = [0.0, 0.0, 0.0]\nsphere_angle_deg = 90.0\n",
            "segment[0].sphere_axis",
        ),
        (
            "start = [0.0, 0.0, nan]\n[[segment]]\nduration = 1.0\nto = [0.0, 0.0, 1.0]\n",
            "start",
        ),
    ] {
        let e = Trajectory::from_toml(text, &r).unwrap_err();
        assert!(e.to_string().contains(key), "{key}: {e}");
    }
    assert!(Trajectory::builtin("paper-t9", &r).is_err());
    // A winch length is λ = ℓ − r_d ψ with no added constant.
    let s = Setup::new(&r, &r.arrangement(ID).unwrap()).unwrap();
    let (l, pose) = winch_lengths(&r, &s, &Vector3::new(0.0, 0.0, 1.0), &[0.0; 3]).unwrap();
    assert_eq!(&l[..8], &pose.len[..8]);
}

#[test]
fn trajectories_refuse_other_than_five_effective_cables() {
    // Three singles (a ninth exit): equilibrium mode accepts the robot, the settled pose does
    // not (it needs M 6×5).
    let text = format!(
        "{}\n[[exit]]\nname = \"A9\"\nposition = [0.0, 1.75, 3.9]\n",
        cablespace_model::preset_text("ls2n-psw").unwrap()
    );
    let r = Robot::from_toml_with(&text, &["cables.singles=3".parse().unwrap()]).unwrap();
    let arr = r.arrangement(0).unwrap();
    assert!(Setup::new(&r, &arr).is_ok());
    let traj = Trajectory::builtin("paper-t1", &r).unwrap();
    let err = run(&r, &arr, &traj, 10.0).unwrap_err();
    assert!(err.to_string().contains("cables.singles"), "{err}");
}

/// The stability test's curvature (`verify::curvature`, the Hessian of the Lagrangian along
/// the free motion ν) is the second difference of the potential along the locked-length
/// curve through the equilibrium: at verified equilibria of the fast solver (tilted ones,
/// stable and unstable), the pose moved by ±h along ν and projected back onto the locked
/// effective lengths ([`Settler::project`]) has (U₊ − 2U₀ + U₋)/h² equal to the curvature.
#[test]
fn the_curvature_is_the_second_difference_of_the_potential_along_the_locked_lengths() {
    use cablespace_equilibrium::{FastSolver, TiltSolver, examine};
    let r = robot();
    let arr = r.arrangement(ID).unwrap();
    let s = Setup::new(&r, &arr).unwrap();
    let mut fast = FastSolver::new();
    let g = &r.workspace.grid;
    let (mut checked, mut tilted) = (0, 0);
    for i in (0..g.len()).step_by(7) {
        let p = g.point(i);
        let Some(e) = fast.solve(&s, &p, 1e-5).unwrap() else {
            continue;
        };
        // The equilibrium, and points of its surface away from it (unstable ones too): the
        // level orientation at the same position, when it balances.
        for phi in [e.phi, Vector3::zeros()] {
            let Some(eq) = examine(&s, &p, &phi) else {
                continue;
            };
            let rot = exp_so3(&phi) * s.r0;
            let pose = Pose::at(&s, &p, &rot).unwrap();
            let locked = Settler::new(&s, pose.effective_lengths(&s));
            let nu = pose.free_motion().unwrap();
            let u0 = pose.potential(&s, &p);
            let h = 1e-4;
            let mut u = [0.0; 2];
            for (k, sign) in [1.0, -1.0].into_iter().enumerate() {
                let d = nu * (sign * h);
                let p1 = p + Vector3::new(d[0], d[1], d[2]) * s.length;
                let r1 = exp_so3(&Vector3::new(d[3], d[4], d[5])) * rot;
                let (p2, _, pose2) = locked.project(&p1, &r1).expect("on the curve");
                u[k] = pose2.potential(&s, &p2);
            }
            let second = (u[0] - 2.0 * u0 + u[1]) / (h * h);
            let scale = s.force * s.length;
            assert!(
                (second - eq.curvature).abs() <= 1e-3 * eq.curvature.abs() + 1e-6 * scale,
                "point {i}, φ {phi:?}: second difference {second}, curvature {}",
                eq.curvature
            );
            checked += 1;
            tilted += (phi.norm() > 1e-3) as u32;
        }
    }
    assert!(
        checked >= 10 && tilted >= 5,
        "{checked} checked, {tilted} tilted"
    );
}

/// Every sample's status says what its settled pose is, on the paper's Trajectory 2 for
/// arrangement 1207608 (the README's example, where the plate goes slack and snaps): `ok`
/// in bounds and stable, `slack` below t_min, `over` above t_max, `jump` a rest pose that
/// turned by more than 0.05 rad (or moved more than 10× the command) in one sample; every
/// other sample turns by less.
#[test]
fn trajectory_statuses_match_their_settled_poses() {
    use cablespace_equilibrium::log_so3;
    let r = robot();
    let arr = r.arrangement(ID).unwrap();
    let rows = run(
        &r,
        &arr,
        &Trajectory::builtin("paper-t2", &r).unwrap(),
        100.0,
    )
    .unwrap();
    let n = r.cable_count();
    let mut counts = std::collections::BTreeMap::new();
    for (k, row) in rows.iter().enumerate() {
        let st = &row.settled;
        *counts.entry(st.status.as_str()).or_insert(0u32) += 1;
        let t = &st.tensions[..n];
        let (lo, hi) = t
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let turn = (k > 0).then(|| {
            let prev = &rows[k - 1].settled;
            let moved = (st.p - prev.p).norm();
            let cmd = (row.position - rows[k - 1].position).norm();
            (
                log_so3(&(st.rot * prev.rot.transpose())).norm(),
                moved > 10.0 * cmd + 1e-3,
            )
        });
        match st.status {
            Status::Ok => {
                assert!(
                    lo >= r.tension_min - 1e-6 && hi <= r.tension_max + 1e-6,
                    "t = {}",
                    row.t
                );
                assert!(st.curvature > 0.0, "t = {}", row.t);
            }
            Status::Slack => assert!(lo < r.tension_min, "t = {}: {t:?}", row.t),
            Status::Over => assert!(hi > r.tension_max, "t = {}: {t:?}", row.t),
            Status::Jump => {
                let (turn, far) = turn.expect("not the first sample");
                assert!(turn > 0.05 || far, "t = {}: turned {turn} rad", row.t);
            }
            Status::Unstable | Status::Lost => {}
        }
        if st.status != Status::Jump
            && let Some((turn, far)) = turn
            && rows[k - 1].settled.status != Status::Lost
        {
            assert!(
                turn <= 0.05 && !far,
                "t = {}: turned {turn} rad unmarked",
                row.t
            );
        }
    }
    println!("{counts:?}");
    assert!(counts.get("jump").copied().unwrap_or(0) >= 1, "{counts:?}");
    assert!(
        counts.get("slack").copied().unwrap_or(0) >= 100,
        "{counts:?}"
    );
    assert!(counts.get("ok").copied().unwrap_or(0) >= 100, "{counts:?}");
}
