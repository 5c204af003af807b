"""The ranked search: columns, options, progress, GIL release and Ctrl-C."""

import io
import os
import signal
import threading
import time
from typing import Callable

import numpy as np
import pytest

import cablespace
from cablespace import Robot, SearchResult

REDUCED = ["R1", "R6", "R11"]


def test_columns_match_ranking_csv(reduced_result: SearchResult) -> None:
    r = reduced_result
    assert r.columns == ["rank", "id", "singles", "exits", "n_feasible", "ratio"]
    assert len(r) == r.n_arrangements == 120_960
    assert r.n_points == 4 and r.divisions == (1, 1, 0) and r.top is None
    np.testing.assert_array_equal(r.rank, np.arange(1, len(r) + 1))
    assert r.id.dtype == np.int64 and r.n_feasible.dtype == np.int64
    assert sorted(r.id.tolist()) == list(range(120_960))
    # Sorted by N_S descending, then id ascending.
    key = np.lexsort((r.id, -r.n_feasible))
    np.testing.assert_array_equal(key, np.arange(len(r)))
    np.testing.assert_allclose(r.ratio, r.n_feasible / 4)
    assert set(" ".join(r.singles[:1000]).split()) <= set(REDUCED)
    assert len(r.exits[0].split()) == 8
    lines = r.to_csv().splitlines()
    assert lines[0] == "rank,id,singles,exits,n_feasible,ratio"
    assert len(lines) == len(r) + 1
    first = lines[1].split(",")
    assert first[:5] == ["1", str(r.id[0]), r.singles[0], r.exits[0], str(r.n_feasible[0])]
    assert float(first[5]) == pytest.approx(r.ratio[0])
    d = r.to_dict()
    assert list(d) == r.columns
    assert r.wall > 0 and r.threads >= 1 and r.tests > 0
    assert "SearchResult(" in repr(r)


def test_to_pandas(reduced_result: SearchResult) -> None:
    pd = pytest.importorskip("pandas")
    df = reduced_result.to_pandas()
    assert list(df.columns) == reduced_result.columns
    assert len(df) == len(reduced_result)
    again = pd.read_csv(io.StringIO(reduced_result.to_csv()))
    pd.testing.assert_frame_equal(df.head(50), again.head(50), check_dtype=False)


def test_top_is_the_head_of_the_full_ranking(robot: Robot, reduced_result: SearchResult) -> None:
    top = robot.search(top=7, divisions="1,1,0", single_candidates=REDUCED, threads=1)
    assert len(top) == 7 and top.top == 7 and top.threads == 1
    np.testing.assert_array_equal(top.id, reduced_result.id[:7])
    np.testing.assert_array_equal(top.n_feasible, reduced_result.n_feasible[:7])


def test_search_options(robot: Robot) -> None:
    r = robot.with_set("cables.single_candidates", REDUCED)
    a = r.search(top=3, mode="platform", divisions=[1, 0, 0], algorithm="seidel", tol=1e-4)
    assert a.mode == "platform" and a.n_points == 2 and a.algorithm == "seidel"
    assert len(a) == 3


def test_progress_is_called_until_done(robot: Robot) -> None:
    calls: list[tuple[int, int]] = []
    robot.search(top=1, divisions="1,1,0", single_candidates=REDUCED, progress=lambda d, t: calls.append((d, t)))
    assert calls and calls[-1] == (120_960, 120_960)
    assert all(t == 120_960 for _, t in calls)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)


def test_progress_exception_stops_the_search(robot: Robot) -> None:
    def stop(done: int, total: int) -> None:
        raise RuntimeError("enough")

    t0 = time.monotonic()
    with pytest.raises(RuntimeError, match="enough"):
        robot.search(divisions=2, progress=stop)
    assert time.monotonic() - t0 < 2.0


def _max_gap_while(work: Callable[[], object]) -> tuple[float, float]:
    """Runs `work` in a thread; returns (its duration, the longest pause of this thread)."""
    done = threading.Event()
    span: list[float] = []

    def run() -> None:
        t0 = time.monotonic()
        work()
        span.append(time.monotonic() - t0)
        done.set()

    th = threading.Thread(target=run)
    th.start()
    gap, last = 0.0, time.monotonic()
    while not done.is_set():
        sum(range(1000))  # pure Python work: needs the GIL
        now = time.monotonic()
        gap, last = max(gap, now - last), now
    th.join()
    return span[0], gap


def test_search_releases_the_gil(robot: Robot) -> None:
    duration, gap = _max_gap_while(lambda: robot.search(divisions=1, single_candidates=REDUCED))
    assert duration > 0.3, "the search must be long enough to show anything"
    assert gap < 0.5 * duration, (duration, gap)


def test_workspace_releases_the_gil(robot: Robot) -> None:
    duration, gap = _max_gap_while(lambda: robot.workspace(0, divisions=25))
    assert duration > 0.2
    assert gap < 0.5 * duration, (duration, gap)


def test_ctrl_c_interrupts_the_search(robot: Robot) -> None:
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals are delivered to the main thread only")
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    t0 = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            robot.search(divisions=3)  # the full robot: minutes if not interrupted
    finally:
        timer.cancel()
    elapsed = time.monotonic() - t0
    assert elapsed < 0.5 + 1.0, elapsed
    # The robot is still usable afterwards.
    assert robot.count() == 1_451_520


def test_threads_run_searches_concurrently(robot: Robot) -> None:
    results: list[SearchResult] = []
    threads = [
        threading.Thread(
            target=lambda: results.append(robot.search(top=3, divisions="1,1,0", single_candidates=REDUCED, threads=1))
        )
        for _ in range(2)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 2
    np.testing.assert_array_equal(results[0].id, results[1].id)
    assert cablespace.Robot.preset().count() == 1_451_520
