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
    /// The verdict of a margin `s` with boundary tolerance `tol` (in the margin's unit).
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

/// Default boundary tolerance on the margin s*, as a fraction of t_max: 2e-7, i.e. 1e-5 N
/// for the built-in robot's t_max = 50 N (WireX shrinks its box by 1e-5 N). Every `tol`
/// argument of [`crate::Feasibility`] is such a fraction: the tests are scale-free.
pub const DEFAULT_TOL: f64 = 2e-7;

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

/// The units a [`Problem`] is solved in: a force unit near `t_max` and a length unit near
/// its moment arms, both powers of two (so that changing units is exact in floating point
/// and a problem and its rescaled copy give bit-for-bit the same answers, scaled).
///
/// Every algorithm solves `p` in `p.units()` ([`Problem::units`], [`Problem::in_units`]):
/// tensions by the force unit F, moments by F·L, moment arms (rows 3..6 of W_TP, W_SW, r_d)
/// by L. All their internal thresholds are then relative to `t_max` and to the columns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Units {
    /// F (N): the power of two nearest `t_max`.
    pub force: f64,
    /// L (m): 1 when the largest moment arm is within `[2⁻⁶, 2⁶]`, else the power of two
    /// nearest it (rows of forces and of moments are then of like size for the pivoting).
    pub length: f64,
}

impl Units {
    /// No change of units.
    pub const ONE: Units = Units {
        force: 1.0,
        length: 1.0,
    };

    /// Whether these are the units the problem is given in.
    #[inline]
    pub fn is_one(&self) -> bool {
        self.force == 1.0 && self.length == 1.0
    }

    /// A certificate of the problem in these units, for the problem in its own units
    /// (`y` of the moment rows and `λ` divided by L; the force unit cancels).
    pub fn certificate_back(&self, c: crate::Certificate) -> crate::Certificate {
        let il = 1.0 / self.length;
        let mut y = c.y;
        for i in 3..6 {
            y[i] *= il;
        }
        crate::Certificate {
            y,
            lambda: c.lambda * il,
        }
    }
}

/// The power of two nearest `x` (> 0, finite) in the log scale, exponent within ±1000.
#[inline]
pub fn pow2_near(x: f64) -> f64 {
    if (std::f64::consts::FRAC_1_SQRT_2..std::f64::consts::SQRT_2).contains(&x) {
        return 1.0;
    }
    let e = x.log2().round();
    if !e.is_finite() {
        return 1.0;
    }
    2f64.powi(e.clamp(-1000.0, 1000.0) as i32)
}

/// Moment arms within `[2⁻⁶, 2⁶]` (and zero) keep length unit 1.
const ARM_RANGE: std::ops::RangeInclusive<f64> = 0.015625..=64.0;

/// The length unit of a problem (or robot) whose largest moment arm is `arm`.
#[inline]
pub fn length_unit(arm: f64) -> f64 {
    if arm == 0.0 || ARM_RANGE.contains(&arm) || !arm.is_finite() {
        1.0
    } else {
        pow2_near(arm)
    }
}

impl Problem {
    /// This problem with its column `j` replaced by column `i` of `donor` (plate and, in
    /// hybrid mode, wrist column): the tests' way of moving a certificate to a neighbouring
    /// problem.
    pub fn with_column_of(&self, donor: &Problem, j: usize, i: usize) -> Problem {
        let mut q = *self;
        q.w_tp.set_column(j, &donor.w_tp.column(i).into_owned());
        if let (Some(bq), Some(bd)) = (q.band.as_mut(), donor.band.as_ref()) {
            bq.w_sw.set_column(j, &bd.w_sw.column(i).into_owned());
        }
        q
    }

    /// The units this problem is solved in (see [`Units`]); [`Units::ONE`] for a problem
    /// built in units (the search's problems are). Assumes a checked problem.
    #[inline]
    pub fn units(&self) -> Units {
        // Three independent running maxima (one dependent chain would cost ~25 ns).
        let mut a = [0.0f64; 3];
        let d = self.w_tp.as_slice();
        for j in 0..self.n.min(MAX_CABLES) {
            let c = &d[6 * j + 3..6 * j + 6];
            for k in 0..3 {
                a[k] = a[k].max(c[k].abs());
            }
        }
        Units {
            force: pow2_near(self.t_max),
            length: length_unit(a[0].max(a[1]).max(a[2])),
        }
    }

    /// This problem in units `u`: tensions and forces divided by F, moments by F·L, moment
    /// arms by L. Exact (powers of two) unless an entry under- or overflows.
    pub fn in_units(&self, u: Units) -> Problem {
        let inf = 1.0 / u.force;
        let il = 1.0 / u.length;
        let mut q = *self;
        for j in 0..self.n.min(MAX_CABLES) {
            for i in 3..6 {
                q.w_tp[(i, j)] *= il;
            }
        }
        for i in 0..6 {
            q.wrench[i] *= inf;
        }
        for i in 3..6 {
            q.wrench[i] *= il;
        }
        q.t_min *= inf;
        q.t_max *= inf;
        if let Some(b) = q.band.as_mut() {
            for j in 0..self.n.min(MAX_CABLES) {
                for k in 0..3 {
                    b.w_sw[(k, j)] *= il;
                }
            }
            b.offset *= inf;
            b.offset *= il;
            b.mu *= inf;
            b.mu *= il;
            b.r_d *= il;
        }
        q
    }
}
