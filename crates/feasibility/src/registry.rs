//! The algorithm registry: name → constructor.

use crate::algorithm::Feasibility;
use crate::fast::{FastSeidel, Variant};
use crate::problem::FeasibilityError;
use crate::reference::Reference;

/// One entry of the [`registry`].
#[derive(Clone, Copy, Debug)]
pub struct AlgorithmInfo {
    /// The name `by_name` accepts.
    pub name: &'static str,
    /// One-line description.
    pub description: &'static str,
    /// Constructor of a fresh instance.
    pub make: fn() -> Box<dyn Feasibility>,
}

/// The fastest exact algorithm as measured (`cablespace bench feasibility`): the
/// specialised n = 8 path with certificate reuse (other n take the general `seidel2` path).
pub const DEFAULT_ALGORITHM: &str = "seidel2-reuse";

static REGISTRY: &[AlgorithmInfo] = &[
    AlgorithmInfo {
        name: "reference",
        description: "clarabel interior-point LP of the margin (slow referee)",
        make: || Box::new(Reference::new()),
    },
    AlgorithmInfo {
        name: "seidel",
        description: "full-pivoting elimination + generic Seidel LP in the n-rank free tensions",
        make: || Box::new(FastSeidel::new(Variant::General)),
    },
    AlgorithmInfo {
        name: "seidel2",
        description: "elimination + dedicated 2-D Seidel LP for redundancy 2 (general otherwise)",
        make: || Box::new(FastSeidel::new(Variant::R2)),
    },
    AlgorithmInfo {
        name: "seidel8",
        description: "seidel2 with the specialised n = 8 path (static basis, 2-D LP), no reuse",
        make: || Box::new(FastSeidel::new(Variant::N8)),
    },
    AlgorithmInfo {
        name: "seidel2-reuse",
        description: "seidel8 reusing the previous point's Farkas certificates and free tensions",
        make: || Box::new(FastSeidel::new(Variant::R2Reuse)),
    },
];

/// All algorithms, in registry order.
pub fn registry() -> &'static [AlgorithmInfo] {
    REGISTRY
}

/// A fresh instance of the algorithm called `name`.
pub fn by_name(name: &str) -> Result<Box<dyn Feasibility>, FeasibilityError> {
    REGISTRY
        .iter()
        .find(|a| a.name == name)
        .map(|a| (a.make)())
        .ok_or_else(|| FeasibilityError::UnknownAlgorithm {
            name: name.to_string(),
            known: REGISTRY
                .iter()
                .map(|a| a.name)
                .collect::<Vec<_>>()
                .join(", "),
        })
}
