//! `cablespace trajectory`: commands and settled poses along a trajectory.

use crate::commands::{load_robot, parse_id};
use crate::{CmdResult, ConfigArgs, Failure, Format};
use cablespace_model::Mode;
use cablespace_output::csv::push_f64;
use cablespace_search::settings;
use cablespace_trajectory::distribution::Method;
use cablespace_trajectory::{Status, Trajectory};
use clap::Args;
use std::path::PathBuf;

/// `cablespace trajectory ID (--file F | --builtin NAME) …`.
#[derive(Debug, Args)]
pub struct TrajectoryArgs {
    /// Arrangement id.
    id: String,
    #[command(flatten)]
    config: ConfigArgs,
    /// A trajectory file (TOML: `start`, then `[[segment]]` tables with `duration`, `to`,
    /// optional `sphere_axis` and `sphere_angle_deg`).
    #[arg(
        long,
        value_name = "FILE",
        conflicts_with = "builtin",
        required_unless_present = "builtin"
    )]
    file: Option<PathBuf>,
    /// A built-in trajectory: paper-t1, paper-t2 or paper-t3.
    #[arg(long, value_name = "NAME")]
    builtin: Option<String>,
    /// Samples per second (at most 10⁶ samples over the whole trajectory).
    #[arg(long, value_name = "HZ", default_value_t = 100.0)]
    rate: f64,
    /// Output format: csv (one row per sample: t, the commanded position and wheel angles, the
    /// winch lengths, then the settled pose, its tilt, tensions, stability and status; see
    /// --level for the level-plate columns) or json (the same fields).
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    format: Format,
    /// Write to FILE (atomically) instead of stdout.
    #[arg(long, short = 'o', value_name = "FILE")]
    out: Option<PathBuf>,
    /// Also write the trajectory as a Foxglove time series (MCAP): the settled plate and
    /// its cables over time, the commanded path, the tilt on `/tilt`.
    #[arg(long, value_name = "FILE")]
    mcap: Option<PathBuf>,
    /// Hold the plate at R0 (`platform` or `hybrid` statics, see --mode) and report a
    /// tension vector per sample instead of a settled pose: columns
    /// t,x,y,z,psi1..3,len_<cable>…,ten_<cable>…,status (`ok`, or `infeasible` with empty
    /// tensions where no tension vector within bounds exists).
    #[arg(long)]
    level: bool,
    /// With --level: `platform` or `hybrid` (default: the config's workspace.mode).
    #[arg(long, value_name = "MODE", requires = "level", value_parser = settings::parse_mode)]
    mode: Option<Mode>,
    /// With --level: `max-margin` (the margin LP's tensions, default) or `min-norm` (the
    /// least 2-norm tensions within bounds, a QP).
    #[arg(
        long,
        value_name = "METHOD",
        default_value = "max-margin",
        requires = "level"
    )]
    distribution: String,
}

pub fn run(a: &TrajectoryArgs) -> CmdResult {
    let robot = load_robot(&a.config)?;
    let id = parse_id(&robot, &a.id)?;
    if !(a.rate.is_finite() && a.rate > 0.0 && a.rate <= 1e5) {
        return Err(Failure::input(format!(
            "--rate: must be a number of samples per second in (0, 100000], got {}",
            a.rate
        )));
    }
    let traj = match (&a.file, &a.builtin) {
        (Some(path), _) => {
            let text = std::fs::read_to_string(path).map_err(|e| {
                Failure::input(format!("--file {}: cannot read: {e}", path.display()))
            })?;
            Trajectory::from_toml(&text, &robot)
                .map_err(|e| Failure::input(e.with_origin(path.display().to_string())))?
        }
        (None, Some(name)) => Trajectory::builtin(name, &robot).map_err(Failure::input)?,
        (None, None) => return Err(Failure::input("--file or --builtin is required")),
    };
    // Refused before any solve: a rate × duration beyond MAX_SAMPLES would not fit in memory.
    traj.periods(a.rate)
        .map_err(|e| Failure::input(format!("--rate: {e}")))?;
    if let Some(path) = &a.mcap {
        crate::mcap_out::check_writable(path)?;
    }
    let arr = robot.arrangement(id).map_err(Failure::input)?;
    if a.level {
        return level(a, &robot, &arr, &traj);
    }
    let rows = cablespace_trajectory::run(&robot, &arr, &traj, a.rate)
        .map_err(|e| Failure::input(e.to_string()))?;
    let names = robot.cable_names();
    let n = names.len();
    let text = if a.format == Format::Json {
        let v: Vec<_> = rows
            .iter()
            .map(|r| {
                let st = &r.settled;
                serde_json::json!({
                    "t": r.t, "x": r.position.x, "y": r.position.y, "z": r.position.z,
                    "psi": r.psi, "lengths": &r.lengths[..n],
                    "settled": {"x": st.p.x, "y": st.p.y, "z": st.p.z,
                        "rot": [st.phi.x, st.phi.y, st.phi.z], "tilt_deg": st.phi.norm().to_degrees(),
                        "tensions": &st.tensions[..n], "stable": st.curvature > 0.0 && st.status != Status::Unstable,
                        "curvature": st.curvature},
                    "status": st.status.as_str(),
                })
            })
            .collect();
        serde_json::to_string_pretty(&serde_json::json!({
            "id": id, "trajectory": traj.name, "rate": a.rate, "cables": names, "samples": v,
        }))
        .expect("json")
            + "\n"
    } else {
        let mut s = String::with_capacity(rows.len() * 400);
        push_command_header(&mut s, &names);
        s.push_str(",x_s,y_s,z_s,rot_x,rot_y,rot_z,tilt_deg");
        for c in &names {
            s.push_str(",ten_");
            s.push_str(c);
        }
        s.push_str(",stable,status,curvature\n");
        let nan = || Failure::runtime("NaN in a trajectory row");
        for r in &rows {
            let st = &r.settled;
            let mut fields: Vec<f64> = vec![r.t, r.position.x, r.position.y, r.position.z];
            fields.extend_from_slice(&r.psi);
            fields.extend_from_slice(&r.lengths[..n]);
            fields.extend_from_slice(&[st.p.x, st.p.y, st.p.z, st.phi.x, st.phi.y, st.phi.z]);
            fields.push(st.phi.norm().to_degrees());
            fields.extend_from_slice(&st.tensions[..n]);
            for (k, f) in fields.iter().enumerate() {
                if k > 0 {
                    s.push(',');
                }
                push_f64(&mut s, *f).map_err(|_| nan())?;
            }
            let stable = st.status != Status::Unstable && st.status != Status::Lost;
            s.push_str(if stable { ",1," } else { ",0," });
            s.push_str(st.status.as_str());
            s.push(',');
            push_f64(
                &mut s,
                if st.curvature.is_finite() {
                    st.curvature
                } else {
                    0.0
                },
            )
            .map_err(|_| nan())?;
            s.push('\n');
        }
        s
    };
    crate::commands::emit(text.as_bytes(), a.out.as_deref())?;
    if let Some(path) = &a.mcap {
        crate::mcap_out::write_trajectory(path, &robot, &arr, &rows, &traj.name)?;
    }
    let tilts: Vec<f64> = rows
        .iter()
        .map(|r| r.settled.phi.norm().to_degrees())
        .collect();
    let max = tilts.iter().copied().fold(0.0, f64::max);
    let rms = (tilts.iter().map(|t| t * t).sum::<f64>() / tilts.len().max(1) as f64).sqrt();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for r in &rows {
        for t in &r.settled.tensions[..n] {
            lo = lo.min(*t);
            hi = hi.max(*t);
        }
    }
    let count = |st: Status| rows.iter().filter(|r| r.settled.status == st).count();
    eprintln!(
        "arrangement {id}, trajectory {} ({:.1} s, {} samples at {} Hz): tilt max {max:.2}°, RMS {rms:.2}°; tensions {lo:.2}…{hi:.2} N; samples slack {}, over {}, unstable {}, lost {}, jumps {}",
        traj.name,
        traj.duration(),
        rows.len(),
        a.rate,
        count(Status::Slack),
        count(Status::Over),
        count(Status::Unstable),
        count(Status::Lost),
        count(Status::Jump),
    );
    Ok(())
}

/// The command columns both outputs start with: `t,x,y,z,psi1,psi2,psi3,len_<cable>…`.
fn push_command_header(s: &mut String, names: &[String]) {
    s.push_str("t,x,y,z,psi1,psi2,psi3");
    for c in names {
        s.push_str(",len_");
        s.push_str(c);
    }
}

/// `trajectory --level`: the plate held at R0, a tension distribution per sample.
fn level(
    a: &TrajectoryArgs,
    robot: &cablespace_model::Robot,
    arr: &cablespace_model::Arrangement,
    traj: &Trajectory,
) -> CmdResult {
    use cablespace_trajectory::distribution::distribute;
    let mode = a.mode.unwrap_or(robot.workspace.mode);
    if mode == Mode::Equilibrium {
        return Err(Failure::input(
            "--mode: --level holds the plate at R0, in `platform` or `hybrid` mode (equilibrium mode is the settled pose without --level)",
        ));
    }
    let method: Method = a
        .distribution
        .parse()
        .map_err(|e| Failure::input(format!("--distribution: {e}")))?;
    let names = robot.cable_names();
    let n = names.len();
    let eval = cablespace_search::Evaluator::new(
        robot,
        mode,
        &robot.workspace.grid,
        cablespace_feasibility::DEFAULT_TOL,
    );
    let setup = cablespace_equilibrium::Setup::new(robot, arr).ok();
    let times = traj
        .sample_times(a.rate)
        .map_err(|e| Failure::input(format!("--rate: {e}")))?;
    let mut s = String::with_capacity(times.len() * 300);
    push_command_header(&mut s, &names);
    for c in &names {
        s.push_str(",ten_");
        s.push_str(c);
    }
    s.push_str(",status\n");
    let (mut infeasible, mut lo, mut hi) = (0usize, f64::INFINITY, f64::NEG_INFINITY);
    let nan = || Failure::runtime("NaN in a trajectory row");
    for &t in &times {
        let sample = traj.sample(t);
        let psi = cablespace_trajectory::wheel_angles(robot, &sample.turns);
        let lengths = match &setup {
            Some(st) => cablespace_trajectory::winch_lengths(robot, st, &sample.position, &psi)
                .map(|(l, _)| l),
            None => None,
        };
        let mut problem = *eval.template();
        let found = if eval.fill_at(&mut problem, arr, &sample.position) {
            // The evaluator builds problems in its units; tensions are wanted in N.
            distribute(&eval.in_si(&problem), method)
                .map_err(|e| Failure::runtime(format!("t = {t} s: {e}")))?
        } else {
            None
        };
        let mut fields = vec![t, sample.position.x, sample.position.y, sample.position.z];
        fields.extend_from_slice(&psi);
        for (k, f) in fields.iter().enumerate() {
            if k > 0 {
                s.push(',');
            }
            push_f64(&mut s, *f).map_err(|_| nan())?;
        }
        for k in 0..n {
            s.push(',');
            if let Some(l) = &lengths {
                push_f64(&mut s, l[k]).map_err(|_| nan())?;
            }
        }
        match found {
            Some(ten) => {
                for k in 0..n {
                    s.push(',');
                    push_f64(&mut s, ten[k]).map_err(|_| nan())?;
                    lo = lo.min(ten[k]);
                    hi = hi.max(ten[k]);
                }
                s.push_str(",ok\n");
            }
            None => {
                infeasible += 1;
                for _ in 0..n {
                    s.push(',');
                }
                s.push_str(",infeasible\n");
            }
        }
    }
    crate::commands::emit(s.as_bytes(), a.out.as_deref())?;
    eprintln!(
        "arrangement {}, trajectory {} held level ({mode} mode, {} tensions), {} samples: {infeasible} without a tension vector within bounds; tensions {lo:.2}…{hi:.2} N",
        arr.id,
        traj.name,
        a.distribution,
        times.len(),
    );
    Ok(())
}
