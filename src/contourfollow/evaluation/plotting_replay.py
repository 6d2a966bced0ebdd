"""The figure of a replay: laser end-points in the world frame with the recorded path coloured by the mode the
controller would have been in, and time plots of its estimates, its turn-rate command and the mode.

Imports matplotlib (the ``contourfollow[plot]`` extra) lazily, like :mod:`contourfollow.evaluation.plotting`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from contourfollow.evaluation.plotting import (
    MODE_COLOURS,
    MODE_LABELS,
    map_and_time_figure,
    mode_panel,
    omega_panel,
    require_matplotlib,
    save_figure,
)
from contourfollow.replay.run import ReplayResult

MAX_POINTS = 200_000


def _map(ax: Any, res: ReplayResult) -> None:
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    pts = res.endpoints_xy
    if pts.shape[0]:
        step = max(1, math.ceil(pts.shape[0] / MAX_POINTS))
        ax.scatter(pts[::step, 0], pts[::step, 1], s=0.6, c="0.35", alpha=0.6, linewidths=0, zorder=2, rasterized=True)
    idx = np.flatnonzero(res.used)
    xy = res.pose[idx, :2]
    if idx.size >= 2:
        segs = np.stack((xy[:-1], xy[1:]), axis=1)
        colours = [MODE_COLOURS.get(int(m), "grey") for m in res.mode[idx[:-1]]]
        ax.add_collection(LineCollection(segs, colors=colours, linewidths=1.6, zorder=4))  # type: ignore[arg-type]  # an (N, 2, 2) array is a sequence of segments
    handles = [Line2D([], [], color=MODE_COLOURS[m], lw=2, label=MODE_LABELS[m]) for m in MODE_COLOURS]
    handles.append(Line2D([], [], color="0.35", marker=".", ls="", ms=3, label="laser end-points"))
    if idx.size:
        ax.plot([xy[0, 0]], [xy[0, 1]], marker="o", color="black", ms=7, ls="", zorder=5)
        handles.append(Line2D([], [], color="black", marker="o", ls="", label="start"))
    ax.legend(handles=handles, loc="best", fontsize=8, framealpha=0.85)
    if idx.size:
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        half = 0.5 * float(max(hi - lo)) + max(3.0, 0.1 * float(max(hi - lo)))
        cx, cy = 0.5 * (lo + hi)
        ax.set_xlim(cx - half, cx + half)
        ax.set_ylim(cy - half, cy + half)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _time_plots(axes: list[Any], res: ReplayResult) -> None:
    p = res.params
    used = res.used
    t = res.t_s - (res.t_s[used][0] if used.any() else 0.0)
    t, mode = t[used], res.mode[used]
    kw = {"lw": 0.8, "marker": ".", "ms": 2.5}
    ax = axes[0]
    ax.plot(t, res.d000_m[used], color="0.5", label="perpendicular range d_000", **kw)
    ax.plot(t, res.d_wall_est_m[used], color="tab:orange", label="estimated distance", **kw)
    ax.axhline(p.d_des_m, color="black", lw=0.8, ls=":", label=f"d_des = {p.d_des_m:.2f} m")
    ax.set_ylim(0.0, max(3.0 * p.d_des_m, 1.0))
    ax.set_ylabel("distance (m)")
    ax.legend(loc="upper right", fontsize=7)
    ax = axes[1]
    ax.plot(
        t,
        np.degrees(res.raw_angle_mean_rad()[used]),
        color="0.6",
        ls="",
        marker=".",
        ms=3,
        label="raw (mean of the filter's beams)",
    )
    ax.plot(
        t, np.degrees(res.theta_wall_rad[used]), color="tab:purple", ls="", marker=".", ms=2.5, label="fused theta_wall"
    )
    ax.set_ylim(-185.0, 185.0)
    ax.set_yticks([-180, -90, 0, 90, 180])
    ax.set_ylabel("wall angle (deg)")
    ax.legend(loc="upper right", fontsize=7)
    omega_panel(axes[2], t, res.omega_cmd_radps[used], p.limits.omega_max_radps, "omega cmd (rad/s)", **kw)
    mode_panel(axes, t, mode, "t since the first scan (s)")


def plot_replay(res: ReplayResult, path: str | Path, dpi: int = 110) -> Path:
    """Write the replay figure (PNG) to ``path`` and return it.

    Examples
    --------
    >>> plot_replay(result, "plot.png")  # doctest: +SKIP
    """
    require_matplotlib()
    fig, ax_map, axes = map_and_time_figure()
    _map(ax_map, res)
    side = {1: "right", -1: "left"}.get(int(res.side_sign[res.used][0]) if res.used.any() else 0, "no")
    ax_map.set_title(
        f"replay of {res.name}: {int(res.used.sum())} of {res.n_scans} scans, {side} side, "
        f"d_des {res.params.d_des_m:.2f} m (open loop: the robot moves as recorded)",
        fontsize=10,
    )
    _time_plots(axes, res)
    return save_figure(fig, path, dpi)
