//! The static workspace of one arrangement: verdict and margin at every grid point.

use crate::eval::Evaluator;
use crate::tilt::TiltError;
use cablespace_equilibrium::{Equilibrium, Setup, TiltSolver};
use cablespace_feasibility::{Feasibility, FeasibilityError};
use cablespace_model::Arrangement;

/// The workspace of one arrangement on the evaluator's grid (MODEL.md §7 index order).
#[derive(Debug, Clone, PartialEq)]
pub struct Workspace {
    /// Grid points (F0), index order.
    pub points: Vec<[f64; 3]>,
    /// Whether each point counts (s* > −tol).
    pub feasible: Vec<bool>,
    /// The margin s* at each point (N); −∞ where the equalities have no solution
    /// (zero-length cable, wrench outside the range of W_TP). Never NaN. In equilibrium
    /// mode: the tension margin at the equilibrium of least tilt, −∞ where no admissible
    /// orientation exists within θ_max.
    pub margin: Vec<f64>,
    /// Equilibrium mode: the equilibrium of least tilt at each point (`None` where no
    /// admissible orientation exists within θ_max); empty in the other modes.
    pub equilibria: Vec<Option<Equilibrium>>,
}

impl Workspace {
    /// N_S.
    pub fn n_feasible(&self) -> usize {
        self.feasible.iter().filter(|&&f| f).count()
    }

    /// R_S = N_S / number of points.
    pub fn ratio(&self) -> f64 {
        self.n_feasible() as f64 / self.points.len() as f64
    }

    /// Number of boundary points (|s*| < tol, `tol` in N: [`Evaluator::tol_newtons`]).
    pub fn n_boundary(&self, tol: f64) -> usize {
        self.margin.iter().filter(|m| m.abs() < tol).count()
    }
}

/// Computes the workspace of `arr`: `feasible` from [`Feasibility::counts`] (the same test
/// the search counts with) and `margin` from [`Feasibility::margin`].
pub fn workspace(
    eval: &Evaluator,
    arr: &Arrangement,
    algo: &mut dyn Feasibility,
) -> Result<Workspace, FeasibilityError> {
    algo.reset();
    let grid = eval.grid();
    let mut ws = Workspace {
        points: Vec::with_capacity(grid.len()),
        feasible: Vec::with_capacity(grid.len()),
        margin: Vec::with_capacity(grid.len()),
        equilibria: Vec::new(),
    };
    let mut p = *eval.template();
    for i in 0..grid.len() {
        let x = grid.point(i);
        ws.points.push([x.x, x.y, x.z]);
        if eval.fill(&mut p, arr, i) {
            let counts = algo.counts(&p, eval.tol())?;
            let margin = algo.margin(&p)? * eval.units().force;
            ws.feasible.push(counts);
            ws.margin.push(if margin.is_nan() {
                f64::NEG_INFINITY
            } else {
                margin
            });
        } else {
            ws.feasible.push(false);
            ws.margin.push(f64::NEG_INFINITY);
        }
    }
    Ok(ws)
}

/// The workspace of `arr` in equilibrium mode: θ* and its equilibrium at every grid point
/// (the same solver and test the search counts with).
pub fn tilt_workspace(
    eval: &Evaluator,
    arr: &Arrangement,
    solver: &mut dyn TiltSolver,
) -> Result<Workspace, TiltError> {
    let grid = eval.grid();
    let setup = Setup::new(eval.robot(), arr).map_err(|source| TiltError {
        point: 0,
        x: grid.min.x,
        y: grid.min.y,
        z: grid.min.z,
        source,
    })?;
    let mut ws = Workspace {
        points: Vec::with_capacity(grid.len()),
        feasible: Vec::with_capacity(grid.len()),
        margin: Vec::with_capacity(grid.len()),
        equilibria: Vec::with_capacity(grid.len()),
    };
    for point in 0..grid.len() {
        let p = grid.point(point);
        let found = solver
            .solve(&setup, &p, eval.tol_newtons())
            .map_err(|source| TiltError {
                point,
                x: p.x,
                y: p.y,
                z: p.z,
                source,
            })?;
        ws.points.push([p.x, p.y, p.z]);
        ws.feasible.push(found.is_some());
        ws.margin
            .push(found.map_or(f64::NEG_INFINITY, |e| e.margin));
        ws.equilibria.push(found);
    }
    Ok(ws)
}
