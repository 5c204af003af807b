//! The static workspace of one arrangement: verdict and margin at every grid point.

use crate::eval::Evaluator;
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
    /// (zero-length cable, wrench outside the range of W_TP). Never NaN.
    pub margin: Vec<f64>,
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

    /// Number of boundary points (|s*| < tol).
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
    };
    let mut p = *eval.template();
    for i in 0..grid.len() {
        let x = grid.point(i);
        ws.points.push([x.x, x.y, x.z]);
        if eval.fill(&mut p, arr, i) {
            let counts = algo.counts(&p, eval.tol())?;
            let margin = algo.margin(&p)?;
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
