//! `cablespace bench`: speed and agreement of the feasibility algorithms.

use crate::commands::{load_robot, resolve};
use crate::{CmdResult, ConfigArgs, EvalArgs, Failure};
use cablespace_feasibility::{Problem, by_name, registry};
use cablespace_model::Mode;
use cablespace_search::cases::Rng;
use cablespace_search::search::{chunk_ids, chunk_len};
use cablespace_search::{BlockScratch, Evaluator};
use clap::Subcommand;
use std::time::Instant;

/// `cablespace bench …`.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Median ns per test of every algorithm on the search's own workload (random
    /// arrangements, every grid point in grid order, so certificates carry from point to
    /// point; three timed passes per arrangement, median), and its agreement with
    /// `reference` outside the boundary tolerance. Also the search path ("search ns"):
    /// four consecutive work units evaluated as blocks with the per-point certificate
    /// pools, as `cablespace search` runs them.
    Feasibility {
        /// Number of tests (rounded up to whole arrangements of grid points).
        #[arg(long, default_value_t = 20_000)]
        samples: usize,
        #[command(flatten)]
        config: ConfigArgs,
        #[command(flatten)]
        eval: EvalArgs,
        /// Seed of the arrangement draw.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// One JSON object on stdout instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Equilibrium mode: median µs per point of the tilt solvers (random arrangements, grid
    /// points in order) and the agreement of `screen-sqp` with `reference` on random
    /// arrangements and points (all cores); exit 1 on any disagreement or error.
    Equilibrium {
        /// Timed points of the fast solver (the reference gets 1 %).
        #[arg(long, default_value_t = 20_000)]
        samples: usize,
        /// Agreement cases.
        #[arg(long, default_value_t = 2_000)]
        cases: u64,
        #[command(flatten)]
        config: ConfigArgs,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// One JSON object on stdout instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Compare every algorithm with `reference` on many random, near-boundary and
    /// degenerate cases (both modes, several μ and tension bounds).
    Agreement {
        /// Number of cases.
        #[arg(long, default_value_t = 100_000)]
        cases: usize,
        #[command(flatten)]
        config: ConfigArgs,
        /// Mode of the cases (`platform` or `hybrid`). Default: both, case by case.
        #[arg(long, value_name = "MODE")]
        mode: Option<String>,
        /// Boundary tolerance, a fraction of t_max (as `--tol` of `workspace`).
        #[arg(long, value_name = "FRACTION", default_value_t = cablespace_feasibility::DEFAULT_TOL)]
        tol: f64,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// One JSON object on stdout instead of a table.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(cmd: BenchCommand) -> CmdResult {
    match cmd {
        BenchCommand::Feasibility {
            samples,
            config,
            eval,
            seed,
            json,
        } => feasibility(samples, &config, &eval, seed, json),
        BenchCommand::Agreement {
            cases,
            config,
            mode,
            tol,
            seed,
            json,
        } => agreement(cases, &config, mode.as_deref(), tol, seed, json),
        BenchCommand::Equilibrium {
            samples,
            cases,
            config,
            seed,
            json,
        } => crate::bench_tilt::run(&config, samples, cases, seed, json),
    }
}

/// One arrangement's problems in grid order (zero-length poses left out).
struct Batch {
    problems: Vec<Problem>,
}

/// Timed passes over each batch (median).
const PASSES: usize = 3;

/// Consecutive work units timed on the search path.
const SEARCH_UNITS: usize = 4;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn feasibility(
    samples: usize,
    config: &ConfigArgs,
    eval_args: &EvalArgs,
    seed: u64,
    json: bool,
) -> CmdResult {
    if samples == 0 {
        return Err(Failure::input("--samples: must be at least 1"));
    }
    if eval_args.algorithm.is_some() {
        return Err(Failure::input(
            "--algorithm: bench feasibility times every algorithm; it takes no --algorithm",
        ));
    }
    let robot = load_robot(config)?;
    let s = resolve(&robot, eval_args, Default::default())?;
    let (mode, grid, tol) = (s.mode, s.grid, s.tol);
    if mode == Mode::Equilibrium {
        return Err(Failure::input(
            "--mode (or the config's workspace.mode): bench feasibility times the \
             fixed-orientation algorithms (platform, hybrid); for the equilibrium mode's \
             solvers run `cablespace bench equilibrium`",
        ));
    }
    let eval = Evaluator::new(&robot, mode, &grid, tol);
    let total = robot.arrangements().count();
    let n_arr = samples.div_ceil(grid.len()).max(1);
    let mut rng = Rng::new(seed);
    let mut batches = Vec::with_capacity(n_arr);
    for _ in 0..n_arr {
        let id = rng.next_u64() % total;
        let arr = robot.arrangement(id).map_err(Failure::runtime)?;
        let mut p = *eval.template();
        let mut problems = Vec::with_capacity(grid.len());
        for i in 0..grid.len() {
            if eval.fill(&mut p, &arr, i) {
                problems.push(p);
            }
        }
        batches.push(Batch { problems });
    }
    let n_tests: usize = batches.iter().map(|b| b.problems.len()).sum();
    if !json {
        eprintln!(
            "bench feasibility: {n_tests} tests ({n_arr} random arrangements × {} grid points, grid order), mode {mode}, tol {tol}·t_max = {} N",
            grid.len(),
            eval.tol_newtons()
        );
    }
    // The reference margins, for agreement.
    let mut reference = by_name("reference").map_err(Failure::runtime)?;
    // A reference solve that ends without a verdict (clarabel's AlmostSolved and the like,
    // after retries) is reported and left out of the agreement counts (NaN here).
    let mut ref_margin: Vec<Vec<f64>> = Vec::with_capacity(n_arr);
    let mut ref_errors = 0u64;
    let mut first_error = None;
    for b in &batches {
        let mut v = Vec::with_capacity(b.problems.len());
        for p in &b.problems {
            match reference.margin(p) {
                Ok(m) => v.push(m),
                Err(e) => {
                    ref_errors += 1;
                    first_error.get_or_insert(e.to_string());
                    v.push(f64::NAN);
                }
            }
        }
        ref_margin.push(v);
    }
    let mut results = Vec::new();
    let mut ref_ns = None;
    // Reference first so that speedups can be computed.
    let mut infos: Vec<_> = registry().iter().collect();
    infos.sort_by_key(|i| i.name != "reference");
    for info in infos {
        let mut algo = (info.make)();
        let mut per_batch = Vec::with_capacity(n_arr);
        let (mut agree, mut disagree, mut boundary) = (0u64, 0u64, 0u64);
        let s0 = algo.stats();
        for (b, refm) in batches.iter().zip(&ref_margin) {
            let mut out = Vec::with_capacity(b.problems.len());
            // PASSES passes over the batch, each from a reset state; the batch's figure is
            // their median (the first pass also pays for bringing the problems into cache).
            let mut passes = [0.0f64; PASSES];
            for pass in passes.iter_mut() {
                algo.reset();
                out.clear();
                let t0 = Instant::now();
                for p in &b.problems {
                    // The reference's own failures are counted above.
                    let c = algo.counts(std::hint::black_box(p), tol).unwrap_or(false);
                    out.push(c);
                }
                *pass = t0.elapsed().as_secs_f64();
            }
            let dt = median(&mut passes);
            if !b.problems.is_empty() {
                per_batch.push(dt * 1e9 / b.problems.len() as f64);
            }
            for (c, &m) in out.iter().zip(refm) {
                if m.is_nan() {
                    continue;
                }
                // The problems are in the evaluator's units: m · F is in N.
                let m = m * eval.units().force;
                if m.abs() < eval.tol_newtons() {
                    boundary += 1;
                } else if *c == (m > 0.0) {
                    agree += 1;
                } else {
                    disagree += 1;
                }
            }
        }
        let ns = median(&mut per_batch);
        if info.name == "reference" {
            ref_ns = Some(ns);
        }
        let s1 = algo.stats();
        let tests = (s1.tests - s0.tests).max(1) as f64;
        results.push(serde_json::json!({
            "name": info.name,
            "description": info.description,
            "ns_per_test": ns,
            "tests_per_second_per_core": if ns > 0.0 { 1e9 / ns } else { 0.0 },
            "agree": agree,
            "disagree": disagree,
            "boundary": boundary,
            "speedup_vs_reference": ref_ns.map(|r| if ns > 0.0 { r / ns } else { 0.0 }),
            "feasible_hit_rate": (s1.feasible_hits - s0.feasible_hits) as f64 / tests,
            "infeasible_hit_rate": (s1.infeasible_hits - s0.infeasible_hits) as f64 / tests,
            "fallbacks": s1.fallbacks - s0.fallbacks,
        }));
    }
    if ref_errors > 0 && !json {
        eprintln!(
            "reference: {ref_errors} solves gave no verdict (left out of the agreement counts); first: {}",
            first_error.unwrap_or_default()
        );
    }
    // The search's own hot loop: consecutive work units (chunks of `chunk_len` ids,
    // evaluated as blocks grid point by grid point with per-point certificate pools, and
    // certificates carried along the grid by `counts_at`). The reference has no reuse:
    // its per-test time above is its search-path time. Median over the units; the pools
    // start empty, as in a fresh search.
    let chunk = chunk_len(&robot);
    let n_chunks = total.div_ceil(chunk);
    let units = SEARCH_UNITS.min(n_chunks as usize);
    let first = rng.next_u64() % (n_chunks - units as u64 + 1);
    let never = || false;
    for r in results.iter_mut() {
        let name = r["name"].as_str().unwrap_or("").to_string();
        if name == "reference" {
            r["ns_per_test_search_path"] = r["ns_per_test"].clone();
            r["speedup_search_path_vs_reference"] = serde_json::json!(1.0);
            continue;
        }
        let mut algo = by_name(&name).map_err(Failure::runtime)?;
        let mut scratch = BlockScratch::new(&eval);
        let mut evs = Vec::new();
        let mut per_unit = Vec::with_capacity(units);
        for c in first..first + units as u64 {
            let arrs: Vec<_> = chunk_ids(c, total, chunk)
                .map(|id| robot.arrangement(id).expect("in range"))
                .collect();
            let t0 = Instant::now();
            eval.evaluate_block(&arrs, algo.as_mut(), &mut scratch, None, &mut evs, &never)
                .map_err(|e| Failure::runtime(format!("{name}: {}", e.source)))?;
            let tests: u64 = evs.iter().map(|e| e.tested as u64).sum();
            per_unit.push(t0.elapsed().as_secs_f64() * 1e9 / tests.max(1) as f64);
        }
        let ns = median(&mut per_unit);
        // A fresh scratch: its counters are those of these units.
        let decided = scratch.stats.tests.max(1) as f64;
        r["ns_per_test_search_path"] = serde_json::json!(ns);
        r["speedup_search_path_vs_reference"] =
            serde_json::json!(ref_ns.map(|x| if ns > 0.0 { x / ns } else { 0.0 }));
        r["search_path_pool_hit_rate"] =
            serde_json::json!(scratch.stats.pool_hits as f64 / decided);
    }
    let disagreements: u64 = results
        .iter()
        .map(|r| r["disagree"].as_u64().unwrap_or(0))
        .sum();
    if json {
        let v = serde_json::json!({
            "samples": n_tests,
            "mode": mode,
            "boundary_tolerance": tol,
            "reference_errors": ref_errors,
            "algorithms": results,
        });
        println!("{}", serde_json::to_string(&v).expect("json"));
    } else {
        println!(
            "{:<16} {:>12} {:>14} {:>9} {:>9} {:>9} {:>10} {:>9} {:>9} {:>12} {:>10}",
            "algorithm",
            "ns/test",
            "tests/s/core",
            "agree",
            "disagree",
            "boundary",
            "speedup",
            "feas.hit",
            "inf.hit",
            "search ns",
            "speedup"
        );
        for r in &results {
            println!(
                "{:<16} {:>12.1} {:>14.3e} {:>9} {:>9} {:>9} {:>9.1}× {:>8.1}% {:>8.1}% {:>12.1} {:>9.1}×",
                r["name"].as_str().unwrap_or(""),
                r["ns_per_test"].as_f64().unwrap_or(0.0),
                r["tests_per_second_per_core"].as_f64().unwrap_or(0.0),
                r["agree"].as_u64().unwrap_or(0),
                r["disagree"].as_u64().unwrap_or(0),
                r["boundary"].as_u64().unwrap_or(0),
                r["speedup_vs_reference"].as_f64().unwrap_or(0.0),
                100.0 * r["feasible_hit_rate"].as_f64().unwrap_or(0.0),
                100.0 * r["infeasible_hit_rate"].as_f64().unwrap_or(0.0),
                r["ns_per_test_search_path"].as_f64().unwrap_or(0.0),
                r["speedup_search_path_vs_reference"]
                    .as_f64()
                    .unwrap_or(0.0),
            );
        }
    }
    if disagreements > 0 {
        return Err(Failure::runtime(format!(
            "{disagreements} disagreements with the reference outside the boundary tolerance"
        )));
    }
    Ok(())
}

fn agreement(
    cases: usize,
    config: &ConfigArgs,
    mode: Option<&str>,
    tol: f64,
    seed: u64,
    json: bool,
) -> CmdResult {
    use cablespace_feasibility::{AgreementReport, Referee};
    use cablespace_search::cases::Generator;
    use rayon::prelude::*;
    if cases == 0 {
        return Err(Failure::input("--cases: must be at least 1"));
    }
    if !(tol.is_finite() && tol >= 0.0) {
        return Err(Failure::input(format!(
            "--tol: must be a finite number ≥ 0, got {tol}"
        )));
    }
    let robot = load_robot(config)?;
    let modes: Vec<Mode> = match mode {
        Some(m) => vec![
            m.parse()
                .map_err(|e| Failure::input(format!("--mode: {e}")))?,
        ],
        None => vec![Mode::Platform, Mode::Hybrid],
    };
    if modes.contains(&Mode::Equilibrium) {
        return Err(Failure::input(
            "--mode: bench agreement compares the fixed-orientation algorithms (platform, \
             hybrid); the equilibrium mode's agreement is `cablespace bench equilibrium`",
        ));
    }
    // Blocks of cases with seeds derived from --seed, run in parallel and summed: the
    // result does not depend on the thread count.
    const BLOCK: usize = 5_000;
    let blocks = cases.div_ceil(BLOCK);
    let start = Instant::now();
    let reports: Vec<AgreementReport> = (0..blocks)
        .into_par_iter()
        .map(|b| {
            let n = BLOCK.min(cases - b * BLOCK);
            let block_seed = seed.wrapping_mul(1_000_003).wrapping_add(b as u64);
            let mut generator = Generator::new(&robot, &modes, block_seed, tol);
            let mut referee = Referee::new(&[], tol)?;
            for _ in 0..n {
                referee.check(&generator.next_case());
            }
            Ok(referee.report())
        })
        .collect::<Result<_, cablespace_feasibility::FeasibilityError>>()
        .map_err(|e| Failure::runtime(e.to_string()))?;
    let mut total = reports[0].clone();
    for r in &reports[1..] {
        total.absorb(r);
    }
    let wall = start.elapsed().as_secs_f64();
    if json {
        let v = serde_json::json!({
            "robot": robot.name,
            "modes": modes.iter().map(|m| m.as_str()).collect::<Vec<_>>(),
            "boundary_tolerance": tol,
            "cases": total.cases,
            "seed": seed,
            "passed": total.passed(),
            "wall_time_s": wall,
            "reference_errors": total.reference_errors,
            "reference_verdicts": {"feasible": total.reference_verdicts[0], "infeasible": total.reference_verdicts[1], "boundary": total.reference_verdicts[2]},
            "kinds": {"walk": total.kinds[0], "near_boundary": total.kinds[1], "degenerate": total.kinds[2]},
            "algorithms": total.algorithms.iter().map(|a| serde_json::json!({
                "name": a.name, "agree": a.agree, "disagree": a.disagree, "boundary": a.boundary,
                "errors": a.errors, "invalid_tensions": a.invalid_tensions,
                "invalid_certificates": a.invalid_certificates, "passed": a.passed(),
                "margin_mismatches": a.margin_mismatches,
                "certificates_checked": a.certificates, "fallbacks": a.stats.fallbacks,
                "examples": a.examples,
            })).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string(&v).expect("json"));
    } else {
        println!("robot {}, modes {modes:?}, tol {tol}·t_max", robot.name);
        print!("{total}");
        println!("{:.1} s", wall);
    }
    if !total.passed() {
        let bad: u64 =
            total.algorithms.iter().map(|a| a.failures()).sum::<u64>() + total.reference_errors;
        return Err(Failure::runtime(format!(
            "not passed: {bad} disagreements, errors (reference included), invalid tensions or invalid certificates"
        )));
    }
    Ok(())
}
