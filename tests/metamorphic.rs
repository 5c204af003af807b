//! Metamorphic tests: the statics are homogeneous in forces and lengths and do not care
//! about the frame's orientation or the exits' names, so neither may the verdicts.

use crate::{cablespace, read};
use cablespace::feasibility::{DEFAULT_TOL, by_name};
use cablespace::model::{Mode, Override, Robot};
use cablespace::search::{Evaluator, workspace};

/// `--set` overrides from `key=value` strings.
fn sets(v: &[String]) -> Vec<Override> {
    v.iter().map(|s| s.parse().expect("override")).collect()
}

fn arr3(v: [f64; 3]) -> String {
    format!("[{:?}, {:?}, {:?}]", v[0], v[1], v[2])
}

/// The built-in robot with a non-zero external moment on the sphere (so that scaling m_e
/// is exercised) and a coarse grid.
fn base() -> Robot {
    Robot::preset("ls2n-psw")
        .unwrap()
        .with_overrides(&sets(&[
            "wrist.external_moment=[0.004, -0.003, 0.002]".into(),
            "workspace.divisions=[6, 6, 6]".into(),
        ]))
        .unwrap()
}

/// Arrangements with many feasible points (the best one of the README, and two others).
const IDS: [u64; 3] = [1_207_608, 24_364, 700_001];

/// Per-point `feasible` of `robot` for each arrangement of [`IDS`], mode and algorithm.
fn verdicts(robot: &Robot, mode: Mode, algorithm: &str) -> Vec<Vec<bool>> {
    let eval = Evaluator::new(robot, mode, &robot.workspace.grid, DEFAULT_TOL);
    IDS.iter()
        .map(|&id| {
            let arr = robot.arrangement(id).unwrap();
            let mut algo = by_name(algorithm).unwrap();
            workspace(&eval, &arr, algo.as_mut()).unwrap().feasible
        })
        .collect()
}

/// Asserts identical per-point verdicts of `a` and `b` in both modes, for the default
/// algorithm and the reference; returns the number of feasible points of `a` (default
/// algorithm, both modes), so that callers can check the test is not empty.
fn same_verdicts(a: &Robot, b: &Robot, what: &str) -> usize {
    let mut n = 0;
    for mode in [Mode::Platform, Mode::Hybrid] {
        for algorithm in [cablespace::feasibility::DEFAULT_ALGORITHM, "reference"] {
            let (va, vb) = (verdicts(a, mode, algorithm), verdicts(b, mode, algorithm));
            for (k, (x, y)) in va.iter().zip(&vb).enumerate() {
                let diff: Vec<usize> = (0..x.len()).filter(|&i| x[i] != y[i]).collect();
                assert!(
                    diff.is_empty(),
                    "{what}, {mode} mode, {algorithm}, arrangement {}: points {diff:?} differ",
                    IDS[k]
                );
                if algorithm != "reference" {
                    n += x.iter().filter(|&&f| f).count();
                }
            }
        }
    }
    n
}

/// Mass, tension bounds, μ and m_e times `s`.
fn force_scaled(r: &Robot, s: f64) -> Robot {
    r.with_overrides(&sets(&[
        format!("platform.mass={:?}", r.mass * s),
        format!("cables.tension_min={:?}", r.tension_min * s),
        format!("cables.tension_max={:?}", r.tension_max * s),
        format!("wrist.moment_tolerance={:?}", r.wrist.moment_tolerance * s),
        format!(
            "wrist.external_moment={}",
            arr3((r.wrist.external_moment * s).into())
        ),
    ]))
    .unwrap()
}

#[test]
fn force_scaling_keeps_every_verdict() {
    let r = base();
    for s in [1e-6, 1e-3, 0.37, 1e3, 1e6] {
        let n = same_verdicts(&r, &force_scaled(&r, s), &format!("forces × {s:e}"));
        assert!(
            n > 50,
            "only {n} feasible points: the test would test little"
        );
    }
}

/// Every position (frame, exits, anchors, centre of mass, workspace box) and the wrist
/// radii times `l`, μ and m_e times `l` too (moments are forces times lengths).
fn length_scaled(r: &Robot, l: f64) -> Robot {
    let mut v = vec![
        format!("frame.min={}", arr3((r.frame_min * l).into())),
        format!("frame.max={}", arr3((r.frame_max * l).into())),
        format!(
            "platform.center_of_mass={}",
            arr3((r.center_of_mass * l).into())
        ),
        format!("workspace.min={}", arr3((r.workspace.grid.min * l).into())),
        format!("workspace.max={}", arr3((r.workspace.grid.max * l).into())),
        format!("wrist.sphere_radius={:?}", r.wrist.sphere_radius * l),
        format!("wrist.omniwheel_radius={:?}", r.wrist.omniwheel_radius * l),
        format!("wrist.drum_radius={:?}", r.wrist.drum_radius * l),
        format!("wrist.moment_tolerance={:?}", r.wrist.moment_tolerance * l),
        format!(
            "wrist.external_moment={}",
            arr3((r.wrist.external_moment * l).into())
        ),
    ];
    for (j, x) in r.exits.iter().enumerate() {
        v.push(format!(
            "exit[{j}].position={}",
            arr3((x.position * l).into())
        ));
    }
    for (k, a) in r.anchors.iter().enumerate() {
        v.push(format!(
            "anchor[{k}].position={}",
            arr3((a.position * l).into())
        ));
    }
    r.with_overrides(&sets(&v)).unwrap()
}

#[test]
fn length_scaling_keeps_every_verdict() {
    let r = base();
    for l in [1e-2, 0.1, 0.3, 10.0, 1e2] {
        let n = same_verdicts(&r, &length_scaled(&r, l), &format!("lengths × {l:e}"));
        assert!(n > 50, "only {n} feasible points");
    }
}

/// (x, y, z) → (−y, x, z).
fn rot(v: [f64; 3]) -> [f64; 3] {
    [-v[1], v[0], v[2]]
}

/// The whole robot turned by 90° about the vertical: frame, exits, workspace box, anchors
/// (F1), centre of mass, the wheels' γ angles and m_e (F1). The boxes' x and y swap, and
/// so do the grid's divisions, so the grid is the turned grid.
fn rotated(r: &Robot) -> Robot {
    let bx = |lo: nalgebra::Vector3<f64>, hi: nalgebra::Vector3<f64>| {
        let (a, b) = (rot(lo.into()), rot(hi.into()));
        (
            [a[0].min(b[0]), a[1].min(b[1]), a[2]],
            [a[0].max(b[0]), a[1].max(b[1]), b[2]],
        )
    };
    let (fmin, fmax) = bx(r.frame_min, r.frame_max);
    let (wmin, wmax) = bx(r.workspace.grid.min, r.workspace.grid.max);
    let d = r.workspace.grid.divisions;
    let g = r.wrist.gamma.map(|x| x.to_degrees() + 90.0);
    let mut v = vec![
        format!("frame.min={}", arr3(fmin)),
        format!("frame.max={}", arr3(fmax)),
        format!("workspace.min={}", arr3(wmin)),
        format!("workspace.max={}", arr3(wmax)),
        format!("workspace.divisions=[{}, {}, {}]", d[1], d[0], d[2]),
        format!(
            "platform.center_of_mass={}",
            arr3(rot(r.center_of_mass.into()))
        ),
        format!("wrist.gamma_deg={}", arr3(g)),
        format!(
            "wrist.external_moment={}",
            arr3(rot(r.wrist.external_moment.into()))
        ),
    ];
    for (j, x) in r.exits.iter().enumerate() {
        v.push(format!(
            "exit[{j}].position={}",
            arr3(rot(x.position.into()))
        ));
    }
    for (k, a) in r.anchors.iter().enumerate() {
        v.push(format!(
            "anchor[{k}].position={}",
            arr3(rot(a.position.into()))
        ));
    }
    r.with_overrides(&sets(&v)).unwrap()
}

#[test]
fn rotation_about_the_vertical_keeps_the_counts() {
    let r = base();
    let t = rotated(&r);
    for mode in [Mode::Platform, Mode::Hybrid] {
        for algorithm in [cablespace::feasibility::DEFAULT_ALGORITHM, "reference"] {
            let a = verdicts(&r, mode, algorithm);
            let b = verdicts(&t, mode, algorithm);
            for (k, (x, y)) in a.iter().zip(&b).enumerate() {
                let (nx, ny) = (
                    x.iter().filter(|&&f| f).count(),
                    y.iter().filter(|&&f| f).count(),
                );
                assert_eq!(nx, ny, "{mode}, {algorithm}, arrangement {}", IDS[k]);
                if k == 0 {
                    assert!(nx > 10, "{nx}");
                }
            }
        }
    }
}

/// The sorted `n_feasible` column of a reduced search of the built-in robot with `extra`
/// overrides.
fn reduced_counts(dir: &std::path::Path, extra: &[String]) -> Vec<u32> {
    let mut args: Vec<String> = vec![
        "search".into(),
        "--quiet".into(),
        "--divisions".into(),
        "4".into(),
        "--set".into(),
        "cables.single_candidates=[\"R1\",\"R6\",\"R11\"]".into(),
        "--set".into(),
        "wrist.external_moment=[0.004, -0.003, 0.002]".into(),
        "--out".into(),
        dir.display().to_string(),
    ];
    for e in extra {
        args.push("--set".into());
        args.push(e.clone());
    }
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = cablespace(&a);
    assert!(o.status.success(), "{}", crate::stderr(&o));
    let text = read(dir.join("ranking.csv"));
    let mut v: Vec<u32> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(4).unwrap().parse().unwrap())
        .collect();
    v.sort_unstable();
    v
}

#[test]
fn relabelling_the_exits_keeps_the_multiset_of_counts() {
    let r = Robot::preset("ls2n-psw").unwrap();
    let perm = [3usize, 7, 0, 5, 1, 6, 2, 4];
    let mut v = Vec::new();
    for (j, &k) in perm.iter().enumerate() {
        v.push(format!("exit[{j}].name=\"{}\"", r.exits[k].name));
        v.push(format!(
            "exit[{j}].position={}",
            arr3(r.exits[k].position.into())
        ));
    }
    let tmp = tempfile::tempdir().unwrap();
    let a = reduced_counts(&tmp.path().join("a"), &[]);
    let b = reduced_counts(&tmp.path().join("b"), &v);
    assert_eq!(a.len(), 120_960);
    assert!(a.iter().any(|&n| n > 0));
    assert_eq!(a, b, "the multisets of N_S differ");
}

/// Equilibrium mode is homogeneous too: with forces times `s` or lengths times `l`, every
/// point keeps its verdict, and a feasible one its least tilt θ* (to 1e-9 rad) and its
/// orientation (the rotation vector has no unit; to 1e-6 rad: at a least tilt the minimum is
/// flat, so the argument is found less tightly than the value); its tensions scale with the
/// forces.
#[test]
fn equilibrium_mode_keeps_verdicts_and_tilts_under_scaling() {
    let r = base()
        .with_overrides(&sets(&["workspace.divisions=[4, 4, 4]".into()]))
        .unwrap();
    let solve = |robot: &Robot, id: u64| {
        let eval = Evaluator::new(robot, Mode::Equilibrium, &robot.workspace.grid, DEFAULT_TOL);
        let arr = robot.arrangement(id).unwrap();
        let mut solver = cablespace::equilibrium::solver_by_name("screen-sqp").unwrap();
        cablespace::search::workspace::tilt_workspace(&eval, &arr, solver.as_mut())
            .unwrap()
            .equilibria
    };
    let mut feasible = 0;
    for id in [1_207_608, 24_364] {
        let a = solve(&r, id);
        feasible += a.iter().flatten().count();
        for (what, b, force) in [
            ("forces × 1e3", solve(&force_scaled(&r, 1e3), id), 1e3),
            ("forces × 1e-3", solve(&force_scaled(&r, 1e-3), id), 1e-3),
            ("lengths × 10", solve(&length_scaled(&r, 10.0), id), 1.0),
            ("lengths × 0.01", solve(&length_scaled(&r, 0.01), id), 1.0),
        ] {
            for (i, (x, y)) in a.iter().zip(&b).enumerate() {
                match (x, y) {
                    (None, None) => {}
                    (Some(x), Some(y)) => {
                        assert!(
                            (x.tilt - y.tilt).abs() < 1e-9 && (x.phi - y.phi).norm() < 1e-6,
                            "{what}, arrangement {id}, point {i}: θ* {} at {:?} against {} at {:?}",
                            x.tilt,
                            x.phi,
                            y.tilt,
                            y.phi
                        );
                        let dt = (0..8)
                            .map(|k| (x.tensions[k] * force - y.tensions[k]).abs())
                            .fold(0.0, f64::max);
                        assert!(
                            dt < 1e-6 * force,
                            "{what}, {id}, point {i}: tensions by {dt:e}"
                        );
                    }
                    _ => panic!("{what}, arrangement {id}, point {i}: {x:?} against {y:?}"),
                }
            }
        }
    }
    assert!(
        feasible > 5,
        "only {feasible} feasible points: the test would test little"
    );
}
