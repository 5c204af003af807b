//! The algorithm registry: name → constructor.

use crate::algorithm::Feasibility;
use crate::fast::{FastSeidel, Variant};
use crate::problem::FeasibilityError;
use crate::reference::Reference;

/// One entry of the [`registry`].
#[derive(Clone, Copy, Debug)]
pub struct AlgorithmInfo {
    /// The name: it says what the algorithm does.
    pub name: &'static str,
    /// Earlier names, still accepted by [`by_name`] (and turned into `name` by
    /// [`canonical_name`]).
    pub aliases: &'static [&'static str],
    /// One-line description.
    pub description: &'static str,
    /// Constructor of a fresh instance.
    pub make: fn() -> Box<dyn Feasibility>,
}

/// The fastest exact algorithm as measured (`cablespace bench feasibility`): the
/// specialised n = 8 path with certificate reuse (other n take the `seidel-2d` path).
pub const DEFAULT_ALGORITHM: &str = "seidel-2d-n8-reuse";

static REGISTRY: &[AlgorithmInfo] = &[
    AlgorithmInfo {
        name: "reference",
        aliases: &[],
        description: "clarabel interior-point LP of the margin (slow referee)",
        make: || Box::new(Reference::new()),
    },
    AlgorithmInfo {
        name: "seidel-any",
        aliases: &["seidel"],
        description: "full-pivoting elimination + Seidel LP in the n − rank free tensions (any redundancy)",
        make: || Box::new(FastSeidel::new(Variant::General)),
    },
    AlgorithmInfo {
        name: "seidel-2d",
        aliases: &["seidel2"],
        description: "elimination + dedicated 2-D Seidel LP for redundancy 2 (seidel-any otherwise)",
        make: || Box::new(FastSeidel::new(Variant::R2)),
    },
    AlgorithmInfo {
        name: "seidel-2d-n8",
        aliases: &["seidel8"],
        description: "seidel-2d with the fixed-size path for n = 8 cables (static basis, 2-D LP), no reuse",
        make: || Box::new(FastSeidel::new(Variant::N8)),
    },
    AlgorithmInfo {
        name: "seidel-2d-n8-reuse",
        aliases: &["seidel2-reuse"],
        description: "seidel-2d-n8 reusing the previous point's Farkas certificates and free tensions",
        make: || Box::new(FastSeidel::new(Variant::R2Reuse)),
    },
];

/// All algorithms, in registry order.
pub fn registry() -> &'static [AlgorithmInfo] {
    REGISTRY
}

/// The registry entry called `name` or with `name` as an alias.
fn entry(name: &str) -> Option<&'static AlgorithmInfo> {
    REGISTRY
        .iter()
        .find(|a| a.name == name || a.aliases.contains(&name))
}

/// The name of the algorithm called `name` or with `name` as an alias (`seidel2-reuse` →
/// `seidel-2d-n8-reuse`); `None` when there is none.
pub fn canonical_name(name: &str) -> Option<&'static str> {
    entry(name).map(|a| a.name)
}

/// A fresh instance of the algorithm called `name` (or with `name` as an alias).
pub fn by_name(name: &str) -> Result<Box<dyn Feasibility>, FeasibilityError> {
    entry(name)
        .map(|a| (a.make)())
        .ok_or_else(|| FeasibilityError::UnknownAlgorithm {
            name: name.to_string(),
            known: REGISTRY
                .iter()
                .map(|a| {
                    if a.aliases.is_empty() {
                        a.name.to_string()
                    } else {
                        format!("{} (or {})", a.name, a.aliases.join(", "))
                    }
                })
                .collect::<Vec<_>>()
                .join(", "),
        })
}
