"""What the command line shows and writes: atomic output files, the progress bar, the summary tables.

``rich`` (the ``contourfollow[sim]`` extra) draws the progress bar and the tables; without it the same content is
printed as plain text. Tables go to stdout, the progress bar to stderr and only when stderr is a terminal, so
that piped or captured stdout holds just the summary.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

from contourfollow.controller.saturation import BoundReport
from contourfollow.evaluation.metrics import ErrorStats, Metrics
from contourfollow.io.files import atomic_path  # noqa: F401 (re-exported for the commands)


def _have_rich() -> bool:
    try:
        import rich  # noqa: F401
    except ImportError:
        return False
    return True


class Progress:
    """A progress callback (fraction 0..1) that shows a bar on stderr once work has taken ``delay_s``.

    Nothing is drawn when ``stream`` is not a terminal (tests, pipes, CI logs) or when ``enabled`` is False.
    Use as a context manager so that the bar is always closed.
    """

    def __init__(
        self, description: str, *, delay_s: float = 1.0, stream: IO[str] | None = None, enabled: bool | None = None
    ) -> None:
        self.description = description
        self.delay_s = delay_s
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = bool(isatty and isatty()) if enabled is None else enabled
        self._t0 = time.monotonic()
        self._bar: Any = None
        self._task: Any = None
        self._plain = False

    def __enter__(self) -> Progress:
        self._t0 = time.monotonic()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        if self._bar is None and not self._plain:
            if time.monotonic() - self._t0 < self.delay_s or fraction >= 1.0:
                return
            self._start()
        if self._bar is not None:
            self._bar.update(self._task, completed=100.0 * fraction)
        else:
            self.stream.write(f"\r{self.description}: {100.0 * fraction:5.1f} %")
            self.stream.flush()

    def _start(self) -> None:
        if _have_rich():
            from rich.console import Console
            from rich.progress import BarColumn, TextColumn, TimeRemainingColumn
            from rich.progress import Progress as RichProgress

            self._bar = RichProgress(
                TextColumn("{task.description}"),
                BarColumn(),
                TextColumn("{task.percentage:>5.1f} %"),
                TimeRemainingColumn(),
                console=Console(file=self.stream),
                transient=True,
            )
            self._bar.start()
            self._task = self._bar.add_task(self.description, total=100.0)
        else:
            self._plain = True

    def close(self) -> None:
        """Remove the bar (idempotent)."""
        if self._bar is not None:
            self._bar.stop()
            self._bar = None
        elif self._plain:
            self.stream.write("\r" + " " * (len(self.description) + 10) + "\r")
            self.stream.flush()
            self._plain = False


def _mm(stats: ErrorStats) -> str:
    if stats.n == 0 or not math.isfinite(stats.mean):
        return "n/a (no samples)"
    return f"{1e3 * stats.mean:.1f} / {1e3 * stats.p95:.1f} / {1e3 * stats.max:.1f} mm  (n = {stats.n})"


def _share(fraction: float, n_steps: int) -> str:
    if not math.isfinite(fraction):
        return "n/a"
    return f"{100.0 * fraction:.2f} % of steps ({round(fraction * n_steps)} of {n_steps})"


def _num(value: float, fmt: str, unit: str) -> str:
    return f"{value:{fmt}} {unit}" if math.isfinite(value) else "n/a"


def summary_rows(
    m: Metrics, *, omega_max_radps: float, n_steps: int, outputs: Sequence[tuple[str, Path]], d_des_m: float
) -> list[tuple[str, str]]:
    """(label, value) rows of the run summary."""
    t = m.time_in_mode_s
    rows = [
        ("scenario", m.scenario),
        ("seed", str(m.seed)),
        ("duration", f"{m.duration_s:g} s"),
        ("side", m.side),
        ("desired distance", f"{d_des_m:g} m"),
        (
            "collided",
            f"{'yes' if m.collided else 'no'} ({m.collisions} collision{'s' if m.collisions != 1 else ''}: "
            f"{m.collisions_robot_moving} robot moving, {m.collisions_robot_stopped} robot stopped)",
        ),
        ("min clearance", _num(m.min_clearance_m, ".3f", "m")),
        ("settled error mean/p95/max", _mm(m.distance_error_m)),
        ("all wall-following error mean/p95/max", _mm(m.distance_error_all_m)),
        ("settled share", _share(m.settled_fraction, n_steps)),
        ("time wall following", f"{t.get('wall_following', 0.0):.1f} s"),
        ("time re-orientation", f"{t.get('reorientation', 0.0):.1f} s"),
        ("time circle", f"{t.get('circle', 0.0):.1f} s"),
    ]
    if t.get("stopped", 0.0) > 0:
        rows.append(("time stopped", f"{t['stopped']:.1f} s"))
    rows += [
        ("switches", str(m.switches)),
        ("max |omega|", f"{m.max_abs_omega_radps:.3f} rad/s (limit {omega_max_radps:g})"),
        ("saturated steps", f"{m.saturated_steps} of {n_steps}"),
        ("path length", _num(m.path_length_m, ".2f", "m")),
        ("mean speed", _num(m.mean_speed_mps, ".3f", "m/s")),
        ("at top speed", _num(100.0 * m.top_speed_share, ".1f", "% of steps")),
    ]
    if math.isfinite(m.laps):
        rows.append(("laps", f"{m.laps:.2f}"))
    if math.isfinite(m.time_per_lap_s):
        rows.append(("time per lap", f"{m.time_per_lap_s:.1f} s"))
    verdict = m.extra.get("acceptance")
    if verdict is not None:
        text = "passed" if verdict["passed"] else "FAILED: " + "; ".join(verdict["failures"])
        rows.append(
            (
                "acceptance",
                text
                + ("" if verdict["progress_judged"] else " (progress and whole-run criteria not judged: --duration)"),
            )
        )
    rows += [(name, str(path)) for name, path in outputs]
    return rows


def print_table(title: str, rows: Sequence[tuple[str, str]], stream: IO[str] | None = None) -> None:
    """A two-column table on ``stream`` (stdout): rich when installed, else aligned plain text."""
    stream = sys.stdout if stream is None else stream
    if _have_rich():
        from rich.console import Console
        from rich.table import Table

        table = Table(title=title, show_header=False, title_justify="left")
        table.add_column("what", style="bold", no_wrap=True)
        table.add_column("value", overflow="fold")
        for label, value in rows:
            table.add_row(label, value)
        # never fold a path in a log or a pipe
        need = max((len(a) for a, _ in rows), default=0) + max((len(b) for _, b in rows), default=0) + 8
        width = None if getattr(stream, "isatty", lambda: False)() else max(120, need)
        Console(file=stream, width=width, highlight=False).print(table)
        return
    wide = max((len(label) for label, _ in rows), default=0)
    stream.write(f"{title}\n")
    for label, value in rows:
        stream.write(f"  {label:<{wide}}  {value}\n")
    stream.flush()


def speed_lines(table: list[tuple[float, float]], accel_mps2: float | None, dt_s: float) -> list[str]:
    """``label: value`` lines of the speed each path radius is followed at (``table``: saturation.speed_table),
    and the distance to stop from it at ``accel_mps2`` (after one control period)."""
    from contourfollow.controller.laws import stopping_distance

    out = []
    for radius, v in table:
        where = "straight wall" if math.isinf(radius) else f"path radius {radius:g} m"
        stop = "" if accel_mps2 is None else f", stops in {stopping_distance(v, accel_mps2, dt_s):.2f} m"
        out.append(f"speed on a {where}: {v:.3f} m/s{stop}")
    return out


def bound_lines(
    preset_name: str,
    r: BoundReport,
    K_theta_radps: float,
    k_theta_per_rad: float,
    k1_per_m2: float,
    d_s_m: float,
    d_des_m: float,
) -> list[str]:
    """Plain ``label: value`` lines of a gain check (grep-friendly, also read by scripts).

    The minimum wall radius is the radius of the robot's path; round a convex object followed at ``d_des_m`` the
    object's own radius is that less d_des.
    """
    need = r.heading_term_radps + r.distance_term_radps
    if not math.isfinite(r.min_wall_radius_m):
        radius, smallest = "inf (no curvature admitted)", "none (no curvature admitted)"
    else:
        radius = f"{r.min_wall_radius_m:.3f} m"
        smallest = (
            "any radius"
            if r.min_wall_radius_m <= d_des_m
            else f"radius {r.min_wall_radius_m - d_des_m:.3f} m (round a smaller one the robot passes wide)"
        )
    return [
        f"preset: {preset_name}",
        f"gains: K = {K_theta_radps:.4g} rad/s, k = {k_theta_per_rad:.4g} /rad, k1 = {k1_per_m2:.4g} /m^2, "
        f"d_s = {d_s_m:.4g} m",
        f"omega_max: {r.omega_max_radps:.3f} rad/s",
        f"speed v: {r.v_max_mps:.3f} m/s",
        f"heading term K: {r.heading_term_radps:.3f} rad/s",
        f"distance term k1 d_s v: {r.distance_term_radps:.3f} rad/s",
        f"K + k1 d_s v: {need:.3f} rad/s",
        f"saturation-free: {'yes' if r.saturation_free else 'no'} (eq. 24: omega_max >= K + k1 d_s v)",
        f"admissible |theta_wall'|: {r.admissible_wall_rate_radps:.3f} rad/s (eq. 26: omega_max - K - k1 d_s v)",
        f"minimum wall radius: {radius}",
        f"smallest round object at d_des {d_des_m:.3f} m: {smallest}",
        f"natural frequency: {r.natural_frequency_radps:.3f} rad/s (linearisation: sqrt(k1) v)",
        f"damping ratio: {r.damping_ratio:.3f} (K k / (2 sqrt(k1) v))",
    ]


def print_columns(
    title: str, headers: Sequence[str], rows: Sequence[Sequence[str]], stream: IO[str] | None = None
) -> None:
    """A table with a header row on ``stream`` (stdout): rich when installed, else aligned plain text."""
    stream = sys.stdout if stream is None else stream
    if _have_rich():
        from rich.console import Console
        from rich.table import Table

        table = Table(title=title, title_justify="left")
        for h in headers:
            table.add_column(h, overflow="fold")
        for row in rows:
            table.add_row(*row)
        width = None if getattr(stream, "isatty", lambda: False)() else 400  # a file or a pipe: no folding
        Console(file=stream, width=width, highlight=False).print(table)
        return
    widths = [max([len(h)] + [len(r[i]) for r in rows]) for i, h in enumerate(headers)]
    stream.write(f"{title}\n")
    for line in (headers, *rows):
        stream.write("  ".join(f"{c:<{w}}" for c, w in zip(line, widths, strict=False)).rstrip() + "\n")
    stream.flush()
