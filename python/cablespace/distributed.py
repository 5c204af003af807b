"""One search on a cluster: Dask (``dask.distributed``) or Ray, identical to ``Robot.search``.

::

    from dask.distributed import Client, LocalCluster
    import cablespace
    from cablespace import distributed

    robot = cablespace.Robot.preset("ls2n-psw")
    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        res = distributed.search(robot, client, top=100)     # == robot.search(top=100)

How it works: ``robot.search_plan(...)`` checks the arguments on the caller's side (bad
input raises exactly what ``robot.search`` raises, before anything is sent). The search is
cut into ``shards`` shards ``i/n``, the CLI's ``--shard i/n``: every shard is one task that
carries the plan (pickled as the robot's TOML text and the settings: nothing else) and runs
the Rust search on the worker with the GIL released. Each shard keeps its own top K; the
shards' rankings are merged in memory by the core's merge, the one ``cablespace merge``
uses, so the result is ``robot.search``'s element for element (ids, counts, ratios, best
workspace), whatever the number of shards, workers or threads.

- **Shards finer than workers** (default: 4 per worker thread, at most one per chunk of
  720 arrangements): the work balances, and a lost worker costs only its shards, which the
  scheduler runs again elsewhere (the result is the same: a shard is a pure function of the
  plan).
- **Threads.** Each task runs the search on ``threads`` threads (default 1). Run one worker
  process per core with one thread each (Dask's ``LocalCluster(n_workers=cores,
  threads_per_worker=1)``, ``dask worker ADDRESS --nworkers CORES --nthreads 1``; Ray's
  one CPU per task): a lost process loses one shard. Or one worker process per machine
  with as many worker threads as cores, still with ``threads=1``: the search releases the
  GIL, so the threads of one process run shards in parallel with a single interpreter per
  machine (less memory), and a lost process loses all its running shards. ``threads=None``
  (all cores of the machine in one search) suits one single-threaded worker per machine.
  More search threads than a task's cores only oversubscribe them.
- **Shard size.** In hybrid and platform modes a task starts with empty certificate pools
  (24 certificates per grid point and thread); warming them up costs about 11 ms per shard
  on the default grid (measured with pools of 16: one-chunk shards cost +9.5 % CPU over one
  shard), so keep shards of ten chunks or more there. In equilibrium mode a chunk of 720
  orbit representatives is about 16 s of work on one core (the README's equilibrium table),
  and one chunk per shard is fine. With the symmetry reduction the chunks are uneven: of the
  built-in robot's 2,016, 992 hold 720 representatives, 32 hold 384 and 992 none (their
  arrangements are the others' images), so about half the one-chunk shards are empty.
  ``plan.shard_size(i, n)`` counts the ids in a shard's chunks (720 for an empty one-chunk
  shard too), not the representatives it evaluates.
- **Faults.** A task that raises (a solver with no verdict, a bad plan) re-raises its
  exception here, with its own type (``ConfigError``, ``ValueError``, ``RuntimeError``),
  not a wrapper. A shard whose workers keep dying is given up by Dask after
  ``distributed.scheduler.allowed-failures`` deaths (3), with Dask's ``KilledWorker``.
  Ctrl-C (or any exception) cancels the remaining tasks: those not started never run, those
  running finish their shard.
- **Progress.** ``progress=True`` shows a tqdm bar (if tqdm is installed) counting
  arrangements and shards as shards complete; a callable gets ``(done, total)``
  arrangements after each shard.
"""

from __future__ import annotations

import importlib
import sys
import time
import uuid
from typing import TYPE_CHECKING, Any, Callable, Optional, Sequence, Union

from ._core import DEFAULT_TOL, Robot, SearchPlan, SearchResult, ShardResult

if TYPE_CHECKING:
    from ._core import _Divisions, _Mode

__all__ = ["search", "ray_search", "run_shard", "default_shards"]

#: ``progress``: True (a tqdm bar when tqdm is installed), False, or ``callable(done, total)``.
Progress = Union[bool, Callable[[int, int], object]]

#: Shards per worker thread when ``shards`` is not given.
SHARDS_PER_THREAD = 4


def run_shard(plan: SearchPlan, index: int, count: int, threads: Optional[int] = 1) -> ShardResult:
    """The task: shard ``index/count`` of ``plan`` (runs on a worker, GIL released)."""
    return plan.run_shard(index, count, threads=threads)


def default_shards(plan: SearchPlan, worker_threads: int) -> int:
    """``SHARDS_PER_THREAD`` shards per worker thread, at most one per chunk, at least 1."""
    return max(1, min(SHARDS_PER_THREAD * max(1, worker_threads), plan.n_chunks))


def _optional(name: str) -> Any:
    """An optional dependency (untyped here: dask, ray and tqdm type themselves unevenly)."""
    return importlib.import_module(name)


def _positive(name: str, value: Optional[int]) -> Optional[int]:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"{name}: expected an int, got {type(value).__name__}")
    if value < 1:
        raise ValueError(f"{name}: must be a positive integer, got {value}")
    return value


def _shards(plan: SearchPlan, shards: Optional[int], worker_threads: int) -> int:
    """The shard count: ``shards`` (at most one shard per chunk: more would be empty tasks,
    and 10**9 of them would exhaust the client's memory), or :func:`default_shards`."""
    n = _positive("shards", shards)
    if n is None:
        return default_shards(plan, worker_threads)
    if n > plan.n_chunks:
        raise ValueError(
            f"shards: at most {plan.n_chunks} (one chunk of arrangements per shard) for this "
            f"search, got {n}"
        )
    return n


class _Progress:
    """Counts completed shards and arrangements: a tqdm bar, a callable, or nothing."""

    def __init__(self, progress: Progress, plan: SearchPlan, shards: int) -> None:
        if not (isinstance(progress, bool) or callable(progress)):
            raise TypeError("progress: expected a bool or a callable(done, total)")
        self.total = plan.n_arrangements
        self.shards = shards
        self.done = 0
        self.parts = 0
        self.callback = progress if callable(progress) and not isinstance(progress, bool) else None
        self.bar: Any = None
        if progress is True:
            try:
                tqdm = _optional("tqdm").tqdm
            except ImportError:
                pass  # no bar without tqdm
            else:
                self.bar = tqdm(total=self.total, unit="arr", unit_scale=True, file=sys.stderr)
                self.bar.set_postfix_str(f"shards 0/{shards}")

    def update(self, part: ShardResult) -> None:
        self.done += part.n_arrangements
        self.parts += 1
        if self.bar is not None:
            self.bar.set_postfix_str(f"shards {self.parts}/{self.shards}", refresh=False)
            self.bar.update(part.n_arrangements)
        if self.callback is not None:
            self.callback(self.done, self.total)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _plan(
    robot: Robot,
    top: Optional[int],
    mode: Optional[_Mode],
    divisions: Optional[_Divisions],
    single_candidates: Optional[Sequence[str]],
    algorithm: Optional[str],
    tol: float,
) -> SearchPlan:
    if not isinstance(robot, Robot):
        raise TypeError(f"robot: expected a cablespace.Robot, got {type(robot).__name__}")
    return robot.search_plan(
        top,
        mode=mode,
        divisions=divisions,
        single_candidates=single_candidates,
        algorithm=algorithm,
        tol=tol,
    )


def search(
    robot: Robot,
    client: Any,
    *,
    shards: Optional[int] = None,
    top: Optional[int] = None,
    mode: Optional[_Mode] = None,
    divisions: Optional[_Divisions] = None,
    single_candidates: Optional[Sequence[str]] = None,
    algorithm: Optional[str] = None,
    tol: float = DEFAULT_TOL,
    threads: Optional[int] = 1,
    progress: Progress = True,
) -> SearchResult:
    """``robot.search(top, mode=…, divisions=…, single_candidates=…, algorithm=…, tol=…)`` on
    the workers of ``client``, a ``dask.distributed.Client`` (or the string ``"ray"`` after
    ``ray.init()``: see :func:`ray_search`). Returns the same ``SearchResult``.

    ``shards``: number of tasks, at most one per chunk (default :func:`default_shards`);
    ``threads``: search threads of each task (default 1; None: all cores of the worker's
    machine); ``progress``: see the module doc. ``wall`` of the result is this call's wall
    time, ``threads`` each task's.
    """
    if isinstance(client, str):
        if client == "ray":
            return ray_search(
                robot,
                shards=shards,
                top=top,
                mode=mode,
                divisions=divisions,
                single_candidates=single_candidates,
                algorithm=algorithm,
                tol=tol,
                threads=threads,
                progress=progress,
            )
        raise ValueError(f'client: expected a dask.distributed.Client or "ray", got {client!r}')
    if not (hasattr(client, "submit") and hasattr(client, "nthreads")):
        raise TypeError(
            f'client: expected a dask.distributed.Client or "ray", got {type(client).__name__}'
        )
    as_completed = _optional("distributed").as_completed
    start = time.monotonic()
    plan = _plan(robot, top, mode, divisions, single_candidates, algorithm, tol)
    threads = _positive("threads", threads)
    n = _shards(plan, shards, sum(client.nthreads().values()))
    bar = _Progress(progress, plan, n)
    tag = f"cablespace-{plan.run[:12]}-{uuid.uuid4().hex[:8]}"
    futures = [
        client.submit(run_shard, plan, i, n, threads, key=f"{tag}-shard-{i}-of-{n}", pure=False)
        for i in range(n)
    ]
    parts: list[ShardResult] = []
    try:
        for fut in as_completed(futures):
            part = fut.result()  # the task's own exception, re-raised
            fut.release()
            parts.append(part)
            bar.update(part)
    except BaseException:
        client.cancel(futures)
        raise
    finally:
        bar.close()
    return plan.merge(parts, wall=time.monotonic() - start)


def _ray_get(ref: Any) -> ShardResult:
    """``ray.get(ref)``, re-raising a task's exception with its own type (the cause of Ray's
    ``RayTaskError``, which is chained to it)."""
    ray = _optional("ray")
    try:
        part: ShardResult = ray.get(ref)
    except ray.exceptions.RayTaskError as e:
        cause = getattr(e, "cause", None)
        if isinstance(cause, BaseException):
            raise cause from e
        raise
    return part


def ray_search(
    robot: Robot,
    *,
    shards: Optional[int] = None,
    top: Optional[int] = None,
    mode: Optional[_Mode] = None,
    divisions: Optional[_Divisions] = None,
    single_candidates: Optional[Sequence[str]] = None,
    algorithm: Optional[str] = None,
    tol: float = DEFAULT_TOL,
    threads: Optional[int] = 1,
    progress: Progress = True,
    max_retries: int = 3,
) -> SearchResult:
    """:func:`search` on a Ray cluster (after ``ray.init()``): one Ray task per shard, each
    asking for ``threads`` CPUs (1 when ``threads`` is None); tasks lost with their worker
    are retried up to ``max_retries`` times. Default ``shards``: 4 per CPU of the cluster
    (at most one per chunk, as ``shards`` itself). A task's exception is re-raised with its
    own type (the cause of Ray's ``RayTaskError``)."""
    ray = _optional("ray")

    if not ray.is_initialized():
        raise RuntimeError("ray_search: call ray.init() first (or pass a Dask client to search)")
    start = time.monotonic()
    plan = _plan(robot, top, mode, divisions, single_candidates, algorithm, tol)
    threads = _positive("threads", threads)
    cpus = threads or 1
    worker_threads = int(ray.cluster_resources().get("CPU", 1)) // cpus
    n = _shards(plan, shards, worker_threads)
    bar = _Progress(progress, plan, n)
    task = ray.remote(num_cpus=cpus, max_retries=max_retries)(run_shard)
    refs = [task.remote(plan, i, n, threads) for i in range(n)]
    parts: list[ShardResult] = []
    pending = list(refs)
    try:
        while pending:
            ready, pending = ray.wait(pending, num_returns=1, timeout=0.2)
            for ref in ready:
                part = _ray_get(ref)
                parts.append(part)
                bar.update(part)
    except BaseException:
        # Only the tasks not finished yet are cancelled: Ray (2.61 here) can abort the
        # driver when a cancel races with a task's completion (a failed internal check,
        # "Tried to complete task that was not pending"; ray-project/ray#54846), so the
        # window is kept to the tasks still running or queued.
        if pending:
            _, pending = ray.wait(pending, num_returns=len(pending), timeout=0)
        for ref in pending:
            ray.cancel(ref)
        raise
    finally:
        bar.close()
    return plan.merge(parts, wall=time.monotonic() - start)
