//! cablespace: exact, fast search of cable arrangements for a cable-driven parallel robot
//! with a parallel spherical wrist. This crate re-exports the engine's crates:
//!
//! - [`model`]: the TOML config, the kinetostatic model (W_TP, w_g, W_SW), arrangements, grid;
//! - [`feasibility`]: the wrench-feasibility algorithms (clarabel reference, exact Seidel LPs);
//! - [`equilibrium`]: the plate's least admissible tilt (equilibrium mode), its solvers;
//! - [`search`]: workspaces, the parallel ranked search, checkpoints, shards;
//! - [`output`]: atomic CSV/JSON files and Foxglove MCAP scenes;
//! - [`cpu`]: the instruction-set levels the hot paths are compiled for.
#![deny(missing_docs)]

pub use cablespace_cpu as cpu;
pub use cablespace_equilibrium as equilibrium;
pub use cablespace_feasibility as feasibility;
pub use cablespace_model as model;
pub use cablespace_output as output;
pub use cablespace_search as search;
