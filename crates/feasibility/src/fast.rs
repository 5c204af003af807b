//! The elimination + Seidel family: `seidel-any`, `seidel-2d`, `seidel-2d-n8`,
//! `seidel-2d-n8-reuse`.
//!
//! Elimination (full pivoting) writes the equalities as `t_B = x − Y z` with `z = t_F` the
//! `r = n − rank` free tensions. The feasibility test is then an exact LP in `z`: the free
//! tensions' box is the initial region, the basic cables' box rows and the wrist band rows
//! are half-spaces. The margin is an LP in `(z, s)`. Every feasible answer is verified
//! (recomputed tensions, bounds, band, equality residual); an infeasible answer from an
//! ill-conditioned elimination must be backed by a verified Farkas certificate. Failures go
//! to the `reference` solver and are counted as fallbacks.

use crate::algorithm::{Feasibility, Outcome, Stats};
use crate::certificate::Certificate;
use crate::elim::{Elim, eliminate, solve_dense};
use crate::fast8::{
    CertPrefilter, Elim8, Lp2, N8, Rows8, build_rows, cert_valid8, certificate8, eliminate_full,
    eliminate_static, seidel2_ids, verify8,
};
use crate::problem::{FeasibilityError, MAX_CABLES, Problem, Tensions, Verdict};
use crate::reference::Reference;
use crate::seidel::{Lp, MAXD, NONE};
use crate::validate::{check_problem, check_problem_fast, check_tensions, check_tol};
use cablespace_cpu::Level;
use nalgebra::{Vector3, Vector6};

/// Which member of the family.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// Generic Seidel LP in `r` dimensions.
    General,
    /// Dedicated 2-D LP when `r = 2`, generic otherwise.
    R2,
    /// `R2` with the specialised `n = 8` path (the module `fast8`), no reuse.
    N8,
    /// `N8` plus reuse: the previous point's Farkas certificates (checked before any
    /// factorisation after an infeasible point) and its free tensions as the LP's start.
    R2Reuse,
}

// Row ids: Upper(i) = i, Lower(i) = 16 + i, band plus k = 32 + k, band minus k = 35 + k.
const ID_LOWER: u16 = 16;
const ID_BAND_PLUS: u16 = 32;
const ID_BAND_MINUS: u16 = 35;
const ID_ART: u16 = 100;

/// Inconsistency (relative) above which the equalities are declared inconsistent; between
/// this and `INCONS_SURE`, the reference decides.
const INCONS_TOL: f64 = 1e-11;
const INCONS_SURE: f64 = 1e-7;

/// Result of a margin solve.
struct MarginSol {
    s: f64,
    t: Option<Tensions>,
    cert: Option<Certificate>,
}

/// The elimination + Seidel algorithms (see the module docs).
pub struct FastSeidel {
    variant: Variant,
    lp: Lp,
    el: Elim,
    reference: Option<Reference>,
    stats: Stats,
    /// Most recent verified certificates, most recently useful first.
    certs: [Option<Certificate>; NCERT],
    last_infeasible: bool,
    el8: Elim8,
    rows8: Rows8,
    /// Free columns and free tensions of the previous feasible point (n = 8 path).
    z_prev: Option<([usize; 2], [f64; 2])>,
    /// The instruction-set level the n = 8 path runs at ([`FastSeidel::with_level`]).
    level: Level,
    /// The last [`SLOT_CERTS`] distinct certificates that held at each slot
    /// ([`Feasibility::counts_at`]), most recent first.
    slots: Vec<[Option<Certificate>; SLOT_CERTS]>,
    /// The certificate behind the last `false` ([`Feasibility::last_certificate`]).
    last_cert: Option<Certificate>,
}

/// Number of certificates kept for reuse (the ring of the most recent ones, after the
/// grid point's slot). Two: entries further back seldom hold where these and the slot failed
/// (instructions, one thread, `--no-symmetry`: 8 entries cost 0.8 % more on `--shard 3/241`
/// and on `--shard 0/48`; 1 or 3 come within 0.1 % of 2).
const NCERT: usize = 2;

/// Slots with per-slot certificates: beyond, `counts_at` is `counts` (keeps the memory per
/// thread below 45 MB whatever the grid).
const MAX_SLOTS: usize = 1 << 17;

/// Certificates kept per slot.
const SLOT_CERTS: usize = 4;

/// Puts `c` first in a slot's list (a no-op when it is first already).
fn remember(list: &mut [Option<Certificate>; SLOT_CERTS], c: Certificate) {
    if list[0] == Some(c) {
        return;
    }
    if let Some(k) = list.iter().position(|x| *x == Some(c)) {
        list[..=k].rotate_right(1);
    } else {
        list.rotate_right(1);
        list[0] = Some(c);
    }
}

impl FastSeidel {
    /// A new instance of `variant`.
    pub fn new(variant: Variant) -> Self {
        FastSeidel {
            variant,
            lp: Lp::new(),
            el: Elim::default(),
            reference: None,
            stats: Stats::default(),
            certs: [None; NCERT],
            last_infeasible: false,
            el8: Elim8::default(),
            rows8: Rows8::new(),
            z_prev: None,
            slots: Vec::new(),
            last_cert: None,
            level: Level::detected(),
        }
    }

    /// The same algorithm with its n = 8 path run at instruction-set `level` (lowered to
    /// what this CPU runs): the answers are the same at every level, bit for bit (the
    /// tests compare them). [`FastSeidel::new`] takes [`Level::detected`].
    pub fn with_level(mut self, level: Level) -> Self {
        self.level = level.clamp();
        self
    }

    /// The instruction-set level of the n = 8 path.
    pub fn level(&self) -> Level {
        self.level
    }

    /// The specialised `n = 8` relaxed test ([`crate::fast8`]), with or without reuse.
    /// Anything it cannot decide exactly (rank < 6, ill-conditioned, failed verification)
    /// goes to [`FastSeidel::counts_full`]. Compiled for AVX2 and AVX-512 too, run at
    /// `self.level`.
    fn counts8(
        &mut self,
        p: &Problem,
        tol: f64,
        reuse: bool,
        slot: Option<usize>,
    ) -> Result<bool, FeasibilityError> {
        #[cfg(target_arch = "x86_64")]
        #[allow(unsafe_code)]
        match self.level {
            // SAFETY: `level` is clamped to what this CPU runs (`with_level`).
            Level::Avx512 => unsafe { self.counts8_avx512(p, tol, reuse, slot) },
            // SAFETY: as above.
            Level::Avx2 => unsafe { self.counts8_avx2(p, tol, reuse, slot) },
            Level::Portable => self.counts8_body(p, tol, reuse, slot),
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.counts8_body(p, tol, reuse, slot)
    }

    /// [`FastSeidel::counts8`] compiled for AVX2 (the CPUs without AVX-512): the same
    /// operations in the same order, so the same answers and certificates bit for bit. The
    /// certificate checks and the certificate construction are inlined into it
    /// (`fast8::cert_valid8`, `fast8::certificate8`), so they run on AVX2 too.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[allow(unsafe_code)]
    unsafe fn counts8_avx2(
        &mut self,
        p: &Problem,
        tol: f64,
        reuse: bool,
        slot: Option<usize>,
    ) -> Result<bool, FeasibilityError> {
        self.counts8_body(p, tol, reuse, slot)
    }

    /// [`FastSeidel::counts8`] compiled for AVX-512 (the elimination's and the 2-D LP's
    /// arithmetic on wider vectors): the same operations in the same order, so the same
    /// answers and certificates bit for bit.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512vl,avx512dq,avx512bw,avx512cd,avx2")]
    #[allow(unsafe_code)]
    unsafe fn counts8_avx512(
        &mut self,
        p: &Problem,
        tol: f64,
        reuse: bool,
        slot: Option<usize>,
    ) -> Result<bool, FeasibilityError> {
        self.counts8_body(p, tol, reuse, slot)
    }

    /// The body of [`FastSeidel::counts8`], inlined into each of its compiled copies.
    #[inline(always)]
    fn counts8_body(
        &mut self,
        p: &Problem,
        tol: f64,
        reuse: bool,
        slot: Option<usize>,
    ) -> Result<bool, FeasibilityError> {
        let has_slot = slot.is_some_and(|s| self.slots[s][0].is_some());
        let has_ring = self.last_infeasible && self.certs[0].is_some();
        if reuse && (has_slot || has_ring) {
            let pre = CertPrefilter::new(p, tol);
            // The certificates that held before at this slot first, then the ring of the
            // most recent certificates.
            if let Some(s) = slot {
                for k in 0..SLOT_CERTS {
                    let Some(c) = &self.slots[s][k] else { break };
                    if pre.may_hold(c) && cert_valid8(c, p, tol) {
                        let c = *c;
                        self.stats.slot_hits += 1;
                        self.slots[s][..=k].rotate_right(1);
                        if self.certs[0] != Some(c) {
                            self.certs.rotate_right(1);
                            self.certs[0] = Some(c);
                        }
                        self.last_infeasible = true;
                        self.last_cert = Some(c);
                        return Ok(false);
                    }
                }
            }
            if self.last_infeasible
                && let Some(c) = self.try_cert_reuse8(p, tol, &pre)
            {
                self.stats.infeasible_hits += 1;
                if let Some(s) = slot {
                    remember(&mut self.slots[s], c);
                }
                self.last_cert = Some(c);
                return Ok(false);
            }
        }
        if !(eliminate_static(p, &mut self.el8) || eliminate_full(p, &mut self.el, &mut self.el8)) {
            let c = self.counts_full(p, tol)?;
            self.last_infeasible = !c;
            return Ok(c);
        }
        build_rows(p, &self.el8, tol, &mut self.rows8);
        let lo = p.t_min - tol;
        let hi = p.t_max + tol;
        let eps = 1e-10 * p.t_max;
        let mid = 0.5 * (lo + hi);
        let mut z0 = [mid, mid];
        let mut warm = false;
        if let (true, Some((free, z))) = (reuse, self.z_prev)
            && free == self.el8.free
        {
            z0 = [z[0].clamp(lo, hi), z[1].clamp(lo, hi)];
            warm = true;
        }
        match seidel2_ids(&self.rows8, lo, hi, eps, z0) {
            Lp2::Feasible(z, unmoved) => {
                if !verify8(p, &self.el8, z, tol, 1e-9 * p.t_max) {
                    let c = self.counts_full(p, tol)?;
                    self.last_infeasible = !c;
                    return Ok(c);
                }
                if warm && unmoved {
                    self.stats.feasible_hits += 1;
                } else {
                    self.stats.full_solves += 1;
                }
                if reuse {
                    self.z_prev = Some((self.el8.free, z));
                }
                self.last_infeasible = false;
                Ok(true)
            }
            Lp2::Infeasible(ids) => {
                self.stats.full_solves += 1;
                if reuse && let Some(c) = certificate8(p, &self.el8, &self.rows8, ids, tol) {
                    self.certs.rotate_right(1);
                    self.certs[0] = Some(c);
                    if let Some(s) = slot {
                        remember(&mut self.slots[s], c);
                    }
                    self.last_cert = Some(c);
                }
                self.last_infeasible = true;
                Ok(false)
            }
        }
    }

    /// A stored certificate that proves `p` infeasible at `tol`, moved to the front.
    fn try_cert_reuse8(
        &mut self,
        p: &Problem,
        tol: f64,
        pre: &CertPrefilter,
    ) -> Option<Certificate> {
        for k in 0..NCERT {
            match &self.certs[k] {
                None => return None,
                Some(c) if pre.may_hold(c) && cert_valid8(c, p, tol) => {
                    let c = *c;
                    self.certs[..=k].rotate_right(1);
                    return Some(c);
                }
                _ => {}
            }
        }
        None
    }

    fn reference(&mut self) -> &mut Reference {
        self.reference.get_or_insert_with(Reference::new)
    }

    fn fallback_margin(&mut self, p: &Problem) -> Result<MarginSol, FeasibilityError> {
        self.stats.fallbacks += 1;
        let r = self.reference().solve_lp(p)?;
        Ok(MarginSol {
            s: r.margin,
            t: r.t,
            cert: r.cert,
        })
    }

    fn fallback_counts(&mut self, p: &Problem, tol: f64) -> Result<bool, FeasibilityError> {
        Ok(self.fallback_margin(p)?.s > -tol)
    }

    /// Tensions from the elimination and the free values `z`.
    fn tensions(&self, n: usize, z: &[f64]) -> Tensions {
        let e = &self.el;
        let mut t = Tensions::zeros();
        for j in 0..e.nfree {
            t[e.free[j]] = z[j];
        }
        for k in 0..e.rank {
            let mut v = e.x[k];
            for j in 0..e.nfree {
                v -= e.y[k][j] * z[j];
            }
            t[e.basic[k]] = v;
        }
        debug_assert!(e.rank + e.nfree == n);
        t
    }

    /// Band rows in z: `(W_SW t)_k = c[k] + g[k]·z`.
    fn band_affine(&self, p: &Problem) -> ([f64; 3], [[f64; MAX_CABLES]; 3]) {
        let e = &self.el;
        let mut c = [0.0; 3];
        let mut g = [[0.0; MAX_CABLES]; 3];
        if let Some(b) = &p.band {
            for k in 0..3 {
                for j in 0..e.nfree {
                    g[k][j] = b.w_sw[(k, e.free[j])];
                }
                for i in 0..e.rank {
                    let w = b.w_sw[(k, e.basic[i])];
                    if w != 0.0 {
                        c[k] += w * e.x[i];
                        for j in 0..e.nfree {
                            g[k][j] -= w * e.y[i][j];
                        }
                    }
                }
            }
        }
        (c, g)
    }

    /// Feasibility of `p` relaxed by `delta` (elimination already done, `r ≤ MAXD`).
    /// Returns the free values of a feasible point.
    fn feasible_lp(&mut self, p: &Problem, delta: f64) -> Option<[f64; MAX_CABLES]> {
        let r = self.el.nfree;
        let lo = p.t_min - delta;
        let hi = p.t_max + delta;
        if r == 2 && self.variant != Variant::General {
            return self.feasible_lp2(p, lo, hi, delta);
        }
        let (c, g) = self.band_affine(p);
        let e = &self.el;
        let lp = &mut self.lp;
        lp.d = r;
        lp.m = 0;
        lp.nobj = 0;
        lp.eps = 1e-10 * p.t_max;
        for j in 0..r {
            lp.lo[j] = lo;
            lp.hi[j] = hi;
            lp.lo_id[j] = ID_LOWER + e.free[j] as u16;
            lp.hi_id[j] = e.free[j] as u16;
        }
        let mut a = [0.0; MAXD];
        for k in 0..e.rank {
            // t = x − y·z ≤ hi  →  −y·z ≤ hi − x ;  t ≥ lo → y·z ≤ x − lo
            for j in 0..r {
                a[j] = -e.y[k][j];
            }
            lp.push(&a, hi - e.x[k], e.basic[k] as u16);
            a[..r].copy_from_slice(&e.y[k][..r]);
            lp.push(&a, e.x[k] - lo, ID_LOWER + e.basic[k] as u16);
        }
        if let Some(b) = &p.band {
            let mu = b.mu + delta * b.r_d;
            for k in 0..3 {
                a[..r].copy_from_slice(&g[k][..r]);
                lp.push(&a, mu - b.offset[k] - c[k], ID_BAND_PLUS + k as u16);
                for j in 0..r {
                    a[j] = -g[k][j];
                }
                lp.push(&a, mu + b.offset[k] + c[k], ID_BAND_MINUS + k as u16);
            }
        }
        let mut x = [0.0; MAXD];
        let mut basis = [NONE; MAXD];
        if lp.solve(&mut x, &mut basis) {
            let mut z = [0.0; MAX_CABLES];
            z[..r].copy_from_slice(&x[..r]);
            Some(z)
        } else {
            None
        }
    }

    /// The dedicated 2-D Seidel LP (any feasible point) for `r = 2`.
    fn feasible_lp2(
        &mut self,
        p: &Problem,
        lo: f64,
        hi: f64,
        delta: f64,
    ) -> Option<[f64; MAX_CABLES]> {
        let e = &self.el;
        let mut rows = [[0.0f64; 3]; 18];
        let mut m = 0;
        let mut add = |a0: f64, a1: f64, b: f64| {
            let nrm = a0.abs().max(a1.abs());
            if nrm > 1e-12 {
                let f = 1.0 / nrm;
                rows[m] = [a0 * f, a1 * f, b * f];
            } else {
                rows[m] = [0.0, 0.0, b];
            }
            m += 1;
        };
        for k in 0..e.rank {
            let (y0, y1, x) = (e.y[k][0], e.y[k][1], e.x[k]);
            add(-y0, -y1, hi - x);
            add(y0, y1, x - lo);
        }
        if let Some(b) = &p.band {
            let (c, g) = self.band_affine(p);
            let mu = b.mu + delta * b.r_d;
            for k in 0..3 {
                add(g[k][0], g[k][1], mu - b.offset[k] - c[k]);
                add(-g[k][0], -g[k][1], mu + b.offset[k] + c[k]);
            }
        }
        let eps = 1e-10 * p.t_max;
        let z = seidel2(&rows[..m], lo, hi, eps)?;
        let mut out = [0.0; MAX_CABLES];
        out[0] = z[0];
        out[1] = z[1];
        Some(out)
    }

    /// The relaxed feasibility test of the full solve: true/false, verified.
    fn counts_full(&mut self, p: &Problem, tol: f64) -> Result<bool, FeasibilityError> {
        self.stats.full_solves += 1;
        eliminate(p, &mut self.el);
        if self.el.inconsistency > INCONS_TOL {
            if self.el.inconsistency > INCONS_SURE && self.el.well_conditioned {
                return Ok(false);
            }
            return self.fallback_counts(p, tol);
        }
        if self.el.nfree > MAXD {
            return self.fallback_counts(p, tol);
        }
        match self.feasible_lp(p, tol) {
            Some(z) => {
                let t = self.tensions(p.n, &z);
                if check_tensions(p, &t, tol, 1e-9 * p.t_max).is_ok() {
                    Ok(true)
                } else {
                    self.fallback_counts(p, tol)
                }
            }
            None => {
                if self.el.well_conditioned {
                    Ok(false)
                } else {
                    self.fallback_counts(p, tol)
                }
            }
        }
    }

    /// The margin LP in `(z, s)`, verified; certificate when s* < 0.
    fn margin_full(&mut self, p: &Problem, tol: f64) -> Result<MarginSol, FeasibilityError> {
        self.stats.full_solves += 1;
        eliminate(p, &mut self.el);
        if self.el.inconsistency > INCONS_TOL {
            if self.el.inconsistency > INCONS_SURE && self.el.well_conditioned {
                return Ok(MarginSol {
                    s: f64::NEG_INFINITY,
                    t: None,
                    cert: None,
                });
            }
            return self.fallback_margin(p);
        }
        let r = self.el.nfree;
        let d = r + 1;
        if d > MAXD {
            return self.fallback_margin(p);
        }
        let scale = p.t_max;
        let (c, g) = self.band_affine(p);
        let smax = 0.5 * (p.t_max - p.t_min);
        let mut big_m = 1e3 * scale;
        let mut scales = [0.0f64; 64];
        loop {
            let e = &self.el;
            let lp = &mut self.lp;
            lp.d = d;
            lp.m = 0;
            lp.nobj = d;
            lp.eps = 1e-10 * scale;
            for o in 0..d {
                lp.obj[o] = [0.0; MAXD];
            }
            lp.obj[0][r] = 1.0;
            for j in 0..r {
                lp.obj[j + 1][j] = 1.0;
                lp.lo[j] = p.t_min - big_m;
                lp.hi[j] = p.t_max + big_m;
                lp.lo_id[j] = ID_ART;
                lp.hi_id[j] = ID_ART;
            }
            lp.lo[r] = -big_m;
            lp.hi[r] = smax;
            lp.lo_id[r] = ID_ART;
            lp.hi_id[r] = ID_ART;
            let mut a = [0.0; MAXD];
            a[r] = 1.0;
            for k in 0..e.rank {
                for j in 0..r {
                    a[j] = -e.y[k][j];
                }
                scales[lp.m] = lp.push(&a, p.t_max - e.x[k], e.basic[k] as u16);
                a[..r].copy_from_slice(&e.y[k][..r]);
                scales[lp.m] = lp.push(&a, e.x[k] - p.t_min, ID_LOWER + e.basic[k] as u16);
            }
            for j in 0..r {
                a[..r].fill(0.0);
                a[j] = 1.0;
                scales[lp.m] = lp.push(&a, p.t_max, e.free[j] as u16);
                a[j] = -1.0;
                scales[lp.m] = lp.push(&a, -p.t_min, ID_LOWER + e.free[j] as u16);
            }
            if let Some(b) = &p.band {
                a[r] = b.r_d;
                for k in 0..3 {
                    a[..r].copy_from_slice(&g[k][..r]);
                    scales[lp.m] = lp.push(&a, b.mu - b.offset[k] - c[k], ID_BAND_PLUS + k as u16);
                    for j in 0..r {
                        a[j] = -g[k][j];
                    }
                    scales[lp.m] = lp.push(&a, b.mu + b.offset[k] + c[k], ID_BAND_MINUS + k as u16);
                }
            }
            let mut x = [0.0; MAXD];
            let mut basis = [NONE; MAXD];
            if !lp.solve(&mut x, &mut basis) {
                // Cannot happen in exact arithmetic (s can always decrease): numerical trouble.
                return self.fallback_margin(p);
            }
            let s = x[r];
            if s <= -big_m + lp.eps {
                if big_m < 1e12 * scale {
                    big_m *= 1e3;
                    continue;
                }
                return self.fallback_margin(p);
            }
            let t = self.tensions(p.n, &x[..r]);
            // Verify: t within [t_min + s, t_max − s], band within μ − s r_d, residual.
            let mut shifted = *p;
            shifted.t_min += s;
            shifted.t_max -= s;
            if let Some(b) = shifted.band.as_mut() {
                b.mu -= s * b.r_d;
            }
            let slack = 1e-9 * scale.max(s.abs());
            if check_tensions(&shifted, &t, 0.0, slack).is_err() {
                return self.fallback_margin(p);
            }
            let cert = if s < 0.0 {
                self.certificate_from_basis(p, &basis[..d], &scales, tol)
            } else {
                None
            };
            return Ok(MarginSol {
                s,
                t: Some(t),
                cert,
            });
        }
    }

    /// Dual multipliers of the margin LP's optimal basis → a Farkas certificate (verified).
    fn certificate_from_basis(
        &self,
        p: &Problem,
        basis: &[u16],
        scales: &[f64; 64],
        tol: f64,
    ) -> Option<Certificate> {
        let e = &self.el;
        if e.rank != 6 {
            return None;
        }
        let d = basis.len();
        let rows = self.lp.rows();
        let m = self.lp.m;
        // Columns: the normalised rows of the basis; solve Σ λ_j a_j = e_s.
        let mut mat = [[0.0f64; MAXD]; MAXD];
        let mut idx = [0usize; MAXD];
        for (j, &id) in basis.iter().enumerate() {
            if id >= ID_ART {
                return None;
            }
            let pos = rows[..m].iter().position(|r| r.id == id)?;
            idx[j] = pos;
            for l in 0..d {
                mat[l][j] = rows[pos].a[l];
            }
        }
        let mut rhs = [0.0; MAXD];
        rhs[d - 1] = 1.0;
        let lam = solve_dense(mat, rhs, d)?;
        let mut alpha_beta = [0.0f64; MAX_CABLES]; // α − β per cable
        let mut lpm = [0.0f64; 3]; // λ⁺ − λ⁻
        for j in 0..d {
            let l = lam[j];
            if l < -1e-9 {
                return None;
            }
            let mu = l.max(0.0) * scales[idx[j]];
            let id = basis[j];
            if id < ID_LOWER {
                alpha_beta[id as usize] += mu;
            } else if id < ID_BAND_PLUS {
                alpha_beta[(id - ID_LOWER) as usize] -= mu;
            } else if id < ID_BAND_MINUS {
                lpm[(id - ID_BAND_PLUS) as usize] += mu;
            } else {
                lpm[(id - ID_BAND_MINUS) as usize] -= mu;
            }
        }
        // h = (α − β) + W_SWᵀ(λ⁺ − λ⁻);  W_Bᵀ y = h_B.
        let mut h = alpha_beta;
        if let Some(b) = &p.band {
            for j in 0..p.n {
                for k in 0..3 {
                    h[j] += b.w_sw[(k, j)] * lpm[k];
                }
            }
        }
        let mut wt = [[0.0f64; 6]; 6];
        let mut hb = [0.0f64; 6];
        for (kk, &col) in e.basic.iter().enumerate() {
            for i in 0..6 {
                wt[kk][i] = p.w_tp[(i, col)];
            }
            hb[kk] = h[col];
        }
        let y = solve_dense(wt, hb, 6)?;
        let cert = Certificate {
            y: Vector6::from_column_slice(&y),
            lambda: Vector3::new(-lpm[0], -lpm[1], -lpm[2]),
        };
        if cert.is_valid(p, tol) {
            Some(cert)
        } else {
            None
        }
    }
}

/// Seidel's LP in 2-D for a feasible point: `rows` are `[a0, a1, b]` (a·z ≤ b, max-norm
/// normalised or zero), the box is `[lo, hi]²`, started at its centre: the crate's one 2-D LP
/// (`fast8::seidel2_ids`), without the names of the contradictory rows.
fn seidel2(rows: &[[f64; 3]], lo: f64, hi: f64, eps: f64) -> Option<[f64; 2]> {
    if lo > hi + eps {
        return None;
    }
    let mid = 0.5 * (lo + hi);
    match seidel2_ids(rows, lo, hi, eps, [mid, mid]) {
        Lp2::Feasible(z, _) => Some(z),
        Lp2::Infeasible(_) => None,
    }
}

impl FastSeidel {
    /// [`Feasibility::verdict`] of a checked problem in its units.
    fn verdict_u(&mut self, p: &Problem, tol: f64) -> Result<Verdict, FeasibilityError> {
        let s = self.margin_full(p, tol)?.s;
        Ok(Verdict::from_margin(s, tol))
    }

    /// [`Feasibility::counts`] of a checked problem in its units.
    #[inline]
    fn counts_u(&mut self, p: &Problem, tol: f64) -> Result<bool, FeasibilityError> {
        match self.variant {
            Variant::N8 | Variant::R2Reuse if p.n == N8 => {
                self.counts8(p, tol, self.variant == Variant::R2Reuse, None)
            }
            _ => self.counts_full(p, tol),
        }
    }

    /// [`Feasibility::counts_at`] of a checked problem in its units.
    #[inline]
    fn counts_at_u(
        &mut self,
        p: &Problem,
        tol: f64,
        slot: usize,
    ) -> Result<bool, FeasibilityError> {
        if !(self.variant == Variant::R2Reuse && p.n == N8) || slot >= MAX_SLOTS {
            return self.counts_u(p, tol);
        }
        if slot >= self.slots.len() {
            // Grows once per work unit size; never in the steady state.
            self.slots.resize(slot + 1, [None; SLOT_CERTS]);
        }
        self.counts8(p, tol, true, Some(slot))
    }

    /// [`Feasibility::solve`] of a checked problem in its units.
    fn solve_u(&mut self, p: &Problem, tol: f64) -> Result<Outcome, FeasibilityError> {
        let sol = self.margin_full(p, tol)?;
        let verdict = Verdict::from_margin(sol.s, tol);
        Ok(Outcome {
            verdict,
            margin: Some(sol.s),
            tensions: if verdict.counts() { sol.t } else { None },
            certificate: if verdict == Verdict::Infeasible {
                sol.cert
            } else {
                None
            },
        })
    }

    /// A `counts`-like call in the problem's units: `f` gets the problem in units and the
    /// tolerance in its force unit (`tol · t_max`); the certificate behind a `false` is
    /// converted back.
    #[inline]
    fn in_units<T>(
        &mut self,
        p: &Problem,
        tol: f64,
        f: impl FnOnce(&mut Self, &Problem, f64) -> Result<T, FeasibilityError>,
    ) -> Result<T, FeasibilityError> {
        let u = p.units();
        if u.is_one() {
            return f(self, p, tol * p.t_max);
        }
        let q = p.in_units(u);
        let r = f(self, &q, tol * q.t_max);
        self.last_cert = self.last_cert.map(|c| u.certificate_back(c));
        r
    }
}

impl Feasibility for FastSeidel {
    fn name(&self) -> &'static str {
        match self.variant {
            Variant::General => "seidel-any",
            Variant::R2 => "seidel-2d",
            Variant::N8 => "seidel-2d-n8",
            Variant::R2Reuse => "seidel-2d-n8-reuse",
        }
    }

    fn verdict(&mut self, p: &Problem, tol: f64) -> Result<Verdict, FeasibilityError> {
        check_problem(p)?;
        check_tol(tol)?;
        self.stats.tests += 1;
        self.in_units(p, tol, Self::verdict_u)
    }

    fn counts(&mut self, p: &Problem, tol: f64) -> Result<bool, FeasibilityError> {
        check_problem_fast(p)?;
        check_tol(tol)?;
        self.stats.tests += 1;
        self.last_cert = None;
        self.in_units(p, tol, Self::counts_u)
    }

    fn counts_at(&mut self, p: &Problem, tol: f64, slot: usize) -> Result<bool, FeasibilityError> {
        check_problem_fast(p)?;
        check_tol(tol)?;
        self.stats.tests += 1;
        self.last_cert = None;
        self.in_units(p, tol, |s, q, t| s.counts_at_u(q, t, slot))
    }

    fn counts_at_prepared(
        &mut self,
        p: &Problem,
        tol: f64,
        slot: usize,
    ) -> Result<bool, FeasibilityError> {
        debug_assert!(check_problem_fast(p).is_ok() && check_tol(tol).is_ok());
        debug_assert!(p.units().is_one());
        self.stats.tests += 1;
        self.last_cert = None;
        // In units of one already: what `in_units` would do, without finding the units.
        self.counts_at_u(p, tol * p.t_max, slot)
    }

    fn forget(&mut self) {
        self.reset();
        self.slots.clear();
    }

    fn last_certificate(&self) -> Option<Certificate> {
        self.last_cert
    }

    fn gives_certificates(&self) -> bool {
        true
    }

    fn margin(&mut self, p: &Problem) -> Result<f64, FeasibilityError> {
        check_problem(p)?;
        self.stats.tests += 1;
        let u = p.units();
        let q = p.in_units(u);
        Ok(self.margin_full(&q, 0.0)?.s * u.force)
    }

    fn solve(&mut self, p: &Problem, tol: f64) -> Result<Outcome, FeasibilityError> {
        check_problem(p)?;
        check_tol(tol)?;
        self.stats.tests += 1;
        let u = p.units();
        let q = p.in_units(u);
        let o = self.solve_u(&q, tol * q.t_max)?;
        Ok(o.in_units_back(u))
    }

    fn reset(&mut self) {
        self.last_cert = None;
        self.certs = [None; NCERT];
        self.last_infeasible = false;
        self.z_prev = None;
    }

    fn stats(&self) -> Stats {
        self.stats
    }
}
