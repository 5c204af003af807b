//! Test support of cablespace, kept out of the libraries (`publish = false`): what only the
//! tests need, built from the model's problems ([`cablespace_search::cases`], which the
//! benches and `cablespace bench agreement` also draw from).

use cablespace_feasibility::{CaseKind, Certificate, FastSeidel, Feasibility, Problem, Variant};
use cablespace_model::{Mode, Robot};
use cablespace_search::cases::Generator;

/// The infeasible walk and near-boundary cases among `cases` generated for `robot` (both
/// modes, SI units, `robot` must have 8 cables), each with the certificate
/// `seidel-2d-n8-reuse` answered with ([`Feasibility::last_certificate`]).
pub fn certified_cases(
    robot: &Robot,
    seed: u64,
    tol: f64,
    cases: usize,
) -> Vec<(Problem, Certificate)> {
    let mut generator = Generator::new(robot, &[Mode::Platform, Mode::Hybrid], seed, tol);
    generator.si = Some(true);
    let mut fast = FastSeidel::new(Variant::R2Reuse);
    let mut out = Vec::new();
    for _ in 0..cases {
        let case = generator.next_case();
        if case.starts_sequence {
            fast.reset();
        }
        let p = case.problem;
        if p.n != 8 || case.kind == CaseKind::Degenerate {
            continue;
        }
        if fast.counts(&p, tol) == Ok(false)
            && let Some(c) = fast.last_certificate()
        {
            out.push((p, c));
        }
    }
    out
}
