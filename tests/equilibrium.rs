//! Equilibrium mode end to end: workspace columns, the search's ranking with mean tilts,
//! determinism across threads, checkpoint/resume, bad input.

use crate::{SMALL, cablespace, read, stderr};

const EQ: &[&str] = &["--mode", "equilibrium"];

fn search(dir: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["search", "--quiet", "--out", dir.to_str().unwrap()];
    args.extend_from_slice(EQ);
    args.extend_from_slice(SMALL);
    args.extend_from_slice(&["--divisions", "1", "--shard", "0/84"]);
    args.extend_from_slice(extra);
    cablespace(&args)
}

#[test]
fn workspace_has_the_tilt_columns_and_never_nan() {
    let o = cablespace(&[
        "workspace",
        "1207608",
        "--mode",
        "equilibrium",
        "--divisions",
        "3",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("; tilt θ* mean "), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("x,y,z,feasible,margin,tilt_deg,rot_x,rot_y,rot_z,ten_L1a,"),
        "{header}"
    );
    assert!(header.ends_with(",ten_S2,curvature"));
    let (mut feasible, mut rows) = (0, 0);
    for l in lines {
        rows += 1;
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), 18, "{l}");
        assert!(!l.contains("NaN") && !l.contains("nan"), "{l}");
        if f[3] == "1" {
            feasible += 1;
            let tilt: f64 = f[5].parse().unwrap();
            let phi: Vec<f64> = f[6..9].iter().map(|x| x.parse().unwrap()).collect();
            let norm = (phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]).sqrt();
            assert!(
                (norm.to_degrees() - tilt).abs() < 1e-9 && tilt <= 10.0 + 1e-9,
                "{l}"
            );
            assert!(f[17].parse::<f64>().unwrap() > 0.0, "stable: {l}");
            for t in &f[9..17] {
                let t: f64 = t.parse().unwrap();
                assert!((1.0 - 1e-5..=50.0 + 1e-5).contains(&t), "{l}");
            }
        } else {
            assert_eq!(
                &f[4..],
                &["-inf", "", "", "", "", "", "", "", "", "", "", "", "", ""]
            );
        }
    }
    assert_eq!(rows, 64);
    assert!(feasible > 0 && feasible < rows, "{feasible}");
    let j = cablespace(&[
        "workspace",
        "1207608",
        "--mode",
        "equilibrium",
        "--divisions",
        "1",
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&j.stdout).unwrap();
    assert_eq!(v["points"].as_array().unwrap().len(), 8);
    assert_eq!(v["mode"], "equilibrium");
    // Without a feasible point there is no tilt to average: the summary says so (it said
    // "mean 0.00°").
    let none = cablespace(&[
        "workspace",
        "0",
        "--mode",
        "equilibrium",
        "--divisions",
        "1",
    ]);
    assert!(none.status.success(), "{}", stderr(&none));
    assert!(
        stderr(&none).contains("N_S = 0, R_S = 0.0000; no feasible point, so no tilt θ*"),
        "{}",
        stderr(&none)
    );
}

#[test]
fn search_ranks_with_mean_tilt_identically_for_any_thread_count() {
    let d1 = tempfile::tempdir().unwrap();
    let d2 = tempfile::tempdir().unwrap();
    let o1 = search(d1.path(), &["--threads", "1"]);
    assert!(o1.status.success(), "{}", stderr(&o1));
    let o2 = search(d2.path(), &["--threads", "2"]);
    assert!(o2.status.success(), "{}", stderr(&o2));
    let r1 = read(d1.path().join("ranking.csv"));
    assert_eq!(r1, read(d2.path().join("ranking.csv")));
    assert_eq!(
        read(d1.path().join("best_workspace.csv")),
        read(d2.path().join("best_workspace.csv"))
    );
    let mut lines = r1.lines();
    assert_eq!(
        lines.next(),
        Some("rank,id,singles,exits,n_feasible,ratio,mean_tilt_deg")
    );
    let first: Vec<&str> = lines.next().unwrap().split(',').collect();
    let n: u32 = first[4].parse().unwrap();
    assert!(n > 0);
    let mean: f64 = first[6].parse().unwrap();
    assert!((0.0..=10.0).contains(&mean));
    // A row has a mean tilt exactly when it has a feasible point.
    let mut empty = 0;
    for l in r1.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), 7, "{l}");
        assert_eq!(f[4] == "0", f[6].is_empty(), "{l}");
        empty += f[6].is_empty() as u32;
    }
    assert!(
        empty > 0,
        "the shard has arrangements without a feasible point"
    );
    // The best row is the best workspace's own: same N_S, same mean tilt.
    let ws = read(d1.path().join("best_workspace.csv"));
    let tilts: Vec<f64> = ws
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(3) == Some("1"))
        .map(|l| l.split(',').nth(5).unwrap().parse().unwrap())
        .collect();
    assert_eq!(tilts.len() as u32, n);
    // ranking.csv rounds the mean tilt to 1e-6°.
    assert!((tilts.iter().sum::<f64>() / n as f64 - mean).abs() <= 5.1e-7);
    let summary: serde_json::Value =
        serde_json::from_str(&read(d1.path().join("summary.json"))).unwrap();
    assert_eq!(summary["mode"], "equilibrium");
    let counter = |k: &str| summary["equilibrium_this_run"][k].as_u64().unwrap();
    assert!(counter("screened") > 0);
    // Every point is proved infeasible, settled by the local solver or scanned; the scan's
    // infeasible answers are counted apart from the proved ones.
    assert_eq!(
        counter("screened") + counter("settled_by_local_solver") + counter("global_scans"),
        counter("points")
    );
    assert!(counter("infeasible_unproved") <= counter("global_scans"));
    // The screen's LPs: at least one per point, some decided by a pooled certificate.
    assert!(counter("screen_cells") >= counter("points"));
    assert!(counter("screen_cells_certified") > 0);
    assert!(counter("screen_cells_certified") < counter("screen_cells"));
    // Exact top K: the head of the full ranking.
    let d3 = tempfile::tempdir().unwrap();
    let o3 = search(d3.path(), &["--top", "5"]);
    assert!(o3.status.success(), "{}", stderr(&o3));
    let top: Vec<String> = read(d3.path().join("ranking.csv"))
        .lines()
        .map(String::from)
        .collect();
    let full: Vec<String> = r1.lines().take(6).map(String::from).collect();
    assert_eq!(top, full);
}

#[test]
fn bad_equilibrium_input_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let never = tmp.path().join("never-written");
    let never_out = never.to_str().unwrap();
    for (args, needle) in [
        (
            vec![
                "workspace",
                "0",
                "--mode",
                "equilibrium",
                "--set",
                "workspace.tilt_max_deg=95",
            ],
            "tilt_max_deg",
        ),
        (
            vec![
                "workspace",
                "0",
                "--mode",
                "equilibrium",
                "--set",
                "workspace.tilt_max_deg=-1",
            ],
            "tilt_max_deg",
        ),
        // Accepted by the config (0 < θ_max ≤ 90°), refused by the equilibrium mode beyond
        // the limit where the solvers' agreement is measured.
        (
            vec![
                "workspace",
                "0",
                "--mode",
                "equilibrium",
                "--set",
                "workspace.tilt_max_deg=30",
            ],
            "`workspace.tilt_max_deg` = 30 is above 20°",
        ),
        (
            vec![
                "search",
                "--mode",
                "equilibrium",
                "--set",
                "workspace.tilt_max_deg=90",
                "--out",
                never_out,
            ],
            "`workspace.tilt_max_deg` = 90 is above 20°",
        ),
        (
            vec![
                "workspace",
                "0",
                "--mode",
                "equilibrium",
                "--algorithm",
                "seidel",
            ],
            "--algorithm",
        ),
        (
            vec![
                "workspace",
                "0",
                "--mode",
                "equilibrium",
                "--set",
                "cables.singles=1",
            ],
            "effective cables",
        ),
        (
            vec![
                "search",
                "--mode",
                "equilibrium",
                "--set",
                "cables.singles=1",
                "--out",
                never_out,
            ],
            "effective cables",
        ),
    ] {
        let o = cablespace(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"));
        // Refused before the results directory is made.
        assert!(!never.exists(), "{args:?}: the results directory was made");
    }
}

#[test]
fn trajectory_columns_summary_mcap_and_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("t.csv");
    let mcap = dir.path().join("t.mcap");
    let o = cablespace(&[
        "trajectory",
        "1207608",
        "--builtin",
        "paper-t3",
        "--rate",
        "20",
        "--out",
        csv.to_str().unwrap(),
        "--mcap",
        mcap.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("tilt max"), "{}", stderr(&o));
    let text = read(&csv);
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with(
        "t,x,y,z,psi1,psi2,psi3,len_L1a,len_L1b,len_L2a,len_L2b,len_L3a,len_L3b,len_S1,len_S2,x_s,y_s,z_s,rot_x,rot_y,rot_z,tilt_deg,ten_L1a,"
    ), "{header}");
    assert!(header.contains(",ten_S2,stable,status"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 401);
    assert!(rows[0].starts_with("0,0,-0.35,0.8,0,0,0,"), "{}", rows[0]);
    assert!(rows.iter().all(|l| !l.contains("NaN")));
    let bytes = std::fs::read(&mcap).unwrap();
    let topics: std::collections::BTreeSet<String> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap().channel.topic.clone())
        .collect();
    for t in ["/tf", "/scene/cables", "/workspace", "/tilt"] {
        assert!(topics.contains(t), "{topics:?}");
    }
    // The summary's counts are the file's: Trajectory 2, where the plate goes slack and
    // snaps.
    let o = cablespace(&["trajectory", "1207608", "--builtin", "paper-t2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout.clone()).unwrap();
    let col = text
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == "status")
        .unwrap();
    let count = |word: &str| {
        text.lines()
            .skip(1)
            .filter(|l| l.split(',').nth(col) == Some(word))
            .count()
    };
    let summary = format!(
        "samples slack {}, over {}, unstable {}, lost {}, jumps {}",
        count("slack"),
        count("over"),
        count("unstable"),
        count("lost"),
        count("jump")
    );
    assert!(stderr(&o).contains(&summary), "{summary}: {}", stderr(&o));
    assert!(count("jump") >= 1 && count("slack") >= 100, "{summary}");
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "start = [0.0, 0.0, 1.0]\n[[segment]]\nduration = -1.0\nto = [0.0, 0.0, 1.0]\n",
    )
    .unwrap();
    // A day-long segment at 100 Hz: 8.6 million samples, refused before any solve (no
    // allocation of them all).
    let long = dir.path().join("long.toml");
    std::fs::write(
        &long,
        "start = [0.0, 0.0, 1.0]\n[[segment]]\nduration = 86400.0\nto = [0.1, 0.0, 1.0]\n",
    )
    .unwrap();
    for (args, needle) in [
        (
            vec!["trajectory", "0", "--file", bad.to_str().unwrap()],
            "segment[0].duration",
        ),
        (
            vec!["trajectory", "0", "--file", long.to_str().unwrap()],
            "--rate: 86400 s at 100 Hz: more than the supported 1000000 samples",
        ),
        (
            vec![
                "trajectory",
                "0",
                "--file",
                long.to_str().unwrap(),
                "--level",
            ],
            "--rate: 86400 s at 100 Hz",
        ),
        (
            vec!["trajectory", "0", "--builtin", "paper-t9"],
            "unknown trajectory",
        ),
        (
            vec!["trajectory", "0", "--builtin", "paper-t1", "--rate", "0"],
            "--rate",
        ),
        (vec!["trajectory", "0"], "--file"),
    ] {
        let o = cablespace(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn trajectory_level_distributions() {
    for method in ["max-margin", "min-norm"] {
        let o = cablespace(&[
            "trajectory",
            "1207608",
            "--builtin",
            "paper-t3",
            "--rate",
            "5",
            "--level",
            "--mode",
            "hybrid",
            "--distribution",
            method,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let text = String::from_utf8(o.stdout).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap();
        assert!(header.ends_with(",ten_S1,ten_S2,status"), "{header}");
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), 101);
        for l in &rows {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.last(), Some(&"ok"), "{l}");
            for t in &f[15..23] {
                let t: f64 = t.parse().unwrap();
                assert!((1.0 - 1e-5..=50.0 + 1e-5).contains(&t), "{l}");
            }
        }
    }
    // With no friction in the wrist (μ = 0) a level plate balances almost nowhere.
    let o = cablespace(&[
        "trajectory",
        "1207608",
        "--builtin",
        "paper-t2",
        "--rate",
        "2",
        "--level",
        "--mode",
        "hybrid",
        "--set",
        "wrist.moment_tolerance=0.0",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.lines()
            .skip(1)
            .any(|l| l.ends_with(",,,,,,,,,infeasible") || l.ends_with(",infeasible"))
    );
    let o = cablespace(&[
        "trajectory",
        "0",
        "--builtin",
        "paper-t1",
        "--level",
        "--mode",
        "equilibrium",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let o = cablespace(&[
        "trajectory",
        "0",
        "--builtin",
        "paper-t1",
        "--level",
        "--distribution",
        "nope",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn workspace_tensions_are_verified_distributions() {
    for (mode, method) in [("hybrid", "max-margin"), ("platform", "min-norm")] {
        let o = cablespace(&[
            "workspace",
            "1207608",
            "--divisions",
            "4",
            "--mode",
            mode,
            "--tensions",
            "--distribution",
            method,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let text = String::from_utf8(o.stdout).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some(
                "x,y,z,feasible,margin,ten_L1a,ten_L1b,ten_L2a,ten_L2b,ten_L3a,ten_L3b,ten_S1,ten_S2"
            )
        );
        let mut feasible = 0;
        for l in lines {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 13, "{l}");
            if f[3] == "1" {
                feasible += 1;
                let t: Vec<f64> = f[5..].iter().map(|x| x.parse().unwrap()).collect();
                assert!(
                    t.iter().all(|x| (1.0 - 1e-5..=50.0 + 1e-5).contains(x)),
                    "{l}"
                );
                if method == "max-margin" {
                    // The margin LP's tensions sit the margin away from the nearest bound.
                    let margin: f64 = f[4].parse().unwrap();
                    let least = t
                        .iter()
                        .map(|x| (x - 1.0).min(50.0 - x))
                        .fold(f64::INFINITY, f64::min);
                    assert!((least - margin).abs() < 1e-5, "{l}");
                }
            } else {
                assert!(f[5..].iter().all(|x| x.is_empty()), "{l}");
            }
        }
        assert!(feasible > 0);
    }
    let o = cablespace(&["workspace", "0", "--mode", "equilibrium", "--tensions"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// The built-in robot with a ninth exit and three singles: n_eff = 6 (docs/model.md §9, the
/// region of orientations).
fn six_cable_config(dir: &std::path::Path) -> String {
    let text = include_str!("../crates/model/ls2n-psw.toml");
    let text = format!(
        "{}\n[[exit]]\nname = \"A9\"\nposition = [0.0, 1.75, 3.9]\n",
        text.replace("singles = 2 ", "singles = 3 ")
    );
    let path = dir.join("nine.toml");
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn six_effective_cables_workspace_and_search() {
    let dir = tempfile::tempdir().unwrap();
    let config = six_cable_config(dir.path());
    let o = cablespace(&[
        "workspace",
        "12345678",
        "--config",
        &config,
        "--mode",
        "equilibrium",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    let mut lines = text.lines();
    assert!(lines.next().unwrap().ends_with(",ten_S2,ten_S3,curvature"));
    let (mut level, mut tilted) = (0, 0);
    for l in lines {
        assert!(!l.contains("NaN") && !l.contains("nan"), "{l}");
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), 19, "{l}");
        if f[3] == "1" {
            // Rank 6: no free motion, the curvature is infinite (stable).
            assert_eq!(f[18], "inf", "{l}");
            let tilt: f64 = f[5].parse().unwrap();
            if tilt == 0.0 { level += 1 } else { tilted += 1 }
        }
    }
    assert!(level > 0 && tilted > 0, "level {level}, tilted {tilted}");
    // The search: the same files for any thread count and with or without the mirror.
    let run = |out: &std::path::Path, extra: &[&str]| {
        let mut args = vec![
            "search",
            "--quiet",
            "--config",
            &config,
            "--out",
            out.to_str().unwrap(),
            "--mode",
            "equilibrium",
            "--divisions",
            "1",
            "--shard",
            "0/4000",
        ];
        args.extend_from_slice(SMALL);
        args.extend_from_slice(extra);
        let o = cablespace(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        read(out.join("ranking.csv"))
    };
    let (d1, d2, d3) = (
        dir.path().join("1"),
        dir.path().join("2"),
        dir.path().join("3"),
    );
    let r1 = run(&d1, &["--threads", "1"]);
    assert!(
        r1 == run(&d2, &["--threads", "2"]),
        "1 and 2 threads differ"
    );
    // A shard of the reduced search holds whole orbits (the mirror images of its
    // representatives too): every row of the same shard without the reduction is in it.
    let all = run(&d3, &["--no-symmetry"]);
    let rows = |r: &str| -> std::collections::BTreeSet<String> {
        r.lines()
            .skip(1)
            .map(|l| l.split_once(',').unwrap().1.to_string())
            .collect()
    };
    let (with, without) = (rows(&r1), rows(&all));
    assert!(with.len() > without.len() && !without.is_empty());
    if let Some(l) = without.difference(&with).next() {
        panic!("without the mirror: {l}, not in the reduced run");
    }
    let summary: serde_json::Value = serde_json::from_str(&read(d1.join("summary.json"))).unwrap();
    assert_eq!(
        summary["symmetry"]["order"], 2,
        "the ninth exit is on the mirror plane"
    );
    let best: Vec<&str> = r1.lines().nth(1).unwrap().split(',').collect();
    assert!(best[4].parse::<u32>().unwrap() > 0, "{r1}");
}

/// The exact top K's pruning in equilibrium mode (`tilt::evaluate_tilt` with a threshold:
/// the ball screen at every point first, then the branch and bound, then the full solve,
/// each pass pruning on its own upper bound of N_S): an arrangement is pruned exactly when
/// its N_S is below the threshold, and one that is not pruned gets the N_S and the tilt sum
/// (bit for bit) of the evaluation without a threshold. On the default grid, for random
/// arrangements, the best of the hybrid top 100 in equilibrium mode (N_S = 146) and the best
/// of one shard, at thresholds about their N_S and at the top 100's (about 130), with one
/// solver carried from arrangement to arrangement, as the search does.
#[test]
fn top_k_pruning_in_equilibrium_mode_is_exact() {
    use cablespace::equilibrium::solver_by_name;
    use cablespace::model::{Mode, Robot, rng::Rng};
    use cablespace::search::{Evaluator, tilt::evaluate_tilt};
    use std::sync::atomic::AtomicU32;
    let robot = Robot::preset("ls2n-psw").unwrap();
    let np = robot.workspace.grid.len() as u32;
    let eval = Evaluator::new(
        &robot,
        Mode::Equilibrium,
        &robot.workspace.grid,
        cablespace::feasibility::DEFAULT_TOL,
    );
    let mut rng = Rng::new(41);
    let total = robot.arrangements().count();
    let mut ids: Vec<u64> = (0..6).map(|_| rng.below(total)).collect();
    ids.extend([1193928, 12640]);
    let mut reference = solver_by_name("screen-sqp").unwrap();
    let mut solver = solver_by_name("screen-sqp").unwrap();
    let mut feasible = 0;
    for id in ids {
        let arr = robot.arrangement(id).unwrap();
        let (full, sum) = evaluate_tilt(&eval, &arr, reference.as_mut(), None).unwrap();
        assert!(!full.pruned);
        let n = full.n_feasible;
        feasible += (n > 0) as u32;
        for th in [0, 1, n.saturating_sub(1), n, n + 1, n + 25, 130, np] {
            let t = AtomicU32::new(th);
            let (ev, s) = evaluate_tilt(&eval, &arr, solver.as_mut(), Some(&t)).unwrap();
            assert_eq!(
                ev.pruned,
                n < th,
                "arrangement {id} (N_S {n}), threshold {th}"
            );
            if ev.pruned {
                assert!(ev.n_feasible < th && ev.tested <= np, "{id} {th}: {ev:?}");
            } else {
                assert_eq!((ev.n_feasible, ev.tested), (n, np), "{id} {th}");
                assert_eq!(
                    s.to_bits(),
                    sum.to_bits(),
                    "{id} {th}: tilt sums {s} / {sum}"
                );
            }
        }
    }
    assert!(
        feasible >= 3,
        "too few arrangements with feasible points: {feasible}"
    );
}

/// `--algorithm screen-sqp-proof` gives `screen-sqp`'s files byte for byte, and proves most
/// of the infeasible answers `screen-sqp` leaves to its scan: the counters add up.
#[test]
fn the_proving_solver_gives_the_same_files_with_fewer_unproved_points() {
    let run = |algorithm: &str| {
        let d = tempfile::tempdir().unwrap();
        let mut args = vec!["search", "--quiet", "--out", d.path().to_str().unwrap()];
        args.extend_from_slice(EQ);
        args.extend_from_slice(&[
            "--set",
            "cables.single_candidates=[\"R1\",\"R6\",\"R11\"]",
            "--divisions",
            "2",
            "--shard",
            "5/168",
            "--algorithm",
            algorithm,
        ]);
        let o = cablespace(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let summary: serde_json::Value =
            serde_json::from_str(&read(d.path().join("summary.json"))).unwrap();
        let counts = summary["equilibrium_this_run"].clone();
        (
            read(d.path().join("ranking.csv")),
            read(d.path().join("best_workspace.csv")),
            counts,
        )
    };
    let (r1, w1, c1) = run("screen-sqp");
    let (r2, w2, c2) = run("screen-sqp-proof");
    assert_eq!(r1, r2);
    assert_eq!(w1, w2);
    let n = |c: &serde_json::Value, k: &str| c[k].as_u64().unwrap();
    for k in ["points", "screened", "settled_by_local_solver"] {
        assert_eq!(n(&c1, k), n(&c2, k), "{k}");
    }
    // The deeper pass spares the scan where it proves.
    assert_eq!(
        n(&c2, "global_scans") + n(&c2, "infeasible_proved_deep"),
        n(&c1, "global_scans")
    );
    assert_eq!(n(&c1, "infeasible_proved_deep"), 0);
    assert_eq!(
        n(&c2, "infeasible_unproved") + n(&c2, "infeasible_proved_deep"),
        n(&c1, "infeasible_unproved")
    );
    assert!(n(&c1, "infeasible_unproved") > 100, "{c1}");
    assert!(
        n(&c2, "infeasible_unproved") * 4 < n(&c1, "infeasible_unproved"),
        "{c2}"
    );
}

/// A two-point line through the mirror plane, where 2,003 of the reduced set's 120,960
/// arrangements balance the plate at one point or both (3–4 s on 2 cores).
const LINE: &[&str] = &[
    "--mode",
    "equilibrium",
    "--set",
    "cables.single_candidates=[\"R1\",\"R6\",\"R11\"]",
    "--set",
    "workspace.min=[0.0,-0.875,1.0]",
    "--set",
    "workspace.max=[0.0,-0.875,2.0]",
    "--divisions",
    "0,0,1",
];

fn line_search(dir: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["search", "--quiet", "--out", dir.to_str().unwrap()];
    args.extend_from_slice(LINE);
    args.extend_from_slice(extra);
    cablespace(&args)
}

#[test]
fn interrupted_equilibrium_shards_resume_and_merge_to_the_one_run_files() {
    let tmp = tempfile::tempdir().unwrap();
    let full = tmp.path().join("full");
    // Three threads on two cores: the files do not depend on it.
    let o = line_search(&full, &["--threads", "3"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let ranking = read(full.join("ranking.csv"));
    let tilted = ranking
        .lines()
        .skip(1)
        .filter(|l| !l.ends_with(','))
        .count();
    assert!(tilted > 1000, "{tilted} rows with a mean tilt");
    let shards: Vec<_> = (0..3).map(|i| tmp.path().join(format!("s{i}"))).collect();
    for (i, d) in shards.iter().enumerate() {
        let shard = format!("{i}/3");
        if i == 1 {
            // Interrupted after one chunk (the test hook, as Ctrl-C would), then resumed:
            // the checkpoint carries the tilt sums of the chunks done.
            let o = line_search(
                d,
                &[
                    "--shard",
                    &shard,
                    "--threads",
                    "1",
                    "--stop-after-chunks",
                    "1",
                ],
            );
            assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
            assert!(d.join("checkpoint.bin").exists());
            // A checkpoint with values no search gives (its checksum made good again) is
            // refused: an N_S above the grid's points, a negative tilt sum.
            for edit in [0, 1] {
                use cablespace::search::files::write_checkpoint;
                let copy = tmp.path().join(format!("edited{edit}"));
                std::fs::create_dir(&copy).unwrap();
                let (mut state, hash) = crate::read_checkpoint_file(&d.join("checkpoint.bin"));
                let k = (0..state.counts.len())
                    .find(|&k| state.counts[k] <= 2)
                    .expect("a result in the checkpoint");
                if edit == 0 {
                    state.counts[k] = 1000;
                } else {
                    state.tilt_sums[k] = -1.0;
                }
                write_checkpoint(&copy.join("checkpoint.bin"), &hash, &state).unwrap();
                let o = line_search(&copy, &["--shard", &shard, "--resume"]);
                assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
                assert!(stderr(&o).contains("it is damaged"), "{}", stderr(&o));
            }
            // Resuming with another θ_max is another search: refused.
            let o = line_search(
                d,
                &[
                    "--shard",
                    &shard,
                    "--resume",
                    "--set",
                    "workspace.tilt_max_deg=9.0",
                ],
            );
            assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
            assert!(stderr(&o).contains("another search"), "{}", stderr(&o));
            let o = line_search(d, &["--shard", &shard, "--resume"]);
            assert!(o.status.success(), "{}", stderr(&o));
        } else {
            let o = line_search(d, &["--shard", &shard]);
            assert!(o.status.success(), "{}", stderr(&o));
        }
    }
    let merged = tmp.path().join("merged");
    let mut args = vec!["merge", merged.to_str().unwrap()];
    args.extend(shards.iter().map(|d| d.to_str().unwrap()));
    let o = cablespace(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["ranking.csv", "best_workspace.csv"] {
        assert_eq!(read(full.join(f)), read(merged.join(f)), "{f}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&read(merged.join("summary.json"))).unwrap();
    assert_eq!(summary["mode"], "equilibrium");
}
