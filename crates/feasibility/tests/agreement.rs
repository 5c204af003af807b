//! Agreement of every algorithm with `reference` on generated cases.

use cablespace_feasibility::testgen::agreement_run;
use cablespace_feasibility::{DEFAULT_TOL, by_name, registry};

#[test]
fn all_algorithms_agree_with_reference() {
    let rep = agreement_run(3000, 42, &[], DEFAULT_TOL).expect("run");
    println!("{rep}");
    assert!(rep.ok(), "{rep}");
    assert!(
        rep.reference_verdicts[0] > 100 && rep.reference_verdicts[1] > 100,
        "{rep}"
    );
}

#[test]
fn registry_and_unknown_names() {
    for a in registry() {
        assert_eq!(by_name(a.name).unwrap().name(), a.name);
    }
    let e = by_name("nope").err().unwrap();
    assert!(e.to_string().contains("seidel2-reuse"), "{e}");
}
