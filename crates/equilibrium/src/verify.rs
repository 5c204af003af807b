//! Verification of an equilibrium orientation (docs/model.md §9): the equation residual,
//! the tension bounds and the stability of the pose along its free motion.

use crate::pose::Pose;
use crate::setup::{MAX_CABLES, Setup};
use nalgebra::{Vector3, Vector6};

/// Largest residual |M t̄ + w′| (non-dimensional, in units of F and F·L) of an orientation
/// that counts as an equilibrium.
pub const RESIDUAL_MAX: f64 = 1e-7;

/// Smallest non-dimensional curvature κ/(F·L) of a stable pose; below it (zero or negative)
/// the pose is not stable.
pub const STABLE_MIN: f64 = 1e-6;

/// A verified equilibrium of the plate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equilibrium {
    /// φ, the rotation vector of R R0ᵀ (rad, F0).
    pub phi: Vector3<f64>,
    /// θ = |φ| (rad).
    pub tilt: f64,
    /// Strand tensions (N), cable order (loop strands a, b, then singles).
    pub tensions: [f64; MAX_CABLES],
    /// Tension margin min_j min(t_j − t_min, t_max − t_j) (N).
    pub margin: f64,
    /// Curvature of the potential along the free motion (N·m, for the unit free motion
    /// of the non-dimensional problem: |(δp/L, δψ)| = 1): positive when stable.
    pub curvature: f64,
    /// Residual |M t̄ + w′| (non-dimensional).
    pub residual: f64,
}

impl Equilibrium {
    /// Whether it is admissible: tensions within bounds (margin ≥ −tol, tol in N) and
    /// stable.
    pub fn admissible(&self, s: &Setup, tol: f64) -> bool {
        self.margin >= -tol && self.curvature > STABLE_MIN * s.force * s.length
    }

    /// Whether it is admissible and within the tilt limit.
    pub fn counts(&self, s: &Setup, tol: f64) -> bool {
        self.admissible(s, tol) && self.tilt <= s.tilt_max * (1.0 + 1e-12)
    }
}

/// The equilibrium at `phi`, if the plate balances there (residual ≤ [`RESIDUAL_MAX`] with
/// M of full rank): tensions, margin, curvature. `None` otherwise.
///
/// With more than 5 effective cables the plate balances on a region of orientations: this
/// is then [`crate::region::examine_region`] (the tensions of the largest margin).
pub fn examine(s: &Setup, p: &Vector3<f64>, phi: &Vector3<f64>) -> Option<Equilibrium> {
    if s.n_eff != 5 {
        let mut lp = cablespace_feasibility::seidel::Lp::new();
        return crate::region::examine_region(s, p, phi, &mut lp);
    }
    let pose = Pose::new(s, p, phi)?;
    let ((tbar, residual), nu) = pose.tensions_and_motion()?;
    if !(residual <= RESIDUAL_MAX) {
        return None;
    }
    let tensions = s.strands_of_scaled(&tbar);
    let curvature = curvature(s, &pose, &tensions, &nu);
    Some(Equilibrium {
        phi: *phi,
        tilt: phi.norm(),
        tensions,
        margin: s.margin(&tensions),
        curvature,
        residual,
    })
}

/// The second derivative of U + Σ t̄_k L_k along the free motion ν (N·m): the Hessian of the
/// Lagrangian −m g·(p + R c) + Σ_j t_j ℓ_j in the twist (δp = L ν_p, δψ = ν_ψ). At an
/// equilibrium the gradient of this Lagrangian vanishes, so the value does not depend on
/// how the orientation is parametrised.
pub fn curvature(s: &Setup, pose: &Pose, t: &[f64; MAX_CABLES], nu: &Vector6<f64>) -> f64 {
    let dp = Vector3::new(nu[0], nu[1], nu[2]) * s.length;
    let dw = Vector3::new(nu[3], nu[4], nu[5]);
    let w2 = dw.norm_squared();
    let mut q = 0.0;
    for j in 0..s.n {
        let (r, u) = (pose.r[j], pose.u[j]);
        let v = dp + dw.cross(&r);
        let uv = u.dot(&v);
        q += t[j]
            * ((v.norm_squared() - uv * uv) / pose.len[j] - u.dot(&dw) * dw.dot(&r)
                + u.dot(&r) * w2);
    }
    let w = s.weight;
    q - (w.dot(&dw) * dw.dot(&pose.rc) - w.dot(&pose.rc) * w2)
}
