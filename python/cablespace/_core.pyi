"""Typed interface of the native module ``cablespace._core`` (checked by mypy stubtest)."""

from collections.abc import Callable, Sequence
from os import PathLike
from typing import Any, Literal, Optional, Union, final

import numpy as np
import numpy.typing as npt
from typing_extensions import TypeAlias

__all__ = [
    "Robot",
    "Arrangement",
    "Workspace",
    "SearchResult",
    "SearchPlan",
    "ShardResult",
    "TrajectoryResult",
    "FeasibilityResult",
    "feasible",
    "algorithms",
    "presets",
    "ConfigError",
    "DEFAULT_ALGORITHM",
    "DEFAULT_TOL",
    "MAX_CABLES",
    "DEFAULT_PRESET",
    "__version__",
]

__version__: str
DEFAULT_ALGORITHM: str
DEFAULT_PRESET: str
DEFAULT_TOL: float
MAX_CABLES: int

_Mode: TypeAlias = Literal["platform", "hybrid", "equilibrium"]
"""An equilibrium mode (docs/model.md §5); the core refuses one it does not implement."""

_Verdict: TypeAlias = Literal["feasible", "infeasible", "boundary"]
"""The verdict of one feasibility test."""

_Role: TypeAlias = Literal["single", "loop"]
"""The role of an anchor candidate."""

_Divisions: TypeAlias = Union[int, str, Sequence[int]]
"""Grid divisions: N, (NX, NY, NZ) or the CLI's ``"N"`` / ``"NX,NY,NZ"``."""

_Band: TypeAlias = tuple[npt.ArrayLike, npt.ArrayLike, float, float]
"""The wrist band (W_SW (3, n), m_e (3,), mu, r_d)."""

class ConfigError(ValueError):
    """A bad robot config: ``key`` (dotted path), ``line`` (1-based or None), ``message``,
    ``origin`` (file, ``built-in NAME``, ``--set`` or None)."""

    key: str
    line: Optional[int]
    message: str
    origin: Optional[str]

@final
class Robot:
    """A cable-driven parallel robot with a parallel spherical wrist (docs/model.md)."""

    @staticmethod
    def preset(name: str = "ls2n-psw") -> Robot:
        """A built-in robot (see ``presets()``)."""

    @staticmethod
    def from_toml(path: Union[str, PathLike[str]]) -> Robot:
        """Loads and validates a TOML config file."""

    @staticmethod
    def from_str(text: str) -> Robot:
        """Parses and validates a TOML config text."""

    def with_set(self, key: str, value: Any) -> Robot:
        """A new robot with ``key`` set, like the CLI's ``--set KEY=VALUE`` (a str value is
        TOML syntax; bools, numbers and sequences are converted)."""

    def to_toml(self) -> str:
        """The resolved TOML text."""

    @property
    def name(self) -> str:
        """The robot's name."""

    @property
    def exit_names(self) -> list[str]:
        """Exit point names, config order."""

    @property
    def exit_points(self) -> npt.NDArray[np.float64]:
        """Exit points a_j in F0, shape (n_e, 3)."""

    @property
    def anchor_names(self) -> list[str]:
        """Anchor candidate names, config order."""

    @property
    def anchor_points(self) -> npt.NDArray[np.float64]:
        """Anchor candidates b_k in F1, shape (n_a, 3)."""

    @property
    def anchor_roles(self) -> list[_Role]:
        """``"single"`` or ``"loop"`` per anchor candidate."""

    @property
    def single_candidates(self) -> list[str]:
        """Names of the single-cable anchor candidates."""

    @property
    def loops(self) -> list[tuple[str, str]]:
        """Cable loops as (strand a, strand b) anchor names."""

    @property
    def cable_names(self) -> list[str]:
        """Cable names: L1a, L1b, …, S1, S2, …"""

    @property
    def n_cables(self) -> int:
        """n_c."""

    @property
    def tension_bounds(self) -> tuple[float, float]:
        """(t_min, t_max) in N."""

    @property
    def rotation(self) -> npt.NDArray[np.float64]:
        """Top-plate orientation R, (3, 3)."""

    @property
    def frame(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Frame box (min, max), F0."""

    @property
    def grid_box(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Workspace grid box (min, max), F0."""

    @property
    def divisions(self) -> tuple[int, int, int]:
        """The config's grid divisions."""

    @property
    def mode(self) -> _Mode:
        """The config's mode."""

    def gravity_wrench(self) -> npt.NDArray[np.float64]:
        """w_g, shape (6,)."""

    def count(self) -> int:
        """Number of arrangements N_CL."""

    def arrangement(self, id: int) -> Arrangement:
        """Decodes arrangement ``id``."""

    def workspace(
        self,
        id: int,
        *,
        mode: Optional[_Mode] = None,
        divisions: Optional[_Divisions] = None,
        algorithm: Optional[str] = None,
        tol: float = ...,
    ) -> Workspace:
        """The static workspace of arrangement ``id`` (GIL released)."""

    def wrench_matrix(self, id: int, point: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """(9, n_c): rows W_TP then W_SW at ``point``."""

    def problem(self, id: int, point: npt.ArrayLike, mode: Optional[_Mode] = None) -> dict[str, Any]:
        """Keyword arguments of ``feasible`` for arrangement ``id`` at ``point``."""

    def trajectory(
        self,
        id: int,
        *,
        builtin: Optional[str] = None,
        file: Optional[Union[str, PathLike[str]]] = None,
        rate: float = 100.0,
    ) -> TrajectoryResult:
        """Commands and settled poses of arrangement ``id`` along a built-in or file
        trajectory, sampled at ``rate`` Hz (at most 10**6 samples in all, else
        ``ValueError``)."""

    def search(
        self,
        top: Optional[int] = None,
        *,
        mode: Optional[_Mode] = None,
        divisions: Optional[_Divisions] = None,
        single_candidates: Optional[Sequence[str]] = None,
        threads: Optional[int] = None,
        progress: Optional[Callable[[int, int], object]] = None,
        algorithm: Optional[str] = None,
        tol: float = ...,
        symmetry: bool = True,
    ) -> SearchResult:
        """Ranks all arrangements by workspace size (GIL released, Ctrl-C stops it)."""

    def search_plan(
        self,
        top: Optional[int] = None,
        *,
        mode: Optional[_Mode] = None,
        divisions: Optional[_Divisions] = None,
        single_candidates: Optional[Sequence[str]] = None,
        algorithm: Optional[str] = None,
        tol: float = ...,
        symmetry: bool = True,
    ) -> SearchPlan:
        """The checked inputs of ``search``: its shards run anywhere, ``merge`` joins them."""

    def __reduce__(self) -> tuple[Callable[[str], Robot], tuple[str]]: ...

@final
class SearchPlan:
    """The checked inputs of one search; picklable (its TOML text and settings)."""

    @property
    def run(self) -> str:
        """The run hash (as in the CLI's ``summary.json``)."""

    @property
    def robot(self) -> Robot: ...
    @property
    def n_arrangements(self) -> int: ...
    @property
    def n_chunks(self) -> int: ...
    @property
    def chunk(self) -> int: ...
    @property
    def top(self) -> Optional[int]: ...
    @property
    def mode(self) -> _Mode: ...
    @property
    def divisions(self) -> tuple[int, int, int]: ...
    @property
    def algorithm(self) -> str: ...
    @property
    def tol(self) -> float: ...
    @property
    def symmetry(self) -> int:
        """Order of the symmetry group whose orbits are evaluated once each (1: none)."""

    def shard_size(self, index: int, count: int) -> int:
        """Arrangements in shard ``index/count``."""

    def run_shard(
        self,
        index: int,
        count: int,
        *,
        threads: Optional[int] = None,
        progress: Optional[Callable[[int, int], object]] = None,
    ) -> ShardResult:
        """Searches shard ``index/count`` (as ``cablespace search --shard``), GIL released."""

    def merge(self, parts: Sequence[ShardResult], *, wall: Optional[float] = None) -> SearchResult:
        """Joins the results of all shards of this plan (as ``cablespace merge``)."""

    @staticmethod
    def _restore(
        config: str,
        mode: str,
        divisions: tuple[int, int, int],
        algorithm: str,
        tol: float,
        top: Optional[int],
        symmetry: bool,
    ) -> SearchPlan: ...
    def __reduce__(self) -> tuple[Any, ...]: ...

@final
class ShardResult:
    """One shard's ranking (its top K with ``top``) and counters; picklable."""

    @property
    def run(self) -> str: ...
    @property
    def shard(self) -> str:
        """``"I/N"``."""

    @property
    def id(self) -> npt.NDArray[np.int64]: ...
    @property
    def n_feasible(self) -> npt.NDArray[np.int64]: ...
    @property
    def mean_tilt_deg(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def n_arrangements(self) -> int: ...
    @property
    def n_pruned(self) -> int: ...
    @property
    def tests(self) -> int: ...
    @property
    def wall(self) -> float: ...
    @property
    def threads(self) -> int: ...
    @staticmethod
    def _restore(
        run: str,
        index: int,
        count: int,
        ids: npt.NDArray[np.uint64],
        counts: npt.NDArray[np.uint32],
        tilts: npt.NDArray[np.float64],
        totals: tuple[int, int, int, int, float, int],
    ) -> ShardResult: ...
    def __reduce__(self) -> tuple[Any, ...]: ...
    def __len__(self) -> int: ...

@final
class Arrangement:
    """One arrangement: anchor and exit of every cable, in cable order."""

    @property
    def id(self) -> int: ...
    @property
    def subset(self) -> int: ...
    @property
    def sequence(self) -> int: ...
    @property
    def cables(self) -> list[str]: ...
    @property
    def anchors(self) -> list[str]: ...
    @property
    def exits(self) -> list[str]: ...
    @property
    def anchor_indices(self) -> list[int]: ...
    @property
    def exit_indices(self) -> list[int]: ...
    @property
    def singles(self) -> list[str]: ...
    def cable_table(self) -> list[tuple[str, str, str]]:
        """(cable, anchor, exit) triples."""

    def __len__(self) -> int: ...

@final
class TrajectoryResult:
    """A trajectory sampled at a rate: commands and settled poses (docs/model.md §10)."""

    @property
    def t(self) -> npt.NDArray[np.float64]:
        """(N,) sample times (s)."""

    @property
    def position(self) -> npt.NDArray[np.float64]:
        """(N, 3) commanded plate positions (F0)."""

    @property
    def psi(self) -> npt.NDArray[np.float64]:
        """(N, 3) wheel angles (rad)."""

    @property
    def lengths(self) -> npt.NDArray[np.float64]:
        """(N, n_c) commanded winch-side lengths (m)."""

    @property
    def settled_position(self) -> npt.NDArray[np.float64]:
        """(N, 3) settled plate positions."""

    @property
    def rotation(self) -> npt.NDArray[np.float64]:
        """(N, 3) rotation vectors φ of R R0ᵀ at the settled poses (rad)."""

    @property
    def tilt(self) -> npt.NDArray[np.float64]:
        """(N,) tilt θ (degrees)."""

    @property
    def tensions(self) -> npt.NDArray[np.float64]:
        """(N, n_c) strand tensions (N)."""

    @property
    def stable(self) -> npt.NDArray[np.bool_]:
        """(N,) whether each settled pose is stable."""

    @property
    def status(self) -> list[str]:
        """Per sample: "ok", "slack", "over", "unstable", "lost" or "jump" (the rest pose turned
        by more than about 3°, or moved far more than the command, in one sample: the plate
        snapped to another branch)."""

    @property
    def cables(self) -> list[str]: ...
    @property
    def name(self) -> str: ...
    @property
    def id(self) -> int: ...
    def __len__(self) -> int: ...
    def to_pandas(self) -> Any:
        """One row per sample with the CLI's columns (needs pandas)."""

@final
class Workspace:
    """The static workspace of one arrangement on a grid."""

    @property
    def points(self) -> npt.NDArray[np.float64]:
        """(N, 3) grid points, F0."""

    @property
    def feasible(self) -> npt.NDArray[np.bool_]:
        """(N,) whether each point counts."""

    @property
    def margin(self) -> npt.NDArray[np.float64]:
        """(N,) margin s* (N), −inf where the equalities have no solution (equilibrium mode:
        the tension margin at the least-tilt equilibrium, −inf where none)."""

    @property
    def tilt(self) -> npt.NDArray[np.float64]:
        """(N,) equilibrium mode: θ* (degrees), NaN where no admissible orientation exists
        within θ_max (all NaN in the other modes)."""

    @property
    def rotation(self) -> npt.NDArray[np.float64]:
        """(N, 3) equilibrium mode: rotation vector φ (rad) of R R0ᵀ, NaN rows where none."""

    @property
    def unproved(self) -> npt.NDArray[np.bool_]:
        """(N,) equilibrium mode: True where a point is answered infeasible on the global
        scan's word alone (no proof, even a deeper branch and bound, excludes every
        orientation within θ_max); all False in the other modes."""

    @property
    def ratio(self) -> float:
        """R_S."""

    @property
    def n_feasible(self) -> int:
        """N_S."""

    @property
    def id(self) -> int: ...
    @property
    def mode(self) -> _Mode: ...
    @property
    def divisions(self) -> tuple[int, int, int]: ...
    @property
    def algorithm(self) -> str: ...
    @property
    def tol(self) -> float: ...
    def __len__(self) -> int: ...

@final
class SearchResult:
    """The ranking of a search, best first, with the columns of ``ranking.csv``;
    ``singles`` and ``exits`` as index arrays into ``anchor_names`` / ``exit_names``."""

    @property
    def rank(self) -> npt.NDArray[np.int64]: ...
    @property
    def id(self) -> npt.NDArray[np.int64]: ...
    @property
    def singles(self) -> npt.NDArray[np.int16]:
        """(rows, n_SC): anchor index of each single cable."""

    @property
    def exits(self) -> npt.NDArray[np.int16]:
        """(rows, n_c): exit index of each cable, cable order."""

    @property
    def n_feasible(self) -> npt.NDArray[np.int64]: ...
    @property
    def ratio(self) -> npt.NDArray[np.float64]: ...
    @property
    def mean_tilt_deg(self) -> Optional[npt.NDArray[np.float64]]:
        """Equilibrium mode: mean θ* (degrees) per row, NaN where none; else None."""

    @property
    def anchor_names(self) -> list[str]: ...
    @property
    def exit_names(self) -> list[str]: ...
    @property
    def cable_names(self) -> list[str]: ...
    @property
    def best(self) -> Optional[Workspace]:
        """The best arrangement's workspace (``best_workspace.csv``)."""

    @property
    def columns(self) -> list[str]: ...
    @property
    def n_points(self) -> int: ...
    @property
    def n_arrangements(self) -> int: ...
    @property
    def n_shards(self) -> int: ...
    @property
    def top(self) -> Optional[int]: ...
    @property
    def mode(self) -> _Mode: ...
    @property
    def divisions(self) -> tuple[int, int, int]: ...
    @property
    def algorithm(self) -> str: ...
    @property
    def wall(self) -> float: ...
    @property
    def tests(self) -> int: ...
    @property
    def threads(self) -> int: ...
    def to_dict(self) -> dict[str, npt.NDArray[Any]]:
        """The columns as numpy arrays."""

    def names(self, column: Literal["singles", "exits"]) -> list[str]:
        """Space-separated names per row, as in ``ranking.csv``."""

    def to_pandas(self) -> Any:
        """A ``pandas.DataFrame`` (pandas optional), names as in ``ranking.csv``."""

    def to_csv(self) -> str:
        """The ``ranking.csv`` text."""

    def __len__(self) -> int: ...

@final
class FeasibilityResult:
    """The answer of ``feasible``; truthy when the pose counts."""

    @property
    def feasible(self) -> bool: ...
    @property
    def verdict(self) -> _Verdict: ...
    @property
    def margin(self) -> Optional[float]: ...
    @property
    def tensions(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def certificate(self) -> Optional[tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]]: ...
    @property
    def algorithm(self) -> str: ...
    def __bool__(self) -> bool: ...

def feasible(
    W: npt.ArrayLike,
    w: npt.ArrayLike,
    t_min: float,
    t_max: float,
    band: Optional[_Band] = None,
    algorithm: Optional[str] = None,
    *,
    tol: float = ...,
) -> FeasibilityResult:
    """One wrench-feasibility test on one's own matrices (GIL released)."""

def algorithms() -> list[tuple[str, str]]:
    """(name, description) of every fixed-orientation feasibility algorithm (platform and
    hybrid modes). The equilibrium mode's solvers are not listed: ``screen-sqp``,
    ``screen-sqp-proof`` and its own ``reference`` (a dense scan) are passed as
    ``algorithm=`` with ``mode="equilibrium"``."""

def presets() -> list[tuple[str, str]]:
    """(name, description) of every built-in robot."""
