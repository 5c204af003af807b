//! The specialised path for `n = 8` cables with a rank-6 `W_TP` (redundancy 2), on
//! fixed-size arrays with compile-time loop bounds.
//!
//! Pipeline of one relaxed test (box `[t_min − tol, t_max + tol]`, band `μ + tol·r_d`):
//! 1. Elimination of `[W_TP | w]` with columns 0..5 as the basis and partial (row) pivoting
//!    ([`eliminate_static`]); a pivot below [`PIV_TOL`]`·max|W|` (rank deficiency, parallel
//!    or zero columns, a near-singular first six) hands over to the full-pivoting
//!    elimination, and a rank below 6 or an ill-conditioned basis to the general path.
//! 2. The 2-D Seidel LP in the two free tensions `z` over ≤ 18 half-planes (12 box rows of
//!    the basic cables, 6 band rows), starting from the previous point's `z` when the free
//!    columns are the same (any start is exact: see [`seidel2_ids`]).
//! 3. A feasible `z` is verified (tensions recomputed: bounds, band, equality residual). An
//!    infeasible answer names the ≤ 3 half-planes it found contradictory; their non-negative
//!    combination is a t-space row `h = W_TPᵀ y` (solved on the basic columns), which gives
//!    a Farkas certificate `(y, λ)` that is verified before it is stored for reuse.
//!
//! [`cert_valid8`] checks a stored certificate at a new point in ~70 flops and no
//! factorisation.

use crate::certificate::Certificate;
use crate::elim::{Elim, eliminate, solve_dense};
use crate::problem::Problem;
use crate::split::{GUARD, STRONG};
use nalgebra::{Vector3, Vector6};

/// The number of cables of the specialised path.
pub(crate) const N8: usize = 8;
/// Relative pivot (of `max|W_TP|`) below which the static basis 0..5 is rejected.
pub(crate) const PIV_TOL: f64 = 1e-4;

/// `t_B[k] = x[k] − y[k]·z` for the basic cables `basic`, `z = t[free]`.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Elim8 {
    pub basic: [usize; 6],
    pub free: [usize; 2],
    pub x: [f64; 6],
    pub y: [[f64; 2]; 6],
    /// The Gauss–Jordan steps of the static path (`gj` true): step `k` pivoted on row
    /// `prow[k]` with multipliers `mult[k]` (zero at the pivot row) and `inv[k]` = 1/pivot.
    /// `W_B⁻ᵀ h` is then 36 flops ([`Elim8::solve_transposed`]).
    pub gj: bool,
    pub prow: [usize; 6],
    pub mult: [[f64; 6]; 6],
    pub inv: [f64; 6],
}

impl Elim8 {
    /// `y` with `W_Bᵀ y = h_B` (`h_B[k]` for basic column `basic[k]`), from the recorded
    /// Gauss–Jordan steps: `W_B⁻¹ = Pᵀ E₆⋯E₁`, so `y = E₁ᵀ⋯E₆ᵀ (P h_B)` and each `E_kᵀ`
    /// changes only entry `prow[k]`.
    #[inline(always)]
    pub(crate) fn solve_transposed(&self, hb: &[f64; 6]) -> [f64; 6] {
        let mut v = [0.0f64; 6];
        for k in 0..6 {
            v[self.prow[k]] = hb[k];
        }
        for k in (0..6).rev() {
            let r = self.prow[k];
            let m = &self.mult[k];
            let mut s = 0.0;
            for i in 0..6 {
                s += m[i] * v[i];
            }
            // m[r] = 0: s excludes the pivot row.
            v[r] = self.inv[k] * v[r] - s;
        }
        v
    }
}

/// Gauss–Jordan on `[W_TP | w]` (8 + 1 columns) with the basis 0..5 in order and row
/// pivoting. `false` when a pivot is below `PIV_TOL · max|W_TP|` (or W is zero / NaN).
#[inline(always)]
pub(crate) fn eliminate_static(p: &Problem, e: &mut Elim8) -> bool {
    let d = p.w_tp.as_slice();
    let mut c = [[0.0f64; 6]; N8 + 1];
    // One running maximum per row (independent lanes: a single one is a chain of 48
    // dependent compares), plain compares (maxsd): the entries are finite (checked before).
    let mut lane = [0.0f64; 6];
    for j in 0..N8 {
        for i in 0..6 {
            let v = d[6 * j + i];
            c[j][i] = v;
            let a = v.abs();
            lane[i] = if a > lane[i] { a } else { lane[i] };
        }
    }
    let mut wmax: f64 = 0.0;
    for v in lane {
        wmax = if v > wmax { v } else { wmax };
    }
    for i in 0..6 {
        c[N8][i] = p.wrench[i];
    }
    let thr = PIV_TOL * wmax;
    let mut rowfree = [1.0f64; 6];
    let mut prow = [0usize; 6];
    for k in 0..6 {
        let col = c[k];
        // Branch-free arg-max (the pivot row is data-dependent: branches mispredict).
        let mut bi = 0usize;
        let mut big = -1.0;
        for i in 0..6 {
            let v = col[i].abs() * rowfree[i];
            let gt = v > big;
            big = if gt { v } else { big };
            bi ^= (bi ^ i) & (gt as usize).wrapping_neg();
        }
        if !(big > thr) {
            return false;
        }
        let inv = 1.0 / col[bi];
        let mut mult = [0.0f64; 6];
        for i in 0..6 {
            mult[i] = col[i] * inv;
        }
        // Every other row (pivoted ones too: Gauss–Jordan) loses its multiple of the pivot
        // row; the pivot row itself is rescaled.
        mult[bi] = 0.0;
        e.mult[k] = mult;
        e.inv[k] = inv;
        for cj in c[k + 1..].iter_mut() {
            let f = cj[bi];
            for i in 0..6 {
                cj[i] -= mult[i] * f;
            }
            cj[bi] = f * inv;
        }
        rowfree[bi] = 0.0;
        prow[k] = bi;
    }
    for k in 0..6 {
        let r = prow[k];
        e.x[k] = c[N8][r];
        e.y[k] = [c[6][r], c[7][r]];
    }
    e.basic = [0, 1, 2, 3, 4, 5];
    e.free = [6, 7];
    e.prow = prow;
    e.gj = true;
    e.x.iter()
        .chain(e.y.iter().flatten())
        .all(|v| v.is_finite())
}

/// The full-pivoting elimination, accepted only with rank 6, 2 free columns and a
/// well-conditioned basis (the same test as the general path's trust in infeasibility).
pub(crate) fn eliminate_full(p: &Problem, el: &mut Elim, e: &mut Elim8) -> bool {
    eliminate(p, el);
    if el.rank != 6 || el.nfree != 2 || !el.well_conditioned {
        return false;
    }
    e.basic = el.basic;
    e.free = [el.free[0], el.free[1]];
    e.gj = false;
    for k in 0..6 {
        e.x[k] = el.x[k];
        e.y[k] = [el.y[k][0], el.y[k][1]];
    }
    true
}

/// The half-planes of the relaxed test in `z`, max-norm normalised: rows `2k`, `2k + 1` are
/// `t_B[k] ≤ hi`, `t_B[k] ≥ lo`; rows `12 + 2k`, `13 + 2k` the band `±(W_SW t + m_e)_k ≤ μ'`.
pub(crate) struct Rows8 {
    pub a: [[f64; 2]; 18],
    pub b: [f64; 18],
    /// The factor each row was multiplied by (for the certificate).
    pub f: [f64; 18],
    pub m: usize,
}

impl Rows8 {
    pub(crate) fn new() -> Self {
        Rows8 {
            a: [[0.0; 2]; 18],
            b: [0.0; 18],
            f: [0.0; 18],
            m: 0,
        }
    }
}

#[inline]
fn norm_factor(a0: f64, a1: f64) -> f64 {
    let nrm = a0.abs().max(a1.abs());
    if nrm > 1e-12 { 1.0 / nrm } else { 0.0 }
}

/// Fill `rows` for `p` relaxed by `tol` from the elimination `e`.
#[inline(always)]
pub(crate) fn build_rows(p: &Problem, e: &Elim8, tol: f64, rows: &mut Rows8) {
    let lo = p.t_min - tol;
    let hi = p.t_max + tol;
    let band = p.band.is_some();
    for k in 0..6 {
        let [y0, y1] = e.y[k];
        let x = e.x[k];
        let f = norm_factor(y0, y1);
        // A zero row keeps its constant check: 0 ≤ b (factor 1 on b).
        let fb = if f > 0.0 { f } else { 1.0 };
        let (up, low) = (upper_row0(band) + k, k);
        rows.a[up] = [-y0 * f, -y1 * f];
        rows.b[up] = (hi - x) * fb;
        rows.f[up] = fb;
        rows.a[low] = [y0 * f, y1 * f];
        rows.b[low] = (x - lo) * fb;
        rows.f[low] = fb;
    }
    rows.m = 12;
    if let Some(b) = &p.band {
        let s = b.w_sw.as_slice();
        let mu = b.mu + tol * b.r_d;
        for k in 0..3 {
            // (W_SW t)_k = c + g·z
            let mut c = 0.0;
            let mut g0 = s[3 * e.free[0] + k];
            let mut g1 = s[3 * e.free[1] + k];
            for i in 0..6 {
                let w = s[3 * e.basic[i] + k];
                c += w * e.x[i];
                g0 -= w * e.y[i][0];
                g1 -= w * e.y[i][1];
            }
            let f = norm_factor(g0, g1);
            let fb = if f > 0.0 { f } else { 1.0 };
            let r = BAND_ROW + 2 * k;
            rows.a[r] = [g0 * f, g1 * f];
            rows.b[r] = (mu - b.offset[k] - c) * fb;
            rows.f[r] = fb;
            rows.a[r + 1] = [-g0 * f, -g1 * f];
            rows.b[r + 1] = (mu + b.offset[k] + c) * fb;
            rows.f[r + 1] = fb;
        }
        rows.m = 18;
    }
}

/// The first band row of [`Rows8`]. The rows are the lower bounds of the basic cables
/// (0..6), then the band's (6..12: plus and minus for each component), then the upper
/// bounds (from [`upper_row0`]): the LP meets first the rows that contradict most often
/// (the lower bounds and the band).
const BAND_ROW: usize = 6;

/// The row of basic cable 0's upper bound in [`Rows8`]: after the band's rows, or right
/// after the lower bounds without a band.
#[inline(always)]
fn upper_row0(band: bool) -> usize {
    if band { BAND_ROW + 6 } else { BAND_ROW }
}

/// The half-planes `a · z ≤ b` of a 2-D LP ([`seidel2_ids`]).
pub(crate) trait HalfPlanes {
    /// Number of half-planes.
    fn count(&self) -> usize;
    /// Normal `a` of half-plane `i`.
    fn normal(&self, i: usize) -> [f64; 2];
    /// Right-hand side `b` of half-plane `i`.
    fn rhs(&self, i: usize) -> f64;
}

impl HalfPlanes for Rows8 {
    #[inline(always)]
    fn count(&self) -> usize {
        self.m
    }
    #[inline(always)]
    fn normal(&self, i: usize) -> [f64; 2] {
        self.a[i]
    }
    #[inline(always)]
    fn rhs(&self, i: usize) -> f64 {
        self.b[i]
    }
}

/// Rows `[a0, a1, b]`.
impl HalfPlanes for [[f64; 3]] {
    #[inline(always)]
    fn count(&self) -> usize {
        self.len()
    }
    #[inline(always)]
    fn normal(&self, i: usize) -> [f64; 2] {
        [self[i][0], self[i][1]]
    }
    #[inline(always)]
    fn rhs(&self, i: usize) -> f64 {
        self[i][2]
    }
}

/// Box half-plane ids of the 2-D LP: `z_j ≤ hi` is `BOX_HI + j`, `z_j ≥ lo` is `BOX_LO + j`.
pub(crate) const BOX_HI: u8 = 32;
pub(crate) const BOX_LO: u8 = 34;
/// "No half-plane".
pub(crate) const NO_ID: u8 = u8::MAX;

/// Outcome of [`seidel2_ids`].
pub(crate) enum Lp2 {
    /// A feasible point and whether it was the start point (no half-plane violated).
    Feasible([f64; 2], bool),
    /// Infeasible: up to three half-plane ids whose intersection is empty.
    Infeasible([u8; 3]),
}

/// Seidel's incremental 2-D LP for a feasible point of `rows` in the box `[lo, hi]²`,
/// starting at `z0` (must be in the box). Rows in fixed order: deterministic.
///
/// Exact for any start: if `z` satisfies the rows before `i` and violates row `i`, and the
/// rows up to `i` have a common point `q`, the segment `z q` crosses the line of row `i`
/// inside the earlier rows' region; so an empty 1-D interval on that line proves that the
/// rows up to `i` (precisely: row `i` and the two that bound the interval) are infeasible.
///
/// The one 2-D LP of the crate: the n = 8 kernel calls it on [`Rows8`], the general path
/// (`fast.rs`) on a slice of `[a0, a1, b]` rows. Its ids name rows only below 32 (the box
/// ids follow); the general path, which may have more rows, ignores them.
#[inline(always)]
pub(crate) fn seidel2_ids<H: HalfPlanes + ?Sized>(
    rows: &H,
    lo: f64,
    hi: f64,
    eps: f64,
    z0: [f64; 2],
) -> Lp2 {
    let mut z = z0;
    let mut moved = false;
    let m = rows.count();
    for i in 0..m {
        let [a0, a1] = rows.normal(i);
        let b = rows.rhs(i);
        if a0 * z[0] + a1 * z[1] - b <= eps {
            continue;
        }
        moved = true;
        let (k, o) = if a0.abs() >= a1.abs() { (0, 1) } else { (1, 0) };
        let ai = [a0, a1];
        let ak = ai[k];
        if ak.abs() <= 1e-12 {
            return Lp2::Infeasible([i as u8, NO_ID, NO_ID]); // 0 ≤ b < −eps
        }
        // z_k = c0 + q z_o on the line.
        let c0 = b / ak;
        let q = -ai[o] / ak;
        let mut iv = Interval {
            l: lo,
            h: hi,
            lid: BOX_LO + o as u8,
            hid: BOX_HI + o as u8,
        };
        if let Err(id) = iv.on_line(rows, i, [k, o], [c0, q], [lo, hi], eps) {
            return Lp2::Infeasible([i as u8, id, NO_ID]);
        }
        let Interval { l, h, lid, hid } = iv;
        if l > h + eps {
            return Lp2::Infeasible([i as u8, lid, hid]);
        }
        let zo = 0.5 * (l + h);
        z[o] = zo;
        z[k] = c0 + q * zo;
    }
    Lp2::Feasible(z, !moved)
}

/// The interval `[l, h]` of `z_o` on the line of a violated half-plane in [`seidel2_ids`],
/// with the ids of the half-planes that bound it.
struct Interval {
    l: f64,
    h: f64,
    lid: u8,
    hid: u8,
}

impl Interval {
    /// Narrows the interval by `a · z_o ≤ bb` from half-plane `id`; `Err(id)` for a
    /// constant contradiction.
    #[inline(always)]
    fn bound(&mut self, a: f64, bb: f64, id: u8, eps: f64) -> Result<(), u8> {
        if a > 1e-12 {
            let u = bb / a;
            if u < self.h {
                self.h = u;
                self.hid = id;
            }
        } else if a < -1e-12 {
            let u = bb / a;
            if u > self.l {
                self.l = u;
                self.lid = id;
            }
        } else if bb < -eps {
            return Err(id);
        }
        Ok(())
    }

    /// Narrows the interval by the box of `z_k = c0 + q z_o` (`lo ≤ z_k ≤ hi`) and by the
    /// half-planes before `i` on that line.
    #[inline(always)]
    fn on_line<H: HalfPlanes + ?Sized>(
        &mut self,
        rows: &H,
        i: usize,
        [k, o]: [usize; 2],
        [c0, q]: [f64; 2],
        [lo, hi]: [f64; 2],
        eps: f64,
    ) -> Result<(), u8> {
        self.bound(q, hi - c0, BOX_HI + k as u8, eps)?;
        self.bound(-q, c0 - lo, BOX_LO + k as u8, eps)?;
        for j in 0..i {
            let rj = rows.normal(j);
            self.bound(rj[o] + rj[k] * q, rows.rhs(j) - rj[k] * c0, j as u8, eps)?;
        }
        Ok(())
    }
}

/// The normal and right-hand side of half-plane `id` (box ids included).
#[inline]
fn half_plane(rows: &Rows8, id: u8, lo: f64, hi: f64) -> ([f64; 2], f64) {
    match id {
        BOX_HI => ([1.0, 0.0], hi),
        33 => ([0.0, 1.0], hi),
        BOX_LO => ([-1.0, 0.0], -lo),
        35 => ([0.0, -1.0], -lo),
        i => (rows.a[i as usize], rows.b[i as usize]),
    }
}

/// A Farkas certificate from the contradictory half-planes `ids` of the relaxed test, or
/// `None` when it does not verify (it then is not stored; the verdict stands on the LP).
#[inline(always)]
pub(crate) fn certificate8(
    p: &Problem,
    e: &Elim8,
    rows: &Rows8,
    ids: [u8; 3],
    tol: f64,
) -> Option<Certificate> {
    let lo = p.t_min - tol;
    let hi = p.t_max + tol;
    let cnt = ids.iter().filter(|&&i| i != NO_ID).count();
    let mut alpha = [0.0f64; 3];
    let hp: [([f64; 2], f64); 3] = core::array::from_fn(|r| {
        if ids[r] == NO_ID {
            ([0.0; 2], 0.0)
        } else {
            half_plane(rows, ids[r], lo, hi)
        }
    });
    match cnt {
        1 => alpha[0] = 1.0,
        2 => {
            // Anti-parallel pair: a₀ α₀ + a₁ α₁ = 0.
            let (a, b) = (hp[0].0, hp[1].0);
            let k = if a[0].abs() >= a[1].abs() { 0 } else { 1 };
            alpha[0] = b[k].abs();
            alpha[1] = a[k].abs();
        }
        _ => {
            // α ⟂ both coordinate rows of [a₀ a₁ a₂]: the cross product.
            let u = [hp[0].0[0], hp[1].0[0], hp[2].0[0]];
            let v = [hp[0].0[1], hp[1].0[1], hp[2].0[1]];
            alpha = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            if alpha[0] + alpha[1] + alpha[2] < 0.0 {
                alpha = alpha.map(|v| -v);
            }
            let amax = alpha[0].abs().max(alpha[1].abs()).max(alpha[2].abs());
            if !(amax > 0.0) {
                return None;
            }
            for v in alpha.iter_mut() {
                if *v < -1e-9 * amax {
                    return None;
                }
                *v = v.max(0.0) / amax;
            }
        }
    }
    // t-space multipliers: β_j (upper minus lower box), γ_k (band plus minus minus).
    let mut beta = [0.0f64; N8];
    let mut gamma = [0.0f64; 3];
    for r in 0..3 {
        let id = ids[r];
        if id == NO_ID || alpha[r] == 0.0 {
            continue;
        }
        let al = alpha[r];
        match id {
            BOX_HI | 33 => beta[e.free[(id - BOX_HI) as usize]] += al,
            BOX_LO | 35 => beta[e.free[(id - BOX_LO) as usize]] -= al,
            i => {
                let (i, up) = (i as usize, upper_row0(p.band.is_some()));
                let mu = al * rows.f[i];
                if i < BAND_ROW {
                    beta[e.basic[i]] -= mu;
                } else if i < up {
                    let (k, plus) = ((i - BAND_ROW) / 2, (i - BAND_ROW).is_multiple_of(2));
                    if plus {
                        gamma[k] += mu;
                    } else {
                        gamma[k] -= mu;
                    }
                } else {
                    beta[e.basic[i - up]] += mu;
                }
            }
        }
    }
    // h = β + W_SWᵀ γ; W_Bᵀ y = h_B; λ = −γ.
    let mut h = beta;
    if let Some(b) = &p.band {
        let s = b.w_sw.as_slice();
        for j in 0..N8 {
            for k in 0..3 {
                h[j] += s[3 * j + k] * gamma[k];
            }
        }
    }
    let mut hb = [0.0f64; 6];
    for (kk, &col) in e.basic.iter().enumerate() {
        hb[kk] = h[col];
    }
    let y = if e.gj {
        e.solve_transposed(&hb)
    } else {
        let d = p.w_tp.as_slice();
        let mut wt = [[0.0f64; 6]; 6];
        for (kk, &col) in e.basic.iter().enumerate() {
            wt[kk].copy_from_slice(&d[6 * col..6 * col + 6]);
        }
        solve_dense(wt, hb, 6)?
    };
    let cert = Certificate {
        y: Vector6::from_column_slice(&y),
        lambda: Vector3::new(-gamma[0], -gamma[1], -gamma[2]),
    };
    if cert_valid8(&cert, p, tol) {
        Some(cert)
    } else {
        None
    }
}

/// [`Certificate::is_valid`] for `n = 8`, unrolled: `yᵀw − λᵀm_e − (μ + tol·r_d)|λ|₁ >
/// Σ_j max(g_j (t_min − tol), g_j (t_max + tol)) + guard`, `g = W_TPᵀy + W_SWᵀλ`.
///
/// The gap is computed first; the rounding guard (`1e-12` times the sum of the absolute
/// values of every product, bounded by `Σ_i |y_i| Σ_j |W_ij|`, likewise for the band) only
/// when the gap is positive.
#[inline(always)]
pub(crate) fn cert_valid8(c: &Certificate, p: &Problem, tol: f64) -> bool {
    let lo = p.t_min - tol;
    let hi = p.t_max + tol;
    let y: [f64; 6] = c.y.into();
    let d = p.w_tp.as_slice();
    let mut lhs = 0.0;
    for i in 0..6 {
        lhs += y[i] * p.wrench[i];
    }
    let mut g = [0.0f64; N8];
    for j in 0..N8 {
        let w = &d[6 * j..6 * j + 6];
        g[j] =
            (w[0] * y[0] + w[1] * y[1]) + (w[2] * y[2] + w[3] * y[3]) + (w[4] * y[4] + w[5] * y[5]);
    }
    let l: [f64; 3] = c.lambda.into();
    let mut mu = 0.0;
    let mut l1 = 0.0;
    if let Some(b) = &p.band {
        mu = b.mu + tol * b.r_d;
        l1 = l[0].abs() + l[1].abs() + l[2].abs();
        lhs -= l[0] * b.offset[0] + l[1] * b.offset[1] + l[2] * b.offset[2] + mu * l1;
        let s = &b.w_sw.as_slice()[..3 * N8];
        for j in 0..N8 {
            g[j] += s[3 * j] * l[0] + s[3 * j + 1] * l[1] + s[3 * j + 2] * l[2];
        }
    }
    let mut m = [0.0f64; N8];
    for j in 0..N8 {
        let a = g[j] * hi;
        let b = g[j] * lo;
        m[j] = if a > b { a } else { b };
    }
    // A tree, not a chain of dependent additions.
    let rhs = ((m[0] + m[1]) + (m[2] + m[3])) + ((m[4] + m[5]) + (m[6] + m[7]));
    let gap = lhs - rhs;
    // NaN anywhere (y, λ or the problem) makes this comparison false.
    if !(gap > 0.0) {
        return false;
    }
    // Only a certificate that proves infeasibility with the box widened by a further
    // STRONG·t_max (and the band by as much) is trusted: within that band a full solve,
    // whose tolerances are 1e-10..1e-9·t_max, could answer otherwise, and reuse must never
    // change an answer (the search carries certificates between arrangements, and its
    // results must not depend on which ones it had).
    let strong = STRONG * p.t_max;
    let r_d = p.band.as_ref().map_or(0.0, |b| b.r_d);
    let ga = g.map(f64::abs);
    let gabs = ((ga[0] + ga[1]) + (ga[2] + ga[3])) + ((ga[4] + ga[5]) + (ga[6] + ga[7]));
    let gap = gap - strong * (gabs + r_d * (l[0].abs() + l[1].abs() + l[2].abs()));
    if !(gap > 0.0) {
        return false;
    }
    let big = hi.abs().max(lo.abs());
    let mut guard = 0.0;
    let mut rowsum = [0.0f64; 6];
    for j in 0..N8 {
        for i in 0..6 {
            rowsum[i] += d[6 * j + i].abs();
        }
    }
    for i in 0..6 {
        guard += y[i].abs() * (p.wrench[i].abs() + rowsum[i] * big);
    }
    if let Some(b) = &p.band {
        let s = &b.w_sw.as_slice()[..3 * N8];
        let mut bs = [0.0f64; 3];
        for j in 0..N8 {
            for k in 0..3 {
                bs[k] += s[3 * j + k].abs();
            }
        }
        for k in 0..3 {
            guard += l[k].abs() * (b.offset[k].abs() + bs[k] * big);
        }
        guard += mu * l1;
    }
    gap > guard * GUARD && guard.is_finite()
}

/// A necessary condition of [`cert_valid8`] shared by all stored certificates of one
/// problem: with `mid`, `half` the centre and half-width of the relaxed box,
/// `max(g lo, g hi) = g·mid + |g|·half` and `Σ_j |g_j| ≥ |Σ_j g_j|`, so the gap is at most
/// `lhs − mid·S − half·|S|` with `S = Σ_j g_j = (W_TP 1)ᵀy + (W_SW 1)ᵀλ` (row sums computed
/// once). A certificate failing it cannot be valid; one passing it gets the full check.
pub(crate) struct CertPrefilter {
    rs: [f64; 6],
    rsb: [f64; 3],
    w: [f64; 6],
    m: [f64; 3],
    mu: f64,
    band: bool,
    mid: f64,
    half: f64,
}

impl CertPrefilter {
    #[inline(always)]
    pub(crate) fn new(p: &Problem, tol: f64) -> Self {
        let d = p.w_tp.as_slice();
        let mut rs = [0.0f64; 6];
        for j in 0..N8 {
            for i in 0..6 {
                rs[i] += d[6 * j + i];
            }
        }
        let mut rsb = [0.0f64; 3];
        let mut m = [0.0f64; 3];
        let mut mu = 0.0;
        if let Some(b) = &p.band {
            let s = b.w_sw.as_slice();
            for j in 0..N8 {
                for k in 0..3 {
                    rsb[k] += s[3 * j + k];
                }
            }
            m = b.offset.into();
            mu = b.mu + tol * b.r_d;
        }
        let lo = p.t_min - tol;
        let hi = p.t_max + tol;
        CertPrefilter {
            rs,
            rsb,
            w: p.wrench.into(),
            m,
            mu,
            band: p.band.is_some(),
            mid: 0.5 * (lo + hi),
            half: 0.5 * (hi - lo),
        }
    }

    /// `false` only when `c` certainly fails [`cert_valid8`] (up to rounding far below the
    /// 1e-12 guard of the full check, which decides every `true`).
    #[inline]
    pub(crate) fn may_hold(&self, c: &Certificate) -> bool {
        let y = &c.y;
        let mut lhs = 0.0;
        let mut sum = 0.0;
        for i in 0..6 {
            lhs += y[i] * self.w[i];
            sum += y[i] * self.rs[i];
        }
        if self.band {
            let l = &c.lambda;
            for k in 0..3 {
                lhs -= l[k] * self.m[k] + self.mu * l[k].abs();
                sum += l[k] * self.rsb[k];
            }
        }
        // NaN passes (the full check rejects it).
        !(lhs - self.mid * sum - self.half * sum.abs() <= 0.0)
    }
}

/// Whether the tensions of `z` satisfy `p` relaxed by `tol` (+ `slack`): bounds, band and
/// the equality residual (relative 1e-9, as `check_tensions`).
#[inline(always)]
pub(crate) fn verify8(p: &Problem, e: &Elim8, z: [f64; 2], tol: f64, slack: f64) -> bool {
    let lo = p.t_min - tol - slack;
    let hi = p.t_max + tol + slack;
    let mut t = [0.0f64; N8];
    t[e.free[0]] = z[0];
    t[e.free[1]] = z[1];
    for k in 0..6 {
        t[e.basic[k]] = e.x[k] - e.y[k][0] * z[0] - e.y[k][1] * z[1];
    }
    let mut ok = true;
    for j in 0..N8 {
        ok &= t[j] >= lo && t[j] <= hi;
    }
    let d = p.w_tp.as_slice();
    let mut res = [0.0f64; 6];
    let mut scale = [0.0f64; 6];
    for i in 0..6 {
        res[i] = -p.wrench[i];
    }
    for j in 0..N8 {
        for i in 0..6 {
            let v = d[6 * j + i] * t[j];
            res[i] += v;
            scale[i] += v.abs();
        }
    }
    let mut rmax: f64 = 0.0;
    let mut smax: f64 = 0.0;
    for i in 0..6 {
        rmax = rmax.max(res[i].abs());
        smax += scale[i];
    }
    let smax = smax + p.wrench.amax();
    ok &= rmax <= 1e-9 * smax.max(1e-2 * p.t_max) + slack;
    if let Some(b) = &p.band {
        let lim = b.mu + tol * b.r_d + slack;
        let s = b.w_sw.as_slice();
        for k in 0..3 {
            let mut m = b.offset[k];
            for j in 0..N8 {
                m += s[3 * j + k] * t[j];
            }
            ok &= m.abs() <= lim;
        }
    }
    ok
}
