//! Gaussian elimination with full (rank-revealing) pivoting of `[W_TP | w]`, and small
//! dense solves, all on fixed-size arrays.

use crate::problem::{MAX_CABLES, Problem};

/// Relative pivot threshold below which W_TP is taken as rank deficient.
pub(crate) const RANK_TOL: f64 = 1e-9;
/// Relative pivot size below which an infeasible answer needs a certificate or the reference.
pub(crate) const COND_TOL: f64 = 1e-5;

/// `t_basic[k] = x[k] − Σ_j y[k][j] · t_free[j]` for the `rank` basic cables.
#[derive(Clone, Debug)]
pub(crate) struct Elim {
    pub rank: usize,
    pub nfree: usize,
    pub basic: [usize; 6],
    pub free: [usize; MAX_CABLES],
    pub y: [[f64; MAX_CABLES]; 6],
    pub x: [f64; 6],
    /// Largest |rhs| of the rows left after the rank was exhausted, relative to the scale.
    pub inconsistency: f64,
    pub well_conditioned: bool,
}

impl Default for Elim {
    fn default() -> Self {
        Elim {
            rank: 0,
            nfree: 0,
            basic: [0; 6],
            free: [0; MAX_CABLES],
            y: [[0.0; MAX_CABLES]; 6],
            x: [0.0; 6],
            inconsistency: 0.0,
            well_conditioned: true,
        }
    }
}

/// Eliminate `[W_TP | w]` of `p` (Gauss–Jordan, full pivoting) into `e`.
///
/// Column-major with a row mask instead of row swaps: each pivot step is a branch-free
/// 6-wide update of every remaining column.
pub(crate) fn eliminate(p: &Problem, e: &mut Elim) {
    let n = p.n;
    let mut c = [[0.0f64; 6]; MAX_CABLES + 1];
    let mut wmax: f64 = 0.0;
    let data = p.w_tp.as_slice();
    for j in 0..n {
        let col: &[f64] = &data[6 * j..6 * j + 6];
        for i in 0..6 {
            c[j][i] = col[i];
            wmax = wmax.max(col[i].abs());
        }
    }
    for i in 0..6 {
        c[MAX_CABLES][i] = p.wrench[i];
    }
    let mut rem = [0usize; MAX_CABLES];
    for (j, r) in rem.iter_mut().enumerate().take(n) {
        *r = j;
    }
    let mut nrem = n;
    let thr = RANK_TOL * wmax;
    let mut rank = 0;
    let mut minpiv = f64::INFINITY;
    let mut rowfree = [1.0f64; 6];
    let mut prow = [0usize; 6];
    while rank < 6 && nrem > 0 {
        let mut bi = 0;
        let mut bj = 0;
        let mut big = -1.0;
        for (jj, &j) in rem[..nrem].iter().enumerate() {
            let col = &c[j];
            for i in 0..6 {
                let v = col[i].abs() * rowfree[i];
                if v > big {
                    big = v;
                    bi = i;
                    bj = jj;
                }
            }
        }
        if !(big > thr) {
            break;
        }
        minpiv = minpiv.min(big);
        let col = rem[bj];
        rem[bj] = rem[nrem - 1];
        nrem -= 1;
        let pc = c[col];
        let inv = 1.0 / pc[bi];
        let mut mult = [0.0f64; 6];
        for i in 0..6 {
            mult[i] = pc[i] * inv;
        }
        mult[bi] = 1.0 - inv;
        for &j in rem[..nrem].iter().chain(std::iter::once(&MAX_CABLES)) {
            let cj = &mut c[j];
            let f = cj[bi];
            for i in 0..6 {
                cj[i] -= mult[i] * f;
            }
            cj[bi] = f * inv;
        }
        rowfree[bi] = 0.0;
        prow[rank] = bi;
        e.basic[rank] = col;
        rank += 1;
    }
    e.rank = rank;
    let free = &mut rem[..nrem];
    free.sort_unstable();
    e.nfree = nrem;
    e.free[..nrem].copy_from_slice(free);
    for k in 0..rank {
        let r = prow[k];
        for (jj, &j) in e.free[..nrem].iter().enumerate() {
            e.y[k][jj] = c[j][r];
        }
        e.x[k] = c[MAX_CABLES][r];
    }
    let scale = p.wrench.amax() + (n as f64) * wmax * p.t_max;
    let mut inc: f64 = 0.0;
    for i in 0..6 {
        inc = inc.max(c[MAX_CABLES][i].abs() * rowfree[i]);
    }
    e.inconsistency = if scale > 0.0 { inc / scale } else { inc };
    e.well_conditioned = rank == 0 || minpiv >= COND_TOL * wmax;
}

/// Solve the `d × d` system `m x = b` (row-major, first `d` rows/cols) with partial
/// pivoting; `None` when a pivot is below `1e-13` of the largest entry.
pub(crate) fn solve_dense<const N: usize>(
    mut m: [[f64; N]; N],
    mut b: [f64; N],
    d: usize,
) -> Option<[f64; N]> {
    let mut big: f64 = 0.0;
    for row in m.iter().take(d) {
        for v in &row[..d] {
            big = big.max(v.abs());
        }
    }
    if !(big > 0.0) || !big.is_finite() {
        return None;
    }
    for k in 0..d {
        let mut pi = k;
        for i in k + 1..d {
            if m[i][k].abs() > m[pi][k].abs() {
                pi = i;
            }
        }
        if !(m[pi][k].abs() > 1e-13 * big) {
            return None;
        }
        m.swap(k, pi);
        b.swap(k, pi);
        let inv = 1.0 / m[k][k];
        for i in k + 1..d {
            let f = m[i][k] * inv;
            if f != 0.0 {
                for j in k + 1..d {
                    m[i][j] -= f * m[k][j];
                }
                b[i] -= f * b[k];
            }
        }
    }
    let mut x = [0.0; N];
    for k in (0..d).rev() {
        let mut s = b[k];
        for j in k + 1..d {
            s -= m[k][j] * x[j];
        }
        x[k] = s / m[k][k];
    }
    if x[..d].iter().all(|v| v.is_finite()) {
        Some(x)
    } else {
        None
    }
}
