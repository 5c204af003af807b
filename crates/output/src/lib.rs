//! Output files of cablespace.
//!
//! - [`atomic`]: files replaced atomically (temporary file, fsync, rename), so an
//!   interrupted run never leaves a truncated output.
//! - [`csv`]: number formatting that round-trips and never prints NaN, and the workspace
//!   CSV (`x,y,z,feasible,margin`).
//! - [`mod@mcap`]: a Foxglove 3-D scene writer (MCAP with JSON messages) showing an
//!   arrangement's frame, exits, plate, anchors, cables and workspace, plus readers for
//!   tests.
//!
//! This crate depends on no other cablespace crate: callers convert their model into the
//! plain data types here ([`mcap::Scene`], rows of `([f64; 3], bool, f64)`).

#![deny(missing_docs)]

pub mod atomic;
pub mod csv;
mod error;
pub mod mcap;

pub use error::OutputError;
