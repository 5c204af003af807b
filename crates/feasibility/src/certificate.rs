//! Farkas certificates of infeasibility: the one statement of the inequality and its check.
//!
//! The same inequality is evaluated, for speed, by the n = 8 kernel (`fast8::cert_valid8`,
//! with the reuse margins of `split`), its prefilter and the column-separable form
//! [`crate::SplitCert`]. The unit tests of `split` hold them to this statement: the kernel's
//! check is [`Certificate::gap`] at `tol + STRONG·t_max` outside rounding and implies
//! [`Certificate::is_valid`]; the prefilter never rejects what the check accepts; the split
//! form decides as the kernel's check.

use crate::problem::{MAX_CABLES, Problem};
use nalgebra::{Vector3, Vector6};

/// A Farkas certificate of infeasibility (docs/model.md §5).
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
