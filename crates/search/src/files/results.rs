//! The result files of a finished search: `ranking.csv`, `best_workspace.csv` and
//! `summary.json`.

use super::rundir::RunKey;
use super::summary::{
    Best, Certificates, Counts, EquilibriumCounters, GridInfo, Histogram, Pruning, RunInfo, Summary,
};
use super::{BEST_WORKSPACE, CHECKPOINT, FilesError, RANKING, RANKING_HEADER, SUMMARY};
use crate::eval::Evaluator;
use crate::search::{SearchRun, Shard, rank_rows};
use crate::workspace::{Workspace, workspace};
use cablespace_feasibility::by_name;
use cablespace_model::{Mode, Robot};
use cablespace_output::atomic::write_atomic;
use cablespace_output::csv::{fmt_f64, save_workspace_csv};
use serde::{Deserialize, Serialize};
use std::path::Path;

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

/// Rows of `ranking.csv` formatted per batch ([`crate::batches::map_in_order`]: the
/// threads format a group of batches at once, written in order before the next group, so
/// that at most a group of text is held).
const RANKING_BATCH: usize = 1 << 14;

/// Writes `ranking.csv` for `ranked` ((id, N_S) in order) atomically: the full ranking of
/// 1.45 M arrangements never sits in memory as text or as [`RankingRow`]s. `threads`
/// format batches of rows at once (the file is the same for any count).
pub fn write_ranking(
    path: &Path,
    robot: &Robot,
    ranked: &[(u64, u32)],
    points: usize,
    mean_tilt: Option<&(dyn Fn(u64) -> Option<f64> + Sync)>,
    threads: usize,
) -> Result<(), FilesError> {
    use std::io::Write;
    let mut f = cablespace_output::atomic::AtomicFile::create(path)?;
    let io = |f: &cablespace_output::atomic::AtomicFile, e| FilesError::Output(f.error(e));
    let n_loop_cables = 2 * robot.loops.len();
    match mean_tilt {
        Some(_) => writeln!(f, "{RANKING_HEADER},mean_tilt_deg"),
        None => writeln!(f, "{RANKING_HEADER}"),
    }
    .map_err(|e| io(&f, e))?;
    // Rows `first..` of the ranking as text.
    let format = |first: usize, rows: &[(u64, u32)]| -> String {
        let mut text = String::with_capacity(rows.len() * 72);
        for (r, &(id, n)) in rows.iter().enumerate() {
            let arr = robot.arrangement(id).expect("id in range");
            push_ranking_line(
                &mut text,
                (first + r) as u64 + 1,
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
                text.pop();
                text.push(',');
                if let Some(t) = tilt(id) {
                    text.push_str(&fmt_f64(t).expect("mean tilt is finite"));
                }
                text.push('\n');
            }
        }
        text
    };
    crate::batches::map_in_order(
        ranked.iter().copied(),
        threads,
        RANKING_BATCH,
        format,
        |text| f.write_all(text.as_bytes()).map_err(|e| io(&f, e)),
    )?;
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
    /// The robot's symmetry group for this mode and grid (reported; the state says whether
    /// the search used it). `None`: not detected.
    pub symmetry: Option<&'a cablespace_model::Symmetry>,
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
pub fn write_results(dir: &Path, ctx: &ResultsContext<'_>) -> Result<Summary, FilesError> {
    let eval = ctx.eval;
    let robot = eval.robot();
    let state = &ctx.run.state;
    let points = eval.grid().len();
    // The orbits' members listed once, for the ranking and the summary.
    let rows = state.evaluated_rows(ctx.run.threads);
    let evaluated: Vec<u32> = rows.iter().map(|&(_, n)| n).collect();
    let ranked = rank_rows(rows, ctx.key.top);
    let tilt = |id: u64| state.mean_tilt_deg(id);
    let tilt_column: Option<&(dyn Fn(u64) -> Option<f64> + Sync)> =
        (eval.mode() == Mode::Equilibrium).then_some(&tilt);
    write_ranking(
        &dir.join(RANKING),
        robot,
        &ranked,
        points,
        tilt_column,
        ctx.run.threads,
    )?;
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
    let pruned = state.pruned();
    let summary = summary(
        ctx,
        ranked.len(),
        rows.first(),
        &evaluated,
        pruned,
        best_ws.as_ref(),
    );
    write_atomic(dir.join(SUMMARY), summary.to_json().as_bytes())?;
    let _ = std::fs::remove_file(dir.join(CHECKPOINT));
    Ok(summary)
}

fn summary(
    ctx: &ResultsContext<'_>,
    ranked: usize,
    best: Option<&RankingRow>,
    evaluated: &[u32],
    pruned: u64,
    best_ws: Option<&Workspace>,
) -> Summary {
    let eval = ctx.eval;
    let run = ctx.run;
    let g = eval.grid();
    let points = g.len();
    let state = &run.state;
    // The tests of the arrangements evaluated (the orbits' representatives with symmetry).
    let all_tests = state.representatives() * points as u64;
    let wall = state.elapsed;
    let saved = all_tests.saturating_sub(state.tests);
    Summary {
        tool: format!("cablespace {}", env!("CARGO_PKG_VERSION")),
        run: RunInfo {
            hash: ctx.key.hash(),
            shard: ctx.shard.to_string(),
            merged_from: None,
        },
        robot: eval.robot().name.clone(),
        config_toml: eval.robot().toml.clone(),
        mode: eval.mode(),
        grid: GridInfo {
            min: g.min.into(),
            max: g.max.into(),
            divisions: g.divisions,
            points,
        },
        algorithm: ctx.key.algorithm.clone(),
        boundary_tolerance: eval.tol(),
        boundary_tolerance_n: eval.tol_newtons(),
        top: ctx.key.top,
        counts: Counts {
            arrangements_total: state.total,
            arrangements_in_shard: evaluated.len() as u64 + pruned,
            evaluated: evaluated.len() as u64,
            pruned,
            ranked: ranked as u64,
        },
        wall_time_s: wall,
        wall_time_note: None,
        threads: run.threads,
        tests: state.tests,
        tests_per_second: if wall > 0.0 {
            state.tests as f64 / wall
        } else {
            0.0
        },
        pruning: Pruning {
            tests_without_pruning: all_tests,
            tests_made: state.tests,
            tests_saved: saved,
            fraction_saved: if all_tests > 0 {
                saved as f64 / all_tests as f64
            } else {
                0.0
            },
        },
        certificates_this_run: Certificates {
            tests: run.stats.tests,
            feasible_hits: run.stats.feasible_hits,
            infeasible_hits: run.stats.infeasible_hits,
            slot_hits: run.stats.slot_hits,
            full_solves: run.stats.full_solves,
            fallbacks: run.stats.fallbacks,
            pool_hits: run.pool.pool_hits,
            pool_inserts: run.pool.pool_inserts,
            root_lps: run.pool.root_lps,
            root_lp_proofs: run.pool.root_lp_proofs,
        },
        equilibrium_this_run: (eval.mode() == Mode::Equilibrium).then(|| EquilibriumCounters {
            tilt_max_deg: eval.robot().workspace.tilt_max_deg,
            points: run.tilt.points,
            screened: run.tilt.screened,
            settled_by_local_solver: run.tilt.local,
            global_scans: run.tilt.scanned,
            infeasible_unproved: run.tilt.unproved,
            infeasible_proved_deep: run.tilt.deep,
            pose_evaluations: run.tilt.evals,
            screen_cells: run.tilt.lps,
            screen_cells_certified: run.tilt.certified,
            screen_cells_regular: run.tilt.regular,
        }),
        histogram: Histogram {
            bin_width: 0.05,
            bins: (0..20)
                .map(|i| [i as f64 * 0.05, (i + 1) as f64 * 0.05])
                .collect(),
            counts: histogram(evaluated.iter().copied(), points),
            note: "R_S of the evaluated arrangements; pruned ones (--top) are not included".into(),
        },
        symmetry: ctx.symmetry.map(|sym| {
            super::summary::SymmetryInfo::new(
                eval.robot(),
                sym,
                state.symmetry.is_some(),
                state.representatives(),
            )
        }),
        best: best.map(|b| Best {
            id: b.id,
            singles: b.singles.clone(),
            exits: b.exits.clone(),
            n_feasible: b.n_feasible,
            ratio: b.ratio,
            boundary_points: best_ws.map(|w| w.n_boundary(eval.tol_newtons())),
            mean_tilt_deg: state.mean_tilt_deg(b.id),
            max_tilt_deg: best_ws.and_then(|w| {
                w.equilibria
                    .iter()
                    .flatten()
                    .map(|e| e.tilt.to_degrees())
                    .reduce(f64::max)
            }),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `ranking.csv` written by several threads (over several groups of batches) is the
    /// file written by one, and the text of [`ranking_csv`] (the other writer).
    #[test]
    fn the_ranking_file_is_the_same_for_any_thread_count() {
        let robot = Robot::preset("ls2n-psw").unwrap();
        let points = 1331;
        let n = 5 * RANKING_BATCH + 17;
        let ranked: Vec<(u64, u32)> = (0..n as u64)
            .map(|k| ((k * 7919) % 1_451_520, ((n as u64 - k) % 1332) as u32))
            .collect();
        let dir = std::env::temp_dir().join(format!("cs-ranking-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let expected = ranking_csv(&ranking_rows(&robot, &ranked, points));
        for threads in [1, 2, 3] {
            let path = dir.join(format!("ranking-{threads}.csv"));
            write_ranking(&path, &robot, &ranked, points, None, threads).unwrap();
            let text = std::fs::read_to_string(&path).unwrap();
            assert_eq!(text.lines().count(), n + 1);
            assert!(text == expected, "{threads} threads: the file differs");
        }
        // With the tilt column, one thread against three.
        let tilt = |id: u64| (!id.is_multiple_of(3)).then(|| (id % 1000) as f64 / 100.0);
        let mut files = Vec::new();
        for threads in [1, 3] {
            let path = dir.join(format!("tilt-{threads}.csv"));
            write_ranking(&path, &robot, &ranked, points, Some(&tilt), threads).unwrap();
            files.push(std::fs::read(&path).unwrap());
        }
        assert!(files[0] == files[1]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
