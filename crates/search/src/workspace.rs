//! The static workspace of one arrangement: verdict and margin at every grid point.

use crate::eval::Evaluator;
use crate::tilt::TiltError;
use cablespace_equilibrium::{Equilibrium, TiltSolver};
use cablespace_feasibility::{Feasibility, FeasibilityError};
use cablespace_model::Arrangement;

/// The workspace of one arrangement on the evaluator's grid (docs/model.md §7 index order).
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
    /// Equilibrium mode: `true` at the points answered infeasible on the scan's word alone,
    /// where neither the solver's proofs nor the deeper branch and bound
    /// ([`cablespace_equilibrium::prove_deep`]) exclude every orientation within θ_max; every
    /// other infeasible point is proved. Empty in the other modes.
    pub unproved: Vec<bool>,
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

    /// Equilibrium mode: the number of infeasible points no proof backs ([`Workspace::unproved`]).
    pub fn n_unproved(&self) -> usize {
        self.unproved.iter().filter(|&&u| u).count()
    }

    /// Number of boundary points (|s*| < tol, `tol` in N: [`Evaluator::tol_newtons`]).
    pub fn n_boundary(&self, tol: f64) -> usize {
        self.margin.iter().filter(|m| m.abs() < tol).count()
    }
}

/// Computes the workspace of `arr`: `feasible` from [`Feasibility::counts`] (the same test
/// the search counts with) and `margin` from [`Feasibility::margin`]. A NaN margin is an
/// error ([`FeasibilityError::BadSolution`]), not a verdict.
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
        unproved: Vec::new(),
    };
    let mut p = *eval.template();
    for i in 0..grid.len() {
        let x = grid.point(i);
        ws.points.push([x.x, x.y, x.z]);
        if eval.fill(&mut p, arr, i) {
            let counts = algo.counts(&p, eval.tol())?;
            let margin = algo.margin(&p)? * eval.units().force;
            ws.feasible.push(counts);
            // −∞ is a margin (the equalities have no solution); NaN breaks the contract
            // of `Feasibility::margin` and is reported, never written to a file.
            if margin.is_nan() {
                return Err(FeasibilityError::BadSolution {
                    solver: algo.name(),
                    reason: format!("NaN margin at grid point {i} ({}, {}, {})", x.x, x.y, x.z),
                });
            }
            ws.margin.push(margin);
        } else {
            ws.feasible.push(false);
            ws.margin.push(f64::NEG_INFINITY);
        }
    }
    Ok(ws)
}

/// The workspace of `arr` in equilibrium mode: θ* and its equilibrium at every grid point
/// (the same solver and test the search counts with, the points solved in the search's
/// serpentine order, so that the solver's hints see the same history; stored by index).
/// Then each point the solver answered infeasible without a proof gets the deeper branch
/// and bound ([`cablespace_equilibrium::prove_deep`]): that changes no answer, it only marks
/// the points still unproved ([`Workspace::unproved`]).
pub fn tilt_workspace(
    eval: &Evaluator,
    arr: &Arrangement,
    solver: &mut dyn TiltSolver,
) -> Result<Workspace, TiltError> {
    let grid = eval.grid();
    let setup = crate::tilt::setup_of(eval, arr)?;
    let mut ws = Workspace {
        points: Vec::with_capacity(grid.len()),
        feasible: Vec::with_capacity(grid.len()),
        margin: Vec::with_capacity(grid.len()),
        equilibria: Vec::with_capacity(grid.len()),
        unproved: vec![false; grid.len()],
    };
    let np = grid.len();
    let mut found = vec![None; np];
    for step in 0..np {
        let point = crate::block::serpentine(grid.divisions, np, step);
        let before = solver.stats().unproved;
        found[point] = crate::tilt::solve_at(eval, &setup, solver, point)?;
        ws.unproved[point] = solver.stats().unproved > before;
    }
    let mut screen = cablespace_equilibrium::Screen::new();
    for (point, open) in ws.unproved.iter_mut().enumerate() {
        if *open {
            let p = grid.point(point);
            *open =
                !cablespace_equilibrium::prove_deep(&mut screen, &setup, &p, eval.tol_newtons());
        }
    }
    for (point, found) in found.into_iter().enumerate() {
        let p = grid.point(point);
        ws.points.push([p.x, p.y, p.z]);
        ws.feasible.push(found.is_some());
        ws.margin
            .push(found.map_or(f64::NEG_INFINITY, |e| e.margin));
        ws.equilibria.push(found);
    }
    Ok(ws)
}

#[cfg(test)]
mod tests {
    use super::*;
    use cablespace_feasibility::{
        DEFAULT_ALGORITHM, DEFAULT_TOL, Outcome, Problem, Stats, Verdict, by_name,
    };
    use cablespace_model::Robot;

    /// The default algorithm, except that its margins are NaN.
    struct NanMargin(Box<dyn Feasibility>);

    impl Feasibility for NanMargin {
        fn name(&self) -> &'static str {
            "nan-margin"
        }
        fn verdict(&mut self, p: &Problem, tol: f64) -> Result<Verdict, FeasibilityError> {
            self.0.verdict(p, tol)
        }
        fn margin(&mut self, _: &Problem) -> Result<f64, FeasibilityError> {
            Ok(f64::NAN)
        }
        fn solve(&mut self, p: &Problem, tol: f64) -> Result<Outcome, FeasibilityError> {
            self.0.solve(p, tol)
        }
        fn stats(&self) -> Stats {
            self.0.stats()
        }
    }

    #[test]
    fn a_nan_margin_is_an_error_naming_the_point() {
        let robot = Robot::preset("ls2n-psw")
            .unwrap()
            .with_overrides(&["workspace.divisions=[1, 1, 1]".parse().unwrap()])
            .unwrap();
        let mode = robot.workspace.mode;
        let eval = Evaluator::new(&robot, mode, &robot.workspace.grid, DEFAULT_TOL);
        let arr = robot.arrangement(0).unwrap();
        let ok = workspace(&eval, &arr, by_name(DEFAULT_ALGORITHM).unwrap().as_mut()).unwrap();
        assert!(ok.margin.iter().all(|m| !m.is_nan()));
        let mut nan = NanMargin(by_name(DEFAULT_ALGORITHM).unwrap());
        let e = workspace(&eval, &arr, &mut nan).unwrap_err().to_string();
        assert!(e.contains("NaN margin at grid point 0"), "{e}");
        assert!(e.contains("nan-margin"), "{e}");
    }
}
