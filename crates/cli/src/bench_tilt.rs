//! `cablespace bench equilibrium`: the tilt solvers' speed per point and the fast solver's
//! agreement with the reference (docs/model.md §9).

use crate::commands::load_robot;
use crate::{CmdResult, ConfigArgs, Failure};
use cablespace_equilibrium::agreement::{Agreement, Rng, TILT_BAND_DEG, agreement};
use cablespace_equilibrium::{FastSolver, ReferenceSolver, Setup, TiltSolver};
use rayon::prelude::*;
use std::time::Instant;

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Runs the benchmark: `samples` timed points (whole grids of random arrangements, in grid
/// order) for the fast solver and `samples / 100` for the reference, then `cases` agreement
/// cases on all cores.
pub fn run(args: &ConfigArgs, samples: usize, cases: u64, seed: u64, json: bool) -> CmdResult {
    // A median of no samples is no figure, and "agreement on 0 cases: passed" is no check.
    if samples == 0 {
        return Err(Failure::input("--samples: must be at least 1"));
    }
    if cases == 0 {
        return Err(Failure::input("--cases: must be at least 1"));
    }
    let robot = load_robot(args)?;
    let arr0 = robot.arrangement(0).map_err(Failure::input)?;
    Setup::new(&robot, &arr0).map_err(|e| Failure::input(e.to_string()))?;
    // The tilt solvers take their tolerance in newtons: the default fraction of t_max.
    let tol = cablespace_feasibility::DEFAULT_TOL * robot.tension_max;
    let grid = &robot.workspace.grid;
    let total = robot.arrangements().count();
    let mut rng = Rng::new(seed);
    let time =
        |solver: &mut dyn TiltSolver, n: usize, rng: &mut Rng| -> Result<Vec<f64>, Failure> {
            let mut times = Vec::with_capacity(n);
            while times.len() < n {
                let arr = robot
                    .arrangement(rng.below(total))
                    .map_err(Failure::input)?;
                let s = Setup::new(&robot, &arr).map_err(|e| Failure::input(e.to_string()))?;
                for i in 0..grid.len() {
                    let p = grid.point(i);
                    let t0 = Instant::now();
                    solver.solve(&s, &p, tol).map_err(Failure::runtime)?;
                    times.push(t0.elapsed().as_secs_f64());
                    if times.len() >= n {
                        break;
                    }
                }
            }
            Ok(times)
        };
    let mut fast = FastSolver::new();
    let mut tf = time(&mut fast, samples, &mut rng)?;
    let fast_stats = fast.stats();
    let mean_fast = tf.iter().sum::<f64>() / tf.len().max(1) as f64;
    let med_fast = median(&mut tf);
    let mut reference = ReferenceSolver::new();
    let mut tr = time(&mut reference, (samples / 100).max(1), &mut rng)?;
    let mean_ref = tr.iter().sum::<f64>() / tr.len().max(1) as f64;
    let med_ref = median(&mut tr);
    // Agreement on all cores, in parts of fixed seeds (the counts do not depend on the
    // thread count).
    let parts = 64u64;
    let start = Instant::now();
    let results: Vec<Result<Agreement, String>> = (0..parts)
        .into_par_iter()
        .map(|k| {
            let n = cases / parts + u64::from(k < cases % parts);
            let mut f = FastSolver::new();
            let mut r = ReferenceSolver::new();
            agreement(
                &robot,
                &mut f,
                &mut r,
                n,
                seed.wrapping_mul(1_000_003) + k,
                tol,
            )
            .map_err(|e| e.to_string())
        })
        .collect();
    let mut a = Agreement::default();
    for r in results {
        a.add(&r.map_err(Failure::runtime)?);
    }
    let agreement_s = start.elapsed().as_secs_f64();
    if json {
        let v = serde_json::json!({
            "robot": robot.name,
            "tilt_max_deg": robot.workspace.tilt_max_deg,
            "timing": {
                "fast": {"name": "screen-sqp", "points": tf.len(), "median_us": med_fast * 1e6, "mean_us": mean_fast * 1e6,
                         "screened": fast_stats.screened, "settled_by_local_solver": fast_stats.local, "global_scans": fast_stats.scanned,
                         "infeasible_unproved": fast_stats.unproved},
                "reference": {"name": "reference", "points": tr.len(), "median_us": med_ref * 1e6, "mean_us": mean_ref * 1e6},
            },
            "cases": a.cases,
            "tilt_band_deg": TILT_BAND_DEG,
            "algorithms": [{"name": "screen-sqp", "agree": a.agree, "disagree": a.disagree, "boundary": a.boundary,
                            "fast_lower": a.fast_lower, "both_feasible": a.feasible, "errors": a.errors,
                            "deep_proofs_checked": a.proofs_checked, "deep_proofs_contradicted": a.proofs_contradicted,
                            "equilibria_checked_in_model": a.equilibria_checked, "unbalanced_in_model": a.unbalanced,
                            "passed": a.passed()}],
            "agreement_seconds": agreement_s,
        });
        println!("{}", serde_json::to_string_pretty(&v).expect("json"));
    } else {
        println!(
            "equilibrium mode, robot {}, θ_max = {}°",
            robot.name, robot.workspace.tilt_max_deg
        );
        println!(
            "screen-sqp: median {:.1} µs per point, mean {:.1} µs ({} points; screened {}, local {}, scans {}, of which {} infeasible unproved)",
            med_fast * 1e6,
            mean_fast * 1e6,
            tf.len(),
            fast_stats.screened,
            fast_stats.local,
            fast_stats.scanned,
            fast_stats.unproved
        );
        println!(
            "reference:  median {:.1} µs per point, mean {:.1} µs ({} points): median ratio {:.0}×",
            med_ref * 1e6,
            mean_ref * 1e6,
            tr.len(),
            med_ref / med_fast.max(1e-12)
        );
        println!(
            "agreement on {} cases ({:.1} s): {} agree ({} both feasible), {} disagree, {} boundary (±{}° or edge of admissibility), {} fast lower, {} errors; the deeper proof checked at {} feasible points, {} contradicted; {} reported equilibria checked in the model's own equations, {} unbalanced: {}",
            a.cases,
            agreement_s,
            a.agree,
            a.feasible,
            a.disagree,
            a.boundary,
            TILT_BAND_DEG,
            a.fast_lower,
            a.errors,
            a.proofs_checked,
            a.proofs_contradicted,
            a.equilibria_checked,
            a.unbalanced,
            if a.passed() { "passed" } else { "FAILED" }
        );
    }
    if a.passed() {
        Ok(())
    } else {
        Err(Failure::runtime("equilibrium agreement failed"))
    }
}
