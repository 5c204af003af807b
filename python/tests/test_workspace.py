"""Workspaces, wrench matrices and the feasibility test on one's own matrices."""

import numpy as np
import pytest

import cablespace
from cablespace import Robot, SearchResult


def test_workspace_shapes(robot: Robot) -> None:
    ws = robot.workspace(0, divisions=2)
    assert ws.points.shape == (27, 3)
    assert ws.feasible.shape == (27,) and ws.feasible.dtype == np.bool_
    assert ws.margin.shape == (27,) and ws.margin.dtype == np.float64
    assert len(ws) == 27
    assert ws.n_feasible == int(ws.feasible.sum())
    assert ws.ratio == pytest.approx(ws.n_feasible / 27)
    assert ws.id == 0 and ws.mode == "hybrid" and ws.divisions == (2, 2, 2)
    assert ws.algorithm == cablespace.DEFAULT_ALGORITHM and ws.tol == cablespace.DEFAULT_TOL
    lo, hi = robot.grid_box
    np.testing.assert_allclose(ws.points[0], lo)
    np.testing.assert_allclose(ws.points[-1], hi)
    # Index order i + (n_x+1)(j + (n_y+1)k): x runs fastest.
    np.testing.assert_allclose(ws.points[1], [0.0, lo[1], lo[2]])
    assert not np.isnan(ws.margin).any()
    assert "Workspace(id=0" in repr(ws)


def test_workspace_defaults_to_the_config_grid(robot: Robot) -> None:
    ws = robot.workspace(0)
    assert len(ws) == 11**3


def test_workspace_options(robot: Robot) -> None:
    # An earlier name is accepted and reported by the algorithm's name.
    a = robot.workspace(5, mode="platform", divisions=[3, 2, 1], algorithm="seidel")
    assert a.mode == "platform" and len(a) == 4 * 3 * 2 and a.algorithm == "seidel-any"
    b = robot.workspace(5, mode="platform", divisions="3,2,1", algorithm="seidel-2d")
    np.testing.assert_array_equal(a.feasible, b.feasible)
    # The feasible points count: margin > -tol·t_max (tol is a fraction of t_max).
    t_max = robot.tension_bounds[1]
    np.testing.assert_array_equal(a.feasible, a.margin > -a.tol * t_max)


def test_workspace_matches_search(robot: Robot, reduced_result: SearchResult) -> None:
    best = int(reduced_result.id[0])
    ws = robot.with_set("cables.single_candidates", ["R1", "R6", "R11"]).workspace(best, divisions="1,1,0")
    assert ws.n_feasible == reduced_result.n_feasible[0]


def test_wrench_matrix(robot: Robot) -> None:
    p = np.array([0.1, -0.2, 1.5])
    w = robot.wrench_matrix(3, p)
    assert w.shape == (9, 8)
    arr = robot.arrangement(3)
    for i, (k, e) in enumerate(zip(arr.anchor_indices, arr.exit_indices)):
        rb = robot.rotation @ robot.anchor_points[k]
        l = robot.exit_points[e] - p - rb
        u = l / np.linalg.norm(l)
        np.testing.assert_allclose(w[:3, i], u, atol=1e-12)
        np.testing.assert_allclose(w[3:6, i], np.cross(rb, u), atol=1e-12)
    # W_SW: zero for the single cables, opposite for the two strands of a loop.
    np.testing.assert_array_equal(w[6:, 6:], 0.0)
    np.testing.assert_allclose(w[6:, 0], -w[6:, 1])
    assert np.linalg.norm(w[6:, 0]) > 0
    # Tuples and lists work as points too.
    np.testing.assert_array_equal(robot.wrench_matrix(3, (0.1, -0.2, 1.5)), w)


def test_problem_and_feasible_agree_with_the_workspace(robot: Robot) -> None:
    robot = robot.with_set("cables.single_candidates", ["R1", "R6", "R11"])
    for mode in ("hybrid", "platform"):
        ws = robot.workspace(28, mode=mode, divisions=2)
        for i in range(len(ws)):
            p = ws.points[i]
            kw = robot.problem(28, p, mode=mode)
            assert (kw["band"] is None) == (mode == "platform")
            if mode == "hybrid":
                w = robot.wrench_matrix(28, p)
                np.testing.assert_array_equal(kw["W"], w[:6])
                np.testing.assert_array_equal(kw["band"][0], w[6:])
            np.testing.assert_allclose(kw["w"], -robot.gravity_wrench())
            r = cablespace.feasible(**kw)
            assert bool(r) == r.feasible == bool(ws.feasible[i])
            assert r.margin is not None
            if np.isfinite(ws.margin[i]):
                assert r.margin == pytest.approx(ws.margin[i], abs=1e-6)


def test_feasible_box() -> None:
    W = np.hstack([np.eye(6), -np.eye(6)])
    r = cablespace.feasible(W, np.zeros(6), 1.0, 2.0)
    assert r.feasible and r.verdict == "feasible" and r
    assert r.margin == pytest.approx(0.5)
    assert r.tensions is not None and r.tensions.shape == (12,)
    np.testing.assert_allclose(W @ r.tensions, 0.0, atol=1e-9)
    assert (r.tensions >= 1.0 - 1e-9).all() and (r.tensions <= 2.0 + 1e-9).all()
    assert r.certificate is None
    # Lists work as well as arrays.
    assert cablespace.feasible(W.tolist(), [0.0] * 6, 1.0, 2.0).feasible
    bad = cablespace.feasible(W, [5.0, 0, 0, 0, 0, 0], 1.0, 2.0)
    assert not bad and bad.verdict == "infeasible"
    assert bad.margin is not None and bad.margin < 0
    assert "infeasible" in repr(bad)


def test_feasible_band() -> None:
    W = np.hstack([np.eye(6), -np.eye(6)])
    w_sw = np.zeros((3, 12))
    w_sw[0, 0], w_sw[0, 6] = 1.0, -1.0  # moment = t_0 - t_6, which W t = 0 forces to 0
    assert cablespace.feasible(W, np.zeros(6), 1.0, 2.0, band=(w_sw, np.zeros(3), 0.0, 0.02))
    far = cablespace.feasible(W, np.zeros(6), 1.0, 2.0, band=(w_sw, [5.0, 0, 0], 0.1, 0.02))
    assert not far


def test_algorithms_agree(robot: Robot) -> None:
    names = [n for n, _ in cablespace.algorithms()]
    assert cablespace.DEFAULT_ALGORITHM in names and "reference" in names
    ws = robot.workspace(28, divisions=2)
    for i in range(len(ws)):
        kw = robot.problem(28, ws.points[i])
        verdicts = {}
        for n in names:
            try:
                verdicts[n] = cablespace.feasible(**kw, algorithm=n)
            except RuntimeError as e:  # a solver without a verdict (e.g. clarabel AlmostSolved)
                assert "no verdict" in str(e)
        margins = [v.margin for v in verdicts.values() if v.margin is not None and np.isfinite(v.margin)]
        if margins and min(abs(m) for m in margins) < 1e-3:
            continue  # boundary: algorithms may disagree there (docs/model.md §5)
        assert len({v.feasible for v in verdicts.values()}) == 1, verdicts
        assert all(v.algorithm == n for n, v in verdicts.items())
