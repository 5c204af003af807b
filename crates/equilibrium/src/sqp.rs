//! The fast local solver: sequential quadratic programming for
//! min |φ|² subject to g(φ) = 0, the tension bounds and stability (docs/model.md §9).
//!
//! At each iterate φ_k, g and the effective tensions t̄ are linearised (forward
//! differences); the step δ minimises |φ_k + δ|² on the tangent plane g + ∇g·δ = 0 within
//! the linearised bounds lo ≤ t̄ + J δ ≤ hi and the linearised stability curvature
//! κ + ∇κ·δ ≥ 2 κ_min. On the plane δ = δ0 + B z (B an orthonormal
//! basis of ∇g⊥), this is the projection of a point onto a convex polygon in ℝ², solved
//! exactly by enumerating its edges and vertices. The limit is verified by
//! [`crate::verify::examine`] before anything is reported.

use crate::pose::Pose;
use crate::setup::Setup;
use crate::verify::{Equilibrium, STABLE_MIN, curvature, examine};
use nalgebra::{Vector2, Vector3, Vector5};

/// Iterations before giving up.
const MAX_ITERATIONS: usize = 40;
/// Forward-difference step (rad).
const H: f64 = 1e-7;
/// Largest step (rad).
const TRUST: f64 = 0.2;
/// Most linearised constraints: 2 bounds per effective cable, and stability.
const MAX_ROWS: usize = 13;

/// The outcome of the local solver.
#[derive(Debug, Clone, Copy)]
pub enum Local {
    /// Converged to an equilibrium (verified; admissibility still to be checked).
    Converged(Equilibrium),
    /// The linearised bounds have no point on the tangent plane: locally, no orientation
    /// near the surface keeps the tensions within bounds.
    Empty,
    /// No convergence, a zero-length cable or a rank-deficient M on the way.
    Failed,
}

/// g, the effective tensions (scaled) and the non-dimensional curvature κ/(F·L) at `phi`.
fn eval(s: &Setup, p: &Vector3<f64>, phi: &Vector3<f64>) -> Option<(f64, Vector5<f64>, f64)> {
    let pose = Pose::new(s, p, phi)?;
    let ((t, _), nu) = pose.tensions_and_motion()?;
    let strands = s.strands_of_scaled(&t);
    let kappa = curvature(s, &pose, &strands, &nu) / (s.force * s.length);
    Some((pose.g(), t, kappa))
}

/// SQP from `start`; `evals` counts the evaluations of the pose.
pub fn solve(s: &Setup, p: &Vector3<f64>, start: &Vector3<f64>, evals: &mut u64) -> Local {
    if s.n_eff != 5 {
        // The surface det[M | w′] = 0 exists for 5 effective cables only.
        return Local::Failed;
    }
    let mut phi = *start;
    let inv_f = 1.0 / s.force;
    for _ in 0..MAX_ITERATIONS {
        *evals += 4;
        let Some((g0, t0, k0)) = eval(s, p, &phi) else {
            return Local::Failed;
        };
        let mut grad = Vector3::zeros();
        let mut jac = [Vector3::<f64>::zeros(); 5];
        let mut dk = Vector3::zeros();
        for i in 0..3 {
            let mut q = phi;
            q[i] += H;
            let Some((gi, ti, ki)) = eval(s, p, &q) else {
                return Local::Failed;
            };
            grad[i] = (gi - g0) / H;
            dk[i] = (ki - k0) / H;
            for k in 0..5 {
                jac[k][i] = (ti[k] - t0[k]) / H;
            }
        }
        let gn = grad.norm();
        if !(gn > 0.0) || !gn.is_finite() {
            return Local::Failed;
        }
        let nrm = grad / gn;
        let d0 = nrm * (-g0 / gn);
        let helper = if nrm.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let b1 = nrm.cross(&helper).normalize();
        let b2 = nrm.cross(&b1);
        let c = phi + d0;
        let z0 = -Vector2::new(b1.dot(&c), b2.dot(&c));
        // Rows a·z ≤ b of the linearised bounds.
        let mut rows = [(Vector2::zeros(), 0.0); MAX_ROWS];
        let mut m = 0;
        for k in 0..s.n_eff {
            let a = Vector2::new(jac[k].dot(&b1), jac[k].dot(&b2));
            let base = t0[k] + jac[k].dot(&d0);
            rows[m] = (a, s.hi[k] * inv_f - base);
            rows[m + 1] = (-a, base - s.lo[k] * inv_f);
            m += 2;
        }
        // Stability: κ + ∇κ·δ ≥ 2 κ_min (a margin over the verified threshold).
        rows[m] = (
            -Vector2::new(dk.dot(&b1), dk.dot(&b2)),
            k0 + dk.dot(&d0) - 2.0 * STABLE_MIN,
        );
        m += 1;
        let Some(z) = project(&z0, &rows[..m]) else {
            return Local::Empty;
        };
        let mut delta = d0 + b1 * z.x + b2 * z.y;
        let len = delta.norm();
        if len > TRUST {
            delta *= TRUST / len;
        }
        phi += delta;
        if !phi.iter().all(|x| x.is_finite()) {
            return Local::Failed;
        }
        // Forward differences leave steps of ~1e-9 rad of noise at the limit.
        if len < 1e-8 {
            *evals += 1;
            return match examine(s, p, &phi) {
                Some(e) => Local::Converged(e),
                None => Local::Failed,
            };
        }
    }
    Local::Failed
}

/// The point of the polygon {z : a_j·z ≤ b_j} nearest to `z0`, or `None` when the polygon
/// is empty. The nearest point is `z0` itself, the projection onto an edge's line, or a
/// vertex: every feasible candidate is tried.
fn project(z0: &Vector2<f64>, rows: &[(Vector2<f64>, f64)]) -> Option<Vector2<f64>> {
    let scale = rows
        .iter()
        .map(|(a, b)| a.norm() * z0.norm().max(1.0) + b.abs())
        .fold(1e-300, f64::max);
    let slack = 1e-12 * scale;
    let inside = |z: &Vector2<f64>| rows.iter().all(|(a, b)| a.dot(z) <= b + slack);
    if inside(z0) {
        return Some(*z0);
    }
    let mut best: Option<(f64, Vector2<f64>)> = None;
    let mut offer = |z: Vector2<f64>| {
        if inside(&z) {
            let d = (z - z0).norm_squared();
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, z));
            }
        }
    };
    for (i, (a, b)) in rows.iter().enumerate() {
        let aa = a.norm_squared();
        if aa > 0.0 {
            offer(z0 - a * ((a.dot(z0) - b) / aa));
        }
        for (c, d) in &rows[i + 1..] {
            let det = a.x * c.y - a.y * c.x;
            if det.abs() > 1e-14 * a.norm() * c.norm() {
                offer(Vector2::new(
                    (b * c.y - a.y * d) / det,
                    (a.x * d - b * c.x) / det,
                ));
            }
        }
    }
    best.map(|(_, z)| z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_onto_a_square_and_an_empty_polygon() {
        let rows = [
            (Vector2::new(1.0, 0.0), 1.0),
            (Vector2::new(-1.0, 0.0), 1.0),
            (Vector2::new(0.0, 1.0), 1.0),
            (Vector2::new(0.0, -1.0), 1.0),
        ];
        let z = project(&Vector2::new(3.0, 0.5), &rows).unwrap();
        assert!((z - Vector2::new(1.0, 0.5)).norm() < 1e-12);
        let z = project(&Vector2::new(3.0, -4.0), &rows).unwrap();
        assert!((z - Vector2::new(1.0, -1.0)).norm() < 1e-12);
        let z = project(&Vector2::new(0.2, 0.3), &rows).unwrap();
        assert_eq!(z, Vector2::new(0.2, 0.3));
        let empty = [
            (Vector2::new(1.0, 0.0), -1.0),
            (Vector2::new(-1.0, 0.0), -1.0),
        ];
        assert!(project(&Vector2::new(0.0, 0.0), &empty).is_none());
    }
}
