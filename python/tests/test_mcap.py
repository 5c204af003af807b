"""The MCAP files of `cablespace workspace --mcap` and `search --mcap`, read back with the
`mcap` package (what Foxglove reads), checked against the model through the bindings."""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest
from mcap.reader import make_reader

import cablespace

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _binary() -> pathlib.Path:
    """The CLI binary: $CABLESPACE_BIN, or target/release/cablespace (built if missing)."""
    env = os.environ.get("CABLESPACE_BIN")
    if env:
        return pathlib.Path(env)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    exe = target / "release" / "cablespace"
    if not exe.exists():
        subprocess.run(["cargo", "build", "--release", "--bin", "cablespace"], cwd=ROOT, check=True)
    return exe


def _read(path: pathlib.Path) -> tuple[dict[str, tuple[str, str, int]], dict[str, list[tuple[int, dict]]]]:
    channels: dict[str, tuple[str, str, int]] = {}
    messages: dict[str, list[tuple[int, dict]]] = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        for cid, ch in summary.channels.items():
            schema = summary.schemas[ch.schema_id]
            assert "$ref" not in schema.data.decode()
            count = summary.statistics.channel_message_counts.get(cid, 0) if summary.statistics else 0
            channels[ch.topic] = (schema.name, schema.encoding, count)
        for _schema, channel, message in reader.iter_messages():
            assert channel.message_encoding == "json"
            messages.setdefault(channel.topic, []).append((message.log_time, json.loads(message.data)))
    return channels, messages


def _entity(msg: dict, eid: str) -> dict:
    return next(e for e in msg["entities"] if e["id"] == eid)


def _xyz(p: dict) -> list[float]:
    return [p["x"], p["y"], p["z"]]


def test_workspace_scene(tmp_path: pathlib.Path, robot: cablespace.Robot) -> None:
    out = tmp_path / "ws.mcap"
    ident = 24364
    subprocess.run(
        [str(_binary()), "workspace", str(ident), "--divisions", "3", "--mcap", str(out), "--out", str(tmp_path / "ws.csv")],
        check=True,
        capture_output=True,
    )
    channels, messages = _read(out)
    assert channels["/tf"][:2] == ("foxglove.FrameTransform", "jsonschema")
    assert channels["/workspace"][:2] == ("foxglove.PointCloud", "jsonschema")
    for topic in ("/scene/frame", "/scene/plate", "/scene/cables"):
        assert channels[topic] == ("foxglove.SceneUpdate", "jsonschema", 1)
    # Exit points where the model has them.
    frame = messages["/scene/frame"][0][1]
    for name, pos in zip(robot.exit_names, robot.exit_points):
        sphere = _entity(frame, f"exit/{name}")["spheres"][0]
        np.testing.assert_allclose(_xyz(sphere["pose"]["position"]), pos, rtol=0, atol=1e-12)
    # Cables: exit → p + R b at the reference pose carried by /tf.
    p = np.array(_xyz(messages["/tf"][0][1]["translation"]))
    arr = robot.arrangement(ident)
    cables = messages["/scene/cables"][0][1]
    for cable, anchor, exit_ in zip(arr.cables, arr.anchor_indices, arr.exit_indices):
        pts = _entity(cables, f"cable/{cable}")["lines"][0]["points"]
        np.testing.assert_allclose(_xyz(pts[0]), robot.exit_points[exit_], atol=1e-12)
        expected = p + robot.rotation @ robot.anchor_points[anchor]
        np.testing.assert_allclose(_xyz(pts[1]), expected, atol=1e-12)
    cloud = messages["/workspace"][0][1]
    assert len(cloud["data"]) == 4 * -(-cloud["point_stride"] * 64 // 3)


def test_search_scenes_follow_the_ranking(tmp_path: pathlib.Path) -> None:
    out = tmp_path / "top.mcap"
    res = tmp_path / "res"
    subprocess.run(
        [
            str(_binary()), "search", "--quiet", "--top", "4", "--divisions", "1", "--mode", "platform",
            "--set", 'cables.single_candidates=["R1","R6","R11"]',
            "--set", "workspace.min=[-1.0,-1.0,1.0]", "--set", "workspace.max=[1.0,1.0,3.0]",
            "--out", str(res), "--mcap", str(out),
        ],
        check=True,
        capture_output=True,
    )
    channels, messages = _read(out)
    assert channels["/scene/cables"][2] == 4
    assert channels["/ranking"][2] == 4
    rows = (res / "ranking.csv").read_text().splitlines()[1:]
    for k, ((log_time, msg), row) in enumerate(zip(messages["/ranking"], rows), start=1):
        assert log_time == k * 1_000_000_000
        assert msg["rank"] == k
        assert msg["id"] == int(row.split(",")[1])
    times = [t for t, _ in messages["/scene/cables"]]
    assert times == sorted(times) and len(set(times)) == 4


@pytest.mark.parametrize("bad", ["/nonexistent-dir/x.mcap"])
def test_unwritable_mcap_path_is_an_input_error(bad: str) -> None:
    r = subprocess.run([str(_binary()), "workspace", "0", "--divisions", "1", "--mcap", bad], capture_output=True, text=True)
    assert r.returncode == 2
    assert "--mcap" in r.stderr
