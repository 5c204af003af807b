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
//! - `seidel2-reuse` ([`DEFAULT_ALGORITHM`]): `seidel2` plus reuse of the previous point's
//!   feasible basis/centre and Farkas certificate.

mod algo;
mod elim;
mod fast;
mod problem;
mod reference;
pub mod seidel;
pub mod testgen;

pub use algo::*;
pub use fast::{FastSeidel, Variant};
pub use problem::*;
pub use reference::Reference;
