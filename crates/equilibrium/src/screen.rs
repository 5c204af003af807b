//! The sound screen (docs/model.md §9): a linear test that proves "no orientation within
//! θ_max balances the plate with tensions within bounds" at a position, before any
//! nonlinear solve.
//!
//! For every rotation R of angle θ ≤ θ_max about R0, each anchor moves by
//! |R b − R0 b| = 2 sin(θ/2)|b| =: δ ≤ δ_max, and the cable vector x with it; for ℓ0 > δ the
//! direction turns by at most asin(δ/ℓ0) (the tangent from the origin to the ball of radius
//! δ about x). Every component of every cable column [u ; r × u] then moves by a bound of
//! its own (`column_change`: the change of u along u is second order), and the weight's
//! moment by 2 sin(θ/2)|c|·|W × e_k| on axis k. So any equilibrium M(R) t̄ + w′(R) = 0 with t̄
//! in bounds satisfies |M(R0) t̄ + w′(R0)|_k ≤ β_k, with β_k these bounds weighted by the
//! tensions (docs/model.md §9). The screen asks whether any t̄ in the bounds (widened by the
//! tolerance) meets that band: an LP, solved exactly by the feasibility crate's Seidel LP.
//! Only an infeasible LP, relaxed by [`RELAX`] (and its rows by the largest residual a
//! reported equilibrium may have, [`RESIDUAL_MAX`]), rejects.
//!
//! Certificate pool: most cells' LPs are infeasible, and cells of nearby points of one
//! arrangement fail for the same reason. When an LP fails, the constraints its recursion
//! found in conflict ([`Lp::conflict`]) give the multipliers of a Farkas certificate λ of
//! the rows ([`CellBand::certifies`] checks it: h(λ) > 0 beyond rounding and beyond the LP's
//! own tolerance); the verified certificates of the arrangement are kept, and a later cell
//! that one of them certifies is rejected without solving its LP. A certificate is a proof,
//! and it only rejects what the LP rejects, so the pool changes no verdict (tested against
//! a screen that solves every LP).

use crate::pose::Pose;
use crate::regular::{angle_of_chord, regular_cell};
use crate::setup::Setup;
use crate::verify::RESIDUAL_MAX;
use cablespace_feasibility::MAX_CABLES;
use cablespace_feasibility::seidel::{Lp, MAXD, MAXROWS, NONE};
use nalgebra::{Vector3, Vector6};

/// How much the screen LP is relaxed (non-dimensional: rows and bounds, in units of F): a
/// point is rejected only when even the relaxed LP is infeasible, far beyond its rounding.
pub const RELAX: f64 = 1e-9;

/// The screen and its counters.
pub struct Screen {
    lp: Lp,
    /// Points screened.
    pub tested: u64,
    /// Points rejected (certainly infeasible).
    pub rejected: u64,
    /// Of those, the points that needed the 27 cells.
    pub cells: u64,
    /// Cells screened (the balls and the branch and bounds' cubes; a cube the regularity
    /// test proves builds no LP).
    pub lps: u64,
    /// Of those, the cells rejected by a Farkas certificate found without solving the LP.
    pub certified: u64,
    /// Cells proved to hold no equilibrium at all ([`crate::regular::regular_cell`]): cubes
    /// of the branch and bounds (before their LP), balls (after a feasible LP), and the
    /// scans' undecided cubes ([`Screen::drop_regular`]; those are not counted in `lps`).
    pub regular: u64,
    /// Whether certificates are pooled (on by default; off, every cell's LP is solved: the
    /// tests' reference for the pool).
    pub pooling: bool,
    stack: Vec<(Vector3<f64>, f64, usize)>,
    /// Scratch for the cubes [`Screen::rejects_cells`] leaves undecided.
    left: Vec<(Vector3<f64>, f64)>,
    /// The centre of the last-level cube at which the branch and bound
    /// ([`Screen::uncertain_cells`]) or [`Screen::holds_chain`] last stopped for this
    /// arrangement (perhaps at an earlier point than the last one, when SQP settled the points
    /// since): a hint for both at the next point, which only changes how fast they decide.
    pub last_stop: Option<Vector3<f64>>,
    /// Whether the last point solved for this arrangement was feasible: set by the solver,
    /// a hint for the order of its stages (reset with the pool, so the arrangement's own).
    pub last_found: bool,
    band: CellBand,
    /// The solution of the last LP found feasible for this arrangement (when `has_hint`):
    /// where the next LP starts ([`Lp::start`]; the box's centre before the first, which
    /// still makes each level of its recursion start where the level above stands). Any
    /// start decides as any other, so this changes how fast, not what, the LPs decide.
    hint: [f64; MAXD],
    has_hint: bool,
    /// Certificates learnt for the current arrangement (a ring, cleared when the setup
    /// changes). A certificate only ever rejects a cell whose LP is infeasible beyond the
    /// LP's own tolerance ([`CellBand::certifies`]), so the pool saves LPs without changing
    /// a verdict.
    pool: [Vector6<f64>; POOL],
    n_pool: usize,
    /// The exits and anchors of the setup the pool belongs to.
    key: [(Vector3<f64>, Vector3<f64>); crate::setup::MAX_CABLES],
    /// The order the LP's 12 rows are pushed in (their ids): the rows of the last failed
    /// LPs' conflicts first (move to front), so that Seidel's recursion meets them early.
    /// Reset with the pool, so a verdict depends only on the arrangement's own points.
    order: [u8; 12],
}

/// The screen LP's rows in their natural order.
pub const IDENTITY: [u8; 12] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11];

/// Certificates kept per arrangement, the one that last held at the front. Four: a cell
/// that none of them certifies seldom meets an older one that does, and every failed check
/// is spent. Counted (instructions, one thread): with 16, 2.9 % more on a shard of the
/// reduced equilibrium search and 4.8 % more in exact top-K evaluations; with 2 or 6,
/// 0.2–1.5 % more than with 4.
const POOL: usize = 4;
/// Ids of the screen LP's box bounds (its rows are 0..12).
const LO_ID: usize = 16;
const HI_ID: usize = 24;

/// The data of one cell's screen LP, in its non-dimensional units: the box lo ≤ t̄ ≤ hi and
/// the rows σ(M_r t̄ + w_r) − E_r t̄ ≤ b0_r for σ = ±1, r = 1..6 (E_r = `e[r]`, per effective
/// cable: the bound on how much its column's row r moves over the cell).
#[derive(Debug, Clone, Copy, Default)]
pub struct CellBand {
    n: usize,
    /// The effective columns M (scaled), the first `n`.
    m: [Vector6<f64>; MAXD],
    w: Vector6<f64>,
    lo: [f64; MAXD],
    hi: [f64; MAXD],
    e: [[f64; MAXD]; 6],
    b0: [f64; 6],
    /// The factor each row was scaled by when pushed (its id's entry).
    f: [f64; 12],
    /// The LP's feasibility tolerance on its scaled rows.
    eps: f64,
}

impl CellBand {
    /// h(λ) = min over the box of (Mᵀλ − Eᵀ|λ|)·t̄ + λ·w − |λ|·b0 (the combination of the
    /// rows with the non-negative multipliers max(±λ_r, 0)), and a bound on its rounding.
    pub fn value(&self, lambda: &Vector6<f64>) -> (f64, f64) {
        let (mut h, mut size) = (0.0, 0.0);
        for k in 0..self.n {
            let mut c = 0.0;
            let col = &self.m[k];
            for r in 0..6 {
                c += lambda[r] * col[r] - lambda[r].abs() * self.e[r][k];
            }
            let v = (c * self.lo[k]).min(c * self.hi[k]);
            h += v;
            size += c.abs() * self.lo[k].abs().max(self.hi[k].abs());
        }
        for r in 0..6 {
            h += lambda[r] * self.w[r] - lambda[r].abs() * self.b0[r];
            size += (lambda[r] * self.w[r]).abs() + lambda[r].abs() * self.b0[r];
        }
        (h, size)
    }

    /// Whether λ is a Farkas certificate of the LP's infeasibility: h(λ) > 0 by far more than
    /// its rounding (10⁻⁹ of the magnitudes summed). Then no t̄ in the box satisfies the rows
    /// (every such t̄ would give h(λ) ≤ 0), so the cell holds no balanced orientation.
    pub fn certifies(&self, lambda: &Vector6<f64>) -> bool {
        let (h, size) = self.value(lambda);
        // Beyond rounding, and beyond what the LP's own tolerance (`eps` on each row scaled
        // by its factor f) could absorb: a cell this rejects, the LP rejects too, so the
        // verdicts do not depend on which certificates a pool holds.
        let mut slack = 0.0;
        for r in 0..6 {
            let f = self.f[2 * r].min(self.f[2 * r + 1]);
            slack += lambda[r].abs() / f;
        }
        h.is_finite() && h > 1e-9 * size + self.eps * slack
    }
}

impl std::fmt::Debug for Screen {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Screen")
            .field("tested", &self.tested)
            .field("rejected", &self.rejected)
            .field("cells", &self.cells)
            .finish()
    }
}

impl Default for Screen {
    fn default() -> Self {
        Screen::new()
    }
}

impl Screen {
    /// A fresh screen.
    pub fn new() -> Screen {
        Screen {
            lp: Lp::new(),
            tested: 0,
            rejected: 0,
            cells: 0,
            lps: 0,
            certified: 0,
            regular: 0,
            pooling: true,
            stack: Vec::with_capacity(64),
            left: Vec::with_capacity(64),
            last_stop: None,
            last_found: false,
            band: CellBand::default(),
            hint: [0.0; MAXD],
            has_hint: false,
            pool: [Vector6::zeros(); POOL],
            n_pool: 0,
            key: [(Vector3::zeros(), Vector3::zeros()); crate::setup::MAX_CABLES],
            order: IDENTITY,
        }
    }

    /// Builds the screen LP into `lp` for the orientations R with |R b − R_c b| ≤ `chord`·|b|
    /// for every b, R_c the orientation of `pose` (the plate at the cell's centre): variables t̄/F (box = the tension bounds widened
    /// by `tol` and [`RELAX`]), rows ±(M0 t̄ + w0′) − E|t̄| ≤ e0 (widened by [`RELAX`] and
    /// [`RESIDUAL_MAX`]).
    /// `false` when it cannot be built (a cable shorter than the anchor displacement, or
    /// more than [`MAXD`] effective cables): then nothing is proved. The LP's data also go to
    /// `band`, for [`CellBand::certifies`]. The rows are pushed in `order` (row ids
    /// 2r + (σ < 0); [`IDENTITY`] is their natural order).
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        lp: &mut Lp,
        s: &Setup,
        pose: &Pose,
        tol: f64,
        chord: f64,
        band: &mut CellBand,
        order: &[u8; 12],
    ) -> bool {
        if s.n_eff > MAXD || 12 > MAXROWS {
            return false;
        }
        // Per cable j and world axis k: bounds on |Δu_k| (force rows) and |Δ(r × u)_k|
        // (moment rows, in m) over the cell ([`column_change`]).
        let mut ecol = [[0.0; 6]; MAX_CABLES];
        for j in 0..s.n {
            let delta = chord * s.anchor[j].norm();
            let l0 = pose.len[j];
            if !(delta < l0) {
                return false;
            }
            ecol[j] = column_change(&pose.u[j], &pose.r[j], delta / l0, delta);
        }
        let inv_f = 1.0 / s.force;
        let inv_fl = inv_f / s.length;
        // e0: the parts of the bound that do not scale with t̄ (gravity moment, the fixed
        // strand differences), in N and N·m. The weight W's moment (R c) × W changes by
        // Δ(Rc) × W with |Δ(Rc)| ≤ chord·|c|: component k at most chord·|c|·|W × e_k|.
        let mut e0 = [0.0; 6];
        let cw = chord * s.com.norm();
        for k in 0..3 {
            let w2 = s.weight.norm_squared() - s.weight[k] * s.weight[k];
            e0[3 + k] = cw * w2.max(0.0).sqrt();
        }
        // Per effective cable: the row bounds of its column change (scaled: moment rows
        // divided by L).
        let mut e = [[0.0; MAXD]; 6];
        lp.d = s.n_eff;
        lp.m = 0;
        lp.nobj = 0;
        for k in 0..s.n_eff {
            let mut ek = [0.0; 6];
            if k < s.n_loops {
                let (a, b) = (2 * k, 2 * k + 1);
                let half = s.diff[k].abs() / 2.0;
                for r in 0..6 {
                    ek[r] = ecol[a][r] + ecol[b][r];
                    e0[r] += half * ek[r];
                }
            } else {
                ek = ecol[2 * s.n_loops + (k - s.n_loops)];
            }
            let lo = (s.lo[k] - tol) * inv_f - RELAX;
            let hi = (s.hi[k] + tol) * inv_f + RELAX;
            if !(lo <= hi) {
                return false;
            }
            lp.lo[k] = lo;
            lp.hi[k] = hi;
            lp.lo_id[k] = (LO_ID + k) as u16;
            lp.hi_id[k] = (HI_ID + k) as u16;
            // |t̄| ≤ t̄ + 2 max(0, −lo): a negative lower bound adds a constant.
            let neg = 2.0 * (-lo).max(0.0) * s.force;
            for r in 0..6 {
                e[r][k] = if r < 3 { ek[r] } else { ek[r] / s.length };
                e0[r] += ek[r] * neg;
            }
        }
        for (r, v) in e0.iter_mut().enumerate() {
            *v *= if r < 3 { inv_f } else { inv_fl };
        }
        band.n = s.n_eff;
        band.eps = lp.eps;
        for k in 0..s.n_eff {
            band.m[k] = pose.column(k);
        }
        band.w = pose.w;
        band.lo = lp.lo;
        band.hi = lp.hi;
        band.e = e;
        for r in 0..6 {
            // RESIDUAL_MAX too: a reported equilibrium may leave a residual that large in
            // any row (scaled like these rows), so the band must admit it — then a rejected
            // cell holds no orientation a solver could accept, not merely no exact one.
            band.b0[r] = e0[r] * (1.0 + 1e-9) + RELAX + RESIDUAL_MAX;
        }
        let mut a = [0.0; MAXD];
        for &id in order {
            let id = id as usize;
            let (r, sign) = (id / 2, if id.is_multiple_of(2) { 1.0 } else { -1.0 });
            for k in 0..s.n_eff {
                a[k] = sign * band.m[k][r] - e[r][k];
            }
            band.f[id] = lp.push(&a, band.b0[r] - sign * pose.w[r], id as u16);
        }
        true
    }

    /// Whether the screen proves that no orientation within θ_max balances the plate at `p`
    /// with tensions in bounds (tolerance `tol`, N). `false` means "not proved", never
    /// "feasible".
    ///
    /// First the whole ball |φ| ≤ θ_max (chord 2 sin(θ_max/2)); if that is not enough, the
    /// ball is covered by the 27 cubes of a 3×3×3 grid over [−θ_max, θ_max]³, each screened
    /// about its centre φ_c with chord ρ = its circumradius: for |φ − φ_c| ≤ ρ,
    /// ‖exp(\[φ\]×) − exp(\[φ_c\]×)‖ ≤ |φ − φ_c| (skew generators), so every anchor moves by at
    /// most ρ|b|. The point is rejected when every cube is.
    pub fn rejects(&mut self, s: &Setup, p: &Vector3<f64>, tol: f64) -> bool {
        if self.rejects_ball(s, p, tol) {
            return true;
        }
        let theta = s.tilt_max * (1.0 + 1e-9);
        let side = 2.0 * theta / 3.0;
        let rho = side * 3f64.sqrt() / 2.0 * (1.0 + 1e-9);
        // The centre cube first: the likeliest to hold an equilibrium.
        for k in [
            13usize, 4, 10, 12, 14, 16, 22, 0, 1, 2, 3, 5, 6, 7, 8, 9, 11, 15, 17, 18, 19, 20, 21,
            23, 24, 25, 26,
        ] {
            let c = grid_cube(k, side);
            if !self.rejects_cell(s, p, tol, &c, rho) {
                return false;
            }
        }
        self.rejected += 1;
        self.cells += 1;
        true
    }

    /// Whether the whole ball |φ| ≤ θ_max is rejected (the first test of
    /// [`Screen::rejects`]).
    pub fn rejects_ball(&mut self, s: &Setup, p: &Vector3<f64>, tol: f64) -> bool {
        self.tested += 1;
        self.begin(s);
        let theta = s.tilt_max * (1.0 + 1e-9);
        let whole = 2.0 * (theta / 2.0).min(std::f64::consts::FRAC_PI_2).sin();
        let r = self.rejects_cell_in_order(s, p, tol, &Vector3::zeros(), whole, false);
        self.rejected += r as u64;
        r
    }

    /// Branch and bound over the tilt ball: the cubes of a 3×3×3 grid over
    /// [−θ_max, θ_max]³ (those that meet the ball), each screened about its centre with
    /// its circumradius, the ones not rejected split in 8, down to `depth` splits. `true`
    /// when every cube is rejected: then no admissible orientation lies within θ_max. It
    /// stops at the first cube of the last level that is not rejected, or after `budget`
    /// LPs, and then proves nothing (`false`).
    pub fn rejects_cells(
        &mut self,
        s: &Setup,
        p: &Vector3<f64>,
        tol: f64,
        depth: usize,
        budget: usize,
    ) -> bool {
        let mut out = std::mem::take(&mut self.left);
        let rejected = self.uncertain_cells(s, p, tol, depth, budget, &mut out);
        self.left = out;
        rejected
    }

    /// [`Screen::rejects_cells`], telling where it stopped: `true` when every cube is
    /// rejected (no admissible orientation lies within θ_max); otherwise `out` (cleared
    /// first) holds the cube it stopped at (the first of the last level not rejected, or the
    /// first beyond the budget) and every cube still on its stack (centre, half side).
    /// Every admissible orientation within θ_max then lies in a cube of `out`: the cubes of
    /// the tree cover the ball, and the ones screened before are rejected.
    pub fn uncertain_cells(
        &mut self,
        s: &Setup,
        p: &Vector3<f64>,
        tol: f64,
        depth: usize,
        budget: usize,
        out: &mut Vec<(Vector3<f64>, f64)>,
    ) -> bool {
        let theta = s.tilt_max * (1.0 + 1e-9);
        let h0 = theta / 3.0;
        self.stack.clear();
        out.clear();
        self.begin(s);
        // The cubes nearest the aim popped first, the likeliest to hold an equilibrium: the
        // cube where the previous point's branch and bound stopped (the surface of balance
        // moves little between neighbouring points), else the centre. A proof visits every
        // cube whatever the order, so the order changes only where a failing run stops.
        let aim = self.last_stop.unwrap_or_else(Vector3::zeros);
        let mut top = [(Vector3::zeros(), 0.0f64); 27];
        for (k, t) in top.iter_mut().enumerate() {
            let c = grid_cube(k, 2.0 * h0);
            *t = (c, (c - aim).norm_squared());
        }
        top.sort_by(|a, b| b.1.total_cmp(&a.1));
        for (c, _) in top {
            self.stack.push((c, h0, 0));
        }
        let mut lps = 0;
        while let Some((c, h, d)) = self.stack.pop() {
            // The cube's nearest point to the origin: skip cubes outside the ball.
            if nearest_distance(&c, h) > theta {
                continue;
            }
            lps += 1;
            if lps > budget {
                self.leave(c, h, theta, out);
                return false;
            }
            if self.rejects_cell(s, p, tol, &c, cube_chord(h)) {
                continue;
            }
            if d == depth {
                self.last_stop = Some(c);
                self.leave(c, h, theta, out);
                return false;
            }
            let q = h / 2.0;
            // Children nearest the aim popped first.
            let mut kids = [(Vector3::zeros(), 0.0f64); 8];
            for (kid, kc) in kids.iter_mut().zip(children(&c, q)) {
                *kid = (kc, (kc - aim).norm_squared());
            }
            kids.sort_by(|a, b| b.1.total_cmp(&a.1));
            for (kc, _) in kids {
                self.stack.push((kc, q, d + 1));
            }
        }
        out.is_empty()
    }

    /// Whether every admissible orientation within θ_max that could lie in `cubes` (centre,
    /// half side: a cover such as [`Screen::uncertain_cells`] leaves) is excluded: each cube
    /// is screened ([`Screen::rejects_cell`]) and, where it holds, split in 8 down to cubes of
    /// the grid's depth `depth` (half side θ_max/3/2^depth), depth first, the ones outside the
    /// ball skipped. `true` when every cube is rejected: with a cover, no admissible
    /// orientation lies within θ_max. `false` (nothing proved) at the first cube of that depth
    /// that holds, or after `budget` cells.
    pub fn rejects_cubes(
        &mut self,
        s: &Setup,
        p: &Vector3<f64>,
        tol: f64,
        cubes: &[(Vector3<f64>, f64)],
        depth: usize,
        budget: usize,
    ) -> bool {
        let theta = s.tilt_max * (1.0 + 1e-9);
        // The half side of the last level, with room for the halvings' rounding.
        let h_last = theta / 3.0 / (1u64 << depth) as f64 * (1.0 + 1e-6);
        self.begin(s);
        self.stack.clear();
        for &(c, h) in cubes.iter().rev() {
            self.stack.push((c, h, 0));
        }
        let mut lps = 0;
        while let Some((c, h, _)) = self.stack.pop() {
            if nearest_distance(&c, h) > theta {
                continue;
            }
            lps += 1;
            if lps > budget {
                return false;
            }
            if self.rejects_cell(s, p, tol, &c, cube_chord(h)) {
                continue;
            }
            if h <= h_last {
                return false;
            }
            let q = h / 2.0;
            for kc in children(&c, q).into_iter().rev() {
                self.stack.push((kc, q, 0));
            }
        }
        true
    }

    /// Drops from `cubes` (all but the first, the cube a branch and bound stopped at) the
    /// ones that [`regular_cell`] proves: they hold no equilibrium a solver could accept,
    /// so a scan restricted to the rest finds what it finds in all of them.
    pub fn drop_regular(
        &mut self,
        s: &Setup,
        p: &Vector3<f64>,
        cubes: &mut Vec<(Vector3<f64>, f64)>,
    ) {
        if cubes.len() < 2 {
            return;
        }
        let mut keep = 1;
        for i in 1..cubes.len() {
            let (c, h) = cubes[i];
            let held = Pose::new(s, p, &c)
                .is_some_and(|pose| regular_cell(s, &pose, angle_of_chord(cube_chord(h))));
            if held {
                self.regular += 1;
            } else {
                cubes[keep] = (c, h);
                keep += 1;
            }
        }
        cubes.truncate(keep);
    }

    /// Where the branch and bound stopped: the cube (`c`, `h`) and the stack's cubes that
    /// meet the ball of radius `theta`, into `out`.
    fn leave(&self, c: Vector3<f64>, h: f64, theta: f64, out: &mut Vec<(Vector3<f64>, f64)>) {
        out.push((c, h));
        out.extend(
            self.stack
                .iter()
                .filter(|(c, h, _)| nearest_distance(c, *h) <= theta)
                .map(|&(c, h, _)| (c, h)),
        );
    }

    /// Whether [`Screen::rejects_cells`] with the same `depth` certainly returns `false`,
    /// found cheaply: the cubes of its tree that contain `hint` (a cube of the 3×3×3 grid,
    /// its child, …, `depth` splits down) are all inside the ball and none is rejected. The
    /// branch and bound then reaches that last cube (and stops there) or runs out of budget
    /// before: `false` either way, whatever it visits first. A cube's verdict does not depend
    /// on the certificate pool (it only rejects what the LP rejects), so `true` here is
    /// exactly a `false` of [`Screen::rejects_cells`]; `false` here proves nothing.
    pub fn holds_chain(
        &mut self,
        s: &Setup,
        p: &Vector3<f64>,
        tol: f64,
        depth: usize,
        hint: &Vector3<f64>,
    ) -> bool {
        let theta = s.tilt_max * (1.0 + 1e-9);
        let h0 = theta / 3.0;
        self.begin(s);
        // The grid cube nearest the hint, then the child on the hint's side, as the branch
        // and bound computes them.
        let side = |x: f64| {
            if x < -h0 {
                0
            } else if x > h0 {
                2
            } else {
                1
            }
        };
        let k = side(hint.x) + 3 * side(hint.y) + 9 * side(hint.z);
        let (mut c, mut h) = (grid_cube(k, 2.0 * h0), h0);
        for d in 0..=depth {
            if d > 0 {
                let q = h / 2.0;
                let mut k = 0;
                for i in 0..3 {
                    if hint[i] > c[i] {
                        k |= 1 << i;
                    }
                }
                c = children(&c, q)[k];
                h = q;
            }
            if nearest_distance(&c, h) > theta {
                return false;
            }
            let rho = cube_chord(h);
            if self.rejects_cell(s, p, tol, &c, rho) {
                return false;
            }
        }
        self.last_stop = Some(c);
        true
    }

    /// Whether the cell of orientations within `chord` of `center` (as in [`Screen::build`])
    /// holds no balanced orientation with tensions in bounds: a pooled certificate, the
    /// regularity test ([`regular_cell`]: no equilibrium at all in the cell) or the LP proves
    /// it. A cube of the branch and bound.
    pub(crate) fn rejects_cell(
        &mut self,
        s: &Setup,
        p: &Vector3<f64>,
        tol: f64,
        center: &Vector3<f64>,
        chord: f64,
    ) -> bool {
        self.rejects_cell_in_order(s, p, tol, center, chord, true)
    }

    /// [`Screen::rejects_cell`], with the regularity test before the LP (`regular_first`)
    /// or, for the whole ball, after it. Either order gives the same verdict.
    fn rejects_cell_in_order(
        &mut self,
        s: &Setup,
        p: &Vector3<f64>,
        tol: f64,
        center: &Vector3<f64>,
        chord: f64,
        regular_first: bool,
    ) -> bool {
        self.lps += 1;
        let Some(pose) = Pose::new(s, p, center) else {
            return false;
        };
        // A cube of the branch and bound: the regularity test first (it proves most of the
        // cubes the LP proves and more, for half an LP's work, and needs no LP built). The
        // ball: the LP first, since the test seldom proves a cell that large.
        if regular_first && regular_cell(s, &pose, angle_of_chord(chord)) {
            self.regular += 1;
            return true;
        }
        if !Screen::build(
            &mut self.lp,
            s,
            &pose,
            tol,
            chord,
            &mut self.band,
            &self.order,
        ) {
            return false;
        }
        if self.certified() {
            self.certified += 1;
            return true;
        }
        let (mut x, mut basis) = ([0.0; MAXD], [NONE; MAXD]);
        self.lp.start = self.pooling.then(|| {
            if self.has_hint {
                self.hint
            } else {
                let lp = &self.lp;
                std::array::from_fn(|k| 0.5 * (lp.lo[k] + lp.hi[k]))
            }
        });
        let feasible = self.lp.solve(&mut x, &mut basis);
        if feasible {
            self.hint = x;
            self.has_hint = true;
        }
        if !feasible && self.pooling {
            self.learn();
            // The conflict's rows to the front, in the order the recursion found them.
            let lp = &self.lp;
            for &id in lp.conflict[..lp.n_conflict].iter().rev() {
                if let Some(i) = self.order.iter().position(|&o| o as u16 == id) {
                    self.order[..=i].rotate_right(1);
                }
            }
        }
        if feasible && !regular_first && regular_cell(s, &pose, angle_of_chord(chord)) {
            self.regular += 1;
            return true;
        }
        !feasible
    }

    /// Resets the pool, the hints and the row order when `s` is another arrangement than
    /// theirs.
    fn begin(&mut self, s: &Setup) {
        let mut same = true;
        for j in 0..crate::setup::MAX_CABLES {
            let k = if j < s.n {
                (s.exit[j], s.anchor[j])
            } else {
                (Vector3::zeros(), Vector3::zeros())
            };
            if self.key[j] != k {
                self.key[j] = k;
                same = false;
            }
        }
        if !same {
            self.n_pool = 0;
            self.has_hint = false;
            self.last_stop = None;
            self.last_found = false;
            self.order = IDENTITY;
        }
    }

    /// Whether a certificate of the pool ([`CellBand::certifies`]) proves the cell's LP
    /// infeasible without solving it.
    fn certified(&mut self) -> bool {
        if !self.pooling {
            return false;
        }
        let n = self.n_pool.min(POOL);
        // The one that held moves to the front: the next cells are likeliest to fail alike.
        match (0..n).find(|&i| self.band.certifies(&self.pool[i])) {
            Some(i) => {
                self.pool.swap(0, i);
                true
            }
            None => false,
        }
    }

    /// After the LP failed: the certificate of its conflict set ([`Lp::conflict`]), the
    /// non-negative multipliers y of the d + 1 conflicting constraints (rows and box bounds)
    /// with Σ y_i a_i = 0 and Σ y_i b_i < 0, as the row multipliers λ (the box's own share
    /// is recomputed by [`CellBand::value`]); added to the pool when it verifies.
    fn learn(&mut self) {
        let lp = &self.lp;
        let (n, d) = (lp.n_conflict, self.band.n);
        if n != d + 1 {
            return;
        }
        // The constraints a_i·t̄ ≤ b_i of the conflict set (a_i in the LP's variables).
        let mut a = [[0.0; MAXD]; MAXD + 2];
        let mut b = [0.0; MAXD + 2];
        for (i, &id) in lp.conflict[..n].iter().enumerate() {
            let id = id as usize;
            if id < 12 {
                let Some(row) = lp.rows()[..lp.m].iter().find(|r| r.id as usize == id) else {
                    return;
                };
                a[i][..d].copy_from_slice(&row.a[..d]);
                b[i] = row.b;
            } else if (LO_ID..LO_ID + d).contains(&id) {
                a[i][id - LO_ID] = -1.0;
                b[i] = -lp.lo[id - LO_ID];
            } else if (HI_ID..HI_ID + d).contains(&id) {
                a[i][id - HI_ID] = 1.0;
                b[i] = lp.hi[id - HI_ID];
            } else {
                return;
            }
        }
        let Some(mut y) = null_combination(&a, n, d) else {
            return;
        };
        if (0..n).map(|i| y[i] * b[i]).sum::<f64>() > 0.0 {
            for v in &mut y[..n] {
                *v = -*v;
            }
        }
        let big = y[..n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if y[..n].iter().any(|&v| v < -1e-9 * big) {
            return;
        }
        let mut lambda = Vector6::zeros();
        for (i, &id) in lp.conflict[..n].iter().enumerate() {
            let id = id as usize;
            if id < 12 {
                let m = y[i].max(0.0) * self.band.f[id];
                lambda[id / 2] += if id.is_multiple_of(2) { m } else { -m };
            }
        }
        if self.band.certifies(&lambda) {
            self.pool[self.n_pool % POOL] = lambda;
            self.n_pool += 1;
        }
    }
}

/// A unit vector y with Σ_i y_i a_i = 0 over the `n` = d + 1 constraints `a` in `d`
/// variables (the null vector of Aᵀ), when A has rank d. d = 5, the built-in robot's
/// screen, on fixed-size matrices; other dimensions on a small heap matrix (only after an
/// LP failed, which costs far more).
fn null_combination(a: &[[f64; MAXD]; MAXD + 2], n: usize, d: usize) -> Option<[f64; MAXD + 2]> {
    let mut y = [0.0; MAXD + 2];
    if d == 5 {
        let at = nalgebra::SMatrix::<f64, 6, 5>::from_fn(|i, k| a[i][k]);
        let v = Pose::motion_from(&at.qr().q())?;
        y[..6].copy_from_slice(v.as_slice());
        return Some(y);
    }
    let q = nalgebra::DMatrix::from_fn(n, d, |i, k| a[i][k]).qr().q();
    // y yᵀ = I − Q Qᵀ: the column of that projector with the largest diagonal.
    let (k, diag) = (0..n)
        .map(|k| (k, 1.0 - q.row(k).norm_squared()))
        .fold((0, -1.0), |m, x| if x.1 > m.1 { x } else { m });
    if !(diag > 1e-12) {
        return None;
    }
    let mut e = nalgebra::DVector::zeros(n);
    e[k] = 1.0;
    let v = &e - &q * (q.transpose() * &e);
    let norm = v.norm();
    if !(norm > 0.0) {
        return None;
    }
    for i in 0..n {
        y[i] = v[i] / norm;
    }
    Some(y)
}

/// The centre of cube `k` (0..27, x fastest) of the 3×3×3 grid of cubes of side `side`
/// centred on the origin (the tilt ball's first cover).
pub(crate) fn grid_cube(k: usize, side: f64) -> Vector3<f64> {
    Vector3::new(
        (k % 3) as f64 - 1.0,
        ((k / 3) % 3) as f64 - 1.0,
        (k / 9) as f64 - 1.0,
    ) * side
}

/// The centres of the 8 cubes of half side `q` that split the cube of half side 2q at `c`;
/// child k lies on the + side of axis i when bit i of k is set.
pub(crate) fn children(c: &Vector3<f64>, q: f64) -> [Vector3<f64>; 8] {
    std::array::from_fn(|k| {
        c + Vector3::new(
            if k & 1 == 0 { -q } else { q },
            if k & 2 == 0 { -q } else { q },
            if k & 4 == 0 { -q } else { q },
        )
    })
}

/// The largest distance between the unit vectors x/|x| and y/|y| when |y − x| ≤ s|x|, s < 1:
/// the angle between them is at most asin s (y on the tangent cone), so the distance is at
/// most 2 sin(asin(s)/2) = √(2 − 2√(1 − s²)) = s·√(2/(1 + √(1 − s²))), evaluated in the
/// last, cancellation-free form and widened by 10⁻¹² against its rounding (≤ s·1.0014 for
/// s ≤ 0.1, where the triangle bound gave 2s).
pub(crate) fn direction_chord(s: f64) -> f64 {
    s * (2.0 / (1.0 + (1.0 - s * s).sqrt())).sqrt() * (1.0 + 1e-12)
}

/// Bounds, per world axis k, on how much a cable's plate column [u ; r × u] changes when its
/// anchor r = R b moves by at most `delta` (m) and, with it, the cable vector x (length ℓ):
/// `s` = δ/ℓ < 1. The direction turns by α ≤ asin s, so u' = cos α'·u + sin α'·w with
/// α' ≤ α and w a unit vector ⊥ u: |Δu_k| ≤ s·√(1 − u_k²) + (1 − cos α)|u_k| (the change
/// along u is second order: a vertical cable's vertical component barely moves). The arm part
/// Δ(r × u) = Δr × u' + r × Δu: |(Δr × u')_k| ≤ δ·|u' × e_k| ≤ δ·min(1, √(1 − u_k²) + ε)
/// with ε = [`direction_chord`]`(s)` ≥ |Δu|, and |(r × Δu)_k| is at most
/// (1 − cos α)|(r × u)_k| plus s·|e_k × r|. Entries 0–2 force rows, 3–5 moment rows (m); widened by 10⁻¹² against
/// their rounding.
pub(crate) fn column_change(u: &Vector3<f64>, r: &Vector3<f64>, s: f64, delta: f64) -> [f64; 6] {
    let cos = (1.0 - s * s).sqrt();
    let one_minus_cos = s * s / (1.0 + cos);
    let eps = direction_chord(s);
    let ru = r.cross(u);
    let r2 = r.norm_squared();
    let mut e = [0.0; 6];
    for k in 0..3 {
        let perp = (1.0 - u[k] * u[k]).max(0.0).sqrt();
        e[k] = (s * perp + one_minus_cos * u[k].abs()) * (1.0 + 1e-12);
        let arm = (r2 - r[k] * r[k]).max(0.0).sqrt();
        e[3 + k] =
            (delta * (perp + eps).min(1.0) + one_minus_cos * ru[k].abs() + s * arm) * (1.0 + 1e-12);
    }
    e
}

/// The chord a cube of half side `h` is screened with: its circumradius, widened by 1e-9
/// (the branch and bounds and [`Screen::holds_chain`] must screen the same cells alike).
pub(crate) fn cube_chord(h: f64) -> f64 {
    h * 3f64.sqrt() * (1.0 + 1e-9)
}

/// The distance from the origin to the cube of half side `h` at `c` (the least tilt in it).
pub(crate) fn nearest_distance(c: &Vector3<f64>, h: f64) -> f64 {
    c.map(|x| (x.abs() - h).max(0.0)).norm()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose::exp_so3;
    use crate::test_support::unit;
    use cablespace_model::Robot;
    use cablespace_model::rng::Rng;

    /// The direction bound is sound and tight: a cable vector moved by at most s·ℓ turns its
    /// unit vector by at most `direction_chord(s)`, and a move on the tangent cone reaches it.
    #[test]
    fn the_direction_chord_is_sound_and_tight() {
        let mut rng = Rng::new(3);
        for _ in 0..20_000 {
            let s = rng.unit() * 0.9;
            let x = unit(&mut rng) * (0.5 + rng.unit() * 3.0);
            let d = unit(&mut rng) * (s * x.norm() * rng.unit().sqrt());
            let moved = (x + d).normalize() - x.normalize();
            assert!(
                moved.norm() <= direction_chord(s),
                "s {s}, moved {}",
                moved.norm()
            );
        }
        // The tangent move: y ⊥ (y − x), |y − x| = s|x|.
        let s = 0.3f64;
        let x = Vector3::new(0.0, 0.0, 2.0);
        let angle = s.asin();
        let y = Vector3::new(angle.sin(), 0.0, angle.cos()) * (2.0 * angle.cos());
        assert!(((y - x).norm() - s * 2.0).abs() < 1e-12);
        let moved = (y.normalize() - x.normalize()).norm();
        assert!(moved > direction_chord(s) * (1.0 - 1e-9), "{moved}");
        // Half the triangle bound 2s for small s.
        assert!(direction_chord(0.1) < 0.1 * 1.0015);
    }

    /// `column_change` bounds every component of a cable column's change [Δu ; Δ(r × u)] when
    /// the anchor moves by at most δ: random cables and moves, many on the bound's edge
    /// (|Δr| = δ), including nearly vertical and nearly horizontal cables.
    #[test]
    fn the_column_change_bounds_every_component() {
        let mut rng = Rng::new(5);
        let mut worst = [0.0f64; 6];
        for i in 0..50_000 {
            let mut u = unit(&mut rng);
            if i % 4 == 0 {
                u = (u * 0.02 + Vector3::z()).normalize();
            } else if i % 4 == 1 {
                u.z *= 0.01;
                u = u.normalize();
            }
            let len = 0.3 + rng.unit() * 3.0;
            let r = unit(&mut rng) * (0.02 + rng.unit() * 0.3);
            let delta = len * rng.unit() * 0.5;
            let step = if i % 2 == 0 { 1.0 } else { rng.unit() };
            let dr = unit(&mut rng) * (delta * step);
            let x = u * len;
            let (r1, u1) = (r + dr, (x - dr).normalize());
            let before = [u, r.cross(&u)];
            let after = [u1, r1.cross(&u1)];
            let e = column_change(&u, &r, delta / len, delta);
            for k in 0..6 {
                let change = (after[k / 3][k % 3] - before[k / 3][k % 3]).abs();
                assert!(
                    change <= e[k],
                    "case {i} row {k}: change {change} > bound {}",
                    e[k]
                );
                if e[k] > 0.0 {
                    worst[k] = worst[k].max(change / e[k]);
                }
            }
        }
        // Not vacuous: the bounds are approached on every row.
        assert!(worst.iter().all(|&w| w > 0.5), "{worst:?}");
    }

    /// A cell's band holds every orientation in it: for random arrangements, points, cubes
    /// and orientations φ in the cube (half of them its corners), every effective column
    /// changes from the cube's centre by at most its row bounds E (|M(φ) − M(φ_c)|_rk ≤
    /// E_rk) and w′ by at most e0 (|w′(φ) − w′(φ_c)|_r ≤ b0_r): the screen's soundness, row
    /// by row and column by column. The bounds are approached (not vacuous).
    #[test]
    fn a_cells_band_holds_every_orientation_in_it() {
        let robot = Robot::preset("ls2n-psw").unwrap();
        let total = robot.arrangements().count();
        let mut rng = Rng::new(11);
        let mut lp = Lp::new();
        let mut band = CellBand::default();
        let theta = 10f64.to_radians();
        let (mut checked, mut worst_col, mut worst_w) = (0, [0.0f64; 6], [0.0f64; 6]);
        let corner = |rng: &mut Rng, i: usize| {
            Vector3::from_fn(|_, _| {
                let x = rng.unit() * 2.0 - 1.0;
                if i.is_multiple_of(2) { x.signum() } else { x }
            })
        };
        for _ in 0..40 {
            let arr = robot.arrangement(rng.below(total)).unwrap();
            let s = Setup::new(&robot, &arr).unwrap();
            for _ in 0..20 {
                let p = robot
                    .workspace
                    .grid
                    .point(rng.below(robot.workspace.grid.len() as u64) as usize);
                let h = theta / 3.0 / (1u64 << rng.below(3)) as f64;
                let c = corner(&mut rng, 1) * theta;
                let Some(pose) = Pose::new(&s, &p, &c) else {
                    continue;
                };
                if !Screen::build(
                    &mut lp,
                    &s,
                    &pose,
                    1e-5,
                    cube_chord(h),
                    &mut band,
                    &IDENTITY,
                ) {
                    continue;
                }
                let Some(p0) = Pose::new(&s, &p, &c) else {
                    continue;
                };
                for i in 0..20 {
                    let off = corner(&mut rng, i) * h;
                    let Some(p1) = Pose::new(&s, &p, &(c + off)) else {
                        continue;
                    };
                    // The chord bound itself: ‖exp(φ) − exp(φ_c)‖₂ ≤ |φ − φ_c|.
                    let q = (exp_so3(&(c + off)) - exp_so3(&c))
                        .svd(false, false)
                        .singular_values
                        .max();
                    assert!(q <= off.norm() * (1.0 + 1e-12), "{q} > {}", off.norm());
                    for r in 0..6 {
                        for k in 0..s.n_eff {
                            let change = (p1.column(k)[r] - p0.column(k)[r]).abs();
                            assert!(
                                change <= band.e[r][k],
                                "{} row {r} column {k}: {change} > {}",
                                arr.id,
                                band.e[r][k]
                            );
                            worst_col[r] = worst_col[r].max(change / band.e[r][k]);
                        }
                        let change = (p1.w[r] - p0.w[r]).abs();
                        assert!(
                            change <= band.b0[r],
                            "{} row {r} of w′: {change} > {}",
                            arr.id,
                            band.b0[r]
                        );
                        worst_w[r] = worst_w[r].max(change / band.b0[r]);
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked > 5_000, "only {checked} orientations checked");
        println!("worst ratios: columns {worst_col:?}, w′ {worst_w:?}");
        assert!(worst_col.iter().all(|&w| w > 0.5), "{worst_col:?}");
        // The weight is vertical and the built-in wrist has no external moment: only the
        // horizontal moment rows of w′ move.
        assert!(worst_w[3] > 0.5 && worst_w[4] > 0.5, "{worst_w:?}");
    }
}
