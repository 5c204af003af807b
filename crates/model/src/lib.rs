//! The robot model of cablespace (docs/model.md): the TOML config and its validation, the
//! kinetostatics of the top plate and the parallel spherical wrist, the arrangement
//! numbering and the workspace grid.
#![deny(missing_docs)]

pub mod arrangement;
pub mod config;
pub mod grid;
pub mod rng;
pub mod robot;
pub mod symmetry;

pub use arrangement::{Arrangement, Arrangements};
pub use config::{ConfigError, Mode, Override, Role};
pub use grid::{Grid, parse_divisions};
pub use robot::{
    Anchor, DEFAULT_PRESET, DEFAULT_TILT_MAX_DEG, Exit, PRESETS, Robot, Wrist, preset_text,
    rotation_zyx_deg,
};
pub use symmetry::Symmetry;
