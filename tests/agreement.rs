//! Agreement of every algorithm with `reference` on cases of the built-in robot (and of
//! variants of it) built by the model.

use cablespace::feasibility::{DEFAULT_TOL, Referee, by_name, registry};
use cablespace::model::{Mode, Robot};
use cablespace::search::cases::Generator;

fn robot() -> Robot {
    Robot::preset("ls2n-psw").unwrap()
}

const MODES: [Mode; 2] = [Mode::Platform, Mode::Hybrid];

#[test]
fn all_algorithms_agree_with_reference() {
    let mut generator = Generator::new(&robot(), &MODES, 42, DEFAULT_TOL);
    let mut referee = Referee::new(&[], DEFAULT_TOL).unwrap();
    for _ in 0..3000 {
        referee.check(&generator.next_case());
    }
    let rep = referee.report();
    println!("{rep}");
    assert!(rep.passed(), "{rep}");
    assert!(
        rep.reference_verdicts[0] > 50 && rep.reference_verdicts[1] > 100,
        "{rep}"
    );
    assert!(rep.kinds.iter().all(|&k| k > 20), "{rep}");
}

/// "Passed" means no disagreement, error, invalid tensions or invalid certificate, and a
/// reference verdict on every case; boundary cases are no failure.
#[test]
fn passed_counts_failures() {
    let mut a = cablespace::feasibility::AlgorithmReport::default();
    assert!(a.passed());
    for k in 0..4 {
        let mut b = a.clone();
        match k {
            0 => b.disagree = 1,
            1 => b.errors = 1,
            2 => b.invalid_tensions = 1,
            _ => b.invalid_certificates = 1,
        }
        assert!(!b.passed());
    }
    a.boundary = 10;
    assert!(a.passed(), "boundary cases are no failure");
    let rep = cablespace::feasibility::AgreementReport {
        reference_errors: 1,
        ..Default::default()
    };
    assert!(
        !rep.passed(),
        "a case without a reference verdict fails the run"
    );
}

#[test]
fn registry_and_unknown_names() {
    for a in registry() {
        assert_eq!(by_name(a.name).unwrap().name(), a.name);
        // The earlier names still work, and name the same algorithm.
        for alias in a.aliases {
            assert_eq!(by_name(alias).unwrap().name(), a.name);
            assert_eq!(cablespace::feasibility::canonical_name(alias), Some(a.name));
        }
    }
    for (old, new) in [
        ("seidel", "seidel-any"),
        ("seidel2", "seidel-2d"),
        ("seidel8", "seidel-2d-n8"),
        ("seidel2-reuse", "seidel-2d-n8-reuse"),
    ] {
        assert_eq!(by_name(old).unwrap().name(), new);
    }
    let e = by_name("nope").err().unwrap();
    assert!(
        e.to_string()
            .contains("seidel-2d-n8-reuse (or seidel2-reuse)"),
        "{e}"
    );
}

/// The specialised n = 8 path (`seidel-2d-n8`, and `seidel-2d-n8-reuse` with certificates and
/// warm starts) against the general path's margin (`seidel-any`, full pivoting + generic Seidel
/// LP in (z, s)) on many generated cases, near-boundary and degenerate ones included.
#[test]
fn n8_path_agrees_with_general_path() {
    let tol = DEFAULT_TOL;
    let mut generator = Generator::new(&robot(), &MODES, 7, tol);
    let mut general = by_name("seidel-any").unwrap();
    let mut algs = [
        by_name("seidel-2d-n8").unwrap(),
        by_name("seidel-2d-n8-reuse").unwrap(),
    ];
    let (mut checked, mut n8, mut feasible) = (0u64, 0u64, 0u64);
    for _ in 0..40_000 {
        let case = generator.next_case();
        let p = &case.problem;
        if case.starts_sequence {
            for a in algs.iter_mut() {
                a.reset();
            }
        }
        let s = general.margin(p).expect("general margin");
        assert!(!s.is_nan());
        let counts: Vec<bool> = algs
            .iter_mut()
            .map(|a| a.counts(p, tol).expect("counts"))
            .collect();
        // counts is the relaxed test: it must be true when s* ≥ 0 and false when s* ≤ −2 tol.
        let delta = tol * p.t_max;
        let zone = 1e-6 * s.abs() + 1e-8 * p.t_max;
        if s > -0.5 * delta + zone || s < -1.5 * delta - zone {
            checked += 1;
            for (a, c) in algs.iter().zip(&counts) {
                assert_eq!(*c, s > -delta, "{} at s* = {s:e}: {p:?}", a.name());
            }
        }
        n8 += (p.n == 8) as u64;
        feasible += (s > 0.0) as u64;
    }
    println!("checked {checked}, n = 8: {n8}, feasible {feasible}");
    assert!(checked > 30_000 && n8 > 20_000 && feasible > 1_000);
    for a in &algs {
        println!("{}: {:?}", a.name(), a.stats());
    }
}

#[test]
fn reused_certificates_never_change_an_answer() {
    // `counts_at` carries certificates between unrelated problems at the same slot; it must
    // answer exactly as `counts` without them, near the boundary too (the search's results
    // may not depend on which certificates it happened to hold).
    let mut gen_ = Generator::new(&robot(), &MODES, 77, DEFAULT_TOL);
    let mut with = by_name("seidel-2d-n8-reuse").unwrap();
    let mut without = by_name("seidel-2d-n8").unwrap();
    let mut disagreements = 0;
    for k in 0..40_000usize {
        let case = gen_.next_case();
        if case.starts_sequence {
            with.reset();
            without.reset();
        }
        let a = with.counts_at(&case.problem, DEFAULT_TOL, k % 97).unwrap();
        let b = without.counts(&case.problem, DEFAULT_TOL).unwrap();
        if a != b {
            disagreements += 1;
        }
    }
    assert_eq!(disagreements, 0);
    assert!(with.stats().slot_hits > 0, "{:?}", with.stats());
}

/// The column-separable form of a certificate (what the search's per-point pools check):
/// it holds wherever the algorithm's own certificate held, and whenever it holds for a
/// problem with other columns (one or two swapped for columns of other cases), that
/// problem is infeasible by the `seidel` margin — far from the boundary, never a boundary
/// point.
#[test]
fn split_certificates_are_sound_on_other_columns() {
    use cablespace::feasibility::SplitCert;
    use cablespace::search::cases::Rng;
    use cablespace_testkit::certified_cases;
    let tol = DEFAULT_TOL;
    let cases = certified_cases(&robot(), 11, tol, 20_000);
    let mut rng = Rng::new(5);
    let mut general = by_name("seidel-any").unwrap();
    let (mut tried, mut held) = (0u64, 0u64);
    for (p, c) in &cases {
        let split = SplitCert::new(c, p, tol).expect("finite certificate");
        assert!(
            split.holds(p),
            "the algorithm's certificate fails its split form"
        );
        for _ in 0..4 {
            let mut q = *p;
            for _ in 0..1 + rng.below(2) {
                let d = &cases[rng.below(cases.len())].0;
                q = q.with_column_of(d, rng.below(8), rng.below(8));
            }
            tried += 1;
            if split.holds(&q) {
                held += 1;
                let s = general.margin(&q).unwrap();
                assert!(
                    s < -tol * q.t_max,
                    "split certificate holds but the margin is {s}"
                );
            }
        }
    }
    println!(
        "{} certificates, {held} of {tried} modified problems certified",
        cases.len()
    );
    assert!(
        cases.len() > 1000 && held > 100,
        "{} {held} {tried}",
        cases.len()
    );
}

/// A robot whose exits all coincide: the plate cannot be balanced anywhere but where the
/// cables happen to line up with the weight, and most margins are −∞. Those cases are
/// decided (infeasible beyond any band) and compared, not set aside as boundary.
#[test]
fn infinite_margins_are_compared_not_set_aside() {
    let sets: Vec<cablespace::model::Override> = (0..8)
        .map(|j| format!("exit[{j}].position=[0.0,0.0,3.9]").parse().unwrap())
        .collect();
    let r = robot().with_overrides(&sets).unwrap();
    let mut generator = Generator::new(&r, &MODES, 5, DEFAULT_TOL);
    let mut referee = Referee::new(&[], DEFAULT_TOL).unwrap();
    for _ in 0..600 {
        referee.check(&generator.next_case());
    }
    let rep = referee.report();
    println!("{rep}");
    assert!(rep.passed(), "{rep}");
    assert!(rep.reference_verdicts[1] > 500, "{rep}");
    for a in &rep.algorithms {
        assert!(a.boundary * 10 < rep.cases, "{}: {rep}", a.name);
        assert!(a.agree > 500, "{}: {rep}", a.name);
    }
}
