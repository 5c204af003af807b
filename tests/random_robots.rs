//! Property tests on random robots within the supported ranges (README "Supported
//! ranges"): random frame size, exits, anchors, mass, tension bounds, μ and m_e; for each,
//! every fast algorithm agrees with the reference outside the boundary band, in both modes
//! ([`Referee::passed`]: no disagreement, error, invalid tensions or certificate).

use cablespace::feasibility::{DEFAULT_TOL, Referee};
use cablespace::model::{Mode, Override, Robot};
use cablespace::search::cases::{Generator, Rng};
use proptest::prelude::*;

/// The random robot: the built-in one's topology (roles, loops), everything else drawn.
fn random_robot(
    seed: u64,
    length: f64,
    mass: f64,
    tmax_over_weight: f64,
    tmin_frac: f64,
    mu_frac: f64,
) -> Robot {
    let base = Robot::preset("ls2n-psw").unwrap();
    let mut rng = Rng::new(seed);
    let a3 = |v: [f64; 3]| format!("[{:?}, {:?}, {:?}]", v[0], v[1], v[2]);
    let (hx, hy, h) = (2.0 * length, 1.75 * length, 4.0 * length);
    let plate = rng.range(0.03, 0.1) * length;
    let t_max = tmax_over_weight * mass * 9.81;
    let mut v = vec![
        format!("frame.min={}", a3([-hx, -hy, 0.0])),
        format!("frame.max={}", a3([hx, hy, h])),
        format!("workspace.min={}", a3([-hx, -hy, 0.0])),
        format!("workspace.max={}", a3([hx, hy, h])),
        "workspace.divisions=[4, 4, 4]".into(),
        format!("platform.mass={mass:?}"),
        format!(
            "platform.center_of_mass={}",
            a3([0.0, 0.0, -rng.range(0.0, 0.5) * plate])
        ),
        format!("cables.tension_max={t_max:?}"),
        format!("cables.tension_min={:?}", tmin_frac * t_max),
        format!("wrist.sphere_radius={:?}", 0.5 * plate),
        format!("wrist.omniwheel_radius={:?}", 0.15 * plate),
        format!("wrist.drum_radius={:?}", 0.1 * plate),
        format!("wrist.moment_tolerance={:?}", mu_frac * t_max * plate),
        format!(
            "wrist.external_moment={}",
            a3([
                rng.range(-0.1, 0.1) * mu_frac * t_max * plate,
                rng.range(-0.1, 0.1) * mu_frac * t_max * plate,
                0.0,
            ])
        ),
    ];
    for j in 0..base.exits.len() {
        v.push(format!(
            "exit[{j}].position={}",
            a3([
                rng.range(-hx, hx),
                rng.range(-hy, hy),
                rng.range(0.85, 1.0) * h,
            ])
        ));
    }
    for k in 0..base.anchors.len() {
        let r = rng.range(0.3, 1.0) * plate;
        let phi = rng.range(0.0, std::f64::consts::TAU);
        v.push(format!(
            "anchor[{k}].position={}",
            a3([r * phi.cos(), r * phi.sin(), rng.range(-0.25, 0.25) * plate])
        ));
    }
    let sets: Vec<Override> = v.iter().map(|s| s.parse().unwrap()).collect();
    base.with_overrides(&sets)
        .expect("a robot within the supported ranges")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn fast_algorithms_agree_with_the_reference_on_random_robots(
        seed in any::<u64>(),
        log_length in -1.5f64..2.0,
        log_mass in -3.0f64..3.0,
        log_ratio in -0.5f64..3.9,
        tmin_frac in 0.0f64..0.5,
        log_mu in -4.0f64..0.0,
    ) {
        let robot = random_robot(
            seed,
            10f64.powf(log_length),
            10f64.powf(log_mass),
            10f64.powf(log_ratio),
            tmin_frac,
            10f64.powf(log_mu),
        );
        for mode in [Mode::Platform, Mode::Hybrid] {
            let mut generator = Generator::new(&robot, &[mode], seed, DEFAULT_TOL);
            let mut referee = Referee::new(&[], DEFAULT_TOL).unwrap();
            for _ in 0..300 {
                referee.check(&generator.next_case());
            }
            let rep = referee.report();
            prop_assert!(rep.passed(), "{mode} mode: {rep}");
            prop_assert!(rep.reference_verdicts[2] * 2 < rep.cases, "{mode} mode: {rep}");
        }
    }
}

/// The edges of the supported ranges, against the reference: t_max at 10⁻³ and 10⁴ times
/// the weight, the narrowest tension box, the smallest and largest frames, the smallest
/// wrist radii, μ and m_e at their maximum.
#[test]
fn the_edges_of_the_supported_ranges_agree_with_the_reference() {
    use cablespace::model::robot::ranges::*;
    let base = Robot::preset("ls2n-psw").unwrap();
    let w = base.mass * base.gravity.norm();
    let d = (base.frame_max - base.frame_min).norm();
    let cases: Vec<(&str, Vec<String>)> = vec![
        (
            "t_max = 1e4 weight, t_min = 0",
            vec![
                format!(
                    "cables.tension_max={:?}",
                    TMAX_OVER_WEIGHT_MAX * w * 0.999_999
                ),
                "cables.tension_min=0.0".into(),
            ],
        ),
        (
            "t_max = 1e-3 weight",
            vec![
                format!(
                    "cables.tension_max={:?}",
                    TMAX_OVER_WEIGHT_MIN * w * 1.000_001
                ),
                "cables.tension_min=0.0".into(),
            ],
        ),
        (
            "narrowest tension box",
            vec![format!(
                "cables.tension_min={:?}",
                base.tension_max * (1.0 - TENSION_WIDTH_MIN * 1.000_001)
            )],
        ),
        (
            "smallest wrist radii",
            vec![
                format!("wrist.drum_radius={:?}", SMALL_OVER_D * d * 1.000_001),
                format!("wrist.omniwheel_radius={:?}", SMALL_OVER_D * d * 1.5),
            ],
        ),
        (
            "largest μ and m_e",
            vec![
                format!(
                    "wrist.moment_tolerance={:?}",
                    MOMENT_OVER_TMAX_D * base.tension_max * d * 0.999
                ),
                format!(
                    "wrist.external_moment=[{:?}, 0.0, 0.0]",
                    MOMENT_OVER_TMAX_D * base.tension_max * d * 0.999
                ),
            ],
        ),
    ];
    for (what, v) in cases {
        let sets: Vec<Override> = v.iter().map(|s| s.parse().unwrap()).collect();
        let robot = base.with_overrides(&sets).expect(what);
        check_edge(what, &robot);
    }
    // Smallest and largest frames: the whole robot scaled.
    for length in [
        FRAME_DIAGONAL_MIN / d * 1.001,
        FRAME_DIAGONAL_MAX / d * 0.999,
    ] {
        let robot = random_robot(3, length, 1.87, 30.0, 0.02, 0.01);
        check_edge(&format!("lengths × {length:e}"), &robot);
    }
    // Just outside: refused, naming the key.
    let t0: Override = "cables.tension_min=0.0".parse().unwrap();
    for (set, key) in [
        (
            format!("cables.tension_max={:?}", TMAX_OVER_WEIGHT_MAX * w * 1.01),
            "cables.tension_max",
        ),
        (
            format!("cables.tension_max={:?}", TMAX_OVER_WEIGHT_MIN * w * 0.99),
            "cables.tension_max",
        ),
        (
            format!("wrist.drum_radius={:?}", SMALL_OVER_D * d * 0.99),
            "wrist.drum_radius",
        ),
        (
            format!(
                "cables.tension_min={:?}",
                base.tension_max * (1.0 - TENSION_WIDTH_MIN * 0.99)
            ),
            "cables.tension_min",
        ),
    ] {
        let e = base
            .with_overrides(&[t0.clone(), set.parse().unwrap()])
            .expect_err(&set);
        assert_eq!(e.key, key, "{e}");
        assert!(e.to_string().contains("supported"), "{e}");
    }
}

fn check_edge(what: &str, robot: &Robot) {
    for mode in [Mode::Platform, Mode::Hybrid] {
        let mut generator = Generator::new(robot, &[mode], 17, DEFAULT_TOL);
        let mut referee = Referee::new(&[], DEFAULT_TOL).unwrap();
        for _ in 0..800 {
            referee.check(&generator.next_case());
        }
        let rep = referee.report();
        assert!(rep.passed(), "{what}, {mode} mode: {rep}");
        // Most cases are decided, not set aside as boundary: the edge is compared.
        for a in &rep.algorithms {
            assert!(
                a.boundary * 2 < rep.cases,
                "{what}, {mode} mode, {}: {rep}",
                a.name
            );
        }
        assert!(
            rep.reference_verdicts[2] * 2 < rep.cases,
            "{what}, {mode} mode: {rep}"
        );
    }
}
