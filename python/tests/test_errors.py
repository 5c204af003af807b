"""Every error is a Python exception: ConfigError naming the key, ValueError, OSError."""

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import cablespace
from cablespace import ConfigError


def test_config_error_is_value_error() -> None:
    assert issubclass(ConfigError, ValueError)
    assert cablespace.ConfigError is cablespace._core.ConfigError


def test_unknown_preset() -> None:
    with pytest.raises(ConfigError, match="unknown preset") as e:
        cablespace.Robot.preset("nope")
    assert e.value.key == "preset"


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        cablespace.Robot.from_toml(tmp_path / "missing.toml")


def test_bad_file_names_origin_key_and_line(robot: cablespace.Robot, tmp_path: Path) -> None:
    text = robot.to_toml().replace("tension_min = 1.0", "tension_min = 60.0")
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as e:
        cablespace.Robot.from_toml(path)
    err = e.value
    assert err.key.startswith("cables.tension_m")
    assert err.origin == str(path)
    assert isinstance(err.line, int) and text.splitlines()[err.line - 1].startswith("tension_")
    assert err.message and err.key in str(err)


def test_syntax_error() -> None:
    with pytest.raises(ConfigError, match="TOML syntax") as e:
        cablespace.Robot.from_str("name = [")
    assert e.value.line == 1


def test_missing_and_unknown_keys(robot: cablespace.Robot) -> None:
    with pytest.raises(ConfigError) as e:
        cablespace.Robot.from_str('name = "x"')
    assert e.value.message == "missing key"
    with pytest.raises(ConfigError) as e:
        robot.with_set("wrist.colour", '"red"')
    assert e.value.key == "wrist.colour"


@pytest.mark.parametrize(
    ("key", "value", "named"),
    [
        ("cables.tension_min", -1, "cables.tension_min"),
        ("wrist.moment_tolerance", -0.1, "wrist.moment_tolerance"),
        ("cables.single_candidates", ["R1", "R99"], "cables.single_candidates"),
        ("workspace.mode", '"sideways"', "workspace.mode"),
        ("workspace.divisions", [1, 2], "workspace.divisions"),
    ],
)
def test_with_set_bad_values_name_the_key(robot: cablespace.Robot, key: str, value: Any, named: str) -> None:
    with pytest.raises(ConfigError) as e:
        robot.with_set(key, value)
    assert e.value.key.startswith(named)


def test_with_set_bad_toml_and_types(robot: cablespace.Robot) -> None:
    with pytest.raises(ConfigError, match="not valid TOML") as e:
        robot.with_set("workspace.mode", "platform")  # a TOML string needs quotes
    assert e.value.origin == "--set"
    with pytest.raises(ValueError, match="cannot express"):
        robot.with_set("workspace.mode", {"a": 1})
    with pytest.raises(ConfigError):
        robot.with_set("", 1)


@pytest.mark.parametrize("bad", [-1, 1_451_520, 2**63, 10**30])
def test_arrangement_id_out_of_range(robot: cablespace.Robot, bad: int) -> None:
    # Beyond 64 bits too: a ValueError naming the id and the range, not a bare OverflowError.
    with pytest.raises(ValueError, match="out of range"):
        robot.arrangement(bad)
    with pytest.raises(ValueError, match="out of range"):
        robot.workspace(bad, divisions=1)


def test_workspace_bad_arguments(robot: cablespace.Robot) -> None:
    with pytest.raises(ValueError, match="mode"):
        robot.workspace(0, mode="sideways")
    with pytest.raises(ValueError, match="algorithm"):
        robot.workspace(0, algorithm="simplex")
    for d in (-1, "a", [1, 2], "1,2", True, 1.5):
        with pytest.raises(ValueError, match="divisions"):
            robot.workspace(0, divisions=d)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="divisions"):
        robot.workspace(0, divisions=100_000)
    with pytest.raises(ValueError, match="tol"):
        robot.workspace(0, tol=-1.0)
    with pytest.raises(ValueError, match="got NaN among them"):
        robot.problem(1207608, [0.0, float("nan"), 1.0])
    with pytest.raises(ValueError, match="must be at most 0.001"):
        robot.workspace(0, tol=1.0)
    with pytest.raises(ValueError, match="out of range"):
        robot.workspace(robot.count())


def test_wrench_matrix_bad_points(robot: cablespace.Robot) -> None:
    for p in ([0, 0], [0, 0, 0, 0], [0, 0, np.nan], "abc"):
        with pytest.raises(ValueError, match="point"):
            robot.wrench_matrix(0, p)
    # Plate placed so that cable L1a has zero length: its anchor sits on its exit.
    arr = robot.arrangement(0)
    k, e = arr.anchor_indices[0], arr.exit_indices[0]
    p = robot.exit_points[e] - robot.rotation @ robot.anchor_points[k]
    with pytest.raises(ValueError, match="zero length"):
        robot.wrench_matrix(0, p)
    with pytest.raises(ValueError, match="zero length"):
        robot.problem(0, p)
    # Far outside the frame the lengths' squares overflow: refused as out of range, not
    # reported as a zero-length cable.
    for far in ([1e300, 0.0, 1.0], [0.0, 100.0, 1.0]):
        with pytest.raises(ValueError, match="point: .* from the frame's centre; the supported range"):
            robot.problem(0, far)
        with pytest.raises(ValueError, match="point: .* from the frame's centre"):
            robot.wrench_matrix(0, far)
    robot.problem(0, [0.0, 30.0, 1.0])  # within 10 frame diagonals (66.5 m): answered


def test_search_bad_arguments(robot: cablespace.Robot) -> None:
    with pytest.raises(ValueError, match="top"):
        robot.search(top=0)
    with pytest.raises(ValueError, match="threads"):
        robot.search(threads=0)
    # Thousands of threads would each hold their own certificate pools: refused up front.
    with pytest.raises(ValueError, match="threads: 100000 threads are more than this machine"):
        robot.search(threads=100000)
    with pytest.raises(ConfigError) as e:
        robot.search(single_candidates=["R1", "nope"])
    assert e.value.key.startswith("cables.single_candidates")
    with pytest.raises(ConfigError):
        robot.search(single_candidates=["R1"])  # fewer candidates than single cables
    with pytest.raises(TypeError):
        robot.search(single_candidates="R1")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="callable"):
        robot.search(progress=42)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="algorithm"):
        robot.search(algorithm="simplex")
    with pytest.raises(ValueError, match="mode"):
        robot.search(mode="x")


def _box(n: int = 12) -> dict[str, Any]:
    return {"W": np.hstack([np.eye(6), -np.eye(6)])[:, :n], "w": np.zeros(6), "t_min": 1.0, "t_max": 2.0}


def test_feasible_bad_arguments() -> None:
    ok = _box()
    with pytest.raises(ValueError, match="W"):
        cablespace.feasible(np.zeros((5, 8)), ok["w"], 1.0, 2.0)
    with pytest.raises(ValueError, match="W"):
        cablespace.feasible(np.zeros((6, 17)), ok["w"], 1.0, 2.0)
    with pytest.raises(ValueError, match="W"):
        cablespace.feasible(np.zeros(6), ok["w"], 1.0, 2.0)
    with pytest.raises(ValueError, match="W"):
        cablespace.feasible("abc", ok["w"], 1.0, 2.0)
    with pytest.raises(ValueError, match="w"):
        cablespace.feasible(ok["W"], np.zeros(5), 1.0, 2.0)
    with pytest.raises(ValueError, match="t_min"):
        cablespace.feasible(ok["W"], ok["w"], 2.0, 1.0)
    with pytest.raises(ValueError, match="t_min"):
        cablespace.feasible(ok["W"], ok["w"], -1.0, 1.0)
    with pytest.raises(ValueError, match="non-finite"):
        cablespace.feasible(np.full((6, 12), np.nan), ok["w"], 1.0, 2.0)
    with pytest.raises(ValueError, match="algorithm"):
        cablespace.feasible(**ok, algorithm="simplex")
    with pytest.raises(ValueError, match="tol"):
        cablespace.feasible(**ok, tol=np.inf)
    with pytest.raises(ValueError, match="band"):
        cablespace.feasible(**ok, band=(np.zeros((3, 12)), np.zeros(3)))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="W_SW"):
        cablespace.feasible(**ok, band=(np.zeros((3, 11)), np.zeros(3), 0.1, 0.02))
    with pytest.raises(ValueError, match="μ"):
        cablespace.feasible(**ok, band=(np.zeros((3, 12)), np.zeros(3), -0.1, 0.02))


def test_feasible_scales_outside_the_supported_ranges_are_refused(robot: cablespace.Robot) -> None:
    # Hybrid mode at a point where arrangement 1207608 is infeasible.
    kw = robot.problem(1207608, [1.5, 1.2, 3.5], mode="hybrid")
    assert cablespace.feasible(**kw).verdict == "infeasible"
    W, w = np.asarray(kw["W"]), np.asarray(kw["w"])
    w_sw, m_e, mu, r_d = kw["band"]
    # Force rows 1e10 (or 1e-10) times unit vectors, or a band 1e-10 of the moment arms:
    # the algorithms' units leave rows of order 1e±10 there (a band that small was answered
    # feasible). Refused, naming what is out of range.
    with pytest.raises(ValueError, match="W: the largest entry of its force rows"):
        cablespace.feasible(**dict(kw, W=W * 1e10, w=w * 1e10))
    with pytest.raises(ValueError, match="W: the largest entry of its force rows"):
        cablespace.feasible(**dict(kw, W=W * 1e-10, w=w * 1e-10))
    tiny = (np.asarray(w_sw) * 1e-10, np.asarray(m_e) * 1e-10, mu * 1e-10, r_d * 1e-10)
    with pytest.raises(ValueError, match="band: the largest .W_SW. entry"):
        cablespace.feasible(**dict(kw, band=tiny))
    # Within the ranges, the same problem in other units (force rows, lengths, the band's
    # rows each scaled) keeps its verdict, for every algorithm: an infeasible problem and a
    # feasible one (the hybrid workspace's point of largest margin).
    ws = robot.workspace(1207608, mode="hybrid")
    best = int(np.argmax(ws.margin))
    assert ws.feasible[best] and ws.margin[best] > 0.1
    good = robot.problem(1207608, ws.points[best], mode="hybrid")
    assert cablespace.feasible(**good).verdict == "feasible"
    rng = np.random.default_rng(3)
    for case, expected in [(kw, "infeasible"), (good, "feasible")]:
        W, w = np.asarray(case["W"]), np.asarray(case["w"])
        w_sw, m_e, mu, r_d = case["band"]
        for _ in range(20):
            sf, sm, sb = 10 ** rng.uniform(-2.9, 2.9), 10 ** rng.uniform(-6, 6), 10 ** rng.uniform(-7, 7)
            W2, w2 = W.copy(), w.copy()
            W2[:3] *= sf
            w2[:3] *= sf
            W2[3:] *= sm
            w2[3:] *= sm
            k = sb * sm
            band = (np.asarray(w_sw) * k, np.asarray(m_e) * k, mu * k, r_d * k)
            for name, _ in cablespace.algorithms():
                if name == "reference":
                    continue
                v = cablespace.feasible(**dict(case, W=W2, w=w2, band=band), algorithm=name)
                assert v.verdict == expected, (name, sf, sm, sb)
