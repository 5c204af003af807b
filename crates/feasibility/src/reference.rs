//! The `reference` algorithm: the margin LP solved by clarabel (interior point).

use crate::algorithm::{Feasibility, Outcome, Stats};
use crate::certificate::Certificate;
use crate::problem::{FeasibilityError, Problem, Tensions, Verdict};
use crate::validate::{check_problem, check_tensions, check_tol};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT,
    SolverStatus, SupportedConeT, ZeroConeT,
};
use nalgebra::{Vector3, Vector6};

const NAME: &str = "reference";

/// The clarabel LP: variables `(t, s)`, maximise `s` subject to `W_TP t = w` (zero cone),
/// `t_i − s ≥ t_min`, `t_i + s ≤ t_max` and, in hybrid mode, `±(W_SW t + m_e)_k + r_d s ≤ μ`
/// (non-negative cone). Status `Solved` gives the margin, `PrimalInfeasible` means the
/// equalities are inconsistent (margin −∞); every other status is an error.
pub struct Reference {
    settings: DefaultSettings<f64>,
    stats: Stats,
    // Scratch buffers reused between calls (clarabel copies its inputs).
    colptr: Vec<usize>,
    rowval: Vec<usize>,
    nzval: Vec<f64>,
    b: Vec<f64>,
    q: Vec<f64>,
}

impl Default for Reference {
    fn default() -> Self {
        Self::new()
    }
}

/// The result of one clarabel solve.
pub(crate) struct RefSolution {
    pub margin: f64,
    pub t: Option<Tensions>,
    /// Multipliers (y, λ) of the equalities when primal infeasible (a certificate of
    /// inconsistency of the equalities), if they verify.
    pub cert: Option<Certificate>,
}

/// The settings of the first attempt, then of the retries. Clarabel can stall a hair above
/// its default gap tolerance (1e-8) on deeply infeasible poses and stop with
/// `AlmostSolved`; the retries ask for a 1e-7 duality gap (far below the 1e-5 N boundary
/// tolerance, and the solution is checked by us anyway), more iterations and, last,
/// no equilibration.
fn retry_settings(base: &DefaultSettings<f64>) -> [DefaultSettings<f64>; 5] {
    let mut second = base.clone();
    second.max_iter = 400;
    second.tol_gap_abs = 1e-7;
    second.tol_gap_rel = 1e-7;
    second.equilibrate_max_iter = 50;
    let mut third = second.clone();
    third.equilibrate_enable = false;
    third.tol_feas = 1e-7;
    // Shorter steps, more refinement, less regularisation: slower, steadier.
    let mut fourth = second.clone();
    fourth.max_iter = 1000;
    fourth.max_step_fraction = 0.9;
    fourth.iterative_refinement_max_iter = 50;
    fourth.iterative_refinement_reltol = 1e-15;
    fourth.iterative_refinement_abstol = 1e-15;
    fourth.static_regularization_constant = 1e-10;
    let mut fifth = fourth.clone();
    fifth.max_step_fraction = 0.7;
    fifth.presolve_enable = false;
    fifth.equilibrate_enable = false;
    [base.clone(), second, third, fourth, fifth]
}

impl Reference {
    /// A new instance (verbose output off).
    pub fn new() -> Self {
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .build()
            .expect("valid clarabel settings");
        Reference {
            settings,
            stats: Stats::default(),
            colptr: Vec::new(),
            rowval: Vec::new(),
            nzval: Vec::new(),
            b: Vec::new(),
            q: Vec::new(),
        }
    }

    /// Solve the margin LP of `p` (assumed checked, and in its units: [`Problem::units`]).
    /// When clarabel gives no verdict even after its retries (it happened on deeply
    /// infeasible poses, where tensions far beyond t_max are needed: ~3 in 100,000 cases),
    /// the same LP is solved again in force units 2¹⁰ times larger, then smaller, and the
    /// answer converted back: a verdict for every valid config.
    pub(crate) fn solve_lp(&mut self, p: &Problem) -> Result<RefSolution, FeasibilityError> {
        let first = self.solve_lp_once(p);
        if !matches!(first, Err(FeasibilityError::Solver { .. })) {
            return first;
        }
        for force in [1024.0, 1.0 / 1024.0] {
            let u = crate::Units { force, length: 1.0 };
            if let Ok(r) = self.solve_lp_once(&p.in_units(u)) {
                return Ok(RefSolution {
                    margin: r.margin * force,
                    t: r.t.map(|t| t * force),
                    cert: r.cert,
                });
            }
        }
        first
    }

    /// One attempt (with clarabel's own retries) at the margin LP of `p`.
    fn solve_lp_once(&mut self, p: &Problem) -> Result<RefSolution, FeasibilityError> {
        let n = p.n;
        let nv = n + 1;
        let nb = if p.band.is_some() { 6 } else { 0 };
        let m = 6 + 2 * n + nb;
        // Dense CSC of A (m × nv), column by column.
        self.colptr.clear();
        self.rowval.clear();
        self.nzval.clear();
        self.colptr.push(0);
        for j in 0..n {
            for i in 0..6 {
                self.rowval.push(i);
                self.nzval.push(p.w_tp[(i, j)]);
            }
            // −t_j + s ≤ −t_min (row 6 + 2j), t_j + s ≤ t_max (row 7 + 2j)
            self.rowval.push(6 + 2 * j);
            self.nzval.push(-1.0);
            self.rowval.push(7 + 2 * j);
            self.nzval.push(1.0);
            if let Some(b) = &p.band {
                for k in 0..3 {
                    self.rowval.push(6 + 2 * n + 2 * k);
                    self.nzval.push(b.w_sw[(k, j)]);
                    self.rowval.push(7 + 2 * n + 2 * k);
                    self.nzval.push(-b.w_sw[(k, j)]);
                }
            }
            self.colptr.push(self.rowval.len());
        }
        // Column of s.
        for j in 0..n {
            self.rowval.push(6 + 2 * j);
            self.nzval.push(1.0);
            self.rowval.push(7 + 2 * j);
            self.nzval.push(1.0);
        }
        if let Some(b) = &p.band {
            for k in 0..6 {
                self.rowval.push(6 + 2 * n + k);
                self.nzval.push(b.r_d);
            }
        }
        self.colptr.push(self.rowval.len());
        self.b.clear();
        self.b.extend(p.wrench.iter());
        for _ in 0..n {
            self.b.push(-p.t_min);
            self.b.push(p.t_max);
        }
        if let Some(b) = &p.band {
            for k in 0..3 {
                self.b.push(b.mu - b.offset[k]);
                self.b.push(b.mu + b.offset[k]);
            }
        }
        self.q.clear();
        self.q.resize(nv, 0.0);
        self.q[n] = -1.0;
        let a = CscMatrix::new(
            m,
            nv,
            self.colptr.clone(),
            self.rowval.clone(),
            self.nzval.clone(),
        );
        let pm = CscMatrix::<f64>::zeros((nv, nv));
        let cones: [SupportedConeT<f64>; 2] = [ZeroConeT(6), NonnegativeConeT(m - 6)];
        // Clarabel sometimes stops at `AlmostSolved` (or runs out of progress) on deeply
        // infeasible, badly scaled poses; retry with stronger settings before giving up.
        // Only `Solved` and `PrimalInfeasible` are ever turned into a verdict.
        let mut solver = None;
        for settings in retry_settings(&self.settings) {
            let mut s =
                DefaultSolver::new(&pm, &self.q, &a, &self.b, &cones, settings).map_err(|e| {
                    FeasibilityError::Solver {
                        solver: NAME,
                        status: format!("setup error: {e}"),
                    }
                })?;
            s.solve();
            let done = matches!(
                s.solution.status,
                SolverStatus::Solved | SolverStatus::PrimalInfeasible
            );
            solver = Some(s);
            if done {
                break;
            }
        }
        let solver = solver.expect("at least one attempt");
        let sol = &solver.solution;
        match sol.status {
            SolverStatus::Solved => {
                let s = sol.x[n];
                let mut t = Tensions::zeros();
                for j in 0..n {
                    t[j] = sol.x[j];
                }
                if !s.is_finite() {
                    return Err(FeasibilityError::BadSolution {
                        solver: NAME,
                        reason: format!("non-finite margin {s}"),
                    });
                }
                // Our own check: t within [t_min + s, t_max − s] up to 1e-6, band, residual.
                let scale = p.t_max.max(s.abs());
                let slack = 1e-6 * scale;
                let mut shifted = *p;
                shifted.t_min = p.t_min + s;
                shifted.t_max = p.t_max - s;
                if let Some(b) = shifted.band.as_mut() {
                    b.mu -= s * b.r_d;
                }
                // check_tensions with tol = 0 and the equality tolerance loosened.
                check_loose(&shifted, &t, slack).map_err(|reason| {
                    FeasibilityError::BadSolution {
                        solver: NAME,
                        reason,
                    }
                })?;
                Ok(RefSolution {
                    margin: s,
                    t: Some(t),
                    cert: None,
                })
            }
            SolverStatus::PrimalInfeasible => {
                // Inconsistent equalities: y = −z[0..6] is a Farkas vector (W_TPᵀ y ≈ 0,
                // yᵀ w > 0) when the band cannot help; keep it only if it verifies.
                let mut y = Vector6::zeros();
                for i in 0..6 {
                    y[i] = -sol.z[i];
                }
                let mut lam = Vector3::zeros();
                if p.band.is_some() {
                    for k in 0..3 {
                        lam[k] = sol.z[6 + 2 * n + 2 * k + 1] - sol.z[6 + 2 * n + 2 * k];
                    }
                }
                let cert = [
                    Certificate { y, lambda: lam },
                    Certificate {
                        y: -y,
                        lambda: -lam,
                    },
                ]
                .into_iter()
                .find(|c| c.is_valid(p, 0.0));
                Ok(RefSolution {
                    margin: f64::NEG_INFINITY,
                    t: None,
                    cert,
                })
            }
            other => Err(FeasibilityError::Solver {
                solver: NAME,
                status: format!("{other:?}"),
            }),
        }
    }

    fn outcome(&mut self, p: &Problem, tol: f64) -> Result<Outcome, FeasibilityError> {
        check_problem(p)?;
        check_tol(tol)?;
        self.stats.tests += 1;
        self.stats.full_solves += 1;
        let u = p.units();
        let q = p.in_units(u);
        let r = self.solve_lp(&q)?;
        let verdict = Verdict::from_margin(r.margin, tol * q.t_max);
        let o = Outcome {
            verdict,
            margin: Some(r.margin),
            tensions: if verdict.counts() { r.t } else { None },
            certificate: if verdict == Verdict::Infeasible {
                r.cert
            } else {
                None
            },
        };
        Ok(o.in_units_back(u))
    }
}

fn check_loose(p: &Problem, t: &Tensions, slack: f64) -> Result<(), String> {
    // Bounds and band with `slack`; residual relative 1e-6.
    check_tensions(p, t, 0.0, slack).or_else(|e| {
        if e.starts_with("equality residual") {
            let mut scale = p.wrench.amax();
            let mut rmax: f64 = 0.0;
            for i in 0..6 {
                let mut r = -p.wrench[i];
                for j in 0..p.n {
                    r += p.w_tp[(i, j)] * t[j];
                    scale += (p.w_tp[(i, j)] * t[j]).abs();
                }
                rmax = rmax.max(r.abs());
            }
            if rmax <= 1e-6 * scale.max(1e-2 * p.t_max) {
                Ok(())
            } else {
                Err(e)
            }
        } else {
            Err(e)
        }
    })
}

impl Feasibility for Reference {
    fn name(&self) -> &'static str {
        NAME
    }

    fn verdict(&mut self, p: &Problem, tol: f64) -> Result<Verdict, FeasibilityError> {
        Ok(self.outcome(p, tol)?.verdict)
    }

    fn margin(&mut self, p: &Problem) -> Result<f64, FeasibilityError> {
        check_problem(p)?;
        self.stats.tests += 1;
        self.stats.full_solves += 1;
        let u = p.units();
        Ok(self.solve_lp(&p.in_units(u))?.margin * u.force)
    }

    fn solve(&mut self, p: &Problem, tol: f64) -> Result<Outcome, FeasibilityError> {
        self.outcome(p, tol)
    }

    fn stats(&self) -> Stats {
        self.stats
    }
}
