//! The validated robot: geometry (docs/model.md §2), cables (§3) and wrenches (§4).

use crate::config::{ConfigError, ConfigText, Mode, Override, RawConfig, Role};
use crate::grid::Grid;
use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};

/// Name of the built-in robot.
pub const DEFAULT_PRESET: &str = "ls2n-psw";

/// The built-in robots: (name, description, TOML text).
pub const PRESETS: &[(&str, &str, &str)] = &[
    (
        "ls2n-psw",
        "CDPR with parallel spherical wrist after Métillon et al. 2021 (1,451,520 arrangements)",
        include_str!("../ls2n-psw.toml"),
    ),
    (
        "ls2n-psw-reduced",
        "the same robot with the paper's reduced single candidates R1, R6, R11 (120,960 arrangements)",
        include_str!("../ls2n-psw-reduced.toml"),
    ),
];

/// Smallest cable length; a shorter cable makes the pose infeasible (docs/model.md §3).
pub const MIN_CABLE_LENGTH: f64 = 1e-9;

/// A point on the frame where a cable leaves towards the plate (F0).
#[derive(Debug, Clone, PartialEq)]
pub struct Exit {
    /// Name, e.g. `A1`.
    pub name: String,
    /// a_j in F0 (m).
    pub position: Vector3<f64>,
}

/// An anchor candidate on the top plate (F1).
#[derive(Debug, Clone, PartialEq)]
pub struct Anchor {
    /// Name, e.g. `R1`.
    pub name: String,
    /// b_k in F1 (m).
    pub position: Vector3<f64>,
    /// Single-cable candidate or loop strand.
    pub role: Role,
}

/// The parallel spherical wrist (docs/model.md §4, eqs. 10–23).
#[derive(Debug, Clone, PartialEq)]
pub struct Wrist {
    /// r_s, sphere radius (m).
    pub sphere_radius: f64,
    /// r_o, omni-wheel radius (m).
    pub omniwheel_radius: f64,
    /// r_d, drum radius (m).
    pub drum_radius: f64,
    /// α (rad).
    pub alpha: f64,
    /// β (rad).
    pub beta: f64,
    /// γ_i (rad), i = 1..3.
    pub gamma: [f64; 3],
    /// m_e¹: external moment on the sphere, in F1 (N m).
    pub external_moment: Vector3<f64>,
    /// μ ≥ 0: moment the wrist holds by static friction (N m).
    pub moment_tolerance: f64,
}

impl Wrist {
    /// Outward normal n_i at contact i (F1).
    pub fn normal(&self, i: usize) -> Vector3<f64> {
        let (sa, ca) = self.alpha.sin_cos();
        let (sg, cg) = self.gamma[i].sin_cos();
        Vector3::new(sa * cg, sa * sg, ca)
    }

    /// Drive direction v_i = cos β e_i + sin β (n_i × e_i) (F1).
    pub fn drive(&self, i: usize) -> Vector3<f64> {
        let (sg, cg) = self.gamma[i].sin_cos();
        let e = Vector3::new(-sg, cg, 0.0);
        let n = self.normal(i);
        self.beta.cos() * e + self.beta.sin() * n.cross(&e)
    }

    /// A = r_s [(n_i × v_i)ᵀ] (rows i = 1..3): A ω = B φ̇.
    pub fn a(&self) -> Matrix3<f64> {
        let mut a = Matrix3::zeros();
        for i in 0..3 {
            let row = self.normal(i).cross(&self.drive(i)) * self.sphere_radius;
            a.set_row(i, &row.transpose());
        }
        a
    }

    /// B = r_o I.
    pub fn b(&self) -> Matrix3<f64> {
        Matrix3::identity() * self.omniwheel_radius
    }

    /// J = A⁻¹ B: ω = J φ̇. `None` if A is singular.
    pub fn j(&self) -> Option<Matrix3<f64>> {
        self.a().try_inverse().map(|ai| ai * self.b())
    }

    /// The moment map of the wheels on the sphere, J⁻ᵀ = Aᵀ / r_o (F1): m = J⁻ᵀ τ.
    pub fn moment_map(&self) -> Matrix3<f64> {
        self.a().transpose() / self.omniwheel_radius
    }
}

/// The workspace grid and mode of the config (`[workspace]`).
#[derive(Debug, Clone, PartialEq)]
pub struct WorkspaceSpec {
    /// Default mode.
    pub mode: Mode,
    /// The grid.
    pub grid: Grid,
    /// θ_max (degrees): the largest tilt of the plate that equilibrium mode accepts
    /// (`workspace.tilt_max_deg`, default [`DEFAULT_TILT_MAX_DEG`]), in (0, 90].
    pub tilt_max_deg: f64,
}

/// Default `workspace.tilt_max_deg`: the paper measures up to 10° of parasitic inclination.
pub const DEFAULT_TILT_MAX_DEG: f64 = 10.0;

/// A validated robot config. Build with [`Robot::from_toml`] or [`Robot::preset`].
#[derive(Debug, Clone)]
pub struct Robot {
    /// Robot name.
    pub name: String,
    /// g (m/s², F0).
    pub gravity: Vector3<f64>,
    /// Frame box min (F0).
    pub frame_min: Vector3<f64>,
    /// Frame box max (F0).
    pub frame_max: Vector3<f64>,
    /// Exit points, in order.
    pub exits: Vec<Exit>,
    /// Moving mass m (kg).
    pub mass: f64,
    /// Centre of mass c (F1).
    pub center_of_mass: Vector3<f64>,
    /// ZYX Euler angles [yaw, pitch, roll] (degrees) as given.
    pub orientation_zyx_deg: [f64; 3],
    /// R = Rz(yaw) Ry(pitch) Rx(roll).
    pub rotation: Matrix3<f64>,
    /// Anchor candidates, in order.
    pub anchors: Vec<Anchor>,
    /// Loops: (strand a, strand b) anchor indices; loop i drives omni-wheel i.
    pub loops: Vec<[usize; 2]>,
    /// t_min (N).
    pub tension_min: f64,
    /// t_max (N).
    pub tension_max: f64,
    /// n_SC, number of single-actuated cables.
    pub singles: usize,
    /// Anchor indices of the single candidates, in config order.
    pub single_candidates: Vec<usize>,
    /// The wrist.
    pub wrist: Wrist,
    /// `[workspace]`.
    pub workspace: WorkspaceSpec,
    /// The resolved TOML text (after `--set`), as read.
    pub toml: String,
    /// φ ↦ det S · S φ for the robot's symmetries in equilibrium mode, identity first
    /// ([`crate::symmetry::tilt_maps`]).
    pub tilt_maps: std::sync::Arc<[Matrix3<f64>]>,
}

impl Robot {
    /// A built-in robot by name (see [`PRESETS`]).
    pub fn preset(name: &str) -> Result<Robot, ConfigError> {
        let text = preset_text(name)?;
        Robot::from_toml_with(text, &[]).map_err(|e| e.with_origin(format!("built-in {name}")))
    }

    /// Parses and validates a config text.
    pub fn from_toml(text: &str) -> Result<Robot, ConfigError> {
        Robot::from_toml_with(text, &[])
    }

    /// Parses a config text, applies `--set` overrides, validates.
    pub fn from_toml_with(text: &str, overrides: &[Override]) -> Result<Robot, ConfigError> {
        let ct = ConfigText::new(text, overrides)?;
        let raw = ct.raw()?;
        Robot::from_raw(&ct, raw)
    }

    /// This robot with more overrides applied (re-validated).
    pub fn with_overrides(&self, overrides: &[Override]) -> Result<Robot, ConfigError> {
        Robot::from_toml_with(&self.toml, overrides)
    }

    /// Validates the raw config (docs/model.md §8).
    pub fn from_raw(ct: &ConfigText, raw: RawConfig) -> Result<Robot, ConfigError> {
        let e = |key: &str, msg: String| ct.error(key, msg);
        let finite3 = |key: &str, v: &[f64; 3]| -> Result<Vector3<f64>, ConfigError> {
            for (i, x) in v.iter().enumerate() {
                if !x.is_finite() {
                    return Err(e(
                        key,
                        format!("component {i} is {x}: numbers must be finite"),
                    ));
                }
            }
            Ok(Vector3::from(*v))
        };
        let finite = |key: &str, x: f64| -> Result<f64, ConfigError> {
            if x.is_finite() {
                Ok(x)
            } else {
                Err(e(key, format!("{x}: numbers must be finite")))
            }
        };
        let positive = |key: &str, x: f64| -> Result<f64, ConfigError> {
            let x = finite(key, x)?;
            if x > 0.0 {
                Ok(x)
            } else {
                Err(e(key, format!("must be > 0, got {x}")))
            }
        };
        if raw.name.trim().is_empty() {
            return Err(e("name", "must not be empty".into()));
        }
        let gravity = finite3("gravity", &raw.gravity)?;
        let frame_min = finite3("frame.min", &raw.frame.min)?;
        let frame_max = finite3("frame.max", &raw.frame.max)?;
        for k in 0..3 {
            if frame_min[k] >= frame_max[k] {
                return Err(e(
                    "frame.max",
                    format!(
                        "must exceed frame.min in every component (component {k}: {} ≤ {})",
                        frame_max[k], frame_min[k]
                    ),
                ));
            }
        }
        if raw.exit.is_empty() {
            return Err(e("exit", "at least one [[exit]] is needed".into()));
        }
        let mut exits = Vec::with_capacity(raw.exit.len());
        for (j, x) in raw.exit.iter().enumerate() {
            let key = format!("exit[{j}]");
            check_name(ct, &format!("{key}.name"), &x.name)?;
            if let Some(d) = exits.iter().position(|o: &Exit| o.name == x.name) {
                return Err(e(
                    &format!("{key}.name"),
                    format!("duplicate exit name `{}` (also exit[{d}])", x.name),
                ));
            }
            exits.push(Exit {
                name: x.name.clone(),
                position: finite3(&format!("{key}.position"), &x.position)?,
            });
        }
        let mass = finite("platform.mass", raw.platform.mass)?;
        if mass < 0.0 {
            return Err(e("platform.mass", format!("must be ≥ 0, got {mass}")));
        }
        let center_of_mass = finite3("platform.center_of_mass", &raw.platform.center_of_mass)?;
        let zyx = finite3(
            "platform.orientation_zyx_deg",
            &raw.platform.orientation_zyx_deg,
        )?;
        let rotation = rotation_zyx_deg([zyx[0], zyx[1], zyx[2]]);

        let mut anchors: Vec<Anchor> = Vec::with_capacity(raw.anchor.len());
        for (k, a) in raw.anchor.iter().enumerate() {
            let key = format!("anchor[{k}]");
            check_name(ct, &format!("{key}.name"), &a.name)?;
            if let Some(d) = anchors.iter().position(|o| o.name == a.name) {
                return Err(e(
                    &format!("{key}.name"),
                    format!("duplicate anchor name `{}` (also anchor[{d}])", a.name),
                ));
            }
            anchors.push(Anchor {
                name: a.name.clone(),
                position: finite3(&format!("{key}.position"), &a.position)?,
                role: a.role,
            });
        }
        let find_anchor = |key: &str, name: &str| -> Result<usize, ConfigError> {
            anchors.iter().position(|a| a.name == name).ok_or_else(|| {
                e(
                    key,
                    format!("unknown anchor `{name}` (anchors: {})", names(&anchors)),
                )
            })
        };
        if raw.loops.len() != 3 {
            return Err(e(
                "loop",
                format!(
                    "the wrist has three omni-wheels, so exactly 3 [[loop]] are needed, got {}",
                    raw.loops.len()
                ),
            ));
        }
        let mut loops: Vec<[usize; 2]> = Vec::new();
        for (i, l) in raw.loops.iter().enumerate() {
            let key = format!("loop[{i}].strands");
            let mut pair = [0usize; 2];
            for (s, name) in l.strands.iter().enumerate() {
                let k = find_anchor(&key, name)?;
                if anchors[k].role != Role::Loop {
                    return Err(e(
                        &key,
                        format!(
                            "strand `{name}` is a `single` anchor; loop strands must have role = \"loop\""
                        ),
                    ));
                }
                if loops.iter().flatten().any(|&o| o == k) || (s == 1 && pair[0] == k) {
                    return Err(e(
                        &key,
                        format!("anchor `{name}` is used by two loop strands"),
                    ));
                }
                pair[s] = k;
            }
            loops.push(pair);
        }
        for (k, a) in anchors.iter().enumerate() {
            if a.role == Role::Loop && !loops.iter().flatten().any(|&o| o == k) {
                return Err(e(
                    &format!("anchor[{k}].role"),
                    format!(
                        "anchor `{}` has role \"loop\" but no [[loop]] uses it",
                        a.name
                    ),
                ));
            }
        }
        let t_min = finite("cables.tension_min", raw.cables.tension_min)?;
        let t_max = finite("cables.tension_max", raw.cables.tension_max)?;
        if t_min < 0.0 {
            return Err(e(
                "cables.tension_min",
                format!("must be ≥ 0 (cables only pull), got {t_min}"),
            ));
        }
        if t_min >= t_max {
            return Err(e(
                "cables.tension_max",
                format!("must exceed cables.tension_min ({t_min}), got {t_max}"),
            ));
        }
        let single_candidates: Vec<usize> = match &raw.cables.single_candidates {
            None => (0..anchors.len())
                .filter(|&k| anchors[k].role == Role::Single)
                .collect(),
            Some(list) => {
                let mut v = Vec::new();
                for name in list {
                    let k = find_anchor("cables.single_candidates", name)?;
                    if anchors[k].role != Role::Single {
                        return Err(e(
                            "cables.single_candidates",
                            format!(
                                "`{name}` has role \"loop\"; single candidates must be `single` anchors"
                            ),
                        ));
                    }
                    if v.contains(&k) {
                        return Err(e(
                            "cables.single_candidates",
                            format!("duplicate name `{name}`"),
                        ));
                    }
                    v.push(k);
                }
                v
            }
        };
        let singles = raw.cables.singles as usize;
        if singles > single_candidates.len() {
            return Err(e(
                "cables.singles",
                format!(
                    "{singles} single cables but only {} single candidates",
                    single_candidates.len()
                ),
            ));
        }
        let n_cables = 2 * loops.len() + singles;
        if n_cables > MAX_CABLES_MODEL {
            return Err(e(
                "cables.singles",
                format!("{n_cables} cables; at most {MAX_CABLES_MODEL} are supported"),
            ));
        }
        if exits.len() < n_cables {
            return Err(e(
                "exit",
                format!(
                    "{} exits for {n_cables} cables (6 loop strands + {singles} singles): every cable needs its own exit",
                    exits.len()
                ),
            ));
        }
        let w = &raw.wrist;
        let wrist = Wrist {
            sphere_radius: positive("wrist.sphere_radius", w.sphere_radius)?,
            omniwheel_radius: positive("wrist.omniwheel_radius", w.omniwheel_radius)?,
            drum_radius: positive("wrist.drum_radius", w.drum_radius)?,
            alpha: finite("wrist.alpha_deg", w.alpha_deg)?.to_radians(),
            beta: finite("wrist.beta_deg", w.beta_deg)?.to_radians(),
            gamma: {
                let g = finite3("wrist.gamma_deg", &w.gamma_deg)?;
                [g[0].to_radians(), g[1].to_radians(), g[2].to_radians()]
            },
            external_moment: finite3("wrist.external_moment", &w.external_moment)?,
            moment_tolerance: finite("wrist.moment_tolerance", w.moment_tolerance)?,
        };
        if wrist.moment_tolerance < 0.0 {
            return Err(e(
                "wrist.moment_tolerance",
                format!("μ must be ≥ 0, got {}", wrist.moment_tolerance),
            ));
        }
        // A singular A: the wheels cannot turn the sphere about some axis. Its rows scale
        // with the sphere's radius, so A / r is tested (a radius out of range is refused
        // with its own key below, not as a singular A through an underflow).
        let a = wrist.a() / wrist.sphere_radius;
        let det = a.determinant();
        if det.is_nan() || det.abs() <= 1e-9 {
            return Err(e(
                "wrist.alpha_deg",
                format!(
                    "the wrist matrix A is singular (det A / r³ = {:.3e}) for alpha_deg = {}, beta_deg = {}, gamma_deg = {:?}: the omni-wheels cannot drive every rotation",
                    a.determinant(),
                    w.alpha_deg,
                    w.beta_deg,
                    w.gamma_deg
                ),
            ));
        }
        let ws = &raw.workspace;
        let wmin = match &ws.min {
            Some(v) => finite3("workspace.min", v)?,
            None => frame_min,
        };
        let wmax = match &ws.max {
            Some(v) => finite3("workspace.max", v)?,
            None => frame_max,
        };
        for k in 0..3 {
            if wmin[k] > wmax[k] {
                return Err(e(
                    "workspace.max",
                    format!("must be ≥ workspace.min in every component (component {k})"),
                ));
            }
        }
        let grid = Grid::new(wmin, wmax, ws.divisions).map_err(|m| e("workspace.divisions", m))?;
        let tilt_max_deg = ws.tilt_max_deg.unwrap_or(DEFAULT_TILT_MAX_DEG);
        if !(tilt_max_deg > 0.0 && tilt_max_deg <= 90.0) {
            return Err(e(
                "workspace.tilt_max_deg",
                format!("must be in (0, 90] degrees, got {tilt_max_deg}"),
            ));
        }
        let mut robot = Robot {
            tilt_maps: std::sync::Arc::from(vec![Matrix3::identity()]),
            name: raw.name.clone(),
            gravity,
            frame_min,
            frame_max,
            exits,
            mass,
            center_of_mass,
            orientation_zyx_deg: [zyx[0], zyx[1], zyx[2]],
            rotation,
            anchors,
            loops,
            tension_min: t_min,
            tension_max: t_max,
            singles,
            single_candidates,
            wrist,
            workspace: WorkspaceSpec {
                mode: ws.mode,
                grid,
                tilt_max_deg,
            },
            toml: ct.text.clone(),
        };
        check_supported_ranges(ct, &robot)?;
        robot.tilt_maps = crate::symmetry::tilt_maps(&robot).into();
        Ok(robot)
    }

    /// Whether a position `p` (F0) lies in the supported range: within
    /// [`ranges::FAR_OVER_D`] frame diagonals of the frame's centre (farther, the cable
    /// lengths lose their digits, and their squares overflow). The rule of the exits and the
    /// grid box at load time, and of the points given to the Python API. `Err` says how far
    /// the point lies and the range.
    pub fn check_point(&self, p: &Vector3<f64>) -> Result<(), String> {
        let d = length(&(self.frame_max - self.frame_min));
        let far = ranges::FAR_OVER_D * d;
        let dist = length(&(p - 0.5 * (self.frame_max + self.frame_min)));
        if dist > far {
            Err(format!(
                "lies {dist:e} m from the frame's centre; the supported range is up to {} D = \
                 {far:e} m",
                ranges::FAR_OVER_D
            ))
        } else {
            Ok(())
        }
    }

    /// n_c = 2·n_loops + n_SC.
    pub fn cable_count(&self) -> usize {
        2 * self.loops.len() + self.singles
    }

    /// Cable names in cable order: `L1a, L1b, L2a, …, S1, S2, …`.
    pub fn cable_names(&self) -> Vec<String> {
        let mut v = Vec::with_capacity(self.cable_count());
        for i in 0..self.loops.len() {
            v.push(format!("L{}a", i + 1));
            v.push(format!("L{}b", i + 1));
        }
        for i in 0..self.singles {
            v.push(format!("S{}", i + 1));
        }
        v
    }

    /// The gravity wrench w_g = [m g ; (R c) × (m g)] (eq. 8), F0, moments about P.
    pub fn gravity_wrench(&self) -> Vector6<f64> {
        let f = self.gravity * self.mass;
        let m = (self.rotation * self.center_of_mass).cross(&f);
        Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z)
    }

    /// Column of W_TP for a cable from exit `exit` to anchor `anchor` with the plate at `p`:
    /// `[u ; (R b) × u]`, u = (a − p − R b)/ℓ. `None` when ℓ < [`MIN_CABLE_LENGTH`].
    pub fn cable_column(
        &self,
        exit: usize,
        anchor: usize,
        p: &Vector3<f64>,
    ) -> Option<Vector6<f64>> {
        self.cable_column_rotated(exit, anchor, p, &self.rotation)
    }

    /// Column of W_SW for cable `cable` (F0): R (Aᵀ/r_o) W_c[:, cable] (eq. 23 corrected).
    /// Zero for single cables.
    pub fn wrist_column(&self, cable: usize) -> Vector3<f64> {
        let loop_i = cable / 2;
        if loop_i >= self.loops.len() {
            return Vector3::zeros();
        }
        let sign = if cable.is_multiple_of(2) { 1.0 } else { -1.0 };
        let map = self.rotation * self.wrist.moment_map();
        map.column(loop_i) * (sign * self.wrist.drum_radius)
    }

    /// W_c (3×n): W_c[i, a_i] = r_d, W_c[i, b_i] = −r_d (loop torques τ = W_c t).
    pub fn loop_torque_matrix(&self) -> nalgebra::DMatrix<f64> {
        let n = self.cable_count();
        let mut wc = nalgebra::DMatrix::zeros(3, n);
        for i in 0..self.loops.len().min(3) {
            wc[(i, 2 * i)] = self.wrist.drum_radius;
            wc[(i, 2 * i + 1)] = -self.wrist.drum_radius;
        }
        wc
    }

    /// m_e = R m_e¹, the external moment on the sphere in F0.
    pub fn external_moment_f0(&self) -> Vector3<f64> {
        self.rotation * self.wrist.external_moment
    }

    /// Column of W_TP for a cable from exit `exit` to anchor `anchor` with the plate at `p`
    /// and orientation `rot` (any orientation, not only the config's): `[u ; (R b) × u]`.
    /// `None` when ℓ < [`MIN_CABLE_LENGTH`].
    pub fn cable_column_rotated(
        &self,
        exit: usize,
        anchor: usize,
        p: &Vector3<f64>,
        rot: &Matrix3<f64>,
    ) -> Option<Vector6<f64>> {
        let rb = rot * self.anchors[anchor].position;
        let l = self.exits[exit].position - p - rb;
        let len = l.norm();
        if len < MIN_CABLE_LENGTH || !len.is_finite() {
            return None;
        }
        let u = l / len;
        let m = rb.cross(&u);
        Some(Vector6::new(u.x, u.y, u.z, m.x, m.y, m.z))
    }

    /// Position of anchor `k` in F0 with the plate at `p`: p + R b_k.
    pub fn anchor_world(&self, k: usize, p: &Vector3<f64>) -> Vector3<f64> {
        p + self.rotation * self.anchors[k].position
    }
}

/// The ranges of values the engine supports (README "Supported ranges"): outside them a
/// config is refused, inside every verdict is right (tested at their edges against the
/// reference). D is the frame's diagonal, W = m·|g| the weight.
pub mod ranges {
    /// t_max / W ≥ this.
    pub const TMAX_OVER_WEIGHT_MIN: f64 = 1e-3;
    /// t_max / W ≤ this: beyond, the boundary band (tol·t_max) is no longer small against
    /// the weight, and cancellations of tensions that large swamp it.
    pub const TMAX_OVER_WEIGHT_MAX: f64 = 1e4;
    /// (t_max − t_min) / t_max ≥ this: the tension box is not a sliver.
    pub const TENSION_WIDTH_MIN: f64 = 1e-3;
    /// D ≥ this (m).
    pub const FRAME_DIAGONAL_MIN: f64 = 1e-3;
    /// D ≤ this (m).
    pub const FRAME_DIAGONAL_MAX: f64 = 1e4;
    /// Exits and the workspace box lie within this many D of the frame's centre.
    pub const FAR_OVER_D: f64 = 10.0;
    /// Anchor radii |b_k| and the centre of mass |c| are at most D; the wrist radii lie in
    /// `[SMALL_OVER_D·D, D]`.
    pub const SMALL_OVER_D: f64 = 1e-6;
    /// |m_e| and μ are at most this many t_max·D.
    pub const MOMENT_OVER_TMAX_D: f64 = 1e4;
}

/// The Euclidean length of `v` without overflow or underflow in its squares (a plain
/// `norm()` of `[1e200, 0, 0]` is ∞, of `[0, 0, 1e-300]` zero): the range checks then name
/// the value the config holds.
fn length(v: &Vector3<f64>) -> f64 {
    let s = v.amax();
    if s == 0.0 || !s.is_finite() {
        s
    } else {
        s * (v / s).norm()
    }
}

/// Refuses a robot outside the supported ranges ([`ranges`]), naming the key and the range.
fn check_supported_ranges(ct: &ConfigText, r: &Robot) -> Result<(), ConfigError> {
    use ranges::*;
    let e = |key: &str, msg: String| Err(ct.error(key, msg));
    let g = length(&r.gravity);
    if g == 0.0 {
        return e(
            "gravity",
            "must not be zero: tensions are measured against the weight m·|g|".into(),
        );
    }
    let weight = r.mass * g;
    if weight == 0.0 {
        return e(
            "platform.mass",
            "must be > 0: tensions are measured against the weight m·|g|".into(),
        );
    }
    let (t_min, t_max) = (r.tension_min, r.tension_max);
    let ratio = t_max / weight;
    if !(TMAX_OVER_WEIGHT_MIN..=TMAX_OVER_WEIGHT_MAX).contains(&ratio) {
        return e(
            "cables.tension_max",
            format!(
                "t_max / (m·|g|) = {ratio:.3e} is outside the supported range \
                 [{TMAX_OVER_WEIGHT_MIN:e}, {TMAX_OVER_WEIGHT_MAX:e}] (t_max = {t_max} N, \
                 weight {weight:.6e} N)"
            ),
        );
    }
    if (t_max - t_min) < TENSION_WIDTH_MIN * t_max {
        return e(
            "cables.tension_min",
            format!(
                "(t_max − t_min) / t_max = {:e} is below the supported minimum \
                 {TENSION_WIDTH_MIN:e} (t_min = {t_min}, t_max = {t_max})",
                (t_max - t_min) / t_max
            ),
        );
    }
    let d = length(&(r.frame_max - r.frame_min));
    if !(FRAME_DIAGONAL_MIN..=FRAME_DIAGONAL_MAX).contains(&d) {
        return e(
            "frame.max",
            format!(
                "the frame's diagonal D = {d:e} m is outside the supported range \
                 [{FRAME_DIAGONAL_MIN:e}, {FRAME_DIAGONAL_MAX:e}] m"
            ),
        );
    }
    let near = |key: &str, x: &Vector3<f64>| r.check_point(x).or_else(|m| e(key, m));
    for (j, x) in r.exits.iter().enumerate() {
        near(&format!("exit[{j}].position"), &x.position)?;
    }
    near("workspace.min", &r.workspace.grid.min)?;
    near("workspace.max", &r.workspace.grid.max)?;
    let within_d = |key: &str, what: &str, v: f64| {
        if v > d {
            e(
                key,
                format!(
                    "{what} = {v:e} m exceeds the frame's diagonal D = {d:e} m (supported: ≤ D)"
                ),
            )
        } else {
            Ok(())
        }
    };
    for (k, a) in r.anchors.iter().enumerate() {
        within_d(
            &format!("anchor[{k}].position"),
            "the anchor's distance to the plate centre",
            length(&a.position),
        )?;
    }
    within_d("platform.center_of_mass", "|c|", length(&r.center_of_mass))?;
    let w = &r.wrist;
    for (key, v) in [
        ("wrist.sphere_radius", w.sphere_radius),
        ("wrist.omniwheel_radius", w.omniwheel_radius),
        ("wrist.drum_radius", w.drum_radius),
    ] {
        let lo = SMALL_OVER_D * d;
        if !(lo..=d).contains(&v) {
            return e(
                key,
                format!(
                    "{v:e} m is outside the supported range [{SMALL_OVER_D:e} D, D] = \
                     [{lo:e}, {d:e}] m"
                ),
            );
        }
    }
    let mmax = MOMENT_OVER_TMAX_D * t_max * d;
    for (key, v) in [
        ("wrist.external_moment", length(&w.external_moment)),
        ("wrist.moment_tolerance", w.moment_tolerance),
    ] {
        if v > mmax {
            return e(
                key,
                format!(
                    "{v:e} N m exceeds the supported maximum {MOMENT_OVER_TMAX_D:e}·t_max·D = \
                     {mmax:e} N m"
                ),
            );
        }
    }
    Ok(())
}

/// Largest cable count the model accepts (matches the feasibility crate's `MAX_CABLES`).
pub const MAX_CABLES_MODEL: usize = 16;

fn check_name(ct: &ConfigText, key: &str, name: &str) -> Result<(), ConfigError> {
    if name.is_empty() || name.chars().any(|c| c.is_whitespace() || c == ',') {
        return Err(ct.error(
            key,
            format!("`{name}`: names must be non-empty, without spaces or commas"),
        ));
    }
    Ok(())
}

fn names(anchors: &[Anchor]) -> String {
    anchors
        .iter()
        .map(|a| a.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// R = Rz(yaw) Ry(pitch) Rx(roll), angles in degrees.
pub fn rotation_zyx_deg(zyx: [f64; 3]) -> Matrix3<f64> {
    let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), zyx[0].to_radians());
    let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), zyx[1].to_radians());
    let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), zyx[2].to_radians());
    (rz * ry * rx).into_inner()
}

/// The TOML text of a built-in robot.
pub fn preset_text(name: &str) -> Result<&'static str, ConfigError> {
    PRESETS
        .iter()
        .find(|p| p.0 == name)
        .map(|p| p.2)
        .ok_or_else(|| {
            ConfigError::new(
                "preset",
                format!(
                    "unknown preset `{name}` (built-in: {})",
                    PRESETS.iter().map(|p| p.0).collect::<Vec<_>>().join(", ")
                ),
            )
        })
}
