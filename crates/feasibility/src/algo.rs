//! The [`Feasibility`] trait, its outcome types and the algorithm registry.

use crate::fast::{FastSeidel, Variant};
use crate::problem::{FeasibilityError, MAX_CABLES, Problem, Tensions, Verdict};
use crate::reference::Reference;
use nalgebra::{Vector3, Vector6};

/// A Farkas certificate of infeasibility (MODEL.md §5, REFERENCES.md "Certificates").
///
/// With `g = W_TPᵀ y + W_SWᵀ λ`, the pose is infeasible (at tolerance `tol`) when
/// `yᵀw − λᵀm_e − (μ + tol·r_d)·|λ|₁ > Σ_j max(g_j (t_min − tol), g_j (t_max + tol))`.
/// In platform mode `λ = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Certificate {
    /// Multipliers of the six plate equations.
    pub y: Vector6<f64>,
    /// Multipliers of the three wrist moments (zero in platform mode).
    pub lambda: Vector3<f64>,
}

impl Certificate {
    /// The certificate's gap `lhs − rhs` at tolerance `tol` (positive: proves infeasibility
    /// of the problem relaxed by `tol`) and a rounding guard for that gap. Cheap: no
    /// factorisation, ~100 flops.
    pub fn gap(&self, p: &Problem, tol: f64) -> (f64, f64) {
        let n = p.n.min(MAX_CABLES);
        let lo = p.t_min - tol;
        let hi = p.t_max + tol;
        let mut lhs = self.y.dot(&p.wrench);
        let mut guard = (self.y.abs().dot(&p.wrench.abs())).abs();
        let band = p.band.as_ref();
        if let Some(b) = band {
            let mu = b.mu + tol * b.r_d;
            let l1 = self.lambda.abs().sum();
            lhs -= self.lambda.dot(&b.offset) + mu * l1;
            guard += self.lambda.abs().dot(&b.offset.abs()) + mu * l1;
        }
        let mut rhs = 0.0;
        for j in 0..n {
            let mut g = 0.0;
            let mut ga = 0.0;
            for i in 0..6 {
                let v = p.w_tp[(i, j)] * self.y[i];
                g += v;
                ga += v.abs();
            }
            if let Some(b) = band {
                for k in 0..3 {
                    let v = b.w_sw[(k, j)] * self.lambda[k];
                    g += v;
                    ga += v.abs();
                }
            }
            rhs += if g > 0.0 { g * hi } else { g * lo };
            guard += ga * hi.abs().max(lo.abs());
        }
        (lhs - rhs, guard * 1e-12)
    }

    /// Whether the certificate proves that the problem relaxed by `tol` is infeasible
    /// (so that s* < −tol), with a margin above floating-point rounding.
    pub fn is_valid(&self, p: &Problem, tol: f64) -> bool {
        let (gap, guard) = self.gap(p, tol);
        gap.is_finite()
            && gap > guard
            && (self.y.iter().chain(self.lambda.iter())).all(|v| v.is_finite())
    }
}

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

    /// The verified Farkas certificate behind the last `false` of [`Feasibility::counts`] or
    /// [`Feasibility::counts_at`], when the algorithm had one (the reuse algorithms: a
    /// certificate that holds with the margins of [`crate::SplitCert`]). The search keeps
    /// them per grid point and checks them against other arrangements column by column.
    fn last_certificate(&self) -> Option<Certificate> {
        None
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

/// One entry of the [`registry`].
#[derive(Clone, Copy, Debug)]
pub struct AlgorithmInfo {
    /// The name `by_name` accepts.
    pub name: &'static str,
    /// One-line description.
    pub description: &'static str,
    /// Constructor of a fresh instance.
    pub make: fn() -> Box<dyn Feasibility>,
}

/// The fastest exact algorithm as measured (`cablespace bench feasibility`): the
/// specialised n = 8 path with certificate reuse (other n take the general `seidel2` path).
pub const DEFAULT_ALGORITHM: &str = "seidel2-reuse";

static REGISTRY: &[AlgorithmInfo] = &[
    AlgorithmInfo {
        name: "reference",
        description: "clarabel interior-point LP of the margin (slow referee)",
        make: || Box::new(Reference::new()),
    },
    AlgorithmInfo {
        name: "seidel",
        description: "full-pivoting elimination + generic Seidel LP in the n-rank free tensions",
        make: || Box::new(FastSeidel::new(Variant::General)),
    },
    AlgorithmInfo {
        name: "seidel2",
        description: "elimination + dedicated 2-D Seidel LP for redundancy 2 (general otherwise)",
        make: || Box::new(FastSeidel::new(Variant::R2)),
    },
    AlgorithmInfo {
        name: "seidel8",
        description: "seidel2 with the specialised n = 8 path (static basis, 2-D LP), no reuse",
        make: || Box::new(FastSeidel::new(Variant::N8)),
    },
    AlgorithmInfo {
        name: "seidel2-reuse",
        description: "seidel8 reusing the previous point's Farkas certificates and free tensions",
        make: || Box::new(FastSeidel::new(Variant::R2Reuse)),
    },
];

/// All algorithms, in registry order.
pub fn registry() -> &'static [AlgorithmInfo] {
    REGISTRY
}

/// A fresh instance of the algorithm called `name`.
pub fn by_name(name: &str) -> Result<Box<dyn Feasibility>, FeasibilityError> {
    REGISTRY
        .iter()
        .find(|a| a.name == name)
        .map(|a| (a.make)())
        .ok_or_else(|| FeasibilityError::UnknownAlgorithm {
            name: name.to_string(),
            known: REGISTRY
                .iter()
                .map(|a| a.name)
                .collect::<Vec<_>>()
                .join(", "),
        })
}

/// Check that `p` is well formed: `1 ≤ n ≤ MAX_CABLES`, finite entries, `0 ≤ t_min < t_max`,
/// band `μ ≥ 0`, `r_d ≥ 0`.
pub fn check_problem(p: &Problem) -> Result<(), FeasibilityError> {
    let bad = |s: String| Err(FeasibilityError::InvalidProblem(s));
    if p.n == 0 || p.n > MAX_CABLES {
        return bad(format!("n = {} is outside 1..={MAX_CABLES}", p.n));
    }
    if !(p.t_min.is_finite() && p.t_max.is_finite()) || p.t_min < 0.0 || p.t_min >= p.t_max {
        return bad(format!(
            "tension bounds [{}, {}] must satisfy 0 ≤ t_min < t_max",
            p.t_min, p.t_max
        ));
    }
    if !p.wrench.iter().all(|v| v.is_finite()) {
        return bad("non-finite wrench".into());
    }
    for j in 0..p.n {
        if !p.w_tp.column(j).iter().all(|v| v.is_finite()) {
            return bad(format!("non-finite entry in column {j} of W_TP"));
        }
    }
    if let Some(b) = &p.band {
        if !(b.mu.is_finite() && b.mu >= 0.0) {
            return bad(format!(
                "moment tolerance μ = {} must be finite and ≥ 0",
                b.mu
            ));
        }
        if !(b.r_d.is_finite() && b.r_d >= 0.0) {
            return bad(format!(
                "drum radius r_d = {} must be finite and ≥ 0",
                b.r_d
            ));
        }
        if !b.offset.iter().all(|v| v.is_finite()) {
            return bad("non-finite external moment".into());
        }
        for j in 0..p.n {
            if !b.w_sw.column(j).iter().all(|v| v.is_finite()) {
                return bad(format!("non-finite entry in column {j} of W_SW"));
            }
        }
    }
    Ok(())
}

/// The sum of `v` over 8 independent lanes (vectorises; the order of additions is fixed).
#[inline]
fn lane_sum(v: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let chunks = v.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..8 {
            acc[k] += c[k];
        }
    }
    let mut s = rest.iter().sum::<f64>();
    for a in acc {
        s += a;
    }
    s
}

/// [`check_problem`] with a fast path: when the sum of all used entries is finite, every
/// entry is finite (a NaN or ∞ makes the sum non-finite), so only the scalar conditions
/// remain; otherwise (including a finite overflow) the full check decides.
#[inline]
pub fn check_problem_fast(p: &Problem) -> Result<(), FeasibilityError> {
    let n = p.n;
    if n == 0 || n > MAX_CABLES {
        return check_problem(p);
    }
    // Finite iff every term is: a sum over independent lanes (a single running sum is a
    // chain of dependent additions, ~100 ns per test on the hot path).
    let d = p.w_tp.as_slice();
    let mut sum = lane_sum(&d[..6 * n]);
    for v in p.wrench.iter() {
        sum += *v;
    }
    let ok_bounds =
        p.t_min.is_finite() && p.t_max.is_finite() && p.t_min >= 0.0 && p.t_min < p.t_max;
    let ok_band = match &p.band {
        None => true,
        Some(b) => {
            sum += lane_sum(&b.w_sw.as_slice()[..3 * n]);
            for v in b.offset.iter() {
                sum += *v;
            }
            b.mu.is_finite() && b.mu >= 0.0 && b.r_d.is_finite() && b.r_d >= 0.0
        }
    };
    if sum.is_finite() && ok_bounds && ok_band {
        Ok(())
    } else {
        check_problem(p)
    }
}

/// Check a tolerance argument: finite and ≥ 0.
pub(crate) fn check_tol(tol: f64) -> Result<(), FeasibilityError> {
    if tol.is_finite() && tol >= 0.0 {
        Ok(())
    } else {
        Err(FeasibilityError::InvalidProblem(format!(
            "tolerance {tol} must be finite and ≥ 0"
        )))
    }
}

/// Run `counts` on a sequence of problems (e.g. a grid, in order) and return how many count.
/// This is the access path benches use; call [`Feasibility::reset`] first for a fresh run.
pub fn count_all(
    alg: &mut dyn Feasibility,
    problems: &[Problem],
    tol: f64,
) -> Result<usize, FeasibilityError> {
    let mut k = 0;
    for p in problems {
        if alg.counts(p, tol)? {
            k += 1;
        }
    }
    Ok(k)
}

/// Check tensions `t` against `p` relaxed by `tol`: bounds and band within `tol` (+ a tiny
/// rounding slack) and the equality residual relative to the problem's scale.
/// Returns `Err(reason)` on failure.
pub fn check_tensions(p: &Problem, t: &Tensions, tol: f64, slack: f64) -> Result<(), String> {
    let n = p.n;
    let lo = p.t_min - tol - slack;
    let hi = p.t_max + tol + slack;
    for i in 0..n {
        if !(t[i] >= lo && t[i] <= hi) {
            return Err(format!("tension t[{i}] = {} outside [{lo}, {hi}]", t[i]));
        }
    }
    let mut scale = p.wrench.amax();
    let mut res = [0.0f64; 6];
    for j in 0..n {
        for i in 0..6 {
            let v = p.w_tp[(i, j)] * t[j];
            res[i] += v;
            scale += v.abs();
        }
    }
    let rmax = (0..6)
        .map(|i| (res[i] - p.wrench[i]).abs())
        .fold(0.0, f64::max);
    if !(rmax <= 1e-9 * scale.max(1e-2 * p.t_max) + slack) {
        return Err(format!("equality residual {rmax:e} (scale {scale:e})"));
    }
    if let Some(b) = &p.band {
        let lim = b.mu + tol * b.r_d + slack;
        for k in 0..3 {
            let mut m = b.offset[k];
            for j in 0..n {
                m += b.w_sw[(k, j)] * t[j];
            }
            if !(m.abs() <= lim) {
                return Err(format!("wrist moment {k} = {m} outside ±{lim}"));
            }
        }
    }
    Ok(())
}
