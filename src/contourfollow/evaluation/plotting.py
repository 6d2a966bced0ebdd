"""Plots of a scenario run: the map, the path coloured by mode, the laser contour and time plots; an animated GIF.

The only module that imports matplotlib (the ``contourfollow[plot]`` extra), lazily and with the ``Agg`` backend.
Figures are built with :class:`matplotlib.figure.Figure` directly (no pyplot state), so nothing leaks between runs.

Examples
--------
>>> from contourfollow.scenarios import load
>>> from contourfollow.scenarios.runner import run
>>> out = run(load("straight-wall"), 0, duration_s=10)  # doctest: +SKIP
>>> plot_run(out, "plot.png")  # doctest: +SKIP
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from contourfollow.errors import InputError
from contourfollow.types import Mode

if TYPE_CHECKING:
    from contourfollow.scenarios.runner import RunOutput

MODE_COLOURS: dict[int, str] = {
    int(Mode.WALL_FOLLOWING): "tab:blue",
    int(Mode.REORIENTATION): "tab:orange",
    int(Mode.CIRCLE): "tab:green",
    int(Mode.STOPPED): "tab:red",
}
MODE_LABELS: dict[int, str] = {
    int(Mode.WALL_FOLLOWING): "wall following",
    int(Mode.REORIENTATION): "re-orientation",
    int(Mode.CIRCLE): "circle",
    int(Mode.STOPPED): "stopped",
}
MAX_SCAN_POINTS = 20000


def require_matplotlib() -> Any:
    """Import matplotlib with the Agg backend; a missing package is an :class:`InputError` naming the extra."""
    try:
        import matplotlib
    except ImportError:
        raise InputError(
            "plots need matplotlib; install the extra: pip install 'contourfollow[plot]' (or pass --no-plot)"
        ) from None
    matplotlib.use("Agg")
    return matplotlib


def _view_limits(out: RunOutput) -> tuple[float, float, float, float]:
    """Map window around the path (and, within reach, the contour), at least 2 m around the path."""
    xy = out.result.pose_true[:, :2]
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    if xy.size == 0:
        xy = np.array([[out.start.x_m, out.start.y_m]])
    x0, y0 = xy.min(axis=0)
    x1, y1 = xy.max(axis=0)
    margin = max(2.0, 0.15 * max(x1 - x0, y1 - y0), 2.0 * out.params.d_des_m)
    half = 0.5 * max(x1 - x0, y1 - y0) + margin  # a square window: the map axes keep their box
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    return float(cx - half), float(cx + half), float(cy - half), float(cy + half)


def _draw_map(ax: Any, env: Any) -> None:
    """Segment worlds as black lines; occupancy grids as an image (row 0 = lowest y)."""
    from matplotlib.collections import LineCollection

    segments = getattr(env, "segments", None)
    occupied = getattr(env, "occupied", None)
    if segments is not None:
        segs = np.asarray(segments, dtype=float).reshape(-1, 2, 2)
        ax.add_collection(LineCollection(segs, colors="black", linewidths=1.5, zorder=2))  # type: ignore[arg-type]  # an (N, 2, 2) array is a sequence of segments
    elif occupied is not None:
        occ = np.asarray(occupied, dtype=bool)
        res = float(env.resolution_m)
        ox, oy = (float(v) for v in env.origin_xy)
        h, w = occ.shape
        ax.imshow(
            occ,
            origin="lower",
            cmap="Greys",
            vmin=0,
            vmax=1.6,
            interpolation="nearest",
            extent=(ox, ox + w * res, oy, oy + h * res),
            zorder=1,
        )


def _draw_path(ax: Any, out: RunOutput) -> None:
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    r = out.result
    xy = r.pose_true[:, :2]
    if xy.shape[0] >= 2:
        segs = np.stack((xy[:-1], xy[1:]), axis=1)
        colours = [MODE_COLOURS.get(int(m), "grey") for m in r.mode[:-1]]
        ax.add_collection(LineCollection(segs, colors=colours, linewidths=2.0, zorder=4))  # type: ignore[arg-type]  # an (N, 2, 2) array is a sequence of segments
    handles = [Line2D([], [], color=MODE_COLOURS[m], lw=2, label=MODE_LABELS[m]) for m in MODE_COLOURS]
    handles.append(Line2D([], [], color="grey", marker=".", ls="", ms=3, label="laser contour"))
    s = out.start
    ax.plot([s.x_m], [s.y_m], marker="o", color="black", ms=7, zorder=5, ls="")
    ax.annotate(
        "",
        xy=(s.x_m + 0.6 * math.cos(s.theta_rad), s.y_m + 0.6 * math.sin(s.theta_rad)),
        xytext=(s.x_m, s.y_m),
        arrowprops={"arrowstyle": "->", "color": "black", "lw": 1.5},
        zorder=5,
    )
    handles.append(Line2D([], [], color="black", marker="o", ls="", label="start"))
    if r.collided and xy.shape[0]:
        ax.plot([xy[-1, 0]], [xy[-1, 1]], marker="x", color="red", ms=10, mew=2.5, zorder=6, ls="")
        handles.append(Line2D([], [], color="red", marker="x", ls="", mew=2.5, label="collision"))
    ax.legend(handles=handles, loc="best", fontsize=8, framealpha=0.85)


def _subsample(points: np.ndarray, most: int) -> np.ndarray:
    step = max(1, math.ceil(points.shape[0] / most))
    return points[::step]


def _map_axes(ax: Any, out: RunOutput, with_points: bool = True) -> tuple[float, float, float, float]:
    _draw_map(ax, out.env)
    if with_points and out.result.scan_points_xy.size:
        pts = _subsample(np.asarray(out.result.scan_points_xy), MAX_SCAN_POINTS)
        ax.scatter(pts[:, 0], pts[:, 1], s=1.0, c="grey", alpha=0.5, linewidths=0, zorder=3, rasterized=True)
    lim = _view_limits(out)
    ax.set_xlim(lim[0], lim[1])
    ax.set_ylim(lim[2], lim[3])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    return lim


def _time_plots(axes: list[Any], out: RunOutput) -> None:
    r, p = out.result, out.params
    t = r.t_s
    ax = axes[0]
    ax.plot(t, r.d_wall_est_m, color="tab:orange", lw=0.9, label="estimated distance")
    ax.plot(t, r.true_distance_m, color="tab:blue", lw=1.2, label="true distance")
    ax.axhline(p.d_des_m, color="black", lw=0.8, ls=":", label=f"d_des = {p.d_des_m:g} m")
    finite = r.true_distance_m[np.isfinite(r.true_distance_m)]
    top = max(2.5 * p.d_des_m, 1.2 * float(np.percentile(finite, 99)) if finite.size else 0.0)
    ax.set_ylim(0.0, top)  # estimate spikes at corners would otherwise flatten the interesting part
    ax.set_ylabel("distance (m)")
    ax.legend(loc="upper right", fontsize=7)
    ax = axes[1]
    ax.plot(t, np.degrees(r.theta_err_rad), color="tab:purple", lw=1.0)
    ax.axhline(0.0, color="black", lw=0.6, ls=":")
    ax.set_ylabel("theta~ (deg)")
    omega_panel(axes[2], t, r.omega_cmd_radps, p.limits.omega_max_radps, "omega (rad/s)", lw=1.0, label="omega command")
    mode_panel(axes, t, r.mode, "t (s)")


def omega_panel(
    ax: Any, t: np.ndarray, omega_radps: np.ndarray, omega_max_radps: float, ylabel: str, **style: Any
) -> None:
    """The turn-rate command (green, ``style``: line keywords) between dashed red lines at +-omega_max."""
    ax.plot(t, omega_radps, color="tab:green", **style)
    for sign in (1.0, -1.0):
        ax.axhline(sign * omega_max_radps, color="tab:red", lw=0.8, ls="--")
    ax.set_ylabel(ylabel)
    ax.set_ylim(-1.15 * omega_max_radps, 1.15 * omega_max_radps)


def mode_panel(axes: list[Any], t: np.ndarray, mode: np.ndarray, xlabel: str) -> None:
    """The mode as a step line in the last of the time panels ``axes``; a grid on all, time labels on the last."""
    ax = axes[-1]
    ax.step(t, mode, where="post", color="black", lw=1.0)
    ax.set_yticks(list(MODE_LABELS))
    ax.set_yticklabels([MODE_LABELS[m] for m in MODE_LABELS], fontsize=7)
    ax.set_ylim(-0.4, 3.4)
    ax.set_xlabel(xlabel)
    for a in axes:
        a.grid(True, lw=0.3, alpha=0.6)
    for a in axes[:-1]:
        a.tick_params(labelbottom=False)


def map_and_time_figure() -> tuple[Any, Any, list[Any]]:
    """A summary figure (matplotlib already loaded): the map axes on the left, four time panels sharing the time
    axis on the right. Returns ``(figure, map axes, time axes)``."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(14.0, 8.0), layout="constrained")
    grid = fig.add_gridspec(4, 2, width_ratios=(1.15, 1.0))
    ax_map = fig.add_subplot(grid[:, 0])
    first = fig.add_subplot(grid[0, 1])
    return fig, ax_map, [first] + [fig.add_subplot(grid[i, 1], sharex=first) for i in range(1, 4)]


def save_figure(fig: Any, path: str | Path, dpi: int) -> Path:
    """Write ``fig`` to ``path`` in the format of its suffix (PNG when it has none) and return the path."""
    path = Path(path)
    fig.savefig(path, dpi=dpi, format=path.suffix.lstrip(".") or "png")
    return path


def plot_run(out: RunOutput, path: str | Path, dpi: int = 110) -> Path:
    """Write the summary figure of a run (PNG): map with path and laser contour, and four time plots.

    Parameters
    ----------
    out : RunOutput
        What :func:`contourfollow.scenarios.runner.run` returned.
    path : str or Path
        Output file; the format follows the suffix (``.png`` normally).
    dpi : int
        Resolution of the figure.

    Returns
    -------
    Path
        The file written.
    """
    require_matplotlib()
    fig, ax_map, axes = map_and_time_figure()
    _map_axes(ax_map, out)
    _draw_path(ax_map, out)
    m = out.metrics
    ax_map.set_title(
        f"{out.scenario.name}, seed {m.seed}: {m.duration_s:g} s, {m.side} side, "
        f"{'collided' if m.collided else 'no collision'}",
        fontsize=10,
    )
    _time_plots(axes, out)
    return save_figure(fig, path, dpi)


def _palette_of(rgb: np.ndarray) -> Any:
    """An image holding ``rgb`` and swatches of the mode colours blended with white (the anti-aliased edges)."""
    from matplotlib.colors import to_rgb
    from PIL import Image

    blends = np.linspace(0.0, 1.0, 8)
    swatch = np.array(
        [[(1.0 - a) * np.ones(3) + a * np.array(to_rgb(c)) for a in blends] for c in MODE_COLOURS.values()]
    )
    tile = np.repeat(np.repeat((swatch * 255).round().astype(np.uint8), 16, axis=0), 16, axis=1)
    strip = np.full((tile.shape[0], rgb.shape[1], 3), 255, np.uint8)
    strip[:, : min(tile.shape[1], rgb.shape[1])] = tile[:, : rgb.shape[1]]
    return Image.fromarray(np.concatenate((rgb, strip, strip, strip), axis=0))


def animate_run(out: RunOutput, path_gif: str | Path, fps: int = 10, max_frames: int = 300, dpi: int = 72) -> Path:
    """Write an animated GIF of the run: the map, the robot disc with its heading and the path so far.

    At most ``max_frames`` frames, evenly spaced over the run, ``fps`` frames per second of GIF. The static map
    is rendered once and the moving artists are blitted onto it (a full redraw per frame, as
    ``matplotlib.animation.PillowWriter`` does, costs about ten times more); frames are written with Pillow.
    """
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle
    from PIL import Image

    if not (isinstance(fps, int) and fps > 0 and isinstance(max_frames, int) and max_frames > 0):
        raise InputError(f"fps and max_frames of animate_run must be ints > 0; got {fps!r}, {max_frames!r}")
    r = out.result
    path = Path(path_gif)
    n = r.n_steps
    frames = np.unique(np.linspace(0, max(n - 1, 0), min(max_frames, max(n, 1))).round().astype(int))
    fig = Figure(figsize=(6.0, 6.0), dpi=dpi, layout="constrained")
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    _map_axes(ax, out, with_points=False)
    ax.set_title(out.scenario.name, fontsize=10)
    canvas.draw()
    fig.set_layout_engine("none")
    background = canvas.copy_from_bbox(fig.bbox)
    xy = r.pose_true
    (trail,) = ax.plot([], [], color="0.35", lw=1.5, zorder=4, animated=True)
    disc = Circle((out.start.x_m, out.start.y_m), r.radius_m, fc="none", ec="black", lw=1.5, zorder=5, animated=True)
    ax.add_patch(disc)
    (heading,) = ax.plot([], [], color="black", lw=1.5, zorder=5, animated=True)
    label = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=8, animated=True)
    images: list[Any] = []
    palette: Any = None
    for i in frames if n else []:
        x, y, th = (float(v) for v in xy[i])
        trail.set_data(xy[: i + 1, 0], xy[: i + 1, 1])
        disc.center = (x, y)
        disc.set_edgecolor(MODE_COLOURS.get(int(r.mode[i]), "grey"))
        heading.set_data([x, x + r.radius_m * math.cos(th)], [y, y + r.radius_m * math.sin(th)])
        label.set_text(f"t = {r.t_s[i]:.1f} s  {MODE_LABELS.get(int(r.mode[i]), '?')}")
        canvas.restore_region(background)
        for artist in (trail, disc, heading, label):
            ax.draw_artist(artist)
        frame = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3].copy())
        if palette is None:  # one adaptive palette for all frames: per-frame quantizing dominates the time
            palette = _palette_of(np.asarray(frame)).quantize(colors=256)
        images.append(frame.quantize(palette=palette, dither=Image.Dither.NONE))
    if not images:
        canvas.draw()
        images.append(Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3].copy()))
    images[0].save(path, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
    return path


def plot_metric_vs_level(
    series: dict[str, dict[str, tuple[list[float], list[float]]]],
    label: str,
    baseline: float,
    path: str | Path,
    dpi: int = 90,
) -> Path:
    """One sweep metric against each fault's level: a panel per fault, a line per scenario (``all`` in black).

    ``series[fault][scenario] = (levels, values)``; ``baseline`` (the value with no fault) is a dashed line.
    """
    require_matplotlib()
    from matplotlib.figure import Figure

    path = Path(path)
    faults = list(series)
    cols = min(4, max(1, len(faults)))
    rows = max(1, math.ceil(len(faults) / cols))
    fig = Figure(figsize=(3.6 * cols, 2.8 * rows + 0.6), layout="constrained")
    fig.suptitle(label)
    for i, fault in enumerate(faults):
        ax = fig.add_subplot(rows, cols, i + 1)
        for scen, (x, y) in series[fault].items():
            style = (
                {"color": "black", "linewidth": 2.0, "zorder": 3} if scen == "all" else {"linewidth": 1.0, "alpha": 0.8}
            )
            ax.plot(x, y, marker="o", markersize=3, label=scen, **style)
        if math.isfinite(baseline):
            ax.axhline(baseline, color="grey", linestyle="--", linewidth=1.0, label="no fault")
        ax.set_title(fault, fontsize=9)
        ax.tick_params(labelsize=7)
        ax.grid(True, alpha=0.3)
        if i == 0:
            handles, labels = ax.get_legend_handles_labels()
    if faults:
        fig.legend(handles, labels, fontsize=7, loc="lower right", ncol=2)
    return save_figure(fig, path, dpi)


def plot_path_overlay(
    env: Any,
    panels: list[tuple[str, dict[str, tuple[np.ndarray, bool]]]],
    path: str | Path,
    title: str = "",
    dpi: int = 90,
) -> Path:
    """Write a figure of one world with several runs' paths overlaid, one panel per entry of ``panels``.

    Parameters
    ----------
    env : Environment
        The world (segments or occupancy grid) drawn under the paths.
    panels : list of (panel title, {label: (path_xy (n, 2), collided)})
        The same labels get the same colour in every panel; a collided path ends with a red cross.
    path : str or Path
        Output file (PNG).
    """
    require_matplotlib()
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    labels = list(dict.fromkeys(label for _, runs in panels for label in runs))
    palette = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")
    colours = {label: palette[i % len(palette)] for i, label in enumerate(labels)}  # red marks collisions
    n = max(1, len(panels))
    everything = [np.asarray(xy, dtype=float).reshape(-1, 2) for _, runs in panels for xy, _ in runs.values()]
    allxy = np.concatenate(everything) if everything else np.zeros((1, 2))
    allxy = allxy[np.all(np.isfinite(allxy), axis=1)]
    if not allxy.size:
        allxy = np.zeros((1, 2))
    lo, hi = allxy.min(axis=0) - 1.0, allxy.max(axis=0) + 1.0  # every path with a metre around it,
    if hasattr(env, "bounds"):  # but not far beyond the world (a robot that drove off would shrink it to a dot)
        x0, y0, x1, y1 = env.bounds()
        lo = np.maximum(lo, np.array([x0, y0]) - 1.5)
        hi = np.minimum(hi, np.array([x1, y1]) + 1.5)
    width, height = float(hi[0] - lo[0]), float(hi[1] - lo[1])
    wide = width > 2.0 * height  # a corridor: panels one above the other
    if wide:
        fig = Figure(figsize=(13.0, n * max(2.2, 13.0 * height / width) + 1.0), layout="constrained")
    else:
        fig = Figure(figsize=(5.0 * n, 5.0 * max(0.5, height / width) + 0.9), layout="constrained")
    for k, (panel_title, runs) in enumerate(panels):
        ax = fig.add_subplot(n, 1, k + 1) if wide else fig.add_subplot(1, n, k + 1)
        _draw_map(ax, env)
        for label, (xy, collided) in runs.items():
            xy = np.asarray(xy, dtype=float).reshape(-1, 2)
            if not len(xy):
                continue
            ax.plot(xy[:, 0], xy[:, 1], color=colours[label], lw=1.4, alpha=0.85, zorder=4)
            ax.plot(xy[:1, 0], xy[:1, 1], marker="o", color="black", ms=4, zorder=5, ls="")
            if collided:
                ax.plot(xy[-1:, 0], xy[-1:, 1], marker="x", color="red", ms=9, mew=2.2, zorder=6, ls="")
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal", adjustable="box")
        ax.set_title(panel_title, fontsize=10)
        if wide or k == 0:
            ax.set_ylabel("y (m)")
        if not wide or k == n - 1:
            ax.set_xlabel("x (m)")
    handles = [Line2D([], [], color=colours[label], lw=2, label=label) for label in labels]
    handles += [
        Line2D([], [], color="black", marker="o", ls="", ms=4, label="start"),
        Line2D([], [], color="red", marker="x", ls="", mew=2.2, label="collision"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 6), fontsize=8)
    if title:
        fig.suptitle(title, fontsize=11)
    return save_figure(fig, path, dpi)
