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


def test_columns_match_ranking_csv(robot: Robot, reduced_result: SearchResult) -> None:
    r = reduced_result
    assert r.columns == ["rank", "id", "singles", "exits", "n_feasible", "ratio"]
    assert len(r) == r.n_arrangements == 120_960
    assert r.n_points == 4 and r.divisions == (1, 1, 0) and r.top is None and r.n_shards == 1
    np.testing.assert_array_equal(r.rank, np.arange(1, len(r) + 1))
    assert r.id.dtype == np.int64 and r.n_feasible.dtype == np.int64
    assert sorted(r.id.tolist()) == list(range(120_960))
    # Sorted by N_S descending, then id ascending.
    key = np.lexsort((r.id, -r.n_feasible))
    np.testing.assert_array_equal(key, np.arange(len(r)))
    np.testing.assert_allclose(r.ratio, r.n_feasible / 4)
    # singles and exits: integer index arrays, one row per arrangement, names alongside.
    assert r.singles.shape == (len(r), 2) and r.exits.shape == (len(r), 8)
    assert r.singles.dtype.kind == "i" and r.exits.dtype.kind == "i"
    assert r.anchor_names == robot.anchor_names and r.exit_names == robot.exit_names
    assert r.cable_names == robot.cable_names
    names = np.asarray(r.anchor_names)
    assert set(names[r.singles].ravel()) == set(REDUCED)
    reduced = robot.with_set("cables.single_candidates", REDUCED)
    for i in (0, 1, 777, len(r) - 1):
        a = reduced.arrangement(int(r.id[i]))
        assert names[r.singles[i]].tolist() == a.singles
        assert np.asarray(r.exit_names)[r.exits[i]].tolist() == a.exits
    singles, exits = r.names("singles"), r.names("exits")
    assert len(singles) == len(exits) == len(r)
    lines = r.to_csv().splitlines()
    assert lines[0] == "rank,id,singles,exits,n_feasible,ratio"
    assert len(lines) == len(r) + 1
    for i in (0, 4095, 4096, len(r) - 1):  # across the writer's batches
        row = lines[i + 1].split(",")
        assert row[:5] == [str(i + 1), str(r.id[i]), singles[i], exits[i], str(r.n_feasible[i])]
        assert float(row[5]) == pytest.approx(r.ratio[i])
    with pytest.raises(ValueError, match="names"):
        r.names("ratio")  # type: ignore[arg-type]
    d = r.to_dict()
    assert list(d) == r.columns
    assert d["singles"] is r.singles
    assert r.wall > 0 and r.threads >= 1 and r.tests > 0
    assert "SearchResult(" in repr(r)
    for col in (r.rank, r.id, r.singles, r.exits, r.n_feasible, r.ratio):
        assert not col.flags.writeable


def test_best_is_the_workspace_of_the_first_row(robot: Robot) -> None:
    res = robot.search(top=3, divisions=2, single_candidates=REDUCED)
    assert res.best is not None
    ws = robot.with_set("cables.single_candidates", REDUCED).workspace(int(res.id[0]), divisions=2)
    assert res.best.id == ws.id == res.id[0]
    assert res.best.n_feasible == res.n_feasible[0] > 0
    np.testing.assert_array_equal(res.best.points, ws.points)
    np.testing.assert_array_equal(res.best.feasible, ws.feasible)
    np.testing.assert_array_equal(res.best.margin, ws.margin)


def test_arguments_after_the_first_are_keyword_only(robot: Robot) -> None:
    with pytest.raises(TypeError):
        robot.search(1, "platform")  # type: ignore[misc]
    with pytest.raises(TypeError):
        robot.workspace(0, "platform")  # type: ignore[misc]
    assert len(robot.search(2, divisions=0, single_candidates=REDUCED)) == 2


def test_to_pandas(reduced_result: SearchResult) -> None:
    pd = pytest.importorskip("pandas")
    df = reduced_result.to_pandas()
    assert list(df.columns) == reduced_result.columns
    assert len(df) == len(reduced_result)
    again = pd.read_csv(io.StringIO(reduced_result.to_csv()))
    pd.testing.assert_frame_equal(df, again, check_dtype=False)
    df.loc[0, "n_feasible"] = -1  # its own, writable copy
    assert reduced_result.n_feasible[0] != -1


def test_top_is_the_head_of_the_full_ranking(robot: Robot, reduced_result: SearchResult) -> None:
    top = robot.search(top=7, divisions="1,1,0", single_candidates=REDUCED, threads=1)
    assert len(top) == 7 and top.top == 7 and top.threads == 1
    np.testing.assert_array_equal(top.id, reduced_result.id[:7])
    np.testing.assert_array_equal(top.n_feasible, reduced_result.n_feasible[:7])


def test_search_options(robot: Robot) -> None:
    r = robot.with_set("cables.single_candidates", REDUCED)
    a = r.search(top=3, mode="platform", divisions=[1, 0, 0], algorithm="seidel-any", tol=1e-4)
    assert a.mode == "platform" and a.n_points == 2 and a.algorithm == "seidel-any"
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
    """Runs `work` in a thread; returns (its duration, the longest pause of this thread, which
    runs pure Python work, so needs the GIL, meanwhile)."""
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
        sum(range(1000))
        now = time.monotonic()
        gap, last = max(gap, now - last), now
    th.join()
    return span[0], gap


def _long_enough(make: Callable[[int], Callable[[], object]], sizes: list[int]) -> Callable[[], object]:
    """The first workload of `sizes` whose call takes at least 0.3 s here (a call that held the
    GIL would stop this thread that long), so the test does not depend on the machine's
    speed; the last one if none does."""
    for size in sizes:
        work = make(size)
        t0 = time.monotonic()
        work()
        if time.monotonic() - t0 >= 0.3:
            break
    return work


def test_search_releases_the_gil(robot: Robot) -> None:
    work = _long_enough(
        lambda d: lambda: robot.search(divisions=d, single_candidates=REDUCED, threads=1), [3, 5, 7, 10, 14]
    )
    duration, gap = _max_gap_while(work)
    assert gap < 0.5 * duration, (duration, gap)


def test_workspace_releases_the_gil(robot: Robot) -> None:
    # Grids beyond the column table's size, so the columns are computed point by point.
    work = _long_enough(lambda d: lambda: robot.workspace(0, divisions=d), [40, 60, 90, 130])
    duration, gap = _max_gap_while(work)
    assert gap < 0.5 * duration, (duration, gap)


def test_ctrl_c_interrupts_the_search(robot: Robot) -> None:
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals are delivered to the main thread only")
    # A process started in the background without job control ignores SIGINT: the test
    # installs Python's own handler for its duration.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    t0 = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            robot.search(divisions=5)  # the full robot: about 8 s if not interrupted
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    elapsed = time.monotonic() - t0
    # Well before the search's end (a loaded machine may be slow to deliver).
    assert elapsed < 0.5 + 5.0, elapsed
    # The robot is still usable afterwards.
    assert robot.count() == 1_451_520


def test_threads_run_searches_concurrently(robot: Robot) -> None:
    results: list[SearchResult] = []
    spans: list[tuple[float, float]] = []

    def one() -> None:
        t0 = time.monotonic()
        results.append(robot.search(top=3, divisions=3, single_candidates=REDUCED, threads=1))
        spans.append((t0, time.monotonic()))

    threads = [threading.Thread(target=one) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 2
    np.testing.assert_array_equal(results[0].id, results[1].id)
    # The two searches ran at the same time, not one after the other under the GIL: they
    # overlap for most of the shorter one.
    overlap = min(b for _, b in spans) - max(a for a, _ in spans)
    assert overlap > 0.5 * min(b - a for a, b in spans), spans
    assert cablespace.Robot.preset().count() == 1_451_520


def test_shards_merge_to_the_search(robot: Robot) -> None:
    """`search_plan` + `run_shard` + `merge` (what cablespace.distributed runs) is `search`."""
    full = robot.search(top=40, divisions=2, single_candidates=REDUCED)
    plan = robot.search_plan(40, divisions=2, single_candidates=REDUCED)
    assert plan.n_arrangements == 120_960 and plan.n_chunks == 168 and plan.chunk == 720
    assert plan.top == 40 and plan.divisions == (2, 2, 2) and plan.mode == "hybrid"
    parts = [plan.run_shard(i, 7, threads=1) for i in range(7)]
    assert [p.shard for p in parts] == [f"{i}/7" for i in range(7)]
    # With the mirror symmetry a shard answers for the orbits of the representatives in
    # its chunks; the shards still split the arrangements.
    assert plan.symmetry == 2
    assert sum(p.n_arrangements for p in parts) == 120_960
    assert sum(plan.shard_size(i, 7) for i in range(7)) == 120_960
    assert all(len(p) == 40 for p in parts)  # each shard keeps its own top K
    merged = plan.merge(parts[::-1])  # any order
    assert merged.n_shards == 7 and len(merged) == 40
    for col in ("id", "n_feasible", "ratio", "singles", "exits", "rank"):
        np.testing.assert_array_equal(getattr(merged, col), getattr(full, col), err_msg=col)
    assert merged.to_csv() == full.to_csv()
    assert merged.best is not None and full.best is not None
    np.testing.assert_array_equal(merged.best.margin, full.best.margin)
    assert merged.tests == sum(p.tests for p in parts)


def test_merge_refuses_an_incomplete_or_foreign_split(robot: Robot) -> None:
    plan = robot.search_plan(5, divisions=0, single_candidates=REDUCED)
    parts = [plan.run_shard(i, 3) for i in range(3)]
    with pytest.raises(ValueError, match="missing shards: 1/3"):
        plan.merge([parts[0], parts[2]])
    with pytest.raises(ValueError, match="given twice"):
        plan.merge([parts[0], parts[1], parts[1], parts[2]])
    with pytest.raises(ValueError, match="nothing to merge"):
        plan.merge([])
    other = robot.search_plan(6, divisions=0, single_candidates=REDUCED)
    assert other.run != plan.run
    with pytest.raises(ValueError, match="another search"):
        other.merge(parts)
    with pytest.raises(ValueError, match="shard 3/3"):
        plan.run_shard(3, 3)


def test_robot_plan_and_shard_results_pickle(robot: Robot) -> None:
    import pickle

    r = robot.with_set("wrist.moment_tolerance", 0.07)
    again = pickle.loads(pickle.dumps(r))
    assert again.to_toml() == r.to_toml() and again.count() == r.count()
    plan = r.search_plan(4, mode="platform", divisions=[1, 1, 0], single_candidates=REDUCED, tol=2e-5)
    p2 = pickle.loads(pickle.dumps(plan))
    assert p2.run == plan.run and p2.tol == 2e-5 and p2.mode == "platform" and p2.top == 4
    part = plan.run_shard(1, 2)
    back = pickle.loads(pickle.dumps(part))
    assert back.shard == "1/2" and back.run == plan.run
    np.testing.assert_array_equal(back.id, part.id)
    np.testing.assert_array_equal(back.n_feasible, part.n_feasible)
    assert (back.n_arrangements, back.tests, back.threads) == (part.n_arrangements, part.tests, part.threads)
    res = p2.merge([plan.run_shard(0, 2), back])
    local = r.search(4, mode="platform", divisions=[1, 1, 0], single_candidates=REDUCED, tol=2e-5)
    np.testing.assert_array_equal(res.id, local.id)
    np.testing.assert_array_equal(res.n_feasible, local.n_feasible)


def test_equilibrium_mode_has_a_mean_tilt_column(robot: Robot) -> None:
    """Equilibrium mode ranks with a mean_tilt_deg column; the shards carry it to the merge."""
    kw = dict(mode="equilibrium", divisions="1,1,0", single_candidates=REDUCED)
    res = robot.search(30, **kw)  # type: ignore[arg-type]
    assert res.columns[-1] == "mean_tilt_deg" and res.mean_tilt_deg is not None
    assert res.mean_tilt_deg.shape == (30,) and not res.mean_tilt_deg.flags.writeable
    # NaN exactly where no point is feasible (no tilt to average); empty in ranking.csv.
    np.testing.assert_array_equal(np.isnan(res.mean_tilt_deg), res.n_feasible == 0)
    lines = res.to_csv().splitlines()
    assert lines[0] == "rank,id,singles,exits,n_feasible,ratio,mean_tilt_deg"
    assert all(len(line.split(",")) == 7 for line in lines)
    plan = robot.search_plan(30, **kw)  # type: ignore[arg-type]
    parts = [plan.run_shard(i, 3) for i in range(3)]
    assert all(p.mean_tilt_deg is not None and len(p.mean_tilt_deg) == len(p) for p in parts)
    merged = plan.merge(parts)
    assert merged.to_csv() == res.to_csv()
    np.testing.assert_array_equal(merged.mean_tilt_deg, res.mean_tilt_deg)
    assert list(merged.to_dict()) == res.columns
    assert robot.search(3, divisions=0, single_candidates=REDUCED).mean_tilt_deg is None


def test_symmetry_reduces_the_work_not_the_result(robot: Robot) -> None:
    """The mirror x = 0 halves the work; the ranking is the one of every arrangement."""
    sym = robot.search(divisions=2, single_candidates=REDUCED)
    full = robot.search(divisions=2, single_candidates=REDUCED, symmetry=False)
    for col in ("id", "n_feasible", "ratio", "singles", "exits", "rank"):
        np.testing.assert_array_equal(getattr(sym, col), getattr(full, col), err_msg=col)
    assert sym.to_csv() == full.to_csv()
    assert sym.tests < 0.6 * full.tests
    on = robot.search_plan(divisions=2, single_candidates=REDUCED)
    off = robot.search_plan(divisions=2, single_candidates=REDUCED, symmetry=False)
    assert (on.symmetry, off.symmetry) == (2, 1) and on.run != off.run
    parts = [off.run_shard(i, 7, threads=1) for i in range(7)]
    assert [p.n_arrangements for p in parts] == [off.shard_size(i, 7) for i in range(7)]
    # A grid off the mirror plane has no symmetry.
    assert robot.with_set("workspace.max", [1.0, 1.75, 4.0]).search_plan(divisions=2).symmetry == 1
