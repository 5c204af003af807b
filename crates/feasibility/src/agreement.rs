//! Agreement of algorithms with `reference`, and the one definition of "passed".
//!
//! A [`Referee`] runs every algorithm and the reference on the [`Case`]s it is given (the
//! cases of a robot come from `cablespace_search::cases`, built by `cablespace-model`) and
//! counts, per algorithm, the cases it agrees on, disagrees on, and those within the
//! boundary band where two exact algorithms may differ. An algorithm has *passed*
//! ([`AlgorithmReport::passed`]) when it has no disagreement, no error, no invalid
//! tensions and no invalid certificate; a run has passed ([`AgreementReport::passed`])
//! when every algorithm has and the reference gave a verdict on every case.

use crate::algorithm::{Feasibility, Stats};
use crate::problem::{FeasibilityError, Problem, Verdict};
use crate::registry::by_name;
use crate::validate::check_tensions;

/// Margins below `−DEEP · t_max` are compared by sign only (see [`Referee::check`]). It was
/// 10⁶ until a random robot (tests/random_robots.proptest-regressions) gave a degenerate W
/// where the fast algorithms found the equalities inconsistent (−∞) and clarabel a margin of
/// −8.2·10⁴ t_max: at tensions that far beyond their bounds whether the equalities hold at
/// all is decided by rounding, and both answers say infeasible (verdicts are still
/// compared, at every depth).
pub const DEEP: f64 = 1e4;

/// The kinds of cases.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CaseKind {
    /// A point of a short random walk (consecutive points of one arrangement).
    Walk,
    /// Bisected to |s*| ≈ tol·t_max between a feasible and an infeasible point.
    NearBoundary,
    /// Identical columns, a zero column, rank-deficient W, nearly parallel cables, fewer
    /// cables.
    Degenerate,
}

/// One case.
#[derive(Clone, Debug)]
pub struct Case {
    /// The problem.
    pub problem: Problem,
    /// Its kind.
    pub kind: CaseKind,
    /// True for the first case of a sequence (the referee resets reuse state there).
    pub starts_sequence: bool,
}

/// Per-algorithm counts of a run.
#[derive(Clone, Debug, Default)]
pub struct AlgorithmReport {
    /// Algorithm name.
    pub name: String,
    /// Cases where `counts`, `verdict` and `margin` agree with the reference.
    pub agree: u64,
    /// Cases where one of them contradicts the reference outside the boundary band.
    pub disagree: u64,
    /// Cases within the boundary band (no contradiction counted there).
    pub boundary: u64,
    /// Errors returned, and NaN margins (a contract violation).
    pub errors: u64,
    /// Tensions of `solve` that fail [`check_tensions`].
    pub invalid_tensions: u64,
    /// Certificates of `solve` that fail [`crate::Certificate::is_valid`].
    pub invalid_certificates: u64,
    /// Of the disagreements, those of the margin alone (beyond 1e-6 relative; margins
    /// below −[`DEEP`]·t_max, −∞ included, by sign only).
    pub margin_mismatches: u64,
    /// Certificates returned by `solve` (and checked).
    pub certificates: u64,
    /// The algorithm's counters.
    pub stats: Stats,
    /// A few descriptions of failures.
    pub examples: Vec<String>,
}

impl AlgorithmReport {
    /// The failures: disagreements, errors, invalid tensions, invalid certificates.
    pub fn failures(&self) -> u64 {
        self.disagree + self.errors + self.invalid_tensions + self.invalid_certificates
    }

    /// No failure at all.
    pub fn passed(&self) -> bool {
        self.failures() == 0
    }
}

/// The counts of a run.
#[derive(Clone, Debug, Default)]
pub struct AgreementReport {
    /// Cases checked.
    pub cases: u64,
    /// Cases the reference gave no verdict on (they count as failures of the run).
    pub reference_errors: u64,
    /// Reference verdicts: feasible, infeasible, boundary.
    pub reference_verdicts: [u64; 3],
    /// Cases per kind: walk, near-boundary, degenerate.
    pub kinds: [u64; 3],
    /// One report per algorithm.
    pub algorithms: Vec<AlgorithmReport>,
}

impl AgreementReport {
    /// Every algorithm passed and the reference decided every case.
    pub fn passed(&self) -> bool {
        self.reference_errors == 0 && self.algorithms.iter().all(AlgorithmReport::passed)
    }

    /// Adds the counts of `other` (a run of the same algorithms on other cases); keeps at
    /// most 5 examples per algorithm.
    pub fn absorb(&mut self, other: &AgreementReport) {
        self.cases += other.cases;
        self.reference_errors += other.reference_errors;
        for k in 0..3 {
            self.reference_verdicts[k] += other.reference_verdicts[k];
            self.kinds[k] += other.kinds[k];
        }
        for (a, b) in self.algorithms.iter_mut().zip(&other.algorithms) {
            a.agree += b.agree;
            a.disagree += b.disagree;
            a.boundary += b.boundary;
            a.errors += b.errors;
            a.invalid_tensions += b.invalid_tensions;
            a.invalid_certificates += b.invalid_certificates;
            a.margin_mismatches += b.margin_mismatches;
            a.certificates += b.certificates;
            a.stats += b.stats;
            let room = 5usize.saturating_sub(a.examples.len());
            a.examples.extend(b.examples.iter().take(room).cloned());
        }
    }
}

impl std::fmt::Display for AgreementReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "{} cases (walk {}, near-boundary {}, degenerate {}), reference: {} feasible, {} infeasible, {} boundary, {} errors",
            self.cases,
            self.kinds[0],
            self.kinds[1],
            self.kinds[2],
            self.reference_verdicts[0],
            self.reference_verdicts[1],
            self.reference_verdicts[2],
            self.reference_errors
        )?;
        for a in &self.algorithms {
            writeln!(
                f,
                "  {:<16} {} agree {} disagree {} boundary {} errors {} invalid tensions {} invalid certificates ({} margin mismatches, {} certificates checked, {} fallbacks)",
                a.name,
                a.agree,
                a.disagree,
                a.boundary,
                a.errors,
                a.invalid_tensions,
                a.invalid_certificates,
                a.margin_mismatches,
                a.certificates,
                a.stats.fallbacks
            )?;
            for e in &a.examples {
                writeln!(f, "    {e}")?;
            }
        }
        Ok(())
    }
}

/// Runs algorithms against the reference, case by case (see the module docs).
pub struct Referee {
    algs: Vec<Box<dyn Feasibility>>,
    reference: Box<dyn Feasibility>,
    tol: f64,
    report: AgreementReport,
}

impl Referee {
    /// A referee for `algorithms` (registry names; empty: all but `reference`) at boundary
    /// tolerance `tol` (a fraction of t_max).
    pub fn new(algorithms: &[&str], tol: f64) -> Result<Referee, FeasibilityError> {
        let names: Vec<&str> = if algorithms.is_empty() {
            crate::registry()
                .iter()
                .map(|a| a.name)
                .filter(|n| *n != "reference")
                .collect()
        } else {
            algorithms.to_vec()
        };
        Ok(Referee {
            algs: names.iter().map(|n| by_name(n)).collect::<Result<_, _>>()?,
            reference: by_name("reference")?,
            tol,
            report: AgreementReport {
                algorithms: names
                    .iter()
                    .map(|n| AlgorithmReport {
                        name: n.to_string(),
                        ..Default::default()
                    })
                    .collect(),
                ..Default::default()
            },
        })
    }

    /// Checks every algorithm on `case`: `counts` (on the sequence, reset at its start),
    /// `verdict`, `margin` and `solve` (tensions and certificate checked).
    pub fn check(&mut self, case: &Case) {
        let p = &case.problem;
        let tol = self.tol;
        let rep = &mut self.report;
        rep.cases += 1;
        rep.kinds[case.kind as usize] += 1;
        if case.starts_sequence {
            for a in self.algs.iter_mut() {
                a.reset();
            }
        }
        let s_ref = match self.reference.margin(p) {
            Ok(s) => s,
            Err(e) => {
                rep.reference_errors += 1;
                if let Some(r) = rep.algorithms.first_mut()
                    && r.examples.len() < 5
                {
                    r.examples.push(format!("reference: {e} ({p:?})"));
                }
                // Keep the sequences intact.
                for a in self.algs.iter_mut() {
                    let _ = a.counts(p, tol);
                }
                return;
            }
        };
        // Absolute tolerance, and the reference's own accuracy.
        let delta = tol * p.t_max;
        // (An infinite margin — no tensions at all balance the plate — is decided: its zone
        // is the absolute part alone, or every comparison with it would be skipped.)
        let zone = if s_ref.is_finite() {
            1e-6 * s_ref.abs()
        } else {
            0.0
        } + 1e-8 * p.t_max;
        let v_ref = Verdict::from_margin(s_ref, delta);
        rep.reference_verdicts[match v_ref {
            Verdict::Feasible => 0,
            Verdict::Infeasible => 1,
            Verdict::Boundary => 2,
        }] += 1;
        // `counts` is the test of the problem relaxed by delta: decided by the reference
        // away from s* = −delta.
        let decided = s_ref > -0.5 * delta + zone || s_ref < -1.5 * delta - zone;
        for (a, r) in self.algs.iter_mut().zip(rep.algorithms.iter_mut()) {
            let fail = |r: &mut AlgorithmReport, what: String| {
                if r.examples.len() < 5 {
                    r.examples.push(format!(
                        "{what} (s_ref = {s_ref:e}, t_max {}, kind {:?}, n {}, band {})",
                        p.t_max,
                        case.kind,
                        p.n,
                        p.band.is_some()
                    ));
                }
            };
            let mut wrong = false;
            let mut errors = 0;
            match a.counts(p, tol) {
                Ok(c) => {
                    if decided && c != (s_ref > -delta) {
                        wrong = true;
                        fail(r, format!("counts = {c}"));
                    }
                }
                Err(e) => {
                    errors += 1;
                    fail(r, format!("counts error {e}"));
                }
            }
            match a.verdict(p, tol) {
                Ok(v) => {
                    let clear = s_ref.abs() > 2.0 * delta + zone;
                    if (clear && v != v_ref)
                        || matches!(
                            (v, v_ref),
                            (Verdict::Feasible, Verdict::Infeasible)
                                | (Verdict::Infeasible, Verdict::Feasible)
                        )
                    {
                        wrong = true;
                        fail(r, format!("verdict {v:?} vs {v_ref:?}"));
                    }
                }
                Err(e) => {
                    errors += 1;
                    fail(r, format!("verdict error {e}"));
                }
            }
            match a.margin(p) {
                Ok(s) if s.is_nan() => {
                    errors += 1;
                    fail(r, "margin NaN".into());
                }
                Ok(s) => {
                    // Below −DEEP·t_max (−∞ included) margins are compared by sign only: the
                    // equalities then need tensions so far beyond t_max that whether they
                    // are consistent at all is decided by rounding (the reference found
                    // −1e9·t_max where the exact answer is −∞).
                    let deep = |x: f64| x < -DEEP * p.t_max;
                    if !(deep(s) && deep(s_ref))
                        && (s.is_finite() != s_ref.is_finite()
                            || (s.is_finite()
                                && (s - s_ref).abs() > 1e-6 * s_ref.abs().max(p.t_max)))
                    {
                        wrong = true;
                        r.margin_mismatches += 1;
                        fail(r, format!("margin {s:e}"));
                    }
                }
                Err(e) => {
                    errors += 1;
                    fail(r, format!("margin error {e}"));
                }
            }
            match a.solve(p, tol) {
                Ok(o) => {
                    if o.margin.is_some_and(f64::is_nan) {
                        errors += 1;
                        fail(r, "solve: margin NaN".into());
                    }
                    if let Some(t) = &o.tensions
                        && let Err(e) = check_tensions(p, t, delta, 1e-6 * p.t_max)
                    {
                        r.invalid_tensions += 1;
                        fail(r, format!("bad tensions: {e}"));
                    }
                    if o.verdict.counts() && o.tensions.is_none() {
                        r.invalid_tensions += 1;
                        fail(r, "counting point without tensions".into());
                    }
                    if let Some(c) = &o.certificate {
                        r.certificates += 1;
                        if !c.is_valid(p, delta) {
                            r.invalid_certificates += 1;
                            fail(r, "bad certificate".into());
                        }
                    }
                }
                Err(e) => {
                    errors += 1;
                    fail(r, format!("solve error {e}"));
                }
            }
            r.errors += errors;
            if wrong {
                r.disagree += 1;
            } else if !decided {
                r.boundary += 1;
            } else if errors == 0 {
                r.agree += 1;
            }
        }
    }

    /// The counts so far (with the algorithms' counters).
    pub fn report(&self) -> AgreementReport {
        let mut rep = self.report.clone();
        for (a, r) in self.algs.iter().zip(rep.algorithms.iter_mut()) {
            r.stats = a.stats();
        }
        rep
    }
}
