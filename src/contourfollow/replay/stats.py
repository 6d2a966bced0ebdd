"""Metrics of a replay: behaviour timeline, and what the wall-angle filter buys along straight stretches.

**Straight stretch** (:class:`StraightRule`, defaults in brackets): a run of at least ``min_scans`` [5]
consecutive scans (a skipped scan ends a run) in which every scan

* sees the wall on the followed side with at least ``min_beams`` [16] of the filter's beams (10..30 deg: 21),
* has its wall end-points (beams 0..30 deg) on a line: total-least-squares RMS residual <= ``max_line_rms_m``
  [0.03 m; on the shared logs the residuals of walls seen whole lie below 0.01 m (Intel) and 0.03 m (ACES, a
  noisier scanner), those of corners and clutter above 0.05 m],
* was taken after a heading change of at most ``max_heading_change_rad`` [0.2 rad] since the previous scan (the
  robot is not turning; the shared logs are SLAM key frames 0.7-1 m and 10-20 degrees apart), and
* has that line's world direction within ``max_wall_turn_rad`` [0.1 rad] of the run's first scan (so a run stays on
  one straight wall: gently curved walls, as in the corrected Intel log, are cut into short pieces or dropped).

**Spread** of an angle along the stretches: the root mean square, over all samples of all stretches, of each
sample's deviation from the circular mean of its own stretch. Four angles are compared:
``raw_beam`` (every per-beam wall angle of eq. 3 that the filter is fed), ``raw_scan_mean`` (the circular mean of
one scan's beams), ``line_fit`` (the direction of the scan's TLS line through beams 0..30) and ``fused`` (the
filter's theta_wall). The fused angle comes from a fresh :class:`ContourFollower` started at each stretch's first
scan with the replay's side and parameters, i.e. as if wall following (and with it the filter) began there; the
replay's own estimate in those scans is reported beside it (``replay_fused``) over the scans where the replay was
wall following, since outside wall following the filter is not reset onto the wall and may hold an old one.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.geometry import circular_mean, wrap_angle
from contourfollow.errors import InputError
from contourfollow.io.recording import Recording
from contourfollow.replay.run import SKIPPED, ReplayResult, mode_name
from contourfollow.types import Mode, Side


@dataclass(frozen=True)
class StraightRule:
    """When consecutive scans form a straight stretch (see the module docstring)."""

    min_scans: int = 5
    min_beams: int = 16
    max_line_rms_m: float = 0.03
    max_heading_change_rad: float = 0.2
    max_wall_turn_rad: float = 0.1

    def __post_init__(self) -> None:
        for name in ("min_scans", "min_beams"):
            if int(getattr(self, name)) < 1:
                raise InputError(f"{name} of StraightRule must be >= 1; got {getattr(self, name)}")
        for name in ("max_line_rms_m", "max_heading_change_rad", "max_wall_turn_rad"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value > 0.0):
                raise InputError(f"{name} of StraightRule must be > 0; got {value}")


def straight_scans(res: ReplayResult, rule: StraightRule) -> np.ndarray:
    """Per scan: whether it passes the per-scan tests of the rule (beams, line residual, heading change)."""
    beams = np.isfinite(res.raw_angles_rad).sum(axis=1)
    with np.errstate(invalid="ignore"):
        return (
            res.used
            & (beams >= rule.min_beams)
            & (res.line_rms_m <= rule.max_line_rms_m)
            & (res.heading_change_rad <= rule.max_heading_change_rad)
        )


def straight_stretches(res: ReplayResult, rule: StraightRule | None = None) -> list[tuple[int, int]]:
    """Straight stretches as ``(first, stop)`` row ranges (``stop`` exclusive), in time order."""
    rule = rule or StraightRule()
    ok = straight_scans(res, rule)
    out: list[tuple[int, int]] = []
    i, n = 0, res.n_scans
    while i < n:
        if not ok[i]:
            i += 1
            continue
        j = i + 1
        while (
            j < n
            and ok[j]
            and abs(float(wrap_angle(res.line_angle_rad[j] - res.line_angle_rad[i]))) <= rule.max_wall_turn_rad
        ):
            j += 1
        if j - i >= rule.min_scans:
            out.append((i, j))
        i = j
    return out


def stretch_mask(res: ReplayResult, rule: StraightRule | None = None) -> np.ndarray:
    """Per scan: whether it belongs to a straight stretch."""
    mask = np.zeros(res.n_scans, bool)
    for a, b in straight_stretches(res, rule):
        mask[a:b] = True
    return mask


def _deviations(angles: np.ndarray) -> np.ndarray:
    a = np.asarray(angles, dtype=float).ravel()
    a = a[np.isfinite(a)]
    if not a.size:
        return a
    return np.asarray(wrap_angle(a - circular_mean(np.ascontiguousarray(a, dtype=float), a.size)), dtype=float)


def _spread_deg(groups: list[np.ndarray]) -> tuple[float, int]:
    dev = np.concatenate([_deviations(g) for g in groups]) if groups else np.empty(0)
    return (math.degrees(math.sqrt(float(np.mean(dev**2)))) if dev.size else math.nan), int(dev.size)


def fresh_fused(recording: Recording, res: ReplayResult, first: int, stop: int) -> np.ndarray:
    """theta_wall of a new follower (the replay's parameters and side) stepped over scans ``first..stop-1``."""
    side = Side.RIGHT if int(res.side_sign[first]) >= 0 else Side.LEFT
    follower = ContourFollower(dataclasses.replace(res.params, side=side.value))
    out = np.full(stop - first, np.nan)
    for k, i in enumerate(range(first, stop)):
        scan = recording.scans[i]
        pose = recording.pose_at(i)
        assert pose is not None  # straight scans are used scans
        _, st = follower.step(scan, pose, scan.stamp_s)
        if st.estimate is not None:
            out[k] = st.estimate.theta_wall_rad
    return out


def filter_benefit(recording: Recording, res: ReplayResult, rule: StraightRule | None = None) -> dict[str, Any]:
    """Spreads of the raw and fused wall angles along the straight stretches (degrees; see the module docstring)."""
    rule = rule or StraightRule()
    stretches = straight_stretches(res, rule)
    raw = [res.raw_angles_rad[a:b] for a, b in stretches]
    scan_mean = [res.raw_angle_mean_rad()[a:b] for a, b in stretches]
    line = [res.line_angle_rad[a:b] for a, b in stretches]
    fused = [fresh_fused(recording, res, a, b) for a, b in stretches]
    wf = [np.where(res.mode[a:b] == int(Mode.WALL_FOLLOWING), res.theta_wall_rad[a:b], np.nan) for a, b in stretches]
    wf = [g for g in wf if np.isfinite(g).sum() >= 2]
    raw_wf = [
        np.where((res.mode[a:b] == int(Mode.WALL_FOLLOWING))[:, None], res.raw_angles_rad[a:b], np.nan)
        for a, b in stretches
    ]
    raw_wf = [g for g in raw_wf if np.isfinite(g).any(axis=1).sum() >= 2]
    s_raw, n_raw = _spread_deg(raw)
    s_fused, n_fused = _spread_deg(fused)
    s_mean, _ = _spread_deg(scan_mean)
    s_line, _ = _spread_deg(line)
    s_wf, n_wf = _spread_deg(wf)
    s_raw_wf, _ = _spread_deg(raw_wf)
    return {
        "rule": dataclasses.asdict(rule),
        "stretches": len(stretches),
        "scans": int(sum(b - a for a, b in stretches)),
        "raw_beams": n_raw,
        "raw_beam_std_deg": _clean(s_raw),
        "raw_scan_mean_std_deg": _clean(s_mean),
        "line_fit_std_deg": _clean(s_line),
        "fused_std_deg": _clean(s_fused),
        "fused_samples": n_fused,
        "raw_to_fused_ratio": _clean(s_raw / s_fused) if s_fused > 0 else None,
        "replay_fused": {"scans": n_wf, "fused_std_deg": _clean(s_wf), "raw_beam_std_deg": _clean(s_raw_wf)},
    }


def _clean(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def mode_times(res: ReplayResult) -> tuple[dict[str, float], dict[str, int]]:
    """Time (s) and scans per mode; a used scan's mode holds until the next used scan (the last: the median gap)."""
    idx = np.flatnonzero(res.used)
    t = res.t_s[idx]
    gaps = np.diff(t)
    last = float(np.median(gaps)) if gaps.size else 0.0
    hold = np.append(gaps, last)
    times = {mode_name(int(m)): 0.0 for m in Mode}
    counts = {mode_name(int(m)): 0 for m in Mode}
    for m, h in zip(res.mode[idx], hold, strict=False):
        times[mode_name(int(m))] += float(h)
        counts[mode_name(int(m))] += 1
    return times, counts


def replay_metrics(
    recording: Recording, res: ReplayResult, *, preset_name: str = "", rule: StraightRule | None = None
) -> dict[str, Any]:
    """Everything ``metrics.json`` of ``contourfollow replay`` holds (see docs/replay.md for the keys)."""
    p = res.params
    times, counts = mode_times(res)
    total = sum(times.values())
    used = res.used
    xy = res.pose[used, :2]
    beams, beam_n = np.unique(res.n_beams, return_counts=True)
    side = {1: "right", -1: "left"}.get(int(res.side_sign[used][0]) if used.any() else 0, "none")
    n_used = int(used.sum())
    return {
        "scenario": res.name,
        "log": res.name,
        "source": res.source,
        "format": res.fmt,
        "preset": preset_name,
        "d_des_m": p.d_des_m,
        "v_mps": p.v_mps,
        "side": side,
        "scans": res.n_scans,
        "scans_used": n_used,
        "scans_skipped": int(res.n_scans - n_used),
        "skipped_no_pose": int(np.count_nonzero(res.mode == SKIPPED)),
        "truncated": res.truncated,
        "beam_counts": {str(int(b)): int(c) for b, c in zip(beams, beam_n, strict=True)},
        "duration_s": float(res.t_s[used][-1] - res.t_s[used][0]) if n_used > 1 else 0.0,
        "time_in_mode_s": times,
        "mode_fraction": {k: (v / total if total > 0 else 0.0) for k, v in times.items()},
        "scans_in_mode": counts,
        "switches": int(res.switch_t_s.size),
        "wall_found_fraction": float(res.wall_found[used].mean()) if n_used else 0.0,
        "wall_lost_fraction": float(res.wall_lost[used].mean()) if n_used else 0.0,
        "guard_hit_fraction": float(res.guard_hit[used].mean()) if n_used else 0.0,
        "max_abs_omega_radps": float(np.nanmax(np.abs(res.omega_cmd_radps))) if n_used else 0.0,
        "saturated_steps": int(res.saturated.sum()),
        "path_length_m": float(np.hypot(*np.diff(xy, axis=0).T).sum()) if n_used > 1 else 0.0,
        "filter_benefit": filter_benefit(recording, res, rule),
        "reader_warnings": list(res.warnings),
    }
