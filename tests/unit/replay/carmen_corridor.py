"""Hand-made CARMEN logs of a straight corridor (walls 0.5 m right and 1.5 m left of the robot's line), any layout."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

RIGHT_M, LEFT_M = 0.5, 1.5  # distances of the walls from the corridor's centre line y = 0
MAX_RANGE_M = 50.0


def beam_angles(n: int) -> np.ndarray:
    """CARMEN's convention: start -90 deg, increment 180/n (even n) or 180/(n-1) (odd n)."""
    inc = math.pi / (n - 1) if n % 2 else math.pi / n
    return -math.pi / 2 + inc * np.arange(n)


def ranges(n: int, y_m: float, heading_rad: float, rng: np.random.Generator, sigma_m: float) -> np.ndarray:
    """Ranges of a laser at height ``y_m`` in the corridor frame (walls at y = -RIGHT_M and y = +LEFT_M)."""
    s = np.sin(heading_rad + beam_angles(n))
    with np.errstate(divide="ignore"):
        r = np.where(s < 0, (y_m + RIGHT_M) / -s, (LEFT_M - y_m) / s)
    r = np.where(np.isfinite(r) & (r > 0), r, MAX_RANGE_M) + rng.normal(0.0, sigma_m, n)
    return np.minimum(r, MAX_RANGE_M)


def corridor_lines(
    beams: Sequence[int],
    *,
    rotation_rad: float = 0.5,
    seed: int = 0,
    sigma_m: float = 0.005,
    dt_s: float = 0.2,
    speed_mps: float = 0.2,
) -> tuple[list[str], np.ndarray]:
    """FLASER lines of a robot driving along the corridor (rotated by ``rotation_rad`` in the world), one per entry
    of ``beams``; also returns the world poses ``(n, 3)``. Heading wiggles by +-3 deg, position by +-2 cm."""
    rng = np.random.default_rng(seed)
    c, s = math.cos(rotation_rad), math.sin(rotation_rad)
    lines, poses = [], []
    for k, n in enumerate(beams):
        t = 1000.0 + k * dt_s
        x_c, y_c = speed_mps * k * dt_s, 0.02 * math.sin(0.3 * k)
        h = math.radians(3.0) * math.sin(0.2 * k)
        r = ranges(n, y_c, h, rng, sigma_m)
        x, y, th = c * x_c - s * y_c, s * x_c + c * y_c, math.remainder(h + rotation_rad, 2 * math.pi)
        poses.append((x, y, th))
        lines.append(
            f"FLASER {n} {' '.join(f'{v:.3f}' for v in r)} {x:.6f} {y:.6f} {th:.6f} "
            f"{x:.6f} {y:.6f} {th:.6f} {t:.6f} host {t:.6f}"
        )
    return lines, np.array(poses)


def write(path: Path, lines: Sequence[str]) -> Path:
    path.write_text("PARAM robot_front_laser_max 50.0\n" + "\n".join(lines) + "\n")
    return path
