//! Seidel's small-dimensional linear programming (Seidel 1991), exact up to rounding, on
//! fixed-size arrays, with a deterministic constraint order and a lexicographic objective.
//!
//! Problem: maximise lexicographically `(c₀·x, c₁·x, …)` subject to `a_j·x ≤ b_j` and the
//! box `lo ≤ x ≤ hi` (always finite). A violated constraint is made tight and the problem
//! recursed on its hyperplane, eliminating the variable with the largest coefficient; the
//! eliminated variable's box becomes two ordinary constraints one level down. With no
//! objective left in a 1-D subproblem the midpoint of the feasible interval is taken.
//!
//! The solution carries its *basis*: the ids of the `d` constraints (or box bounds) that
//! define it, which the callers use for dual multipliers.

/// Largest dimension handled.
pub const MAXD: usize = 8;
/// Largest number of constraints of one level (the caller's rows plus two per level).
pub const MAXROWS: usize = 64;
/// Id of "no constraint" (a midpoint coordinate) in a basis.
pub const NONE: u16 = u16::MAX;

const TINY: f64 = 1e-12;

/// One constraint `a·x ≤ b` with an id chosen by the caller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// Normal (first `d` entries used).
    pub a: [f64; MAXD],
    /// Right-hand side.
    pub b: f64,
    /// Caller's id, reported in the basis.
    pub id: u16,
}

impl Row {
    /// The zero row.
    pub const ZERO: Row = Row {
        a: [0.0; MAXD],
        b: 0.0,
        id: NONE,
    };
}

/// A small LP with its own scratch levels (allocated once, reused by every solve).
pub struct Lp {
    /// Dimension `d ≤ MAXD`.
    pub d: usize,
    /// Number of rows used in [`Lp::rows`].
    pub m: usize,
    /// Box lower bounds.
    pub lo: [f64; MAXD],
    /// Box upper bounds.
    pub hi: [f64; MAXD],
    /// Ids of the lower box bounds (reported in the basis).
    pub lo_id: [u16; MAXD],
    /// Ids of the upper box bounds.
    pub hi_id: [u16; MAXD],
    /// Lexicographic objectives (maximised in order); `nobj` of them are used.
    pub obj: [[f64; MAXD]; MAXD + 1],
    /// Number of objectives (0: any feasible point).
    pub nobj: usize,
    /// Feasibility tolerance on the normalised rows (absolute, in the units of `x`).
    pub eps: f64,
    /// For a problem without objectives (`nobj` = 0): the point the incremental solve
    /// starts from, clamped into the box (by default the box's centre). Any start is exact:
    /// when the point so far violates a row, a point of the rows so far that satisfies it
    /// exists on its hyperplane if any does (the segment between the two crosses it), so
    /// the recursion there decides. With a start, each level of the recursion starts where
    /// the level above stands, projected (the same argument holds there). A start near the
    /// solution leaves fewer rows violated, hence fewer recursions.
    pub start: Option<[f64; MAXD]>,
    /// After [`Lp::solve`] returned `false`: the ids of the constraints (rows or box bounds)
    /// that the recursion found in conflict, the first `n_conflict` entries — the violated
    /// rows it descended through and the pair that met in one dimension (or the constant row
    /// that failed). An infeasible subsystem in exact arithmetic; callers that derive a
    /// certificate from it must verify the certificate.
    pub conflict: [u16; MAXD + 2],
    /// Entries of [`Lp::conflict`] used.
    pub n_conflict: usize,
    levels: Box<[[Row; MAXROWS]; MAXD + 1]>,
}

impl Default for Lp {
    fn default() -> Self {
        Self::new()
    }
}

impl Lp {
    /// An empty LP.
    pub fn new() -> Self {
        Lp {
            d: 0,
            m: 0,
            lo: [0.0; MAXD],
            hi: [0.0; MAXD],
            lo_id: [NONE; MAXD],
            hi_id: [NONE; MAXD],
            obj: [[0.0; MAXD]; MAXD + 1],
            nobj: 0,
            eps: 1e-10,
            start: None,
            conflict: [NONE; MAXD + 2],
            n_conflict: 0,
            levels: Box::new([[Row::ZERO; MAXROWS]; MAXD + 1]),
        }
    }

    /// The input rows (level 0); set `m` to the number used.
    pub fn rows(&self) -> &[Row; MAXROWS] {
        &self.levels[0]
    }

    /// Mutable input rows.
    pub fn rows_mut(&mut self) -> &mut [Row; MAXROWS] {
        &mut self.levels[0]
    }

    /// Push a row, normalised to unit max-norm; a row with a (near) zero normal is kept as a
    /// constant check. Returns the factor `f` the row was multiplied by (0 when `m` is full).
    pub fn push(&mut self, a: &[f64], b: f64, id: u16) -> f64 {
        if self.m >= MAXROWS {
            return 0.0;
        }
        let d = self.d;
        let mut nrm: f64 = 0.0;
        for &v in &a[..d] {
            nrm = nrm.max(v.abs());
        }
        let f = if nrm > TINY { 1.0 / nrm } else { 1.0 };
        let r = &mut self.levels[0][self.m];
        for l in 0..d {
            r.a[l] = if nrm > TINY { a[l] * f } else { 0.0 };
        }
        r.b = b * f;
        r.id = id;
        self.m += 1;
        f
    }

    /// Solve. On success `x` (first `d` entries) is the lexicographic optimum and `basis`
    /// (first `d` entries) the ids of its defining constraints; `false` means infeasible.
    pub fn solve(&mut self, x: &mut [f64; MAXD], basis: &mut [u16; MAXD]) -> bool {
        self.n_conflict = 0;
        if self.m > MAXROWS || self.d > MAXD {
            return false;
        }
        let mut conflict = Conflict {
            ids: [NONE; MAXD + 2],
            n: 0,
        };
        let start = if self.nobj == 0 {
            self.start.as_ref()
        } else {
            None
        };
        let ok = rec(
            &mut self.levels[..],
            self.m,
            self.d,
            &self.lo,
            &self.hi,
            &self.lo_id,
            &self.hi_id,
            &self.obj,
            self.nobj,
            self.eps,
            start,
            x,
            basis,
            &mut conflict,
        );
        if !ok {
            self.conflict = conflict.ids;
            self.n_conflict = conflict.n;
        }
        ok
    }
}

/// The constraints of a failed recursion (see [`Lp::conflict`]).
struct Conflict {
    ids: [u16; MAXD + 2],
    n: usize,
}

impl Conflict {
    #[inline]
    fn push(&mut self, id: u16) {
        if self.n < self.ids.len() {
            self.ids[self.n] = id;
            self.n += 1;
        }
    }
}

/// The objectives of a problem without any.
static NO_OBJECTIVE: [[f64; MAXD]; MAXD + 1] = [[0.0; MAXD]; MAXD + 1];

#[inline]
fn first_sign(obj: &[[f64; MAXD]], nobj: usize, k: usize) -> f64 {
    for o in obj.iter().take(nobj) {
        let c = o[k];
        if c > TINY {
            return 1.0;
        }
        if c < -TINY {
            return -1.0;
        }
    }
    0.0
}

/// The recursion in dimension `d`: [`rec_in`] with the dimension a constant, so that its
/// loops have fixed trip counts (the same operations in the same order).
#[allow(clippy::too_many_arguments)]
#[inline]
fn rec(
    levels: &mut [[Row; MAXROWS]],
    m: usize,
    d: usize,
    lo: &[f64; MAXD],
    hi: &[f64; MAXD],
    lo_id: &[u16; MAXD],
    hi_id: &[u16; MAXD],
    obj: &[[f64; MAXD]; MAXD + 1],
    nobj: usize,
    eps: f64,
    start: Option<&[f64; MAXD]>,
    x: &mut [f64; MAXD],
    basis: &mut [u16; MAXD],
    conflict: &mut Conflict,
) -> bool {
    macro_rules! at {
        ($($n:literal)*) => {
            match d {
                $($n => rec_in::<$n>(
                    levels, m, lo, hi, lo_id, hi_id, obj, nobj, eps, start, x, basis, conflict,
                ),)*
                _ => false,
            }
        };
    }
    at!(0 1 2 3 4 5 6 7 8)
}

#[allow(clippy::too_many_arguments)]
fn rec_in<const D: usize>(
    levels: &mut [[Row; MAXROWS]],
    m: usize,
    lo: &[f64; MAXD],
    hi: &[f64; MAXD],
    lo_id: &[u16; MAXD],
    hi_id: &[u16; MAXD],
    obj: &[[f64; MAXD]; MAXD + 1],
    nobj: usize,
    eps: f64,
    start: Option<&[f64; MAXD]>,
    x: &mut [f64; MAXD],
    basis: &mut [u16; MAXD],
    conflict: &mut Conflict,
) -> bool {
    let d = D;
    let (cur, rest) = match levels.split_first_mut() {
        Some(v) => v,
        None => return false,
    };
    let rows = &cur[..m];
    if d == 0 {
        return match rows.iter().find(|r| !(r.b >= -eps)) {
            Some(r) => {
                conflict.push(r.id);
                false
            }
            None => true,
        };
    }
    if d == 1 {
        let (mut l, mut h) = (lo[0], hi[0]);
        let (mut lid, mut hid) = (lo_id[0], hi_id[0]);
        for r in rows {
            let a = r.a[0];
            if a > TINY {
                let u = r.b / a;
                if u < h {
                    h = u;
                    hid = r.id;
                }
            } else if a < -TINY {
                let u = r.b / a;
                if u > l {
                    l = u;
                    lid = r.id;
                }
            } else if r.b < -eps {
                conflict.push(r.id);
                return false;
            }
        }
        if l > h {
            if l - h > eps {
                conflict.push(lid);
                conflict.push(hid);
                return false;
            }
            x[0] = 0.5 * (l + h);
            basis[0] = hid;
            return true;
        }
        let sg = first_sign(obj, nobj, 0);
        if sg > 0.0 {
            x[0] = h;
            basis[0] = hid;
        } else if sg < 0.0 {
            x[0] = l;
            basis[0] = lid;
        } else {
            x[0] = 0.5 * (l + h);
            basis[0] = NONE;
        }
        return true;
    }
    // d ≥ 2: start at the given start, clamped into the box, or else at the box's
    // lexicographic optimum.
    if let Some(x0) = start {
        for k in 0..d {
            x[k] = x0[k].max(lo[k]).min(hi[k]);
            basis[k] = NONE;
        }
    } else {
        for k in 0..d {
            let sg = first_sign(obj, nobj, k);
            if sg > 0.0 {
                x[k] = hi[k];
                basis[k] = hi_id[k];
            } else if sg < 0.0 {
                x[k] = lo[k];
                basis[k] = lo_id[k];
            } else {
                x[k] = 0.5 * (lo[k] + hi[k]);
                basis[k] = NONE;
            }
        }
    }
    for i in 0..m {
        let ri = rows[i];
        let mut v = -ri.b;
        for l in 0..d {
            v += ri.a[l] * x[l];
        }
        if v <= eps {
            continue;
        }
        // Violated: the new optimum lies on a_i·x = b_i. Eliminate the largest coefficient.
        let mut k = 0;
        let mut big = 0.0;
        for l in 0..d {
            if ri.a[l].abs() > big {
                big = ri.a[l].abs();
                k = l;
            }
        }
        if big <= TINY {
            conflict.push(ri.id);
            return false; // constant row 0 ≤ b < −eps
        }
        // x_k = c0 + Σ_{l≠k} q_l x_l  (q indexed in the reduced numbering)
        let inv = 1.0 / ri.a[k];
        let c0 = ri.b * inv;
        let mut q = [0.0; MAXD];
        let mut map = [0usize; MAXD];
        let dd = D.saturating_sub(1);
        let mut j = 0;
        for l in 0..d {
            if l != k {
                q[j] = -ri.a[l] * inv;
                map[j] = l;
                j += 1;
            }
        }
        let next = &mut rest[0];
        let mut m2 = 0;
        let mut push = |a: &[f64; MAXD], b: f64, id: u16, next: &mut [Row; MAXROWS]| {
            if m2 >= MAXROWS {
                return;
            }
            let mut nrm: f64 = 0.0;
            for l in 0..dd {
                nrm = nrm.max(a[l].abs());
            }
            let r = &mut next[m2];
            if nrm > TINY {
                let f = 1.0 / nrm;
                for l in 0..dd {
                    r.a[l] = a[l] * f;
                }
                r.b = b * f;
            } else {
                for l in 0..dd {
                    r.a[l] = 0.0;
                }
                r.b = b;
            }
            r.id = id;
            m2 += 1;
        };
        // Box rows of x_k first (they are always present).
        let mut a2 = [0.0; MAXD];
        a2[..dd].copy_from_slice(&q[..dd]);
        push(&a2, hi[k] - c0, hi_id[k], next);
        for l in 0..dd {
            a2[l] = -q[l];
        }
        push(&a2, c0 - lo[k], lo_id[k], next);
        for rj in rows.iter().take(i) {
            let ak = rj.a[k];
            for l in 0..dd {
                a2[l] = rj.a[map[l]] + ak * q[l];
            }
            push(&a2, rj.b - ak * c0, rj.id, next);
        }
        let mut lo2 = [0.0; MAXD];
        let mut hi2 = [0.0; MAXD];
        let mut lid2 = [NONE; MAXD];
        let mut hid2 = [NONE; MAXD];
        for l in 0..dd {
            lo2[l] = lo[map[l]];
            hi2[l] = hi[map[l]];
            lid2[l] = lo_id[map[l]];
            hid2[l] = hi_id[map[l]];
        }
        // The objectives one level down; a feasibility problem (no objective) has none to
        // project, and skips zeroing the array at every level.
        let mut obj_store;
        let obj2: &[[f64; MAXD]; MAXD + 1] = if nobj == 0 {
            &NO_OBJECTIVE
        } else {
            obj_store = [[0.0; MAXD]; MAXD + 1];
            for o in 0..nobj {
                let ck = obj[o][k];
                for l in 0..dd {
                    obj_store[o][l] = obj[o][map[l]] + ck * q[l];
                }
            }
            &obj_store
        };
        let mut x2 = [0.0; MAXD];
        let mut b2 = [NONE; MAXD];
        // Without objectives, the level below starts where this one stands (any start is
        // exact there too).
        let mut s2 = [0.0; MAXD];
        for l in 0..dd {
            s2[l] = x[map[l]];
        }
        let start2 = (start.is_some() && nobj == 0).then_some(&s2);
        if !rec(
            rest, m2, dd, &lo2, &hi2, &lid2, &hid2, obj2, nobj, eps, start2, &mut x2, &mut b2,
            conflict,
        ) {
            conflict.push(ri.id);
            return false;
        }
        let mut xk = c0;
        for l in 0..dd {
            x[map[l]] = x2[l];
            xk += q[l] * x2[l];
        }
        x[k] = xk;
        basis[..dd].copy_from_slice(&b2[..dd]);
        basis[dd] = ri.id;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_2d() {
        // maximise x + y in [0,1]² with x + y ≤ 1.5 and x ≤ 0.8
        let mut lp = Lp::new();
        lp.d = 2;
        lp.lo = [0.0; MAXD];
        lp.hi = [1.0; MAXD];
        lp.obj[0][0] = 1.0;
        lp.obj[0][1] = 1.0;
        lp.obj[1][0] = 1.0;
        lp.nobj = 2;
        let mut a = [0.0; MAXD];
        a[0] = 1.0;
        a[1] = 1.0;
        lp.push(&a, 1.5, 0);
        a[1] = 0.0;
        lp.push(&a, 0.8, 1);
        let mut x = [0.0; MAXD];
        let mut b = [NONE; MAXD];
        assert!(lp.solve(&mut x, &mut b));
        assert!(
            (x[0] - 0.8).abs() < 1e-12 && (x[1] - 0.7).abs() < 1e-12,
            "{x:?}"
        );
        // infeasible: x + y ≥ 1.7
        a[0] = -1.0;
        a[1] = -1.0;
        lp.push(&a, -1.7, 2);
        assert!(!lp.solve(&mut x, &mut b));
    }

    #[test]
    fn cube_3d() {
        // maximise z s.t. z ≤ x, z ≤ y, x + y ≤ 1 in [-5,5]³: z = 0.5
        let mut lp = Lp::new();
        lp.d = 3;
        lp.lo = [-5.0; MAXD];
        lp.hi = [5.0; MAXD];
        lp.obj[0][2] = 1.0;
        lp.nobj = 1;
        lp.push(&[-1.0, 0.0, 1.0], 0.0, 0);
        lp.push(&[0.0, -1.0, 1.0], 0.0, 1);
        lp.push(&[1.0, 1.0, 0.0], 1.0, 2);
        let mut x = [0.0; MAXD];
        let mut b = [NONE; MAXD];
        assert!(lp.solve(&mut x, &mut b));
        assert!((x[2] - 0.5).abs() < 1e-12, "{x:?}");
        let mut ids: Vec<u16> = b[..3].to_vec();
        ids.sort();
        assert_eq!(ids, vec![0, 1, 2]);
    }

    /// The conflict set of an infeasible LP is an infeasible subsystem: the LP of those rows
    /// alone (with the same box) is infeasible too, on random 2- to 5-dimensional LPs.
    #[test]
    fn the_conflict_set_is_infeasible_alone() {
        let mut rng = cablespace_model::rng::SplitMix64::new(5);
        let (mut infeasible, mut checked) = (0, 0);
        for case in 0..4000 {
            let d = 2 + case % 4;
            let mut lp = Lp::new();
            lp.d = d;
            for k in 0..d {
                lp.lo[k] = rng.range(-1.0, 0.0);
                lp.hi[k] = rng.range(0.0, 1.0);
                lp.lo_id[k] = 100 + k as u16;
                lp.hi_id[k] = 200 + k as u16;
            }
            let m = 4 + rng.below(10);
            let mut rows = Vec::new();
            for id in 0..m {
                let a: Vec<f64> = (0..MAXD).map(|_| rng.range(-1.0, 1.0)).collect();
                let b = rng.range(-0.8, 0.3);
                lp.push(&a, b, id as u16);
                rows.push((a, b));
            }
            let (mut x, mut basis) = ([0.0; MAXD], [NONE; MAXD]);
            if lp.solve(&mut x, &mut basis) {
                continue;
            }
            infeasible += 1;
            assert!(
                lp.n_conflict >= 1 && lp.n_conflict <= d + 1,
                "case {case}: {}",
                lp.n_conflict
            );
            let ids = &lp.conflict[..lp.n_conflict];
            let mut sub = Lp::new();
            sub.d = d;
            sub.lo = lp.lo;
            sub.hi = lp.hi;
            for &id in ids.iter().filter(|&&id| (id as usize) < m) {
                let (a, b) = &rows[id as usize];
                sub.push(a, *b, id);
            }
            assert!(
                !sub.solve(&mut x, &mut basis),
                "case {case}: {ids:?} alone is feasible"
            );
            checked += 1;
        }
        assert!(
            infeasible > 500 && checked == infeasible,
            "{infeasible} {checked}"
        );
    }

    /// A start anywhere ([`Lp::start`], clamped into the box, and carried down the
    /// recursion) decides every feasibility LP as the default start does, on random 2- to
    /// 6-dimensional LPs, near-infeasible ones included (right-hand sides shrunk toward the
    /// edge of feasibility); only LPs within 10⁻⁷ of the edge may differ, and those are
    /// left out. A feasible answer satisfies every row (within eps) and the box; an
    /// infeasible one names a conflict set that is infeasible alone.
    #[test]
    fn any_start_decides_as_the_default_start() {
        let mut rng = cablespace_model::rng::SplitMix64::new(11);
        let (mut feasible, mut infeasible, mut edge) = (0, 0, 0);
        for case in 0..6000 {
            let d = 2 + case % 5;
            let m = 4 + rng.below(12);
            let mut rows = Vec::new();
            let (mut lo, mut hi) = ([0.0; MAXD], [0.0; MAXD]);
            for k in 0..d {
                lo[k] = rng.range(-1.0, 0.0);
                hi[k] = rng.range(0.0, 1.0);
            }
            let shift = rng.range(-0.6, 0.3) * (case % 3) as f64;
            for _ in 0..m {
                let a: Vec<f64> = (0..MAXD).map(|_| rng.range(-1.0, 1.0)).collect();
                rows.push((a, rng.range(-0.3, 0.3) + shift));
            }
            let build = |db: f64, start: Option<[f64; MAXD]>| {
                let mut lp = Lp::new();
                lp.d = d;
                lp.lo = lo;
                lp.hi = hi;
                for k in 0..d {
                    lp.lo_id[k] = 100 + k as u16;
                    lp.hi_id[k] = 200 + k as u16;
                }
                for (id, (a, b)) in rows.iter().enumerate() {
                    lp.push(a, b + db, id as u16);
                }
                lp.start = start;
                lp
            };
            let solve = |lp: &mut Lp| {
                let (mut x, mut basis) = ([0.0; MAXD], [NONE; MAXD]);
                let ok = lp.solve(&mut x, &mut basis);
                (ok, x)
            };
            let (default, _) = solve(&mut build(0.0, None));
            if solve(&mut build(1e-7, None)).0 != solve(&mut build(-1e-7, None)).0 {
                edge += 1;
                continue;
            }
            for _ in 0..4 {
                // Starts inside the box and beyond it.
                let start: [f64; MAXD] = std::array::from_fn(|_| rng.range(-1.5, 1.5));
                let mut lp = build(0.0, Some(start));
                let (ok, x) = solve(&mut lp);
                assert_eq!(ok, default, "case {case}: start {start:?}");
                if ok {
                    for k in 0..d {
                        assert!(
                            x[k] >= lo[k] - 1e-12 && x[k] <= hi[k] + 1e-12,
                            "case {case}"
                        );
                    }
                    for r in &lp.rows()[..lp.m] {
                        let v: f64 = (0..d).map(|l| r.a[l] * x[l]).sum();
                        assert!(v <= r.b + 1e-9, "case {case}: row {} by {}", r.id, v - r.b);
                    }
                } else {
                    let ids: Vec<u16> = lp.conflict[..lp.n_conflict].to_vec();
                    let mut sub = build(0.0, None);
                    sub.m = 0;
                    for &id in ids.iter().filter(|&&id| (id as usize) < m) {
                        let (a, b) = &rows[id as usize];
                        sub.push(a, *b, id);
                    }
                    assert!(!solve(&mut sub).0, "case {case}: {ids:?} alone is feasible");
                }
            }
            if default {
                feasible += 1;
            } else {
                infeasible += 1;
            }
        }
        assert!(
            feasible > 1000 && infeasible > 1000 && edge < 100,
            "{feasible} feasible, {infeasible} infeasible, {edge} at the edge"
        );
    }
}
