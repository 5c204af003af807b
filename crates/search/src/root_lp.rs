//! A candidate certificate for a whole block of arrangements at one grid point, from a
//! small linear program: the block's *relaxed* problem.
//!
//! At a grid point the walk of [`crate::block`] first asks whether one pooled certificate
//! proves every arrangement of the block infeasible: whether its terms, each cable's
//! largest over the exits the block uses at that cable's depth, sum below its bound. A
//! certificate that passes that root check proves infeasible the relaxed problem in which
//! every cable may take any tension in `[t_min, t_max]` spread over any of its depth's
//! exits (the convex hull of the block's columns, depth by depth, exits shared or not):
//!
//! find `t_de ≥ 0` with `Σ_de t_de w_de = −w_g`, `Σ_e t_de ∈ [t_min, t_max]` for every depth
//! `d`, and (hybrid mode) `Σ_de t_de s_d + m_e ∈ [−μ, μ]`.
//!
//! Certificates pooled from single arrangements seldom prove that; its own Farkas
//! certificate often does: on `--no-symmetry --shard 0/48` of the built-in robot an exact
//! LP solver (clarabel, in a measurement not kept) proved 30,559 of the 47,041 (point,
//! block) pairs where no arrangement is feasible, against 6,074 for the pool. [`RootLp`]
//! solves phase 1 of the bounded primal simplex on that problem, dense, on fixed arrays,
//! and returns the row prices of its optimum when infeasibility is left: `y` (the plate
//! rows) and `λ` (the band rows) are then a Farkas certificate of the relaxed problem (LP
//! duality: with costs 1 on the artificials and ±1 on a basic variable outside its bounds,
//! the optimum's reduced costs give `πᵀa_j ≤ 0` for a variable at its lower bound, `≥ 0` at
//! its upper bound and `= 0` for a basic one within its bounds, so `πᵀb` exceeds the largest
//! `Σ_j max πᵀa_j x_j` over the bounds by exactly the infeasibility left; `docs/model.md` §5
//! states the certificate's inequality). A solve starts from the basis of the block's previous solve (a
//! neighbouring point: B⁻¹ refactored from this point's columns; basic variables that land
//! outside their bounds are priced by the same phase 1, which brings them back), about 11
//! pivots against 35 from the artificial basis.
//!
//! Nothing here is trusted: the walk tabulates the candidate like any pooled certificate
//! ([`cablespace_feasibility::SplitCert`], with its safety margins and rounding guard),
//! after checking that its terms beat the whole block (`block::root_holds`); the walk's own
//! root check on the tabulated terms then decides the block (its rounding guard is a little
//! larger, so rarely it does not, and the entry merely stays in the pool). A wrong, weak or non-finite candidate, an
//! iteration limit reached, a problem too large for the arrays: each only means the walk
//! proceeds as without it, so the answers never depend on this solver.

use cablespace_feasibility::{Certificate, Problem};
use nalgebra::{Vector3, Vector6};

/// Rows at most: 6 plate rows, 3 band rows, 8 depth rows.
const MAX_ROWS: usize = 17;
/// Variables at most: the tensions `t_de`, one per depth and exit the block uses.
const MAX_T: usize = 96;
/// All variables at most: tensions, depth sums, band values, artificials.
const MAX_VARS: usize = MAX_T + 8 + 3 + MAX_ROWS;
/// Simplex iterations before giving up.
const MAX_ITER: usize = 300;
/// Iterations without progress before Bland's rule takes over (no cycling).
const BLAND_AFTER: usize = 8;

/// How the last solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Phase 1 reached its optimum with infeasibility left: a candidate was returned.
    Infeasible,
    /// The relaxation is feasible ([`RootLp::last_tensions`] is a point of it).
    Feasible,
    /// No answer: the problem does not fit, has a bound that is not finite or negative, a
    /// basis came out singular, or the iteration limit was reached.
    GaveUp,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Status {
    Lower,
    Upper,
    Basic,
}

/// Scratch space of the block's relaxed LP (fixed arrays, allocated with the walk's
/// scratch: a solve allocates nothing).
///
/// Variables: the tensions `t_de` (`0..nt`), the depth sums `σ_d` (`nt..nt + nc`), the band
/// values `β_k` (hybrid mode), the artificials of phase 1 (one per row, last). Rows: the
/// plate `0..6`, the band `6..6 + nb`, the depths `6 + nb..`. A tension's column is its
/// plate column, its depth's wrist column and a 1 in its depth's row; `σ_d` and `β_k` have
/// a −1 in their row, the artificial of row `i` a ±1 there.
#[derive(Clone)]
pub struct RootLp {
    /// The plate columns of the tensions, by row (`w[i][j]`: row i of tension j).
    w: Box<[[f64; MAX_T]; 6]>,
    /// The depth of each tension.
    depth: [usize; MAX_T],
    /// The wrist column of each depth.
    s: [[f64; 3]; 8],
    lo: [f64; MAX_VARS],
    hi: [f64; MAX_VARS],
    x: [f64; MAX_VARS],
    status: [Status; MAX_VARS],
    /// The sign of each artificial's column.
    sign: [f64; MAX_ROWS],
    /// The basic variable of each row.
    basis: [usize; MAX_ROWS],
    /// The inverse of the basis matrix, by rows.
    binv: [[f64; MAX_ROWS]; MAX_ROWS],
    /// Scratch: the reduced costs of the tensions.
    rc: [f64; MAX_T],
    /// The shape `(tensions, depths, band rows)` of the last solve when its basis may
    /// start the next one (the same block at a neighbouring point: usually its optimum, or
    /// a few pivots away).
    warm: Option<(usize, usize, usize)>,
    /// Solves started from the previous solve's basis.
    pub warm_starts: u64,
    /// How the last solve ended, and its number of tensions.
    last: (Outcome, usize),
    /// Solves started.
    pub solves: u64,
    /// Simplex iterations over all solves.
    pub iterations: u64,
}

impl Default for RootLp {
    fn default() -> Self {
        RootLp {
            w: Box::new([[0.0; MAX_T]; 6]),
            depth: [0; MAX_T],
            s: [[0.0; 3]; 8],
            lo: [0.0; MAX_VARS],
            hi: [0.0; MAX_VARS],
            x: [0.0; MAX_VARS],
            status: [Status::Lower; MAX_VARS],
            sign: [1.0; MAX_ROWS],
            basis: [0; MAX_ROWS],
            binv: [[0.0; MAX_ROWS]; MAX_ROWS],
            rc: [0.0; MAX_T],
            warm: None,
            warm_starts: 0,
            last: (Outcome::GaveUp, 0),
            solves: 0,
            iterations: 0,
        }
    }
}

impl RootLp {
    /// The Farkas certificate of the relaxed problem of a block at one point, or `None`
    /// (feasible relaxation, limits reached, anything not finite). `p` gives the wrench,
    /// bounds and band (its columns are not read), `tol` the relaxation as a fraction of
    /// t_max (as [`cablespace_feasibility::SplitCert::new`]); depth `d` uses the exits
    /// `used[off[d]..off[d + 1]]`, with columns `cols[d * ne + e]` (all present) and wrist
    /// column `wrist[d]`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn certificate(
        &mut self,
        p: &Problem,
        tol: f64,
        used: &[usize],
        off: &[usize],
        cols: &[Option<Vector6<f64>>],
        ne: usize,
        wrist: &[Vector3<f64>],
    ) -> Option<Certificate> {
        self.last = (Outcome::GaveUp, 0);
        let nc = off.len().checked_sub(1)?;
        let band = p.band.as_ref();
        let nb = if band.is_some() { 3 } else { 0 };
        let m = 6 + nb + nc;
        let nt = used.len();
        if nc == 0 || nc > 8 || m > MAX_ROWS || nt > MAX_T || wrist.len() < nc {
            return None;
        }
        self.solves += 1;
        let tolr = tol * p.t_max;
        let (lo, hi) = (p.t_min - tolr, p.t_max + tolr);
        if !(lo >= 0.0 && hi > lo && hi.is_finite()) {
            return None;
        }
        let row_d = 6 + nb;
        let mut j = 0;
        for d in 0..nc {
            self.s[d] = if nb > 0 { wrist[d].into() } else { [0.0; 3] };
            for &e in &used[off[d]..off[d + 1]] {
                let w = cols.get(d * ne + e).copied().flatten()?;
                for i in 0..6 {
                    self.w[i][j] = w[i];
                }
                self.depth[j] = d;
                (self.lo[j], self.hi[j]) = (0.0, hi);
                j += 1;
            }
            let v = nt + d;
            (self.lo[v], self.hi[v]) = (lo, hi);
        }
        if let Some(b) = band {
            let mu = b.mu + tolr * b.r_d;
            for k in 0..3 {
                let v = nt + nc + k;
                (self.lo[v], self.hi[v]) = (-b.offset[k] - mu, -b.offset[k] + mu);
            }
        }
        let ns = nt + nc + nb;
        for j in ns..ns + m {
            (self.lo[j], self.hi[j]) = (0.0, f64::INFINITY);
        }
        let dims = (nt, nc, nb);
        let warm = self.warm == Some(dims) && self.warm_start(dims, p);
        self.warm = None;
        if warm {
            self.warm_starts += 1;
        } else {
            // Every structural variable at its lower bound (tensions 0, depth sums lo, band
            // values their lower end), the artificials basic on what is left.
            self.status[..ns].fill(Status::Lower);
            self.status[ns..ns + m].fill(Status::Basic);
            for i in 0..m {
                self.basis[i] = ns + i;
            }
            let r = self.residual(dims, p);
            self.binv = [[0.0; MAX_ROWS]; MAX_ROWS];
            for i in 0..m {
                let sg = if r[i] >= 0.0 { 1.0 } else { -1.0 };
                self.sign[i] = sg;
                self.x[ns + i] = r[i].abs();
                self.binv[i][i] = sg;
            }
        }
        let nv = ns + m;
        let scale = p.wrench.amax().max(hi);
        let dtol = 1e-11 * scale.max(1.0);
        let mut stall = 0;
        let mut pi = [0.0; MAX_ROWS];
        let mut last_obj = f64::INFINITY;
        let mut optimal = false;
        for _ in 0..MAX_ITER {
            self.prices(m, ns, &mut pi);
            // Reduced costs: a tension's −(πᵀw + π_band·s_d + π_depth), the depth sums' and
            // band values' +π of their row, an artificial's 1 − sign·π.
            let mut q = [0.0; 8];
            for d in 0..nc {
                let mut v = pi[row_d + d];
                for k in 0..nb {
                    v += pi[6 + k] * self.s[d][k];
                }
                q[d] = v;
            }
            for d in 0..nc {
                for v in &mut self.rc[off[d] - off[0]..off[d + 1] - off[0]] {
                    *v = -q[d];
                }
            }
            for i in 0..6 {
                let (wi, c) = (&self.w[i][..nt], pi[i]);
                for (v, &w) in self.rc[..nt].iter_mut().zip(wi) {
                    *v -= c * w;
                }
            }
            let bland = stall >= BLAND_AFTER;
            // Entering variable: the largest reduced cost in its direction (Dantzig), or
            // the first such variable under Bland's rule.
            let mut enter = None;
            let mut best = 0.0;
            for j in 0..nv {
                if self.status[j] == Status::Basic {
                    continue;
                }
                let d = if j < nt {
                    self.rc[j]
                } else if j < nt + nc {
                    pi[row_d + j - nt]
                } else if j < ns {
                    pi[6 + j - nt - nc]
                } else {
                    1.0 - self.sign[j - ns] * pi[j - ns]
                };
                let score = match self.status[j] {
                    Status::Lower if self.hi[j] > self.lo[j] => -d,
                    Status::Upper => d,
                    _ => 0.0,
                };
                if score > dtol && (enter.is_none() || (!bland && score > best)) {
                    enter = Some(j);
                    best = score;
                    if bland {
                        break;
                    }
                }
            }
            let Some(j) = enter else {
                optimal = true;
                break;
            };
            self.iterations += 1;
            let dir = if self.status[j] == Status::Lower {
                1.0
            } else {
                -1.0
            };
            // α = B⁻¹ a_j, from the entering column's few nonzeros.
            let mut alpha = [0.0; MAX_ROWS];
            if j < nt {
                let d = self.depth[j];
                let mut a = [0.0; 9];
                for i in 0..6 {
                    a[i] = self.w[i][j];
                }
                a[6..9].copy_from_slice(&self.s[d]);
                // By columns of B⁻¹ (its rows beyond m are zero).
                for i in 0..MAX_ROWS {
                    alpha[i] = self.binv[i][row_d + d];
                }
                for k in 0..6 + nb {
                    let ak = a[k];
                    for i in 0..MAX_ROWS {
                        alpha[i] += self.binv[i][k] * ak;
                    }
                }
            } else {
                let (row, f) = if j < nt + nc {
                    (row_d + j - nt, -1.0)
                } else if j < ns {
                    (6 + j - nt - nc, -1.0)
                } else {
                    (j - ns, self.sign[j - ns])
                };
                for i in 0..m {
                    alpha[i] = f * self.binv[i][row];
                }
            }
            // Ratio test: x_B moves by −dir·θ·α.
            let mut theta = self.hi[j] - self.lo[j];
            let mut leave: Option<usize> = None;
            for i in 0..m {
                let delta = -dir * alpha[i];
                if delta.abs() <= 1e-9 {
                    continue;
                }
                let b = self.basis[i];
                let xb = self.x[b];
                // A basic variable within its bounds stops at the bound it moves toward;
                // one outside stops where it comes back in (there it leaves), and one
                // moving further out never stops the step (its cost counts it).
                let room = if b >= ns {
                    // An artificial (bounds [0, ∞), cost 1 throughout) stops at zero, even
                    // from a rounding below it.
                    if delta < 0.0 {
                        xb.max(0.0) / -delta
                    } else {
                        continue;
                    }
                } else if xb < self.lo[b] {
                    if delta > 0.0 {
                        (self.lo[b] - xb) / delta
                    } else {
                        continue;
                    }
                } else if xb > self.hi[b] {
                    if delta < 0.0 {
                        (xb - self.hi[b]) / -delta
                    } else {
                        continue;
                    }
                } else if delta < 0.0 {
                    (xb - self.lo[b]) / -delta
                } else {
                    (self.hi[b] - xb) / delta
                };
                let room = room.max(0.0);
                let better = match leave {
                    None => room < theta,
                    Some(l) => {
                        room < theta
                            || (room == theta
                                && if bland {
                                    b < self.basis[l]
                                } else {
                                    alpha[i].abs() > alpha[l].abs()
                                })
                    }
                };
                if better {
                    theta = room;
                    leave = Some(i);
                }
            }
            if !theta.is_finite() {
                return None;
            }
            for i in 0..m {
                let b = self.basis[i];
                self.x[b] -= dir * theta * alpha[i];
            }
            self.x[j] += dir * theta;
            match leave {
                None => {
                    // The entering variable reaches its other bound.
                    self.status[j] = if dir > 0.0 {
                        Status::Upper
                    } else {
                        Status::Lower
                    };
                    self.x[j] = if dir > 0.0 { self.hi[j] } else { self.lo[j] };
                }
                Some(rw) => {
                    let b = self.basis[rw];
                    // It moved down to its lower bound (from inside, or up to it from
                    // below), or to its upper bound.
                    let xb = self.x[b];
                    let to_lower = (xb - self.lo[b]).abs() <= (xb - self.hi[b]).abs();
                    self.status[b] = if to_lower {
                        Status::Lower
                    } else {
                        Status::Upper
                    };
                    self.x[b] = if to_lower { self.lo[b] } else { self.hi[b] };
                    self.status[j] = Status::Basic;
                    self.basis[rw] = j;
                    let piv = alpha[rw];
                    let row = self.binv[rw].map(|x| x / piv);
                    for (i, b) in self.binv.iter_mut().enumerate() {
                        let a = alpha[i];
                        if i != rw && a != 0.0 {
                            for (v, &r) in b.iter_mut().zip(&row) {
                                *v -= a * r;
                            }
                        }
                    }
                    self.binv[rw] = row;
                }
            }
            let obj = self.infeasibility(m, ns);
            if !obj.is_finite() {
                // A value that is not finite (a NaN column): no answer.
                return None;
            }
            if obj < last_obj - 1e-12 * scale {
                stall = 0;
            } else {
                stall += 1;
            }
            last_obj = obj;
            if obj <= 0.0 {
                self.warm = Some(dims);
                self.last = (Outcome::Feasible, nt);
                return None;
            }
        }
        self.warm = Some(dims);
        if !optimal {
            return None;
        }
        if self.infeasibility(m, ns) <= 0.0 {
            // Feasible from the start (a warm basis already in bounds).
            self.last = (Outcome::Feasible, nt);
            return None;
        }
        self.prices(m, ns, &mut pi);
        let mut y = Vector6::zeros();
        y.copy_from_slice(&pi[..6]);
        let mut lambda = Vector3::zeros();
        if nb > 0 {
            lambda.copy_from_slice(&pi[6..9]);
        }
        let finite = y.iter().chain(lambda.iter()).all(|v| v.is_finite());
        let c = (finite && y.iter().chain(lambda.iter()).any(|&v| v != 0.0))
            .then_some(Certificate { y, lambda });
        if c.is_some() {
            self.last = (Outcome::Infeasible, nt);
        }
        c
    }

    /// Phase 1's objective: the artificials' sum and how far the structural basic
    /// variables are outside their bounds.
    fn infeasibility(&self, m: usize, ns: usize) -> f64 {
        self.basis[..m].iter().map(|&b| self.phase1(b, ns).1).sum()
    }

    /// Basic variable `b`'s part of phase 1's objective: its slope (1 for an artificial; for
    /// a structural one −1 below its lower bound, 1 above its upper bound, 0 within or NaN)
    /// and its amount (the artificial's value, the distance outside the bounds; NaN for a
    /// NaN value).
    fn phase1(&self, b: usize, ns: usize) -> (f64, f64) {
        let x = self.x[b];
        if b >= ns {
            (1.0, x)
        } else if x.is_nan() {
            (0.0, f64::NAN)
        } else if x < self.lo[b] {
            (-1.0, self.lo[b] - x)
        } else if x > self.hi[b] {
            (1.0, x - self.hi[b])
        } else {
            (0.0, 0.0)
        }
    }

    /// How the last solve ended.
    pub fn last_outcome(&self) -> Outcome {
        self.last.0
    }

    /// The tensions `t_de` of the last solve, in the order of `used` (a point of the
    /// relaxation when [`RootLp::last_outcome`] is [`Outcome::Feasible`]).
    pub fn last_tensions(&self) -> &[f64] {
        &self.x[..self.last.1]
    }

    /// Forgets the last basis (a new block: its solves then depend on its own points only).
    pub fn forget(&mut self) {
        self.warm = None;
    }

    /// Column `j` (dense) of a problem with `nt` tensions, `nc` depths, `nb` band rows.
    fn column(&self, j: usize, (nt, nc, nb): (usize, usize, usize)) -> [f64; MAX_ROWS] {
        let mut c = [0.0; MAX_ROWS];
        let row_d = 6 + nb;
        let ns = nt + nc + nb;
        if j < nt {
            let d = self.depth[j];
            for i in 0..6 {
                c[i] = self.w[i][j];
            }
            c[6..6 + nb].copy_from_slice(&self.s[d][..nb]);
            c[row_d + d] = 1.0;
        } else if j < nt + nc {
            c[row_d + j - nt] = -1.0;
        } else if j < ns {
            c[6 + j - nt - nc] = -1.0;
        } else {
            c[j - ns] = self.sign[j - ns];
        }
        c
    }

    /// Puts the nonbasic variables at their bounds and returns what is left of the right-hand
    /// side (`−w_g` on the plate rows, 0 elsewhere) for the basic ones.
    fn residual(&mut self, dims: (usize, usize, usize), p: &Problem) -> [f64; MAX_ROWS] {
        let (nt, nc, nb) = dims;
        let m = 6 + nb + nc;
        let mut rhs = [0.0; MAX_ROWS];
        rhs[..6].copy_from_slice(p.wrench.as_slice());
        for j in 0..nt + nc + nb + m {
            match self.status[j] {
                Status::Basic => continue,
                Status::Lower => self.x[j] = self.lo[j],
                Status::Upper => self.x[j] = self.hi[j],
            }
            if self.x[j] != 0.0 {
                let c = self.column(j, dims);
                for i in 0..m {
                    rhs[i] -= c[i] * self.x[j];
                }
            }
        }
        rhs
    }

    /// Starts from the previous solve's basis: B⁻¹ from this point's columns (Gauss–Jordan
    /// with partial pivoting), the nonbasic variables at their bounds, the basic ones from
    /// them. An artificial whose value comes out negative has its column's sign flipped; a
    /// structural basic variable out of its bounds stays (phase 1 prices it and brings it
    /// back); a nearly singular basis or a value that is not finite refuses (the caller then
    /// starts cold).
    fn warm_start(&mut self, dims: (usize, usize, usize), p: &Problem) -> bool {
        let (nt, nc, nb) = dims;
        let m = 6 + nb + nc;
        let ns = nt + nc + nb;
        let mut bm = [[0.0; MAX_ROWS]; MAX_ROWS];
        let mut big = 0.0f64;
        for r in 0..m {
            let c = self.column(self.basis[r], dims);
            for i in 0..m {
                bm[i][r] = c[i];
                big = big.max(c[i].abs());
            }
        }
        let mut inv = [[0.0; MAX_ROWS]; MAX_ROWS];
        for (i, row) in inv.iter_mut().enumerate().take(m) {
            row[i] = 1.0;
        }
        for c in 0..m {
            let mut piv = c;
            for i in c + 1..m {
                if bm[i][c].abs() > bm[piv][c].abs() {
                    piv = i;
                }
            }
            let pv = bm[piv][c];
            if pv.abs() <= 1e-9 * big || pv.is_nan() {
                return false;
            }
            bm.swap(c, piv);
            inv.swap(c, piv);
            let (rb, ri) = (bm[c].map(|v| v / pv), inv[c].map(|v| v / pv));
            for i in 0..m {
                let f = bm[i][c];
                if i != c && f != 0.0 {
                    for k in 0..MAX_ROWS {
                        bm[i][k] -= f * rb[k];
                        inv[i][k] -= f * ri[k];
                    }
                }
            }
            bm[c] = rb;
            inv[c] = ri;
        }
        let rhs = self.residual(dims, p);
        let ftol = 1e-9 * p.wrench.amax().max(p.t_max).max(1.0);
        for r in 0..m {
            let mut v = 0.0;
            for k in 0..m {
                v += inv[r][k] * rhs[k];
            }
            let j = self.basis[r];
            if j >= ns {
                if v < 0.0 {
                    self.sign[j - ns] = -self.sign[j - ns];
                    inv[r] = inv[r].map(|x| -x);
                    v = -v;
                }
            } else if !(v >= self.lo[j] - ftol && v <= self.hi[j] + ftol) {
                if !v.is_finite() {
                    return false;
                }
            } else {
                v = v.clamp(self.lo[j], self.hi[j]);
            }
            self.x[j] = v;
        }
        self.binv = inv;
        true
    }

    /// The row prices `π = c_Bᵀ B⁻¹` of phase 1 (cost 1 on the artificials, `ns..`).
    fn prices(&self, m: usize, ns: usize, pi: &mut [f64; MAX_ROWS]) {
        *pi = [0.0; MAX_ROWS];
        for (&b, row) in self.basis[..m].iter().zip(&self.binv) {
            let c = self.phase1(b, ns).0;
            if c == 0.0 {
                continue;
            }
            for (v, &r) in pi.iter_mut().zip(row) {
                *v += c * r;
            }
        }
    }
}
