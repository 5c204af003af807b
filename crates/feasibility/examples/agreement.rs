//! `cargo run -p cablespace-feasibility --release --example agreement -- CASES SEED`
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let cases = a.get(1).and_then(|s| s.parse().ok()).unwrap_or(100_000);
    let seed = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let rep = cablespace_feasibility::testgen::agreement_run(
        cases,
        seed,
        &[],
        cablespace_feasibility::DEFAULT_TOL,
    )
    .expect("run");
    print!("{rep}");
    std::process::exit(if rep.ok() { 0 } else { 1 });
}
