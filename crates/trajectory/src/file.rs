//! Trajectory files (TOML, docs/model.md §10): a start position, then segments, each a
//! fifth-order move of the plate to `to` in `duration` seconds, optionally turning the
//! sphere by `sphere_angle_deg` about `sphere_axis` (F1) relative to the plate.

use cablespace_model::{ConfigError, Robot, config::ConfigText};
use nalgebra::Vector3;
use serde::Deserialize;

/// Most samples one run takes (a settled pose each, kept in memory): 10⁶, e.g. 10,000 s at
/// 100 Hz.
pub const MAX_SAMPLES: usize = 1_000_000;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTrajectory {
    name: Option<String>,
    start: [f64; 3],
    segment: Vec<RawSegment>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSegment {
    duration: f64,
    to: [f64; 3],
    sphere_axis: Option<[f64; 3]>,
    sphere_angle_deg: Option<f64>,
}

/// One segment of a trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Duration (s), > 0.
    pub duration: f64,
    /// End position of the plate (F0).
    pub to: Vector3<f64>,
    /// Unit axis of the sphere's rotation relative to the plate (F1); zero when it does not
    /// turn.
    pub sphere_axis: Vector3<f64>,
    /// Angle of that rotation over the segment (rad).
    pub sphere_angle: f64,
}

/// A validated trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Name (the file's `name`, or the built-in's).
    pub name: String,
    /// Start position of the plate (F0).
    pub start: Vector3<f64>,
    /// The segments, in order.
    pub segments: Vec<Segment>,
}

/// The built-in trajectories after the paper's §6, placed in the built-in robot's frame:
/// (name, description, TOML).
pub const BUILTINS: &[(&str, &str, &str)] = &[
    (
        "paper-t1",
        "T1: the sphere turns a full circle about x0, then y0, then z0, the plate fixed at (0, −0.875, 1.0)",
        "name = \"paper-t1\"\nstart = [0.0, -0.875, 1.0]\n\n[[segment]]\nduration = 10.0\nto = [0.0, -0.875, 1.0]\nsphere_axis = [1.0, 0.0, 0.0]\nsphere_angle_deg = 360.0\n\n[[segment]]\nduration = 10.0\nto = [0.0, -0.875, 1.0]\nsphere_axis = [0.0, 1.0, 0.0]\nsphere_angle_deg = 360.0\n\n[[segment]]\nduration = 10.0\nto = [0.0, -0.875, 1.0]\nsphere_axis = [0.0, 0.0, 1.0]\nsphere_angle_deg = 360.0\n",
    ),
    (
        "paper-t2",
        "T2: the plate along four straight segments of a 0.8 m × 0.7 m rectangle at z = 1.2 m, the sphere fixed on the plate",
        "name = \"paper-t2\"\nstart = [-0.4, -0.35, 1.2]\n\n[[segment]]\nduration = 5.0\nto = [0.4, -0.35, 1.2]\n\n[[segment]]\nduration = 5.0\nto = [0.4, 0.35, 1.2]\n\n[[segment]]\nduration = 5.0\nto = [-0.4, 0.35, 1.2]\n\n[[segment]]\nduration = 5.0\nto = [-0.4, -0.35, 1.2]\n",
    ),
    (
        "paper-t3",
        "T3: the plate up 0.8 m and back down at (0, −0.35, ·) while the sphere turns a full circle about z0, then about x0",
        "name = \"paper-t3\"\nstart = [0.0, -0.35, 0.8]\n\n[[segment]]\nduration = 10.0\nto = [0.0, -0.35, 1.6]\nsphere_axis = [0.0, 0.0, 1.0]\nsphere_angle_deg = 360.0\n\n[[segment]]\nduration = 10.0\nto = [0.0, -0.35, 0.8]\nsphere_axis = [1.0, 0.0, 0.0]\nsphere_angle_deg = 360.0\n",
    ),
];

impl Trajectory {
    /// A built-in trajectory.
    pub fn builtin(name: &str, robot: &Robot) -> Result<Trajectory, ConfigError> {
        let text = BUILTINS
            .iter()
            .find(|b| b.0 == name)
            .map(|b| b.2)
            .ok_or_else(|| {
                ConfigError::new(
                    "--builtin",
                    format!(
                        "unknown trajectory `{name}` (built-in: {})",
                        BUILTINS.iter().map(|b| b.0).collect::<Vec<_>>().join(", ")
                    ),
                )
            })?;
        Trajectory::from_toml(text, robot).map_err(|e| e.with_origin(format!("built-in {name}")))
    }

    /// Parses and validates a trajectory file for `robot`: unknown keys, non-finite
    /// numbers, durations ≤ 0, a zero sphere axis and positions outside the robot's frame
    /// box are errors naming the key.
    pub fn from_toml(text: &str, robot: &Robot) -> Result<Trajectory, ConfigError> {
        let ct = ConfigText::new(text, &[])?;
        let raw: RawTrajectory = ct.parse()?;
        let inside = |key: &str, v: &[f64; 3]| -> Result<Vector3<f64>, ConfigError> {
            if v.iter().any(|x| !x.is_finite()) {
                return Err(ct.error(key, format!("must be finite, got {v:?}")));
            }
            let p = Vector3::from(*v);
            for k in 0..3 {
                if p[k] < robot.frame_min[k] || p[k] > robot.frame_max[k] {
                    return Err(ct.error(
                        key,
                        format!(
                            "{v:?} is outside the frame box [{:?}, {:?}]",
                            robot.frame_min.as_slice(),
                            robot.frame_max.as_slice()
                        ),
                    ));
                }
            }
            Ok(p)
        };
        let start = inside("start", &raw.start)?;
        if raw.segment.is_empty() {
            return Err(ct.error("segment", "a trajectory needs at least one [[segment]]"));
        }
        let mut segments = Vec::with_capacity(raw.segment.len());
        for (i, s) in raw.segment.iter().enumerate() {
            let key = |k: &str| format!("segment[{i}].{k}");
            if !(s.duration.is_finite() && s.duration > 0.0) {
                return Err(ct.error(
                    &key("duration"),
                    format!("must be a finite number of seconds > 0, got {}", s.duration),
                ));
            }
            let to = inside(&key("to"), &s.to)?;
            let angle = s.sphere_angle_deg.unwrap_or(0.0);
            if !angle.is_finite() {
                return Err(ct.error(&key("sphere_angle_deg"), "must be finite"));
            }
            let axis = match s.sphere_axis {
                Some(a) => {
                    let v = Vector3::from(a);
                    if !(v.iter().all(|x| x.is_finite()) && v.norm() > 1e-12) {
                        return Err(ct.error(
                            &key("sphere_axis"),
                            format!("must be a finite non-zero vector, got {a:?}"),
                        ));
                    }
                    v.normalize()
                }
                None if angle != 0.0 => {
                    return Err(ct.error(
                        &key("sphere_axis"),
                        "missing key (sphere_angle_deg needs an axis)",
                    ));
                }
                None => Vector3::zeros(),
            };
            segments.push(Segment {
                duration: s.duration,
                to,
                sphere_axis: axis,
                sphere_angle: angle.to_radians(),
            });
        }
        Ok(Trajectory {
            name: raw.name.unwrap_or_else(|| "trajectory".into()),
            start,
            segments,
        })
    }

    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        self.segments.iter().map(|s| s.duration).sum()
    }

    /// The number of whole sampling periods at `rate` Hz (the samples are one more, and
    /// the end when it falls between): refused, naming the rate and the duration, beyond
    /// [`MAX_SAMPLES`] or for a rate that is not a positive finite number. The check of
    /// [`Trajectory::sample_times`], without building the times.
    pub fn periods(&self, rate: f64) -> Result<usize, String> {
        let duration = self.duration();
        let count = (duration * rate).floor();
        if rate.is_finite() && rate > 0.0 && count < MAX_SAMPLES as f64 {
            Ok(count as usize)
        } else {
            Err(format!(
                "{duration} s at {rate} Hz: more than the supported {MAX_SAMPLES} samples \
                 (lower the rate or shorten the segments' durations)"
            ))
        }
    }

    /// The sample times at `rate` Hz: 0, 1/rate, …, and the end when it falls between;
    /// refused as [`Trajectory::periods`] refuses.
    pub fn sample_times(&self, rate: f64) -> Result<Vec<f64>, String> {
        let n = self.periods(rate)?;
        let mut times: Vec<f64> = (0..=n).map(|k| k as f64 / rate).collect();
        if self.duration() - times[n] > 1e-9 {
            times.push(self.duration());
        }
        Ok(times)
    }

    /// The commanded state at time `t` (clamped to the trajectory): plate position, and
    /// the sphere's rotation relative to the plate accumulated so far as a list of
    /// (axis, angle) per segment — see [`Trajectory::sample`].
    pub fn sample(&self, t: f64) -> Sample {
        let mut t0 = 0.0;
        let mut from = self.start;
        let mut turns = Vec::with_capacity(self.segments.len());
        for (i, s) in self.segments.iter().enumerate() {
            let last = i + 1 == self.segments.len();
            if t < t0 + s.duration || last {
                let tau = ((t - t0) / s.duration).clamp(0.0, 1.0);
                let (q, dq) = quintic(tau);
                turns.push((s.sphere_axis, s.sphere_angle * q));
                return Sample {
                    t,
                    position: from + (s.to - from) * q,
                    velocity: (s.to - from) * (dq / s.duration),
                    turns,
                };
            }
            turns.push((s.sphere_axis, s.sphere_angle));
            t0 += s.duration;
            from = s.to;
        }
        unreachable!("a trajectory has at least one segment")
    }
}

/// s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ and ds/dτ: zero velocity and acceleration at both ends.
pub fn quintic(tau: f64) -> (f64, f64) {
    let t2 = tau * tau;
    let t3 = t2 * tau;
    (
        t3 * (10.0 - 15.0 * tau + 6.0 * t2),
        30.0 * t2 * (1.0 - 2.0 * tau + t2),
    )
}

/// The commanded state at one time.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Plate position (F0); the plate is commanded at R0.
    pub position: Vector3<f64>,
    /// Plate velocity (m/s).
    pub velocity: Vector3<f64>,
    /// The sphere's rotations relative to the plate so far: (unit axis in F1, angle in rad)
    /// of every segment up to this one, the current one partial.
    pub turns: Vec<(Vector3<f64>, f64)>,
}
