"""cablespace.distributed on a Dask LocalCluster (2 worker processes on loopback) and on Ray:
the same result as Robot.search, exact top K, a killed worker, error types, Ctrl-C."""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

import cablespace
from cablespace import ConfigError, Robot, SearchResult, distributed

REDUCED = ["R1", "R6", "R11"]

dask_distributed = pytest.importorskip(
    "distributed", reason="dask.distributed is not installed (pip install 'cablespace[dask]')"
)


def assert_same(a: SearchResult, b: SearchResult) -> None:
    """Element for element: the ranking, its columns and the best workspace."""
    assert len(a) == len(b) and a.top == b.top and a.n_arrangements == b.n_arrangements
    for col in ("rank", "id", "singles", "exits", "n_feasible", "ratio"):
        np.testing.assert_array_equal(getattr(a, col), getattr(b, col), err_msg=col)
    assert (a.mode, a.divisions, a.algorithm, a.n_points) == (b.mode, b.divisions, b.algorithm, b.n_points)
    if a.top is None:
        assert a.tests == b.tests  # the same work, split differently (top K prunes unevenly)
    if a.best is None or b.best is None:
        assert a.best is None and b.best is None
    else:
        assert a.best.id == b.best.id
        np.testing.assert_array_equal(a.best.feasible, b.best.feasible)
        np.testing.assert_array_equal(a.best.margin, b.best.margin)


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    cluster = dask_distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=":0",  # a free port: never a "port in use" warning
    )
    c = dask_distributed.Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def test_dask_search_equals_the_local_search(client: Any, robot: Robot) -> None:
    local = robot.search(divisions=2, single_candidates=REDUCED)
    calls: list[tuple[int, int]] = []
    res = distributed.search(
        robot, client, divisions=2, single_candidates=REDUCED, progress=lambda d, t: calls.append((d, t))
    )
    assert res.n_shards == distributed.default_shards(
        robot.search_plan(divisions=2, single_candidates=REDUCED), 2
    ) == 8
    assert_same(res, local)
    assert res.to_csv() == local.to_csv()
    # Progress: one call per shard, arrangements counted up to the total.
    assert len(calls) == 8 and calls[-1] == (120_960, 120_960)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)


@pytest.mark.parametrize("shards", [1, 5, 13])
def test_dask_top_k_is_exact_for_any_shards(client: Any, robot: Robot, shards: int) -> None:
    full = robot.search(divisions=2, single_candidates=REDUCED)
    res = distributed.search(
        robot, client, shards=shards, top=25, divisions=2, single_candidates=REDUCED, progress=False
    )
    assert res.n_shards == shards and len(res) == 25 and res.top == 25
    # The head of the full ranking, ties in N_S broken by id across shards.
    np.testing.assert_array_equal(res.id, full.id[:25])
    np.testing.assert_array_equal(res.n_feasible, full.n_feasible[:25])
    assert len(set(full.n_feasible[:26].tolist())) < 26, "ties at the cut make the test meaningful"
    assert_same(res, robot.search(25, divisions=2, single_candidates=REDUCED))


def test_dask_progress_bar(client: Any, robot: Robot, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("tqdm")
    res = distributed.search(robot, client, shards=3, top=2, divisions=0, single_candidates=REDUCED, progress=True)
    assert len(res) == 2
    err = capsys.readouterr().err
    assert "shards 3/3" in err and "121k/121k" in err, err


def test_dask_killed_worker_gives_the_same_result(client: Any, robot: Robot) -> None:
    """A worker process killed mid-run: Dask runs its shards again, the result is the same."""
    kw: dict[str, Any] = dict(top=50, divisions=5, single_candidates=REDUCED)
    local = robot.search(**kw)
    before = client.run(os.getpid)  # worker address -> pid
    killed: list[str] = []

    def kill_a_busy_worker(done: int, total: int) -> None:
        if killed:
            return
        busy = [w for w, tasks in client.processing().items() if tasks]
        assert busy and done < total, "the kill must happen while shards are running"
        os.kill(before[busy[0]], signal.SIGKILL)
        killed.append(busy[0])

    res = distributed.search(robot, client, shards=24, progress=kill_a_busy_worker, **kw)
    assert killed
    assert_same(res, local)
    # The worker really died (its nanny started a new one) and the cluster is whole again.
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        now = client.run(os.getpid)
        if len(now) == 2 and before[killed[0]] not in now.values():
            break
        time.sleep(0.2)
    assert len(now) == 2 and before[killed[0]] not in now.values(), (before, now)


def test_dask_bad_input_raises_what_a_local_call_raises(client: Any, robot: Robot) -> None:
    cases: list[dict[str, Any]] = [
        dict(mode="sideways"),
        dict(top=0),
        dict(divisions="1,x"),
        dict(algorithm="simplex"),
        dict(single_candidates=["R1", "nope"]),
        dict(threads=0),
    ]
    for kw in cases:
        with pytest.raises(Exception) as local:
            robot.search(**kw)
        with pytest.raises(Exception) as remote:
            distributed.search(robot, client, progress=False, **kw)
        assert type(remote.value) is type(local.value), kw
        assert str(remote.value) == str(local.value), kw
    assert isinstance(remote.value, ValueError)
    with pytest.raises(ConfigError) as e:
        distributed.search(robot, client, single_candidates=["R1", "nope"], progress=False)
    assert e.value.key == "cables.single_candidates"
    with pytest.raises(ValueError, match="shards"):
        distributed.search(robot, client, shards=0)
    # More shards than chunks would be empty tasks (10**9 of them, the client's memory).
    n_chunks = robot.search_plan().n_chunks
    with pytest.raises(ValueError, match=f"shards: at most {n_chunks} "):
        distributed.search(robot, client, shards=10**9, progress=False)
    with pytest.raises(TypeError, match="client"):
        distributed.search(robot, object())


def test_dask_task_errors_keep_their_type(client: Any, robot: Robot) -> None:
    """An exception raised on a worker reaches the caller with its own type and fields."""
    plan = robot.search_plan(1, divisions=0, single_candidates=REDUCED)
    with pytest.raises(ValueError, match="shard 4/3"):
        client.submit(distributed.run_shard, plan, 4, 3, pure=False).result()
    bad = robot.to_toml().replace("tension_max", "tension_maximum", 1)
    with pytest.raises(ConfigError) as local:
        Robot.from_str(bad)
    with pytest.raises(ConfigError) as remote:
        client.submit(Robot.from_str, bad, pure=False).result()
    assert type(remote.value) is ConfigError
    assert (remote.value.key, remote.value.line, remote.value.message) == (
        local.value.key,
        local.value.line,
        local.value.message,
    )


def test_dask_ctrl_c_cancels_the_futures(client: Any, robot: Robot) -> None:
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals are delivered to the main thread only")
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        pytest.skip("SIGINT is ignored in this process (started in the background without job control)")
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    t0 = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            # The full robot on 4³ points, 64 shards: a minute if not interrupted.
            distributed.search(robot, client, shards=64, divisions=3, progress=False)
    finally:
        timer.cancel()
    assert time.monotonic() - t0 < 0.5 + 1.0

    tag = f"cablespace-{robot.search_plan(divisions=3).run[:12]}-"

    def ours(dask_scheduler: Any) -> list[str]:
        return [str(k) for k in dask_scheduler.tasks if str(k).startswith(tag)]

    deadline = time.monotonic() + 10
    while client.run_on_scheduler(ours) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert client.run_on_scheduler(ours) == [], "the cancelled shards are forgotten"


# Ray: a local cluster of 2 CPUs on loopback (Ray's local mode was removed: never used).


@pytest.fixture(scope="module")
def ray_cluster() -> Iterator[Any]:
    # Nothing leaves the machine: no usage statistics, the node on loopback, no dashboard.
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    try:
        import ray
    except ImportError:
        pytest.skip("ray cannot be installed here (pip install 'cablespace[ray]' failed): Ray tests skipped")
    ray.init(
        num_cpus=2,
        include_dashboard=False,
        _node_ip_address="127.0.0.1",
        log_to_driver=False,
        configure_logging=False,
    )
    try:
        yield ray
    finally:
        ray.shutdown()


def test_ray_search_equals_the_local_search(ray_cluster: Any, robot: Robot) -> None:
    local = robot.search(30, divisions=2, single_candidates=REDUCED)
    res = distributed.ray_search(robot, shards=6, top=30, divisions=2, single_candidates=REDUCED, progress=False)
    assert res.n_shards == 6
    assert_same(res, local)
    again = distributed.search(robot, "ray", top=30, divisions=2, single_candidates=REDUCED, progress=False)
    assert again.n_shards == 8  # 4 per CPU
    assert_same(again, local)


def test_ray_task_errors_keep_their_type(ray_cluster: Any, robot: Robot) -> None:
    with pytest.raises(ConfigError):
        distributed.ray_search(robot, single_candidates=["R1", "nope"])
    plan = robot.search_plan(1, divisions=0, single_candidates=REDUCED)
    task = ray_cluster.remote(distributed.run_shard)
    with pytest.raises(ray_cluster.exceptions.RayTaskError) as wrapped:
        ray_cluster.get(task.remote(plan, 4, 3))
    assert isinstance(wrapped.value.cause, ValueError)
    # What ray_search does with each task: the worker's own exception type, unwrapped.
    with pytest.raises(ValueError, match="shard 4/3") as e:
        distributed._ray_get(task.remote(plan, 4, 3))
    assert type(e.value) is ValueError
    part = distributed._ray_get(task.remote(plan, 0, 1))
    assert part.shard == "0/1" and len(part) == 1


# The Ctrl-C scenario runs in a process of its own: Ray can abort its driver process when a
# cancel races with a task's completion (its internal check "Tried to complete task that was
# not pending", ray-project/ray#54846), and that must not take the whole test session down.
RAY_CTRL_C = r"""
import os, signal, sys, threading, time
import numpy as np
import ray
from cablespace import Robot, distributed
os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
ray.init(num_cpus=2, include_dashboard=False, _node_ip_address="127.0.0.1",
         log_to_driver=False, configure_logging=False)
robot = Robot.preset()
timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
t0 = time.monotonic()
timer.start()
try:
    distributed.ray_search(robot, shards=64, divisions=3, progress=False)
    sys.exit("not interrupted")
except KeyboardInterrupt:
    pass
finally:
    timer.cancel()
took = time.monotonic() - t0
assert took < 0.5 + 1.5, took
# The cluster is usable afterwards (the cancelled tasks do not hold it).
reduced = ["R1", "R6", "R11"]
res = distributed.ray_search(robot, shards=2, top=3, divisions=0, single_candidates=reduced, progress=False)
np.testing.assert_array_equal(res.id, robot.search(3, divisions=0, single_candidates=reduced).id)
ray.shutdown()
print("ok")
"""


def test_ray_ctrl_c_cancels_the_tasks(ray_cluster: Any) -> None:
    import subprocess
    import sys

    # A process of its own, started with SIGINT at its default handler (Python's
    # KeyboardInterrupt) whatever this one's; tried twice when Ray itself aborts (SIGABRT)
    # on the race above, so that a flaw of ours (which fails every time) still fails.
    env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0")
    outcomes = []
    for _ in range(2):
        run = subprocess.run(
            [sys.executable, "-c", RAY_CTRL_C],
            capture_output=True,
            text=True,
            timeout=300,
            env=env,
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.default_int_handler),
        )
        if run.returncode == 0 and run.stdout.strip().endswith("ok"):
            return
        outcomes.append(f"exit {run.returncode}\n{run.stdout[-2000:]}\n{run.stderr[-4000:]}")
        if run.returncode != -signal.SIGABRT:
            break
    pytest.fail("the Ray Ctrl-C run failed:\n" + "\n---\n".join(outcomes))
