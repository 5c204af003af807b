//! Tension distribution with the plate held at a fixed orientation (the force-distribution
//! methods of CASPR and WireX users): for a [`Problem`] of `platform` or `hybrid` mode,
//! - **max-margin**: the tensions of the margin LP (maximise s with t_min + s ≤ t ≤
//!   t_max − s and the wrist band shrunk by s·r_d), solved by the clarabel reference;
//! - **min-norm**: the tensions of least 2-norm within the bounds (and the band), a QP solved
//!   by clarabel.
//!
//! Both are verified (equality residual and bounds) before they are returned; `None` means
//! no tension vector within bounds exists (a verdict of the solver, never a failure).

use cablespace_feasibility::{Feasibility, FeasibilityError, Problem, Reference, Tensions};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
    SupportedConeT, ZeroConeT,
};

/// Which distribution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The margin LP's tensions.
    MaxMargin,
    /// The least 2-norm tensions within bounds.
    MinNorm,
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Method, String> {
        match s {
            "max-margin" => Ok(Method::MaxMargin),
            "min-norm" => Ok(Method::MinNorm),
            other => Err(format!(
                "unknown distribution `{other}`: expected `max-margin` or `min-norm`"
            )),
        }
    }
}

/// Checks W t = w (relative 1e-7) and the bounds (1e-7 t_max) of `t`.
fn verified(p: &Problem, t: &Tensions) -> bool {
    let n = p.n;
    let scale = p.t_max.max(p.wrench.norm());
    let mut w = nalgebra::Vector6::zeros();
    for j in 0..n {
        w += p.w_tp.column(j) * t[j];
    }
    let slack = 1e-7 * p.t_max;
    (w - p.wrench).norm() <= 1e-7 * scale
        && t.iter()
            .take(n)
            .all(|&x| x >= p.t_min - slack && x <= p.t_max + slack)
        && p.band.as_ref().is_none_or(|b| {
            let m = b.w_sw.columns(0, n) * t.rows(0, n) + b.offset;
            m.iter().all(|x| x.abs() <= b.mu + slack * b.r_d)
        })
}

/// The tension vector of `method` for `p`, or `None` when none exists within bounds.
pub fn distribute(p: &Problem, method: Method) -> Result<Option<Tensions>, FeasibilityError> {
    match method {
        Method::MaxMargin => {
            let mut r = Reference::new();
            let o = r.solve(p, cablespace_feasibility::DEFAULT_TOL)?;
            Ok(o.tensions.filter(|t| o.verdict.counts() && verified(p, t)))
        }
        Method::MinNorm => min_norm(p),
    }
}

/// min ½|t/t_max|² subject to W t = w, t_min ≤ t ≤ t_max and the band, in the variables
/// x = t/t_max.
fn min_norm(p: &Problem) -> Result<Option<Tensions>, FeasibilityError> {
    let n = p.n;
    let s = p.t_max;
    // Rows: 6 equalities, 2n bounds, 6 band rows.
    let nb = if p.band.is_some() { 6 } else { 0 };
    let m = 6 + 2 * n + nb;
    let mut dense = vec![vec![0.0; n]; m];
    let mut b = vec![0.0; m];
    for i in 0..6 {
        for j in 0..n {
            dense[i][j] = p.w_tp[(i, j)] * s;
        }
        b[i] = p.wrench[i];
    }
    for j in 0..n {
        dense[6 + 2 * j][j] = 1.0;
        b[6 + 2 * j] = 1.0;
        dense[7 + 2 * j][j] = -1.0;
        b[7 + 2 * j] = -p.t_min / s;
    }
    if let Some(band) = &p.band {
        for k in 0..3 {
            for j in 0..n {
                dense[6 + 2 * n + 2 * k][j] = band.w_sw[(k, j)] * s;
                dense[7 + 2 * n + 2 * k][j] = -band.w_sw[(k, j)] * s;
            }
            b[6 + 2 * n + 2 * k] = band.mu - band.offset[k];
            b[7 + 2 * n + 2 * k] = band.mu + band.offset[k];
        }
    }
    let a = CscMatrix::from(&dense);
    let pm = CscMatrix::identity(n);
    let q = vec![0.0; n];
    let cones: Vec<SupportedConeT<f64>> = vec![ZeroConeT(6), NonnegativeConeT(2 * n + nb)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .expect("valid clarabel settings");
    let mut solver = DefaultSolver::new(&pm, &q, &a, &b, &cones, settings).map_err(|e| {
        FeasibilityError::Solver {
            solver: "min-norm",
            status: format!("{e:?}"),
        }
    })?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let mut t = Tensions::zeros();
            for j in 0..n {
                t[j] = solver.solution.x[j] * s;
            }
            if verified(p, &t) {
                Ok(Some(t))
            } else if solver.solution.status == SolverStatus::Solved {
                Err(FeasibilityError::BadSolution {
                    solver: "min-norm",
                    reason: "the QP's tensions fail the residual or bound check".into(),
                })
            } else {
                Err(FeasibilityError::Solver {
                    solver: "min-norm",
                    status: "AlmostSolved, unverified".into(),
                })
            }
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => Ok(None),
        other => Err(FeasibilityError::Solver {
            solver: "min-norm",
            status: format!("{other:?}"),
        }),
    }
}
