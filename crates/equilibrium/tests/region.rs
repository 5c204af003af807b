//! Equilibrium mode with n_eff ≥ 6 effective cables (docs/model.md §9, end): θ* = 0 where
//! R0 is admissible, else the least tilt of the admissible region; the margin LP; the fast
//! solver against the reference; refusals outside what the mode supports.

use cablespace_equilibrium::agreement::{Agreement, Rng};
use cablespace_equilibrium::region::examine_region;
use cablespace_equilibrium::{
    Equilibrium, FastSolver, ReferenceSolver, Setup, TiltSolver, exp_so3,
};
use cablespace_feasibility::seidel::Lp;
use cablespace_model::Robot;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};

const TOL: f64 = 1e-5;

/// The built-in robot with `extra` exits added on the top of the frame and one more single
/// cable per exit: n_eff = 5 + extra.len().
fn robot_with(extra: &[[f64; 2]], sets: &[&str]) -> Robot {
    let mut text = cablespace_model::preset_text("ls2n-psw")
        .unwrap()
        .to_string();
    for (i, xy) in extra.iter().enumerate() {
        text.push_str(&format!(
            "\n[[exit]]\nname = \"A{}\"\nposition = [{}, {}, 3.9]\n",
            9 + i,
            xy[0],
            xy[1]
        ));
    }
    let mut o: Vec<_> = vec![format!("cables.singles={}", 2 + extra.len())];
    o.extend(sets.iter().map(|s| s.to_string()));
    let o: Vec<_> = o.iter().map(|s| s.parse().unwrap()).collect();
    Robot::from_toml_with(&text, &o).unwrap()
}

fn six() -> Robot {
    robot_with(&[[0.0, 1.75]], &[])
}

/// The model's own effective columns at (p, R) (independent of the crate's `Pose`), in N
/// and N·m per N, and w′ (N, N·m).
fn effective(
    robot: &Robot,
    id: u64,
    s: &Setup,
    p: &Vector3<f64>,
    rot: &Matrix3<f64>,
) -> (DMatrix<f64>, Vector6<f64>) {
    let arr = robot.arrangement(id).unwrap();
    let col = |i: usize| {
        robot
            .cable_column_rotated(arr.exits[i], arr.anchors[i], p, rot)
            .unwrap()
    };
    let mut m = DMatrix::zeros(6, s.n_eff);
    let f = robot.gravity * robot.mass;
    let mo = (rot * robot.center_of_mass).cross(&f);
    let mut w = Vector6::new(f.x, f.y, f.z, mo.x, mo.y, mo.z);
    for i in 0..3 {
        let (a, b) = (col(2 * i), col(2 * i + 1));
        m.set_column(i, &(a + b));
        w += (a - b) * (s.diff[i] / 2.0);
    }
    for k in 3..s.n_eff {
        m.set_column(k, &col(3 + k));
    }
    (m, w)
}

/// The plate's residual |W(R) t + w_g| (N, N·m) of strand tensions `t`, from the model.
fn plate_residual(robot: &Robot, id: u64, p: &Vector3<f64>, e: &Equilibrium) -> f64 {
    let arr = robot.arrangement(id).unwrap();
    let rot = exp_so3(&e.phi) * robot.rotation;
    let f = robot.gravity * robot.mass;
    let mo = (rot * robot.center_of_mass).cross(&f);
    let mut w = Vector6::new(f.x, f.y, f.z, mo.x, mo.y, mo.z);
    for (i, (&x, &a)) in arr.exits.iter().zip(&arr.anchors).enumerate() {
        w += robot.cable_column_rotated(x, a, p, &rot).unwrap() * e.tensions[i];
    }
    w.norm()
}

/// A verified equilibrium, checked against the model: the plate balances with these strand
/// tensions, each in bounds, the loops' strands differ by d, the tilt is |φ| ≤ θ_max.
fn check(robot: &Robot, id: u64, s: &Setup, p: &Vector3<f64>, e: &Equilibrium) {
    assert!(plate_residual(robot, id, p, e) < 1e-6, "{p:?} {e:?}");
    for &t in &e.tensions[..s.n] {
        assert!(t >= s.t_min - TOL && t <= s.t_max + TOL, "{p:?} {e:?}");
    }
    for i in 0..3 {
        assert!((e.tensions[2 * i] - e.tensions[2 * i + 1] - s.diff[i]).abs() < 1e-9);
    }
    assert!((e.tilt - e.phi.norm()).abs() < 1e-15 && e.tilt <= s.tilt_max * (1.0 + 1e-12));
    assert_eq!(e.curvature, f64::INFINITY, "rank 6: no free motion");
}

const ID: u64 = 12_345_678;

/// The fast solver's answers over the default grid of arrangement [`ID`] of [`six`].
fn fast_grid(r: &Robot, s: &Setup) -> Vec<(Vector3<f64>, Option<Equilibrium>)> {
    let mut fast = FastSolver::new();
    r.workspace
        .grid
        .points()
        .map(|p| (p, fast.solve(s, &p, TOL).unwrap()))
        .collect()
}

#[test]
fn six_effective_cables_balance_level_where_r0_is_admissible_and_tilt_elsewhere() {
    let r = six();
    let s = Setup::new(&r, &r.arrangement(ID).unwrap()).unwrap();
    assert_eq!(s.n_eff, 6);
    let (mut level, mut tilted) = (0, 0);
    for (p, e) in fast_grid(&r, &s) {
        // The unique effective tensions at R0, from the model's columns.
        let (m, w) = effective(&r, ID, &s, &p, &r.rotation);
        let t0 = m
            .clone()
            .lu()
            .solve(&DVector::from_column_slice((-w).as_slice()));
        let in_bounds = t0
            .as_ref()
            .is_some_and(|t| (0..6).all(|k| t[k] >= s.lo[k] - TOL && t[k] <= s.hi[k] + TOL));
        let Some(e) = e else {
            assert!(!in_bounds, "R0 admissible at {p:?} but reported infeasible");
            continue;
        };
        check(&r, ID, &s, &p, &e);
        if e.tilt == 0.0 {
            level += 1;
            assert!(in_bounds, "{p:?}");
            let t0 = t0.unwrap();
            for k in 0..6 {
                let t = if k < 3 {
                    e.tensions[2 * k] - s.diff[k] / 2.0
                } else {
                    e.tensions[3 + k]
                };
                assert!(
                    (t - t0[k]).abs() < 1e-6 * s.t_max,
                    "{p:?}: {t} vs {}",
                    t0[k]
                );
            }
        } else {
            tilted += 1;
            assert!(
                !in_bounds,
                "{p:?}: R0 admissible, yet tilted by {}°",
                e.tilt.to_degrees()
            );
        }
    }
    assert!(level > 0 && tilted > 0, "level {level}, tilted {tilted}");
}

#[test]
fn the_fast_region_solver_agrees_with_the_reference() {
    let r = six();
    let s = Setup::new(&r, &r.arrangement(ID).unwrap()).unwrap();
    let g = &r.workspace.grid;
    let grid = fast_grid(&r, &s);
    // The feasible points and their grid neighbours: where the region's boundary passes.
    let mut idx: Vec<usize> = Vec::new();
    let n = [
        g.divisions[0] as usize + 1,
        g.divisions[1] as usize + 1,
        g.divisions[2] as usize + 1,
    ];
    for (i, (_, e)) in grid.iter().enumerate() {
        if e.is_none() {
            continue;
        }
        let (x, y, z) = (i % n[0], (i / n[0]) % n[1], i / (n[0] * n[1]));
        for (dx, dy, dz) in [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)] {
            let (a, b, c) = (x + dx, y + dy, z + dz);
            if a < n[0] && b < n[1] && c < n[2] {
                idx.push(a + n[0] * (b + n[1] * c));
            }
        }
    }
    idx.sort_unstable();
    idx.dedup();
    let mut reference = ReferenceSolver::new();
    let mut a = Agreement::default();
    for &i in &idx {
        let (p, f) = grid[i];
        let e = reference.solve(&s, &p, TOL).unwrap();
        if let Some(e) = &e {
            check(&r, ID, &s, &p, e);
        }
        a.cases += 1;
        a.record(&s, f, e, TOL);
    }
    println!("{a:?}");
    assert!(a.passed(), "{a:?}");
    assert!(a.feasible >= 15, "{a:?}");
}

#[test]
fn seven_effective_cables_get_the_largest_margin() {
    // A loop moment on the sphere: the strand differences d are not zero.
    let r = robot_with(
        &[[0.0, 1.75], [0.0, -1.75]],
        &["wrist.external_moment=[0.2,-0.1,0.05]"],
    );
    let total = r.arrangements().count();
    let mut rng = Rng::new(7);
    let mut lp = Lp::new();
    let (mut balanced, mut admissible) = (0, 0);
    for _ in 0..400 {
        let id = rng.below(total);
        let s = Setup::new(&r, &r.arrangement(id).unwrap()).unwrap();
        assert_eq!(s.n_eff, 7);
        assert!(s.diff.iter().all(|d| d.abs() > 1e-3), "{:?}", s.diff);
        let g = &r.workspace.grid;
        let p = Vector3::new(
            g.min.x + rng.unit() * (g.max.x - g.min.x),
            g.min.y + rng.unit() * (g.max.y - g.min.y),
            g.min.z + rng.unit() * (g.max.z - g.min.z),
        );
        let phi = Vector3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5) * 0.2;
        let Some(e) = examine_region(&s, &p, &phi, &mut lp) else {
            continue;
        };
        balanced += 1;
        assert!(plate_residual(&r, id, &p, &e) < 1e-6);
        // The effective tensions t̄ = t̄₀ + z ν (ν spans the null space of the model's M): the
        // margin as a function of z is concave; none of a fine sweep beats the reported one.
        let rot = exp_so3(&phi) * r.rotation;
        let (m, _) = effective(&r, id, &s, &p, &rot);
        let svd = m.clone().svd(false, true);
        let vt = svd.v_t.unwrap();
        let full = DMatrix::from_fn(7, 7, |i, j| if i < vt.nrows() { vt[(i, j)] } else { 0.0 });
        // The null vector: orthogonal to the 6 right singular vectors.
        let mut nu = DVector::from_element(7, 0.0);
        for k in 0..7 {
            let mut v = DVector::from_element(7, 0.0);
            v[k] = 1.0;
            for i in 0..6 {
                let row = full.row(i).transpose();
                v -= &row * row.dot(&v);
            }
            if v.norm() > nu.norm() {
                nu = v;
            }
        }
        nu /= nu.norm();
        let tbar: Vec<f64> = (0..7)
            .map(|k| {
                if k < 3 {
                    e.tensions[2 * k] - s.diff[k] / 2.0
                } else {
                    e.tensions[3 + k]
                }
            })
            .collect();
        let margin = |z: f64| {
            (0..7)
                .map(|k| {
                    let t = tbar[k] + z * nu[k];
                    (t - s.lo[k]).min(s.hi[k] - t)
                })
                .fold(f64::INFINITY, f64::min)
        };
        assert!(
            (margin(0.0) - e.margin).abs() < 1e-9 * s.t_max,
            "{} vs {}",
            margin(0.0),
            e.margin
        );
        for i in -2000..=2000 {
            let z = i as f64 * 0.05;
            assert!(
                margin(z) <= e.margin + 1e-7 * s.t_max,
                "z = {z}: {} > {}",
                margin(z),
                e.margin
            );
        }
        admissible += (e.margin >= -TOL) as u32;
    }
    assert!(
        balanced > 300 && admissible > 0,
        "{balanced} balanced, {admissible} admissible"
    );
}

#[test]
fn seven_effective_cables_fast_agrees_with_the_reference() {
    let r = robot_with(&[[0.0, 1.75], [0.0, -1.75]], &[]);
    let mut fast = FastSolver::new();
    let mut reference = ReferenceSolver::new();
    let a = cablespace_equilibrium::agreement::agreement(&r, &mut fast, &mut reference, 48, 3, TOL)
        .unwrap();
    println!("{a:?}");
    assert!(a.passed(), "{a:?}");
}

#[test]
fn effective_cable_counts_outside_five_to_eight_are_refused() {
    let r = Robot::preset("ls2n-psw")
        .unwrap()
        .with_overrides(&["cables.singles=1".parse().unwrap()])
        .unwrap();
    let err = Setup::new(&r, &r.arrangement(0).unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("cables.singles") && err.contains("at least 5"),
        "{err}"
    );
    let xy: Vec<[f64; 2]> = (0..4).map(|i| [-1.5 + i as f64, 1.75]).collect();
    let r = robot_with(&xy, &[]);
    let err = Setup::new(&r, &r.arrangement(0).unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("cables.singles") && err.contains("at most 8"),
        "{err}"
    );
}
