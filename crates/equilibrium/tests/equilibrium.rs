//! Equilibrium mode (docs/model.md §9) on hand-checked cases, stability, the screen's
//! soundness and the fast solver's agreement with the reference.

use cablespace_equilibrium::agreement::{Rng, agreement, agreement_at, balances};
use cablespace_equilibrium::solver::{CELL_BUDGET, CELL_DEPTH};
use cablespace_equilibrium::{
    FastSolver, Pose, ReferenceSolver, Screen, Setup, TiltSolver, examine, exp_so3, prove_deep,
    prove_deep_within,
};
use cablespace_model::Robot;
use nalgebra::{Vector3, Vector6};

const TOL: f64 = 1e-5;

fn robot() -> Robot {
    Robot::preset("ls2n-psw").unwrap()
}

/// W(R) t + w_g from the model crate's own columns (independent of `Pose`): the plate's
/// equilibrium residual of strand tensions `t` at (p, φ), in N and N m.
fn plate_residual(robot: &Robot, id: u64, p: &Vector3<f64>, phi: &Vector3<f64>, t: &[f64]) -> f64 {
    let arr = robot.arrangement(id).unwrap();
    let rot = exp_so3(phi) * robot.rotation;
    let mut w = Vector6::zeros();
    for (i, (&e, &a)) in arr.exits.iter().zip(&arr.anchors).enumerate() {
        w += robot.cable_column_rotated(e, a, p, &rot).unwrap() * t[i];
    }
    let f = robot.gravity * robot.mass;
    let m = (rot * robot.center_of_mass).cross(&f);
    w += Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z);
    w.norm()
}

#[test]
fn a_symmetric_pose_balances_level_and_stable() {
    // Arrangement 1207608 is mirror-symmetric about x = 0 (singles R7/R15, mirrored exits):
    // on that plane the level plate balances, with every strand in bounds, stably.
    let r = robot();
    let id = 1_207_608;
    let s = Setup::new(&r, &r.arrangement(id).unwrap()).unwrap();
    let p = Vector3::new(0.0, -0.875, 1.0);
    let e = examine(&s, &p, &Vector3::zeros()).expect("the level pose balances");
    assert!(e.residual < 1e-12, "residual {}", e.residual);
    assert!(e.margin > 0.1 && e.curvature > 0.0, "{e:?}");
    // Loops pull equally on both strands (m_e = 0), and the model's own equilibrium holds.
    for i in 0..3 {
        assert!((e.tensions[2 * i] - e.tensions[2 * i + 1]).abs() < 1e-9);
    }
    assert!(plate_residual(&r, id, &p, &Vector3::zeros(), &e.tensions[..8]) < 1e-9);
    for solver in [
        &mut FastSolver::new() as &mut dyn TiltSolver,
        &mut ReferenceSolver::new(),
    ] {
        let found = solver.solve(&s, &p, TOL).unwrap().expect("feasible");
        assert!(found.tilt < 1e-6, "{}: tilt {}", solver.name(), found.tilt);
    }
}

#[test]
fn an_off_centre_pose_must_tilt() {
    let r = robot();
    let id = 1_207_608;
    let s = Setup::new(&r, &r.arrangement(id).unwrap()).unwrap();
    let p = Vector3::new(0.4, -0.35, 1.2);
    // Level, the plate does not balance here.
    assert!(examine(&s, &p, &Vector3::zeros()).is_none());
    let e = FastSolver::new()
        .solve(&s, &p, TOL)
        .unwrap()
        .expect("balances tilted");
    let deg = e.tilt.to_degrees();
    assert!(deg > 1.0 && deg <= 10.0, "tilt {deg}°");
    // Verified independently: plate equilibrium with the model's columns, bounds, stability.
    let res = plate_residual(&r, id, &p, &e.phi, &e.tensions[..8]);
    assert!(res < 1e-6 * r.tension_max, "residual {res} N");
    for t in &e.tensions[..8] {
        assert!(
            *t >= r.tension_min - TOL && *t <= r.tension_max + TOL,
            "{t}"
        );
    }
    assert!(e.curvature > 0.0);
    // Strand differences are zero (no external moment): the wrist is in equilibrium.
    for i in 0..3 {
        assert!((e.tensions[2 * i] - e.tensions[2 * i + 1]).abs() < 1e-9);
    }
}

#[test]
fn a_balanced_but_unstable_pose_is_rejected() {
    // At (0, −0.35, 0) the level plate balances with tensions in bounds but the potential
    // falls along the free motion: it must not be reported at zero tilt.
    let r = robot();
    let s = Setup::new(&r, &r.arrangement(1_207_608).unwrap()).unwrap();
    let p = Vector3::new(0.0, -0.35, 0.0);
    let level = examine(&s, &p, &Vector3::zeros()).expect("the level pose balances");
    assert!(level.margin > 0.0, "in bounds");
    assert!(level.curvature < 0.0, "unstable: {}", level.curvature);
    let fast = FastSolver::new().solve(&s, &p, TOL).unwrap();
    let reference = ReferenceSolver::new().solve(&s, &p, TOL).unwrap();
    for e in [fast, reference].into_iter().flatten() {
        assert!(e.tilt > 1e-3, "reported the unstable level pose");
        assert!(e.curvature > 0.0);
    }
}

#[test]
fn external_moment_fixes_the_strand_differences() {
    // d = −(r_o/r_d) A⁻ᵀ m_e¹: with m_e ≠ 0 every reported equilibrium has the sphere in
    // equilibrium, W_SW t + m_e = 0.
    let r = robot()
        .with_overrides(&["wrist.external_moment=[0.02, -0.01, 0.03]".parse().unwrap()])
        .unwrap();
    let id = 1_207_608;
    let arr = r.arrangement(id).unwrap();
    let s = Setup::new(&r, &arr).unwrap();
    let mut fast = FastSolver::new();
    let mut found = 0;
    for i in 0..r.workspace.grid.len() {
        let p = r.workspace.grid.point(i);
        if let Some(e) = fast.solve(&s, &p, TOL).unwrap() {
            found += 1;
            let rot = exp_so3(&e.phi) * r.rotation;
            let map = rot * r.wrist.moment_map();
            let mut m = rot * r.wrist.external_moment;
            for l in 0..3 {
                m += map.column(l)
                    * (r.wrist.drum_radius * (e.tensions[2 * l] - e.tensions[2 * l + 1]));
            }
            assert!(m.norm() < 1e-9, "sphere moment {m:?}");
            assert!(plate_residual(&r, id, &p, &e.phi, &e.tensions[..8]) < 1e-6 * r.tension_max);
        }
        if found >= 5 {
            break;
        }
    }
    assert!(found >= 1, "no feasible point to check");
}

#[test]
fn the_screen_never_rejects_a_point_the_reference_finds() {
    let r = robot();
    let mut rng = Rng::new(7);
    let total = r.arrangements().count();
    let mut reference = ReferenceSolver::new();
    let (mut rejected, mut feasible) = (0, 0);
    for _ in 0..12 {
        let arr = r.arrangement(rng.below(total)).unwrap();
        let s = Setup::new(&r, &arr).unwrap();
        let mut screen = Screen::new();
        for i in (0..r.workspace.grid.len()).step_by(29) {
            let p = r.workspace.grid.point(i);
            let rej = screen.rejects(&s, &p, TOL);
            let found = reference.solve(&s, &p, TOL).unwrap();
            feasible += found.is_some() as u32;
            rejected += rej as u32;
            assert!(
                !(rej && found.is_some()),
                "screened out a feasible point: {} at {p:?}",
                arr.id
            );
        }
    }
    println!("screen: {rejected} rejected, reference feasible {feasible}");
    assert!(rejected > 0 && feasible > 0, "the test exercised nothing");
}

/// The deeper branch and bound that backs the scan's infeasible answers (`prove_deep`) is
/// sound and does its job: over the default grid of an arrangement with many feasible
/// points, it never proves a point where the fast solver found an admissible orientation,
/// the points it proves among those the fast solver answered infeasible without a proof have
/// no admissible orientation in the reference either, and it proves most of them.
#[test]
fn the_deeper_branch_and_bound_proves_only_infeasible_points() {
    let r = robot();
    let id = 1_207_608;
    let s = Setup::new(&r, &r.arrangement(id).unwrap()).unwrap();
    let mut fast = FastSolver::new();
    let mut reference = ReferenceSolver::new();
    let (mut screen, mut bb, mut within) = (Screen::new(), Screen::new(), Screen::new());
    let mut cubes = Vec::new();
    let (mut feasible, mut open, mut proved, mut proved_within) = (0, 0, 0, 0);
    for i in 0..r.workspace.grid.len() {
        let p = r.workspace.grid.point(i);
        let before = fast.stats().unproved;
        let found = fast.solve(&s, &p, TOL).unwrap();
        let unproved = fast.stats().unproved > before;
        assert!(!(unproved && found.is_some()), "{p:?}");
        // The cubes the fast branch and bound leaves, for the proof that starts from them.
        let bb_proves = bb.uncertain_cells(&s, &p, TOL, CELL_DEPTH, CELL_BUDGET, &mut cubes);
        if found.is_some() {
            feasible += 1;
            assert!(!bb_proves, "{id} at {p:?}");
            assert!(
                !prove_deep(&mut screen, &s, &p, TOL)
                    && !prove_deep_within(&mut within, &s, &p, TOL, &cubes),
                "proved a feasible point infeasible: {id} at {p:?}"
            );
        } else if unproved && !bb_proves {
            open += 1;
            let (a, b) = (
                prove_deep(&mut screen, &s, &p, TOL),
                prove_deep_within(&mut within, &s, &p, TOL, &cubes),
            );
            proved += a as u32;
            proved_within += b as u32;
            if a || b {
                assert!(
                    reference.solve(&s, &p, TOL).unwrap().is_none(),
                    "proved a point the reference finds feasible: {id} at {p:?}"
                );
            }
        }
    }
    println!(
        "{feasible} feasible, {open} infeasible without a proof, {proved} then proved \
         ({proved_within} from the branch and bound's cubes)"
    );
    assert!(
        feasible > 100 && open > 100,
        "{feasible} feasible, {open} open"
    );
    assert!(proved * 4 > open * 3, "{proved} of {open} proved");
    assert!(
        proved_within * 4 > open * 3,
        "{proved_within} of {open} proved"
    );
}

/// The certificate pool saves LPs without changing a verdict: a screen that pools the
/// Farkas certificates of its failed LPs (across the points of an arrangement), and pushes
/// the rows of their conflicts first into its next LPs, rejects exactly the balls and cells
/// that a screen solving every LP in the rows' natural order rejects, over whole grids of
/// random arrangements, and the pool does reject cells.
#[test]
fn pooled_certificates_reject_exactly_what_the_lp_rejects() {
    let r = robot();
    let mut rng = Rng::new(23);
    let total = r.arrangements().count();
    let (mut pooled, mut plain) = (Screen::new(), Screen::new());
    plain.pooling = false;
    let (mut cells, mut balls) = (0u32, 0u32);
    for _ in 0..4 {
        let arr = r.arrangement(rng.below(total)).unwrap();
        let s = Setup::new(&r, &arr).unwrap();
        for i in 0..r.workspace.grid.len() {
            let p = r.workspace.grid.point(i);
            let ball = pooled.rejects_ball(&s, &p, TOL);
            assert_eq!(
                ball,
                plain.rejects_ball(&s, &p, TOL),
                "ball, {} point {i}",
                arr.id
            );
            balls += ball as u32;
            if !ball {
                let c = pooled.rejects_cells(&s, &p, TOL, 2, 400);
                assert_eq!(
                    c,
                    plain.rejects_cells(&s, &p, TOL, 2, 400),
                    "cells, {} point {i}",
                    arr.id
                );
                cells += c as u32;
            }
        }
    }
    println!(
        "{balls} balls and {cells} points' cells rejected; {} of {} cells by a pooled certificate",
        pooled.certified, pooled.lps
    );
    assert_eq!(plain.certified, 0);
    assert!(
        balls > 0 && cells > 0 && pooled.certified > 0,
        "the test exercised nothing"
    );
}

#[test]
fn fast_agrees_with_the_reference() {
    let r = robot();
    let a = agreement(
        &r,
        &mut FastSolver::new(),
        &mut ReferenceSolver::new(),
        300,
        11,
        TOL,
    )
    .unwrap();
    println!("{a:?}");
    assert!(a.passed(), "{a:?}");
    assert_eq!(a.cases, 300);
    // The deeper proof was tried where a solver accepted an orientation, and failed there;
    // every reported equilibrium was checked in the model's own equations.
    assert!(
        a.proofs_checked >= a.feasible && a.proofs_checked > 0,
        "{a:?}"
    );
    assert!(
        a.equilibria_checked >= 2 * a.feasible && a.feasible > 0,
        "{a:?}"
    );
}

#[test]
fn fast_agrees_with_the_reference_where_feasibility_ends() {
    // Uniform points are nearly all infeasible (under 1 % both feasible at 10⁵ cases), so
    // here the cases are where the plate's balance is decided: feasible grid points of the
    // best arrangements, their grid neighbours, and points a random fraction of a grid step
    // away from them.
    let r = robot();
    let g = &r.workspace.grid;
    let n = g.divisions.map(|d| d as usize + 1);
    let step = (g.max - g.min).component_div(&Vector3::new(
        g.divisions[0] as f64,
        g.divisions[1] as f64,
        g.divisions[2] as f64,
    ));
    let mut fast = FastSolver::new();
    let mut rng = Rng::new(23);
    let mut cases = Vec::new();
    for id in [1_193_928, 1_207_608, 1_194_006] {
        let s = Setup::new(&r, &r.arrangement(id).unwrap()).unwrap();
        let feasible: Vec<usize> = (0..g.len())
            .filter(|&i| fast.solve(&s, &g.point(i), TOL).unwrap().is_some())
            .collect();
        assert!(feasible.len() > 40, "{id}: {} feasible", feasible.len());
        for &i in feasible.iter().step_by(feasible.len() / 20) {
            let p = g.point(i);
            cases.push((id, p));
            // A grid neighbour (the first of +x, +y, +z inside the grid), and a point a
            // random fraction of a step away.
            let c = [i % n[0], (i / n[0]) % n[1], i / (n[0] * n[1])];
            if let Some(a) = (0..3).find(|&a| c[a] + 1 < n[a]) {
                let stride = [1, n[0], n[0] * n[1]][a];
                cases.push((id, g.point(i + stride)));
            }
            let jitter = Vector3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5);
            cases.push((id, p + jitter.component_mul(&step)));
        }
    }
    let a = agreement_at(
        &r,
        &mut FastSolver::new(),
        &mut ReferenceSolver::new(),
        &cases,
        TOL,
    )
    .unwrap();
    println!("{a:?}");
    assert!(a.passed(), "{a:?}");
    assert_eq!(a.cases as usize, cases.len());
    // Both verdicts occur, and most cases are decided outside the boundary band.
    assert!(a.feasible >= 40, "{a:?}");
    assert!(a.agree.saturating_sub(a.feasible) >= 5, "{a:?}");
    assert!(a.boundary * 4 < a.cases, "{a:?}");
    assert!(a.equilibria_checked >= 2 * a.feasible, "{a:?}");
    // The model's check is not vacuous: an equilibrium with one tension or the orientation
    // moved is refused.
    let (id, p) = cases[0];
    let arr = r.arrangement(id).unwrap();
    let s = Setup::new(&r, &arr).unwrap();
    let e = fast.solve(&s, &p, TOL).unwrap().expect("a feasible case");
    assert!(balances(&r, &arr, &p, &e, TOL));
    let mut pulled = e;
    pulled.tensions[6] += 1e-3 * r.tension_max;
    assert!(!balances(&r, &arr, &p, &pulled, TOL));
    let mut turned = e;
    turned.phi.x += 1e-2;
    turned.tilt = turned.phi.norm();
    assert!(!balances(&r, &arr, &p, &turned, TOL));
}

/// The scans' light determinant (`Pose::g_normalised_at`, no pose built) is the pose's own
/// `g_normalised`, bit for bit, on random arrangements, points and orientations (tilts up
/// to 60°), and NaN exactly where there is no pose.
#[test]
fn the_light_determinant_is_the_poses_own() {
    let r = robot();
    let mut rng = Rng::new(11);
    let total = r.arrangements().count();
    let (mut finite, mut none) = (0, 0);
    for _ in 0..40 {
        let arr = r.arrangement(rng.below(total)).unwrap();
        let s = Setup::new(&r, &arr).unwrap();
        for _ in 0..200 {
            let p = r
                .workspace
                .grid
                .point(rng.below(r.workspace.grid.len() as u64) as usize);
            let mut phi = Vector3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5);
            phi *= 1.05 * rng.unit() / phi.norm().max(1e-300);
            let light = Pose::g_normalised_at(&s, &p, &phi);
            match Pose::new(&s, &p, &phi) {
                Some(pose) => {
                    assert_eq!(
                        light.to_bits(),
                        pose.g_normalised().to_bits(),
                        "{} {p:?} {phi:?}",
                        arr.id
                    );
                    finite += 1;
                }
                None => {
                    assert!(light.is_nan());
                    none += 1;
                }
            }
        }
    }
    assert!(finite > 7000, "{finite} poses, {none} without");
}

/// The fast solver skips the branch and bound where a chain of its cubes about a hint is
/// not rejected (`Screen::holds_chain`): sound only if the branch and bound would then
/// indeed prove nothing. On random arrangements, points and hints (in the ball and on its
/// surface), every chain that holds goes with a branch and bound (on a screen with its
/// own certificate pool) that returns `false`; chains do hold, and the branch and bound
/// does prove points, so the check has teeth.
#[test]
fn a_chain_that_holds_means_the_branch_and_bound_proves_nothing() {
    let r = robot();
    let mut rng = Rng::new(23);
    let total = r.arrangements().count();
    let (mut held, mut proved) = (0, 0);
    for _ in 0..16 {
        let arr = r.arrangement(rng.below(total)).unwrap();
        let s = Setup::new(&r, &arr).unwrap();
        let (mut chain, mut bb) = (Screen::new(), Screen::new());
        for i in (0..r.workspace.grid.len()).step_by(5) {
            let p = r.workspace.grid.point(i);
            if bb.rejects_ball(&s, &p, TOL) {
                continue;
            }
            let proves = bb.rejects_cells(&s, &p, TOL, CELL_DEPTH, CELL_BUDGET);
            proved += proves as u32;
            for k in 0..4 {
                let mut h = Vector3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5);
                let radius = if k % 2 == 0 { rng.unit() } else { 1.0 };
                h *= radius * s.tilt_max / h.norm().max(1e-300);
                if chain.holds_chain(&s, &p, TOL, CELL_DEPTH, &h) {
                    held += 1;
                    assert!(
                        !proves,
                        "{} at {p:?}: a chain about {h:?} holds but the branch and bound proves the point",
                        arr.id
                    );
                }
            }
        }
    }
    println!("chains held {held}, points proved {proved}");
    assert!(
        held > 20 && proved > 20,
        "chains held {held}, points proved {proved}"
    );
}
