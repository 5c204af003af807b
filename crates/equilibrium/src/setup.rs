//! What stays fixed for one arrangement (docs/model.md §9): the strand differences d, the
//! bounds of the effective tensions, the geometry of each cable and the scales of the
//! non-dimensional problem.

use crate::EquilibriumError;
use crate::pose::MAX_EFF;
use cablespace_model::{Arrangement, Robot};
use nalgebra::{Matrix3, Vector3};

/// Largest number of cables (the feasibility crate's limit).
pub const MAX_CABLES: usize = cablespace_feasibility::MAX_CABLES;

/// The effective cables of an arrangement: loop i pulls with t̄_i on both strands (plus the
/// fixed differences ±d_i/2), a single cable with its own tension.
#[derive(Debug, Clone)]
pub struct Setup {
    /// n_c, the number of cables (strands count one each).
    pub n: usize,
    /// Number of loops (3).
    pub n_loops: usize,
    /// n_eff = n_loops + n_SC.
    pub n_eff: usize,
    /// a of each cable (F0), cable order.
    pub exit: [Vector3<f64>; MAX_CABLES],
    /// b of each cable (F1), cable order.
    pub anchor: [Vector3<f64>; MAX_CABLES],
    /// d_i = t_ia − t_ib (N), fixed by the sphere's equilibrium: d = −(r_o/r_d) A⁻ᵀ m_e¹.
    pub diff: [f64; 3],
    /// Lower bound of each effective tension (N): t_min + |d_i|/2 for loop i, t_min for a
    /// single.
    pub lo: [f64; MAX_CABLES],
    /// Upper bound of each effective tension (N): t_max − |d_i|/2, t_max.
    pub hi: [f64; MAX_CABLES],
    /// t_min (N).
    pub t_min: f64,
    /// t_max (N).
    pub t_max: f64,
    /// m g (N, F0).
    pub weight: Vector3<f64>,
    /// c, the centre of mass (F1).
    pub com: Vector3<f64>,
    /// R0, the config orientation of the plate.
    pub r0: Matrix3<f64>,
    /// F, the force scale: max(t_max, m|g|).
    pub force: f64,
    /// L, the length scale of moments about P: the largest |b| of the arrangement or |c|.
    pub length: f64,
    /// θ_max (rad).
    pub tilt_max: f64,
    /// The robot's symmetries acting on rotation vectors ([`Robot::tilt_maps`]): the global
    /// scan's directions are a set they map to itself.
    pub tilt_maps: std::sync::Arc<[Matrix3<f64>]>,
    /// The vertical (along −g, F0): the scan's refinement builds its tangent frames on it,
    /// which every symmetry maps to ± itself.
    pub up: Vector3<f64>,
}

/// The largest `workspace.tilt_max_deg` (degrees) the workspace and the search accept in
/// equilibrium mode. The solvers' scans sample the tilt ball with a fixed number of rays and
/// steps, so their samples spread apart as θ_max grows: `cablespace bench equilibrium
/// --cases 20000 --set workspace.tilt_max_deg=T` gave 0 disagreements with the reference at
/// 10° (also at 10⁵ cases) and 20°, and 1 at 30°, 45°, 60° and 90° (2,000 cases there).
/// Beyond this limit a point's verdict could be wrong, so such a config is refused.
pub const TILT_MAX_SUPPORTED_DEG: f64 = 20.0;

impl Setup {
    /// [`Setup::new`] for the equilibrium mode's workspace and search: also refuses a
    /// `workspace.tilt_max_deg` above [`TILT_MAX_SUPPORTED_DEG`] (trajectories, which
    /// predict the tilt without a limit, use [`Setup::new`]).
    pub fn for_search(robot: &Robot, arr: &Arrangement) -> Result<Setup, EquilibriumError> {
        let t = robot.workspace.tilt_max_deg;
        if t > TILT_MAX_SUPPORTED_DEG {
            return Err(EquilibriumError::Unsupported(format!(
                "`workspace.tilt_max_deg` = {t} is above {TILT_MAX_SUPPORTED_DEG}°, the largest \
                 tilt limit at which the solvers' agreement with the reference is measured \
                 (their scans of the tilt ball grow too sparse beyond it)"
            )));
        }
        Setup::new(robot, arr)
    }

    /// The setup of arrangement `arr` of `robot`. Equilibrium mode needs 5 ≤ n_eff ≤
    /// [`MAX_EFF`]: with 5 effective cables the plate balances on a surface of orientations,
    /// with more on a region ([`crate::region`]); with fewer it balances only on curves or
    /// isolated orientations, which are not searched (an error naming `cables.singles`).
    pub fn new(robot: &Robot, arr: &Arrangement) -> Result<Setup, EquilibriumError> {
        let n = robot.cable_count();
        let n_loops = robot.loops.len();
        let n_eff = n_loops + robot.singles;
        if n_eff < 5 {
            return Err(EquilibriumError::Unsupported(format!(
                "equilibrium mode needs at least 5 effective cables (the loops + `cables.singles`); \
                 this robot has {n_eff} ({n_loops} loops, `cables.singles` = {}): with fewer the \
                 plate balances only on curves or isolated orientations, which are not searched",
                robot.singles
            )));
        }
        if n > MAX_CABLES || n_eff > MAX_EFF {
            return Err(EquilibriumError::Unsupported(format!(
                "equilibrium mode supports at most {MAX_EFF} effective cables (the loops + \
                 `cables.singles`); this robot has {n_eff} ({n_loops} loops, `cables.singles` = {})",
                robot.singles
            )));
        }
        let w = &robot.wrist;
        let a_t_inv = w.a().transpose().try_inverse().ok_or_else(|| {
            EquilibriumError::Unsupported("the wrist matrix A is singular".into())
        })?;
        let d = -(w.omniwheel_radius / w.drum_radius) * (a_t_inv * w.external_moment);
        let mut s = Setup {
            n,
            n_loops,
            n_eff,
            exit: [Vector3::zeros(); MAX_CABLES],
            anchor: [Vector3::zeros(); MAX_CABLES],
            diff: [d.x, d.y, d.z],
            lo: [0.0; MAX_CABLES],
            hi: [0.0; MAX_CABLES],
            t_min: robot.tension_min,
            t_max: robot.tension_max,
            weight: robot.gravity * robot.mass,
            com: robot.center_of_mass,
            r0: robot.rotation,
            force: 1.0,
            length: 1.0,
            tilt_max: robot.workspace.tilt_max_deg.to_radians(),
            tilt_maps: robot.tilt_maps.clone(),
            up: -robot.gravity.normalize(),
        };
        let mut length = robot.center_of_mass.norm();
        for i in 0..n {
            s.exit[i] = robot.exits[arr.exits[i]].position;
            s.anchor[i] = robot.anchors[arr.anchors[i]].position;
            length = length.max(s.anchor[i].norm());
        }
        for k in 0..n_eff {
            let half = if k < n_loops {
                s.diff[k].abs() / 2.0
            } else {
                0.0
            };
            s.lo[k] = robot.tension_min + half;
            s.hi[k] = robot.tension_max - half;
        }
        s.force = robot.tension_max.max(s.weight.norm());
        // A plate with every anchor at P and the centre of mass at P has no moment arm:
        // any positive length scale keeps the moment rows finite.
        s.length = if length > 0.0 { length } else { 1.0 };
        Ok(s)
    }

    /// Whether every effective tension has a non-empty range (|d_i| ≤ t_max − t_min).
    pub fn bounds_possible(&self) -> bool {
        (0..self.n_eff).all(|k| self.lo[k] <= self.hi[k])
    }

    /// The strand tensions (cable order, N) of effective tensions `tbar` (N).
    pub fn strand_tensions(&self, tbar: &[f64]) -> [f64; MAX_CABLES] {
        let mut t = [0.0; MAX_CABLES];
        for i in 0..self.n_loops {
            t[2 * i] = tbar[i] + self.diff[i] / 2.0;
            t[2 * i + 1] = tbar[i] - self.diff[i] / 2.0;
        }
        for s in 0..self.n - 2 * self.n_loops {
            t[2 * self.n_loops + s] = tbar[self.n_loops + s];
        }
        t
    }

    /// The strand tensions (N) of non-dimensional effective tensions `tbar` (units of F).
    pub fn strands_of_scaled(&self, tbar: &nalgebra::Vector5<f64>) -> [f64; MAX_CABLES] {
        let mut t = [0.0; MAX_CABLES];
        for (k, x) in tbar.iter().enumerate() {
            t[k] = x * self.force;
        }
        self.strand_tensions(&t)
    }

    /// The tension margin of strand tensions `t` (N): min_j min(t_j − t_min, t_max − t_j).
    pub fn margin(&self, t: &[f64; MAX_CABLES]) -> f64 {
        t[..self.n]
            .iter()
            .map(|&x| (x - self.t_min).min(self.t_max - x))
            .fold(f64::INFINITY, f64::min)
    }
}
