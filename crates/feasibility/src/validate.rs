//! Validation of problems, tolerances and tensions.

use crate::problem::{FeasibilityError, MAX_CABLES, Problem, Tensions};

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
