//! Trajectories (docs/model.md §10): a path of the plate with sphere rotations, the winch
//! commands it needs (inverse kinematics with loop circulation), and the pose the plate
//! settles to when the winches follow those commands computed for a level plate — the
//! parasitic inclination the paper measures.
//!
//! - [`file`](mod@file): trajectory files (TOML), built-ins after the paper's §6, fifth-order segments;
//! - [`settle`]: the rest pose under locked effective lengths (descent of the potential
//!   along the free motion, bisection of its stationary point, stability);
//! - [`run`](mod@run): a trajectory sampled at a rate, commands and settled poses;
//! - [`distribution`]: tensions with the plate held level (max-margin LP, min-norm QP).
#![deny(missing_docs)]
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod distribution;
pub mod file;
pub mod run;
pub mod settle;

pub use file::{BUILTINS, MAX_SAMPLES, Trajectory};
pub use run::{Row, run, wheel_angles, winch_lengths};
pub use settle::{Settled, Settler, Status};
