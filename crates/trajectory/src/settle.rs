//! The settled pose under locked effective lengths (docs/model.md §10): where the plate
//! comes to rest when the winches hold their lengths.
//!
//! With the 5 effective lengths L_k locked, the plate keeps one degree of freedom: a curve
//! of poses whose tangent is the free motion ν (the null vector of Mᵀ). Along it the
//! potential U changes at the rate −F·L·(ŵ′·ν); an equilibrium is where that rate is zero.
//! The rest pose is found by descending U along the curve from the start (each step
//! re-projected onto the locked lengths by minimum-norm Gauss–Newton), bracketing the
//! sign change of the rate and bisecting it. A start that is itself an unstable
//! equilibrium is left both ways; the rest pose of lower potential is kept.

use cablespace_equilibrium::pose::Pose;
use cablespace_equilibrium::setup::{MAX_CABLES, Setup};
use cablespace_equilibrium::verify::{STABLE_MIN, curvature};
use cablespace_equilibrium::{exp_so3, orthonormalize};
use nalgebra::{Matrix3, SMatrix, Vector3, Vector5, Vector6};

/// What happened at a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// A stable rest pose with every tension within bounds.
    Ok,
    /// A cable below t_min there (slack, or as good as).
    Slack,
    /// A cable above t_max there.
    Over,
    /// No stable rest pose found (the plate would run away along its free motion, or only
    /// an unstable equilibrium was found).
    Unstable,
    /// The branch was lost: the locked lengths could not be met, or a cable reached zero
    /// length on the way.
    Lost,
    /// The plate snapped: its rest pose moved far more than the command in one sample
    /// (the branch it followed ended, at a fold, and it fell to another).
    Jump,
}

impl Status {
    /// The word in result files.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Slack => "slack",
            Status::Over => "over",
            Status::Unstable => "unstable",
            Status::Lost => "lost",
            Status::Jump => "jump",
        }
    }
}

/// A settled pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settled {
    /// Position p′ (F0).
    pub p: Vector3<f64>,
    /// Orientation R′.
    pub rot: Matrix3<f64>,
    /// φ′, the rotation vector of R′ R0ᵀ.
    pub phi: Vector3<f64>,
    /// Strand tensions (N), cable order.
    pub tensions: [f64; MAX_CABLES],
    /// Curvature of the potential along the free motion (N·m), > 0 when stable.
    pub curvature: f64,
    /// |M t̄ + w′| (non-dimensional).
    pub residual: f64,
    /// What happened.
    pub status: Status,
}

/// A pose on the locked-length curve: position, orientation, the pose, the free motion.
type OnCurve = (Vector3<f64>, Matrix3<f64>, Pose, Vector6<f64>);

/// Most steps of a descent.
const MAX_STEPS: usize = 2000;

/// Locked-length constraint solver and descent for one arrangement.
pub struct Settler<'a> {
    s: &'a Setup,
    target: [f64; MAX_CABLES],
}

impl<'a> Settler<'a> {
    /// Locks the effective lengths at `target` (m). The setup must have n_eff = 5 (the
    /// checks of [`crate::run`]).
    pub fn new(s: &'a Setup, target: [f64; MAX_CABLES]) -> Settler<'a> {
        Settler { s, target }
    }

    /// Minimum-norm Gauss–Newton onto the locked lengths from (p, R). `None` when it does
    /// not converge or a cable reaches zero length.
    pub fn project(
        &self,
        p: &Vector3<f64>,
        rot: &Matrix3<f64>,
    ) -> Option<(Vector3<f64>, Matrix3<f64>, Pose)> {
        let s = self.s;
        let (mut p, mut rot) = (*p, *rot);
        for _ in 0..50 {
            let pose = Pose::at(s, &p, &rot)?;
            let l = pose.effective_lengths(s);
            let mut c = Vector5::zeros();
            for k in 0..5 {
                c[k] = l[k] - self.target[k];
            }
            if c.amax() < 1e-12 * s.length.max(1.0) {
                return Some((p, rot, pose));
            }
            // dL = −L M̂ᵀ ξ̂ with ξ̂ = (δp/L, δψ): ξ̂ = M̂ (M̂ᵀM̂)⁻¹ c / L.
            let m: SMatrix<f64, 6, 5> = pose.m;
            let y = (m.transpose() * m).cholesky()?.solve(&(c / s.length));
            let xi: Vector6<f64> = m * y;
            p += Vector3::new(xi[0], xi[1], xi[2]) * s.length;
            rot = orthonormalize(&(exp_so3(&Vector3::new(xi[3], xi[4], xi[5])) * rot));
        }
        None
    }

    /// The rate h = ŵ′·ν of the potential's fall along the free motion ν (oriented along
    /// `along` when given), and ν.
    fn rate(&self, pose: &Pose, along: Option<&Vector6<f64>>) -> Option<(f64, Vector6<f64>)> {
        let mut nu = pose.free_motion()?;
        if let Some(a) = along
            && nu.dot(a) < 0.0
        {
            nu = -nu;
        }
        Some((pose.w.dot(&nu), nu))
    }

    fn moved(
        &self,
        p: &Vector3<f64>,
        rot: &Matrix3<f64>,
        nu: &Vector6<f64>,
        step: f64,
    ) -> (Vector3<f64>, Matrix3<f64>) {
        let l = self.s.length;
        (
            p + Vector3::new(nu[0], nu[1], nu[2]) * (l * step),
            orthonormalize(&(exp_so3(&(Vector3::new(nu[3], nu[4], nu[5]) * step)) * rot)),
        )
    }

    /// Descends the potential along the free motion from (p, R) (on the locked lengths) in
    /// the direction `sign` · ν, ν oriented along `hint` when given; returns the rest pose.
    fn descend(
        &self,
        p: Vector3<f64>,
        rot: Matrix3<f64>,
        hint: Option<Vector6<f64>>,
    ) -> Option<OnCurve> {
        let (mut p, mut rot, mut pose) = self.project(&p, &rot)?;
        let (h0, nu0) = self.rate(&pose, hint.as_ref())?;
        // U falls along +ν when h > 0.
        let mut dir = if h0 >= 0.0 { nu0 } else { -nu0 };
        let mut h = h0.abs();
        let mut step = 2e-3;
        for _ in 0..MAX_STEPS {
            let (p1, r1) = self.moved(&p, &rot, &dir, step);
            let Some((p1, r1, pose1)) = self.project(&p1, &r1) else {
                if step < 1e-9 {
                    return None;
                }
                step *= 0.25;
                continue;
            };
            let (h1, nu1) = self.rate(&pose1, Some(&dir))?;
            if h1 <= 0.0 {
                // The fall stopped between (p, R) and the step: bisect the step length.
                let (mut lo, mut hi) = (0.0, step);
                let mut best = (p1, r1, pose1, nu1);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    let (pm, rm) = self.moved(&p, &rot, &dir, mid);
                    let Some((pm, rm, posem)) = self.project(&pm, &rm) else {
                        break;
                    };
                    let (hm, num) = self.rate(&posem, Some(&dir))?;
                    best = (pm, rm, posem, num);
                    if hm.abs() < 1e-15 || hi - lo < 1e-14 {
                        break;
                    }
                    if hm > 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                return Some(best);
            }
            (p, rot, pose, dir) = (p1, r1, pose1, nu1);
            let _ = &pose;
            // Larger steps while the fall goes on, smaller as it slows.
            step = if h1 < h {
                (step * 1.2).min(0.02)
            } else {
                (step * 1.5).min(0.02)
            };
            h = h1;
        }
        None
    }

    fn finish(
        &self,
        p: Vector3<f64>,
        rot: Matrix3<f64>,
        pose: &Pose,
        nu: &Vector6<f64>,
    ) -> Settled {
        let s = self.s;
        let (tb, residual) = pose.tensions().unwrap_or((Vector5::zeros(), f64::INFINITY));
        let tensions = s.strands_of_scaled(&tb);
        let kappa = curvature(s, pose, &tensions, nu);
        let stable = kappa > STABLE_MIN * s.force * s.length;
        let lo = tensions[..s.n]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let hi = tensions[..s.n]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let status = if !(residual <= 1e-7) {
            Status::Lost
        } else if !stable {
            Status::Unstable
        } else if lo < s.t_min {
            Status::Slack
        } else if hi > s.t_max {
            Status::Over
        } else {
            Status::Ok
        };
        Settled {
            p,
            rot,
            phi: pose.phi,
            tensions,
            curvature: kappa,
            residual,
            status,
        }
    }

    /// The rest pose reached from (p, R): descend; at an unstable equilibrium, leave it both
    /// ways and keep the rest pose of lower potential. `None` only when the locked lengths
    /// cannot be met at the start.
    pub fn settle(&self, p: &Vector3<f64>, rot: &Matrix3<f64>) -> Option<Settled> {
        let s = self.s;
        let (p0, r0, pose0) = self.project(p, rot)?;
        let nu0 = pose0.free_motion()?;
        let h0 = pose0.w.dot(&nu0);
        let tb = pose0.tensions().map_or(Vector5::zeros(), |(t, _)| t);
        let k0 = curvature(s, &pose0, &s.strands_of_scaled(&tb), &nu0);
        let at_rest = h0.abs() < 1e-13;
        if at_rest && k0 > STABLE_MIN * s.force * s.length {
            return Some(self.finish(p0, r0, &pose0, &nu0));
        }
        if !at_rest {
            return Some(match self.descend(p0, r0, None) {
                Some((p1, r1, pose1, nu1)) => self.finish(p1, r1, &pose1, &nu1),
                None => Settled {
                    status: Status::Lost,
                    ..self.finish(p0, r0, &pose0, &nu0)
                },
            });
        }
        // An unstable equilibrium: step off both ways.
        let mut best: Option<(f64, Settled)> = None;
        for sign in [1.0, -1.0] {
            let (p1, r1) = self.moved(&p0, &r0, &(nu0 * sign), 1e-4);
            if let Some((p2, r2, pose2, nu2)) = self.descend(p1, r1, Some(nu0 * sign)) {
                let u = pose2.potential(s, &p2);
                let settled = self.finish(p2, r2, &pose2, &nu2);
                if best.as_ref().is_none_or(|(bu, _)| u < *bu) {
                    best = Some((u, settled));
                }
            }
        }
        Some(match best {
            Some((_, st)) => st,
            None => Settled {
                status: Status::Unstable,
                ..self.finish(p0, r0, &pose0, &nu0)
            },
        })
    }
}
