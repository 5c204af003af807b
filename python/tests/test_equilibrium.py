"""Equilibrium mode: the plate tilts until it balances (frictionless wrist)."""

import numpy as np
import pytest

import cablespace
from cablespace import Robot


def test_equilibrium_workspace_has_tilt_and_rotation(robot: Robot) -> None:
    ws = robot.workspace(1207608, mode="equilibrium", divisions=4)
    n = len(ws)
    assert ws.mode == "equilibrium" and n == 125
    assert ws.tilt.shape == (n,) and ws.rotation.shape == (n, 3)
    ok = ws.feasible
    assert ok.any() and (~ok).any()
    # NaN exactly where no admissible orientation exists; θ* = |φ| in degrees elsewhere.
    assert np.isnan(ws.tilt[~ok]).all() and np.isnan(ws.rotation[~ok]).all()
    assert not np.isnan(ws.tilt[ok]).any()
    np.testing.assert_allclose(np.degrees(np.linalg.norm(ws.rotation[ok], axis=1)), ws.tilt[ok], atol=1e-9)
    assert (ws.tilt[ok] <= 10.0 + 1e-9).all()
    assert np.isneginf(ws.margin[~ok]).all() and (ws.margin[ok] >= -cablespace.DEFAULT_TOL).all()


def test_fast_and_reference_agree(robot: Robot) -> None:
    ws = robot.workspace(1207608, mode="equilibrium", divisions=2)
    assert ws.algorithm == "screen-sqp"
    ref = robot.workspace(1207608, mode="equilibrium", divisions=2, algorithm="reference")
    np.testing.assert_array_equal(ws.feasible, ref.feasible)
    np.testing.assert_allclose(ws.tilt[ws.feasible], ref.tilt[ref.feasible], atol=0.05)


def test_other_modes_have_nan_tilt(robot: Robot) -> None:
    ws = robot.workspace(0, divisions=1)
    assert np.isnan(ws.tilt).all() and ws.rotation.shape == (8, 3)


def test_bad_equilibrium_input() -> None:
    with pytest.raises(cablespace.ConfigError, match="tilt_max_deg"):
        Robot.preset("ls2n-psw").with_set("workspace.tilt_max_deg", 0.0)
    with pytest.raises(ValueError, match="algorithm"):
        Robot.preset("ls2n-psw").workspace(0, mode="equilibrium", divisions=1, algorithm="seidel")
    few = Robot.preset("ls2n-psw").with_set("cables.singles", 1)
    with pytest.raises(ValueError, match="effective cables"):
        few.workspace(0, mode="equilibrium", divisions=1)


def test_plot_tilt(robot: Robot) -> None:
    pytest.importorskip("matplotlib")
    from cablespace import plot

    fig = plot.tilt(robot, 1207608, divisions=2)
    assert "θ*" in fig.axes[0].get_title() or "equilibrium" in fig.axes[0].get_title()
    with pytest.raises(ValueError, match="equilibrium"):
        plot.tilt(robot, 0, ws=robot.workspace(0, divisions=1))
