//! Wrench-feasibility tests (docs/model.md §5).
//!
//! A [`Problem`] is one pose: find tensions `t` with `W_TP t = w`, `t_min ≤ t ≤ t_max` and,
//! in hybrid mode, `|W_SW t + m_e|_k ≤ μ` (the wrist band). Every algorithm implements
//! [`Feasibility`]; [`registry`] lists them by name.
//!
//! The margin s* (docs/model.md §5) is the largest `s` such that some `t` satisfies the
//! equalities with `t_min + s ≤ t_i ≤ t_max − s` and `|(W_SW t + m_e)_k| ≤ μ − s·r_d`.
//!
//! Algorithms (each name says what it does; the earlier names in brackets are still
//! accepted):
//! - `reference`: the clarabel interior-point LP of the margin (slow, the referee);
//! - `seidel-any` (`seidel`): Gaussian elimination with full pivoting to `t_B = x − Y z`,
//!   then an exact Seidel LP in the `r = n − rank` free tensions (any `r ≤` [`seidel::MAXD`]);
//! - `seidel-2d` (`seidel2`): the same with a dedicated 2-D LP for `r = 2` (the default
//!   robot);
//! - `seidel-2d-n8` (`seidel8`): for `n = 8` cables with rank 6, the fixed-size path of
//!   `fast8` (static-basis Gauss–Jordan with row pivoting, 2-D Seidel LP naming the
//!   contradictory half-planes, verified feasible points); anything else goes to `seidel-2d`;
//! - `seidel-2d-n8-reuse` (`seidel2-reuse`, [`DEFAULT_ALGORITHM`]): `seidel-2d-n8` plus
//!   reuse within an arrangement: after an infeasible point the last [`Certificate`]s
//!   (Farkas, derived from the ≤ 3 contradictory half-planes and verified) are checked
//!   before any factorisation, and the previous feasible point's free tensions start the LP;
//!   it exposes the certificate behind each infeasible answer
//!   ([`Feasibility::last_certificate`]), which the search pools per grid point and checks
//!   column by column ([`SplitCert`]).
//!
//! Redundancy above [`seidel::MAXD`] (margin: `MAXD − 1`) goes to `reference` (counted as
//! a fallback).
//!
//! Units and tolerance: every algorithm solves a problem in its [`Units`] (powers of two
//! near t_max and the moment arms, [`Problem::units`], [`Problem::in_units`]), and every
//! `tol` is a fraction of t_max ([`DEFAULT_TOL`]), so the answers are scale-free.
//!
//! Files, one concept each:
//! - `problem.rs`: [`Problem`], [`Band`], [`Verdict`], [`Units`], errors;
//! - `algorithm.rs`: the [`Feasibility`] trait, [`Outcome`], [`Stats`];
//! - `registry.rs`: name (or alias) → constructor ([`registry`], [`by_name`],
//!   [`canonical_name`], [`DEFAULT_ALGORITHM`]);
//! - `certificate.rs`: [`Certificate`], the Farkas inequality and its check;
//! - `validate.rs`: [`check_problem`], [`check_problem_fast`], [`check_tensions`];
//! - `reference.rs`: [`Reference`] (clarabel, with its retries);
//! - `elim.rs`, `seidel.rs`: elimination with full pivoting and the d-dimensional Seidel LP;
//! - `fast.rs`: [`FastSeidel`], the family `seidel-any`, `seidel-2d`, `seidel-2d-n8`,
//!   `seidel-2d-n8-reuse`;
//! - `fast8.rs`: the n = 8 kernel (static-basis elimination, 2-D LP naming its
//!   contradictory rows, certificate from them, verification);
//! - `split.rs`: [`SplitCert`], certificates checked column by column (the search's pools);
//! - `agreement.rs`: [`Referee`] and the one definition of "passed".
//!
//! The hot path of the search: `cablespace_search::search` → `Evaluator::evaluate_block`
//! (`block.rs` of that crate: per-point pools of [`SplitCert`]s decide most tests) →
//! [`Feasibility::counts_at`] of [`FastSeidel`] (`fast.rs`: `counts_at` → `in_units`, a
//! no-op for the search's problems, which are built in units → `counts_at_u` → `counts8`:
//! slot and recent certificates by `fast8::cert_valid8`, then `fast8::eliminate_static`,
//! `build_rows`, `seidel2_ids`, `verify8` or `certificate8`).

// `!(x <= y)` is used on purpose throughout: it is true for NaN, which must fail checks.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod agreement;
mod algorithm;
mod certificate;
mod elim;
mod fast;
mod fast8;
mod problem;
mod reference;
mod registry;
pub mod seidel;
mod split;
mod validate;

pub use agreement::*;
pub use algorithm::*;
pub use certificate::Certificate;
pub use fast::{FastSeidel, Variant};
pub use problem::*;
pub use reference::Reference;
pub use registry::*;
pub use split::SplitCert;
pub use validate::{check_problem, check_problem_fast, check_tensions};
