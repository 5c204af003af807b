//! Equilibrium mode in the search (docs/model.md §9): one arrangement on the grid with a
//! tilt solver of `cablespace-equilibrium`, point by point in the serpentine order of the
//! hybrid walk.

use crate::eval::{Evaluation, Evaluator};
use cablespace_equilibrium::{EquilibriumError, Setup, TiltSolver};
use cablespace_model::Arrangement;
use std::sync::atomic::{AtomicU32, Ordering};

/// A failure of the tilt solver at one grid point: never a verdict.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("grid point {point} ({x}, {y}, {z}): {source}")]
pub struct TiltError {
    /// The grid point index.
    pub point: usize,
    /// Its coordinates.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// The failure.
    pub source: EquilibriumError,
}

/// The setup of `arr`; an unsupported robot is an error at the grid's first point.
pub(crate) fn setup_of(eval: &Evaluator, arr: &Arrangement) -> Result<Setup, TiltError> {
    let g = eval.grid();
    Setup::new(eval.robot(), arr).map_err(|source| TiltError {
        point: 0,
        x: g.min.x,
        y: g.min.y,
        z: g.min.z,
        source,
    })
}

/// θ* at grid point `point` (tolerance in newtons), a failure naming the point.
pub(crate) fn solve_at(
    eval: &Evaluator,
    setup: &Setup,
    solver: &mut dyn TiltSolver,
    point: usize,
) -> Result<Option<cablespace_equilibrium::Equilibrium>, TiltError> {
    let p = eval.grid().point(point);
    solver
        .solve(setup, &p, eval.tol_newtons())
        .map_err(|source| TiltError {
            point,
            x: p.x,
            y: p.y,
            z: p.z,
            source,
        })
}

/// N_S of one arrangement in equilibrium mode and the sum of θ* (degrees) over its feasible
/// points, added in grid order. The points are solved in the serpentine order of the hybrid
/// walk (`block::serpentine`: consecutive points are neighbours, so the solver's hints, its
/// pool and the cube where the last branch and bound stopped, fit the next point more
/// often); each point's answer does not depend on the order. With `threshold`, stops as soon
/// as the arrangement can no longer reach `threshold` feasible points (the same sound
/// pruning as the other modes).
pub fn evaluate_tilt(
    eval: &Evaluator,
    arr: &Arrangement,
    solver: &mut dyn TiltSolver,
    threshold: Option<&AtomicU32>,
) -> Result<(Evaluation, f64), TiltError> {
    let grid = eval.grid();
    let np = grid.len();
    let total = np as u32;
    let setup = setup_of(eval, arr)?;
    let mut n_feasible = 0u32;
    // θ* of each point in grid order (0 where infeasible: adding 0 changes no sum), so that
    // the sum is the one of the grid order whatever the order of the solves.
    let mut tilts = vec![0.0f64; np];
    let sum = |tilts: &[f64]| tilts.iter().fold(0.0, |s, t| s + t);
    for step in 0..np {
        let point = crate::block::serpentine(grid.divisions, np, step);
        if let Some(e) = solve_at(eval, &setup, solver, point)? {
            n_feasible += 1;
            tilts[point] = e.tilt.to_degrees();
        }
        if let Some(th) = threshold {
            let remaining = total - step as u32 - 1;
            if n_feasible + remaining < th.load(Ordering::Relaxed) {
                return Ok((
                    Evaluation {
                        n_feasible,
                        tested: step as u32 + 1,
                        pruned: true,
                    },
                    sum(&tilts),
                ));
            }
        }
    }
    Ok((
        Evaluation {
            n_feasible,
            tested: total,
            pruned: false,
        },
        sum(&tilts),
    ))
}

/// The first columns of a workspace in equilibrium mode (CSV header), before the tensions
/// `ten_<cable>` and `curvature`.
pub const TILT_HEADER: &str = "x,y,z,feasible,margin,tilt_deg,rot_x,rot_y,rot_z";

/// The CSV of a workspace in equilibrium mode: [`TILT_HEADER`], then `ten_<cable>` (N) for
/// every cable in cable order and `curvature` (N·m; `inf` where the pose has no free motion,
/// n_eff ≥ 6). Where no admissible orientation exists within θ_max: `feasible` 0, margin
/// `-inf` and empty fields. Never NaN.
pub fn tilt_workspace_csv(ws: &crate::Workspace, cables: &[String]) -> String {
    use cablespace_output::csv::push_f64;
    let mut s = String::with_capacity(ws.points.len() * 160);
    s.push_str(TILT_HEADER);
    for c in cables {
        s.push_str(",ten_");
        s.push_str(c);
    }
    s.push_str(",curvature\n");
    for (i, p) in ws.points.iter().enumerate() {
        for c in p {
            push_f64(&mut s, *c).expect("finite point");
            s.push(',');
        }
        match ws.equilibria.get(i).copied().flatten() {
            Some(e) => {
                s.push_str("1,");
                push_f64(&mut s, e.margin).expect("finite margin");
                s.push(',');
                push_f64(&mut s, e.tilt.to_degrees()).expect("finite tilt");
                for k in 0..3 {
                    s.push(',');
                    push_f64(&mut s, e.phi[k]).expect("finite rotation");
                }
                for t in &e.tensions[..cables.len()] {
                    s.push(',');
                    push_f64(&mut s, *t).expect("finite tension");
                }
                s.push(',');
                if e.curvature == f64::INFINITY {
                    // n_eff ≥ 6 with M of rank 6: no free motion (docs/model.md §9).
                    s.push_str("inf");
                } else {
                    push_f64(&mut s, e.curvature).expect("finite curvature");
                }
            }
            None => {
                s.push_str("0,-inf,,,,");
                for _ in 0..cables.len() {
                    s.push(',');
                }
                s.push(',');
            }
        }
        s.push('\n');
    }
    s
}

/// One point of a workspace in equilibrium mode as JSON (the CSV's fields; `null` where the
/// CSV is empty, and for an infinite curvature).
pub fn tilt_point_json(
    p: &[f64; 3],
    e: Option<&cablespace_equilibrium::Equilibrium>,
    n: usize,
) -> serde_json::Value {
    match e {
        Some(e) => serde_json::json!({
            "x": p[0], "y": p[1], "z": p[2], "feasible": true, "margin": e.margin,
            "tilt_deg": e.tilt.to_degrees(),
            "rot_x": e.phi[0], "rot_y": e.phi[1], "rot_z": e.phi[2],
            "tensions": &e.tensions[..n],
            "curvature": e.curvature.is_finite().then_some(e.curvature),
        }),
        None => serde_json::json!({
            "x": p[0], "y": p[1], "z": p[2], "feasible": false, "margin": null,
            "tilt_deg": null, "rot_x": null, "rot_y": null, "rot_z": null,
            "tensions": null, "curvature": null,
        }),
    }
}
