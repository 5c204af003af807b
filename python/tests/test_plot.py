"""Plots: each returns a matplotlib Figure that saves to PNG."""

from pathlib import Path

import pytest

from cablespace import Robot, SearchResult

pytest.importorskip("matplotlib")

from matplotlib.figure import Figure  # noqa: E402

from cablespace import plot  # noqa: E402


def _saves(fig: Figure, path: Path) -> None:
    assert isinstance(fig, Figure)
    fig.savefig(path, dpi=60)
    assert path.stat().st_size > 1000


def test_workspace_plot(robot: Robot, tmp_path: Path) -> None:
    fig = plot.workspace(robot, 28, divisions=2, show_infeasible=True)
    assert fig.axes[0].name == "3d"
    _saves(fig, tmp_path / "ws.png")


def test_workspace_plot_of_a_computed_workspace(robot: Robot, tmp_path: Path) -> None:
    ws = robot.workspace(0, divisions=2)
    _saves(plot.workspace(robot, 0, ws=ws, title="none feasible"), tmp_path / "ws0.png")
    with pytest.raises(ValueError, match="arrangement 0"):
        plot.workspace(robot, 1, ws=ws)


def test_arrangement_plot(robot: Robot, tmp_path: Path) -> None:
    fig = plot.arrangement(robot, 12345)
    assert len(fig.axes) == 2
    _saves(fig, tmp_path / "arr.png")
    with pytest.raises(ValueError):
        plot.arrangement(robot, -1)


def test_ranking_histogram(reduced_result: SearchResult, tmp_path: Path) -> None:
    fig = plot.ranking_histogram(reduced_result, bins=5)
    _saves(fig, tmp_path / "hist.png")
