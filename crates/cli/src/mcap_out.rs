//! Foxglove scenes (MCAP) of arrangements and their workspaces.

use crate::Failure;
use cablespace_model::{Arrangement, Robot, Role};
use cablespace_output::mcap::{Anchor, Cable, GridPoint, Scene, SceneWriter};
use cablespace_search::files::ranking_rows;
use cablespace_search::{Evaluator, Workspace};
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use std::path::Path;

/// Scenes written by `search --mcap` without `--top`.
pub const DEFAULT_MCAP_TOP: usize = 100;

/// The scene of `arr` with workspace `ws`: cables drawn at the feasible point nearest the
/// grid centre (the centre itself when no point is feasible), the plate at the config
/// orientation, or in equilibrium mode at its equilibrium orientation there.
pub fn scene(robot: &Robot, arr: &Arrangement, ws: &Workspace, label: String) -> Scene {
    let lo = Vector3::from(ws.points[0]);
    let hi = Vector3::from(*ws.points.last().expect("grid has points"));
    let centre = (lo + hi) * 0.5;
    let pick = (0..ws.points.len())
        .filter(|&i| ws.feasible[i])
        .min_by(|&a, &b| {
            let da = (Vector3::from(ws.points[a]) - centre).norm_squared();
            let db = (Vector3::from(ws.points[b]) - centre).norm_squared();
            da.total_cmp(&db).then(a.cmp(&b))
        });
    let p = pick.map_or(centre, |i| Vector3::from(ws.points[i]));
    // Equilibrium mode: the plate at its equilibrium orientation R = exp([φ]×) R0 there.
    let rot = pick
        .and_then(|i| ws.equilibria.get(i).copied().flatten())
        .map_or(robot.rotation, |e| {
            cablespace_equilibrium::exp_so3(&e.phi) * robot.rotation
        });
    let grid = ws
        .points
        .iter()
        .zip(&ws.feasible)
        .zip(&ws.margin)
        .map(|((p, f), m)| GridPoint {
            position: *p,
            feasible: *f,
            margin: if m.is_finite() { *m } else { -1e300 },
        })
        .collect();
    plate_scene(robot, arr, &p, &rot, grid, label)
}

/// The scene of `arr` with the plate at (`p`, `rot`) and the points `grid`.
fn plate_scene(
    robot: &Robot,
    arr: &Arrangement,
    p: &Vector3<f64>,
    rot: &nalgebra::Matrix3<f64>,
    grid: Vec<GridPoint>,
    label: String,
) -> Scene {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*rot));
    let names = robot.cable_names();
    Scene {
        frame_min: robot.frame_min.into(),
        frame_max: robot.frame_max.into(),
        exits: robot
            .exits
            .iter()
            .map(|e| (e.name.clone(), e.position.into()))
            .collect(),
        plate_position: (*p).into(),
        plate_orientation: [q.i, q.j, q.k, q.w],
        anchors: robot
            .anchors
            .iter()
            .enumerate()
            .map(|(k, a)| Anchor {
                name: a.name.clone(),
                position_f1: a.position.into(),
                role: match a.role {
                    Role::Single => "single".into(),
                    Role::Loop => "loop".into(),
                },
                used: arr.anchors.contains(&k),
            })
            .collect(),
        cables: names
            .iter()
            .zip(arr.anchors.iter().zip(&arr.exits))
            .map(|(n, (&a, &e))| Cable {
                name: n.clone(),
                exit_name: robot.exits[e].name.clone(),
                anchor_name: robot.anchors[a].name.clone(),
                exit_world: robot.exits[e].position.into(),
                anchor_world: (p + rot * robot.anchors[a].position).into(),
            })
            .collect(),
        grid,
        label,
    }
}

/// `workspace --mcap`: one scene at log time `rank` seconds.
pub fn write_workspace_scene(
    path: &Path,
    robot: &Robot,
    arr: &Arrangement,
    ws: &Workspace,
    rank: u64,
    id: u64,
) -> Result<(), Failure> {
    let mut w = SceneWriter::create(path).map_err(|e| Failure::input(format!("--mcap: {e}")))?;
    let label = format!("id {id} · N_S {} · R_S {:.4}", ws.n_feasible(), ws.ratio());
    w.write_scene(&scene(robot, arr, ws, label), rank * 1_000_000_000)
        .map_err(|e| Failure::runtime(format!("--mcap: {e}")))?;
    w.finish()
        .map_err(|e| Failure::runtime(format!("--mcap: {e}")))
}

/// Checks before a search that `--mcap PATH` can be written (its directory exists and is
/// writable), by creating and removing the temporary file the scene would be written to: a
/// bad path is then refused before the search runs, not after.
pub fn check_writable(path: &Path) -> Result<(), Failure> {
    if path.is_dir() {
        return Err(Failure::input(format!(
            "--mcap: {} is a directory",
            path.display()
        )));
    }
    // An MCAP file is written with seeks (its summary and index): a FIFO cannot take it, and
    // opening one here would wait for a reader.
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if std::fs::metadata(path).is_ok_and(|m| m.file_type().is_fifo()) {
            return Err(Failure::input(format!(
                "--mcap: {} is a FIFO; an MCAP file needs a seekable file",
                path.display()
            )));
        }
    }
    cablespace_output::atomic::AtomicFile::create(path)
        .map(drop)
        .map_err(|e| Failure::input(format!("--mcap: {e}")))
}

/// `search --mcap`: one scene per ranked arrangement at log time = rank (s), and the ranking
/// rows on `/ranking`.
pub fn write_search_scenes(
    path: &Path,
    eval: &Evaluator,
    algorithm: &str,
    ranked: &[(u64, u32)],
) -> Result<(), Failure> {
    let robot = eval.robot();
    let rows = ranking_rows(robot, ranked, eval.grid().len());
    let mut w = SceneWriter::create(path).map_err(|e| Failure::input(format!("--mcap: {e}")))?;
    for row in &rows {
        let arr = robot.arrangement(row.id).map_err(Failure::runtime)?;
        let ws = cablespace_search::files::best_workspace(eval, algorithm, row.id)
            .map_err(|e| Failure::runtime(format!("arrangement {}: {e}", row.id)))?;
        let t = row.rank * 1_000_000_000;
        let label = format!(
            "rank {} · id {} · N_S {} · R_S {:.4}",
            row.rank, row.id, row.n_feasible, row.ratio
        );
        w.write_scene(&scene(robot, &arr, &ws, label), t)
            .map_err(|e| Failure::runtime(format!("--mcap: {e}")))?;
        let v = serde_json::to_value(row).expect("json");
        w.write_json("/ranking", &v, t)
            .map_err(|e| Failure::runtime(format!("--mcap: {e}")))?;
    }
    w.finish()
        .map_err(|e| Failure::runtime(format!("--mcap: {e}")))
}

/// `trajectory --mcap`: the settled plate and its cables over time (a scene every sample,
/// at most 10 per second of trajectory), the commanded path as a point cloud (at most 200
/// points along it, coloured by the settled tilt on `/workspace`'s scale), and the tilt, status and
/// tensions of every sample on `/tilt` (plottable in Foxglove's Plot panel).
pub fn write_trajectory(
    path: &Path,
    robot: &Robot,
    arr: &Arrangement,
    rows: &[cablespace_trajectory::Row],
    name: &str,
) -> Result<(), Failure> {
    let mut w = SceneWriter::create(path).map_err(|e| Failure::input(format!("--mcap: {e}")))?;
    let err = |e| Failure::runtime(format!("--mcap: {e}"));
    let names = robot.cable_names();
    // At most 200 path points: every scene carries them.
    let every = rows.len().div_ceil(200).max(1);
    let grid: Vec<GridPoint> = rows
        .iter()
        .step_by(every)
        .map(|r| GridPoint {
            position: r.position.into(),
            feasible: true,
            margin: r.settled.phi.norm().to_degrees(),
        })
        .collect();
    let mut last_scene = f64::NEG_INFINITY;
    for r in rows {
        let t_ns = (r.t * 1e9).round() as u64;
        let st = &r.settled;
        let tilt = st.phi.norm().to_degrees();
        w.write_json(
            "/tilt",
            &serde_json::json!({
                "t": r.t, "tilt_deg": tilt, "status": st.status.as_str(),
                "rot": [st.phi.x, st.phi.y, st.phi.z],
                "tensions": names.iter().zip(&st.tensions).map(|(n, t)| (n.clone(), serde_json::json!(*t))).collect::<serde_json::Map<_, _>>(),
            }),
            t_ns,
        )
        .map_err(err)?;
        if r.t - last_scene < 0.1 - 1e-12 && !std::ptr::eq(r, rows.last().expect("rows")) {
            continue;
        }
        last_scene = r.t;
        let label = format!(
            "{name} · id {} · t {:.2} s · tilt {tilt:.2}° · {}",
            arr.id,
            r.t,
            st.status.as_str()
        );
        let scene = plate_scene(robot, arr, &st.p, &st.rot, grid.clone(), label);
        w.write_scene(&scene, t_ns).map_err(err)?;
    }
    w.finish().map_err(err)
}
