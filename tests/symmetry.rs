//! The symmetry reduction: groups found (and refused) as the robot allows, and the same
//! files with and without it — in every mode, with shards, `--top` and resume.

use crate::{cablespace, read, stderr};
use std::path::{Path, PathBuf};

/// The hexagonal robot with the wrist's three-fold symmetry (group D3, order 6).
fn d3() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples/robots/d3-hexagon.toml")
        .display()
        .to_string()
}

fn run(dir: &Path, args: &[&str]) -> std::process::Output {
    let mut v = vec!["search", "--out", dir.to_str().unwrap()];
    v.extend_from_slice(args);
    let o = cablespace(&v);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    o
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&read(dir.join("summary.json"))).unwrap()
}

/// Runs `args` with and without the reduction; asserts byte-identical `ranking.csv` and
/// `best_workspace.csv` and the group order; returns the two directories.
fn same_with_and_without(tmp: &Path, name: &str, args: &[&str], order: u64) -> (PathBuf, PathBuf) {
    let (a, b) = (
        tmp.join(format!("{name}-sym")),
        tmp.join(format!("{name}-all")),
    );
    let o = run(&a, args);
    let mut no = args.to_vec();
    no.push("--no-symmetry");
    run(&b, &no);
    for f in ["ranking.csv", "best_workspace.csv"] {
        assert_eq!(
            read(a.join(f)),
            read(b.join(f)),
            "{name}: {f} differs with and without symmetry"
        );
    }
    let (sa, sb) = (summary(&a), summary(&b));
    assert_eq!(sa["symmetry"]["order"], order, "{name}");
    assert_eq!(sa["symmetry"]["used"], order > 1, "{name}");
    assert_eq!(sb["symmetry"]["used"], false, "{name}");
    assert_eq!(
        sa["counts"]["evaluated"], sb["counts"]["evaluated"],
        "{name}"
    );
    assert_eq!(sa["histogram"], sb["histogram"], "{name}");
    if order > 1 {
        // Fewer arrangements evaluated, at least 1/order of them.
        let reps = sa["symmetry"]["representatives"].as_u64().unwrap();
        let all = sa["counts"]["arrangements_total"].as_u64().unwrap();
        assert!(reps < all && reps * order >= all, "{name}: {reps} of {all}");
        assert!(
            sa["tests"].as_u64().unwrap() < sb["tests"].as_u64().unwrap(),
            "{name}"
        );
        assert!(
            stderr(&o).contains(&format!("symmetry: order {order} (")),
            "{name}: {}",
            stderr(&o)
        );
    }
    // A ranking with some spread, or the comparison says little.
    let ranking = read(a.join("ranking.csv"));
    let ns: std::collections::BTreeSet<&str> = ranking
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(4))
        .collect();
    assert!(ns.len() >= 2, "{name}: every arrangement has N_S {ns:?}");
    (a, b)
}

/// The reduced candidates R1, R6, R11 in a box symmetric about x = 0.
const REDUCED: &[&str] = crate::SMALL;

#[test]
fn built_in_robot_same_files_with_and_without_its_mirror() {
    let tmp = tempfile::tempdir().unwrap();
    for mode in ["platform", "hybrid"] {
        let mut args = REDUCED.to_vec();
        args.extend(["--mode", mode, "--divisions", "1"]);
        let (a, _) = same_with_and_without(tmp.path(), mode, &args, 2);
        let s = summary(&a);
        let m = &s["symmetry"]["elements"][1];
        assert_eq!(m["kind"], "reflection");
        assert_eq!(m["exits"]["A1"], "A4");
        assert_eq!(m["exits"]["A6"], "A7");
        assert_eq!(m["anchors"]["R6"], "R11");
        assert_eq!(m["anchors"]["R1"], "R1");
        assert_eq!(m["loops"][1], "L2 -> L3 (strands swapped)");
    }
    // Equilibrium mode on a small problem: the singles R6, R11 (a mirror pair), all 40,320
    // arrangements, on a line of the mirror plane where 1,067 of them balance the plate.
    let args = [
        "--mode",
        "equilibrium",
        "--set",
        "cables.single_candidates=[\"R6\",\"R11\"]",
        "--set",
        "workspace.min=[0.0,-0.875,1.0]",
        "--set",
        "workspace.max=[0.0,-0.875,2.0]",
        "--divisions",
        "0,0,1",
    ];
    let (a, _) = same_with_and_without(tmp.path(), "equilibrium", &args, 2);
    let ranking = read(a.join("ranking.csv"));
    assert!(ranking.starts_with("rank,id,singles,exits,n_feasible,ratio,mean_tilt_deg\n"));
    assert_eq!(ranking.lines().count(), 40_321);
}

#[test]
fn hexagonal_robot_same_files_with_and_without_its_group_in_every_mode() {
    let tmp = tempfile::tempdir().unwrap();
    let c = d3();
    // Platform and equilibrium: D3 (order 6) on the vertical line through the centre;
    // hybrid: the band box leaves the mirror x → −x only.
    // (Equilibrium mode: the solver's equivariance under all six elements is tested point
    // by point below; a full search of this robot in that mode takes minutes.)
    for (mode, order, div) in [("platform", 6, "0,0,4"), ("hybrid", 2, "0,0,4")] {
        let args = ["--config", &c, "--mode", mode, "--divisions", div];
        same_with_and_without(tmp.path(), mode, &args, order);
    }
    // A square grid keeps the mirror only.
    let args = [
        "--config",
        &c,
        "--set",
        "workspace.min=[-1.0,-1.0,1.5]",
        "--set",
        "workspace.max=[1.0,1.0,2.5]",
        "--divisions",
        "2,2,1",
    ];
    same_with_and_without(tmp.path(), "square", &args, 2);
}

/// Whether some refused candidate of `symmetry` names `what`.
fn refused(symmetry: &serde_json::Value, what: &str) -> bool {
    symmetry["refused"]
        .as_array()
        .unwrap()
        .iter()
        .any(|r| r.as_str().unwrap().contains(what))
}

#[test]
fn groups_are_refused_when_the_robot_breaks_them() {
    let tmp = tempfile::tempdir().unwrap();
    let base = [
        "--set",
        "cables.single_candidates=[\"R1\",\"R6\",\"R11\"]",
        "--divisions",
        "0",
        "--mode",
        "hybrid",
    ];
    let order = |name: &str, extra: &[&str]| {
        let d = tmp.path().join(name);
        let mut v = vec!["search", "--out", d.to_str().unwrap()];
        v.extend_from_slice(&base);
        v.extend_from_slice(extra);
        let o = cablespace(&v);
        assert!(o.status.success(), "{}", stderr(&o));
        (summary(&d)["symmetry"].clone(), stderr(&o))
    };
    // The single grid point (the box's min corner) is off the mirror plane...
    let (s, e) = order("corner", &[]);
    assert_eq!(s["order"], 1);
    assert!(e.contains("symmetry: none found (order 1)"), "{e}");
    assert!(refused(&s, "grid"), "{}", s["refused"]);
    // ...a point on it keeps the mirror...
    let on = [
        "--set",
        "workspace.min=[0.0,0.0,2.0]",
        "--set",
        "workspace.max=[0.0,0.0,2.0]",
    ];
    let (s, e) = order("on", &on);
    assert_eq!(s["order"], 2);
    assert!(e.contains("symmetry: order 2 (reflection"), "{e}");
    // ...which an exit moved by 1 mm breaks...
    let mut moved = on.to_vec();
    moved.extend(["--set", "exit[0].position=[1.701,1.75,3.9]"]);
    let (s, _) = order("moved", &moved);
    assert_eq!(s["order"], 1);
    // (The candidates come from the exits: the moved one matches no exit at its radius
    // about the exits' new centroid.)
    // ...and so does a wrist whose drive angle breaks the mirror (β ≠ 0).
    let mut beta = on.to_vec();
    beta.extend(["--set", "wrist.beta_deg=10"]);
    let (s, _) = order("beta", &beta);
    assert_eq!(s["order"], 1);
    assert!(refused(&s, "wheel"), "{}", s["refused"]);
}

#[test]
fn shards_top_k_and_resume_keep_their_guarantees_with_symmetry() {
    let tmp = tempfile::tempdir().unwrap();
    let mut args = REDUCED.to_vec();
    args.extend(["--mode", "hybrid", "--divisions", "2"]);
    let all = tmp.path().join("all");
    let mut no = args.clone();
    no.push("--no-symmetry");
    run(&all, &no);
    // Shards with the reduction merge into the unreduced run's files.
    let mut dirs = Vec::new();
    for i in 0..3 {
        let d = tmp.path().join(format!("shard{i}"));
        let mut a = args.clone();
        let s = format!("{i}/3");
        a.extend(["--shard", s.as_str()]);
        run(&d, &a);
        dirs.push(d);
    }
    let merged = tmp.path().join("merged");
    let mut m = vec!["merge", merged.to_str().unwrap()];
    m.extend(dirs.iter().map(|d| d.to_str().unwrap()));
    let o = cablespace(&m);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["ranking.csv", "best_workspace.csv"] {
        assert_eq!(read(all.join(f)), read(merged.join(f)), "merged {f}");
    }
    let s = summary(&merged);
    assert_eq!(s["counts"]["arrangements_in_shard"], 120_960);
    assert_eq!(s["counts"]["evaluated"], 120_960);
    // A shard of an unreduced search does not merge with reduced ones.
    let other = tmp.path().join("other0");
    let mut a = no.clone();
    a.extend(["--shard", "0/3"]);
    run(&other, &a);
    let o = cablespace(&[
        "merge",
        tmp.path().join("mixed").to_str().unwrap(),
        other.to_str().unwrap(),
        dirs[1].to_str().unwrap(),
        dirs[2].to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("another search"), "{}", stderr(&o));
    // --top K with the reduction is the head of the full ranking (orbit members count
    // once each in the threshold).
    let top = tmp.path().join("top");
    let mut a = args.clone();
    a.extend(["--top", "25"]);
    run(&top, &a);
    let full = read(all.join("ranking.csv"));
    let head: Vec<&str> = full.lines().take(26).collect();
    assert_eq!(
        read(top.join("ranking.csv")).lines().collect::<Vec<_>>(),
        head
    );
    // Interrupted and resumed: the same files.
    let part = tmp.path().join("part");
    let mut a = args.clone();
    a.extend(["--threads", "1", "--stop-after-chunks", "5"]);
    let mut v = vec!["search", "--quiet", "--out", part.to_str().unwrap()];
    v.extend_from_slice(&a);
    let o = cablespace(&v);
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let mut a = args.clone();
    a.push("--resume");
    run(&part, &a);
    for f in ["ranking.csv", "best_workspace.csv"] {
        assert_eq!(read(all.join(f)), read(part.join(f)), "resumed {f}");
    }
}

#[test]
fn a_mirrored_arrangement_has_the_mirrored_workspace() {
    use cablespace::model::{Mode, Robot, Symmetry};
    let robot = Robot::preset("ls2n-psw").unwrap();
    let sym = Symmetry::detect(&robot, Mode::Hybrid, &robot.workspace.grid);
    assert_eq!(sym.order(), 2);
    let tmp = tempfile::tempdir().unwrap();
    // The best arrangement of the full search (its own mirror image) and some others.
    assert_eq!(sym.map_id(1, 1_207_608), 1_207_608);
    for id in [1_207_608u64, 1_255_837, 12_345, 700_001] {
        let image = sym.map_id(1, id);
        assert!(id == 1_207_608 || image != id);
        let ws = |id: u64| {
            let p = tmp.path().join(format!("{id}.csv"));
            let o = cablespace(&[
                "workspace",
                &id.to_string(),
                "--format",
                "csv",
                "--out",
                p.to_str().unwrap(),
            ]);
            assert!(o.status.success(), "{}", stderr(&o));
            read(p)
                .lines()
                .skip(1)
                .map(|l| {
                    let f: Vec<&str> = l.split(',').collect();
                    (
                        f[3].to_string(),
                        f[4].parse::<f64>().unwrap_or(f64::NEG_INFINITY),
                    )
                })
                .collect::<Vec<_>>()
        };
        let (a, b) = (ws(id), ws(image));
        assert_eq!(a.len(), b.len());
        let mut feasible = 0;
        for (k, (f, m)) in a.iter().enumerate() {
            let (g, n) = &b[sym.map_point(1, k)];
            assert_eq!(f, g, "arrangement {id} point {k} vs {image}");
            assert!(
                (m - n).abs() <= 1e-9 * 50.0 || (m.is_infinite() && n.is_infinite()),
                "{id} point {k}: margin {m} vs {n}"
            );
            feasible += usize::from(f == "1");
        }
        assert!(id != 1_207_608 || feasible == 137);
    }
}

/// The tilt solver is equivariant: at the mirrored point, the mirrored arrangement has the
/// same verdict and least tilt, at the mirrored orientation — which is what makes the
/// reduced equilibrium search equal to the full one.
#[test]
fn the_tilt_solver_answers_a_mapped_problem_with_the_mapped_answer() {
    use cablespace::feasibility::DEFAULT_TOL;
    use cablespace::model::{Grid, Mode, Robot, Symmetry};
    use cablespace::search::{Evaluator, workspace::tilt_workspace};
    use nalgebra::Vector3;
    let builtin = Robot::preset("ls2n-psw").unwrap();
    let hex = Robot::from_toml(&read(d3())).unwrap();
    let nine = Robot::from_toml_with(
        &format!(
            "{}\n[[exit]]\nname = \"A9\"\nposition = [0.0, 1.75, 3.9]\n",
            cablespace::model::preset_text("ls2n-psw").unwrap()
        ),
        &["cables.singles=3".parse().unwrap()],
    )
    .unwrap();
    let cases = [
        (
            builtin,
            Grid::new(
                Vector3::new(-0.4, -1.05, 2.0),
                Vector3::new(0.4, 0.35, 3.6),
                [2, 2, 2],
            )
            .unwrap(),
            6usize,
        ),
        (hex.clone(), hex.workspace.grid.clone(), 3),
        // A ninth exit on the mirror plane and three singles: n_eff = 6, the region solver.
        (
            nine.clone(),
            Grid::new(nine.workspace.grid.min, nine.workspace.grid.max, [4, 4, 4]).unwrap(),
            6,
        ),
    ];
    let mut compared = (0usize, 0usize);
    for (robot, grid, n_ids) in cases {
        let feasible_before = compared.1;
        let sym = Symmetry::detect(&robot, Mode::Equilibrium, &grid);
        assert!(sym.order() > 1, "{}", robot.name);
        let eval = Evaluator::new(&robot, Mode::Equilibrium, &grid, DEFAULT_TOL);
        let mut solver = cablespace::equilibrium::solver_by_name("screen-sqp").unwrap();
        let total = sym.numbering.count();
        for k in 0..n_ids as u64 {
            let id = (k * 7_919_993 + 12_345) % total;
            let a =
                tilt_workspace(&eval, &robot.arrangement(id).unwrap(), solver.as_mut()).unwrap();
            for g in 1..sym.order() {
                let image = sym.map_id(g, id);
                let b = tilt_workspace(&eval, &robot.arrangement(image).unwrap(), solver.as_mut())
                    .unwrap();
                for p in 0..grid.len() {
                    let q = sym.map_point(g, p);
                    let what =
                        format!("{} arrangement {id} → {image}, point {p} → {q}", robot.name);
                    assert_eq!(a.feasible[p], b.feasible[q], "{what}");
                    compared.0 += 1;
                    if let (Some(x), Some(y)) = (&a.equilibria[p], &b.equilibria[q]) {
                        compared.1 += 1;
                        assert!(
                            (x.tilt - y.tilt).abs() < 1e-9,
                            "{what}: {} vs {}",
                            x.tilt,
                            y.tilt
                        );
                        let mapped = sym.elements[g].map_rotation_vector(&x.phi);
                        assert!(
                            (mapped - y.phi).norm() < 1e-6,
                            "{what}: {mapped} vs {}",
                            y.phi
                        );
                    }
                }
            }
        }
        assert!(
            compared.1 > feasible_before,
            "{}: no feasible point compared",
            robot.name
        );
    }
    assert!(
        compared.1 >= 5,
        "too few feasible points compared: {compared:?}"
    );
}
