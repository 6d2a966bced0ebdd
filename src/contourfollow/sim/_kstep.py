"""The simulator's building blocks, compiled: one of each, used by the loop and by the public numpy functions.

* :func:`unicycle` -- the exact arc of a constant ``(v, omega)`` (chord form, numpy's ``sinc``);
* :func:`limit` -- the actuator's magnitude and rate limits (non-finite requests are 0);
* :func:`odometry_input` -- the noisy, scaled command the odometry integrates;
* :func:`code_range` -- noise and REP-117 coding of one beam;
* :func:`clearance`, :func:`side_distance`, :func:`cast_scan` -- the world's queries for one robot, a moving disc
  included; :func:`contact_time` -- the bisection for the moment of first contact within a step;
  :func:`approach` -- how far a step's move went towards the nearest obstacle point (who moved into a contact).

A world is the tuple ``(kind, safe, feat_r, feat_c, gf, segs, start, items, sf, si)`` made by
:func:`contourfollow.sim.loop.world_arrays`: an occupancy grid (``kind`` GRID: padded ``safe``/feature arrays and
``gf = [origin x, origin y, yaw, resolution]``), a segment world (SEGMENTS: segments, grid-index arrays,
``sf = [x0, y0, cell]``, ``si = [nx, ny]``) or an empty world (EMPTY); the other kinds' arrays are dummies. A disc is
``(on, cx, cy, radius)``. The formulas are those of the numpy code they replaced, in the same order, so the
numbers are the same.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from contourfollow.sim._gridjit import cast_scan as grid_scan
from contourfollow.sim._gridjit import clearance_one, side_distance_one
from contourfollow.sim._kctrl import wrap_angle
from contourfollow.sim._numba_kernels import _cast_one as segment_ray
from contourfollow.sim._numba_kernels import nearest_one

GRID, SEGMENTS, EMPTY = 0, 1, 2
BISECT_ITERS = 30
#: a contact is the robot's own when the robot's move over the step it began in went towards the touched obstacle
#: faster than this, m/s: more than rounding, far less than any speed a controller commands
APPROACH_MIN_MPS = 1e-3
#: half the step of the central differences that give the direction to the nearest obstacle point, m
GRAD_STEP_M = 1e-4
_EPS = np.finfo(np.float64).eps


@njit(cache=True, inline="always")
def np_clip(x: float, lo: float, hi: float) -> float:
    """np.clip of one float: min(max(x, lo), hi) with numpy's comparisons."""
    m = x if x > lo else lo
    return m if m < hi else hi


@njit(cache=True)
def unicycle(x: float, y: float, th: float, v: float, w: float, dt: float) -> tuple[float, float, float]:
    """The pose after ``(v, w)`` held for ``dt``: chord ``v dt sinc(w dt / 2)`` along ``th + w dt / 2``."""
    half = 0.5 * w * dt
    px = np.pi * (half / np.pi)
    yy = px if px != 0.0 else _EPS
    chord = v * dt * (math.sin(yy) / yy)
    mid = th + half
    return x + chord * math.cos(mid), y + chord * math.sin(mid), wrap_angle(th + 2.0 * half)


@njit(cache=True)
def limit(v: float, w: float, v_prev: float, w_prev: float, dt: float, rob: np.ndarray) -> tuple[float, float]:
    """The applied command: magnitude, then rate, then magnitude again. ``rob = [v_max, omega_max, accel_max or NaN,
    alpha_max or NaN, radius]``."""
    v = v if math.isfinite(v) else 0.0
    w = w if math.isfinite(w) else 0.0
    v, w = np_clip(v, -rob[0], rob[0]), np_clip(w, -rob[1], rob[1])
    if not math.isnan(rob[2]):
        dv = rob[2] * dt
        v = np_clip(np_clip(v, v_prev - dv, v_prev + dv), -rob[0], rob[0])
    if not math.isnan(rob[3]):
        dw = rob[3] * dt
        w = np_clip(np_clip(w, w_prev - dw, w_prev + dw), -rob[1], rob[1])
    return v, w


@njit(cache=True, inline="always")
def odometry_input(v: float, w: float, zv: float, zw: float, odo: np.ndarray) -> tuple[float, float]:
    """What the odometry integrates: ``scale * v * (1 + noise * z)``; ``odo = [v_noise, omega_noise, v_scale,
    omega_scale]``."""
    return odo[2] * v * (1.0 + odo[0] * zv), odo[3] * w * (1.0 + odo[1] * zw)


@njit(cache=True, inline="always")
def code_range(r: float, noise: float, range_min: float, range_max: float) -> float:
    """REP-117: the true range ``r`` plus ``noise``; above ``range_max`` +inf; true or noisy below ``range_min``
    -inf."""
    too_close = r < range_min
    x = r + noise
    if x > range_max:
        x = np.inf
    if too_close or x < range_min:
        x = -np.inf
    return x


@njit(cache=True)
def to_cells(gf: np.ndarray, x: float, y: float) -> tuple[float, float]:
    """A world point in the padded grid's cells."""
    dx, dy = x - gf[0], y - gf[1]
    if gf[2] != 0.0:
        c, s = math.cos(gf[2]), math.sin(gf[2])
        dx, dy = c * dx + s * dy, -s * dx + c * dy
    return dx / gf[3] + 1.0, dy / gf[3] + 1.0


@njit(cache=True)
def world_clearance(wd, x: float, y: float) -> float:
    """Distance from ``(x, y)`` to the nearest geometry of the world (0 inside an obstacle cell)."""
    kind, safe, feat_r, feat_c, gf, segs, start, items, sf, si = wd
    if kind == EMPTY:
        return np.inf
    if kind == SEGMENTS:
        return nearest_one(segs, start, items, sf[0], sf[1], sf[2], si[0], si[1], x, y, 0.0, 0.0, np.inf)
    u, v = to_cells(gf, x, y)
    return clearance_one(safe, feat_r, feat_c, u, v) * gf[3]


@njit(cache=True)
def clearance(wd, disc, x: float, y: float) -> float:
    """:func:`world_clearance` with the disc: the nearer of the two (0 inside the disc)."""
    c = world_clearance(wd, x, y)
    if disc[0] != 0.0:
        c = min(c, max(math.hypot(x - disc[1], y - disc[2]) - disc[3], 0.0))
    return c


@njit(cache=True)
def side_distance(wd, disc, x: float, y: float, th: float, sign: float, max_m: float) -> float:
    """Distance to the nearest geometry on the right (+1) or left (-1) half-plane, ``inf`` beyond ``max_m``."""
    kind, safe, feat_r, feat_c, gf, segs, start, items, sf, si = wd
    if kind == EMPTY:
        d = np.inf
    elif kind == SEGMENTS:
        d = nearest_one(segs, start, items, sf[0], sf[1], sf[2], si[0], si[1], x, y, th, sign, max_m)
    else:
        u, v = to_cells(gf, x, y)
        d = side_distance_one(safe, u, v, th - gf[2], sign, max_m / gf[3]) * gf[3]
    if disc[0] == 0.0:
        return d
    return min(d, disc_side_distance(disc, x, y, th, sign, max_m))


@njit(cache=True)
def disc_side_distance(disc, x: float, y: float, th: float, sign: float, max_m: float) -> float:
    """Distance to the nearest point of the disc in the side's half-plane (``inf`` when none or beyond ``max_m``)."""
    c, s = math.cos(th), math.sin(th)
    dx, dy = disc[1] - x, disc[2] - y
    lx, ly = c * dx + s * dy, sign * (c * dy - s * dx)  # robot frame, side flipped so the half-plane is ly <= 0
    r = disc[3]
    dist = math.hypot(lx, ly)
    ny = ly - r * ly / dist if dist > 0 else ly
    d = max(dist - r, 0.0) if ny <= 0.0 else np.inf
    if abs(ly) <= r and ny > 0.0:  # the nearest point of (disc and half-plane) is on the line ly = 0
        half = math.sqrt(max(r * r - ly * ly, 0.0))
        lo, hi = lx - half, lx + half
        d = 0.0 if (lo <= 0.0 and hi >= 0.0) else min(abs(lo), abs(hi))
    return np.inf if d > max_m else d


@njit(cache=True)
def disc_hit(disc, ox: float, oy: float, a: float, reach: float, base: float) -> float:
    """The nearer of ``base`` and the ray's hit on the disc (within ``reach``)."""
    fx, fy = ox - disc[1], oy - disc[2]
    b = fx * math.cos(a) + fy * math.sin(a)
    c = fx * fx + fy * fy - disc[3] ** 2
    dd = b * b - c
    root = math.sqrt(max(dd, 0.0))
    s = 0.0 if c <= 0.0 else -b - root  # inside the disc: 0
    if dd >= 0.0 and s >= 0.0 and s <= reach and s < base:
        return s
    return base


@njit(cache=True, inline="always")
def fan(h, beam_cs, dx, dy):
    """The beams' unit vectors ``beam_cs`` (cos, sin) rotated by ``h``."""
    ch, sh = math.cos(h), math.sin(h)
    for b in range(beam_cs.shape[1]):
        dx[b] = ch * beam_cs[0, b] - sh * beam_cs[1, b]
        dy[b] = sh * beam_cs[0, b] + ch * beam_cs[1, b]


@njit(cache=True)
def cast_scan(wd, disc, ox, oy, th, beam_angles, beam_cs, reach, out, dx, dy):
    """The true ranges from ``(ox, oy)`` at world angles ``th + beam_angles``, ``inf`` beyond ``reach`` (a grid is
    cast in cells along the rotated fan ``dx, dy``)."""
    kind, safe, feat_r, feat_c, gf, segs, start, items, sf, si = wd
    if kind == EMPTY:
        out[:] = np.inf
    elif kind == SEGMENTS:
        for b in range(beam_angles.size):
            out[b] = segment_ray(
                segs, start, items, sf[0], sf[1], sf[2], si[0], si[1], ox, oy, th + beam_angles[b], reach
            )
    else:
        u, v = to_cells(gf, ox, oy)
        fan(th - gf[2], beam_cs, dx, dy)
        grid_scan(safe, u, v, dx, dy, reach / gf[3], out)
        for b in range(beam_angles.size):
            out[b] *= gf[3]
    if disc[0] != 0.0:
        for b in range(beam_angles.size):
            out[b] = disc_hit(disc, ox, oy, th + beam_angles[b], reach, out[b])


@njit(cache=True)
def contact_time(wd, disc, x, y, th, v, w, dt, radius):
    """The earliest time in (0, dt] at which a robot free at ``(x, y, th)`` moving with ``(v, w)`` touches."""
    lo, hi = 0.0, dt
    for _ in range(BISECT_ITERS):
        mid = 0.5 * (lo + hi)
        bx, by, _bt = unicycle(x, y, th, v, w, mid)
        if clearance(wd, disc, bx, by) < radius:
            hi = mid
        else:
            lo = mid
    return hi


@njit(cache=True)
def approach(wd, disc, x0: float, y0: float, x1: float, y1: float) -> float:
    """How far the move from ``(x0, y0)`` to ``(x1, y1)`` went towards the obstacle nearest to ``(x1, y1)``, m.

    The move's component along the unit vector from ``(x1, y1)`` to its nearest obstacle point (the clearance's
    negative gradient, by central differences of ``GRAD_STEP_M``); positive: towards it. Where the clearance has
    no clear slope there (the centre inside an obstacle), the drop of the clearance from ``(x0, y0)`` to
    ``(x1, y1)`` with the world held as it is.
    """
    h = GRAD_STEP_M
    gx = clearance(wd, disc, x1 + h, y1) - clearance(wd, disc, x1 - h, y1)
    gy = clearance(wd, disc, x1, y1 + h) - clearance(wd, disc, x1, y1 - h)
    g = math.hypot(gx, gy)
    if g > h:  # a slope above 1/2 (it is 1 outside the obstacles)
        return -((x1 - x0) * gx + (y1 - y0) * gy) / g
    return clearance(wd, disc, x0, y0) - clearance(wd, disc, x1, y1)


# --- row kernels behind the public numpy functions of robot.py and lidar.py ------------------------------------
@njit(cache=True)
def unicycle_rows(pose, v, w, dt, out):
    """:func:`unicycle` of every row of ``pose`` into ``out``."""
    for i in range(pose.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = unicycle(pose[i, 0], pose[i, 1], pose[i, 2], v[i], w[i], dt)


@njit(cache=True)
def limit_rows(v, w, v_prev, w_prev, dt, rob, v_out, w_out):
    """:func:`limit` of every entry."""
    for i in range(v.size):
        v_out[i], w_out[i] = limit(v[i], w[i], v_prev[i], w_prev[i], dt, rob)


@njit(cache=True)
def odometry_rows(pose, v, w, zv, zw, odo, dt, out):
    """The odometry poses after the noisy command (:func:`odometry_input`, then :func:`unicycle`)."""
    for i in range(pose.shape[0]):
        vm, wm = odometry_input(v[i], w[i], zv[i], zw[i], odo)
        out[i, 0], out[i, 1], out[i, 2] = unicycle(pose[i, 0], pose[i, 1], pose[i, 2], vm, wm, dt)


@njit(cache=True)
def code_rows(r, z, sigma, range_min, range_max):
    """:func:`code_range` in place for ranges ``r (n, k)`` with noise ``sigma * z`` (``z`` empty: noiseless)."""
    n, k = r.shape
    for i in range(n):
        for j in range(k):
            r[i, j] = code_range(r[i, j], sigma * z[i, j] if sigma > 0.0 else 0.0, range_min, range_max)


@njit(cache=True)
def disc_cast_rows(disc, origins, angles, reach, base):
    """:func:`disc_hit` in place on the world's ranges ``base (n, k)`` of rays from ``origins (n, 2)``."""
    for i in range(base.shape[0]):
        for b in range(base.shape[1]):
            base[i, b] = disc_hit(disc, origins[i, 0], origins[i, 1], angles[i, b], reach, base[i, b])


@njit(cache=True)
def disc_side_rows(disc, pose, sign, max_m, base):
    """The nearer of the world's side distances ``base (n,)`` and the disc's, in place."""
    for i in range(base.size):
        base[i] = min(base[i], disc_side_distance(disc, pose[i, 0], pose[i, 1], pose[i, 2], sign[i], max_m))
