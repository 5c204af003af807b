//! Plain data describing one arrangement to draw: the input of
//! [`SceneWriter::write_scene`](super::SceneWriter::write_scene).

use serde::{Deserialize, Serialize};

/// One cable arrangement in its robot, ready to be drawn.
///
/// Positions are in F0 (frame `world`) unless the field says F1 (frame `plate`), in
/// metres. All numbers must be finite, except grid margins, which may be ±∞ (not NaN).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// Lower corner of the robot's frame box (F0).
    pub frame_min: [f64; 3],
    /// Upper corner of the robot's frame box (F0).
    pub frame_max: [f64; 3],
    /// Exit points a_j: name and position (F0), in config order.
    pub exits: Vec<(String, [f64; 3])>,
    /// Position p of the plate origin P (F0).
    pub plate_position: [f64; 3],
    /// Orientation R of the plate as a unit quaternion `[x, y, z, w]`. It is normalised
    /// before writing; it must not be zero.
    pub plate_orientation: [f64; 4],
    /// Anchor candidates b_k (F1), in config order.
    pub anchors: Vec<Anchor>,
    /// The cables of the arrangement, in cable order (docs/model.md §6).
    pub cables: Vec<Cable>,
    /// Workspace grid points with their feasibility and margin s*.
    pub grid: Vec<GridPoint>,
    /// A one-line caption, e.g. `"rank 1 · id 12345 · R_S 0.43"`.
    pub label: String,
}

impl Default for Scene {
    /// An empty scene: unit frame box, plate at the origin with identity orientation.
    fn default() -> Self {
        Scene {
            frame_min: [0.0; 3],
            frame_max: [1.0; 3],
            exits: Vec::new(),
            plate_position: [0.0; 3],
            plate_orientation: [0.0, 0.0, 0.0, 1.0],
            anchors: Vec::new(),
            cables: Vec::new(),
            grid: Vec::new(),
            label: String::new(),
        }
    }
}

/// An anchor candidate on the plate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Anchor {
    /// Name from the config, e.g. `"R6"`.
    pub name: String,
    /// Position b_k in the plate frame F1.
    pub position_f1: [f64; 3],
    /// `"single"` or `"loop"`; any other value is drawn like `"single"`.
    pub role: String,
    /// Whether a cable of the arrangement is attached here (drawn highlighted).
    pub used: bool,
}

/// A cable of the arrangement, drawn as a segment from its exit to its anchor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cable {
    /// Cable name, e.g. `"loop1a"` or `"single2"`.
    pub name: String,
    /// Name of the exit point a_e(i).
    pub exit_name: String,
    /// Name of the anchor point b_k(i); its role (from [`Scene::anchors`]) picks the
    /// colour.
    pub anchor_name: String,
    /// Exit point in F0.
    pub exit_world: [f64; 3],
    /// Anchor point in F0 (p + R b).
    pub anchor_world: [f64; 3],
}

/// One workspace grid point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridPoint {
    /// Position of the plate origin (F0).
    pub position: [f64; 3],
    /// Whether the pose is statically feasible.
    pub feasible: bool,
    /// Margin s* (newtons); colours feasible points.
    pub margin: f64,
}
