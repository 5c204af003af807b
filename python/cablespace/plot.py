"""Plots of robots, workspaces and rankings (matplotlib, an optional extra).

Every function returns a :class:`matplotlib.figure.Figure` built without ``pyplot`` (no GUI
backend, no global state): save it with ``fig.savefig("name.png")``, or show it in a
notebook by leaving it as the cell's value.

- :func:`workspace` — 3-D scatter of the static workspace of one arrangement (the paper's
  Fig. 6b);
- :func:`arrangement` — the top plate with its anchor candidates and each cable's anchor →
  exit (the paper's Fig. 6a);
- :func:`ranking_histogram` — the distribution of the workspace ratio R_S over a search;
- :func:`tilt` — equilibrium mode: the grid coloured by the least admissible tilt θ*;
- :func:`trajectory` — the settled tilt and the tensions against time (the paper's Fig. 12).

Install matplotlib with ``pip install "cablespace[plot]"`` (or ``pip install matplotlib``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ._core import Robot, SearchResult, TrajectoryResult, Workspace
    from ._core import _Divisions, _Mode

__all__ = ["workspace", "arrangement", "ranking_histogram", "tilt", "trajectory"]


def _figure(**kwargs: Any) -> Figure:
    try:
        from matplotlib.figure import Figure
    except ImportError as e:  # pragma: no cover - exercised only without matplotlib
        raise ImportError(
            "cablespace.plot needs matplotlib: pip install 'cablespace[plot]' (or matplotlib)"
        ) from e
    return Figure(**kwargs)


def _box_edges(lo: np.ndarray, hi: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The 12 edges of the axis-aligned box [lo, hi]."""
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    edges = []
    for i in range(8):
        for j in range(i + 1, 8):
            if np.count_nonzero(corners[i] != corners[j]) == 1:
                edges.append((corners[i], corners[j]))
    return edges


def _equal_aspect(ax: Any, lo: np.ndarray, hi: np.ndarray) -> None:
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(np.maximum(hi - lo, 1e-9)))


def workspace(
    robot: Robot,
    id: int,
    *,
    mode: Optional[_Mode] = None,
    divisions: Optional[_Divisions] = None,
    algorithm: Optional[str] = None,
    ws: Optional[Workspace] = None,
    show_infeasible: bool = False,
    title: Optional[str] = None,
) -> Figure:
    """3-D scatter of the static workspace of arrangement ``id`` (the paper's Fig. 6b).

    Feasible grid points are coloured by their margin s* (N); the frame box and the exit
    points are drawn for scale. ``mode``, ``divisions`` and ``algorithm`` are passed to
    :meth:`Robot.workspace`; pass ``ws`` to plot a workspace already computed.
    ``show_infeasible`` adds the other grid points as small grey dots.
    """
    if ws is None:
        ws = robot.workspace(id, mode=mode, divisions=divisions, algorithm=algorithm)
    elif ws.id != id:
        raise ValueError(f"ws is the workspace of arrangement {ws.id}, not {id}")
    fig = _figure(figsize=(7.0, 6.0))
    ax: Any = fig.add_subplot(projection="3d")
    pts, ok = ws.points, ws.feasible
    if show_infeasible and (~ok).any():
        q = pts[~ok]
        ax.scatter(q[:, 0], q[:, 1], q[:, 2], s=2, c="0.75", alpha=0.4, label="infeasible")
    if ok.any():
        p = pts[ok]
        sc = ax.scatter(p[:, 0], p[:, 1], p[:, 2], s=12, c=ws.margin[ok], cmap="viridis", depthshade=False, label="feasible")
        fig.colorbar(sc, ax=ax, shrink=0.6, pad=0.1, label="margin s* (N)")
    ex = robot.exit_points
    ax.scatter(ex[:, 0], ex[:, 1], ex[:, 2], marker="^", s=40, c="tab:red", label="exit points")
    for name, e in zip(robot.exit_names, ex):
        ax.text(e[0], e[1], e[2], f" {name}", fontsize=7, color="tab:red")
    lo, hi = robot.frame
    for a, b in _box_edges(lo, hi):
        ax.plot(*zip(a, b), color="0.5", linewidth=0.6)
    _equal_aspect(ax, np.minimum(lo, ex.min(axis=0)), np.maximum(hi, ex.max(axis=0)))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(
        title
        or f"{robot.name}: arrangement {id}, {ws.mode} — N_S = {ws.n_feasible}/{len(ws)}, R_S = {ws.ratio:.3f}"
    )
    return fig


def tilt(
    robot: Robot,
    id: int,
    divisions: Optional[_Divisions] = None,
    algorithm: Optional[str] = None,
    *,
    ws: Optional[Workspace] = None,
    title: Optional[str] = None,
) -> Figure:
    """Equilibrium mode: the grid of arrangement ``id`` coloured by θ*, the least tilt (°) at
    which the plate balances stably with its tensions in bounds; points without such an
    orientation within ``workspace.tilt_max_deg`` are faint grey.

    ``divisions`` and ``algorithm`` are passed to :meth:`Robot.workspace` with
    ``mode="equilibrium"``; pass ``ws`` (an equilibrium-mode workspace) to plot one already
    computed.
    """
    if ws is None:
        ws = robot.workspace(id, mode="equilibrium", divisions=divisions, algorithm=algorithm)
    elif ws.id != id:
        raise ValueError(f"ws is the workspace of arrangement {ws.id}, not {id}")
    if ws.mode != "equilibrium":
        raise ValueError(f"ws is a {ws.mode}-mode workspace: tilt needs mode='equilibrium'")
    fig = _figure(figsize=(7.0, 6.0))
    ax: Any = fig.add_subplot(projection="3d")
    pts, ok = ws.points, ws.feasible
    if (~ok).any():
        q = pts[~ok]
        ax.scatter(q[:, 0], q[:, 1], q[:, 2], s=2, c="0.8", alpha=0.25, label="no admissible tilt")
    if ok.any():
        p = pts[ok]
        sc = ax.scatter(p[:, 0], p[:, 1], p[:, 2], s=14, c=ws.tilt[ok], cmap="plasma", depthshade=False, label="feasible")
        fig.colorbar(sc, ax=ax, shrink=0.6, pad=0.1, label="tilt θ* (deg)")
    lo, hi = robot.frame
    for a, b in _box_edges(lo, hi):
        ax.plot(*zip(a, b), color="0.5", linewidth=0.6)
    ex = robot.exit_points
    ax.scatter(ex[:, 0], ex[:, 1], ex[:, 2], marker="^", s=40, c="tab:red", label="exit points")
    _equal_aspect(ax, np.minimum(lo, ex.min(axis=0)), np.maximum(hi, ex.max(axis=0)))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend(loc="upper left", fontsize=8)
    t = ws.tilt[ok]
    stats = f", θ* mean {t.mean():.2f}°, max {t.max():.2f}°" if ok.any() else ""
    ax.set_title(title or f"{robot.name}: arrangement {id}, equilibrium — N_S = {ws.n_feasible}/{len(ws)}{stats}")
    return fig


def arrangement(robot: Robot, id: int, *, title: Optional[str] = None) -> Figure:
    """The top plate of arrangement ``id`` (the paper's Fig. 6a).

    Left: the plate frame F1 seen from above, with every anchor candidate (loop anchors ●,
    single candidates ■, the chosen ones filled) and, for each cable, an arrow from its
    anchor towards its exit point (the plate at the centre of the grid box), labelled
    ``cable→exit``. Right: the robot in 3-D with the plate at the grid centre and the
    cables drawn to their exits.
    """
    arr = robot.arrangement(id)
    fig = _figure(figsize=(12.0, 5.5))
    ax2: Any = fig.add_subplot(1, 2, 1)
    ax3: Any = fig.add_subplot(1, 2, 2, projection="3d")
    b = robot.anchor_points
    rot = robot.rotation
    glo, ghi = robot.grid_box
    centre = 0.5 * (glo + ghi)
    exits = robot.exit_points
    used = set(arr.anchor_indices)
    roles = robot.anchor_roles
    radius = float(np.max(np.linalg.norm(b[:, :2], axis=1))) or 1.0
    ax2.add_patch(_circle(radius * 1.15))
    for k, (name, role) in enumerate(zip(robot.anchor_names, roles)):
        marker = "o" if role == "loop" else "s"
        face = "tab:blue" if k in used else "white"
        ax2.scatter([b[k, 0]], [b[k, 1]], marker=marker, s=60, facecolors=face, edgecolors="tab:blue", zorder=3)
        ax2.annotate(name, (b[k, 0], b[k, 1]), textcoords="offset points", xytext=(4, 4), fontsize=8)
    colors = _cable_colors(len(arr.cables))
    for i, (cable, k, e) in enumerate(zip(arr.cables, arr.anchor_indices, arr.exit_indices)):
        # Cable direction in F1: R^T (a_e - p - R b_k).
        d = rot.T @ (exits[e] - centre - rot @ b[k])
        d2 = d[:2] / (np.linalg.norm(d[:2]) or 1.0) * radius * 0.6
        ax2.annotate(
            "",
            xy=(b[k, 0] + d2[0], b[k, 1] + d2[1]),
            xytext=(b[k, 0], b[k, 1]),
            arrowprops={"arrowstyle": "->", "color": colors[i], "linewidth": 1.4},
        )
        ax2.annotate(
            f"{cable}→{robot.exit_names[e]}",
            (b[k, 0] + d2[0], b[k, 1] + d2[1]),
            fontsize=7,
            color=colors[i],
        )
    ax2.set_aspect("equal")
    lim = radius * 2.0
    ax2.set_xlim(-lim, lim)
    ax2.set_ylim(-lim, lim)
    ax2.set_xlabel("x₁ (m)")
    ax2.set_ylabel("y₁ (m)")
    ax2.set_title("top plate (F1): ● loop anchor, ■ single candidate, filled = used")
    # 3-D view.
    world = centre + (rot @ b.T).T
    ax3.scatter(world[:, 0], world[:, 1], world[:, 2], s=6, c="tab:blue")
    ax3.scatter(exits[:, 0], exits[:, 1], exits[:, 2], marker="^", s=30, c="tab:red")
    for name, e in zip(robot.exit_names, exits):
        ax3.text(e[0], e[1], e[2], f" {name}", fontsize=7, color="tab:red")
    for i, (k, e) in enumerate(zip(arr.anchor_indices, arr.exit_indices)):
        ax3.plot(*zip(world[k], exits[e]), color=colors[i], linewidth=1.0)
    lo, hi = robot.frame
    for a, c in _box_edges(lo, hi):
        ax3.plot(*zip(a, c), color="0.6", linewidth=0.5)
    _equal_aspect(ax3, np.minimum(lo, exits.min(axis=0)), np.maximum(hi, exits.max(axis=0)))
    ax3.set_xlabel("x (m)")
    ax3.set_ylabel("y (m)")
    ax3.set_zlabel("z (m)")
    ax3.set_title("plate at the grid centre")
    fig.suptitle(title or f"{robot.name}: arrangement {id} (singles {', '.join(arr.singles)})")
    return fig


def ranking_histogram(result: SearchResult, *, bins: int = 40, title: Optional[str] = None) -> Figure:
    """Histogram of the workspace ratio R_S over the arrangements of a search result.

    With ``top=K`` the result holds only the K best, and so does the histogram. The best
    arrangement's R_S is marked.
    """
    fig = _figure(figsize=(7.0, 4.5))
    ax: Any = fig.add_subplot()
    ratio = np.asarray(result.ratio)
    ax.hist(ratio, bins=bins, color="tab:blue", edgecolor="white")
    if len(ratio):
        ax.axvline(ratio.max(), color="tab:red", linestyle="--", linewidth=1.0, label=f"best R_S = {ratio.max():.3f}")
        ax.legend()
    ax.set_xlabel("workspace ratio R_S")
    ax.set_ylabel("arrangements")
    ax.set_yscale("log" if len(ratio) > 1000 else "linear")
    kind = f"top {result.top}" if result.top is not None else "all"
    ax.set_title(
        title
        or f"R_S of {len(result)} arrangements ({kind} of {result.n_arrangements}), {result.mode}, {result.n_points} points"
    )
    return fig


def _circle(r: float) -> Any:
    from matplotlib.patches import Circle

    return Circle((0.0, 0.0), r, fill=False, edgecolor="0.5", linestyle="--")


def _cable_colors(n: int) -> list[Any]:
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    return [cmap(i % 10) for i in range(n)]


def trajectory(result: TrajectoryResult, *, title: Optional[str] = None) -> Figure:
    """The tilt of the settled plate against time (the paper's Fig. 12) and the cable
    tensions against time, for a :meth:`Robot.trajectory` result; samples whose status is
    not ``"ok"`` are marked on the tilt curve."""
    fig = _figure(figsize=(9.0, 6.0))
    ax1: Any = fig.add_subplot(2, 1, 1)
    ax2: Any = fig.add_subplot(2, 1, 2, sharex=ax1)
    t = result.t
    ax1.plot(t, result.tilt, color="tab:purple", linewidth=1.2, label="tilt θ")
    bad = np.array([s != "ok" for s in result.status])
    if bad.any():
        ax1.scatter(t[bad], result.tilt[bad], s=6, c="tab:red", label="not ok (slack, over, unstable, lost)")
    ax1.set_ylabel("tilt θ (deg)")
    ax1.legend(loc="upper right", fontsize=8)
    ax1.grid(True, linewidth=0.3)
    colors = _cable_colors(len(result.cables))
    for k, name in enumerate(result.cables):
        ax2.plot(t, result.tensions[:, k], color=colors[k], linewidth=1.0, label=name)
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel("tension (N)")
    ax2.legend(loc="upper right", fontsize=7, ncol=4)
    ax2.grid(True, linewidth=0.3)
    ax1.set_title(
        title or f"{result.name} on arrangement {result.id}: max tilt {result.tilt.max():.2f}°"
    )
    return fig
