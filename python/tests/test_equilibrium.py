"""Equilibrium mode: the plate tilts until it balances (frictionless wrist)."""

import os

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
    assert np.isneginf(ws.margin[~ok]).all() and (ws.margin[ok] >= -cablespace.DEFAULT_TOL * 50.0).all()
    # Only infeasible points can lack a proof, and most of them have one.
    assert ws.unproved.shape == (n,) and ws.unproved.dtype == np.bool_
    assert not ws.unproved[ok].any() and ws.unproved.sum() < (~ok).sum() / 4


def test_fast_and_reference_agree(robot: Robot) -> None:
    ws = robot.workspace(1207608, mode="equilibrium", divisions=2)
    assert ws.algorithm == "screen-sqp"
    ref = robot.workspace(1207608, mode="equilibrium", divisions=2, algorithm="reference")
    np.testing.assert_array_equal(ws.feasible, ref.feasible)
    np.testing.assert_allclose(ws.tilt[ws.feasible], ref.tilt[ref.feasible], atol=0.05)


def test_other_modes_have_nan_tilt(robot: Robot) -> None:
    ws = robot.workspace(0, divisions=1)
    assert np.isnan(ws.tilt).all() and ws.rotation.shape == (8, 3)
    assert not ws.unproved.any()


def test_bad_equilibrium_input() -> None:
    with pytest.raises(cablespace.ConfigError, match="tilt_max_deg"):
        Robot.preset("ls2n-psw").with_set("workspace.tilt_max_deg", 0.0)
    with pytest.raises(ValueError, match="algorithm"):
        Robot.preset("ls2n-psw").workspace(0, mode="equilibrium", divisions=1, algorithm="seidel-any")
    wide = Robot.preset("ls2n-psw").with_set("workspace.tilt_max_deg", 45.0)
    with pytest.raises(ValueError, match="tilt_max_deg` = 45 is above 20"):
        wide.workspace(0, mode="equilibrium", divisions=1)
    few = Robot.preset("ls2n-psw").with_set("cables.singles", 1)
    with pytest.raises(ValueError, match="effective cables"):
        few.workspace(0, mode="equilibrium", divisions=1)


def test_six_effective_cables_balance_on_a_region(tmp_path) -> None:
    # A ninth exit on the mirror plane and three singles: n_eff = 6 (the region of §9).
    text = Robot.preset("ls2n-psw").to_toml().replace("singles = 2", "singles = 3", 1)
    assert "singles = 3" in text
    path = tmp_path / "nine.toml"
    path.write_text(text + '\n[[exit]]\nname = "A9"\nposition = [0.0, 1.75, 3.9]\n')
    nine = Robot.from_toml(path)
    ws = nine.workspace(12345678, mode="equilibrium")
    ok = ws.feasible
    assert ok.any() and (~ok).any()
    assert np.isnan(ws.tilt[~ok]).all() and not np.isnan(ws.tilt[ok]).any()
    # Both kinds of point: the level plate balances (θ* = 0), or it must tilt.
    assert (ws.tilt[ok] == 0.0).any() and (ws.tilt[ok] > 0.0).any()
    assert (ws.tilt[ok] <= 10.0 + 1e-9).all() and (ws.margin[ok] >= -cablespace.DEFAULT_TOL * 50.0).all()


def test_plot_tilt(robot: Robot) -> None:
    pytest.importorskip("matplotlib")
    from cablespace import plot

    fig = plot.tilt(robot, 1207608, divisions=2)
    assert "θ*" in fig.axes[0].get_title() or "equilibrium" in fig.axes[0].get_title()
    with pytest.raises(ValueError, match="equilibrium"):
        plot.tilt(robot, 0, ws=robot.workspace(0, divisions=1))


def test_trajectory_commands_and_settled_poses(robot: Robot) -> None:
    res = robot.trajectory(1207608, builtin="paper-t1", rate=10.0)
    n = len(res)
    assert n == 301 and res.t.shape == (n,) and res.lengths.shape == (n, 8)
    assert res.cables[0] == "L1a" and res.name == "paper-t1"
    # The plate is fixed and the level pose stable there: no tilt, every sample ok.
    assert np.allclose(res.tilt, 0.0, atol=1e-7) and res.stable.all()
    assert set(res.status) == {"ok"}
    # Loop circulation: the strand sums stay, the differences follow the wheels.
    sums = res.lengths[:, 0] + res.lengths[:, 1]
    np.testing.assert_allclose(sums, sums[0], atol=1e-12)
    assert np.ptp(res.psi) > 1.0
    with pytest.raises(ValueError, match="exactly one"):
        robot.trajectory(0)
    with pytest.raises(cablespace.ConfigError, match="unknown trajectory"):
        robot.trajectory(0, builtin="paper-t9")
    with pytest.raises(ValueError, match="rate"):
        robot.trajectory(0, builtin="paper-t1", rate=0.0)


def test_trajectory_from_a_file_and_its_plot(robot: Robot, tmp_path: "os.PathLike[str]") -> None:
    import pathlib

    f = pathlib.Path(tmp_path) / "t.toml"
    f.write_text("start = [0.0, 0.0, 1.6]\n[[segment]]\nduration = 1.0\nto = [0.0, 0.0, 1.6]\n")
    res = robot.trajectory(1207608, file=f, rate=5.0)
    # A day at 100 Hz is more samples than a run keeps in memory: refused, naming the rate.
    day = pathlib.Path(tmp_path) / "day.toml"
    day.write_text("start = [0.0, 0.0, 1.6]\n[[segment]]\nduration = 86400.0\nto = [0.0, 0.0, 1.6]\n")
    with pytest.raises(ValueError, match="rate: 86400 s at 100 Hz"):
        robot.trajectory(1207608, file=day, rate=100.0)
    # At (0, 0, 1.6) the level pose is unstable: the plate rests about 65° away.
    assert abs(res.tilt[0] - 65.0) < 2.0
    pytest.importorskip("matplotlib")
    from cablespace import plot

    fig = plot.trajectory(res)
    assert "max tilt" in fig.axes[0].get_title()
