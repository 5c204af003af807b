//! Workspaces of whole arrangements: every algorithm agrees with `reference` at every grid
//! point that is not a boundary point, in both modes.

use cablespace::feasibility::{DEFAULT_TOL, registry};
use cablespace::model::{Mode, Robot};
use cablespace::search::{Evaluator, workspace};

fn check(robot: &Robot, mode: Mode, ids: &[u64]) {
    let eval = Evaluator::new(robot, mode, &robot.workspace.grid, DEFAULT_TOL);
    // Points compared, and the reference's verdicts among them: most points are compared
    // (only the reference's own boundary band is set aside), and both verdicts occur.
    let (mut compared, mut total, mut verdicts) = (0usize, 0usize, [0usize; 2]);
    for &id in ids {
        let arr = robot.arrangement(id).unwrap();
        let mut reference = cablespace::feasibility::by_name("reference").unwrap();
        let r = workspace(&eval, &arr, reference.as_mut()).unwrap();
        for info in registry() {
            let mut algo = (info.make)();
            let w = workspace(&eval, &arr, algo.as_mut()).unwrap();
            for i in 0..w.points.len() {
                assert!(!w.margin[i].is_nan());
                total += 1;
                if r.margin[i].abs() < eval.tol_newtons() {
                    continue;
                }
                compared += 1;
                verdicts[r.feasible[i] as usize] += 1;
                assert_eq!(
                    w.feasible[i], r.feasible[i],
                    "{} vs reference: arrangement {id}, {mode} mode, point {i} {:?}: margins {} / {}",
                    info.name, w.points[i], w.margin[i], r.margin[i]
                );
                if r.margin[i].is_finite() && w.margin[i].is_finite() {
                    let scale = 1.0 + r.margin[i].abs();
                    assert!(
                        (w.margin[i] - r.margin[i]).abs() < 1e-5 * scale,
                        "{}: margin {} vs {} at arrangement {id} point {i}",
                        info.name,
                        w.margin[i],
                        r.margin[i]
                    );
                }
            }
        }
    }
    assert!(
        compared * 100 >= total * 99,
        "{mode}: {compared} of {total} points compared"
    );
    assert!(
        verdicts[0] > 0 && verdicts[1] > 0,
        "{mode}: verdicts {verdicts:?}"
    );
}

/// The built-in robot on a 7 × 7 × 7 grid (343 points).
fn robot_on_small_grid() -> Robot {
    Robot::preset("ls2n-psw")
        .unwrap()
        .with_overrides(&["workspace.divisions=[6, 6, 6]".parse().unwrap()])
        .unwrap()
}

#[test]
fn hybrid_workspaces_agree_with_reference() {
    let robot = robot_on_small_grid();
    check(&robot, Mode::Hybrid, &[0, 4321, 777_777, 1_451_519]);
}

#[test]
fn platform_workspaces_agree_with_reference() {
    let robot = robot_on_small_grid();
    check(&robot, Mode::Platform, &[1, 98_765, 1_000_000]);
}

#[test]
fn mu_zero_gives_an_almost_empty_hybrid_workspace() {
    // docs/model.md §5: with μ = 0 and m_e = 0 the 9 equations force t_a = t_b in every loop and
    // hold only on a surface of measure zero.
    let robot = Robot::preset("ls2n-psw")
        .unwrap()
        .with_overrides(&["wrist.moment_tolerance=0.0".parse().unwrap()])
        .unwrap();
    let eval = Evaluator::new(&robot, Mode::Hybrid, &robot.workspace.grid, DEFAULT_TOL);
    let plat = Evaluator::new(&robot, Mode::Platform, &robot.workspace.grid, DEFAULT_TOL);
    let mut algo =
        cablespace::feasibility::by_name(cablespace::feasibility::DEFAULT_ALGORITHM).unwrap();
    let mut hybrid_total = 0;
    let mut platform_total = 0;
    for id in [10, 20_000, 500_000, 1_200_000] {
        let arr = robot.arrangement(id).unwrap();
        let h = workspace(&eval, &arr, algo.as_mut()).unwrap();
        let p = workspace(&plat, &arr, algo.as_mut()).unwrap();
        // Hybrid feasibility implies platform feasibility.
        for i in 0..h.points.len() {
            assert!(!h.feasible[i] || p.feasible[i]);
        }
        hybrid_total += h.n_feasible();
        platform_total += p.n_feasible();
    }
    assert!(platform_total > 0);
    assert!(
        hybrid_total * 20 < platform_total.max(20),
        "{hybrid_total} vs {platform_total}"
    );
}

#[test]
fn zero_length_cable_is_infeasible_not_an_error() {
    let robot = Robot::preset("ls2n-psw").unwrap();
    let arr = robot.arrangement(0).unwrap();
    // The pose where cable 0's anchor sits on its exit.
    let exit = robot.exits[arr.exits[0]].position;
    let p = exit - robot.rotation * robot.anchors[arr.anchors[0]].position;
    let grid = cablespace::model::Grid::new(p, p, [0, 0, 0]).unwrap();
    let eval = Evaluator::new(&robot, Mode::Hybrid, &grid, DEFAULT_TOL);
    for info in registry() {
        let mut algo = (info.make)();
        let w = workspace(&eval, &arr, algo.as_mut()).unwrap();
        assert!(!w.feasible[0]);
        assert_eq!(w.margin[0], f64::NEG_INFINITY);
    }
}

#[test]
fn search_path_with_certificates_across_arrangements_agrees_with_reference() {
    // One arrangement after another with the grid point as slot: certificates carry
    // from arrangement to arrangement at the same grid point (counts_at).
    use cablespace::feasibility::by_name;
    let robot = Robot::preset("ls2n-psw")
        .unwrap()
        .with_overrides(&["workspace.divisions=[5, 5, 5]".parse().unwrap()])
        .unwrap();
    for mode in [Mode::Hybrid, Mode::Platform] {
        let eval = Evaluator::new(&robot, mode, &robot.workspace.grid, DEFAULT_TOL);
        let mut fast = by_name(cablespace::feasibility::DEFAULT_ALGORITHM).unwrap();
        let mut reference = by_name("reference").unwrap();
        fast.forget();
        for id in 1_207_590..1_207_622 {
            let arr = robot.arrangement(id).unwrap();
            let ev = eval.evaluate(&arr, fast.as_mut(), None).unwrap();
            let r = workspace(&eval, &arr, reference.as_mut()).unwrap();
            let boundary = r.n_boundary(eval.tol_newtons());
            let diff = (ev.n_feasible as i64 - r.n_feasible() as i64).unsigned_abs() as usize;
            assert!(
                diff <= boundary,
                "arrangement {id} {mode}: N_S {} vs reference {} ({boundary} boundary points)",
                ev.n_feasible,
                r.n_feasible()
            );
        }
        let st = fast.stats();
        assert!(
            st.slot_hits > 0,
            "certificates carried across arrangements: {st:?}"
        );
    }
}

/// The block walk and the n = 8 full solve give the same evaluations and the same counters
/// at every instruction-set level this CPU runs (portable, AVX2, AVX-512: chosen at run time
/// in a search), in every combination, block after block with the pools carried over.
#[test]
fn block_evaluation_is_the_same_at_every_instruction_set_level() {
    use cablespace::cpu::Level;
    use cablespace::feasibility::{FastSeidel, Feasibility, Variant};
    use cablespace::search::BlockScratch;
    use cablespace::search::search::chunk_len;
    let robot = robot_on_small_grid();
    let chunk = chunk_len(&robot);
    let never = || false;
    let levels = Level::available();
    eprintln!("levels compared: {levels:?}");
    for mode in [Mode::Hybrid, Mode::Platform] {
        let eval = Evaluator::new(&robot, mode, &robot.workspace.grid, DEFAULT_TOL);
        let mut runs = Vec::new();
        for &walk in &levels {
            for &solve in &levels {
                let mut sc = BlockScratch::new(&eval);
                let mut algo = FastSeidel::new(Variant::R2Reuse).with_level(solve);
                assert_eq!(algo.level(), solve);
                let mut blocks = Vec::new();
                for c in [3u64, 1677, 1678, 40] {
                    let arrs: Vec<_> = (c * chunk..(c + 1) * chunk)
                        .map(|id| robot.arrangement(id).unwrap())
                        .collect();
                    let mut out = Vec::new();
                    assert!(
                        eval.evaluate_block_at(
                            walk, &arrs, &mut algo, &mut sc, None, &mut out, &never
                        )
                        .unwrap()
                    );
                    blocks.push((out, sc.stats, algo.stats()));
                }
                runs.push(((walk, solve), blocks));
            }
        }
        let (first, base) = &runs[0];
        assert_eq!(*first, (Level::Portable, Level::Portable));
        for (levels, blocks) in &runs[1..] {
            for (c, (a, b)) in base.iter().zip(blocks).enumerate() {
                assert_eq!(
                    a.0, b.0,
                    "{mode} mode, block {c}, levels {levels:?}: evaluations"
                );
                assert_eq!(
                    a.1, b.1,
                    "{mode} mode, block {c}, levels {levels:?}: pool counters"
                );
                assert_eq!(
                    a.2, b.2,
                    "{mode} mode, block {c}, levels {levels:?}: algorithm counters"
                );
            }
        }
        // The default entry point is the detected level.
        let mut sc = BlockScratch::new(&eval);
        let mut algo = FastSeidel::new(Variant::R2Reuse);
        let arrs: Vec<_> = (3 * chunk..4 * chunk)
            .map(|id| robot.arrangement(id).unwrap())
            .collect();
        let mut out = Vec::new();
        assert!(
            eval.evaluate_block(&arrs, &mut algo, &mut sc, None, &mut out, &never)
                .unwrap()
        );
        assert_eq!(out, base[0].0, "{mode} mode: the detected level");
    }
}

/// The search's block evaluation (grid point by grid point over the exit tree, with
/// per-point certificate pools carried from block to block) gives exactly the N_S of one
/// arrangement at a time, in both modes, from a cold pool and from a pool filled by a
/// block of other anchors; and the pools do decide most points.
#[test]
fn block_evaluation_equals_one_arrangement_at_a_time() {
    use cablespace::feasibility::{DEFAULT_ALGORITHM, by_name};
    use cablespace::search::BlockScratch;
    use cablespace::search::search::chunk_len;
    let robot = robot_on_small_grid();
    let chunk = chunk_len(&robot);
    assert_eq!(chunk, 720);
    let never = || false;
    for mode in [Mode::Hybrid, Mode::Platform] {
        let eval = Evaluator::new(&robot, mode, &robot.workspace.grid, DEFAULT_TOL);
        // The walk takes the prepared path here (no per-test check or scaling).
        assert!(eval.prepared(), "{mode}");
        let mut scratch = BlockScratch::new(&eval);
        let mut algo = by_name(DEFAULT_ALGORITHM).unwrap();
        let mut single = by_name(DEFAULT_ALGORITHM).unwrap();
        let mut reference = by_name("reference").unwrap();
        let mut out = Vec::new();
        // Block 1677 holds the best arrangement of the default search; block 3 has other
        // singles (anchors) and fills the pools first.
        for c in [3u64, 1677, 1678] {
            let arrs: Vec<_> = (c * chunk..(c + 1) * chunk)
                .map(|id| robot.arrangement(id).unwrap())
                .collect();
            let before = scratch.stats;
            assert!(
                eval.evaluate_block(&arrs, algo.as_mut(), &mut scratch, None, &mut out, &never)
                    .unwrap()
            );
            assert_eq!(out.len(), arrs.len());
            for (k, (arr, ev)) in arrs.iter().zip(&out).enumerate().step_by(7) {
                single.forget();
                let one = eval.evaluate(arr, single.as_mut(), None).unwrap();
                assert_eq!(
                    *ev,
                    one,
                    "{mode} mode, arrangement {}: block vs one at a time",
                    c * chunk + k as u64
                );
                // And against clarabel, outside the boundary points.
                if k % 140 == 0 {
                    let r = workspace(&eval, arr, reference.as_mut()).unwrap();
                    let diff = (ev.n_feasible as i64 - r.n_feasible() as i64).unsigned_abs();
                    assert!(
                        diff as usize <= r.n_boundary(eval.tol_newtons()),
                        "{mode} mode, arrangement {}: block N_S {} vs reference {}",
                        c * chunk + k as u64,
                        ev.n_feasible,
                        r.n_feasible()
                    );
                }
            }
            let st = scratch.stats;
            let decided = st.tests - before.tests;
            assert_eq!(decided, arrs.len() as u64 * eval.grid().len() as u64);
            // The pools are used (how much they decide is a speed figure: the bench
            // `search-heuristics` in benches/feasibility.rs checks it).
            assert!(st.pool_hits > before.pool_hits, "{mode}: no pool hit");
        }
    }
}

/// The walk skips the per-test check only where a check of the whole column table shows
/// it needless (`Evaluator::prepared`): with a tolerance that every test refuses it is not
/// shown, and the walk on the checked path refuses as one arrangement at a time does.
#[test]
fn block_evaluation_without_the_prepared_path_refuses_alike() {
    use cablespace::feasibility::{DEFAULT_ALGORITHM, by_name};
    use cablespace::search::BlockScratch;
    use cablespace::search::search::chunk_len;
    let robot = robot_on_small_grid();
    let chunk = chunk_len(&robot);
    let arrs: Vec<_> = (0..chunk)
        .map(|id| robot.arrangement(id).unwrap())
        .collect();
    let mut algo = by_name(DEFAULT_ALGORITHM).unwrap();
    let mut single = by_name(DEFAULT_ALGORITHM).unwrap();
    let mut out = Vec::new();
    let bad = Evaluator::new(&robot, Mode::Hybrid, &robot.workspace.grid, -1.0);
    assert!(!bad.prepared());
    let mut scratch = BlockScratch::new(&bad);
    let block = bad.evaluate_block(&arrs, algo.as_mut(), &mut scratch, None, &mut out, &|| {
        false
    });
    let one = bad.evaluate(&arrs[0], single.as_mut(), None);
    assert!(block.is_err() && one.is_err(), "{block:?} {one:?}");
    let ok = Evaluator::new(&robot, Mode::Hybrid, &robot.workspace.grid, DEFAULT_TOL);
    assert!(ok.prepared());
}

/// Pruning inside a block is sound: with a threshold, every arrangement that reaches it
/// is evaluated completely with the same N_S, and a pruned one could not have reached it.
#[test]
fn block_pruning_keeps_every_arrangement_that_reaches_the_threshold() {
    use cablespace::feasibility::{DEFAULT_ALGORITHM, by_name};
    use cablespace::search::BlockScratch;
    use std::sync::atomic::AtomicU32;
    let robot = Robot::preset("ls2n-psw")
        .unwrap()
        .with_overrides(&["workspace.divisions=[5, 5, 5]".parse().unwrap()])
        .unwrap();
    let eval = Evaluator::new(&robot, Mode::Hybrid, &robot.workspace.grid, DEFAULT_TOL);
    let arrs: Vec<_> = (1_206_720..1_207_440)
        .map(|id| robot.arrangement(id).unwrap())
        .collect();
    let mut algo = by_name(DEFAULT_ALGORITHM).unwrap();
    let mut scratch = BlockScratch::new(&eval);
    let (mut full, mut pruned) = (Vec::new(), Vec::new());
    let never = || false;
    eval.evaluate_block(&arrs, algo.as_mut(), &mut scratch, None, &mut full, &never)
        .unwrap();
    let mut sorted: Vec<u32> = full.iter().map(|e| e.n_feasible).collect();
    sorted.sort_unstable();
    let th = sorted[sorted.len() - 10];
    let threshold = AtomicU32::new(th);
    eval.evaluate_block(
        &arrs,
        algo.as_mut(),
        &mut scratch,
        Some(&threshold),
        &mut pruned,
        &never,
    )
    .unwrap();
    let mut n_pruned = 0;
    let mut single = by_name(DEFAULT_ALGORITHM).unwrap();
    for (k, (f, p)) in full.iter().zip(&pruned).enumerate() {
        if f.n_feasible >= th {
            assert_eq!(f, p);
        } else if p.pruned {
            n_pruned += 1;
            assert!(p.tested < f.tested);
        }
        // The same pruning as one arrangement at a time.
        if k % 9 == 0 {
            single.forget();
            let one = eval
                .evaluate(&arrs[k], single.as_mut(), Some(&threshold))
                .unwrap();
            assert_eq!(*p, one, "arrangement {k} of the block");
        }
    }
    // Pruning happens (how much of the block it stops is a speed figure, checked by the
    // bench `search-heuristics` in benches/feasibility.rs).
    assert!(n_pruned > 0, "nothing pruned");
}

/// A scratch built for one evaluator and handed another one (here: hybrid tables, then a
/// platform evaluator of the same robot and grid) rebuilds its tables instead of reusing
/// certificates that hold only with the wrist band.
#[test]
fn block_scratch_follows_its_evaluator() {
    use cablespace::feasibility::{DEFAULT_ALGORITHM, by_name};
    use cablespace::search::BlockScratch;
    let robot = Robot::preset("ls2n-psw")
        .unwrap()
        .with_overrides(&["workspace.divisions=[5, 5, 5]".parse().unwrap()])
        .unwrap();
    let arrs: Vec<_> = (1_206_720..1_207_440)
        .map(|id| robot.arrangement(id).unwrap())
        .collect();
    let never = || false;
    let platform = Evaluator::new(&robot, Mode::Platform, &robot.workspace.grid, DEFAULT_TOL);
    let hybrid = Evaluator::new(&robot, Mode::Hybrid, &robot.workspace.grid, DEFAULT_TOL);
    let mut algo = by_name(DEFAULT_ALGORITHM).unwrap();
    let mut scratch = BlockScratch::new(&hybrid);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    hybrid
        .evaluate_block(&arrs, algo.as_mut(), &mut scratch, None, &mut a, &never)
        .unwrap();
    platform
        .evaluate_block(&arrs, algo.as_mut(), &mut scratch, None, &mut a, &never)
        .unwrap();
    let mut fresh = BlockScratch::new(&platform);
    platform
        .evaluate_block(&arrs, algo.as_mut(), &mut fresh, None, &mut b, &never)
        .unwrap();
    assert_eq!(a, b);
    assert!(a.iter().any(|e| e.n_feasible > 0));
}

/// The block's relaxed root LP (`cablespace_search::root_lp`) settles the block-points it is
/// given, both ways and checked: a certificate that passes the walk's root check proves
/// every arrangement of the block infeasible (each one solved), an answer "the relaxation
/// is feasible" comes with a point of it (equations, bounds and band checked), and few
/// solves give up. On the block-points where no arrangement is feasible it proves many.
#[test]
fn the_relaxed_root_lp_is_right_both_ways() {
    use cablespace::feasibility::{FastSeidel, Feasibility, SplitCert, Variant};
    use cablespace::search::root_lp::{Outcome, RootLp};
    use cablespace::search::search::chunk_len;
    use nalgebra::{Vector3, Vector6};
    let robot = robot_on_small_grid();
    let chunk = chunk_len(&robot);
    let ne = robot.exits.len();
    for mode in [Mode::Hybrid, Mode::Platform] {
        let eval = Evaluator::new(&robot, mode, &robot.workspace.grid, DEFAULT_TOL);
        let t = eval.template();
        let tol = eval.tol();
        let tolr = tol * t.t_max;
        let (lo, hi) = (t.t_min - tolr, t.t_max + tolr);
        let mut algo = FastSeidel::new(Variant::R2Reuse);
        let mut lp = RootLp::default();
        let (mut proved, mut empty, mut feasible, mut gave_up, mut weak) = (0, 0, 0, 0, 0);
        for c in [3u64, 1677, 40, 1000] {
            let arrs: Vec<_> = (c * chunk..(c + 1) * chunk)
                .map(|id| robot.arrangement(id).unwrap())
                .collect();
            let anchors = &arrs[0].anchors;
            let nc = anchors.len();
            let (mut used, mut off) = (Vec::new(), vec![0]);
            for j in 0..nc {
                let mut e: Vec<usize> = arrs.iter().map(|a| a.exits[j]).collect();
                e.sort_unstable();
                e.dedup();
                used.extend(e);
                off.push(used.len());
            }
            let wrist: Vec<Vector3<f64>> = (0..nc)
                .map(|j| match &t.band {
                    Some(b) => b.w_sw.column(j).into_owned(),
                    None => Vector3::zeros(),
                })
                .collect();
            lp.forget();
            for p in 0..eval.grid().len() {
                let mut cols: Vec<Option<Vector6<f64>>> = vec![None; nc * ne];
                for j in 0..nc {
                    for e in 0..ne {
                        cols[j * ne + e] = eval.column(e, anchors[j], p);
                    }
                }
                if cols.iter().any(Option::is_none) {
                    continue;
                }
                let any_feasible = arrs.iter().any(|a| {
                    let mut prob = *t;
                    for j in 0..nc {
                        prob.w_tp.set_column(j, &cols[j * ne + a.exits[j]].unwrap());
                    }
                    algo.counts(&prob, tol).unwrap()
                });
                empty += usize::from(!any_feasible);
                let cert = lp.certificate(t, tol, &used, &off, &cols, ne, &wrist);
                match lp.last_outcome() {
                    Outcome::Infeasible => {
                        let sp = SplitCert::new(&cert.unwrap(), t, tol).unwrap();
                        let mut sum = 0.0;
                        for j in 0..nc {
                            let big = used[off[j]..off[j + 1]]
                                .iter()
                                .map(|&e| sp.term(&cols[j * ne + e].unwrap(), &wrist[j]))
                                .fold(f64::NEG_INFINITY, f64::max);
                            sum += big;
                        }
                        if sum < sp.bound() {
                            assert!(
                                !any_feasible,
                                "{mode} mode, block {c}, point {p}: the LP's certificate holds at the root but an arrangement is feasible"
                            );
                            proved += 1;
                        } else {
                            weak += 1;
                        }
                    }
                    Outcome::Feasible => {
                        assert!(cert.is_none());
                        feasible += 1;
                        let x = lp.last_tensions();
                        assert_eq!(x.len(), used.len());
                        let mut f = -t.wrench;
                        let mut s = Vector3::zeros();
                        for j in 0..nc {
                            let mut sum = 0.0;
                            for (k, &e) in used[off[j]..off[j + 1]].iter().enumerate() {
                                let v = x[off[j] + k];
                                assert!(v >= -1e-9 && v <= hi + 1e-9, "tension {v}");
                                f += cols[j * ne + e].unwrap() * v;
                                s += wrist[j] * v;
                                sum += v;
                            }
                            assert!(
                                sum >= lo - 1e-7 && sum <= hi + 1e-7,
                                "{mode} mode, block {c}, point {p}: depth {j} sums to {sum}"
                            );
                        }
                        assert!(
                            f.amax() <= 1e-7 * (1.0 + t.wrench.amax()),
                            "{mode} mode, block {c}, point {p}: the relaxed point leaves {f}"
                        );
                        if let Some(b) = &t.band {
                            let mu = b.mu + tolr * b.r_d;
                            let r = s + b.offset;
                            assert!(r.amax() <= mu + 1e-7, "band {r} beyond {mu}");
                        }
                    }
                    Outcome::GaveUp => gave_up += 1,
                }
            }
        }
        eprintln!(
            "{mode} mode: {proved} proved of {empty} block-points without a feasible arrangement; {feasible} relaxations feasible, {weak} certificates too weak, {gave_up} gave up"
        );
        assert!(
            proved * 4 >= empty,
            "{mode} mode: the LP proved only {proved} of {empty}"
        );
        assert!(
            (gave_up + weak) * 50 <= proved + feasible,
            "{mode} mode: {gave_up} gave up, {weak} too weak"
        );
    }
}

/// An algorithm without certificates (the reference) gets every test of a block: no pooled
/// certificate and no relaxed root LP decides for it, and its counts are the fast
/// algorithm's.
#[test]
fn the_reference_gets_every_test_of_a_block() {
    use cablespace::feasibility::{FastSeidel, Feasibility, Variant, by_name};
    use cablespace::search::BlockScratch;
    use cablespace::search::search::chunk_len;
    let robot = Robot::preset("ls2n-psw")
        .unwrap()
        .with_overrides(&["workspace.divisions=[1, 1, 2]".parse().unwrap()])
        .unwrap();
    let chunk = chunk_len(&robot);
    let never = || false;
    let eval = Evaluator::new(&robot, Mode::Hybrid, &robot.workspace.grid, DEFAULT_TOL);
    let arrs: Vec<_> = (3 * chunk..4 * chunk)
        .map(|id| robot.arrangement(id).unwrap())
        .collect();
    let mut reference = by_name("reference").unwrap();
    assert!(!reference.gives_certificates());
    let mut sc = BlockScratch::new(&eval);
    let mut out = Vec::new();
    assert!(
        eval.evaluate_block(&arrs, reference.as_mut(), &mut sc, None, &mut out, &never)
            .unwrap()
    );
    assert_eq!(sc.stats.pool_hits, 0);
    assert_eq!(sc.stats.root_lps, 0);
    assert_eq!(
        reference.stats().tests,
        (arrs.len() * eval.grid().len()) as u64
    );
    let mut fast = FastSeidel::new(Variant::R2Reuse);
    assert!(fast.gives_certificates());
    let mut sc = BlockScratch::new(&eval);
    let mut fast_out = Vec::new();
    assert!(
        eval.evaluate_block(&arrs, &mut fast, &mut sc, None, &mut fast_out, &never)
            .unwrap()
    );
    assert!(sc.stats.pool_hits > 0);
    let counts = |o: &[cablespace::search::eval::Evaluation]| -> Vec<u32> {
        o.iter().map(|e| e.n_feasible).collect()
    };
    assert_eq!(counts(&out), counts(&fast_out));
}
