//! A cell of orientations where the plate balances nowhere, whatever the tensions
//! (docs/model.md §9, "regular cells").
//!
//! With 5 effective cables an equilibrium M(R) t̄ + w′(R) = 0 makes [t̄; 1] a null vector of
//! the 6 × 6 matrix A(R) = [M | w′] (scaled). So a cell of orientations on which every A(R)
//! is nonsingular holds no equilibrium at all, within the tension bounds or not. This is what
//! the linear screen cannot see: where the surface det A = 0 passes near a position but not
//! through its tilt ball, the screen's widened columns still admit tensions, while the
//! matrices stay regular.
//!
//! The cell is the set of rotations R = exp(\[ψ\]×) R_c with |ψ| ≤ ψ_max. Along a line
//! ψ = t n (|n| = 1) the plate turns about the fixed axis n, so Taylor's theorem gives, entry
//! by entry,
//!
//!   A(ψ) = A_c + Σ_i ψ_i D_i + Q(ψ),  |Q| ≤ ψ_max²/2 · B  (entrywise),
//!
//! with D_i = ∂A/∂ψ_i at R_c (exact, first order) and B a bound on the second derivative of
//! each entry along any unit direction anywhere in the cell ([`second_order`]). With
//! C ≈ A_c⁻¹: C A(ψ) = I − E with
//!
//!   |E| ≤ G := |I − C A_c| + ψ_max·(Σ_i (C D_i)²)^½ + |C|(ψ_max²/2·B + s),
//!
//! (the middle term by Cauchy–Schwarz over |ψ| ≤ ψ_max, entry by entry), and ρ(G) < 1 makes
//! every C A(ψ), hence every A(ψ), nonsingular (ρ(E) ≤ ρ(|E|) ≤ ρ(G)). ρ(G) < 1 is shown by
//! a positive v with G v < v (Collatz–Wielandt), v from a few steps of the power method. Any C
//! works, so the accuracy of the inverse does not matter; the first-order term keeps the
//! signs of C D_i, which is what makes the test far sharper than an interval hull of A over
//! the cell (that one never proved a cell of the built-in robot: ρ ≥ 1 in every case).
//!
//! The slack s = [`SLACK`] on every entry makes the proof cover what the solvers accept: an
//! orientation reported as an equilibrium has |A x| ≤ [`RESIDUAL_MAX`] for x = [t̄; 1]
//! (|x| ≥ 1), so A − (A x) xᵀ/|x|², whose entries are within that residual of A's, is
//! singular. It also covers, by far, the rounding of A_c and D_i (entries of order one,
//! computed to ~10⁻¹⁵). The products of G are widened by 10⁻¹³ relative and G v by 10⁻¹².

use crate::pose::Pose;
use crate::setup::Setup;
use crate::verify::RESIDUAL_MAX;
use nalgebra::{Matrix6, SMatrix, Vector3};

/// The slack on every entry of A (non-dimensional): twice the largest residual of an
/// accepted equilibrium.
pub const SLACK: f64 = 2.0 * RESIDUAL_MAX;

/// The largest angle ψ_max between R_c and a rotation R with ‖R − R_c‖ ≤ `chord` (operator
/// norm: 2 sin(ψ/2) = ‖R − R_c‖), widened by 10⁻¹²; π when the chord reaches 2.
pub fn angle_of_chord(chord: f64) -> f64 {
    if chord >= 2.0 {
        return std::f64::consts::PI;
    }
    2.0 * (chord / 2.0).asin() * (1.0 + 1e-12)
}

/// Whether every orientation R = exp(\[ψ\]×) R_c with |ψ| ≤ `psi_max` (R_c the orientation
/// of `pose`, the plate at the cell's centre) has A(R) = [M | w′] nonsingular: then none of
/// them balances the plate. `false` proves nothing (n_eff ≠ 5, a cable that may reach zero
/// length, or ρ(G) ≥ 1).
pub fn regular_cell(s: &Setup, pose: &Pose, psi_max: f64) -> bool {
    #[cfg(target_arch = "x86_64")]
    #[allow(unsafe_code)]
    if cablespace_cpu::Level::detected() >= cablespace_cpu::Level::Avx2 {
        // SAFETY: this CPU has AVX2 (just checked).
        return unsafe { regular_cell_avx2(s, pose, psi_max) };
    }
    regular_cell_body(s, pose, psi_max)
}

/// [`regular_cell`] compiled for AVX2 (its products, inverse and bounds on 4-wide
/// vectors): the same operations in the same order (Rust never fuses or reorders
/// floating-point arithmetic), so the same verdict bit for bit.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(unsafe_code)]
unsafe fn regular_cell_avx2(s: &Setup, pose: &Pose, psi_max: f64) -> bool {
    regular_cell_body(s, pose, psi_max)
}

/// [`regular_cell`] without the AVX2 path, whatever the CPU (the tests compare both).
pub fn regular_cell_portable(s: &Setup, pose: &Pose, psi_max: f64) -> bool {
    regular_cell_body(s, pose, psi_max)
}

#[inline(always)]
fn regular_cell_body(s: &Setup, pose: &Pose, psi_max: f64) -> bool {
    if s.n_eff != 5 || !(psi_max >= 0.0) {
        return false;
    }
    let a = pose.augmented();
    let Some(c) = inverse(&a) else {
        return false;
    };
    let d = first_order(s, pose);
    // ρ(G) ≥ G_ii ≥ ψ_max·|(C D)_ii|: a diagonal entry of the first-order term alone at 1
    // or beyond already fails the test (most cells that fail, for a sixth of the work).
    for i in 0..6 {
        let row = c.row(i);
        let mut q = 0.0;
        for k in 0..3 {
            let x = row.dot(&d.column(6 * k + i).transpose());
            q += x * x;
        }
        if psi_max * q.sqrt() >= 1.0 {
            return false;
        }
    }
    // The second-order bounds only for the cells that pass the first-order test.
    let Some((bf, bm)) = second_order(s, pose, psi_max) else {
        return false;
    };
    contracts(&enclosure(&c, &a, &d, (&bf, &bm), psi_max))
}

/// G, the entrywise bound on E = I − C A(ψ) over the cell |ψ| ≤ `psi_max` (module docs):
/// |I − C A_c| + ψ_max·(Σ_i (C D_i)²)^½ + |C|(ψ_max²/2·B + s), with the rounding of the
/// products covered. `a` = A_c, `d` = [D_0 D_1 D_2], `b` = B (force rows, moment rows).
#[inline(always)]
fn enclosure(
    c: &Matrix6<f64>,
    a: &Matrix6<f64>,
    d: &SMatrix<f64, 6, 18>,
    b: (&[f64; 6], &[f64; 6]),
    psi_max: f64,
) -> [[f64; 6]; 6] {
    let (bf, bm) = b;
    let ca = product(c, a);
    let cd = product(c, d);
    // Per row i of C: Σ_r |C_ir| over the force rows r < 3 and over the moment rows; with
    // the largest entries of |A| and |D| they bound the rounding of the products
    // (|C||A|)_ij and (|C||D_i|)_ij by row.
    let amax = a.as_slice().iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let dmax = d.as_slice().iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let h2 = psi_max * psi_max / 2.0;
    let (mut sf, mut sm) = ([0.0; 6], [0.0; 6]);
    for j in 0..6 {
        sf[j] = h2 * bf[j] + SLACK;
        sm[j] = h2 * bm[j] + SLACK;
    }
    let mut g = [[0.0f64; 6]; 6];
    for i in 0..6 {
        let cf = c[(i, 0)].abs() + c[(i, 1)].abs() + c[(i, 2)].abs();
        let cm = c[(i, 3)].abs() + c[(i, 4)].abs() + c[(i, 5)].abs();
        let round = 1e-13 * (cf + cm) * (amax + 3.0 * psi_max * dmax);
        for j in 0..6 {
            let id = if i == j { 1.0 } else { 0.0 };
            let (x, y, z) = (cd[(i, j)], cd[(i, 6 + j)], cd[(i, 12 + j)]);
            let first = (x * x + y * y + z * z).sqrt();
            let second = cf * sf[j] + cm * sm[j];
            g[i][j] = (id - ca[(i, j)]).abs() + psi_max * first + second * (1.0 + 1e-13) + round;
        }
    }
    g
}

/// `c · b`, the operations of nalgebra's `c * b` in its order (each column of the result
/// is c's column 0 times b's entry, then c's column k times b's entry plus the sum so far,
/// k = 1..5: `gemv`), so the same bits; inlined, so that it runs in the AVX2 copy of the
/// test (nalgebra's generic product stays out of line, on the baseline instruction set).
#[inline(always)]
fn product<const N: usize>(c: &Matrix6<f64>, b: &SMatrix<f64, 6, N>) -> SMatrix<f64, 6, N> {
    let mut out = SMatrix::<f64, 6, N>::zeros();
    for j in 0..N {
        let x = b[(0, j)];
        for i in 0..6 {
            out[(i, j)] = c[(i, 0)] * x;
        }
        for k in 1..6 {
            let x = b[(k, j)];
            for i in 0..6 {
                // nalgebra's c·x + y, the same sum (addition commutes bit for bit).
                out[(i, j)] += c[(i, k)] * x;
            }
        }
    }
    out
}

/// An approximate inverse of `a` by Gauss–Jordan elimination with partial pivoting; `None`
/// when a pivot is zero or the result is not finite. Only its finiteness matters to the
/// test (any C gives a valid bound), not its accuracy.
#[inline(always)]
fn inverse(a: &Matrix6<f64>) -> Option<Matrix6<f64>> {
    let mut m = [[0.0f64; 12]; 6];
    for (r, row) in m.iter_mut().enumerate() {
        for k in 0..6 {
            row[k] = a[(r, k)];
        }
        row[6 + r] = 1.0;
    }
    for k in 0..6 {
        let mut piv = k;
        for r in k + 1..6 {
            if m[r][k].abs() > m[piv][k].abs() {
                piv = r;
            }
        }
        m.swap(k, piv);
        let d = m[k][k];
        if !(d != 0.0) {
            return None;
        }
        let inv = 1.0 / d;
        for x in m[k].iter_mut() {
            *x *= inv;
        }
        let pivot_row = m[k];
        for (r, row) in m.iter_mut().enumerate() {
            if r != k {
                let f = row[k];
                for (x, p) in row.iter_mut().zip(pivot_row.iter()) {
                    *x -= f * p;
                }
            }
        }
    }
    let c = Matrix6::from_fn(|r, k| m[r][6 + k]);
    let sum = c.as_slice().iter().fold(0.0, |t, x| t + x.abs());
    // Finite entries iff their sum of magnitudes is finite.
    sum.is_finite().then_some(c)
}

/// Whether ρ(G) < 1 for the non-negative `g`, shown by a positive v with G v < v beyond
/// rounding (Collatz–Wielandt); v from four steps of the power method from 1. `false` for
/// non-finite entries.
#[inline(always)]
fn contracts(g: &[[f64; 6]; 6]) -> bool {
    let times = |v: &[f64; 6]| -> [f64; 6] {
        std::array::from_fn(|i| {
            let r = &g[i];
            r[0] * v[0] + r[1] * v[1] + r[2] * v[2] + r[3] * v[3] + r[4] * v[4] + r[5] * v[5]
        })
    };
    let mut v = [1.0; 6];
    for _ in 0..4 {
        let gv = times(&v);
        let top = gv.iter().fold(0.0f64, |m, &x| m.max(x));
        if !(top > 0.0 && top.is_finite()) {
            break;
        }
        let inv = 1.0 / top;
        v = std::array::from_fn(|i| gv[i] * inv + 1e-6);
    }
    let gv = times(&v);
    (0..6).all(|i| gv[i] * (1.0 + 1e-12) < v[i])
}

/// D = [D_0 D_1 D_2] (6 × 18), D_i = ∂A/∂ψ_i at the pose (scaled like A): the anchor
/// r = R b turns as r′ = e_i × r, the cable vector x = e − r by −r′, u = x/ℓ by
/// (I − u uᵀ) x′/ℓ, the arm r × u by r′ × u + r × u′; the centre of mass R c by e_i × R c.
#[inline(always)]
fn first_order(s: &Setup, pose: &Pose) -> SMatrix<f64, 6, 18> {
    let inv_l = 1.0 / s.length;
    let inv_f = 1.0 / s.force;
    // Column-major: column 6i + k is column k of D_i.
    let mut d = [[0.0f64; 6]; 18];
    // e_i × v for the three axes, written out.
    let turn = |i: usize, v: &Vector3<f64>| match i {
        0 => Vector3::new(0.0, -v.z, v.y),
        1 => Vector3::new(v.z, 0.0, -v.x),
        _ => Vector3::new(-v.y, v.x, 0.0),
    };
    for i in 0..3 {
        let wm = turn(i, &pose.rc).cross(&s.weight) * (inv_l * inv_f);
        d[6 * i + 5][3] = wm.x;
        d[6 * i + 5][4] = wm.y;
        d[6 * i + 5][5] = wm.z;
    }
    for j in 0..s.n {
        let (r, u, len) = (pose.r[j], pose.u[j], pose.len[j]);
        // The column it adds to (and, for a loop strand, its share of w′'s column).
        let (k, h) = if j < 2 * s.n_loops {
            let h = s.diff[j / 2] / 2.0 * inv_f;
            (j / 2, Some(if j % 2 == 0 { h } else { -h }))
        } else {
            (s.n_loops + (j - 2 * s.n_loops), None)
        };
        for i in 0..3 {
            let dr = turn(i, &r);
            let du = (u * u.dot(&dr) - dr) / len;
            let dm = (dr.cross(&u) + r.cross(&du)) * inv_l;
            let col = [du.x, du.y, du.z, dm.x, dm.y, dm.z];
            let c = &mut d[6 * i + k];
            for (x, y) in c.iter_mut().zip(col) {
                *x += y;
            }
            if let Some(h) = h {
                let w = &mut d[6 * i + 5];
                for (x, y) in w.iter_mut().zip(col) {
                    *x += y * h;
                }
            }
        }
    }
    SMatrix::<f64, 6, 18>::from_column_slice(d.as_flattened())
}

/// B, per column of A for its force rows and its moment rows: a bound on |d²A/dt²| along ψ = t n (|n| = 1) anywhere in the cell
/// |ψ| ≤ `psi_max`. For a cable with anchor b: |r′|, |r″| ≤ |b|; the length stays above
/// ℓ_min = ℓ_c − 2 sin(ψ_max/2)|b|, so with σ = |b|/ℓ_min, |u′| ≤ σ and
/// |u″| ≤ |x″|/ℓ + 3σ² ≤ |b|/ℓ_min + 3σ² (u″ = (x″ − 2ℓ′u′ − ℓ″u)/ℓ: its part along u is
/// −|u′|², the rest at most (|x″| + 2|x′|σ)/ℓ), and the arm's
/// |(r × u)″| ≤ |r″| + 2|r′||u′| + |r||u″|. Each bounds every entry of its part (force rows,
/// moment rows). `None` when a cable may reach zero length in the cell.
#[inline(always)]
fn second_order(s: &Setup, pose: &Pose, psi_max: f64) -> Option<([f64; 6], [f64; 6])> {
    let chord = 2.0 * (psi_max.min(std::f64::consts::PI) / 2.0).sin();
    let inv_l = 1.0 / s.length;
    let inv_f = 1.0 / s.force;
    let mut bound = [(0.0, 0.0); crate::setup::MAX_CABLES];
    for (j, bj) in bound.iter_mut().enumerate().take(s.n) {
        let b = s.anchor[j].norm();
        let lmin = pose.len[j] - chord * b;
        if !(lmin > 0.0) {
            return None;
        }
        let sigma = b / lmin;
        let u2 = b / lmin + 3.0 * sigma * sigma;
        let m2 = b + 2.0 * b * sigma + b * u2;
        *bj = (u2 * (1.0 + 1e-12), m2 * inv_l * (1.0 + 1e-12));
    }
    // Force rows' and moment rows' bounds per column of A.
    let (mut f, mut m) = ([0.0; 6], [0.0; 6]);
    m[5] = s.com.norm() * s.weight.norm() * inv_l * inv_f * (1.0 + 1e-12);
    for k in 0..s.n_loops {
        let (a, b) = (bound[2 * k], bound[2 * k + 1]);
        (f[k], m[k]) = (a.0 + b.0, a.1 + b.1);
        let h = s.diff[k].abs() / 2.0 * inv_f;
        f[5] += h * f[k];
        m[5] += h * m[k];
    }
    for k in s.n_loops..5 {
        (f[k], m[k]) = bound[2 * s.n_loops + (k - s.n_loops)];
    }
    Some((f, m))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose::{exp_so3, log_so3};
    use crate::test_support::unit;
    use cablespace_model::Robot;
    use cablespace_model::rng::Rng;

    /// A = [M | w′] of `s` at `p` and orientation `rot`.
    /// The inlined product is nalgebra's, bit for bit (NaN for NaN), on random matrices
    /// with zeros of both signs, huge and tiny entries, infinities and NaNs, in both shapes
    /// the test uses.
    #[test]
    fn the_product_is_nalgebras_bit_for_bit() {
        let mut rng = Rng::new(5);
        let entry = |rng: &mut Rng| match rng.below(12) {
            0 => 0.0,
            1 => -0.0,
            2 => f64::INFINITY,
            3 => f64::NEG_INFINITY,
            4 if rng.below(4) == 0 => f64::NAN,
            5 => (rng.unit() - 0.5) * 1e300,
            6 => (rng.unit() - 0.5) * 1e-300,
            _ => rng.unit() * 2.0 - 1.0,
        };
        let same = |x: f64, y: f64| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan());
        for _ in 0..20_000 {
            let c = Matrix6::from_fn(|_, _| entry(&mut rng));
            let a = Matrix6::from_fn(|_, _| entry(&mut rng));
            let d = SMatrix::<f64, 6, 18>::from_fn(|_, _| entry(&mut rng));
            let (p, q) = (product(&c, &a), c * a);
            assert!(p.iter().zip(q.iter()).all(|(&x, &y)| same(x, y)), "{c} {a}");
            let (p, q) = (product(&c, &d), c * d);
            assert!(p.iter().zip(q.iter()).all(|(&x, &y)| same(x, y)), "{c} {d}");
        }
    }

    fn matrix(s: &Setup, p: &Vector3<f64>, rot: &nalgebra::Matrix3<f64>) -> Option<Matrix6<f64>> {
        Some(Pose::at(s, p, rot)?.augmented())
    }

    /// Random arrangements of the built-in robot, grid points and orientations within 10°.
    fn cases(seed: u64, n: usize) -> Vec<(Setup, Vector3<f64>, Vector3<f64>)> {
        let robot = Robot::preset("ls2n-psw").unwrap();
        let total = robot.arrangements().count();
        let mut rng = Rng::new(seed);
        let theta = 10f64.to_radians();
        (0..n)
            .map(|_| {
                let arr = robot.arrangement(rng.below(total)).unwrap();
                let s = Setup::new(&robot, &arr).unwrap();
                let g = &robot.workspace.grid;
                let p = g.point(rng.below(g.len() as u64) as usize);
                (s, p, unit(&mut rng) * theta * rng.unit())
            })
            .collect()
    }

    /// D_i is the derivative of A along exp(t[e_i]×) R_c: central differences agree to
    /// 10⁻⁶ of the entries' scale on random poses.
    #[test]
    fn the_first_order_term_is_the_derivative() {
        let mut checked = 0;
        for (s, p, phi) in cases(5, 300) {
            let Some(pose) = Pose::new(&s, &p, &phi) else {
                continue;
            };
            let d = first_order(&s, &pose);
            let h = 1e-6;
            for i in 0..3 {
                let e = Vector3::ith(i, h);
                let (Some(a1), Some(a0)) = (
                    matrix(&s, &p, &(exp_so3(&e) * pose.rot)),
                    matrix(&s, &p, &(exp_so3(&-e) * pose.rot)),
                ) else {
                    continue;
                };
                let fd = (a1 - a0) / (2.0 * h);
                for r in 0..6 {
                    for k in 0..6 {
                        let err = (fd[(r, k)] - d[(r, 6 * i + k)]).abs();
                        assert!(err < 1e-6 * (1.0 + fd.amax()), "D_{i}[{r},{k}]: {err}");
                    }
                }
                checked += 1;
            }
        }
        assert!(checked > 800, "{checked}");
    }

    /// The second-order bound holds: along random directions through random points of
    /// random cells, the second differences of every entry stay within B (and come within
    /// a factor 20 of it somewhere, so the bound is not vacuous).
    #[test]
    fn the_second_order_bound_holds() {
        let mut rng = Rng::new(7);
        let mut ratio = 0.0f64;
        for (s, p, phi) in cases(9, 200) {
            let Some(pose) = Pose::new(&s, &p, &phi) else {
                continue;
            };
            let psi = 0.2 * rng.unit();
            let Some((bf, bm)) = second_order(&s, &pose, psi) else {
                continue;
            };
            for _ in 0..10 {
                let n = unit(&mut rng);
                let t = psi * rng.unit();
                let h = 1e-4;
                let at = |x: f64| matrix(&s, &p, &(exp_so3(&(n * x)) * pose.rot));
                let (Some(a1), Some(a0), Some(am)) = (at(t + h), at(t), at(t - h)) else {
                    continue;
                };
                let dd = (a1 - a0 * 2.0 + am) / (h * h);
                for r in 0..6 {
                    for k in 0..6 {
                        let b = if r < 3 { bf[k] } else { bm[k] };
                        // The second difference differs from the second derivative by
                        // O(h²) and its own rounding (~ε/h²·|A|).
                        assert!(
                            dd[(r, k)].abs() <= b + 1e-6,
                            "B[{r},{k}] {b} < {}",
                            dd[(r, k)]
                        );
                        if b > 0.0 {
                            ratio = ratio.max(dd[(r, k)].abs() / b);
                        }
                    }
                }
            }
        }
        assert!(ratio > 0.05, "the bound is loose everywhere: {ratio}");
    }

    /// The enclosure the proof rests on: |I − C A(ψ)| ≤ G entrywise for every ψ of the cell.
    /// Checked where it is tightest: for each entry, at the two orientations ψ = ±ψ_max·v/|v|
    /// that attain its first-order bound (v = ((C D_0)_jk, (C D_1)_jk, (C D_2)_jk)), and at
    /// random orientations of the cell. At the first of those the second-order part of E
    /// often goes beyond the first-order bound (counted), so a G without the second-order
    /// term, or with a smaller first-order one, fails here.
    #[test]
    fn the_enclosure_holds_at_the_worst_orientations() {
        let mut rng = Rng::new(23);
        let (mut checked, mut beyond_first) = (0, 0);
        for (s, p, phi) in cases(29, 300) {
            let Some(pose) = Pose::new(&s, &p, &phi) else {
                continue;
            };
            let psi = 0.02 + 0.28 * rng.unit();
            let Some((bf, bm)) = second_order(&s, &pose, psi) else {
                continue;
            };
            let a = pose.augmented();
            let Some(c) = inverse(&a) else {
                continue;
            };
            let d = first_order(&s, &pose);
            let g = enclosure(&c, &a, &d, (&bf, &bm), psi);
            let (ca, cd) = (c * a, c * d);
            let mut at = |w: &Vector3<f64>, j: usize, k: usize| -> Option<f64> {
                let e = Matrix6::identity() - c * matrix(&s, &p, &(exp_so3(w) * pose.rot))?;
                assert!(
                    e[(j, k)].abs() <= g[j][k],
                    "|E[{j},{k}]| = {} > G = {} at |ψ| = {} of {psi}",
                    e[(j, k)].abs(),
                    g[j][k],
                    w.norm()
                );
                checked += 1;
                Some(e[(j, k)].abs())
            };
            for j in 0..6 {
                for k in 0..6 {
                    let v = Vector3::new(cd[(j, k)], cd[(j, 6 + k)], cd[(j, 12 + k)]);
                    if v.norm() > 0.0 {
                        let id = if j == k { 1.0 } else { 0.0 };
                        let first = (id - ca[(j, k)]).abs() + psi * v.norm();
                        for sign in [1.0, -1.0] {
                            if at(&(v * (sign * psi / v.norm())), j, k)
                                .is_some_and(|x| x > first * (1.0 + 1e-9))
                            {
                                beyond_first += 1;
                            }
                        }
                    }
                    let w = unit(&mut rng) * psi * rng.unit().cbrt();
                    at(&w, j, k);
                }
            }
        }
        assert!(checked > 20_000, "{checked} entries checked");
        assert!(
            beyond_first > 1_000,
            "{beyond_first} entries beyond the first-order bound"
        );
    }

    /// Soundness where it matters most: a cell that contains a singular orientation (a
    /// root of det A, found by bisection along a ray) is never proved regular, whatever its
    /// size and however close the root is to its edge; and the test does prove cells that
    /// hold none (a regular verdict is common, so a test that always says `false` fails
    /// here). Where it proves a cell, det A keeps one sign over samples of the cell.
    #[test]
    fn a_cell_with_a_singular_orientation_is_never_regular() {
        let mut rng = Rng::new(13);
        let (mut roots, mut proved, mut sampled) = (0, 0, 0);
        for (s, p, _) in cases(17, 600) {
            let g = |phi: &Vector3<f64>| Pose::g_normalised_at(&s, &p, phi);
            // A root along a random ray from φ = 0 within 0.35 rad, by bisection.
            let dir = unit(&mut rng);
            let (mut lo, mut hi) = (0.0, 0.35);
            let (g0, g1) = (g(&(dir * lo)), g(&(dir * hi)));
            if g0.is_finite() && g1.is_finite() && g0 * g1 < 0.0 {
                for _ in 0..80 {
                    let mid = 0.5 * (lo + hi);
                    if g(&(dir * mid)) * g0 > 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                let root = exp_so3(&(dir * lo)) * s.r0;
                for _ in 0..20 {
                    // A centre at a random offset from the root; the cell's radius just
                    // reaches it (or reaches well past it).
                    let psi = 0.4 * rng.unit();
                    let centre_rot = exp_so3(&(unit(&mut rng) * psi)) * root;
                    let centre = log_so3(&(centre_rot * s.r0.transpose()));
                    let Some(pose) = Pose::new(&s, &p, &centre) else {
                        continue;
                    };
                    let reach = log_so3(&(root * pose.rot.transpose())).norm();
                    let radius = reach * (1.0 + 1e-6 + rng.unit() * rng.unit());
                    assert!(
                        !regular_cell(&s, &pose, radius),
                        "a cell of radius {radius} holds a root at {reach}"
                    );
                    roots += 1;
                }
            }
            // Cells about random centres: where proved, det A keeps its sign.
            let centre = unit(&mut rng) * 0.17 * rng.unit();
            let Some(pose) = Pose::new(&s, &p, &centre) else {
                continue;
            };
            let radius = 0.06 * rng.unit();
            let held = regular_cell(&s, &pose, radius);
            // A CPU without AVX2 gives the same verdict.
            assert_eq!(held, super::regular_cell_portable(&s, &pose, radius));
            if held {
                proved += 1;
                let sign = g(&centre).signum();
                for _ in 0..50 {
                    let w = unit(&mut rng) * radius * rng.unit().cbrt();
                    let phi = log_so3(&(exp_so3(&w) * pose.rot * s.r0.transpose()));
                    let v = g(&phi);
                    assert!(v * sign > 0.0, "sign change in a regular cell: {v}");
                    sampled += 1;
                }
            }
        }
        assert!(roots > 1000, "{roots} root cells");
        assert!(proved > 100, "{proved} cells proved regular");
        assert!(sampled > 5000);
    }
}
