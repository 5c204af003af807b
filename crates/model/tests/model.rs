//! Tests of the config, the kinetostatic model and the arrangement numbering.

use cablespace_model::config::Override;
use cablespace_model::{Arrangements, Mode, Robot, Role, preset_text};
use nalgebra::{Matrix3, Rotation3, Vector3};
use proptest::prelude::*;

fn default_robot() -> Robot {
    Robot::preset("ls2n-psw").expect("built-in robot is valid")
}

fn set(s: &str) -> Override {
    s.parse().unwrap()
}

fn err_of(text: &str, sets: &[&str]) -> cablespace_model::ConfigError {
    let o: Vec<Override> = sets.iter().map(|s| set(s)).collect();
    Robot::from_toml_with(text, &o).expect_err("config must be refused")
}

fn default_text() -> &'static str {
    preset_text("ls2n-psw").unwrap()
}

// ---------------------------------------------------------------- config

#[test]
fn default_robot_loads() {
    let r = default_robot();
    assert_eq!(r.exits.len(), 8);
    assert_eq!(r.anchors.len(), 15);
    assert_eq!(r.cable_count(), 8);
    assert_eq!(r.single_candidates.len(), 9);
    assert_eq!(r.workspace.mode, Mode::Hybrid);
    assert_eq!(r.workspace.grid.len(), 1331);
    assert_eq!(r.workspace.grid.min, r.frame_min);
}

/// The built-in robot is the one docs/model.md §8 and the README describe: names, roles,
/// loops, physics and the default grid; and its reduced preset differs only by its name and
/// the single candidates.
#[test]
fn default_robot_is_the_documented_one() {
    let r = default_robot();
    let names = |v: Vec<&str>| v.into_iter().map(String::from).collect::<Vec<_>>();
    assert_eq!(
        r.exits.iter().map(|e| e.name.clone()).collect::<Vec<_>>(),
        names(vec!["A1", "A2", "A3", "A4", "A5", "A6", "A7", "A8"])
    );
    assert_eq!(r.exits[0].position, Vector3::new(1.70, 1.75, 3.90));
    assert!(r.exits.iter().all(|e| e.position.z == 3.90));
    let with_role = |role| {
        r.anchors
            .iter()
            .filter(|a| a.role == role)
            .map(|a| a.name.clone())
            .collect::<Vec<_>>()
    };
    // The paper's S_CL and S_SC (section 5).
    assert_eq!(
        with_role(Role::Loop),
        names(vec!["R3", "R4", "R8", "R9", "R13", "R14"])
    );
    assert_eq!(
        with_role(Role::Single),
        names(vec![
            "R1", "R2", "R5", "R6", "R7", "R10", "R11", "R12", "R15"
        ])
    );
    let loop_names: Vec<[&str; 2]> = r
        .loops
        .iter()
        .map(|[a, b]| [r.anchors[*a].name.as_str(), r.anchors[*b].name.as_str()])
        .collect();
    assert_eq!(loop_names, [["R3", "R4"], ["R8", "R9"], ["R13", "R14"]]);
    assert_eq!(r.single_candidates.len(), 9);
    assert_eq!((r.singles, r.mass), (2, 1.87));
    assert_eq!((r.tension_min, r.tension_max), (1.0, 50.0));
    assert_eq!(r.gravity, Vector3::new(0.0, 0.0, -9.81));
    let w = &r.wrist;
    assert_eq!(
        (w.sphere_radius, w.omniwheel_radius, w.drum_radius),
        (0.10, 0.03, 0.02)
    );
    assert_eq!((w.moment_tolerance, w.beta), (0.1, 0.0));
    assert!((w.alpha.tan() - 0.5f64.sqrt()).abs() < 1e-6, "isotropic α");
    assert_eq!(w.external_moment, Vector3::zeros());
    assert_eq!(r.workspace.grid.divisions, [10, 10, 10]);
    assert_eq!(r.rotation, Matrix3::identity());
    assert_eq!(r.arrangements().count(), 1_451_520);

    let reduced = preset_text("ls2n-psw-reduced").unwrap();
    let expected = default_text()
        .replace("name = \"ls2n-psw\"", "name = \"ls2n-psw-reduced\"")
        .replace(
            "# single_candidates = [\"R1\", \"R6\", \"R11\"]   #",
            "single_candidates = [\"R1\", \"R6\", \"R11\"]     #",
        );
    assert_eq!(reduced, expected);
    assert_eq!(
        Robot::preset("ls2n-psw-reduced")
            .unwrap()
            .arrangements()
            .count(),
        120_960
    );
}

#[test]
fn unknown_key_is_named_with_line() {
    let text = default_text().replace("mass = 1.87", "mass = 1.87\nmas = 2.0");
    let e = err_of(&text, &[]);
    assert_eq!(e.key, "platform.mas");
    assert!(e.message.contains("unknown"), "{e}");
    let line = text.lines().position(|l| l.starts_with("mas =")).unwrap() + 1;
    assert_eq!(e.line, Some(line), "{e}");
}

#[test]
fn missing_key_is_named() {
    let text = default_text().replace("drum_radius = 0.02", "");
    let e = err_of(&text, &[]);
    assert_eq!(e.key, "wrist.drum_radius", "{e}");
    assert!(e.message.contains("missing"), "{e}");
}

#[test]
fn wrong_type_is_named_with_line() {
    let e = err_of(default_text(), &["cables.tension_max=\"fifty\""]);
    assert_eq!(e.key, "cables.tension_max", "{e}");
    assert!(e.line.is_some(), "{e}");
}

#[test]
fn non_finite_numbers_are_refused() {
    for (k, v) in [
        ("platform.mass", "nan"),
        ("cables.tension_max", "inf"),
        ("wrist.moment_tolerance", "nan"),
    ] {
        let e = err_of(default_text(), &[&format!("{k}={v}")]);
        assert_eq!(e.key, k, "{e}");
        assert!(e.message.contains("finite"), "{e}");
    }
    let e = err_of(default_text(), &["gravity=[0.0, nan, -9.81]"]);
    assert_eq!(e.key, "gravity");
}

#[test]
fn duplicate_and_unknown_names() {
    let e = err_of(default_text(), &["exit[3].name=\"A1\""]);
    assert_eq!(e.key, "exit[3].name", "{e}");
    assert!(e.message.contains("duplicate"), "{e}");
    let e = err_of(default_text(), &["anchor[1].name=\"R1\""]);
    assert_eq!(e.key, "anchor[1].name", "{e}");
    let e = err_of(default_text(), &["loop[1].strands=[\"R8\", \"R99\"]"]);
    assert_eq!(e.key, "loop[1].strands", "{e}");
    assert!(e.message.contains("R99"), "{e}");
    let e = err_of(
        default_text(),
        &["cables.single_candidates=[\"R1\", \"Q7\"]"],
    );
    assert_eq!(e.key, "cables.single_candidates");
    assert!(e.message.contains("Q7"));
}

#[test]
fn loop_strand_must_be_a_loop_anchor() {
    let e = err_of(default_text(), &["loop[0].strands=[\"R1\", \"R4\"]"]);
    assert_eq!(e.key, "loop[0].strands", "{e}");
    assert!(e.message.contains("single"), "{e}");
}

#[test]
fn fewer_exits_than_cables() {
    let e = err_of(default_text(), &["cables.singles=3"]);
    assert_eq!(e.key, "exit", "{e}");
    assert!(e.message.contains("9 cables"), "{e}");
}

#[test]
fn tension_bounds() {
    let e = err_of(default_text(), &["cables.tension_min=-1.0"]);
    assert_eq!(e.key, "cables.tension_min");
    let e = err_of(default_text(), &["cables.tension_min=50.0"]);
    assert_eq!(e.key, "cables.tension_max");
    let line = default_text()
        .lines()
        .position(|l| l.starts_with("tension_max"))
        .unwrap()
        + 1;
    assert_eq!(e.line, Some(line));
}

#[test]
fn negative_mu() {
    let e = err_of(default_text(), &["wrist.moment_tolerance=-0.1"]);
    assert_eq!(e.key, "wrist.moment_tolerance");
    assert!(e.message.contains("μ"));
}

#[test]
fn singular_wrist_matrix() {
    // α = 0: every normal is the z axis, n_i × v_i lie in the plane: A is singular.
    let e = err_of(default_text(), &["wrist.alpha_deg=0.0"]);
    assert_eq!(e.key, "wrist.alpha_deg", "{e}");
    assert!(e.message.contains("singular"), "{e}");
    // Three equal gammas: rank 1.
    let e = err_of(default_text(), &["wrist.gamma_deg=[90.0, 90.0, 90.0]"]);
    assert!(e.message.contains("singular"), "{e}");
    // A radius far out of range is refused as such, not as a singular A (A's rows scale
    // with the radius, and its determinant underflowed).
    for r in ["1e-300", "1e300"] {
        let e = err_of(default_text(), &[&format!("wrist.sphere_radius={r}")]);
        assert_eq!(e.key, "wrist.sphere_radius", "{e}");
        assert!(e.message.contains("supported range"), "{e}");
    }
}

#[test]
fn syntax_errors_have_a_line() {
    let text = default_text().replace("mass = 1.87", "mass = = 1.87");
    let e = err_of(&text, &[]);
    assert!(e.line.is_some(), "{e}");
    assert!(e.message.contains("syntax"), "{e}");
}

#[test]
fn negative_divisions_are_refused() {
    let e = err_of(default_text(), &["workspace.divisions=[10, -1, 10]"]);
    assert!(e.key.starts_with("workspace.divisions"), "{e}");
}

#[test]
fn unknown_mode_is_refused() {
    let e = err_of(default_text(), &["workspace.mode=\"magic\""]);
    assert_eq!(e.key, "workspace.mode", "{e}");
}

#[test]
fn set_overrides_apply_before_validation() {
    let r = Robot::from_toml_with(
        default_text(),
        &[
            set("cables.single_candidates=[\"R1\",\"R6\",\"R11\"]"),
            set("wrist.moment_tolerance=0.05"),
            set("workspace.mode=\"platform\""),
            set("exit[0].position=[1.0, 1.0, 3.0]"),
            set("workspace.divisions.2=4"),
        ],
    )
    .unwrap();
    assert_eq!(r.single_candidates.len(), 3);
    assert_eq!(r.wrist.moment_tolerance, 0.05);
    assert_eq!(r.workspace.mode, Mode::Platform);
    assert_eq!(r.exits[0].position, Vector3::new(1.0, 1.0, 3.0));
    assert_eq!(r.workspace.grid.divisions, [10, 10, 4]);
    // The resolved text round-trips.
    let again = Robot::from_toml(&r.toml).unwrap();
    assert_eq!(again.single_candidates, r.single_candidates);
}

#[test]
fn bad_set_syntax() {
    assert!("novalue".parse::<Override>().is_err());
    let e = err_of(default_text(), &["workspace.mode=platform"]);
    assert_eq!(e.key, "workspace.mode");
    assert!(e.message.contains("TOML"), "{e}");
    let e = err_of(default_text(), &["nosuch.key=1"]);
    assert_eq!(e.key, "nosuch.key");
    let e = err_of(default_text(), &["exit[99].name=\"X\""]);
    assert!(e.message.contains("out of range"), "{e}");
}

// ---------------------------------------------------------------- model

#[test]
fn wrist_is_isotropic_for_the_default_robot() {
    let r = default_robot();
    let a = r.wrist.a();
    let ata = a.transpose() * a;
    let rs2 = r.wrist.sphere_radius.powi(2);
    let expected = Matrix3::identity() * rs2;
    assert!((ata - expected).norm() < 1e-5 * rs2, "AᵀA = {ata}");
}

#[test]
fn ata_matches_closed_form_for_any_alpha() {
    let r = Robot::from_toml_with(default_text(), &[set("wrist.alpha_deg=50.0")]).unwrap();
    let a = r.wrist.a();
    let ata = a.transpose() * a;
    let (s, c) = r.wrist.alpha.sin_cos();
    let rs2 = r.wrist.sphere_radius.powi(2);
    let expected =
        Matrix3::from_diagonal(&Vector3::new(1.5 * c * c, 1.5 * c * c, 3.0 * s * s)) * rs2;
    assert!((ata - expected).norm() < 1e-12, "{ata} vs {expected}");
}

#[test]
fn wrench_columns_are_unit_force_and_lever_moment() {
    let r = default_robot();
    let p = Vector3::new(0.3, -0.4, 1.2);
    for e in 0..r.exits.len() {
        for k in 0..r.anchors.len() {
            let col = r.cable_column(e, k, &p).unwrap();
            let u = Vector3::new(col[0], col[1], col[2]);
            assert!((u.norm() - 1.0).abs() < 1e-12);
            let m = Vector3::new(col[3], col[4], col[5]);
            let rb = r.rotation * r.anchors[k].position;
            assert!((m - rb.cross(&u)).norm() < 1e-12);
        }
    }
}

#[test]
fn one_column_by_hand() {
    // Exit A1 = (1.70, 1.75, 3.90), anchor R1 = (0, 0.2, 0.05), p = (0, 0, 2), R = I:
    // l = (1.70, 1.55, 1.85), |l| = sqrt(2.89 + 2.4025 + 3.4225) = sqrt(8.715).
    let r = default_robot();
    let col = r.cable_column(0, 0, &Vector3::new(0.0, 0.0, 2.0)).unwrap();
    let len = 8.715f64.sqrt();
    let u = [1.70 / len, 1.55 / len, 1.85 / len];
    // b × u with b = (0, 0.2, 0.05): (0.2 u_z − 0.05 u_y, 0.05 u_x − 0 u_z, 0 u_y − 0.2 u_x)
    let m = [0.2 * u[2] - 0.05 * u[1], 0.05 * u[0], -0.2 * u[0]];
    let expected = [u[0], u[1], u[2], m[0], m[1], m[2]];
    for i in 0..6 {
        assert!(
            (col[i] - expected[i]).abs() < 1e-12,
            "row {i}: {} vs {}",
            col[i],
            expected[i]
        );
    }
    // Numerically: u = (0.5758577…, 0.5250467…, 0.6266687…).
    assert!((col[0] - 0.575_857_7).abs() < 1e-6);
}

#[test]
fn gravity_wrench() {
    let r = default_robot();
    let w = r.gravity_wrench();
    assert!((w[2] + 1.87 * 9.81).abs() < 1e-12);
    // c = (0, 0, -0.05) is on the gravity line: no moment.
    assert!(w.fixed_rows::<3>(3).norm() < 1e-12);
    let r = Robot::from_toml_with(
        default_text(),
        &[set("platform.center_of_mass=[0.1, 0.0, 0.0]")],
    )
    .unwrap();
    let w = r.gravity_wrench();
    // (0.1, 0, 0) × (0, 0, −m g) = (0, 0.1 m g, 0).
    assert!((w[4] - 0.1 * 1.87 * 9.81).abs() < 1e-12);
}

#[test]
fn jacobian_matches_finite_difference_of_contact_velocities() {
    let r = Robot::from_toml_with(
        default_text(),
        &[set("wrist.beta_deg=12.0"), set("wrist.alpha_deg=40.0")],
    )
    .unwrap();
    let w = &r.wrist;
    let j = w.j().unwrap();
    let phidot = Vector3::new(0.7, -1.3, 0.4);
    let omega = j * phidot;
    // Turn the sphere by ω dt; the material point at contact i moves by Δx; the wheel
    // turns by v_i·Δx / r_o. This must equal φ̇_i dt.
    let dt = 1e-6;
    let rot = Rotation3::from_scaled_axis(omega * dt);
    for i in 0..3 {
        let x = w.normal(i) * w.sphere_radius;
        let dx = rot * x - x;
        let dphi = w.drive(i).dot(&dx) / w.omniwheel_radius;
        assert!(
            (dphi / dt - phidot[i]).abs() < 1e-6,
            "wheel {i}: {} vs {}",
            dphi / dt,
            phidot[i]
        );
    }
}

#[test]
fn wrist_columns_follow_virtual_work() {
    // W_SW = R (Aᵀ/r_o) W_c: the moment on the sphere is J⁻ᵀ τ.
    let r = Robot::from_toml_with(
        default_text(),
        &[set("platform.orientation_zyx_deg=[30.0, 10.0, -5.0]")],
    )
    .unwrap();
    let t = [3.0, 1.0, 7.0, 2.0, 4.0, 4.5, 9.0, 8.0];
    let mut m = Vector3::zeros();
    for (i, ti) in t.iter().enumerate() {
        m += r.wrist_column(i) * *ti;
    }
    let wc = r.loop_torque_matrix();
    let tau = &wc * nalgebra::DVector::from_row_slice(&t);
    let tau = Vector3::new(tau[0], tau[1], tau[2]);
    let jinv_t = r.wrist.j().unwrap().try_inverse().unwrap().transpose();
    let expected = r.rotation * (jinv_t * tau);
    assert!((m - expected).norm() < 1e-12);
    // Singles produce no moment on the sphere.
    assert_eq!(r.wrist_column(6), Vector3::zeros());
    // τ_1 = r_d (t_1a − t_1b).
    assert!((tau[0] - 0.02 * 2.0).abs() < 1e-15);
}

#[test]
fn zero_length_cable_has_no_column() {
    let r = default_robot();
    // Put P so that anchor R1 sits exactly on exit A1.
    let p = r.exits[0].position - r.rotation * r.anchors[0].position;
    assert!(r.cable_column(0, 0, &p).is_none());
    assert!(r.cable_column(1, 0, &p).is_some());
}

#[test]
fn rotation_is_zyx() {
    let r = cablespace_model::rotation_zyx_deg([90.0, 0.0, 0.0]);
    let x = r * Vector3::x();
    assert!((x - Vector3::y()).norm() < 1e-12);
    let r = cablespace_model::rotation_zyx_deg([0.0, 90.0, 0.0]);
    assert!((r * Vector3::x() + Vector3::z()).norm() < 1e-12);
    let r = cablespace_model::rotation_zyx_deg([0.0, 0.0, 90.0]);
    assert!((r * Vector3::y() - Vector3::z()).norm() < 1e-12);
}

// ---------------------------------------------------------------- grid

#[test]
fn grid_order_and_ends() {
    let r = default_robot();
    let g = &r.workspace.grid;
    assert_eq!(g.point(0), g.min);
    assert_eq!(g.point(g.len() - 1), g.max);
    assert_eq!(g.point(1).x, -1.6);
    assert!((g.point(11).y - (-1.75 + 0.35)).abs() < 1e-12);
    assert!((g.point(121).z - 0.4).abs() < 1e-12);
    let slice = cablespace_model::Grid::new(g.min, g.max, [4, 0, 2]).unwrap();
    assert_eq!(slice.len(), 15);
    assert!(slice.points().all(|p| p.y == g.min.y));
    assert_eq!(cablespace_model::parse_divisions("5").unwrap(), [5, 5, 5]);
    assert_eq!(
        cablespace_model::parse_divisions("4,0,2").unwrap(),
        [4, 0, 2]
    );
    assert!(cablespace_model::parse_divisions("-1").is_err());
    assert!(cablespace_model::parse_divisions("1,2").is_err());
    assert!(cablespace_model::parse_divisions("a,b,c").is_err());
}

// ---------------------------------------------------------------- arrangements

#[test]
fn arrangement_counts() {
    assert_eq!(default_robot().arrangements().count(), 1_451_520);
    let reduced = Robot::preset("ls2n-psw-reduced").unwrap();
    assert_eq!(reduced.arrangements().count(), 120_960);
    // General n_e ≥ n_c: 10 exits, 8 cables: C(10,8) · 36 · 8!.
    let a = Arrangements::from_counts(10, 8, 9, 2);
    assert_eq!(a.count(), 45 * 36 * 40_320);
}

#[test]
fn arrangement_zero_and_last() {
    let r = default_robot();
    let a = r.arrangement(0).unwrap();
    assert_eq!(a.exits, (0..8).collect::<Vec<_>>());
    let names: Vec<&str> = a
        .anchors
        .iter()
        .map(|&k| r.anchors[k].name.as_str())
        .collect();
    assert_eq!(names, ["R3", "R4", "R8", "R9", "R13", "R14", "R1", "R2"]);
    let last = r.arrangement(1_451_519).unwrap();
    assert_eq!(last.exits, (0..8).rev().collect::<Vec<_>>());
    let names: Vec<&str> = last.anchors[6..]
        .iter()
        .map(|&k| r.anchors[k].name.as_str())
        .collect();
    assert_eq!(names, ["R12", "R15"]);
    assert!(r.arrangement(1_451_520).is_err());
}

proptest! {
    #[test]
    fn id_round_trip(ne in 1usize..10, extra in 0usize..3, cand in 0usize..8, k in 0usize..4, seed in any::<u64>()) {
        let nc = ne.saturating_sub(extra).max(1);
        let k = k.min(cand);
        let a = Arrangements::from_counts(ne, nc, cand, k);
        prop_assume!(a.count() > 0);
        let id = seed % a.count();
        let (s, q) = a.decode(id).unwrap();
        prop_assert_eq!(s.len(), k);
        prop_assert_eq!(q.len(), nc);
        prop_assert!(s.windows(2).all(|w| w[0] < w[1]));
        let mut sorted = q.clone();
        sorted.sort();
        sorted.dedup();
        prop_assert_eq!(sorted.len(), nc);
        prop_assert_eq!(a.encode(&s, &q), Some(id));
    }

    #[test]
    fn default_ids_round_trip(id in 0u64..1_451_520) {
        let a = Arrangements::from_counts(8, 8, 9, 2);
        let (s, q) = a.decode(id).unwrap();
        prop_assert_eq!(a.encode(&s, &q), Some(id));
    }
}
