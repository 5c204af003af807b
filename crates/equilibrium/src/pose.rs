//! The plate at a position p and orientation R = exp(\[φ\]×) R0 (docs/model.md §9): cable
//! columns, the effective columns M, the wrench w′, the equilibrium function
//! g(φ) = det[M | w′] and the effective tensions — in non-dimensional form.
//!
//! Non-dimensional form: forces in units of F ([`Setup::force`]), moments in units of F·L
//! ([`Setup::length`]). The verdicts then do not depend on the units of the config.

use crate::setup::{MAX_CABLES, Setup};
use nalgebra::{Matrix3, Matrix6, SMatrix, Vector3, Vector5, Vector6};

/// |g| / (Hadamard bound) below which the sign of g is rounding noise: the orientation is
/// examined as a possible equilibrium instead.
pub const G_NOISE: f64 = 1e-11;

/// Effective tensions (units of F) and the residual |M t̄ + w′|.
pub type Balance = (Vector5<f64>, f64);

/// The cables' plate columns at `L` orientations, \[cable\]\[row\]\[lane\]: the scratch of
/// [`Pose::g_normalised_lanes`].
pub type Lanes<const L: usize> = [[[f64; L]; 6]; MAX_CABLES];

/// 6×5 effective columns (n_eff = 5).
pub type Matrix6x5 = SMatrix<f64, 6, 5>;

/// Largest number of effective cables handled (the screen's and the region LP's dimension
/// limit, the feasibility crate's Seidel `MAXD`).
pub const MAX_EFF: usize = cablespace_feasibility::seidel::MAXD;

/// R = exp(\[φ\]×) (Rodrigues), exact for every angle.
pub fn exp_so3(phi: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = phi.norm_squared();
    let k = phi.cross_matrix();
    let (a, b) = if t2 < 1e-12 {
        // sin θ/θ and (1 − cos θ)/θ² by their series.
        (1.0 - t2 / 6.0, 0.5 - t2 / 24.0)
    } else {
        let t = t2.sqrt();
        (t.sin() / t, (1.0 - t.cos()) / t2)
    };
    Matrix3::identity() + k * a + k * k * b
}

/// The rotation vector of R (|φ| ≤ π), the inverse of [`exp_so3`].
pub fn log_so3(r: &Matrix3<f64>) -> Vector3<f64> {
    // sin θ · axis from the skew part, cos θ from the trace: atan2 stays finite for a
    // matrix a rounding away from orthonormal (acos of the trace alone would not).
    let v = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5;
    let sin = v.norm();
    let cos = 0.5 * (r.trace() - 1.0);
    if sin > 1e-9 || cos > 0.0 {
        let angle = sin.atan2(cos);
        return if sin > 0.0 {
            v * (angle / sin)
        } else {
            Vector3::zeros()
        };
    }
    // Near θ = π: the axis from the symmetric part.
    let rot = nalgebra::Rotation3::from_matrix(r);
    rot.scaled_axis()
}

/// The rotation nearest to `r` by Gram–Schmidt on its columns (for products of many small
/// rotations, which drift from orthonormal by rounding).
pub fn orthonormalize(r: &Matrix3<f64>) -> Matrix3<f64> {
    let x = r.column(0).normalize();
    let y = (r.column(1) - x * x.dot(&r.column(1))).normalize();
    let z = x.cross(&y);
    Matrix3::from_columns(&[x, y, z])
}

/// The plate at one pose.
#[derive(Debug, Clone, Copy)]
pub struct Pose {
    /// φ, the rotation vector of R R0ᵀ.
    pub phi: Vector3<f64>,
    /// R.
    pub rot: Matrix3<f64>,
    /// R b of each cable (F0).
    pub r: [Vector3<f64>; MAX_CABLES],
    /// u of each cable.
    pub u: [Vector3<f64>; MAX_CABLES],
    /// ℓ of each cable (m).
    pub len: [f64; MAX_CABLES],
    /// R c.
    pub rc: Vector3<f64>,
    /// M, scaled: rows 4–6 divided by L (its first 5 columns; see [`Pose::column`]).
    pub m: Matrix6x5,
    /// The effective columns beyond the fifth (n_eff ≥ 6, docs/model.md §9), scaled alike.
    pub extra: [Vector6<f64>; MAX_EFF - 5],
    /// w′ = w_g + Σ_i (d_i/2)(c_ia − c_ib), scaled: divided by F, rows 4–6 also by L.
    pub w: Vector6<f64>,
}

impl Pose {
    /// The pose of `s` at position `p` and rotation vector `phi`; `None` when a cable has
    /// zero length there (docs/model.md §3) or the numbers are not finite.
    pub fn new(s: &Setup, p: &Vector3<f64>, phi: &Vector3<f64>) -> Option<Pose> {
        Pose::build(s, p, exp_so3(phi) * s.r0, *phi)
    }

    /// The pose of `s` at position `p` and orientation `rot` (φ = log(R R0ᵀ)).
    pub fn at(s: &Setup, p: &Vector3<f64>, rot: &Matrix3<f64>) -> Option<Pose> {
        Pose::build(s, p, *rot, log_so3(&(rot * s.r0.transpose())))
    }

    fn build(s: &Setup, p: &Vector3<f64>, rot: Matrix3<f64>, phi: Vector3<f64>) -> Option<Pose> {
        let mut pose = Pose {
            phi,
            rot,
            r: [Vector3::zeros(); MAX_CABLES],
            u: [Vector3::zeros(); MAX_CABLES],
            len: [0.0; MAX_CABLES],
            rc: rot * s.com,
            m: Matrix6x5::zeros(),
            extra: [Vector6::zeros(); MAX_EFF - 5],
            w: Vector6::zeros(),
        };
        let mut col = [Vector6::zeros(); MAX_CABLES];
        for j in 0..s.n {
            let (r, u, len, c) = cable(s, p, &rot, j)?;
            pose.r[j] = r;
            pose.u[j] = u;
            pose.len[j] = len;
            col[j] = c;
        }
        pose.w = effective(s, &col, &pose.rc, &mut pose.m, &mut pose.extra);
        Some(pose)
    }

    /// [`Pose::g_normalised`] of the pose of `s` at `p` and rotation vector `phi`, NaN where
    /// [`Pose::new`] has no pose: the same arithmetic without building the pose (what the
    /// ray scans evaluate thousands of times per point).
    pub fn g_normalised_at(s: &Setup, p: &Vector3<f64>, phi: &Vector3<f64>) -> f64 {
        Pose::g_normalised_rot(s, p, &(exp_so3(phi) * s.r0))
    }

    /// [`Pose::g_normalised_at`] at the orientation `rot` = exp(\[φ\]×) R0 (given, for the
    /// scans' fixed samples, by a table: [`crate::scan::RayRotations`]).
    pub fn g_normalised_rot(s: &Setup, p: &Vector3<f64>, rot: &Matrix3<f64>) -> f64 {
        let rot = *rot;
        let mut col = [Vector6::zeros(); MAX_CABLES];
        for j in 0..s.n {
            match cable(s, p, &rot, j) {
                Some((_, _, _, c)) => col[j] = c,
                None => return f64::NAN,
            }
        }
        let mut m = Matrix6x5::zeros();
        let mut extra = [Vector6::zeros(); MAX_EFF - 5];
        let w = effective(s, &col, &(rot * s.com), &mut m, &mut extra);
        g_normalised(&m, &w)
    }

    /// [`Pose::g_normalised_rot`] at `L` orientations at once, bit for bit: the same
    /// operations in the same order, lane by lane, laid out so that the cables' arithmetic
    /// (rotation, direction, arm) runs on packed registers. For n_eff = 5 (other setups
    /// take the one-at-a-time path).
    ///
    /// `cols` is scratch for the cables' columns (lent by the caller, so that nothing is
    /// cleared per call).
    pub fn g_normalised_lanes<const L: usize>(
        s: &Setup,
        p: &Vector3<f64>,
        rots: &[Matrix3<f64>; L],
        cols: &mut Lanes<L>,
    ) -> [f64; L] {
        #[cfg(target_arch = "x86_64")]
        #[allow(unsafe_code)]
        if cablespace_cpu::Level::detected() >= cablespace_cpu::Level::Avx2 {
            // SAFETY: this CPU has AVX2 (just checked).
            return unsafe { Pose::g_normalised_lanes_avx2(s, p, rots, cols) };
        }
        Pose::g_normalised_lanes_body(s, p, rots, cols)
    }

    /// [`Pose::g_normalised_lanes`] compiled for AVX2 (the determinant's selects as blends):
    /// the same operations in the same order (Rust never fuses or reorders floating-point
    /// arithmetic), so the same values bit for bit.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[allow(unsafe_code)]
    unsafe fn g_normalised_lanes_avx2<const L: usize>(
        s: &Setup,
        p: &Vector3<f64>,
        rots: &[Matrix3<f64>; L],
        cols: &mut Lanes<L>,
    ) -> [f64; L] {
        Pose::g_normalised_lanes_body(s, p, rots, cols)
    }

    /// [`Pose::g_normalised_lanes`] without the AVX2 path, whatever the CPU (the tests
    /// compare both).
    pub fn g_normalised_lanes_portable<const L: usize>(
        s: &Setup,
        p: &Vector3<f64>,
        rots: &[Matrix3<f64>; L],
        cols: &mut Lanes<L>,
    ) -> [f64; L] {
        Pose::g_normalised_lanes_body(s, p, rots, cols)
    }

    #[inline(always)]
    fn g_normalised_lanes_body<const L: usize>(
        s: &Setup,
        p: &Vector3<f64>,
        rots: &[Matrix3<f64>; L],
        cols: &mut Lanes<L>,
    ) -> [f64; L] {
        if s.n_eff != 5 {
            return std::array::from_fn(|l| Pose::g_normalised_rot(s, p, &rots[l]));
        }
        let inv_l = 1.0 / s.length;
        let inv_f = 1.0 / s.force;
        let mut bad = [false; L];
        for j in 0..s.n {
            let b = s.anchor[j];
            let e = s.exit[j] - p;
            // r = R b as nalgebra's product: ((m₀b₀ + m₁b₁) + m₂b₂) per row.
            let mut r = [[0.0; L]; 3];
            for (k, rk) in r.iter_mut().enumerate() {
                for l in 0..L {
                    let m = &rots[l];
                    rk[l] = m[(k, 0)] * b.x + m[(k, 1)] * b.y + m[(k, 2)] * b.z;
                }
            }
            let mut x = [[0.0; L]; 3];
            for k in 0..3 {
                for l in 0..L {
                    x[k][l] = e[k] - r[k][l];
                }
            }
            let mut len = [0.0; L];
            for l in 0..L {
                len[l] = (x[0][l] * x[0][l] + x[1][l] * x[1][l] + x[2][l] * x[2][l]).sqrt();
                if !(len[l] >= cablespace_model::robot::MIN_CABLE_LENGTH) || !len[l].is_finite() {
                    bad[l] = true;
                }
            }
            let c = &mut cols[j];
            for k in 0..3 {
                for l in 0..L {
                    c[k][l] = x[k][l] / len[l];
                }
            }
            for l in 0..L {
                let (u0, u1, u2) = (c[0][l], c[1][l], c[2][l]);
                c[3][l] = (r[1][l] * u2 - r[2][l] * u1) * inv_l;
                c[4][l] = (r[2][l] * u0 - r[0][l] * u2) * inv_l;
                c[5][l] = (r[0][l] * u1 - r[1][l] * u0) * inv_l;
            }
        }
        let (com, wt) = (s.com, s.weight);
        // Plain loops, not `array::from_fn`: its closure was sometimes left out of line,
        // depending on how the crate's code units fell.
        let mut aa = [[[0.0f64; L]; 6]; 6];
        let mut bound = [0.0f64; L];
        for l in 0..L {
            // [M | w′] of this lane, columns first ([`effective`], [`det`]), in its lane.
            let m = &rots[l];
            let rc = [
                m[(0, 0)] * com.x + m[(0, 1)] * com.y + m[(0, 2)] * com.z,
                m[(1, 0)] * com.x + m[(1, 1)] * com.y + m[(1, 2)] * com.z,
                m[(2, 0)] * com.x + m[(2, 1)] * com.y + m[(2, 2)] * com.z,
            ];
            let wm = [
                (rc[1] * wt.z - rc[2] * wt.y) * inv_l,
                (rc[2] * wt.x - rc[0] * wt.z) * inv_l,
                (rc[0] * wt.y - rc[1] * wt.x) * inv_l,
            ];
            let mut w = [
                wt.x * inv_f,
                wt.y * inv_f,
                wt.z * inv_f,
                wm[0] * inv_f,
                wm[1] * inv_f,
                wm[2] * inv_f,
            ];
            for i in 0..s.n_loops {
                let f = s.diff[i] / 2.0 * inv_f;
                let (ca, cb) = (&cols[2 * i], &cols[2 * i + 1]);
                for k in 0..6 {
                    let (x, y) = (ca[k][l], cb[k][l]);
                    aa[i][k][l] = x + y;
                    w[k] += (x - y) * f;
                }
            }
            for k in s.n_loops..5 {
                let c = &cols[2 * s.n_loops + (k - s.n_loops)];
                for r in 0..6 {
                    aa[k][r][l] = c[r][l];
                }
            }
            for r in 0..6 {
                aa[5][r][l] = w[r];
            }
            // The Hadamard bound as [`g_normalised`]: |w′| times the column norms in order.
            let norm = |k: usize| {
                let mut t = 0.0;
                for row in &aa[k] {
                    t += row[l] * row[l];
                }
                t.sqrt()
            };
            let mut b = norm(5);
            for k in 0..5 {
                b *= norm(k);
            }
            bound[l] = b;
        }
        // Every lane's determinant at once ([`det6_lanes`], bit for bit [`det6`]); a lane
        // with a bad cable is NaN whatever its matrix holds.
        let det = det6_lanes(&mut aa);
        let mut out = [0.0f64; L];
        for l in 0..L {
            out[l] = if bad[l] {
                f64::NAN
            } else if bound[l] > 0.0 {
                det[l] / bound[l]
            } else {
                0.0
            };
        }
        out
    }

    /// A = [M | w′] (scaled, 6 × 6; n_eff = 5: its first five columns are M's).
    pub fn augmented(&self) -> Matrix6<f64> {
        Matrix6::from_fn(|r, k| if k < 5 { self.m[(r, k)] } else { self.w[r] })
    }

    /// Effective column `k` of M (scaled), any k < n_eff.
    #[inline]
    pub fn column(&self, k: usize) -> Vector6<f64> {
        if k < 5 {
            self.m.column(k).into_owned()
        } else {
            self.extra[k - 5]
        }
    }

    /// The effective lengths L_k (m): ℓ_a + ℓ_b for a loop, ℓ for a single.
    pub fn effective_lengths(&self, s: &Setup) -> [f64; MAX_CABLES] {
        let mut l = [0.0; MAX_CABLES];
        for i in 0..s.n_loops {
            l[i] = self.len[2 * i] + self.len[2 * i + 1];
        }
        for k in s.n_loops..s.n_eff {
            l[k] = self.len[2 * s.n_loops + (k - s.n_loops)];
        }
        l
    }

    /// The potential U = −m g·(p + R c) + Σ_i (d_i/2)(ℓ_ia − ℓ_ib) (J), of which an
    /// equilibrium with the effective lengths locked is a critical point.
    pub fn potential(&self, s: &Setup, p: &Vector3<f64>) -> f64 {
        let mut u = -s.weight.dot(&(p + self.rc));
        for i in 0..s.n_loops {
            u += s.diff[i] / 2.0 * (self.len[2 * i] - self.len[2 * i + 1]);
        }
        u
    }

    /// g = det[M | w′] (scaled): zero exactly where w′ lies in the range of M (an
    /// equilibrium orientation, when M has full rank). For n_eff = 5 only (it uses the
    /// first 5 columns; `crate::region` handles more).
    pub fn g(&self) -> f64 {
        det(&self.m, &self.w)
    }

    /// g divided by its Hadamard bound (the product of the column norms), in [−1, 1]:
    /// values below [`G_NOISE`] in magnitude are rounding noise, not a sign. 0 when w′ = 0.
    pub fn g_normalised(&self) -> f64 {
        g_normalised(&self.m, &self.w)
    }

    /// The effective tensions (scaled by 1/F) that best balance the plate here (least
    /// squares of M t̄ + w′ = 0) and the residual |M t̄ + w′| (scaled). `None` when M is
    /// rank deficient. For n_eff = 5 only, like [`Pose::g`].
    pub fn tensions(&self) -> Option<Balance> {
        let qr = self.m.qr();
        self.tensions_from(&qr, &qr.q())
    }

    /// The unit null vector ν of Mᵀ (scaled): the free motion of the plate with the
    /// effective lengths locked is δp = L ν[0..3], δψ = ν[3..6] (δψ in F0). `None` when M
    /// is rank deficient. For n_eff = 5 only, like [`Pose::g`].
    pub fn free_motion(&self) -> Option<Vector6<f64>> {
        Pose::motion_from(&self.m.qr().q())
    }

    /// [`Pose::tensions`] and [`Pose::free_motion`] from one factorisation of M.
    /// Q is formed once for both (it was formed twice, the same matrix: the same bits).
    pub fn tensions_and_motion(&self) -> Option<(Balance, Vector6<f64>)> {
        let qr = self.m.qr();
        let q = qr.q();
        Some((self.tensions_from(&qr, &q)?, Pose::motion_from(&q)?))
    }

    /// The balance from M's factorisation `qr` and its Q, `q`.
    fn tensions_from(
        &self,
        qr: &nalgebra::linalg::QR<f64, nalgebra::U6, nalgebra::U5>,
        q: &SMatrix<f64, 6, 5>,
    ) -> Option<(Vector5<f64>, f64)> {
        let rr = qr.r();
        let scale = (0..5).map(|k| rr[(k, k)].abs()).fold(0.0, f64::max);
        if (0..5).any(|k| !(rr[(k, k)].abs() > 1e-12 * scale.max(1e-300))) {
            return None;
        }
        let rhs = q.transpose() * (-self.w);
        let t = rr.solve_upper_triangular(&rhs)?;
        let res = (self.m * t + self.w).norm();
        t.iter().all(|x| x.is_finite()).then_some((t, res))
    }

    /// The unit vector orthogonal to the 5 columns of `q` (orthonormal): from the Q of M's QR
    /// factorisation, the null vector of Mᵀ; the screen uses it for the multipliers of 6
    /// constraints in 5 variables.
    pub fn motion_from(q: &SMatrix<f64, 6, 5>) -> Option<Vector6<f64>> {
        // ν νᵀ = I − Q Qᵀ: take the column of that projector with the largest diagonal.
        let mut best = (0usize, -1.0f64);
        for k in 0..6 {
            let d = 1.0 - q.row(k).norm_squared();
            if d > best.1 {
                best = (k, d);
            }
        }
        if !(best.1 > 1e-12) {
            return None;
        }
        let mut e = Vector6::zeros();
        e[best.0] = 1.0;
        let v = e - q * (q.transpose() * e);
        let n = v.norm();
        (n > 0.0).then(|| v / n)
    }
}

/// det[m | w].
fn det(m: &Matrix6x5, w: &Vector6<f64>) -> f64 {
    let mut a = [[0.0; 6]; 6];
    for k in 0..5 {
        for r in 0..6 {
            a[k][r] = m[(r, k)];
        }
    }
    a[5] = [w[0], w[1], w[2], w[3], w[4], w[5]];
    det6(&mut a)
}

/// The determinant of the 6×6 matrix with columns `a` (destroyed): LU with partial (row)
/// pivoting on plain arrays, the same operations in the same order as nalgebra's
/// `LU::new(..).determinant()` (the first largest |entry| of the column as pivot, a zero
/// column skipped, the multipliers scaled by 1/pivot, each update y = (−p)·c + y, the
/// diagonal multiplied in order, then the permutation's sign), so the value is the same bit
/// for bit (tested), without nalgebra's generic views.
pub(crate) fn det6(a: &mut [[f64; 6]; 6]) -> f64 {
    let mut odd = false;
    for i in 0..6 {
        let (mut piv, mut best) = (i, a[i][i].abs());
        for r in i + 1..6 {
            let v = a[i][r].abs();
            if v > best {
                (piv, best) = (r, v);
            }
        }
        let diag = a[i][piv];
        if diag == 0.0 {
            continue;
        }
        if piv != i {
            odd = !odd;
            for col in a[i..].iter_mut() {
                col.swap(i, piv);
            }
        }
        let inv = 1.0 / diag;
        for r in i + 1..6 {
            a[i][r] *= inv;
        }
        // The pivot column borrowed, not copied (a copy per step cost a quarter of this
        // function in store forwarding).
        let (head, tail) = a.split_at_mut(i + 1);
        let c = &head[i];
        for col in tail.iter_mut() {
            let p = col[i];
            for r in i + 1..6 {
                col[r] += -p * c[r];
            }
        }
    }
    let mut res = 1.0;
    for (i, col) in a.iter().enumerate() {
        res *= col[i];
    }
    // As nalgebra: times the permutation's sign (−1.0 · NaN keeps the NaN's bits on x86,
    // where a negation would flip its sign).
    #[allow(clippy::neg_multiply)]
    if odd { res * -1.0 } else { res }
}

/// [`det6`] of `L` matrices at once, lane by lane bit for bit: the same operations in the
/// same order on each lane, the pivot's row chosen and swapped by selects rather than
/// branches (a lane whose pivot is zero skips its step as [`det6`] does), so that the lanes
/// run on packed registers without mispredicted branches. `a[k][r][l]`: entry (r, k) of
/// lane `l`'s matrix (destroyed).
#[inline(always)]
pub(crate) fn det6_lanes<const L: usize>(a: &mut [[[f64; L]; 6]; 6]) -> [f64; L] {
    // One step per pivot, each with constant bounds (fully unrolled).
    let mut odd = [false; L];
    lu_step::<0, L>(a, &mut odd);
    lu_step::<1, L>(a, &mut odd);
    lu_step::<2, L>(a, &mut odd);
    lu_step::<3, L>(a, &mut odd);
    lu_step::<4, L>(a, &mut odd);
    lu_step::<5, L>(a, &mut odd);
    let mut res = [1.0f64; L];
    for (i, col) in a.iter().enumerate() {
        for l in 0..L {
            res[l] *= col[i][l];
        }
    }
    #[allow(clippy::neg_multiply)]
    for l in 0..L {
        res[l] = if odd[l] { res[l] * -1.0 } else { res[l] };
    }
    res
}

/// Step `I` of [`det6_lanes`]: the pivot of column `I` per lane, the swap of rows `I` and
/// the pivot's (selects), the multipliers and the update of the later columns (lanes whose
/// pivot is zero unchanged).
#[inline(always)]
fn lu_step<const I: usize, const L: usize>(a: &mut [[[f64; L]; 6]; 6], odd: &mut [bool; L]) {
    // The first largest |entry| of the column on or below the diagonal, per lane.
    let mut piv = [I; L];
    let mut best = [0.0f64; L];
    for l in 0..L {
        best[l] = a[I][I][l].abs();
    }
    for r in I + 1..6 {
        for l in 0..L {
            let v = a[I][r][l].abs();
            let take = v > best[l];
            piv[l] = if take { r } else { piv[l] };
            best[l] = if take { v } else { best[l] };
        }
    }
    // Rows I and piv swapped in columns I.. (no lane swaps where piv = I, which is every
    // lane whose pivot is zero: its column is then zero on and below the diagonal, or NaN
    // below a zero).
    for l in 0..L {
        odd[l] ^= piv[l] != I;
    }
    for k in I..6 {
        let top = a[k][I];
        let mut new_top = top;
        for r in I + 1..6 {
            for l in 0..L {
                let here = piv[l] == r;
                let v = a[k][r][l];
                new_top[l] = if here { v } else { new_top[l] };
                a[k][r][l] = if here { top[l] } else { v };
            }
        }
        a[k][I] = new_top;
    }
    let diag = a[I][I];
    let mut go = [false; L];
    let mut inv = [0.0f64; L];
    for l in 0..L {
        go[l] = diag[l] != 0.0;
        inv[l] = 1.0 / diag[l];
    }
    for r in I + 1..6 {
        for l in 0..L {
            let v = a[I][r][l];
            a[I][r][l] = if go[l] { v * inv[l] } else { v };
        }
    }
    let c = a[I];
    for k in I + 1..6 {
        let p = a[k][I];
        for r in I + 1..6 {
            for l in 0..L {
                let v = a[k][r][l];
                a[k][r][l] = if go[l] { v + -p[l] * c[r][l] } else { v };
            }
        }
    }
}

/// det[m | w] divided by the product of the column norms (see [`Pose::g_normalised`]).
fn g_normalised(m: &Matrix6x5, w: &Vector6<f64>) -> f64 {
    let mut bound = w.norm();
    for k in 0..5 {
        bound *= m.column(k).norm();
    }
    if bound > 0.0 { det(m, w) / bound } else { 0.0 }
}

/// R b, u, ℓ and the plate column of a cable.
type Cable = (Vector3<f64>, Vector3<f64>, f64, Vector6<f64>);

/// Cable `j` of `s` at position `p` and orientation `rot`: R b, u, ℓ and its plate column
/// (moment rows divided by L); `None` when it has zero length or is not finite.
#[inline]
fn cable(s: &Setup, p: &Vector3<f64>, rot: &Matrix3<f64>, j: usize) -> Option<Cable> {
    let inv_l = 1.0 / s.length;
    let r = rot * s.anchor[j];
    let l = s.exit[j] - p - r;
    let len = l.norm();
    if !(len >= cablespace_model::robot::MIN_CABLE_LENGTH) || !len.is_finite() {
        return None;
    }
    let u = l / len;
    let mo = r.cross(&u) * inv_l;
    Some((r, u, len, Vector6::new(u.x, u.y, u.z, mo.x, mo.y, mo.z)))
}

/// The effective columns of the cables' plate columns `col` (the first five into `m`, the
/// rest into `extra`) and w′ (the weight's wrench with the centre of mass at `rc`, plus
/// the fixed strand differences), all scaled.
#[inline]
fn effective(
    s: &Setup,
    col: &[Vector6<f64>; MAX_CABLES],
    rc: &Vector3<f64>,
    m: &mut Matrix6x5,
    extra: &mut [Vector6<f64>; MAX_EFF - 5],
) -> Vector6<f64> {
    let inv_l = 1.0 / s.length;
    let inv_f = 1.0 / s.force;
    let wm = rc.cross(&s.weight) * inv_l;
    let mut w = Vector6::new(s.weight.x, s.weight.y, s.weight.z, wm.x, wm.y, wm.z) * inv_f;
    for i in 0..s.n_loops {
        let (a, b) = (col[2 * i], col[2 * i + 1]);
        m.set_column(i, &(a + b));
        w += (a - b) * (s.diff[i] / 2.0 * inv_f);
    }
    for k in s.n_loops..s.n_eff {
        let c = &col[2 * s.n_loops + (k - s.n_loops)];
        if k < 5 {
            m.set_column(k, c);
        } else {
            extra[k - 5] = *c;
        }
    }
    w
}

#[cfg(test)]
mod tests {
    use super::{Pose, det6, det6_lanes, exp_so3};
    use crate::setup::Setup;
    use cablespace_model::Robot;
    use cablespace_model::rng::Rng;
    use nalgebra::{Matrix6, Vector3};

    /// g at two or three orientations at once ([`Pose::g_normalised_lanes`]) is g at each
    /// ([`Pose::g_normalised_at`] and the full pose's [`Pose::g_normalised`]) bit for bit:
    /// random arrangements, positions inside and outside the frame, a position where a cable
    /// has zero length (NaN), tilts from zero through the exponential's series branch to
    /// large ones.
    #[test]
    fn g_in_lanes_is_g_one_at_a_time_bit_for_bit() {
        let r = Robot::preset("ls2n-psw").unwrap();
        let mut rng = Rng::new(29);
        let total = r.arrangements().count();
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        let (mut cases, mut nan) = (0, 0);
        // Scratch reused from call to call, as the scan does.
        let mut cols2 = [[[0.0; 2]; 6]; crate::setup::MAX_CABLES];
        for _ in 0..300 {
            let arr = r.arrangement(rng.below(total)).unwrap();
            let s = Setup::new(&r, &arr).unwrap();
            let phi = |rng: &mut Rng| {
                let v =
                    Vector3::new(rng.unit(), rng.unit(), rng.unit()) * 2.0 - Vector3::repeat(1.0);
                let scale = [0.0, 1e-9, 1e-4, 0.05, 0.17, 1.0][rng.below(6) as usize];
                v * scale
            };
            for k in 0..120 {
                let p = if k == 0 {
                    // Cable 0 of zero length at φ = 0.
                    s.exit[0] - s.r0 * s.anchor[0]
                } else {
                    Vector3::new(
                        rng.unit() * 5.0 - 2.5,
                        rng.unit() * 4.5 - 2.25,
                        rng.unit() * 4.5,
                    )
                };
                let phis = [phi(&mut rng), phi(&mut rng), phi(&mut rng)];
                let phis = if k == 0 {
                    [Vector3::zeros(), phis[1], phis[2]]
                } else {
                    phis
                };
                let rots = phis.map(|f| exp_so3(&f) * s.r0);
                let three = Pose::g_normalised_lanes(
                    &s,
                    &p,
                    &rots,
                    &mut [[[0.0; 3]; 6]; crate::setup::MAX_CABLES],
                );
                let two = Pose::g_normalised_lanes(&s, &p, &[rots[1], rots[2]], &mut cols2);
                let four = Pose::g_normalised_lanes(
                    &s,
                    &p,
                    &[rots[2], rots[0], rots[1], rots[0]],
                    &mut [[[0.0; 4]; 6]; crate::setup::MAX_CABLES],
                );
                // The path of a CPU without AVX2 too.
                let portable = Pose::g_normalised_lanes_portable(
                    &s,
                    &p,
                    &rots,
                    &mut [[[0.0; 3]; 6]; crate::setup::MAX_CABLES],
                );
                for l in 0..3 {
                    assert!(same(portable[l], three[l]), "{} {p:?}", arr.id);
                    let one = Pose::g_normalised_at(&s, &p, &phis[l]);
                    assert!(
                        same(three[l], one),
                        "{} {p:?} {:?}: {} vs {one}",
                        arr.id,
                        phis[l],
                        three[l]
                    );
                    if let Some(pose) = Pose::new(&s, &p, &phis[l]) {
                        assert!(same(pose.g_normalised(), one));
                    } else {
                        assert!(one.is_nan());
                    }
                    nan += one.is_nan() as u32;
                    cases += 1;
                }
                assert!(same(two[0], three[1]) && same(two[1], three[2]));
                assert!(same(four[0], three[2]) && same(four[1], three[0]));
                assert!(same(four[2], three[1]) && same(four[3], three[0]));
            }
        }
        assert!(nan >= 300 && nan < cases / 10, "{nan} NaN of {cases}");
    }

    /// The columns of `m`, as [`det6`] takes them.
    fn columns(m: &Matrix6<f64>) -> [[f64; 6]; 6] {
        let mut a = [[0.0; 6]; 6];
        for k in 0..6 {
            for r in 0..6 {
                a[k][r] = m[(r, k)];
            }
        }
        a
    }

    /// A random matrix of mixed magnitudes, with repeated entries (pivot ties), zero columns
    /// and rows, a singular one, infinities and NaNs, by `case`.
    fn test_matrix(rng: &mut Rng, case: usize) -> Matrix6<f64> {
        let mut m = Matrix6::from_fn(|_, _| {
            let x = rng.unit() * 2.0 - 1.0;
            match case % 5 {
                0 => x,
                1 => x * 10f64.powi((rng.below(30) as i32) - 15),
                2 => (x * 4.0).round() / 4.0,
                3 => {
                    if rng.below(3) == 0 {
                        0.0
                    } else {
                        x
                    }
                }
                _ => x * 1e-3,
            }
        });
        match case % 97 {
            1 => m.set_column(rng.below(6) as usize, &nalgebra::Vector6::zeros()),
            2 => m.set_row(rng.below(6) as usize, &nalgebra::RowVector6::zeros()),
            3 => {
                let c = m.column(0).into_owned();
                m.set_column(3, &(c * 2.0));
            }
            4 => m[(rng.below(6) as usize, rng.below(6) as usize)] = f64::INFINITY,
            5 => m[(rng.below(6) as usize, rng.below(6) as usize)] = f64::NAN,
            _ => {}
        }
        m
    }

    /// `det6` is nalgebra's LU determinant bit for bit: random matrices of mixed magnitudes,
    /// with repeated entries (pivot ties), zero columns and rows, a singular one, infinities
    /// and NaNs.
    #[test]
    fn det6_is_nalgebras_determinant_bit_for_bit() {
        let mut rng = Rng::new(17);
        for case in 0..200_000 {
            let m = test_matrix(&mut rng, case);
            let ours = det6(&mut columns(&m));
            let theirs = m.determinant();
            assert!(
                ours.to_bits() == theirs.to_bits() || (ours.is_nan() && theirs.is_nan()),
                "case {case}: {ours:e} vs {theirs:e}\n{m}"
            );
        }
    }

    /// [`det6_lanes`] is [`det6`] on every lane bit for bit (NaNs included), with lanes of
    /// every kind of matrix side by side.
    #[test]
    fn det6_lanes_is_det6_on_every_lane_bit_for_bit() {
        let mut rng = Rng::new(29);
        for case in 0..100_000 {
            let ms = [
                test_matrix(&mut rng, case),
                test_matrix(&mut rng, case / 5 + case % 7),
                test_matrix(&mut rng, case * 3 + 1),
            ];
            let mut lanes = [[[0.0; 3]; 6]; 6];
            for (l, m) in ms.iter().enumerate() {
                let a = columns(m);
                for k in 0..6 {
                    for r in 0..6 {
                        lanes[k][r][l] = a[k][r];
                    }
                }
            }
            let mut two = [[[0.0; 2]; 6]; 6];
            for k in 0..6 {
                for r in 0..6 {
                    two[k][r] = [lanes[k][r][2], lanes[k][r][0]];
                }
            }
            let three = det6_lanes(&mut lanes);
            let two = det6_lanes(&mut two);
            for (l, m) in ms.iter().enumerate() {
                let one = det6(&mut columns(m));
                assert_eq!(
                    three[l].to_bits(),
                    one.to_bits(),
                    "case {case} lane {l}\n{m}"
                );
            }
            assert_eq!(two[0].to_bits(), three[2].to_bits(), "case {case}");
            assert_eq!(two[1].to_bits(), three[0].to_bits(), "case {case}");
        }
    }
}
