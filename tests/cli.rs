//! The commands, their output and their errors (exit code 2, a message naming the flag or key).

use crate::{cablespace, read, stderr, stdout};

fn assert_input_error(args: &[&str], needle: &str) {
    let o = cablespace(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains(needle), "{args:?}: expected `{needle}` in: {e}");
    assert!(!e.contains("panicked"), "{e}");
}

#[test]
fn count_prints_the_number_last() {
    let o = cablespace(&["count"]);
    assert!(o.status.success());
    let out = stdout(&o);
    assert_eq!(out.lines().last(), Some("1451520"));
    assert!(out.contains("exits N_e: 8"));
    assert!(out.contains("anchor candidates N_a: 15"));
    let o = cablespace(&[
        "count",
        "--set",
        "cables.single_candidates=[\"R1\",\"R6\",\"R11\"]",
    ]);
    assert_eq!(stdout(&o).lines().last(), Some("120960"));
}

#[test]
fn preset_round_trips_through_config() {
    let o = cablespace(&["preset", "ls2n-psw"]);
    assert!(o.status.success());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("robot.toml");
    std::fs::write(&path, &o.stdout).unwrap();
    assert!(stdout(&o).contains("# Exit points"), "commented TOML");
    let c = cablespace(&["count", "--config", path.to_str().unwrap()]);
    assert_eq!(stdout(&c).lines().last(), Some("1451520"));
    assert_input_error(&["preset", "nope"], "unknown preset");
}

#[test]
fn arrangement_table_and_json() {
    let o = cablespace(&["arrangement", "0"]);
    let out = stdout(&o);
    assert!(out.contains("L1a    R3      A1"), "{out}");
    assert!(out.contains("S2     R2      A8"), "{out}");
    let o = cablespace(&["arrangement", "1451519", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["cables"][0]["exit"], "A8");
    assert_eq!(v["singles"], serde_json::json!(["R12", "R15"]));
}

#[test]
fn workspace_csv_rows_in_grid_order() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ws.csv");
    let o = cablespace(&[
        "workspace",
        "7",
        "--divisions",
        "2,1,0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = read(&out);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "x,y,z,feasible,margin");
    assert_eq!(lines.len(), 1 + 6);
    assert!(lines[1].starts_with("-2,-1.75,0,"));
    assert!(lines[2].starts_with("0,-1.75,0,"));
    assert!(lines[4].starts_with("-2,1.75,0,"));
    assert!(!text.contains("NaN") && !text.contains("nan"));
    let e = stderr(&o);
    assert!(e.contains("N_S = ") && e.contains("R_S = "), "{e}");
}

#[test]
fn workspace_json() {
    let o = cablespace(&[
        "workspace",
        "3",
        "--divisions",
        "1",
        "--format",
        "json",
        "--mode",
        "platform",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["points"].as_array().unwrap().len(), 8);
    assert_eq!(v["mode"], "platform");
}

#[test]
fn bad_arguments_exit_2_with_a_clear_message() {
    assert_input_error(&["workspace", "0", "--mode", "magic"], "--mode");
    assert_input_error(&["workspace", "1451520"], "out of range");
    assert_input_error(&["workspace", "-3"], "ID");
    assert_input_error(&["workspace", "0", "--divisions", "-1"], "--divisions");
    assert_input_error(&["workspace", "0", "--divisions", "2,x,3"], "--divisions");
    assert_input_error(&["workspace", "0", "--divisions", "1,2"], "--divisions");
    // (2^32)^3 points wrap a u64 to 0: refused, not an empty grid.
    assert_input_error(
        &["workspace", "0", "--divisions", "4294967295"],
        "--divisions",
    );
    assert_input_error(&["workspace", "0", "--tol", "-1"], "--tol");
    assert_input_error(&["workspace", "0", "--tol", "nan"], "--tol");
    assert_input_error(&["workspace", "0", "--tol", "1"], "must be at most 0.001");
    assert_input_error(
        &["workspace", "0", "--divisions", "4294967296"],
        "is too large",
    );
    assert_input_error(&["workspace", "0", "--format", "xml"], "--format");
    assert_input_error(
        &["workspace", "0", "--algorithm", "simplex9"],
        "--algorithm",
    );
    assert_input_error(&["arrangement", "abc"], "ID");
    assert_input_error(
        &["count", "--set", "cables.tension_min=-1.0"],
        "cables.tension_min",
    );
    assert_input_error(
        &["count", "--set", "wrist.moment_tolerance=-1.0"],
        "wrist.moment_tolerance",
    );
    // Extreme magnitudes are refused with the value the config holds (no ∞ from squaring,
    // no zero from underflow).
    for (set, key, value) in [
        (
            "platform.center_of_mass=[1e200,0.0,0.0]",
            "platform.center_of_mass",
            "1e200",
        ),
        (
            "exit[0].position=[1e200,0.0,3.9]",
            "exit[0].position",
            "1e200",
        ),
        (
            "anchor[0].position=[0.0,1e300,0.0]",
            "anchor[0].position",
            "1e300",
        ),
        (
            "wrist.external_moment=[1e300,0.0,0.0]",
            "wrist.external_moment",
            "1e300",
        ),
        (
            "gravity=[0.0,0.0,-1e-300]",
            "cables.tension_max",
            "weight 1.87",
        ),
        ("frame.max=[1e200,1.75,4.0]", "frame.max", "e200"),
    ] {
        let o = cablespace(&["count", "--set", set]);
        assert_eq!(o.status.code(), Some(2), "{set}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains(key) && e.contains(value), "{set}: {e}");
        assert!(!e.contains("inf") && !e.contains("panicked"), "{set}: {e}");
    }
    assert_input_error(&["count", "--set", "novalue"], "KEY=VALUE");
    assert_input_error(
        &["count", "--config", "/nonexistent/robot.toml"],
        "--config",
    );
    assert_input_error(&["search", "--top", "0"], "--top");
    assert_input_error(&["search", "--shard", "3/2"], "--shard");
    assert_input_error(&["search", "--shard", "x"], "--shard");
    assert_input_error(&["search", "--threads", "0"], "--threads");
    // Each search thread holds its own certificate pools: 100,000 of them would exhaust the
    // memory (and took minutes to start).
    assert_input_error(
        &["search", "--threads", "100000"],
        "--threads: 100000 threads are more than this machine can use",
    );
    assert_input_error(
        &["search", "--checkpoint-every", "1e300"],
        "--checkpoint-every",
    );
    assert_input_error(&["search", "--checkpoint-every=-1"], "--checkpoint-every");
    assert_input_error(&["bench", "equilibrium", "--samples", "0"], "--samples");
    assert_input_error(&["bench", "equilibrium", "--cases", "0"], "--cases");
    assert_input_error(&["bench", "agreement", "--cases", "0"], "--cases");
    assert_input_error(&["bench", "feasibility", "--samples", "0"], "--samples");
    // Equilibrium mode has its own bench; bench feasibility times every algorithm.
    assert_input_error(
        &["bench", "feasibility", "--mode", "equilibrium"],
        "cablespace bench equilibrium",
    );
    assert_input_error(
        &["bench", "agreement", "--mode", "equilibrium"],
        "cablespace bench equilibrium",
    );
    assert_input_error(
        &["bench", "feasibility", "--algorithm", "reference"],
        "takes no --algorithm",
    );
    assert_input_error(&["frobnicate"], "unrecognized subcommand");
}

#[test]
fn config_errors_name_key_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    let text = cablespace_model_text()
        .replace("drum_radius = 0.02", "drum_radius = 0.02\ndrum_radiu = 1.0");
    std::fs::write(&path, text).unwrap();
    let o = cablespace(&["count", "--config", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("wrist.drum_radiu"), "{e}");
    assert!(e.contains("bad.toml:"), "{e}");
}

fn cablespace_model_text() -> String {
    cablespace::model::preset_text("ls2n-psw")
        .unwrap()
        .to_string()
}

#[test]
fn help_explains_the_physics_knobs() {
    let o = cablespace(&["--help"]);
    let h = stdout(&o);
    for k in ["tension_min", "moment_tolerance", "hybrid", "μ"] {
        assert!(h.contains(k), "--help lacks {k}");
    }
    let o = cablespace(&["workspace", "--help"]);
    let h = stdout(&o);
    assert!(
        h.contains("--mode") && h.contains("--divisions") && h.contains("W_SW"),
        "{h}"
    );
}

/// `CABLESPACE_CPU` caps the instruction-set level: a value that names no level is refused
/// (exit 2, naming the variable), and every level gives the same workspace, byte for byte.
#[test]
fn the_cpu_level_cap_is_checked_and_changes_no_result() {
    let run = |level: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_cablespace"))
            .args(["workspace", "0", "--format", "csv"])
            .env("CABLESPACE_CPU", level)
            .output()
            .expect("binary runs")
    };
    let bad = run("avx-2");
    assert_eq!(bad.status.code(), Some(2), "{}", crate::stderr(&bad));
    let msg = crate::stderr(&bad);
    assert!(
        msg.contains("CABLESPACE_CPU") && msg.contains("avx-2"),
        "{msg}"
    );
    assert!(bad.stdout.is_empty());
    let outs: Vec<_> = ["portable", "avx2", "avx512", ""]
        .into_iter()
        .map(|l| {
            let o = run(l);
            assert_eq!(o.status.code(), Some(0), "{l}: {}", crate::stderr(&o));
            o.stdout
        })
        .collect();
    assert!(!outs[0].is_empty());
    for o in &outs[1..] {
        assert_eq!(o, &outs[0]);
    }
}

#[test]
fn a_full_stdout_is_an_error_and_a_device_out_stays_a_device() {
    // Every command that prints: exit 1 and a message naming stdout, never a panic.
    for args in [
        &["arrangement", "5"][..],
        &["preset", "ls2n-psw"],
        &["preset"],
        &["count"],
        &["workspace", "0", "--divisions", "1"],
    ] {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .expect("/dev/full");
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_cablespace"))
            .args(args)
            .stdout(full)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("error: stdout: "),
            "{args:?}: {}",
            stderr(&o)
        );
        assert!(!stderr(&o).contains("panicked"), "{args:?}");
    }
    // `--out` through a symbolic link replaces the file it points to and keeps the link; a
    // FIFO (as /dev/null would be) is written through, not replaced by a regular file.
    let tmp = tempfile::tempdir().unwrap();
    let real = tmp.path().join("real.csv");
    std::fs::write(&real, "old").unwrap();
    let link = tmp.path().join("link.csv");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let to = |path: &std::path::Path| {
        let o = cablespace(&[
            "workspace",
            "0",
            "--divisions",
            "1",
            "--out",
            path.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    to(&link);
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(read(&real).starts_with("x,y,z,"));
    let fifo = tmp.path().join("fifo");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    // The reader reports through a channel: if the FIFO were replaced instead of written
    // through, its open() would never return, and the test fails on the timeout instead of
    // hanging.
    let (tx, rx) = std::sync::mpsc::channel();
    {
        let fifo = fifo.clone();
        std::thread::spawn(move || tx.send(std::fs::read_to_string(fifo).unwrap()));
    }
    to(&fifo);
    let got = rx
        .recv_timeout(std::time::Duration::from_secs(60))
        .expect("the FIFO was written through");
    assert!(got.starts_with("x,y,z,"));
    use std::os::unix::fs::FileTypeExt;
    assert!(
        std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo()
    );
}
