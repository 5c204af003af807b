//! Wrench-feasibility tests (MODEL.md §5).
//!
//! A [`Problem`] is one pose: find tensions `t` with `W_TP t = w`, `t_min ≤ t ≤ t_max` and,
//! in hybrid mode, `|W_SW t + m_e|_k ≤ μ` (the wrist band). Every algorithm implements
//! [`Feasibility`]; [`registry`] lists them by name.
//!
//! The margin s* (MODEL.md §5) is the largest `s` such that some `t` satisfies the
//! equalities with `t_min + s ≤ t_i ≤ t_max − s` and `|(W_SW t + m_e)_k| ≤ μ − s·r_d`.
//!
//! Algorithms:
//! - `reference`: the clarabel interior-point LP of the margin (slow, the referee);
//! - `seidel`: Gaussian elimination with full pivoting to `t_B = x − Y z`, then an exact
//!   Seidel LP in the `r = n − rank` free tensions (any `r ≤` [`seidel::MAXD`]);
//! - `seidel2`: the same with a dedicated 2-D LP for `r = 2` (the default robot);
//! - `seidel8`: for `n = 8` with rank 6, the specialised fixed-size path of `fast8`
//!   (static-basis Gauss–Jordan with row pivoting, 2-D Seidel LP naming the contradictory
//!   half-planes, verified feasible points); anything else goes to `seidel2`;
//! - `seidel2-reuse` ([`DEFAULT_ALGORITHM`]): `seidel8` plus reuse within an arrangement:
//!   after an infeasible point the last [`Certificate`]s (Farkas, derived from the ≤ 3
//!   contradictory half-planes and verified) are checked before any factorisation, and the
//!   previous feasible point's free tensions start the LP; it exposes the certificate
//!   behind each infeasible answer ([`Feasibility::last_certificate`]), which the search
//!   pools per grid point and checks column by column ([`SplitCert`]).
//!
//! Redundancy above [`seidel::MAXD`] (margin: `MAXD − 1`) goes to `reference` (counted as
//! a fallback).

// `!(x <= y)` is used on purpose throughout: it is true for NaN, which must fail checks.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod agreement;
mod algo;
mod elim;
mod fast;
mod fast8;
mod problem;
mod reference;
pub mod seidel;
mod split;

pub use agreement::*;
pub use algo::*;
pub use fast::{FastSeidel, Variant};
pub use problem::*;
pub use reference::Reference;
pub use split::SplitCert;
