//! The merge of shard directories (`cablespace merge OUT DIR…`) into the files one run
//! writes; the rank order, the exact top-K merge of rows and the split check are the
//! in-memory core of [`crate::merge`].

use super::{BEST_WORKSPACE, FilesError, RANKING, RANKING_HEADER, SUMMARY};
use crate::search::Shard;
use cablespace_output::atomic::write_atomic;
use serde_json::json;
use std::path::{Path, PathBuf};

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
    // Equilibrium mode adds a column `mean_tilt_deg`; every shard has the first one's header.
    let tilt_header = format!("{RANKING_HEADER},mean_tilt_deg");
    let header = match texts.first().and_then(|t| t.lines().next()) {
        Some(h) if h == tilt_header => tilt_header.as_str(),
        _ => RANKING_HEADER,
    };
    let fields = if header == RANKING_HEADER { 6 } else { 7 };
    for (i, text) in texts.iter().enumerate() {
        let path = dirs[i].join(RANKING);
        let mut lines = text.lines();
        if lines.next() != Some(header) {
            return Err(FilesError::Corrupt {
                path,
                reason: format!("first line is not `{header}`"),
            });
        }
        for (k, l) in lines.enumerate() {
            let bad = || FilesError::Corrupt {
                path: path.clone(),
                reason: format!("line {}: malformed row", k + 2),
            };
            let f: Vec<&str> = l.split(',').collect();
            if f.len() != fields {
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
        writeln!(f, "{header}").map_err(|e| io(&f, e))?;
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
    if merged["equilibrium_this_run"].is_object() {
        for k in [
            "points",
            "screened",
            "settled_by_local_solver",
            "global_scans",
            "pose_evaluations",
        ] {
            merged["equilibrium_this_run"][k] = json!(sum(&|s| &s["equilibrium_this_run"][k]));
        }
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
