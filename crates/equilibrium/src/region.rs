//! Equilibrium mode with n_eff ≥ 6 effective cables (docs/model.md §9): the plate balances
//! on a *region* of orientations, not a surface.
//!
//! At an orientation φ with M of rank 6 the equations M t̄ + w′ = 0 leave n_eff − 6 degrees
//! of freedom in the effective tensions: t̄ = t̄₀ + N z, with t̄₀ the least-norm solution and
//! N an orthonormal basis of the null space of M. The orientation is admissible when some z
//! puts every tension in its bounds; the LP that maximises the tension margin over z
//! ([`examine_region`]) decides it and gives the tensions reported. With rank 6 the pose has
//! no free motion (the effective lengths fix it), so it is stable; its curvature is reported
//! as +∞ (written `inf` in CSV, `null` in JSON). A rank-deficient M is never reported as an
//! equilibrium.
//!
//! θ*(p) is 0 when R0 is admissible, else the least tilt of the admissible region:
//! - [`least_tilt`] (the fast solver): a best-first branch and bound over cubes of the tilt
//!   ball, each screened by the sound linear screen ([`Screen`]); a cube that survives is
//!   probed at its point nearest the origin and at its centre. Cubes come out by their
//!   nearest distance to the origin, so the first probe that is admissible at a cube's
//!   nearest point is the least tilt among all cubes not yet rejected or split to the finest
//!   level. All cubes rejected proves the point infeasible.
//! - the reference and the fast solver's refinement scan rays from φ = 0 (the same scan as
//!   for n_eff = 5, [`crate::scan`]) with admissibility along each ray in place of the sign
//!   of det[M | w′], and bisect to the boundary of the region on the first admissible sample.

use crate::pose::{MAX_EFF, Pose};
use crate::screen::{Screen, children, cube_chord, grid_cube, nearest_distance};
use crate::setup::{MAX_CABLES, Setup};
use crate::verify::{Equilibrium, RESIDUAL_MAX};
use cablespace_feasibility::seidel::{Lp, MAXD, NONE};
use nalgebra::{SMatrix, SVector, Vector3};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

type VecE = SVector<f64, MAX_EFF>;

/// Bisection steps to the boundary of the region along a ray (2⁻⁴⁰ of the sample step).
const BISECTIONS: usize = 40;

/// The equilibrium at `phi` with the largest tension margin, when the plate balances there
/// (M of rank 6, residual ≤ [`RESIDUAL_MAX`]); `None` otherwise. The tensions need not be in
/// bounds: the margin says (negative when no tensions in bounds balance the plate).
pub fn examine_region(
    s: &Setup,
    p: &Vector3<f64>,
    phi: &Vector3<f64>,
    lp: &mut Lp,
) -> Option<Equilibrium> {
    let n = s.n_eff;
    if !(6..=MAX_EFF).contains(&n) {
        return None;
    }
    let pose = Pose::new(s, p, phi)?;
    // Mᵀ, zero-padded to MAX_EFF rows: its Householder QR leaves the padding rows of Q zero.
    let mut mt = SMatrix::<f64, MAX_EFF, 6>::zeros();
    for k in 0..n {
        mt.set_row(k, &pose.column(k).transpose());
    }
    let qr = mt.qr();
    let (q, r) = (qr.q(), qr.r());
    let scale = (0..6).map(|k| r[(k, k)].abs()).fold(0.0, f64::max);
    if (0..6).any(|k| !(r[(k, k)].abs() > 1e-9 * scale)) {
        return None;
    }
    // M t̄ = −w′ with M = Rᵀ Qᵀ: the least-norm solution t̄₀ = Q R⁻ᵀ (−w′).
    let c = r.transpose().solve_lower_triangular(&(-pose.w))?;
    let t0: VecE = q * c;
    // An orthonormal basis of the null space of M among the first n coordinates: the unit
    // vectors with the most left after projecting out Q and the basis so far.
    let nq = n - 6;
    let mut basis = [VecE::zeros(); MAX_EFF - 6];
    for j in 0..nq {
        let mut best = (VecE::zeros(), 0.0);
        for k in 0..n {
            let mut v = VecE::zeros();
            v[k] = 1.0;
            v -= q * (q.transpose() * v);
            for b in &basis[..j] {
                v -= b * b.dot(&v);
            }
            let nv = v.norm();
            if nv > best.1 {
                best = (v, nv);
            }
        }
        if !(best.1 > 1e-6) {
            return None;
        }
        basis[j] = best.0 / best.1;
    }
    let inv_f = 1.0 / s.force;
    let (mut lo, mut hi) = ([0.0; MAX_EFF], [0.0; MAX_EFF]);
    let mut bmax: f64 = 0.0;
    for k in 0..n {
        lo[k] = s.lo[k] * inv_f;
        hi[k] = s.hi[k] * inv_f;
        bmax = bmax.max(lo[k].abs()).max(hi[k].abs());
    }
    let mut t = t0;
    if nq > 0 {
        // Variables (z, m): maximise m subject to lo_k + m ≤ t̄₀_k + N_k z ≤ hi_k − m. At
        // z = 0 the margin is at least −(|t̄₀|∞ + bmax), so the optimum keeps every tension
        // within bmax + |m| of zero: the box below holds it.
        let t0max = t0.amax();
        let mmin = -(t0max + bmax) - 1.0;
        let zmax = (n as f64).sqrt() * (2.0 * bmax + t0max + 1.0) + t0.norm() + 1.0;
        lp.d = nq + 1;
        lp.m = 0;
        lp.nobj = 1;
        lp.obj[0] = [0.0; MAXD];
        lp.obj[0][nq] = 1.0;
        for i in 0..nq {
            lp.lo[i] = -zmax;
            lp.hi[i] = zmax;
            lp.lo_id[i] = NONE;
            lp.hi_id[i] = NONE;
        }
        lp.lo[nq] = mmin;
        lp.hi[nq] = bmax + 1.0;
        lp.lo_id[nq] = NONE;
        lp.hi_id[nq] = NONE;
        let mut a = [0.0; MAXD];
        for k in 0..n {
            for (i, b) in basis[..nq].iter().enumerate() {
                a[i] = -b[k];
            }
            a[nq] = 1.0;
            lp.push(&a, t0[k] - lo[k], (2 * k) as u16);
            for v in &mut a[..nq] {
                *v = -*v;
            }
            lp.push(&a, hi[k] - t0[k], (2 * k + 1) as u16);
        }
        let (mut x, mut ids) = ([0.0; MAXD], [NONE; MAXD]);
        if !lp.solve(&mut x, &mut ids) {
            return None;
        }
        for (i, b) in basis[..nq].iter().enumerate() {
            t += b * x[i];
        }
    }
    let mut res = pose.w;
    let mut tbar = [0.0; MAX_CABLES];
    for k in 0..n {
        res += pose.column(k) * t[k];
        tbar[k] = t[k] * s.force;
    }
    let residual = res.norm();
    if !(residual <= RESIDUAL_MAX) || tbar[..n].iter().any(|x| !x.is_finite()) {
        return None;
    }
    let tensions = s.strand_tensions(&tbar[..n]);
    Some(Equilibrium {
        phi: *phi,
        tilt: phi.norm(),
        tensions,
        margin: s.margin(&tensions),
        curvature: f64::INFINITY,
        residual,
    })
}

/// Admissibility along rays from φ = 0 (n_eff ≥ 6): the region's counterpart of the
/// sign changes of det[M | w′].
pub(crate) struct RegionRays<'a> {
    pub s: &'a Setup,
    pub p: Vector3<f64>,
    pub tol: f64,
    pub lp: &'a mut Lp,
    /// Orientations examined so far.
    pub evals: u64,
}

impl<'a> RegionRays<'a> {
    /// Rays from `p` of setup `s` (tolerance `tol`, N), solving their LPs in `lp`.
    pub fn new(s: &'a Setup, p: &Vector3<f64>, tol: f64, lp: &'a mut Lp) -> RegionRays<'a> {
        RegionRays {
            s,
            p: *p,
            tol,
            lp,
            evals: 0,
        }
    }

    /// The equilibrium at `phi` if it is admissible.
    pub fn admissible_at(&mut self, phi: &Vector3<f64>) -> Option<Equilibrium> {
        self.evals += 1;
        examine_region(self.s, &self.p, phi, self.lp).filter(|e| e.admissible(self.s, self.tol))
    }
}

impl crate::scan::RayScan for RegionRays<'_> {
    /// The first admissible orientation on ray `n` with tilt in (0, r_max], sampling at
    /// `steps` equal steps and bisecting between the last sample outside the region and the
    /// first inside it (the origin is examined apart, [`RegionRays::admissible_at`]). The
    /// samples beyond `limit` are not taken.
    fn first(
        &mut self,
        n: &Vector3<f64>,
        r_max: f64,
        limit: f64,
        steps: usize,
    ) -> Option<Equilibrium> {
        let mut ra = 0.0;
        for i in 1..=steps {
            if ra >= limit {
                break;
            }
            let r = r_max * i as f64 / steps as f64;
            if let Some(e) = self.admissible_at(&(n * r)) {
                let (mut a, mut b, mut eb) = (ra, r, e);
                for _ in 0..BISECTIONS {
                    let c = 0.5 * (a + b);
                    if !(c > a && c < b) {
                        break;
                    }
                    match self.admissible_at(&(n * c)) {
                        Some(ec) => (b, eb) = (c, ec),
                        None => a = c,
                    }
                }
                return Some(eb);
            }
            ra = r;
        }
        None
    }

    fn origin(&mut self) -> Option<Equilibrium> {
        self.admissible_at(&Vector3::zeros())
    }

    fn up(&self) -> Vector3<f64> {
        self.s.up
    }

    fn refine_limits(&self) -> (f64, usize) {
        (REFINE_GAIN, REFINE_MOVES)
    }
}

/// The least tilt decrease (rad) the ray refinement counts as a move on a region's
/// boundary (10⁻¹⁰ rad ≈ 6·10⁻⁹°), and the most moves it makes.
pub const REFINE_GAIN: f64 = 1e-10;
/// See [`REFINE_GAIN`].
pub const REFINE_MOVES: usize = 400;

/// A cube of the tilt ball in the branch and bound: centre, half side, depth, and its
/// nearest distance to the origin (the least tilt it can hold).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Cube {
    near: f64,
    c: Vector3<f64>,
    h: f64,
    depth: usize,
}

impl Cube {
    fn new(c: Vector3<f64>, h: f64, depth: usize) -> Cube {
        Cube {
            near: nearest_distance(&c, h),
            c,
            h,
            depth,
        }
    }

    /// The cube's point nearest the origin.
    fn nearest(&self) -> Vector3<f64> {
        self.c.map(|x| x.signum() * (x.abs() - self.h).max(0.0))
    }
}

impl PartialEq for Cube {
    fn eq(&self, o: &Cube) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Cube {}
impl PartialOrd for Cube {
    fn partial_cmp(&self, o: &Cube) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Cube {
    /// Reversed on `near` (a max-heap pops the nearest first), ties by depth then centre:
    /// a total order, so the search is the same on every machine.
    fn cmp(&self, o: &Cube) -> Ordering {
        o.near
            .total_cmp(&self.near)
            .then(o.depth.cmp(&self.depth))
            .then(o.c.x.total_cmp(&self.c.x))
            .then(o.c.y.total_cmp(&self.c.y))
            .then(o.c.z.total_cmp(&self.c.z))
    }
}

/// What the branch and bound established.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Outcome {
    /// Admissible orientations (verified) of the least tilt found, in the caller's list;
    /// `unresolved`: cubes nearer the origin were left undecided (finest level or budget).
    Found {
        /// Whether nearer cubes were left undecided.
        unresolved: bool,
    },
    /// Every cube rejected by the screen: no admissible orientation within θ_max.
    Proved,
    /// Cubes of the finest level (or beyond the budget) neither rejected nor admissible
    /// where probed: nothing proved.
    Unresolved,
}

/// Splits of the region branch and bound (cubes of side 2θ_max/3/2^depth).
pub const REGION_DEPTH: usize = 3;
/// Most cubes screened per point by the region branch and bound.
pub const REGION_BUDGET: usize = 800;

/// The best-first branch and bound over the tilt ball (module docs). `heap` is scratch.
pub(crate) fn least_tilt(
    screen: &mut Screen,
    rays: &mut RegionRays<'_>,
    heap: &mut BinaryHeap<Cube>,
    found: &mut Vec<Equilibrium>,
) -> Outcome {
    let s = rays.s;
    let (p, tol) = (rays.p, rays.tol);
    let theta = s.tilt_max * (1.0 + 1e-9);
    let h0 = theta / 3.0;
    heap.clear();
    found.clear();
    for k in 0..27 {
        let cube = Cube::new(grid_cube(k, 2.0 * h0), h0, 0);
        if cube.near <= theta {
            heap.push(cube);
        }
    }
    let mut best: Option<Equilibrium> = None;
    let mut unresolved = false;
    let mut screened = 0;
    // A cube that survives the screen: its nearest point, if admissible.
    let probe = |cube: &Cube, screen: &mut Screen, rays: &mut RegionRays<'_>| {
        let rho = cube_chord(cube.h);
        if screen.rejects_cell(s, &p, tol, &cube.c, rho) {
            return (true, None);
        }
        let q = cube.nearest();
        let e = (q.norm() <= s.tilt_max)
            .then(|| rays.admissible_at(&q).filter(|e| e.counts(s, tol)))
            .flatten();
        (false, e)
    };
    while let Some(cube) = heap.pop() {
        if best.is_some_and(|b| cube.near >= b.tilt) {
            break;
        }
        screened += 1;
        if screened > REGION_BUDGET {
            unresolved = true;
            break;
        }
        let (rejected, near) = probe(&cube, screen, rays);
        if rejected {
            continue;
        }
        if let Some(e) = near {
            // Every cube left is at least this far from the origin. The cubes exactly as
            // far (images of this one under the grid's signed permutations) are probed too,
            // so that a mirrored problem gets the mirrored candidates whatever the order.
            found.push(e);
            while heap.peek().is_some_and(|c| c.near == cube.near) {
                let c = heap.pop().expect("peeked");
                if let (false, Some(e)) = probe(&c, screen, rays) {
                    found.push(e);
                }
            }
            return Outcome::Found { unresolved };
        }
        if cube.c.norm() <= s.tilt_max
            && let Some(e) = rays.admissible_at(&cube.c).filter(|e| e.counts(s, tol))
            && best.is_none_or(|b| e.tilt < b.tilt)
        {
            best = Some(e);
        }
        if cube.depth == REGION_DEPTH {
            unresolved = true;
            continue;
        }
        let half = cube.h / 2.0;
        for c in children(&cube.c, half) {
            let kid = Cube::new(c, half, cube.depth + 1);
            if kid.near <= theta && best.is_none_or(|b| kid.near < b.tilt) {
                heap.push(kid);
            }
        }
    }
    match best {
        Some(e) => {
            found.push(e);
            Outcome::Found { unresolved }
        }
        None if unresolved => Outcome::Unresolved,
        None => Outcome::Proved,
    }
}

// The region LP has n_eff − 5 ≤ MAXD variables and the screen n_eff ≤ MAXD.
const _: () = assert!(MAX_EFF <= MAXD && MAX_EFF > 6);
