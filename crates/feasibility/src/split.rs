//! Farkas certificates checked column by column.
//!
//! The search meets, at one grid point, thousands of problems that differ only in their
//! cable columns: the wrench, the bounds and the band are those of the pose, the columns
//! those of the arrangement. A certificate `(y, λ)` proves such a problem infeasible when
//! (see [`Certificate`])
//!
//! `yᵀw − λᵀm_e − μ'|λ|₁  >  Σ_j max(g_j lo, g_j hi)`,  `g_j = w_jᵀy + s_jᵀλ`,
//!
//! and the right-hand side is a **sum over the cables of a function of each cable's own
//! column** `(w_j, s_j)`. [`SplitCert`] puts the certificate in that form: a
//! [`SplitCert::term`] per column and a [`SplitCert::bound`], such that
//!
//! `Σ_j term(w_j, s_j) < bound`  ⇔  the certificate holds, with the same safety margins as
//! the reuse check of `seidel-2d-n8-reuse` (the box widened by a further
//! `1e-8·max(t_max, 1)`, the band by as much, and a `1e-12` relative rounding guard), up to
//! the order of the summation.
//!
//! A search tabulates the terms of a few certificates for every (cable, exit) pair of a
//! grid point once, and then checks a certificate against an arrangement with n_c table
//! look-ups and additions, or against a whole subtree of arrangements that share a prefix
//! of exits with one comparison (an upper bound of the remaining terms).

use crate::certificate::Certificate;
use crate::problem::Problem;
use nalgebra::{Vector3, Vector6};

/// Relative width of the band beyond the tolerance in which a reused certificate is not
/// trusted: within it, a full solve (tolerances 1e-10..1e-9·t_max) could answer otherwise,
/// and reuse must never change an answer.
pub(crate) const STRONG: f64 = 1e-8;

/// Relative rounding guard of a certificate check.
pub(crate) const GUARD: f64 = 1e-12;

/// A certificate prepared for the problems of one pose (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SplitCert {
    y: [f64; 6],
    l: [f64; 3],
    ya: [f64; 6],
    la: [f64; 3],
    lo: f64,
    hi: f64,
    strong: f64,
    /// `GUARD · max(|lo|, |hi|)`: the guard's factor on `Σ|y_i||w_ij| + Σ|λ_k||s_kj|`.
    gcol: f64,
    bound: f64,
}

impl SplitCert {
    /// Prepares `c` for the problems that share `p`'s wrench, bounds and band (`p`'s
    /// columns are not read), relaxed by `tol` (a fraction of t_max, as for
    /// [`crate::Feasibility::counts`]). `None` when anything is not finite. In
    /// platform mode (`p.band` is `None`) `λ` is ignored.
    #[inline(always)]
    pub fn new(c: &Certificate, p: &Problem, tol: f64) -> Option<SplitCert> {
        let tol = tol * p.t_max;
        let lo = p.t_min - tol;
        let hi = p.t_max + tol;
        let y: [f64; 6] = c.y.into();
        let strong = STRONG * p.t_max;
        let mut lhs = 0.0;
        let mut guard = 0.0;
        for i in 0..6 {
            lhs += y[i] * p.wrench[i];
            guard += y[i].abs() * p.wrench[i].abs();
        }
        let mut l = [0.0f64; 3];
        if let Some(b) = &p.band {
            l = c.lambda.into();
            let mu = b.mu + tol * b.r_d;
            let l1 = l[0].abs() + l[1].abs() + l[2].abs();
            lhs -= l[0] * b.offset[0] + l[1] * b.offset[1] + l[2] * b.offset[2] + mu * l1;
            guard += l[0].abs() * b.offset[0].abs()
                + l[1].abs() * b.offset[1].abs()
                + l[2].abs() * b.offset[2].abs()
                + mu * l1;
            lhs -= strong * b.r_d * l1;
        }
        let bound = lhs - GUARD * guard;
        let s = SplitCert {
            y,
            l,
            ya: y.map(f64::abs),
            la: l.map(f64::abs),
            lo,
            hi,
            strong,
            gcol: GUARD * hi.abs().max(lo.abs()),
            bound,
        };
        let finite = bound.is_finite()
            && lo.is_finite()
            && hi.is_finite()
            && y.iter().chain(l.iter()).all(|v| v.is_finite());
        finite.then_some(s)
    }

    /// The term of one cable with plate column `w` and wrist column `s` (`s` is zero in
    /// platform mode and for a single cable): `max(g lo, g hi) + strong·|g| + guard`,
    /// `g = wᵀy + sᵀλ`.
    #[inline]
    pub fn term(&self, w: &Vector6<f64>, s: &Vector3<f64>) -> f64 {
        let (gs, gsa) = self.wrist(s);
        let y = &self.y;
        let ya = &self.ya;
        let g = (w[0] * y[0] + w[1] * y[1])
            + (w[2] * y[2] + w[3] * y[3])
            + (w[4] * y[4] + w[5] * y[5])
            + gs;
        let ga = (w[0].abs() * ya[0] + w[1].abs() * ya[1])
            + (w[2].abs() * ya[2] + w[3].abs() * ya[3])
            + (w[4].abs() * ya[4] + w[5].abs() * ya[5])
            + gsa;
        self.finish(g, ga)
    }

    /// The wrist part of a cable's term, `(sᵀλ, |s|ᵀ|λ|)`: the same for every exit of the
    /// cable (callers that compute many columns at once, see [`SplitCert::plate`]).
    #[inline]
    pub fn wrist(&self, s: &Vector3<f64>) -> (f64, f64) {
        (
            s[0] * self.l[0] + s[1] * self.l[1] + s[2] * self.l[2],
            s[0].abs() * self.la[0] + s[1].abs() * self.la[1] + s[2].abs() * self.la[2],
        )
    }

    /// The plate multipliers `y` and their absolute values, for callers that compute
    /// `g = wᵀy + sᵀλ` and `ga = |w|ᵀ|y| + |s|ᵀ|λ|` of many columns at once
    /// ([`SplitCert::finish`] then gives each term).
    #[inline]
    pub fn plate(&self) -> (&[f64; 6], &[f64; 6]) {
        (&self.y, &self.ya)
    }

    /// The term of a column from its `g` and `ga` (see [`SplitCert::plate`]).
    #[inline]
    pub fn finish(&self, g: f64, ga: f64) -> f64 {
        let a = g * self.hi;
        let b = g * self.lo;
        (if a > b { a } else { b }) + self.strong * g.abs() + self.gcol * ga
    }

    /// The bound the sum of the terms must stay below for the certificate to hold.
    #[inline]
    pub fn bound(&self) -> f64 {
        self.bound
    }

    /// Whether the certificate holds for `p` (its columns summed): the reference use of
    /// [`SplitCert::term`], for tests.
    pub fn holds(&self, p: &Problem) -> bool {
        let mut sum = 0.0;
        for j in 0..p.n {
            let w: Vector6<f64> = p.w_tp.column(j).into_owned();
            let s: Vector3<f64> = match &p.band {
                Some(b) => b.w_sw.column(j).into_owned(),
                None => Vector3::zeros(),
            };
            sum += self.term(&w, &s);
        }
        sum < self.bound
    }
}

#[cfg(test)]
mod tests {
    use super::{STRONG, SplitCert};
    use crate::fast8::cert_valid8;
    use crate::problem::DEFAULT_TOL;
    use crate::{Band, Certificate, FastSeidel, Feasibility, MAX_CABLES, Problem, Variant};
    use nalgebra::{SMatrix, Vector3, Vector6};

    use cablespace_model::rng::SplitMix64 as Rng;

    /// A random 8-cable problem: cables from random exits above to random anchors of a
    /// plate (no robot model here: the certificate algebra does not care), a weight, and
    /// in hybrid mode a random wrist map.
    fn random_problem(rng: &mut Rng, band: bool) -> Problem {
        let mut w_tp = SMatrix::<f64, 6, MAX_CABLES>::zeros();
        let mut w_sw = SMatrix::<f64, 3, MAX_CABLES>::zeros();
        let x = Vector3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(0.0, 3.0),
        );
        for j in 0..8 {
            let a = Vector3::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), 3.0);
            let b = Vector3::new(
                rng.range(-0.2, 0.2),
                rng.range(-0.2, 0.2),
                rng.range(-0.05, 0.05),
            );
            let u = (a - x - b).normalize();
            let m = b.cross(&u);
            w_tp.set_column(j, &Vector6::new(u.x, u.y, u.z, m.x, m.y, m.z));
            if j < 6 {
                let s = if j % 2 == 0 { 0.02 } else { -0.02 };
                w_sw.set_column(
                    j,
                    &(Vector3::new(
                        rng.range(-1.0, 1.0),
                        rng.range(-1.0, 1.0),
                        rng.range(-1.0, 1.0),
                    ) * s),
                );
            }
        }
        Problem {
            n: 8,
            w_tp,
            wrench: Vector6::new(
                0.0,
                0.0,
                18.3,
                rng.range(-0.5, 0.5),
                rng.range(-0.5, 0.5),
                0.0,
            ),
            t_min: 1.0,
            t_max: 50.0,
            band: band.then_some(Band {
                w_sw,
                offset: Vector3::zeros(),
                mu: [0.0, 0.01, 0.1][rng.below(3)],
                r_d: 0.02,
            }),
        }
    }

    /// Infeasible random problems with the certificate `seidel-2d-n8-reuse` answered with.
    fn certified_cases(seed: u64, tol: f64, cases: usize) -> Vec<(Problem, Certificate)> {
        let mut rng = Rng::new(seed);
        let mut fast = FastSeidel::new(Variant::R2Reuse);
        let mut out = Vec::new();
        for _ in 0..cases {
            let band = rng.below(2) == 0;
            let p = random_problem(&mut rng, band);
            fast.reset();
            if fast.counts(&p, tol) == Ok(false)
                && let Some(c) = fast.last_certificate()
            {
                out.push((p, c));
            }
        }
        out
    }

    /// The split form decides exactly as the algorithm's own check, on the problem the
    /// certificate came from and on problems with columns of other cases swapped in; and in
    /// platform mode a certificate's λ is ignored by both.
    #[test]
    fn split_form_decides_as_the_reuse_check() {
        let tol = DEFAULT_TOL;
        let cases = certified_cases(3, tol, 20_000);
        let mut rng = Rng::new(9);
        let (mut compared, mut held) = (0u64, 0u64);
        for (p, c) in &cases {
            let mut c = *c;
            if p.band.is_none() {
                // Platform: λ must play no part.
                c.lambda = nalgebra::Vector3::new(3.0, -2.0, 1.0);
            }
            let split = SplitCert::new(&c, p, tol).unwrap();
            for k in 0..5 {
                let q = if k == 0 {
                    *p
                } else {
                    let d = &cases[rng.below(cases.len())].0;
                    p.with_column_of(d, rng.below(8), rng.below(8))
                };
                let a = split.holds(&q);
                assert_eq!(
                    a,
                    cert_valid8(&c, &q, tol * q.t_max),
                    "case {compared}, swap {k}"
                );
                compared += 1;
                held += a as u64;
            }
        }
        println!("{compared} comparisons, {held} certified");
        assert!(compared > 10_000 && held > 1_000, "{compared} {held}");
    }

    /// The n = 8 kernel's check and its prefilter against the one statement of the Farkas
    /// inequality ([`Certificate::gap`]): `cert_valid8` at `tol` is the statement at
    /// `tol + STRONG·t_max` (outside rounding), it implies [`Certificate::is_valid`] at
    /// `tol`, and the prefilter never rejects a certificate the check accepts.
    #[test]
    fn kernel_check_and_prefilter_follow_the_one_statement() {
        let tol = DEFAULT_TOL;
        let cases = certified_cases(5, tol, 20_000);
        let mut rng = Rng::new(11);
        let (mut compared, mut held, mut rejected) = (0u64, 0u64, 0u64);
        for (p, c) in &cases {
            for k in 0..5 {
                let q = if k == 0 {
                    *p
                } else {
                    let d = &cases[rng.below(cases.len())].0;
                    p.with_column_of(d, rng.below(8), rng.below(8))
                };
                let tol_n = tol * q.t_max;
                let kernel = cert_valid8(c, &q, tol_n);
                let (gap, guard) = c.gap(&q, tol_n + STRONG * q.t_max);
                // guard = 1e-12 × the magnitudes: decide outside 1e-6 of them.
                if (gap - guard).abs() > 1e6 * guard {
                    assert_eq!(
                        kernel,
                        gap > guard,
                        "case {compared}: gap {gap}, guard {guard}"
                    );
                    compared += 1;
                }
                if kernel {
                    assert!(c.is_valid(&q, tol_n), "case {compared}");
                    held += 1;
                }
                let pre = crate::fast8::CertPrefilter::new(&q, tol_n);
                if !pre.may_hold(c) {
                    assert!(!kernel, "the prefilter rejected a valid certificate");
                    rejected += 1;
                }
            }
        }
        println!("{compared} compared, {held} held, {rejected} rejected by the prefilter");
        assert!(compared > 10_000 && held > 1_000 && rejected > 1_000);
    }
}
