//! The merge of shard directories (`cablespace merge OUT DIR…`) into the files one run
//! writes; the rank order, the exact top-K merge of rows and the split check are the
//! in-memory core of [`crate::merge`].

use super::summary::Summary;
use super::{BEST_WORKSPACE, FilesError, RANKING, RANKING_HEADER, SUMMARY};
use crate::search::Shard;
use cablespace_output::atomic::write_atomic;
use std::path::{Path, PathBuf};

/// Merges shard directories into `out`: the same `ranking.csv` and `best_workspace.csv` a
/// single run writes, and a `summary.json` with summed counts. Returns that summary.
pub fn merge(out: &Path, dirs: &[PathBuf]) -> Result<Summary, FilesError> {
    if dirs.is_empty() {
        return Err(FilesError::Dir {
            path: out.to_path_buf(),
            reason: "merge needs at least one shard directory".into(),
        });
    }
    let mut summaries: Vec<Summary> = Vec::new();
    for d in dirs {
        let p = d.join(SUMMARY);
        let text = std::fs::read_to_string(&p).map_err(|e| FilesError::Dir {
            path: d.clone(),
            reason: format!("no {SUMMARY} of a finished shard ({e})"),
        })?;
        summaries.push(Summary::from_json(&text).map_err(|e| FilesError::Corrupt {
            path: p.clone(),
            reason: e.to_string(),
        })?);
    }
    let hash = summaries[0].run.hash.clone();
    // One robot for every shard: the config text is part of the run, and it decodes the ids
    // of the rows below.
    for (d, sm) in dirs.iter().zip(&summaries).skip(1) {
        if sm.config_toml != summaries[0].config_toml {
            return Err(FilesError::Corrupt {
                path: d.join(SUMMARY),
                reason: format!(
                    "its config_toml differs from {}'s: a shard of another robot",
                    dirs[0].join(SUMMARY).display()
                ),
            });
        }
    }
    let robot = cablespace_model::Robot::from_toml(&summaries[0].config_toml).map_err(|e| {
        FilesError::Corrupt {
            path: dirs[0].join(SUMMARY),
            reason: format!("its config_toml is not a valid robot: {e}"),
        }
    })?;
    let mut parts: Vec<(&str, Shard)> = Vec::new();
    for (d, s) in dirs.iter().zip(&summaries) {
        let shard: Shard = s.run.shard.parse().map_err(|_| FilesError::Corrupt {
            path: d.join(SUMMARY),
            reason: format!("`{}` is not a shard", s.run.shard),
        })?;
        parts.push((s.run.hash.as_str(), shard));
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
    // Equilibrium mode adds a column `mean_tilt_deg`; every shard has the first one's header.
    let tilt_header = format!("{RANKING_HEADER},mean_tilt_deg");
    let header = match texts.first().and_then(|t| t.lines().next()) {
        Some(h) if h == tilt_header => tilt_header.as_str(),
        _ => RANKING_HEADER,
    };
    let fields = if header == RANKING_HEADER { 6 } else { 7 };
    // Every shard's rows are checked against its summary before anything is written: a
    // truncated copy, a row edited by hand or a shard's file from another run is refused
    // rather than merged into a wrong ranking.
    let total = summaries[0].counts.arrangements_total;
    let mut seen = vec![false; usize::try_from(total).unwrap_or(0)];
    for (i, text) in texts.iter().enumerate() {
        let path = dirs[i].join(RANKING);
        let summary = &summaries[i];
        let points = summary.grid.points as u64;
        let corrupt = |reason: String| FilesError::Corrupt {
            path: path.clone(),
            reason,
        };
        let mut lines = text.lines();
        if lines.next() != Some(header) {
            return Err(corrupt(format!("first line is not `{header}`")));
        }
        let mut prev: Option<(u32, u64)> = None;
        let mut count = 0u64;
        for (k, l) in lines.enumerate() {
            let line = k + 2;
            let bad = || corrupt(format!("line {line}: malformed row"));
            let f: Vec<&str> = l.split(',').collect();
            if f.len() != fields {
                return Err(bad());
            }
            let rank: u64 = f[0].parse().map_err(|_| bad())?;
            let id: u64 = f[1].parse().map_err(|_| bad())?;
            let n: u32 = f[4].parse().map_err(|_| bad())?;
            let ratio: f64 = f[5].parse().map_err(|_| bad())?;
            if rank != k as u64 + 1 {
                return Err(corrupt(format!(
                    "line {line}: rank {rank}, expected {}",
                    k + 1
                )));
            }
            if u64::from(n) > points || ratio != f64::from(n) / points as f64 {
                return Err(corrupt(format!(
                    "line {line}: N_S = {n} and R_S = {} do not fit the grid's {points} points",
                    f[5]
                )));
            }
            if prev.is_some_and(|p| crate::merge::rank_order(p, (n, id)).is_ge()) {
                return Err(corrupt(format!(
                    "line {line}: rows out of the ranking order"
                )));
            }
            prev = Some((n, id));
            match seen.get_mut(id as usize) {
                None => {
                    return Err(corrupt(format!(
                        "line {line}: id {id} is out of range (the search has {total} arrangements)"
                    )));
                }
                Some(true) => {
                    return Err(corrupt(format!(
                        "line {line}: arrangement {id} is ranked by another shard too"
                    )));
                }
                Some(s) => *s = true,
            }
            // The names are the id's own (an edited row, or a row of another robot, is not).
            let names = robot.arrangement(id).ok().is_some_and(|arr| {
                let singles = arr.anchors[2 * robot.loops.len()..]
                    .iter()
                    .map(|&k| robot.anchors[k].name.as_str());
                let exits = arr.exits.iter().map(|&e| robot.exits[e].name.as_str());
                f[2].split(' ').filter(|n| !n.is_empty()).eq(singles) && f[3].split(' ').eq(exits)
            });
            if !names {
                return Err(corrupt(format!(
                    "line {line}: the singles `{}` and exits `{}` are not those of arrangement {id}",
                    f[2], f[3]
                )));
            }
            if fields == 7 {
                // The mean tilt: empty exactly when no point is feasible, else in [0, θ_max].
                let theta = robot.workspace.tilt_max_deg;
                let fits = match f[6] {
                    "" => n == 0,
                    // (rounded to 10⁻⁶°, so within 5·10⁻⁷ of θ_max)
                    t => {
                        n > 0
                            && t.parse::<f64>()
                                .is_ok_and(|t| (0.0..=theta + 5e-7).contains(&t))
                    }
                };
                if !fits {
                    return Err(corrupt(format!(
                        "line {line}: mean tilt `{}` does not fit N_S = {n} and θ_max = {theta}°",
                        f[6]
                    )));
                }
            }
            if k == 0 {
                let b = summary.best.as_ref();
                let fits = b.is_some_and(|b| {
                    b.id == id
                        && b.n_feasible == n
                        && f[2] == b.singles.join(" ")
                        && f[3] == b.exits.join(" ")
                });
                if !fits {
                    return Err(corrupt(format!(
                        "line {line}: the first row does not match the best arrangement of {}",
                        dirs[i].join(SUMMARY).display()
                    )));
                }
            }
            count += 1;
            let rest = &l[f[0].len() + 1..];
            rows.push((n, id, i, rest));
        }
        if count != summary.counts.ranked {
            return Err(corrupt(format!(
                "{count} rows, but its {SUMMARY} ranks {} (a truncated copy?)",
                summary.counts.ranked
            )));
        }
    }
    let top = summaries[0].top;
    let rows = crate::merge::merge_rows(rows, |r| (r.0, r.1), top);
    // The best arrangement's grid, checked before anything is written.
    let best = match rows.first() {
        None => None,
        Some(&(n, id, from, _)) => {
            let path = dirs[from].join(BEST_WORKSPACE);
            let bytes = std::fs::read(&path).map_err(|e| FilesError::Dir {
                path: dirs[from].clone(),
                reason: format!("no {BEST_WORKSPACE} for best arrangement {id} ({e})"),
            })?;
            // The best arrangement's own grid: one row per point, N_S of them feasible.
            let text = String::from_utf8_lossy(&bytes);
            let mut lines = text.lines();
            let header_ok = lines
                .next()
                .is_some_and(|h| h.starts_with("x,y,z,feasible,"));
            let (mut rows_seen, mut feasible) = (0u64, 0u64);
            for l in lines {
                rows_seen += 1;
                feasible += (l.split(',').nth(3) == Some("1")) as u64;
            }
            let points = summaries[from].grid.points as u64;
            if !header_ok || rows_seen != points || feasible != u64::from(n) {
                return Err(FilesError::Corrupt {
                    path,
                    reason: format!(
                        "not the grid of best arrangement {id}: {rows_seen} rows with {feasible} \
                     feasible, expected {points} with N_S = {n}"
                    ),
                });
            }
            Some(bytes)
        }
    };
    std::fs::create_dir_all(out).map_err(|e| FilesError::Dir {
        path: out.to_path_buf(),
        reason: format!("cannot create: {e}"),
    })?;
    if out.join(SUMMARY).exists() || out.join(RANKING).exists() {
        if let Ok(text) = std::fs::read_to_string(out.join(SUMMARY)) {
            let ours =
                Summary::from_json(&text).is_ok_and(|v| v.run.hash == hash && v.run.shard == "0/1");
            if !ours {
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
        writeln!(f, "{header}").map_err(|e| io(&f, e))?;
        for (r, row) in rows.iter().enumerate() {
            writeln!(f, "{},{}", r + 1, row.3).map_err(|e| io(&f, e))?;
        }
        f.commit()?;
    }
    if let Some(bytes) = &best {
        write_atomic(out.join(BEST_WORKSPACE), bytes)?;
    }
    // Summary: the first shard's, with counts summed.
    let mut merged = summaries[0].clone();
    let sum = |f: &dyn Fn(&Summary) -> u64| -> u64 { summaries.iter().map(f).sum() };
    merged.run.shard = "0/1".into();
    merged.run.merged_from = Some(dirs.iter().map(|d| d.display().to_string()).collect());
    merged.counts.arrangements_in_shard = sum(&|s| s.counts.arrangements_in_shard);
    merged.counts.evaluated = sum(&|s| s.counts.evaluated);
    merged.counts.pruned = sum(&|s| s.counts.pruned);
    merged.counts.ranked = rows.len() as u64;
    merged.tests = sum(&|s| s.tests);
    merged.wall_time_s = summaries.iter().map(|s| s.wall_time_s).sum();
    merged.wall_time_note = Some("sum over the shards".into());
    merged.tests_per_second = if merged.wall_time_s > 0.0 {
        merged.tests as f64 / merged.wall_time_s
    } else {
        0.0
    };
    let p = &mut merged.pruning;
    p.tests_without_pruning = sum(&|s| s.pruning.tests_without_pruning);
    p.tests_made = sum(&|s| s.pruning.tests_made);
    p.tests_saved = sum(&|s| s.pruning.tests_saved);
    p.fraction_saved = if p.tests_without_pruning > 0 {
        p.tests_saved as f64 / p.tests_without_pruning as f64
    } else {
        0.0
    };
    let c = &mut merged.certificates_this_run;
    c.tests = sum(&|s| s.certificates_this_run.tests);
    c.feasible_hits = sum(&|s| s.certificates_this_run.feasible_hits);
    c.infeasible_hits = sum(&|s| s.certificates_this_run.infeasible_hits);
    c.slot_hits = sum(&|s| s.certificates_this_run.slot_hits);
    c.full_solves = sum(&|s| s.certificates_this_run.full_solves);
    c.fallbacks = sum(&|s| s.certificates_this_run.fallbacks);
    c.pool_hits = sum(&|s| s.certificates_this_run.pool_hits);
    c.pool_inserts = sum(&|s| s.certificates_this_run.pool_inserts);
    c.root_lps = sum(&|s| s.certificates_this_run.root_lps);
    c.root_lp_proofs = sum(&|s| s.certificates_this_run.root_lp_proofs);
    if let Some(e) = &mut merged.equilibrium_this_run {
        let eq = |f: &dyn Fn(&super::summary::EquilibriumCounters) -> u64| {
            sum(&|s| s.equilibrium_this_run.as_ref().map_or(0, f))
        };
        e.points = eq(&|e| e.points);
        e.screened = eq(&|e| e.screened);
        e.settled_by_local_solver = eq(&|e| e.settled_by_local_solver);
        e.global_scans = eq(&|e| e.global_scans);
        e.infeasible_unproved = eq(&|e| e.infeasible_unproved);
        e.infeasible_proved_deep = eq(&|e| e.infeasible_proved_deep);
        e.pose_evaluations = eq(&|e| e.pose_evaluations);
        e.screen_cells = eq(&|e| e.screen_cells);
        e.screen_cells_certified = eq(&|e| e.screen_cells_certified);
        e.screen_cells_regular = eq(&|e| e.screen_cells_regular);
    }
    if let Some(sym) = &mut merged.symmetry {
        sym.representatives = sum(&|s| s.symmetry.as_ref().map_or(0, |y| y.representatives));
    }
    let bins = merged.histogram.counts.len();
    merged.histogram.counts = (0..bins)
        .map(|i| sum(&|s| s.histogram.counts.get(i).copied().unwrap_or(0)))
        .collect();
    merged.best = rows
        .first()
        .and_then(|&(_, _, from, _)| summaries[from].best.clone());
    write_atomic(out.join(SUMMARY), merged.to_json().as_bytes())?;
    Ok(merged)
}
