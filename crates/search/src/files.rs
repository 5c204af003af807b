//! The search's files: `ranking.csv`, `summary.json`, `best_workspace.csv`, the checkpoint,
//! the run key that guards `--resume` and `merge`, and the merge of shard directories.
//!
//! Every file is written atomically (temporary file + rename). `ranking.csv` and
//! `best_workspace.csv` depend only on the inputs; timings live in `summary.json`.

use crate::eval::Evaluator;
use crate::search::{PENDING, Progress, SearchRun, SearchState, Shard, chunk_ids, ranking};
use crate::workspace::{Workspace, workspace};
use cablespace_feasibility::by_name;
use cablespace_model::{Mode, Robot};
use cablespace_output::atomic::write_atomic;
use cablespace_output::csv::{fmt_f64, save_workspace_csv};
use serde::{Deserialize, Serialize};
use serde_json::json;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// File names inside a results directory.
pub const RANKING: &str = "ranking.csv";
/// See [`RANKING`].
pub const SUMMARY: &str = "summary.json";
/// See [`RANKING`].
pub const BEST_WORKSPACE: &str = "best_workspace.csv";
/// See [`RANKING`].
pub const CHECKPOINT: &str = "checkpoint.bin";

/// The header of `ranking.csv`.
pub const RANKING_HEADER: &str = "rank,id,singles,exits,n_feasible,ratio";

/// Version 02: chunks of `chunk_len` ids, recorded in the header (version 01 had 32).
const CHECKPOINT_MAGIC: &[u8; 8] = b"CBSPCK02";

/// Errors about results directories (bad input: exit code 2 in the CLI).
#[derive(Debug, thiserror::Error)]
pub enum FilesError {
    /// The directory cannot be used.
    #[error("{}: {reason}", path.display())]
    Dir {
        /// The directory.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Writing failed.
    #[error(transparent)]
    Output(#[from] cablespace_output::OutputError),
    /// The engine failed while writing results (a solver without a verdict).
    #[error("{0}")]
    Engine(String),
    /// A file is corrupt or not ours.
    #[error("{}: {reason}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

/// What identifies a search: everything that changes its results. Its hash guards resume
/// and merge.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct RunKey {
    /// The resolved config, as TOML (after `--set`).
    pub config: String,
    /// Mode.
    pub mode: Mode,
    /// Grid min, max, divisions.
    pub grid: ([f64; 3], [f64; 3], [u32; 3]),
    /// Algorithm name.
    pub algorithm: String,
    /// Boundary tolerance (a fraction of t_max).
    pub tol: f64,
    /// `--top`.
    pub top: Option<usize>,
    /// Arrangements per work unit (shards and checkpoints are made of them).
    pub chunk: u64,
}

impl RunKey {
    /// The key of a search with `eval`.
    pub fn new(eval: &Evaluator, algorithm: &str, top: Option<usize>) -> RunKey {
        let g = eval.grid();
        RunKey {
            config: eval.robot().toml.clone(),
            mode: eval.mode(),
            grid: (g.min.into(), g.max.into(), g.divisions),
            algorithm: algorithm.to_string(),
            tol: eval.tol(),
            top,
            chunk: crate::search::chunk_len(eval.robot()),
        }
    }

    /// SHA-256 of the canonical JSON of the key, hex.
    pub fn hash(&self) -> String {
        let text = serde_json::to_string(self).expect("serialisable");
        let digest = Sha256::digest(text.as_bytes());
        digest.iter().map(|b| format!("{b:02x}")).collect()
    }
}

/// Checks that `dir` can hold the results of the run `hash` (shard `shard`): creates it if
/// needed, refuses an unwritable directory or one with another run's results. Returns the
/// checkpoint found there, if any, for the same run.
pub fn prepare_dir(
    dir: &Path,
    hash: &str,
    shard: Shard,
    total: u64,
    chunk: u64,
    resume: bool,
) -> Result<Option<SearchState>, FilesError> {
    let derr = |reason: String| FilesError::Dir {
        path: dir.to_path_buf(),
        reason,
    };
    if dir.exists() && !dir.is_dir() {
        return Err(derr("exists and is not a directory".into()));
    }
    std::fs::create_dir_all(dir).map_err(|e| derr(format!("cannot create the directory: {e}")))?;
    // Writable?
    let probe = dir.join(format!(".cablespace-probe-{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(|e| derr(format!("cannot write in the directory: {e}")))?;
    let _ = std::fs::remove_file(&probe);

    let summary = dir.join(SUMMARY);
    let checkpoint = dir.join(CHECKPOINT);
    let mut summary_hash = None;
    if summary.exists() {
        let text = std::fs::read_to_string(&summary)
            .map_err(|e| derr(format!("cannot read {SUMMARY}: {e}")))?;
        let v: serde_json::Value = serde_json::from_str(&text).map_err(|_| {
            derr(format!(
                "holds a {SUMMARY} that is not cablespace's; choose another --out"
            ))
        })?;
        let h = v["run"]["hash"].as_str().map(str::to_string);
        let s = v["run"]["shard"].as_str().map(str::to_string);
        if h.as_deref() != Some(hash) || s.as_deref() != Some(&shard.to_string()) {
            return Err(derr(format!(
                "holds the results of another search (run hash {}, shard {}); nothing was \
                 overwritten: choose another --out or remove them",
                h.as_deref().map_or("unknown", |h| &h[..12.min(h.len())]),
                s.as_deref().unwrap_or("unknown")
            )));
        }
        summary_hash = h;
    } else if (dir.join(RANKING).exists() || dir.join(BEST_WORKSPACE).exists())
        && !checkpoint.exists()
    {
        return Err(derr(format!(
            "holds a {RANKING} or {BEST_WORKSPACE} without {SUMMARY}: results of unknown origin; \
             nothing was overwritten: choose another --out"
        )));
    }
    if checkpoint.exists() {
        let state = read_checkpoint(&checkpoint, hash, total, chunk)?;
        if state.shard != shard {
            return Err(derr(format!(
                "the checkpoint is for shard {}, not {shard}",
                state.shard
            )));
        }
        if !resume {
            return Err(derr(
                "holds an interrupted search of this run: pass --resume to continue it (or remove \
                 checkpoint.bin to start over)"
                    .into(),
            ));
        }
        return Ok(Some(state));
    }
    if resume && summary_hash.is_none() {
        return Err(derr(
            "--resume: there is no checkpoint of this search here".into(),
        ));
    }
    Ok(None)
}

/// Writes the checkpoint of `state` atomically.
pub fn write_checkpoint(path: &Path, hash: &str, state: &SearchState) -> Result<(), FilesError> {
    let mut b = Vec::with_capacity(state.counts.len() * 4 + state.done.len() + 200);
    b.extend_from_slice(CHECKPOINT_MAGIC);
    b.extend_from_slice(hash.as_bytes());
    b.extend_from_slice(&state.total.to_le_bytes());
    b.extend_from_slice(&state.shard.index.to_le_bytes());
    b.extend_from_slice(&state.shard.count.to_le_bytes());
    b.extend_from_slice(&state.chunk.to_le_bytes());
    b.extend_from_slice(&state.elapsed.to_le_bytes());
    b.extend_from_slice(&state.tests.to_le_bytes());
    b.extend_from_slice(&(state.done.len() as u64).to_le_bytes());
    b.extend(state.done.iter().map(|&d| d as u8));
    b.extend_from_slice(&(state.counts.len() as u64).to_le_bytes());
    for c in &state.counts {
        b.extend_from_slice(&c.to_le_bytes());
    }
    // Equilibrium mode: the tilt sums follow (absent in the other modes).
    if !state.tilt_sums.is_empty() {
        for t in &state.tilt_sums {
            b.extend_from_slice(&t.to_le_bytes());
        }
    }
    write_atomic(path, &b)?;
    Ok(())
}

/// Reads a checkpoint of a search over `total` arrangements; refuses one of another run or
/// a corrupt one.
pub fn read_checkpoint(
    path: &Path,
    hash: &str,
    total_expected: u64,
    chunk: u64,
) -> Result<SearchState, FilesError> {
    let corrupt = |reason: &str| FilesError::Corrupt {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    };
    let b = std::fs::read(path).map_err(|e| corrupt(&format!("cannot read: {e}")))?;
    let mut pos = 0usize;
    let mut take = |n: usize| -> Result<&[u8], FilesError> {
        let s = b
            .get(pos..pos + n)
            .ok_or_else(|| corrupt("truncated checkpoint"))?;
        pos += n;
        Ok(s)
    };
    let magic = take(8)?;
    if magic != CHECKPOINT_MAGIC {
        return Err(corrupt(if magic.starts_with(b"CBSPCK") {
            "a checkpoint of another cablespace version (other work units): start the search \
             afresh in another --out"
        } else {
            "not a cablespace checkpoint"
        }));
    }
    let h = take(64)?;
    if h != hash.as_bytes() {
        return Err(FilesError::Dir {
            path: path.parent().unwrap_or(Path::new(".")).to_path_buf(),
            reason: format!(
                "the checkpoint belongs to another search (run hash {}…, this one {}…): the \
                 config, mode, grid, algorithm, tolerance or --top differ; resume with the same \
                 inputs or choose another --out",
                String::from_utf8_lossy(&h[..12]),
                &hash[..12]
            ),
        });
    }
    let u64_of = |s: &[u8]| u64::from_le_bytes(s.try_into().expect("8 bytes"));
    let u32_of = |s: &[u8]| u32::from_le_bytes(s.try_into().expect("4 bytes"));
    let total = u64_of(take(8)?);
    let index = u32_of(take(4)?);
    let count = u32_of(take(4)?);
    let chunk_found = u64_of(take(8)?);
    let elapsed = f64::from_le_bytes(take(8)?.try_into().expect("8 bytes"));
    let tests = u64_of(take(8)?);
    if total != total_expected || count == 0 || index >= count || chunk_found != chunk {
        return Err(corrupt("header does not describe this search"));
    }
    let shard = Shard { index, count };
    let mut state = SearchState::new(total, chunk, shard);
    let expected_len =
        8 + 64 + 8 + 4 + 4 + 8 + 8 + 8 + 8 + state.done.len() + 8 + 4 * state.counts.len();
    let with_tilts = expected_len + 8 * state.counts.len();
    if b.len() != expected_len && b.len() != with_tilts {
        return Err(corrupt("wrong length"));
    }
    let nd = u64_of(take(8)?) as usize;
    if nd != state.done.len() {
        return Err(corrupt("chunk count does not match"));
    }
    let done = take(nd)?.to_vec();
    let nc = u64_of(take(8)?) as usize;
    if nc != state.counts.len() {
        return Err(corrupt("arrangement count does not match"));
    }
    let raw = take(nc * 4)?.to_vec();
    for (i, d) in done.iter().enumerate() {
        if *d > 1 {
            return Err(corrupt("bad chunk flag"));
        }
        state.done[i] = *d == 1;
    }
    for (i, c) in raw.chunks_exact(4).enumerate() {
        state.counts[i] = u32_of(c);
    }
    if b.len() == with_tilts {
        let raw = take(8 * nc)?;
        state.tilt_sums = raw
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect();
        if state.tilt_sums.iter().any(|t| !t.is_finite()) {
            return Err(corrupt("a tilt sum is not finite"));
        }
    }
    // A complete chunk has a result for every arrangement.
    let offsets = state.offsets();
    for (i, &d) in state.done.iter().enumerate() {
        if d && state.counts[offsets[i]..offsets[i + 1]].contains(&PENDING) {
            return Err(corrupt("a complete chunk lacks results"));
        }
    }
    state.elapsed = elapsed;
    state.tests = tests;
    Ok(state)
}

/// One row of `ranking.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RankingRow {
    /// 1-based rank.
    pub rank: u64,
    /// Arrangement id.
    pub id: u64,
    /// Single anchors' names.
    pub singles: Vec<String>,
    /// Exit name of each cable, cable order.
    pub exits: Vec<String>,
    /// N_S.
    pub n_feasible: u32,
    /// R_S.
    pub ratio: f64,
}

/// The ranking rows of `rows` ((id, N_S) in order).
pub fn ranking_rows(robot: &Robot, rows: &[(u64, u32)], points: usize) -> Vec<RankingRow> {
    rows.iter()
        .enumerate()
        .map(|(r, &(id, n))| {
            let arr = robot.arrangement(id).expect("id in range");
            RankingRow {
                rank: r as u64 + 1,
                id,
                singles: arr.anchors[2 * robot.loops.len()..]
                    .iter()
                    .map(|&k| robot.anchors[k].name.clone())
                    .collect(),
                exits: arr
                    .exits
                    .iter()
                    .map(|&e| robot.exits[e].name.clone())
                    .collect(),
                n_feasible: n,
                ratio: n as f64 / points as f64,
            }
        })
        .collect()
}

/// Writes `ranking.csv` for `ranked` ((id, N_S) in order) atomically, row by row: the full
/// ranking of 1.45 M arrangements never sits in memory as text or as [`RankingRow`]s.
pub fn write_ranking(
    path: &Path,
    robot: &Robot,
    ranked: &[(u64, u32)],
    points: usize,
    mean_tilt: Option<&dyn Fn(u64) -> Option<f64>>,
) -> Result<(), FilesError> {
    use std::io::Write;
    let mut f = cablespace_output::atomic::AtomicFile::create(path)?;
    let io = |f: &cablespace_output::atomic::AtomicFile, e| FilesError::Output(f.error(e));
    let mut line = String::with_capacity(128);
    let n_loop_cables = 2 * robot.loops.len();
    match mean_tilt {
        Some(_) => writeln!(f, "{RANKING_HEADER},mean_tilt_deg"),
        None => writeln!(f, "{RANKING_HEADER}"),
    }
    .map_err(|e| io(&f, e))?;
    for (r, &(id, n)) in ranked.iter().enumerate() {
        let arr = robot.arrangement(id).expect("id in range");
        line.clear();
        push_ranking_line(
            &mut line,
            r as u64 + 1,
            id,
            arr.anchors[n_loop_cables..]
                .iter()
                .map(|&a| robot.anchors[a].name.as_str()),
            arr.exits.iter().map(|&e| robot.exits[e].name.as_str()),
            n,
            n as f64 / points as f64,
        );
        if let Some(tilt) = mean_tilt {
            // The line ends with its line break: put the column before it.
            line.pop();
            line.push(',');
            if let Some(t) = tilt(id) {
                line.push_str(&fmt_f64(t).expect("mean tilt is finite"));
            }
            line.push('\n');
        }
        f.write_all(line.as_bytes()).map_err(|e| io(&f, e))?;
    }
    f.commit()?;
    Ok(())
}

/// Appends one `ranking.csv` row (with its line break): the single format of both writers.
fn push_ranking_line<'a>(
    out: &mut String,
    rank: u64,
    id: u64,
    singles: impl Iterator<Item = &'a str>,
    exits: impl Iterator<Item = &'a str>,
    n_feasible: u32,
    ratio: f64,
) {
    use std::fmt::Write as _;
    let _ = write!(out, "{rank},{id},");
    for (k, name) in singles.enumerate() {
        if k > 0 {
            out.push(' ');
        }
        out.push_str(name);
    }
    out.push(',');
    for (k, name) in exits.enumerate() {
        if k > 0 {
            out.push(' ');
        }
        out.push_str(name);
    }
    let _ = write!(out, ",{n_feasible},");
    out.push_str(&fmt_f64(ratio).expect("ratio is finite"));
    out.push('\n');
}

/// `ranking.csv` text.
pub fn ranking_csv(rows: &[RankingRow]) -> String {
    let mut s = String::with_capacity(rows.len() * 64 + 64);
    s.push_str(RANKING_HEADER);
    s.push('\n');
    for r in rows {
        push_ranking_line(
            &mut s,
            r.rank,
            r.id,
            r.singles.iter().map(String::as_str),
            r.exits.iter().map(String::as_str),
            r.n_feasible,
            r.ratio,
        );
    }
    s
}

/// Histogram of R_S in 20 bins of width 0.05 (the last bin includes 1).
pub fn histogram(ns: impl Iterator<Item = u32>, points: usize) -> Vec<u64> {
    let mut h = vec![0u64; 20];
    for n in ns {
        let r = n as f64 / points as f64;
        let b = ((r * 20.0).floor() as usize).min(19);
        h[b] += 1;
    }
    h
}

/// Everything `write_results` needs besides the state.
pub struct ResultsContext<'a> {
    /// The evaluator (robot, mode, grid).
    pub eval: &'a Evaluator,
    /// The run key and its hash.
    pub key: &'a RunKey,
    /// Shard.
    pub shard: Shard,
    /// The run that produced the state (timings, stats).
    pub run: &'a SearchRun,
}

/// Computes the best arrangement's workspace with the run's algorithm.
pub fn best_workspace(eval: &Evaluator, algorithm: &str, id: u64) -> Result<Workspace, FilesError> {
    let arr = eval.robot().arrangement(id).expect("id in range");
    if eval.mode() == Mode::Equilibrium {
        let mut solver = cablespace_equilibrium::solver_by_name(algorithm)
            .map_err(|e| FilesError::Engine(e.to_string()))?;
        return crate::workspace::tilt_workspace(eval, &arr, solver.as_mut())
            .map_err(|e| FilesError::Engine(format!("best arrangement {id}: {e}")));
    }
    let mut algo = by_name(algorithm).map_err(|e| FilesError::Engine(e.to_string()))?;
    workspace(eval, &arr, algo.as_mut())
        .map_err(|e| FilesError::Engine(format!("best arrangement {id}: {e}")))
}

/// Writes `ranking.csv`, `best_workspace.csv`, `summary.json` into `dir` and removes the
/// checkpoint. Returns the summary.
pub fn write_results(
    dir: &Path,
    ctx: &ResultsContext<'_>,
) -> Result<serde_json::Value, FilesError> {
    let eval = ctx.eval;
    let robot = eval.robot();
    let state = &ctx.run.state;
    let points = eval.grid().len();
    let ranked = ranking(state, ctx.key.top);
    let tilt = |id: u64| state.mean_tilt_deg(id);
    let tilt_column: Option<&dyn Fn(u64) -> Option<f64>> =
        (eval.mode() == Mode::Equilibrium).then_some(&tilt);
    write_ranking(&dir.join(RANKING), robot, &ranked, points, tilt_column)?;
    // Only the best row is needed as a struct (summary, best workspace).
    let rows = ranking_rows(robot, &ranked[..ranked.len().min(1)], points);
    let best_ws = match rows.first() {
        Some(best) => {
            let ws = best_workspace(eval, &ctx.key.algorithm, best.id)?;
            if eval.mode() == Mode::Equilibrium {
                write_atomic(
                    dir.join(BEST_WORKSPACE),
                    crate::tilt::tilt_workspace_csv(&ws, &eval.robot().cable_names()).as_bytes(),
                )?;
            } else {
                save_workspace_csv(
                    dir.join(BEST_WORKSPACE),
                    ws.points
                        .iter()
                        .zip(&ws.feasible)
                        .zip(&ws.margin)
                        .map(|((p, f), m)| (*p, *f, *m)),
                )?;
            }
            Some(ws)
        }
        None => None,
    };
    let evaluated: Vec<u32> = state.evaluated().map(|(_, n)| n).collect();
    let pruned = state.len() - evaluated.len() as u64;
    let summary = summary_json(
        ctx,
        ranked.len(),
        &rows,
        &evaluated,
        pruned,
        best_ws.as_ref(),
    );
    write_atomic(
        dir.join(SUMMARY),
        (serde_json::to_string_pretty(&summary).expect("json") + "\n").as_bytes(),
    )?;
    let _ = std::fs::remove_file(dir.join(CHECKPOINT));
    Ok(summary)
}

fn grid_json(eval: &Evaluator) -> serde_json::Value {
    let g = eval.grid();
    json!({
        "min": [g.min.x, g.min.y, g.min.z],
        "max": [g.max.x, g.max.y, g.max.z],
        "divisions": g.divisions,
        "points": g.len(),
    })
}

fn summary_json(
    ctx: &ResultsContext<'_>,
    ranked: usize,
    rows: &[RankingRow],
    evaluated: &[u32],
    pruned: u64,
    best_ws: Option<&Workspace>,
) -> serde_json::Value {
    let eval = ctx.eval;
    let run = ctx.run;
    let points = eval.grid().len();
    let state = &run.state;
    let all_tests = state.len() * points as u64;
    let wall = state.elapsed;
    json!({
        "tool": format!("cablespace {}", env!("CARGO_PKG_VERSION")),
        "run": {
            "hash": ctx.key.hash(),
            "shard": ctx.shard.to_string(),
        },
        "robot": eval.robot().name,
        "config_toml": eval.robot().toml,
        "mode": eval.mode(),
        "grid": grid_json(eval),
        "algorithm": ctx.key.algorithm,
        "boundary_tolerance": eval.tol(),
        "boundary_tolerance_n": eval.tol_newtons(),
        "top": ctx.key.top,
        "counts": {
            "arrangements_total": state.total,
            "arrangements_in_shard": state.len(),
            "evaluated": evaluated.len(),
            "pruned": pruned,
            "ranked": ranked,
        },
        "wall_time_s": wall,
        "threads": run.threads,
        "tests": state.tests,
        "tests_per_second": if wall > 0.0 { state.tests as f64 / wall } else { 0.0 },
        "pruning": {
            "tests_without_pruning": all_tests,
            "tests_made": state.tests,
            "tests_saved": all_tests.saturating_sub(state.tests),
            "fraction_saved": if all_tests > 0 { all_tests.saturating_sub(state.tests) as f64 / all_tests as f64 } else { 0.0 },
        },
        "certificates_this_run": {
            "tests": run.stats.tests,
            "feasible_hits": run.stats.feasible_hits,
            "infeasible_hits": run.stats.infeasible_hits,
            "slot_hits": run.stats.slot_hits,
            "full_solves": run.stats.full_solves,
            "fallbacks": run.stats.fallbacks,
            "pool_hits": run.pool.pool_hits,
            "pool_inserts": run.pool.pool_inserts,
        },
        "equilibrium_this_run": (eval.mode() == Mode::Equilibrium).then(|| json!({
            "tilt_max_deg": eval.robot().workspace.tilt_max_deg,
            "points": run.tilt.points,
            "screened": run.tilt.screened,
            "settled_by_local_solver": run.tilt.local,
            "global_scans": run.tilt.scanned,
            "pose_evaluations": run.tilt.evals,
        })),
        "histogram": {
            "bin_width": 0.05,
            "bins": (0..20).map(|i| [i as f64 * 0.05, (i + 1) as f64 * 0.05]).collect::<Vec<_>>(),
            "counts": histogram(evaluated.iter().copied(), points),
            "note": "R_S of the evaluated arrangements; pruned ones (--top) are not included",
        },
        "best": rows.first().map(|b| json!({
            "id": b.id,
            "singles": b.singles,
            "exits": b.exits,
            "n_feasible": b.n_feasible,
            "ratio": b.ratio,
            "boundary_points": best_ws.map(|w| w.n_boundary(eval.tol_newtons())),
            "mean_tilt_deg": state.mean_tilt_deg(b.id),
            "max_tilt_deg": best_ws.and_then(|w| w.equilibria.iter().flatten().map(|e| e.tilt.to_degrees()).reduce(f64::max)),
        })),
    })
}

/// The progress line text for a finished run.
pub fn final_line(summary: &serde_json::Value) -> String {
    let words = |v: &serde_json::Value| -> String {
        v.as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|w| w.as_str())
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .unwrap_or_default()
    };
    match summary["best"].as_object() {
        Some(b) => format!(
            "best arrangement {} (singles {}; exits {}): N_S = {}, R_S = {:.4}",
            b["id"],
            words(&b["singles"]),
            words(&b["exits"]),
            b["n_feasible"],
            b["ratio"].as_f64().unwrap_or(0.0)
        ),
        None => "no arrangement ranked".to_string(),
    }
}

/// Merges shard directories into `out`: the same `ranking.csv` and `best_workspace.csv` a
/// single run writes, and a `summary.json` with summed counts.
pub fn merge(out: &Path, dirs: &[PathBuf]) -> Result<serde_json::Value, FilesError> {
    if dirs.is_empty() {
        return Err(FilesError::Dir {
            path: out.to_path_buf(),
            reason: "merge needs at least one shard directory".into(),
        });
    }
    let mut summaries = Vec::new();
    for d in dirs {
        let p = d.join(SUMMARY);
        let text = std::fs::read_to_string(&p).map_err(|e| FilesError::Dir {
            path: d.clone(),
            reason: format!("no {SUMMARY} of a finished shard ({e})"),
        })?;
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| FilesError::Corrupt {
                path: p.clone(),
                reason: e.to_string(),
            })?;
        summaries.push(v);
    }
    let hash = summaries[0]["run"]["hash"]
        .as_str()
        .unwrap_or("")
        .to_string();
    let mut parts: Vec<(&str, Shard)> = Vec::new();
    for (d, s) in dirs.iter().zip(&summaries) {
        let shard: Shard = s["run"]["shard"]
            .as_str()
            .and_then(|t| t.parse().ok())
            .ok_or_else(|| FilesError::Corrupt {
                path: d.join(SUMMARY),
                reason: "no shard".into(),
            })?;
        let run = s["run"]["hash"]
            .as_str()
            .ok_or_else(|| FilesError::Corrupt {
                path: d.join(SUMMARY),
                reason: "no run hash".into(),
            })?;
        parts.push((run, shard));
    }
    crate::merge::check_split(&parts).map_err(|e| {
        use crate::merge::MergeError as M;
        let dir = |path: &Path, reason: String| FilesError::Dir {
            path: path.to_path_buf(),
            reason,
        };
        match e {
            M::Empty => dir(out, "merge needs at least one shard directory".into()),
            M::OtherRun { part } => dir(
                &dirs[part],
                format!(
                    "a shard of another search (run hash differs from {})",
                    dirs[0].display()
                ),
            ),
            M::OtherSplit { part, shard, count } => dir(
                &dirs[part],
                format!("shard {shard} does not belong to a split in {count}"),
            ),
            M::Twice { part, first, shard } => dir(
                &dirs[part],
                format!("shard {shard} given twice (also {})", dirs[first].display()),
            ),
            e @ M::Missing { .. } => dir(out, e.to_string()),
        }
    })?;
    // Rows as (N_S, id, shard, the line after its rank): the shards' texts stay as read,
    // so merging full rankings costs little more memory than the files themselves.
    let texts: Vec<String> = dirs
        .iter()
        .map(|d| {
            let p = d.join(RANKING);
            std::fs::read_to_string(&p).map_err(|e| FilesError::Corrupt {
                path: p.clone(),
                reason: format!("cannot read: {e}"),
            })
        })
        .collect::<Result<_, _>>()?;
    let mut rows: Vec<(u32, u64, usize, &str)> = Vec::new();
    for (i, text) in texts.iter().enumerate() {
        let path = dirs[i].join(RANKING);
        let mut lines = text.lines();
        if lines.next() != Some(RANKING_HEADER) {
            return Err(FilesError::Corrupt {
                path,
                reason: format!("first line is not `{RANKING_HEADER}`"),
            });
        }
        for (k, l) in lines.enumerate() {
            let bad = || FilesError::Corrupt {
                path: path.clone(),
                reason: format!("line {}: malformed row", k + 2),
            };
            let f: Vec<&str> = l.split(',').collect();
            if f.len() != 6 {
                return Err(bad());
            }
            let rest = &l[f[0].len() + 1..];
            rows.push((
                f[4].parse().map_err(|_| bad())?,
                f[1].parse().map_err(|_| bad())?,
                i,
                rest,
            ));
        }
    }
    let top = summaries[0]["top"].as_u64().map(|k| k as usize);
    let rows = crate::merge::merge_rows(rows, |r| (r.0, r.1), top);
    std::fs::create_dir_all(out).map_err(|e| FilesError::Dir {
        path: out.to_path_buf(),
        reason: format!("cannot create: {e}"),
    })?;
    if out.join(SUMMARY).exists() || out.join(RANKING).exists() {
        if let Ok(text) = std::fs::read_to_string(out.join(SUMMARY)) {
            let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
            if v["run"]["hash"].as_str() != Some(hash.as_str())
                || v["run"]["shard"].as_str() != Some("0/1")
            {
                return Err(FilesError::Dir {
                    path: out.to_path_buf(),
                    reason: "holds other results; nothing was overwritten: choose another OUT"
                        .into(),
                });
            }
        } else {
            return Err(FilesError::Dir {
                path: out.to_path_buf(),
                reason: "holds results of unknown origin; nothing was overwritten".into(),
            });
        }
    }
    {
        use std::io::Write;
        let mut f = cablespace_output::atomic::AtomicFile::create(out.join(RANKING))?;
        let io = |f: &cablespace_output::atomic::AtomicFile, e| FilesError::Output(f.error(e));
        writeln!(f, "{RANKING_HEADER}").map_err(|e| io(&f, e))?;
        for (r, row) in rows.iter().enumerate() {
            writeln!(f, "{},{}", r + 1, row.3).map_err(|e| io(&f, e))?;
        }
        f.commit()?;
    }
    if let Some(&(_, id, from, _)) = rows.first() {
        let bytes =
            std::fs::read(dirs[from].join(BEST_WORKSPACE)).map_err(|e| FilesError::Dir {
                path: dirs[from].clone(),
                reason: format!("no {BEST_WORKSPACE} for best arrangement {id} ({e})"),
            })?;
        write_atomic(out.join(BEST_WORKSPACE), &bytes)?;
    }
    // Summary: the first shard's, with counts summed.
    let mut merged = summaries[0].clone();
    let sum = |f: &dyn Fn(&serde_json::Value) -> &serde_json::Value| -> u64 {
        summaries.iter().map(|s| f(s).as_u64().unwrap_or(0)).sum()
    };
    merged["run"]["shard"] = json!("0/1");
    merged["run"]["merged_from"] = json!(
        dirs.iter()
            .map(|d| d.display().to_string())
            .collect::<Vec<_>>()
    );
    merged["counts"]["arrangements_in_shard"] =
        json!(sum(&|s| &s["counts"]["arrangements_in_shard"]));
    merged["counts"]["evaluated"] = json!(sum(&|s| &s["counts"]["evaluated"]));
    merged["counts"]["pruned"] = json!(sum(&|s| &s["counts"]["pruned"]));
    merged["counts"]["ranked"] = json!(rows.len());
    merged["tests"] = json!(sum(&|s| &s["tests"]));
    let wall: f64 = summaries
        .iter()
        .map(|s| s["wall_time_s"].as_f64().unwrap_or(0.0))
        .sum();
    merged["wall_time_s"] = json!(wall);
    merged["wall_time_note"] = json!("sum over the shards");
    merged["tests_per_second"] = json!(if wall > 0.0 {
        merged["tests"].as_f64().unwrap_or(0.0) / wall
    } else {
        0.0
    });
    for k in ["tests_without_pruning", "tests_made", "tests_saved"] {
        merged["pruning"][k] = json!(sum(&|s| &s["pruning"][k]));
    }
    let without = merged["pruning"]["tests_without_pruning"]
        .as_f64()
        .unwrap_or(0.0);
    merged["pruning"]["fraction_saved"] = json!(if without > 0.0 {
        merged["pruning"]["tests_saved"].as_f64().unwrap_or(0.0) / without
    } else {
        0.0
    });
    for k in [
        "tests",
        "feasible_hits",
        "infeasible_hits",
        "slot_hits",
        "full_solves",
        "fallbacks",
        "pool_hits",
        "pool_inserts",
    ] {
        merged["certificates_this_run"][k] = json!(sum(&|s| &s["certificates_this_run"][k]));
    }
    let mut hist = vec![0u64; 20];
    for s in &summaries {
        if let Some(a) = s["histogram"]["counts"].as_array() {
            for (i, v) in a.iter().enumerate().take(20) {
                hist[i] += v.as_u64().unwrap_or(0);
            }
        }
    }
    merged["histogram"]["counts"] = json!(hist);
    merged["best"] = match rows.first() {
        Some(&(_, _, from, _)) => summaries[from]["best"].clone(),
        None => serde_json::Value::Null,
    };
    write_atomic(
        out.join(SUMMARY),
        (serde_json::to_string_pretty(&merged).expect("json") + "\n").as_bytes(),
    )?;
    Ok(merged)
}

/// Ids of a shard, in evaluation order (for tests and tools).
pub fn shard_ids(total: u64, chunk: u64, shard: Shard) -> Vec<u64> {
    shard
        .chunks(total, chunk)
        .into_iter()
        .flat_map(|c| chunk_ids(c, total, chunk))
        .collect()
}

/// A no-op progress callback.
pub fn no_progress(_: Progress) -> bool {
    true
}
