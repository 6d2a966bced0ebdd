"""The figure of a navigation run: the true path over the map, coloured by behaviour, with the start, the goal, the
m-line, the hit and leave points; and the distance to the goal over time."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from contourfollow.evaluation.plotting import _draw_map, require_matplotlib, save_figure

if TYPE_CHECKING:
    from contourfollow.scenarios.navigate import NavOutput

BEHAVIOUR_COLOURS = {0: "tab:blue", 1: "tab:orange", 2: "tab:green", 3: "tab:red"}
BEHAVIOUR_LABELS = {0: "towards the goal", 1: "following a contour", 2: "reached", 3: "unreachable"}


def plot_navigation(out: NavOutput, path: str | Path, dpi: int = 110) -> Path:
    """Write the figure of ``out`` (PNG) to ``path``; returns the path."""
    require_matplotlib()
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    r, m = out.result, out.metrics
    fig, (ax, ax_t) = plt.subplots(1, 2, figsize=(13, 6.5), gridspec_kw={"width_ratios": [1.6, 1]})
    _draw_map(ax, out.setup.env)
    xy = r.pose_true[:, :2]
    n = min(xy.shape[0], out.behaviours.size)
    if n >= 2:
        segs = np.stack((xy[: n - 1], xy[1:n]), axis=1)
        colours = [BEHAVIOUR_COLOURS.get(int(b), "grey") for b in out.behaviours[: n - 1]]
        ax.add_collection(LineCollection(segs, colors=colours, linewidths=2.0, zorder=4))  # type: ignore[arg-type]
    s, goal = out.start, out.goal_xy_m
    ax.plot([s.x_m, goal[0]], [s.y_m, goal[1]], ls="--", color="grey", lw=1.0, zorder=3)
    ax.plot([s.x_m], [s.y_m], marker="o", color="black", ms=8, ls="", zorder=6)
    ax.plot([goal[0]], [goal[1]], marker="*", color="gold", mec="black", ms=16, ls="", zorder=6)
    hits = np.array([e["true_xy_m"] for e in m["events"] if e["kind"] == "hit"]).reshape(-1, 2)
    leaves = np.array([e["true_xy_m"] for e in m["events"] if e["kind"] == "leave"]).reshape(-1, 2)
    ax.plot(hits[:, 0], hits[:, 1], marker="x", color="red", ms=9, mew=2, ls="", zorder=7)
    ax.plot(leaves[:, 0], leaves[:, 1], marker="^", color="green", ms=8, ls="", zorder=7)
    pts = np.vstack((xy[:n], [goal]))
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    half = 0.5 * float(max(hi - lo)) + 2.0
    c = 0.5 * (lo + hi)
    ax.set_xlim(c[0] - half, c[0] + half)
    ax.set_ylim(c[1] - half, c[1] + half)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    handles: list[Any] = [Line2D([], [], color=BEHAVIOUR_COLOURS[b], lw=2, label=BEHAVIOUR_LABELS[b]) for b in (0, 1)]
    handles += [
        Line2D([], [], color="grey", ls="--", label="m-line"),
        Line2D([], [], color="black", marker="o", ls="", label="start"),
        Line2D([], [], color="gold", mec="black", marker="*", ms=12, ls="", label="goal"),
        Line2D([], [], color="red", marker="x", mew=2, ls="", label="hit"),
        Line2D([], [], color="green", marker="^", ls="", label="leave"),
    ]
    ax.legend(handles=handles, loc="best", fontsize=8, framealpha=0.85)
    ax.set_title(
        f"{m['scenario']}, seed {m['seed']}, {m['strategy']}: {m['outcome']}, path {m['path_length_m']:.1f} m"
        + (f" (shortest {m['shortest_path_m']:.1f} m)" if m.get("shortest_path_m") else ""),
        fontsize=10,
    )
    t = r.t_s[:n]
    ax_t.plot(t, np.hypot(*(xy[:n] - np.asarray(goal)).T), color="black", lw=1.2, label="true")
    ax_t.plot(
        t, np.hypot(*(r.pose_odom[:n, :2] - np.asarray(goal)).T), color="tab:purple", lw=1.0, ls=":", label="odometry"
    )
    ax_t.set_xlabel("t (s)")
    ax_t.set_ylabel("distance to the goal (m)")
    ax_t.legend(fontsize=8)
    ax_t.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path, dpi)
