"""cablespace: exact, fast search of cable arrangements for cable-driven parallel robots.

The engine is Rust (``cablespace._core``); this package re-exports it::

    import cablespace
    robot = cablespace.Robot.preset("ls2n-psw")
    ws = robot.workspace(0)                      # static workspace of arrangement 0
    res = robot.search(top=10, single_candidates=["R1", "R6", "R11"])
    res.to_pandas()                              # needs pandas

Plots (matplotlib, optional) are in :mod:`cablespace.plot`; the search on a Dask or Ray
cluster is :func:`cablespace.distributed.search`.
"""

from ._core import (
    DEFAULT_ALGORITHM,
    DEFAULT_PRESET,
    DEFAULT_TOL,
    MAX_CABLES,
    Arrangement,
    ConfigError,
    FeasibilityResult,
    Robot,
    SearchPlan,
    SearchResult,
    ShardResult,
    TrajectoryResult,
    Workspace,
    __version__,
    algorithms,
    feasible,
    presets,
)

__all__ = [
    "DEFAULT_ALGORITHM",
    "DEFAULT_PRESET",
    "DEFAULT_TOL",
    "MAX_CABLES",
    "Arrangement",
    "ConfigError",
    "FeasibilityResult",
    "Robot",
    "SearchPlan",
    "SearchResult",
    "ShardResult",
    "TrajectoryResult",
    "Workspace",
    "__version__",
    "algorithms",
    "feasible",
    "presets",
]
