//! The search: reproducible for any thread count, exact top K, shards = one run, resume =
//! uninterrupted run, and results directories that are never clobbered.

use crate::{SMALL, cablespace, read, stderr};
use std::path::Path;

/// `cablespace search --out DIR` of [`SMALL`] on a 2×2×2 grid in platform mode unless
/// `extra` says otherwise: 120,960 arrangements × 8 points, with a spread of R_S.
fn search(dir: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["search", "--quiet", "--out", dir.to_str().unwrap()];
    args.extend_from_slice(SMALL);
    if !extra.contains(&"--mode") {
        args.extend_from_slice(&["--mode", "platform"]);
    }
    if !extra.contains(&"--divisions") {
        args.extend_from_slice(&["--divisions", "1"]);
    }
    args.extend_from_slice(extra);
    cablespace(&args)
}

fn ok(o: std::process::Output) {
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn same_files_for_any_thread_count_and_top_k_is_the_head() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        tmp.path().join("t1"),
        tmp.path().join("t2"),
        tmp.path().join("top"),
    );
    ok(search(&a, &["--threads", "1"]));
    ok(search(&b, &["--threads", "2"]));
    for f in ["ranking.csv", "best_workspace.csv"] {
        assert_eq!(
            read(a.join(f)),
            read(b.join(f)),
            "{f} differs between 1 and 2 threads"
        );
    }
    let full = read(a.join("ranking.csv"));
    let lines: Vec<&str> = full.lines().collect();
    assert_eq!(lines[0], "rank,id,singles,exits,n_feasible,ratio");
    assert_eq!(lines.len(), 1 + 120_960);
    // Sorted by n_feasible descending, then id ascending.
    let rows: Vec<(u64, u32)> = lines[1..]
        .iter()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[1].parse().unwrap(), f[4].parse().unwrap())
        })
        .collect();
    assert!(
        rows.windows(2)
            .all(|w| w[0].1 > w[1].1 || (w[0].1 == w[1].1 && w[0].0 < w[1].0))
    );
    assert!(
        rows[0].1 > 0 && rows.last().unwrap().1 < rows[0].1,
        "a spread of N_S"
    );
    ok(search(&c, &["--top", "100"]));
    let top = read(c.join("ranking.csv"));
    let head: Vec<&str> = lines[..101].to_vec();
    assert_eq!(top.lines().collect::<Vec<_>>(), head);
    assert_eq!(
        read(c.join("best_workspace.csv")),
        read(a.join("best_workspace.csv"))
    );
    let s: serde_json::Value = serde_json::from_str(&read(c.join("summary.json"))).unwrap();
    assert!(
        s["pruning"]["tests_saved"].as_u64().unwrap() > 0,
        "pruning saved work"
    );
    let n_feasible = read(a.join("best_workspace.csv"))
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(3) == Some("1"))
        .count();
    assert_eq!(
        n_feasible as u32, rows[0].1,
        "best_workspace.csv matches the ranking"
    );
}

#[test]
fn merged_shards_equal_one_run() {
    let tmp = tempfile::tempdir().unwrap();
    let one = tmp.path().join("one");
    ok(search(&one, &["--top", "50"]));
    let mut dirs = Vec::new();
    for i in 0..3 {
        let d = tmp.path().join(format!("shard{i}"));
        ok(search(&d, &["--top", "50", "--shard", &format!("{i}/3")]));
        dirs.push(d);
    }
    let merged = tmp.path().join("merged");
    let mut args = vec!["merge", merged.to_str().unwrap()];
    args.extend(dirs.iter().map(|d| d.to_str().unwrap()));
    ok(cablespace(&args));
    for f in ["ranking.csv", "best_workspace.csv"] {
        assert_eq!(read(one.join(f)), read(merged.join(f)), "{f}");
    }
    // A missing shard is refused.
    let o = cablespace(&[
        "merge",
        tmp.path().join("m2").to_str().unwrap(),
        dirs[0].to_str().unwrap(),
        dirs[2].to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("missing shards: 1/3"), "{}", stderr(&o));
    // A shard's ranking that does not fit its summary is refused, nothing written: cut short
    // (a truncated copy), a row out of order, N_S or R_S beyond the grid, an id another
    // shard ranks, a first row that is not the summary's best.
    let text = read(dirs[1].join("ranking.csv"));
    let lines: Vec<&str> = text.lines().collect();
    let edit = |i: usize, f: &dyn Fn(&[&str]) -> String| {
        let mut l = lines.clone();
        let row: Vec<&str> = l[i].split(',').collect();
        let new = f(&row);
        l[i] = &new;
        l.join("\n") + "\n"
    };
    let other_id = read(dirs[0].join("ranking.csv"))
        .lines()
        .nth(5)
        .unwrap()
        .split(',')
        .nth(1)
        .unwrap()
        .to_string();
    let bad: Vec<(String, &str)> = vec![
        (
            lines[..lines.len() - 1].join("\n") + "\n",
            "a truncated copy?",
        ),
        (
            edit(3, &|r| {
                format!("{},{},{},{},{},{}", r[0], r[1], r[2], r[3], 1331, r[5])
            }),
            "do not fit the grid",
        ),
        (
            edit(3, &|r| {
                format!("{},{},{},{},{},0.5", r[0], r[1], r[2], r[3], r[4])
            }),
            "do not fit the grid",
        ),
        (
            edit(2, &|r| {
                format!("{},{},{},{},{},{}", r[0], other_id, r[2], r[3], r[4], r[5])
            }),
            "line 3:",
        ),
        (
            edit(1, &|r| {
                format!(
                    "{},{},{},{},{},{}",
                    r[0], r[1], r[2], "A1 A2 A3 A4 A5 A6 A7 A8", r[4], r[5]
                )
            }),
            "are not those of arrangement",
        ),
        (
            edit(4, &|r| {
                let exits: Vec<&str> = r[3].split(' ').collect();
                let twice = format!("{} {}", exits[0], exits[..7].join(" "));
                format!("{},{},{},{},{},{}", r[0], r[1], r[2], twice, r[4], r[5])
            }),
            "line 5: the singles",
        ),
    ];
    for (k, (text, needle)) in bad.iter().enumerate() {
        let d = tmp.path().join(format!("bad{k}"));
        std::fs::create_dir(&d).unwrap();
        for f in ["summary.json", "best_workspace.csv"] {
            std::fs::copy(dirs[1].join(f), d.join(f)).unwrap();
        }
        std::fs::write(d.join("ranking.csv"), text).unwrap();
        let out = tmp.path().join(format!("out{k}"));
        let o = cablespace(&[
            "merge",
            out.to_str().unwrap(),
            dirs[0].to_str().unwrap(),
            d.to_str().unwrap(),
            dirs[2].to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "case {k}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "case {k}: {}", stderr(&o));
        assert!(!out.join("ranking.csv").exists(), "case {k}");
    }
    // A shard whose summary carries another config, or whose best grid is not the best
    // arrangement's (a row cut off, a verdict flipped), is refused, nothing written.
    let copies = |tag: &str| -> Vec<std::path::PathBuf> {
        dirs.iter()
            .enumerate()
            .map(|(i, d)| {
                let c = tmp.path().join(format!("{tag}{i}"));
                std::fs::create_dir(&c).unwrap();
                for f in ["summary.json", "ranking.csv", "best_workspace.csv"] {
                    std::fs::copy(d.join(f), c.join(f)).unwrap();
                }
                c
            })
            .collect()
    };
    let merge_of = |parts: &[std::path::PathBuf], out: &str| {
        let out = tmp.path().join(out);
        let mut args = vec!["merge".to_string(), out.display().to_string()];
        args.extend(parts.iter().map(|d| d.display().to_string()));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        (cablespace(&args), out)
    };
    let cfg = copies("cfg");
    let summary = read(cfg[2].join("summary.json"));
    let edited = summary.replacen("tension_max", "tension_max ", 1);
    assert_ne!(summary, edited);
    std::fs::write(cfg[2].join("summary.json"), edited).unwrap();
    let (o, out) = merge_of(&cfg, "out-cfg");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("config_toml differs"), "{}", stderr(&o));
    assert!(!out.join("ranking.csv").exists());
    for (tag, change) in [
        (
            "cut",
            &(|t: &str| t[..t.trim_end().rfind('\n').unwrap() + 1].to_string())
                as &dyn Fn(&str) -> String,
        ),
        ("flip", &|t: &str| {
            // The first point's verdict flipped.
            let mut lines: Vec<String> = t.lines().map(String::from).collect();
            let mut f: Vec<String> = lines[1].split(',').map(String::from).collect();
            f[3] = if f[3] == "1" { "0" } else { "1" }.into();
            lines[1] = f.join(",");
            lines.join("\n") + "\n"
        }),
    ] {
        let parts = copies(tag);
        for d in &parts {
            let ws = read(d.join("best_workspace.csv"));
            std::fs::write(d.join("best_workspace.csv"), change(&ws)).unwrap();
        }
        let (o, out) = merge_of(&parts, &format!("out-{tag}"));
        assert_eq!(o.status.code(), Some(2), "{tag}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("not the grid of best arrangement"),
            "{tag}: {}",
            stderr(&o)
        );
        assert!(!out.join("ranking.csv").exists(), "{tag}");
    }
}

#[test]
fn interrupted_search_resumes_to_the_same_files() {
    let tmp = tempfile::tempdir().unwrap();
    let full = tmp.path().join("full");
    let part = tmp.path().join("part");
    let heavy = ["--mode", "hybrid", "--divisions", "2"];
    ok(search(&full, &heavy));
    // Interrupted by the test hook after 3 of the 168 chunks (one thread: exactly 3), as
    // Ctrl-C would: exit code 130 and a checkpoint, always — no race with a timer.
    let mut args = heavy.to_vec();
    args.extend(["--threads", "1", "--stop-after-chunks", "3"]);
    let out = search(&part, &args);
    assert_eq!(out.status.code(), Some(130), "{}", stderr(&out));
    assert!(part.join("checkpoint.bin").exists());
    assert!(!part.join("ranking.csv").exists());
    let e = stderr(&out);
    assert!(
        e.contains("interrupted: 2160 of 120960 arrangements done"),
        "{e}"
    );
    assert!(e.contains("--resume"), "{e}");
    // Without --resume the directory is refused; with another grid too.
    let o = search(&part, &heavy);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("pass --resume"), "{}", stderr(&o));
    // Any other input the run hash covers: another grid, mode, algorithm, tolerance, --top,
    // or config.
    for other in [
        &["--mode", "hybrid", "--divisions", "3"][..],
        &["--mode", "platform", "--divisions", "2"],
        &[
            "--mode",
            "hybrid",
            "--divisions",
            "2",
            "--algorithm",
            "seidel-2d",
        ],
        &["--mode", "hybrid", "--divisions", "2", "--tol", "1e-6"],
        &["--mode", "hybrid", "--divisions", "2", "--top", "5"],
        &[
            "--mode",
            "hybrid",
            "--divisions",
            "2",
            "--set",
            "wrist.moment_tolerance=0.05",
        ],
    ] {
        let mut args = other.to_vec();
        args.push("--resume");
        let o = search(&part, &args);
        assert_eq!(o.status.code(), Some(2), "{other:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("another search"),
            "{other:?}: {}",
            stderr(&o)
        );
    }
    // Resumed, and interrupted again on two threads: at least 2 more chunks done.
    let mut again = heavy.to_vec();
    again.extend(["--resume", "--threads", "2", "--stop-after-chunks", "2"]);
    let out = search(&part, &again);
    assert_eq!(out.status.code(), Some(130), "{}", stderr(&out));
    // Then to the end.
    let mut last = heavy.to_vec();
    last.push("--resume");
    ok(search(&part, &last));
    assert!(!part.join("checkpoint.bin").exists());
    for f in ["ranking.csv", "best_workspace.csv"] {
        assert_eq!(read(full.join(f)), read(part.join(f)), "{f}");
    }
    // Resuming a complete search changes nothing.
    let o = search(&part, &last);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("already complete"), "{}", stderr(&o));
}

/// A search killed outright (SIGKILL: no handler runs) after its periodic checkpoint resumes
/// to the uninterrupted run's files.
#[cfg(unix)]
#[test]
fn a_killed_search_resumes_from_its_periodic_checkpoint() {
    let tmp = tempfile::tempdir().unwrap();
    let full = tmp.path().join("full");
    let part = tmp.path().join("part");
    let heavy = ["--mode", "hybrid", "--divisions", "4", "--threads", "1"];
    ok(search(&full, &heavy));
    let mut args = vec!["search", "--quiet", "--out", part.to_str().unwrap()];
    args.extend_from_slice(crate::SMALL);
    args.extend_from_slice(&heavy);
    args.extend(["--checkpoint-every", "0.2"]);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_cablespace"))
        .args(&args)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Killed once a checkpoint is there (written atomically, so complete), unless the
    // search ends first.
    let checkpoint = part.join("checkpoint.bin");
    let start = std::time::Instant::now();
    while !checkpoint.exists() && start.elapsed().as_secs() < 60 {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = child.kill();
    child.wait().unwrap();
    assert!(
        !part.join("ranking.csv").exists() && checkpoint.exists(),
        "the search ended before it could be killed: make it longer"
    );
    // A periodic checkpoint, with chunks still to do (the final one, written just before the
    // results, has them all).
    let (state, _) = crate::read_checkpoint_file(&checkpoint);
    assert!(
        state.done.iter().any(|&d| !d),
        "the final checkpoint, not a periodic one: make the search longer"
    );
    let mut again = heavy.to_vec();
    again.push("--resume");
    ok(search(&part, &again));
    for f in ["ranking.csv", "best_workspace.csv"] {
        assert_eq!(read(full.join(f)), read(part.join(f)), "{f}");
    }
}

#[test]
fn results_directories_are_never_clobbered() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("res");
    ok(search(&d, &["--top", "5"]));
    let before = read(d.join("ranking.csv"));
    // Another search into the same directory: refused, nothing overwritten.
    let o = search(&d, &["--top", "6"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("another search"), "{}", stderr(&o));
    assert_eq!(read(d.join("ranking.csv")), before);
    // Foreign files.
    let f = tmp.path().join("foreign");
    std::fs::create_dir(&f).unwrap();
    std::fs::write(f.join("ranking.csv"), "mine\n").unwrap();
    let o = search(&f, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(read(f.join("ranking.csv")), "mine\n");
    // A file where the directory should be.
    let file = tmp.path().join("file");
    std::fs::write(&file, "x").unwrap();
    let o = search(&file, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("not a directory"), "{}", stderr(&o));
    // K = 0.
    let o = search(&tmp.path().join("k0"), &["--top", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!tmp.path().join("k0").exists());
}

/// A checkpoint is read back as written; one of the previous format (CBSPCK01, chunks of 32
/// ids), one with other work units, or one whose complete chunks lack results is refused
/// with its reason, never resumed.
#[test]
fn checkpoints_of_other_formats_or_inconsistent_ones_are_refused() {
    use cablespace::search::files::{read_checkpoint, write_checkpoint};
    use cablespace::search::search::PENDING;
    use cablespace::search::{SearchState, Shard};
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("checkpoint.bin");
    let hash = "ab".repeat(32);
    let (total, chunk) = (10_000u64, 720u64);
    let mut state = SearchState::new(total, chunk, Shard { index: 1, count: 3 });
    state.done[0] = true;
    for c in state.counts.iter_mut().take(chunk as usize) {
        *c = 7;
    }
    state.elapsed = 1.5;
    state.tests = 42;
    write_checkpoint(&path, &hash, &state).unwrap();
    assert_eq!(read_checkpoint(&path, &hash, total, chunk).unwrap(), state);
    let reason =
        |r: Result<SearchState, cablespace::search::files::FilesError>| r.unwrap_err().to_string();
    // Other work units.
    assert!(
        reason(read_checkpoint(&path, &hash, total, 32)).contains("does not describe"),
        "chunk size"
    );
    // The previous format.
    let good = std::fs::read(&path).unwrap();
    let mut old = good.clone();
    old[..8].copy_from_slice(b"CBSPCK01");
    std::fs::write(&path, &old).unwrap();
    let r = reason(read_checkpoint(&path, &hash, total, chunk));
    assert!(r.contains("another cablespace version"), "{r}");
    // A complete chunk without all its results.
    let mut bad = state.clone();
    bad.counts[3] = PENDING;
    write_checkpoint(&path, &hash, &bad).unwrap();
    let r = reason(read_checkpoint(&path, &hash, total, chunk));
    assert!(r.contains("lacks results"), "{r}");
    // Equilibrium mode's tilt sums are read back too.
    let mut tilted = state.clone();
    tilted.tilt_sums = (0..tilted.counts.len())
        .map(|i| (i % 13) as f64 * 0.75)
        .collect();
    write_checkpoint(&path, &hash, &tilted).unwrap();
    assert_eq!(read_checkpoint(&path, &hash, total, chunk).unwrap(), tilted);
    // One byte edited anywhere (an N_S, a tilt sum, the elapsed time): the checksum refuses
    // it.
    let good = std::fs::read(&path).unwrap();
    for at in [8 + 64 + 8 + 4 + 4 + 8 + 2, good.len() / 2, good.len() - 9] {
        let mut edited = good.clone();
        edited[at] ^= 0x10;
        std::fs::write(&path, &edited).unwrap();
        let r = reason(read_checkpoint(&path, &hash, total, chunk));
        assert!(r.contains("checksum does not match"), "byte {at}: {r}");
    }
    // A checkpoint of version 02 (the same without the checksum) is still read.
    let mut v02 = good[..good.len() - 8].to_vec();
    v02[..8].copy_from_slice(b"CBSPCK02");
    std::fs::write(&path, &v02).unwrap();
    assert_eq!(read_checkpoint(&path, &hash, total, chunk).unwrap(), tilted);
}

/// Golden figures of a small reduced search (the paper's candidates R1, R6, R11, default
/// box, hybrid, 5×5×5 points, ~2 s): the head of the ranking, the number of arrangements
/// at the top values of N_S, the best workspace's feasible points and `summary.json`'s
/// best. Any change of these is a change of results and must be deliberate (then update
/// them here and the README's figures with `scripts/check-headline.sh`).
#[test]
fn golden_reduced_search() {
    use cablespace::search::files::Summary;
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("golden");
    let o = cablespace(&[
        "search",
        "--quiet",
        "--out",
        d.to_str().unwrap(),
        "--set",
        "cables.single_candidates=[\"R1\",\"R6\",\"R11\"]",
        "--divisions",
        "4",
    ]);
    ok(o);
    let ranking = read(d.join("ranking.csv"));
    let head: Vec<&str> = ranking.lines().take(6).collect();
    assert_eq!(
        head,
        [
            "rank,id,singles,exits,n_feasible,ratio",
            "1,13011,R1 R6,A3 A6 A1 A5 A2 A7 A8 A4,8,0.064",
            "2,13133,R1 R6,A3 A6 A2 A5 A1 A8 A7 A4,8,0.064",
            "3,13904,R1 R6,A3 A7 A2 A8 A4 A5 A1 A6,8,0.064",
            "4,14624,R1 R6,A3 A8 A2 A7 A4 A5 A1 A6,8,0.064",
            "5,18051,R1 R6,A4 A6 A1 A5 A2 A7 A8 A3,8,0.064",
        ]
    );
    let n_with = |n: &str| {
        ranking
            .lines()
            .skip(1)
            .filter(|l| l.split(',').nth(4) == Some(n))
            .count()
    };
    assert_eq!(ranking.lines().count(), 1 + 120_960);
    assert_eq!(
        (n_with("8"), n_with("7"), n_with("6"), n_with("0")),
        (374, 468, 773, 74_375)
    );
    let feasible: Vec<String> = read(d.join("best_workspace.csv"))
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(3) == Some("1"))
        .map(|l| l.split(',').take(3).collect::<Vec<_>>().join(","))
        .collect();
    assert_eq!(
        feasible,
        [
            "0,0,0", "1,0,0", "0,0,1", "1,0,1", "0,0,2", "1,0,2", "0,0,3", "1,0,3"
        ]
    );
    // summary.json reads as a typed Summary and writes back to the same text.
    let text = read(d.join("summary.json"));
    let s = Summary::from_json(&text).unwrap();
    assert_eq!(s.to_json(), text);
    let best = s.best.unwrap();
    assert_eq!((best.id, best.n_feasible, best.ratio), (13011, 8, 0.064));
    assert_eq!(best.singles, ["R1", "R6"]);
    assert_eq!((s.counts.ranked, s.counts.evaluated), (120_960, 120_960));
    assert_eq!(s.grid.points, 125);
    assert_eq!(s.histogram.counts.iter().sum::<u64>(), 120_960);
}

/// A robot without single cables (its rows' singles field is empty) merges like any other.
#[test]
fn shards_of_a_robot_without_singles_merge_to_the_one_run() {
    let tmp = tempfile::tempdir().unwrap();
    let base = ["--mode", "platform", "--set", "cables.singles=0"];
    let one = tmp.path().join("one");
    ok(search(&one, &base));
    let mut args = vec![
        "merge".to_string(),
        tmp.path().join("m").display().to_string(),
    ];
    for i in 0..2 {
        let d = tmp.path().join(format!("s{i}"));
        let shard = format!("{i}/2");
        let mut a = base.to_vec();
        a.extend(["--shard", &shard]);
        ok(search(&d, &a));
        args.push(d.display().to_string());
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    ok(cablespace(&args));
    let ranking = read(one.join("ranking.csv"));
    assert!(
        ranking
            .lines()
            .skip(1)
            .all(|l| l.split(',').nth(2) == Some(""))
    );
    for f in ["ranking.csv", "best_workspace.csv"] {
        assert_eq!(read(one.join(f)), read(tmp.path().join("m").join(f)), "{f}");
    }
}
