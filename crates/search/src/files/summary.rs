//! `summary.json`, typed: [`Summary`] serialises to the file and reads it back.
//!
//! The file lists its keys in alphabetical order at every level (they were written from a
//! JSON map first): [`Summary::to_json`] keeps that order whatever the order of the fields
//! here. Fields added later should be `Option` with `#[serde(default)]` (written as `null`
//! when absent, as `equilibrium_this_run` is) or also `skip_serializing_if =
//! "Option::is_none"` (left out when absent), so that the summaries of older runs still read.

use cablespace_model::Mode;
use serde::{Deserialize, Serialize};

/// The contents of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// `cablespace VERSION`.
    pub tool: String,
    /// The run's identity.
    pub run: RunInfo,
    /// Robot name.
    pub robot: String,
    /// The resolved config, TOML.
    pub config_toml: String,
    /// Mode.
    pub mode: Mode,
    /// The grid.
    pub grid: GridInfo,
    /// Algorithm name.
    pub algorithm: String,
    /// Boundary tolerance (a fraction of t_max).
    pub boundary_tolerance: f64,
    /// The same in newtons (tol·t_max).
    pub boundary_tolerance_n: f64,
    /// `--top`.
    pub top: Option<usize>,
    /// Arrangement counts.
    pub counts: Counts,
    /// Wall time (s): of the run, summed over the runs a resumed search took.
    pub wall_time_s: f64,
    /// How `wall_time_s` was obtained, when it is not one run's (a merge: the sum over the
    /// shards).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_time_note: Option<String>,
    /// Worker threads of the last run.
    pub threads: usize,
    /// Feasibility tests made.
    pub tests: u64,
    /// `tests / wall_time_s` (0 without time).
    pub tests_per_second: f64,
    /// What pruning (`--top`) saved.
    pub pruning: Pruning,
    /// Algorithm and certificate-pool counters of the last run.
    pub certificates_this_run: Certificates,
    /// Tilt-solver counters of the last run in equilibrium mode (`null` in the others).
    #[serde(default)]
    pub equilibrium_this_run: Option<EquilibriumCounters>,
    /// The R_S histogram of the evaluated arrangements.
    pub histogram: Histogram,
    /// The best arrangement, if any was ranked.
    pub best: Option<Best>,
    /// The robot's symmetry group for this mode and grid, and whether the search evaluated
    /// its orbits once each.
    #[serde(default)]
    pub symmetry: Option<SymmetryInfo>,
}

/// `symmetry`: the group found (order 1 when none is) and what each element maps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SymmetryInfo {
    /// Order of the group (1: identity only).
    pub order: usize,
    /// Whether the search evaluated one arrangement per orbit (false with `--no-symmetry`
    /// or order 1).
    pub used: bool,
    /// Orbit representatives in this shard's chunks (the arrangements evaluated or pruned;
    /// the others took their representative's result).
    pub representatives: u64,
    /// The elements, identity first.
    pub elements: Vec<ElementInfo>,
    /// Candidates that failed a check, with the first reason.
    pub refused: Vec<String>,
}

/// One element of `symmetry.elements`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ElementInfo {
    /// `identity`, `rotation` or `reflection`.
    pub kind: String,
    /// What it is, in words.
    pub name: String,
    /// Rotation angle about the vertical axis (degrees), for a rotation.
    pub angle_deg: Option<f64>,
    /// The mirror plane's normal (F0), for a reflection.
    pub normal: Option<[f64; 3]>,
    /// The axis' point (the exits' centroid, F0).
    pub centre: [f64; 3],
    /// Exit name ↦ exit name.
    pub exits: std::collections::BTreeMap<String, String>,
    /// Anchor name ↦ anchor name.
    pub anchors: std::collections::BTreeMap<String, String>,
    /// Loop i ↦ loop j, e.g. `L2 -> L3 (strands swapped)`.
    pub loops: Vec<String>,
}

impl SymmetryInfo {
    /// The report of `sym` for `robot`; `used` and `representatives` as the search had them.
    pub fn new(
        robot: &cablespace_model::Robot,
        sym: &cablespace_model::Symmetry,
        used: bool,
        representatives: u64,
    ) -> SymmetryInfo {
        use cablespace_model::symmetry::Kind;
        let elements = sym
            .elements
            .iter()
            .map(|e| ElementInfo {
                kind: match e.kind {
                    Kind::Identity => "identity",
                    Kind::Rotation { .. } => "rotation",
                    Kind::Reflection { .. } => "reflection",
                }
                .into(),
                name: e.name(),
                angle_deg: match e.kind {
                    Kind::Rotation { deg } => Some(deg),
                    _ => None,
                },
                normal: match e.kind {
                    Kind::Reflection { normal } => Some(normal),
                    _ => None,
                },
                centre: e.centre.into(),
                exits: e
                    .exits
                    .iter()
                    .enumerate()
                    .map(|(j, &k)| (robot.exits[j].name.clone(), robot.exits[k].name.clone()))
                    .collect(),
                anchors: e
                    .anchors
                    .iter()
                    .enumerate()
                    .map(|(j, &k)| (robot.anchors[j].name.clone(), robot.anchors[k].name.clone()))
                    .collect(),
                loops: e
                    .loops
                    .iter()
                    .enumerate()
                    .map(|(i, &(j, swapped))| {
                        format!(
                            "L{} -> L{}{}",
                            i + 1,
                            j + 1,
                            if swapped { " (strands swapped)" } else { "" }
                        )
                    })
                    .collect(),
            })
            .collect();
        SymmetryInfo {
            order: sym.order(),
            used,
            representatives,
            elements,
            refused: sym.refused.clone(),
        }
    }
}

/// `run`: what guards `--resume` and `merge`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// SHA-256 of the run key, hex.
    pub hash: String,
    /// The shard, `I/N` (`0/1` for a whole search or a merge).
    pub shard: String,
    /// The shard directories of a merge.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub merged_from: Option<Vec<String>>,
}

/// `grid`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridInfo {
    /// Box minimum (F0).
    pub min: [f64; 3],
    /// Box maximum (F0).
    pub max: [f64; 3],
    /// Divisions n_x, n_y, n_z.
    pub divisions: [u32; 3],
    /// Number of points.
    pub points: usize,
}

/// `counts`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Counts {
    /// N_CL.
    pub arrangements_total: u64,
    /// Arrangements of this shard.
    pub arrangements_in_shard: u64,
    /// Arrangements evaluated to the end.
    pub evaluated: u64,
    /// Arrangements stopped by `--top` pruning.
    pub pruned: u64,
    /// Rows of `ranking.csv`.
    pub ranked: u64,
}

/// `pruning`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pruning {
    /// Arrangements × points.
    pub tests_without_pruning: u64,
    /// Tests made.
    pub tests_made: u64,
    /// `tests_without_pruning − tests_made`.
    pub tests_saved: u64,
    /// `tests_saved / tests_without_pruning`.
    pub fraction_saved: f64,
}

/// `certificates_this_run`: the counters of `Stats` and `BlockStats`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Certificates {
    /// Tests that reached the algorithm.
    pub tests: u64,
    /// Decided feasible by a warm start.
    pub feasible_hits: u64,
    /// Decided infeasible by a recent certificate.
    pub infeasible_hits: u64,
    /// Decided infeasible by a certificate of the same slot.
    pub slot_hits: u64,
    /// Full solves.
    pub full_solves: u64,
    /// Fallbacks to the reference.
    pub fallbacks: u64,
    /// Tests decided by a pooled certificate.
    pub pool_hits: u64,
    /// Certificates added to a pool.
    pub pool_inserts: u64,
    /// Relaxed root LPs attempted (a block at a point, see `cablespace_search::root_lp`).
    #[serde(default)]
    pub root_lps: u64,
    /// Of those, the ones whose certificate then decided the whole block at its point.
    #[serde(default)]
    pub root_lp_proofs: u64,
}

/// `equilibrium_this_run`: the counters of the tilt solver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EquilibriumCounters {
    /// θ_max (degrees).
    pub tilt_max_deg: f64,
    /// Points solved.
    pub points: u64,
    /// Points the sound screen proved infeasible.
    pub screened: u64,
    /// Points the local solver settled as feasible.
    pub settled_by_local_solver: u64,
    /// Points that needed the global scan.
    pub global_scans: u64,
    /// Of those, the points answered infeasible on the scan's word alone: no proof
    /// excluded them and the scan found no admissible orientation. Every other infeasible
    /// answer is proved (the screen, its branch and bound, the regularity test, or the
    /// deeper branch and bound of `screen-sqp-proof`).
    #[serde(default)]
    pub infeasible_unproved: u64,
    /// Points the deeper branch and bound proved infeasible where the solver's own proofs
    /// and SQP did not settle them (`--algorithm screen-sqp-proof`; 0 otherwise): not in
    /// `infeasible_unproved`, and (5 effective cables) not scanned.
    #[serde(default)]
    pub infeasible_proved_deep: u64,
    /// Evaluations of the pose.
    pub pose_evaluations: u64,
    /// Cells screened: the ball and the cubes of the branch and bound, over all points (a
    /// cube the regularity test proves builds no LP).
    #[serde(default)]
    pub screen_cells: u64,
    /// Of those, the ones a pooled Farkas certificate rejected without solving the LP.
    #[serde(default)]
    pub screen_cells_certified: u64,
    /// Cells proved to hold no equilibrium at all ([M | w′] nonsingular throughout the
    /// cell): of those above, and the scans' undecided cubes.
    #[serde(default)]
    pub screen_cells_regular: u64,
}

/// `histogram`: R_S in 20 bins of width 0.05.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    /// 0.05.
    pub bin_width: f64,
    /// `[lo, hi]` of each bin.
    pub bins: Vec<[f64; 2]>,
    /// Arrangements per bin.
    pub counts: Vec<u64>,
    /// What the histogram covers.
    pub note: String,
}

/// `best`: the first row of the ranking.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Best {
    /// Arrangement id.
    pub id: u64,
    /// Single anchors' names.
    pub singles: Vec<String>,
    /// Exit name of each cable, cable order.
    pub exits: Vec<String>,
    /// N_S.
    pub n_feasible: u32,
    /// R_S.
    pub ratio: f64,
    /// Boundary points of its workspace.
    pub boundary_points: Option<usize>,
    /// Equilibrium mode: the mean θ* (degrees) over its feasible points (`null` in the
    /// other modes or without a feasible point).
    #[serde(default)]
    pub mean_tilt_deg: Option<f64>,
    /// Equilibrium mode: the largest θ* (degrees) of its workspace.
    #[serde(default)]
    pub max_tilt_deg: Option<f64>,
}

impl Summary {
    /// The text of `summary.json`: pretty JSON, keys in alphabetical order, a final line
    /// break.
    pub fn to_json(&self) -> String {
        // Through a `serde_json::Value`, whose maps are sorted.
        let v = serde_json::to_value(self).expect("a summary is serialisable");
        serde_json::to_string_pretty(&v).expect("json") + "\n"
    }

    /// Reads the text of `summary.json`.
    pub fn from_json(text: &str) -> Result<Summary, serde_json::Error> {
        serde_json::from_str(text)
    }
}
