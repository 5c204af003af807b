//! Wrench-feasibility tests (MODEL.md §5).
//!
//! A [`Problem`] is one pose: find tensions `t` with `W_TP t = w`, `t_min ≤ t ≤ t_max` and,
//! in hybrid mode, `|W_SW t + m_e|_k ≤ μ` (the wrist band). Every algorithm implements
//! [`Feasibility`]; [`registry`] lists them by name.

mod problem;
pub use problem::*;
