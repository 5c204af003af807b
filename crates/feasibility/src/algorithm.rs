//! The [`Feasibility`] trait every algorithm implements, and its outcome types.

use crate::certificate::Certificate;
use crate::problem::{FeasibilityError, Problem, Tensions, Verdict};

/// The full answer of [`Feasibility::solve`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// The three-valued verdict from the margin.
    pub verdict: Verdict,
    /// The margin s* when the algorithm computed it (−∞ when the equalities are inconsistent).
    pub margin: Option<f64>,
    /// Tensions of a feasible point (within the bounds relaxed by the tolerance, band too)
    /// when the point counts.
    pub tensions: Option<Tensions>,
    /// A Farkas certificate for an infeasible point, when available (always verified).
    pub certificate: Option<Certificate>,
}

impl Outcome {
    /// This outcome of a problem solved in units `u`, for the problem in its own units:
    /// margin and tensions times F, the certificate converted back.
    pub fn in_units_back(self, u: crate::Units) -> Outcome {
        if u.is_one() {
            return self;
        }
        Outcome {
            verdict: self.verdict,
            margin: self.margin.map(|s| s * u.force),
            tensions: self.tensions.map(|t| t * u.force),
            certificate: self.certificate.map(|c| u.certificate_back(c)),
        }
    }
}

/// Counters of an algorithm instance (see [`Feasibility::stats`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Number of tests (calls of `counts`, `verdict`, `margin`, `solve`).
    pub tests: u64,
    /// Tests answered by re-using the previous point's feasible basis and tensions.
    pub feasible_hits: u64,
    /// Tests answered by the previous point's Farkas certificate.
    pub infeasible_hits: u64,
    /// Tests answered by a certificate that held before at the same slot
    /// ([`Feasibility::counts_at`]: in the search, for the same arrangement at the previous
    /// grid points).
    pub slot_hits: u64,
    /// Tests that needed a full solve (elimination and LP).
    pub full_solves: u64,
    /// Full solves whose answer failed the check and went to the `reference` solver.
    pub fallbacks: u64,
}

impl std::ops::AddAssign for Stats {
    fn add_assign(&mut self, o: Stats) {
        self.tests += o.tests;
        self.feasible_hits += o.feasible_hits;
        self.infeasible_hits += o.infeasible_hits;
        self.slot_hits += o.slot_hits;
        self.full_solves += o.full_solves;
        self.fallbacks += o.fallbacks;
    }
}

/// The counts since an earlier snapshot `o` of the same counters.
impl std::ops::Sub for Stats {
    type Output = Stats;
    fn sub(self, o: Stats) -> Stats {
        Stats {
            tests: self.tests - o.tests,
            feasible_hits: self.feasible_hits - o.feasible_hits,
            infeasible_hits: self.infeasible_hits - o.infeasible_hits,
            slot_hits: self.slot_hits - o.slot_hits,
            full_solves: self.full_solves - o.full_solves,
            fallbacks: self.fallbacks - o.fallbacks,
        }
    }
}

/// A wrench-feasibility algorithm. Instances keep scratch space and reuse state, so each
/// thread owns its own (`Send`, not `Sync`).
pub trait Feasibility: Send {
    /// The registry name.
    fn name(&self) -> &'static str;

    /// The verdict of `p` at boundary tolerance `tol` (≥ 0, a fraction of `p.t_max`, like
    /// every `tol` of this trait): feasible when s* ≥ tol·t_max, infeasible when
    /// s* ≤ −tol·t_max, boundary in between. Every algorithm solves `p` in its units
    /// ([`crate::Units`]), so its answers do not depend on the units `p` is given in.
    fn verdict(&mut self, p: &Problem, tol: f64) -> Result<Verdict, FeasibilityError>;

    /// Whether the point counts (s* > −tol·t_max): the search's hot path. Fast algorithms
    /// run a single test of the problem relaxed by `δ = tol·t_max` (box
    /// `[t_min − δ, t_max + δ]`, band `μ + δ·r_d`).
    fn counts(&mut self, p: &Problem, tol: f64) -> Result<bool, FeasibilityError> {
        Ok(self.verdict(p, tol)?.counts())
    }

    /// The margin s* (in the unit of `p`'s tensions): the exact LP value, −∞ when the
    /// equalities are inconsistent, never NaN.
    fn margin(&mut self, p: &Problem) -> Result<f64, FeasibilityError>;

    /// Verdict, margin, tensions (for points that count) and a certificate (for infeasible
    /// points, when available).
    fn solve(&mut self, p: &Problem, tol: f64) -> Result<Outcome, FeasibilityError>;

    /// [`Feasibility::counts`] for a problem the caller files under `slot`: problems of one
    /// slot are alike, so an algorithm may keep per-slot state (the last certificates that
    /// held there) across [`Feasibility::reset`]; [`Feasibility::forget`] clears it. The
    /// search's blocks use the arrangement's index in the block (its certificates then
    /// follow it from grid point to grid point); [`crate::FastSeidel`] on one arrangement's
    /// grid in the evaluator uses the grid point. The answer is the same as `counts`
    /// (certificates are verified before they are trusted).
    fn counts_at(&mut self, p: &Problem, tol: f64, slot: usize) -> Result<bool, FeasibilityError> {
        let _ = slot;
        self.counts(p, tol)
    }

    /// [`Feasibility::counts_at`] for a problem its caller has shown valid and in units of
    /// one beforehand — [`crate::check_problem_fast`] passes on it, `p.units()` is one and
    /// `tol` is finite and ≥ 0 — so the per-test check and the choice of units may be
    /// skipped: the search's block walk, whose problems are a checked template with the
    /// columns of a checked table. The same answer as `counts_at`; by default it is
    /// `counts_at`.
    fn counts_at_prepared(
        &mut self,
        p: &Problem,
        tol: f64,
        slot: usize,
    ) -> Result<bool, FeasibilityError> {
        self.counts_at(p, tol, slot)
    }

    /// The verified Farkas certificate behind the last `false` of [`Feasibility::counts`] or
    /// [`Feasibility::counts_at`], when the algorithm had one (the reuse algorithms: a
    /// certificate that holds with the margins of [`crate::SplitCert`]). The search keeps
    /// them per grid point and checks them against other arrangements column by column.
    fn last_certificate(&self) -> Option<Certificate> {
        None
    }

    /// Whether [`Feasibility::last_certificate`] gives certificates: the search then pools
    /// them, and adds its own whole-block ones (`cablespace_search::root_lp`). An algorithm
    /// without (the reference) gets every test.
    fn gives_certificates(&self) -> bool {
        false
    }

    /// Forget the reuse state that follows the grid (called at the start of each
    /// arrangement).
    fn reset(&mut self) {}

    /// Forget everything, per-slot state included (the search calls it at the start of each
    /// block, whose slots are new arrangements).
    fn forget(&mut self) {
        self.reset();
    }

    /// The counters so far.
    fn stats(&self) -> Stats;
}
