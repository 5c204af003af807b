//! Equilibrium mode (docs/model.md §9): the plate of a robot whose wrist turns freely tilts
//! until it balances. This crate finds, at a position p, the least tilt θ*(p) over the
//! admissible equilibrium orientations (tensions within bounds, stable pose).
//!
//! Reading order:
//! - [`setup`]: what one arrangement fixes — the strand differences d, the bounds of the
//!   effective tensions, the force and length scales;
//! - [`pose`]: the plate at (p, φ) — effective columns M, wrench w′, g = det[M | w′], the
//!   effective tensions and the free motion;
//! - [`verify`]: an equilibrium checked (residual, bounds, stability curvature);
//! - [`region`]: n_eff ≥ 6, where the plate balances on a region of orientations;
//! - [`screen`]: the sound linear screen that rejects positions without any admissible
//!   orientation within θ_max;
//! - [`regular`]: cells of orientations where [M | w′] is nonsingular throughout (no
//!   equilibrium at all), which the screen rejects too;
//! - [`scan`]: the global scan of the tilt ball along rays (the reference, and the fast
//!   solver's fallback);
//! - [`sqp`]: the local SQP solver;
//! - [`solver`]: [`ReferenceSolver`] and [`FastSolver`] behind [`TiltSolver`];
//! - [`agreement`]: the fast solver against the reference, with the boundary band.
#![deny(missing_docs)]
// `!(x <= y)` is used on purpose: it is true for NaN, which must fail the checks.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod agreement;
pub mod pose;
pub mod region;
pub mod regular;
pub mod scan;
pub mod screen;
pub mod setup;
pub mod solver;
pub mod sqp;
#[cfg(test)]
mod test_support;
pub mod verify;

pub use pose::{Pose, exp_so3, log_so3, orthonormalize};
pub use screen::Screen;
pub use setup::{Setup, TILT_MAX_SUPPORTED_DEG};
pub use solver::{
    DEEP_BUDGET, DEEP_DEPTH, DEFAULT_SOLVER, FastSolver, ReferenceSolver, SOLVERS, SolverStats,
    TiltSolver, prove_deep, prove_deep_within, solver_by_name,
};
pub use verify::{Equilibrium, examine};

/// An error of equilibrium mode: never a verdict.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EquilibriumError {
    /// The robot is outside what the mode supports.
    #[error("{0}")]
    Unsupported(String),
    /// The screen's LP failed.
    #[error("equilibrium screen: {0}")]
    Screen(cablespace_feasibility::FeasibilityError),
    /// No solver of that name.
    #[error("{0}")]
    UnknownSolver(String),
}
