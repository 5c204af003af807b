//! The commands other than `bench`.

use crate::{CmdResult, ConfigArgs, EvalArgs, Failure, Format};
use cablespace_feasibility::by_name;
use cablespace_model::{Mode, Override, PRESETS, Robot, Symmetry, preset_text};
use cablespace_output::atomic::write_atomic;
use cablespace_output::csv::fmt_f64;
use cablespace_search::files::summary::Best;
use cablespace_search::files::{self, FilesError, ResultsContext, RunKey};
use cablespace_search::settings::{self, Requested, RunSettings};
use cablespace_search::{Evaluator, SearchOptions, SearchState, Shard};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// `cablespace search` arguments.
#[derive(Debug, Args)]
pub struct SearchArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    #[command(flatten)]
    pub eval: EvalArgs,
    /// Keep the K best arrangements only (exact: the same rows as the head of the full
    /// ranking); arrangements that can no longer enter the top K stop early.
    #[arg(long, value_name = "K", value_parser = settings::parse_positive)]
    pub top: Option<usize>,
    /// Results directory.
    #[arg(long, short = 'o', value_name = "DIR", default_value = "results")]
    pub out: PathBuf,
    /// Worker threads (default: all cores; at most 4 per core, or 16 on smaller machines).
    /// Results do not depend on it.
    #[arg(long, value_name = "N", value_parser = settings::parse_positive)]
    pub threads: Option<usize>,
    /// Evaluate a deterministic 1/N of the arrangements (I from 0 to N−1); combine the N
    /// directories with `cablespace merge`.
    #[arg(long, value_name = "I/N", value_parser = settings::parse_shard)]
    pub shard: Option<Shard>,
    /// Continue the interrupted search whose checkpoint is in DIR (same inputs required).
    #[arg(long)]
    pub resume: bool,
    /// Evaluate every arrangement, even when the robot has symmetries (by default an
    /// arrangement and its images under the robot's symmetry group share one evaluation;
    /// the ranking is the same).
    #[arg(long)]
    pub no_symmetry: bool,
    /// No progress bar.
    #[arg(long, short = 'q')]
    pub quiet: bool,
    /// Seconds between checkpoints.
    #[arg(long, value_name = "S", default_value = "10", value_parser = parse_seconds,
          allow_hyphen_values = true)]
    pub checkpoint_every: Duration,
    /// Test hook: stop as Ctrl-C does once N chunks of this run are complete.
    #[arg(long, value_name = "N", hide = true)]
    pub stop_after_chunks: Option<u64>,
    /// Also write a Foxglove scene per arrangement of the top K (at log time = rank, s).
    #[arg(long, value_name = "FILE")]
    pub mcap: Option<PathBuf>,
}

pub(crate) fn load_robot(args: &ConfigArgs) -> Result<Robot, Failure> {
    let overrides: Vec<Override> = args
        .set
        .iter()
        .map(|s| s.parse::<Override>())
        .collect::<Result<_, _>>()
        .map_err(Failure::input)?;
    match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| {
                Failure::input(format!("--config {}: cannot read: {e}", path.display()))
            })?;
            Robot::from_toml_with(&text, &overrides)
                .map_err(|e| Failure::input(e.with_origin(path.display().to_string())))
        }
        None => {
            let text = preset_text(cablespace_model::DEFAULT_PRESET).expect("built-in");
            Robot::from_toml_with(text, &overrides)
                .map_err(|e| Failure::input(e.with_origin("built-in ls2n-psw")))
        }
    }
}

/// A positive number of seconds that a `Duration` holds.
fn parse_seconds(s: &str) -> Result<Duration, String> {
    let x: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number of seconds"))?;
    if !(x.is_finite() && x > 0.0) {
        return Err(format!("must be a positive number of seconds, got {s}"));
    }
    Duration::try_from_secs_f64(x).map_err(|_| format!("{s} is too large a number of seconds"))
}

/// The run settings of `e` (and of the search flags `extra`) for `robot`, checked in
/// [`cablespace_search::settings`]; an error names the flag.
pub(crate) fn resolve(
    robot: &Robot,
    e: &EvalArgs,
    extra: Requested,
) -> Result<RunSettings, Failure> {
    Requested {
        mode: e.mode,
        divisions: e.divisions,
        algorithm: e.algorithm.clone(),
        tol: Some(e.tol),
        ..extra
    }
    .resolve(robot)
    .map_err(|err| Failure::input(format!("{}: {}", err.setting.flag(), err.message)))
}

pub(crate) fn parse_id(robot: &Robot, s: &str) -> Result<u64, Failure> {
    let n = robot.arrangements().count();
    let id: u64 = s.trim().parse().map_err(|_| {
        Failure::input(format!(
            "ID `{s}` is not a non-negative integer (0 ≤ ID < {n})"
        ))
    })?;
    if id >= n {
        return Err(Failure::input(format!(
            "ID {id} out of range: this robot has {n} arrangements (0 ≤ ID ≤ {})",
            n - 1
        )));
    }
    Ok(id)
}

pub fn preset(name: Option<&str>) -> CmdResult {
    match name {
        None => {
            println!("Built-in robots (print one with `cablespace preset NAME`):");
            for (n, d, _) in PRESETS {
                println!("  {n:<18} {d}");
            }
            Ok(())
        }
        Some(n) => {
            let text = preset_text(n).map_err(|e| Failure::input(e.message))?;
            print!("{text}");
            Ok(())
        }
    }
}

pub fn count(args: &ConfigArgs) -> CmdResult {
    let robot = load_robot(args)?;
    let a = robot.arrangements();
    let n_loop = robot.anchors.len()
        - robot
            .anchors
            .iter()
            .filter(|x| x.role == cablespace_model::Role::Single)
            .count();
    println!("robot: {}", robot.name);
    println!("exits N_e: {}", robot.exits.len());
    println!(
        "anchor candidates N_a: {} ({} single candidates, {} loop anchors)",
        robot.anchors.len(),
        robot.single_candidates.len(),
        n_loop
    );
    println!(
        "cables n_c: {} ({} loops × 2 strands + {} singles)",
        robot.cable_count(),
        robot.loops.len(),
        robot.singles
    );
    println!(
        "N_CL = C({ne}, {nc}) · C({na}, {ns}) · {nc}! = {} · {} · {}",
        cablespace_model::arrangement::binomial(a.exits as u64, a.cables as u64),
        a.subsets,
        (1..=a.cables as u64).product::<u64>(),
        ne = a.exits,
        nc = a.cables,
        na = a.candidates,
        ns = a.singles
    );
    println!("{}", a.count());
    Ok(())
}

pub fn arrangement(id: &str, args: &ConfigArgs, json: bool) -> CmdResult {
    let robot = load_robot(args)?;
    let id = parse_id(&robot, id)?;
    let arr = robot.arrangement(id).map_err(Failure::input)?;
    let names = robot.cable_names();
    if json {
        let cables: Vec<_> = names
            .iter()
            .zip(arr.anchors.iter().zip(&arr.exits))
            .map(|(n, (&a, &e))| {
                serde_json::json!({"cable": n, "anchor": robot.anchors[a].name, "exit": robot.exits[e].name})
            })
            .collect();
        let v = serde_json::json!({
            "id": id,
            "single_subset": arr.subset,
            "exit_sequence": arr.sequence,
            "singles": arr.anchors[2 * robot.loops.len()..].iter().map(|&k| robot.anchors[k].name.clone()).collect::<Vec<_>>(),
            "cables": cables,
        });
        println!("{}", serde_json::to_string_pretty(&v).expect("json"));
    } else {
        println!(
            "arrangement {id} (single subset s = {}, exit sequence q = {})",
            arr.subset, arr.sequence
        );
        println!("cable  anchor  exit");
        for (n, (&a, &e)) in names.iter().zip(arr.anchors.iter().zip(&arr.exits)) {
            println!(
                "{n:<6} {:<7} {}",
                robot.anchors[a].name, robot.exits[e].name
            );
        }
    }
    Ok(())
}

pub fn workspace(
    id: &str,
    args: &ConfigArgs,
    eval_args: &EvalArgs,
    format: Format,
    out: Option<&Path>,
    mcap: Option<&Path>,
    tensions: Option<&str>,
) -> CmdResult {
    let robot = load_robot(args)?;
    let id = parse_id(&robot, id)?;
    let method = tensions
        .map(|m| {
            m.parse::<cablespace_trajectory::distribution::Method>()
                .map_err(|e| Failure::input(format!("--distribution: {e}")))
        })
        .transpose()?;
    let RunSettings {
        mode,
        grid,
        algorithm,
        tol,
        ..
    } = resolve(&robot, eval_args, Requested::default())?;
    // A scene file that cannot be written is bad input, refused before any output.
    if let Some(path) = mcap {
        crate::mcap_out::check_writable(path)?;
    }
    let eval = Evaluator::new(&robot, mode, &grid, tol);
    let arr = robot.arrangement(id).map_err(Failure::input)?;
    if mode == Mode::Equilibrium {
        if method.is_some() {
            return Err(Failure::input(
                "--tensions: equilibrium mode writes the tensions of every equilibrium already (ten_<cable>)",
            ));
        }
        return tilt_workspace(&robot, &eval, &arr, &algorithm, format, out, mcap);
    }
    let mut algo = by_name(&algorithm).map_err(Failure::input)?;
    let ws = cablespace_search::workspace(&eval, &arr, algo.as_mut())
        .map_err(|e| Failure::runtime(format!("arrangement {id}: {e}")))?;
    // --tensions: a verified distribution at every feasible point (in N: the evaluator's
    // problems are in its own units).
    let n_cables = robot.cable_count();
    let dist: Vec<Option<cablespace_feasibility::Tensions>> = match method {
        None => Vec::new(),
        Some(m) => {
            let mut v = Vec::with_capacity(ws.points.len());
            let mut problem = *eval.template();
            for i in 0..ws.points.len() {
                v.push(if ws.feasible[i] && eval.fill(&mut problem, &arr, i) {
                    cablespace_trajectory::distribution::distribute(&eval.in_si(&problem), m)
                        .map_err(|e| Failure::runtime(format!("point {i}: {e}")))?
                } else {
                    None
                });
            }
            v
        }
    };
    let text = match format {
        Format::Json => {
            let rows: Vec<_> = ws
                .points
                .iter()
                .zip(&ws.feasible)
                .zip(&ws.margin)
                .enumerate()
                .map(|(i, ((p, f), m))| {
                    let mut row = serde_json::json!({"x": p[0], "y": p[1], "z": p[2], "feasible": f,
                        "margin": if m.is_finite() { serde_json::json!(m) } else { serde_json::Value::Null }});
                    if method.is_some() {
                        row["tensions"] = match dist[i] {
                            Some(t) => serde_json::json!(t.iter().take(n_cables).collect::<Vec<_>>()),
                            None => serde_json::Value::Null,
                        };
                    }
                    row
                })
                .collect();
            let v = serde_json::json!({
                "id": id, "mode": mode, "algorithm": algorithm, "boundary_tolerance": tol, "boundary_tolerance_n": eval.tol_newtons(),
                "divisions": grid.divisions, "n_feasible": ws.n_feasible(), "ratio": ws.ratio(),
                "margin_null_means": "-inf: the equalities have no solution (zero-length cable or wrench outside the range of W_TP)",
                "points": rows,
            });
            serde_json::to_string_pretty(&v).expect("json") + "\n"
        }
        Format::Csv => {
            let mut s = String::with_capacity(ws.points.len() * 48);
            s.push_str(cablespace_output::csv::WORKSPACE_HEADER);
            if method.is_some() {
                for c in robot.cable_names() {
                    s.push_str(",ten_");
                    s.push_str(&c);
                }
            }
            s.push('\n');
            for (i, ((p, f), m)) in ws
                .points
                .iter()
                .zip(&ws.feasible)
                .zip(&ws.margin)
                .enumerate()
            {
                for c in p {
                    s.push_str(&fmt_f64(*c).expect("finite"));
                    s.push(',');
                }
                s.push_str(if *f { "1," } else { "0," });
                s.push_str(&fmt_f64(*m).map_err(|_| Failure::runtime("NaN margin"))?);
                if method.is_some() {
                    for k in 0..n_cables {
                        s.push(',');
                        if let Some(t) = &dist[i] {
                            s.push_str(
                                &fmt_f64(t[k]).map_err(|_| Failure::runtime("NaN tension"))?,
                            );
                        }
                    }
                }
                s.push('\n');
            }
            s
        }
    };
    crate::commands::emit(text.as_bytes(), out)?;
    if let Some(path) = mcap {
        crate::mcap_out::write_workspace_scene(path, &robot, &arr, &ws, 1, id)?;
    }
    eprintln!(
        "arrangement {id}, mode {mode}, {} points: N_S = {}, R_S = {:.4} ({} boundary points, |s*| < {:.3e} N = {tol:e}·t_max)",
        ws.points.len(),
        ws.n_feasible(),
        ws.ratio(),
        ws.n_boundary(eval.tol_newtons()),
        eval.tol_newtons()
    );
    Ok(())
}

/// `workspace` in equilibrium mode.
fn tilt_workspace(
    robot: &Robot,
    eval: &Evaluator,
    arr: &cablespace_model::Arrangement,
    algorithm: &str,
    format: Format,
    out: Option<&Path>,
    mcap: Option<&Path>,
) -> CmdResult {
    let id = arr.id;
    cablespace_equilibrium::Setup::for_search(robot, arr)
        .map_err(|e| Failure::input(format!("--mode: {e}")))?;
    let mut solver = cablespace_equilibrium::solver_by_name(algorithm).map_err(Failure::input)?;
    let ws = cablespace_search::workspace::tilt_workspace(eval, arr, solver.as_mut())
        .map_err(|e| Failure::runtime(format!("arrangement {id}, {e}")))?;
    let n = robot.cable_count();
    // The infeasible answers no proof backs, after the deeper branch and bound.
    let unproved = ws.n_unproved();
    let text = match format {
        Format::Json => {
            let rows: Vec<_> = ws
                .points
                .iter()
                .zip(&ws.equilibria)
                .map(|(p, e)| cablespace_search::tilt::tilt_point_json(p, e.as_ref(), n))
                .collect();
            let v = serde_json::json!({
                "id": id, "mode": Mode::Equilibrium, "algorithm": algorithm,
                "boundary_tolerance": eval.tol(), "boundary_tolerance_n": eval.tol_newtons(),
                "tilt_max_deg": robot.workspace.tilt_max_deg,
                "divisions": eval.grid().divisions, "n_feasible": ws.n_feasible(), "ratio": ws.ratio(),
                "cables": robot.cable_names(),
                "null_means": "no admissible orientation (tensions in bounds, stable) within tilt_max_deg",
                "infeasible_unproved": unproved,
                "points": rows,
            });
            serde_json::to_string_pretty(&v).expect("json") + "\n"
        }
        Format::Csv => cablespace_search::tilt::tilt_workspace_csv(&ws, &robot.cable_names()),
    };
    crate::commands::emit(text.as_bytes(), out)?;
    if let Some(path) = mcap {
        crate::mcap_out::write_workspace_scene(path, robot, arr, &ws, 1, id)?;
    }
    let tilts: Vec<f64> = ws
        .equilibria
        .iter()
        .flatten()
        .map(|e| e.tilt.to_degrees())
        .collect();
    // No feasible point: no tilt to average (the ranking leaves `mean_tilt_deg` empty).
    let tilt = if tilts.is_empty() {
        "no feasible point, so no tilt θ*".to_string()
    } else {
        let mean = tilts.iter().sum::<f64>() / tilts.len() as f64;
        let max = tilts.iter().copied().fold(0.0, f64::max);
        format!("tilt θ* mean {mean:.2}°, max {max:.2}°")
    };
    let infeasible = ws.points.len() - ws.n_feasible();
    let proof = if unproved == 0 {
        format!("all {infeasible} infeasible points proved")
    } else {
        format!(
            "{} of {infeasible} infeasible points proved, {unproved} on the scan's word",
            infeasible - unproved
        )
    };
    eprintln!(
        "arrangement {id}, mode equilibrium (θ_max = {}°), {} points: N_S = {}, R_S = {:.4}; {tilt}; {proof}",
        robot.workspace.tilt_max_deg,
        ws.points.len(),
        ws.n_feasible(),
        ws.ratio(),
    );
    Ok(())
}

/// Writes `bytes` to `out` atomically, or to stdout (a closed pipe is not an error).
pub(crate) fn emit(bytes: &[u8], out: Option<&Path>) -> CmdResult {
    match out {
        Some(path) => write_atomic(path, bytes).map_err(|e| Failure::input(format!("--out: {e}"))),
        None => {
            let mut so = std::io::stdout().lock();
            match so.write_all(bytes).and_then(|()| so.flush()) {
                Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
                    Err(Failure::runtime(format!("stdout: {e}")))
                }
                _ => Ok(()),
            }
        }
    }
}

fn files_err(e: FilesError) -> Failure {
    match e {
        FilesError::Output(o) => Failure::runtime(o),
        FilesError::Engine(m) => Failure::runtime(m),
        other => Failure::input(other),
    }
}

pub fn search(a: &SearchArgs) -> CmdResult {
    let robot = load_robot(&a.config)?;
    let RunSettings {
        mode,
        grid,
        algorithm,
        tol,
        threads,
        top,
        shard,
    } = resolve(
        &robot,
        &a.eval,
        Requested {
            threads: a.threads,
            top: a.top,
            shard: a.shard,
            ..Requested::default()
        },
    )?;
    if let Some(path) = &a.mcap {
        crate::mcap_out::check_writable(path)?;
    }
    // A robot the equilibrium mode refuses is refused before the results directory is made.
    if mode == Mode::Equilibrium {
        let arr = robot.arrangement(0).map_err(Failure::input)?;
        cablespace_equilibrium::Setup::for_search(&robot, &arr)
            .map_err(|e| Failure::input(format!("--mode: {e}")))?;
    }
    let eval = Evaluator::new(&robot, mode, &grid, tol);
    let symmetry = Arc::new(Symmetry::detect(&robot, mode, &grid));
    let used = (!a.no_symmetry && symmetry.order() > 1).then(|| symmetry.clone());
    let key =
        RunKey::new(&eval, &algorithm, top).with_symmetry(used.as_ref().map_or(1, |s| s.order()));
    let hash = key.hash();
    let total = robot.arrangements().count();
    let chunk = cablespace_search::search::chunk_len(&robot);
    let resumed =
        files::prepare_dir(&a.out, &hash, shard, total, chunk, a.resume).map_err(files_err)?;
    if a.resume && resumed.is_none() {
        eprintln!(
            "{}: this search is already complete; nothing to resume",
            a.out.display()
        );
        return Ok(());
    }
    let state = resumed
        .unwrap_or_else(|| SearchState::new(total, chunk, shard))
        .with_symmetry(used);
    let cancel = Arc::new(AtomicBool::new(false));
    {
        let c = cancel.clone();
        // A second Ctrl-C while the checkpoint is written is ignored: the write is short.
        let _ = ctrlc::set_handler(move || c.store(true, Ordering::SeqCst));
    }
    let bar = if a.quiet {
        ProgressBar::hidden()
    } else {
        let b =
            ProgressBar::with_draw_target(Some(state.len()), ProgressDrawTarget::stderr_with_hz(4));
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:32} {pos}/{len} arrangements · {msg} · ETA {eta}",
            )
            .expect("template")
            .progress_chars("=> "),
        );
        b
    };
    if !a.quiet {
        eprintln!(
            "search: {} arrangements{} × {} points, mode {mode}, algorithm {algorithm}{}{}",
            state.len(),
            if shard.count > 1 {
                format!(" (shard {shard} of {total})")
            } else {
                String::new()
            },
            grid.len(),
            top.map_or(String::new(), |k| format!(", top {k}")),
            if state.completed() > 0 {
                format!(", resuming at {}", state.completed())
            } else {
                String::new()
            }
        );
        eprintln!(
            "symmetry: {}",
            symmetry_line(&symmetry, state.symmetry.is_some(), a.no_symmetry)
        );
    }
    let opts = SearchOptions {
        algorithm: algorithm.clone(),
        top,
        threads,
        checkpoint_every: a.checkpoint_every,
        stop_after_chunks: a.stop_after_chunks,
    };
    let ckpt_path = a.out.join(files::CHECKPOINT);
    let mut ckpt_error: Option<FilesError> = None;
    let mut on_progress = |p: cablespace_search::Progress| {
        bar.set_position(p.done);
        if p.elapsed > 0.0 {
            bar.set_message(format!("{:.0}/s", p.done_this_run as f64 / p.elapsed));
        }
        true
    };
    let mut on_checkpoint = |s: &SearchState| {
        if !s.is_complete()
            && let Err(e) = files::write_checkpoint(&ckpt_path, &hash, s)
        {
            ckpt_error.get_or_insert(e);
        }
    };
    let run = cablespace_search::run(
        &eval,
        &opts,
        state,
        cablespace_search::Hooks {
            cancel: &cancel,
            progress: &mut on_progress,
            checkpoint: &mut on_checkpoint,
        },
    )
    .map_err(|e| match e {
        cablespace_search::search::SearchError::Options(m) => Failure::input(m),
        other => Failure::runtime(other),
    })?;
    bar.finish_and_clear();
    if let Some(e) = &ckpt_error {
        // A complete run still writes its results; an interrupted one has lost its state.
        if run.cancelled {
            return Err(Failure::runtime(format!("checkpoint: {e}")));
        }
        eprintln!("warning: a periodic checkpoint failed ({e}); the search completed anyway");
    }
    if run.cancelled {
        eprintln!(
            "interrupted: {} of {} arrangements done; checkpoint in {}. Continue with the same command and --resume.",
            run.state.completed(),
            run.state.len(),
            ckpt_path.display()
        );
        return Err(Failure {
            code: 130,
            message: String::new(),
        });
    }
    // The complete state first: if writing the results fails, `--resume` writes them
    // without evaluating anything again.
    files::write_checkpoint(&ckpt_path, &hash, &run.state).map_err(files_err)?;
    let ctx = ResultsContext {
        eval: &eval,
        key: &key,
        shard,
        run: &run,
        symmetry: Some(&symmetry),
    };
    let summary = files::write_results(&a.out, &ctx).map_err(files_err)?;
    if let Some(path) = &a.mcap {
        let ranked =
            cablespace_search::ranking(&run.state, top.or(Some(crate::mcap_out::DEFAULT_MCAP_TOP)));
        crate::mcap_out::write_search_scenes(path, &eval, &algorithm, &ranked)?;
    }
    eprintln!(
        "done in {:.1} s ({:.3e} tests/s, {} threads); {} — results in {}",
        run.wall,
        summary.tests_per_second,
        run.threads,
        best_line(summary.best.as_ref()),
        a.out.display()
    );
    Ok(())
}

pub fn merge(out: &Path, dirs: &[PathBuf]) -> CmdResult {
    let summary = files::merge(out, dirs).map_err(files_err)?;
    eprintln!(
        "merged {} shards into {}: {}",
        dirs.len(),
        out.display(),
        best_line(summary.best.as_ref())
    );
    Ok(())
}

/// The search's line about the robot's symmetry group.
fn symmetry_line(sym: &Symmetry, used: bool, disabled: bool) -> String {
    if sym.order() == 1 {
        return "none found (order 1): every arrangement is evaluated".into();
    }
    let names: Vec<String> = sym.elements[1..].iter().map(|e| e.name()).collect();
    format!(
        "order {} ({}); {}",
        sym.order(),
        names.join("; "),
        if used {
            "one arrangement per orbit is evaluated, its images take its N_S"
        } else if disabled {
            "not used (--no-symmetry): every arrangement is evaluated"
        } else {
            "not used"
        }
    )
}

/// The end of the line that reports a finished search or merge: its best arrangement.
fn best_line(best: Option<&Best>) -> String {
    match best {
        Some(b) => format!(
            "best arrangement {} (singles {}; exits {}): N_S = {}, R_S = {:.4}",
            b.id,
            b.singles.join(" "),
            b.exits.join(" "),
            b.n_feasible,
            b.ratio
        ),
        None => "no arrangement ranked".to_string(),
    }
}
