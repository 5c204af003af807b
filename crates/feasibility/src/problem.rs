//! The problem, the verdict and the trait every feasibility algorithm implements.

use nalgebra::{SMatrix, SVector, Vector3, Vector6};

/// Largest number of cables a [`Problem`] holds (columns beyond `n` are zero).
pub const MAX_CABLES: usize = 16;

/// Tensions of up to [`MAX_CABLES`] cables (entries beyond `n` are zero).
pub type Tensions = SVector<f64, MAX_CABLES>;

/// The wrist band of hybrid mode: `|(W_SW t + m_e)_k| ≤ μ − s·r_d`, k = x, y, z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Band {
    /// W_SW (3×n, F0), columns beyond `n` zero.
    pub w_sw: SMatrix<f64, 3, MAX_CABLES>,
    /// m_e, the external moment on the sphere in F0.
    pub offset: Vector3<f64>,
    /// μ ≥ 0, the moment tolerance (N m).
    pub mu: f64,
    /// r_d > 0, the drum radius: converts the margin s (N) into a moment (N m).
    pub r_d: f64,
}

/// One wrench-feasibility test: ∃ t ∈ [t_min, t_max]ⁿ with `W_TP t = wrench` (and the band).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Problem {
    /// Number of cables n, 1 ≤ n ≤ [`MAX_CABLES`].
    pub n: usize,
    /// W_TP (6×n, F0): column i is `[u_i ; (R b_i) × u_i]`; columns beyond `n` zero.
    pub w_tp: SMatrix<f64, 6, MAX_CABLES>,
    /// The wrench the cables must produce: `−w_g` (so that `W_TP t + w_g = 0`).
    pub wrench: Vector6<f64>,
    /// Lower tension bound (N), ≥ 0.
    pub t_min: f64,
    /// Upper tension bound (N), > t_min.
    pub t_max: f64,
    /// The wrist band (hybrid mode) or `None` (platform mode).
    pub band: Option<Band>,
}

/// Three-valued verdict from the margin s* (docs/model.md §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Verdict {
    /// s* ≥ tol.
    Feasible,
    /// s* ≤ −tol (including poses where the equalities have no solution at all).
    Infeasible,
    /// |s*| < tol: two correct algorithms may disagree here.
    Boundary,
}

impl Verdict {
    /// The verdict of a margin `s` with boundary tolerance `tol`.
    pub fn from_margin(s: f64, tol: f64) -> Verdict {
        if s >= tol {
            Verdict::Feasible
        } else if s <= -tol {
            Verdict::Infeasible
        } else {
            Verdict::Boundary
        }
    }

    /// Whether the point counts in N_S: feasible within the tolerance (s* > −tol).
    pub fn counts(self) -> bool {
        !matches!(self, Verdict::Infeasible)
    }
}

/// Default boundary tolerance on the margin s*, in newtons (WireX shrinks its box by 1e-5 N).
pub const DEFAULT_TOL: f64 = 1e-5;

/// An error of a feasibility algorithm: never a verdict.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum FeasibilityError {
    /// The solver ended with a status that is neither solved nor primal infeasible.
    #[error("solver {solver} returned status {status}: no verdict")]
    Solver {
        /// Algorithm name.
        solver: &'static str,
        /// The status as the solver prints it.
        status: String,
    },
    /// The solver said "solved" but its solution fails our own check.
    #[error("solver {solver} returned a solution that fails the check: {reason}")]
    BadSolution {
        /// Algorithm name.
        solver: &'static str,
        /// What failed (bound violation, residual).
        reason: String,
    },
    /// The problem itself is malformed (n out of range, t_min ≥ t_max, NaN entries…).
    #[error("invalid feasibility problem: {0}")]
    InvalidProblem(String),
    /// No algorithm of that name.
    #[error("unknown algorithm `{name}` (known: {known})")]
    UnknownAlgorithm {
        /// The name asked for.
        name: String,
        /// The registry's names, comma-separated.
        known: String,
    },
}
