"""Robot loading, overrides, geometry and arrangements."""

from pathlib import Path

import numpy as np
import pytest

import cablespace


def test_preset_default_and_reduced(robot: cablespace.Robot) -> None:
    assert robot.name == "ls2n-psw"
    assert robot.count() == 1_451_520
    assert cablespace.Robot.preset().count() == 1_451_520
    assert cablespace.Robot.preset("ls2n-psw-reduced").count() == 120_960
    assert [p[0] for p in cablespace.presets()] == ["ls2n-psw", "ls2n-psw-reduced"]


def test_geometry_arrays(robot: cablespace.Robot) -> None:
    assert robot.exit_points.shape == (8, 3)
    assert robot.exit_points.dtype == np.float64
    assert robot.anchor_points.shape == (15, 3)
    assert robot.exit_names[0] == "A1"
    np.testing.assert_allclose(robot.exit_points[0], [1.70, 1.75, 3.90])
    assert robot.anchor_names[0] == "R1"
    np.testing.assert_allclose(robot.anchor_points[0], [0.0, 0.2, 0.05])
    assert robot.anchor_roles.count("loop") == 6
    assert robot.loops == [("R3", "R4"), ("R8", "R9"), ("R13", "R14")]
    assert robot.cable_names == ["L1a", "L1b", "L2a", "L2b", "L3a", "L3b", "S1", "S2"]
    assert robot.n_cables == 8
    assert robot.tension_bounds == (1.0, 50.0)
    assert robot.divisions == (10, 10, 10)
    assert robot.mode == "hybrid"
    np.testing.assert_allclose(robot.rotation, np.eye(3), atol=1e-12)
    lo, hi = robot.grid_box
    np.testing.assert_allclose(lo, [-2.0, -1.75, 0.0])
    np.testing.assert_allclose(hi, [2.0, 1.75, 4.0])
    assert robot.frame[0].shape == (3,)
    assert robot.gravity_wrench().shape == (6,)
    assert len(robot.single_candidates) == 9
    assert "ls2n-psw" in repr(robot)


def test_arrays_are_read_only(robot: cablespace.Robot) -> None:
    with pytest.raises(ValueError):
        robot.exit_points[0, 0] = 1.0


def test_toml_round_trip(robot: cablespace.Robot, tmp_path: Path) -> None:
    text = robot.to_toml()
    assert "[workspace]" in text
    again = cablespace.Robot.from_str(text)
    assert again.count() == robot.count()
    path = tmp_path / "robot.toml"
    path.write_text(text)
    assert cablespace.Robot.from_toml(path).to_toml() == text
    assert cablespace.Robot.from_toml(str(path)).name == "ls2n-psw"


def test_with_set(robot: cablespace.Robot) -> None:
    r = robot.with_set("wrist.moment_tolerance", 0.05)
    assert "moment_tolerance = 0.05" in r.to_toml()
    assert robot.to_toml() != r.to_toml(), "with_set returns a new robot"
    assert robot.with_set("workspace.mode", '"platform"').mode == "platform"
    assert robot.with_set("workspace.divisions", [2, 3, 4]).divisions == (2, 3, 4)
    assert robot.with_set("workspace.divisions", np.array([1, 1, 1])).divisions == (1, 1, 1)
    reduced = robot.with_set("cables.single_candidates", ["R1", "R6", "R11"])
    assert reduced.count() == 120_960
    assert reduced.single_candidates == ["R1", "R6", "R11"]
    # A str is TOML syntax, as on the command line.
    assert robot.with_set("cables.single_candidates", '["R1", "R6", "R11"]').count() == 120_960
    assert robot.with_set("cables.tension_max", 60).tension_bounds == (1.0, 60.0)


def test_arrangement(robot: cablespace.Robot) -> None:
    a = robot.arrangement(0)
    assert a.id == 0 and a.subset == 0 and a.sequence == 0
    assert a.cables == robot.cable_names
    assert a.anchors == ["R3", "R4", "R8", "R9", "R13", "R14", "R1", "R2"]
    assert a.exits == [f"A{i}" for i in range(1, 9)]
    assert a.exit_indices == list(range(8))
    assert a.singles == ["R1", "R2"]
    assert len(a) == 8
    assert a.cable_table()[0] == ("L1a", "R3", "A1")
    last = robot.arrangement(robot.count() - 1)
    assert last.singles == ["R12", "R15"]
    assert last.exits == [f"A{i}" for i in range(8, 0, -1)]
    assert "L1a:R3→A1" in repr(a)
