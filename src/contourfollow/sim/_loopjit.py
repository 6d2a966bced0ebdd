"""The closed loop of :func:`~contourfollow.sim.simulator.simulate_batch` compiled with numba (imports numba).

Each function mirrors a numpy function of the Python loop on one robot (the loop itself is the reference, and
:mod:`contourfollow.sim.fastloop` documents when this one is used): the same formulas in the same order, so the two
record the same numbers. The world is an occupancy grid (``kind`` GRID: padded ``safe``/feature arrays and
``gf = [origin x, origin y, yaw, resolution]``) or a segment world (SEGMENTS: segments, grid index arrays and
``sf = [x0, y0, cell]``, ``si = [nx, ny]``); the other kind's arrays are dummies.

The noise is drawn here, step by step, from each robot's own numpy Generators (numba typed lists ``gl`` for the
range noise, ``go`` for the odometry): numba's ``standard_normal`` gives the numbers numpy gives and advances the
same Generator, so the streams are the Python loop's. The per-step arrays (ranges, controller outputs) are rows of
scratch arrays made once a call, one row per robot.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from contourfollow.controller.step import shared_directions
from contourfollow.controller.step import step as controller_step
from contourfollow.controller.geometry import wrap_angle
from contourfollow.controller.state import O_D_ERR, O_D_WALL, O_OMEGA, O_THETA_ERR, O_THETA_WALL, O_V, R_MODE, \
    R_REASON, R_REASON_ARG, R_SATURATED, R_SIDE, N_OB, N_OF, N_OI
from contourfollow.sim._gridjit import cast_scan as grid_scan
from contourfollow.sim._gridjit import side_distance_one
from contourfollow.sim._numba_kernels import _cast_one as segment_ray
from contourfollow.sim._numba_kernels import nearest_grid

GRID, SEGMENTS = 0, 1
_BISECT_ITERS = 30  # simulator._BISECT_ITERS
_EPS = np.finfo(np.float64).eps


@njit(cache=True, inline="always")
def np_clip(x: float, lo: float, hi: float) -> float:
    """np.clip of one float: min(max(x, lo), hi) with numpy's comparisons."""
    m = x if x > lo else lo
    return m if m < hi else hi


@njit(cache=True)
def integrate_unicycle(x: float, y: float, th: float, v: float, w: float, dt: float) -> tuple[float, float, float]:
    """robot.integrate_unicycle for one pose (numpy's sinc: sin(pi x)/(pi x), eps at 0)."""
    half = 0.5 * w * dt
    px = np.pi * (half / np.pi)
    yy = px if px != 0.0 else _EPS
    chord = v * dt * (math.sin(yy) / yy)
    mid = th + half
    return x + chord * math.cos(mid), y + chord * math.sin(mid), wrap_angle(th + 2.0 * half)


@njit(cache=True)
def to_cells(gf: np.ndarray, x: float, y: float) -> tuple[float, float]:
    """OccupancyGrid._to_cells for one point."""
    dx, dy = x - gf[0], y - gf[1]
    if gf[2] != 0.0:
        c, s = math.cos(gf[2]), math.sin(gf[2])
        dx, dy = c * dx + s * dy, -s * dx + c * dy
    return dx / gf[3] + 1.0, dy / gf[3] + 1.0


@njit(cache=True)
def clearance(kind, safe, feat_r, feat_c, gf, segs, start, items, sf, si, x, y):
    """env.clearance of one point (OccupancyGrid: gridcast.clearance_cells; SegmentWorld: nearest_grid)."""
    if kind == SEGMENTS:
        pose = np.zeros((1, 3))
        pose[0, 0], pose[0, 1] = x, y
        return nearest_grid(segs, start, items, sf[0], sf[1], sf[2], si[0], si[1], pose, np.zeros(1), np.inf)[0]
    u, v = to_cells(gf, x, y)
    h, w = safe.shape
    if not (u >= 1.0 and u < w - 1 and v >= 1.0 and v < h - 1):
        return 0.0
    cx, cy = int(math.floor(u)), int(math.floor(v))
    if safe[cy, cx] < 0.0:
        return 0.0
    best = np.inf
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            col, row = feat_c[cy + dr, cx + dc], feat_r[cy + dr, cx + dc]
            best = min(best, math.hypot(max(max(col - u, u - (col + 1)), 0.0), max(max(row - v, v - (row + 1)), 0.0)))
    return best * gf[3]


@njit(cache=True)
def side_distance(kind, safe, gf, segs, start, items, sf, si, x, y, th, sign, max_m):
    """env.side_distance of one pose."""
    if kind == SEGMENTS:
        pose = np.empty((1, 3))
        pose[0, 0], pose[0, 1], pose[0, 2] = x, y, th
        sg = np.full(1, sign)
        return nearest_grid(segs, start, items, sf[0], sf[1], sf[2], si[0], si[1], pose, sg, max_m)[0]
    u, v = to_cells(gf, x, y)
    return side_distance_one(safe, u, v, th - gf[2], sign, max_m / gf[3]) * gf[3]


@njit(cache=True, inline="always")
def fan(h, beam_cs, dx, dy):
    """geometry.fan_directions of one heading: the beams' unit vectors ``beam_cs`` (cos, sin) rotated by ``h``."""
    ch, sh = math.cos(h), math.sin(h)
    for b in range(beam_cs.shape[1]):
        dx[b] = ch * beam_cs[0, b] - sh * beam_cs[1, b]
        dy[b] = sh * beam_cs[0, b] + ch * beam_cs[1, b]


@njit(cache=True)
def cast_scan(kind, safe, gf, segs, start, items, sf, si, ox, oy, th, beam_angles, beam_cs, range_max, out, dx,
              dy):
    """The laser's cast of one scan from ``(ox, oy)`` at world angles ``th + beam_angles`` (OccupancyGrid.cast_fan:
    in cells and back, ``dx``, ``dy`` the ray directions; SegmentWorld.cast: raycast.cast_fast)."""
    if kind == SEGMENTS:
        for b in range(beam_angles.size):
            out[b] = segment_ray(segs, start, items, sf[0], sf[1], sf[2], si[0], si[1], ox, oy, th + beam_angles[b],
                                 range_max)
        return
    u, v = to_cells(gf, ox, oy)
    tmax = range_max / gf[3]
    fan(th - gf[2], beam_cs, dx, dy)
    grid_scan(safe, u, v, dx, dy, tmax, out)
    for b in range(beam_angles.size):
        out[b] *= gf[3]


@njit(cache=True)
def robot_step(j, i, t, dt, kind, safe, feat_r, feat_c, gf, segs, start, items, sf, si,
               lid, beam_angles, beam_cs, gl, go, rob, odo, stop_on_collision,
               pf, pi, cs, ci, pose, odom, last_pose, v_prev, w_prev, in_contact, active, collisions, collision_t,
               rec, pose_true, pose_odom, mode, side, saturated, n_rec, codes, kept, keep_slot, q, directions,
               scratch):
    """One step of robot ``j`` at step ``i`` (``q``: the step's index in this chunk): the body of the Python loop.

    ``lid = [angle_min, increment, range_min, range_max, sigma, mount x, y, theta]``, ``rob = [v_max, omega_max,
    accel_max or NaN, alpha_max or NaN, radius]``, ``odo = [v_noise, omega_noise, v_scale, omega_scale]``.
    """
    x, y, th = pose[j, 0], pose[j, 1], pose[j, 2]
    clear = clearance(kind, safe, feat_r, feat_c, gf, segs, start, items, sf, si, x, y)
    contact = clear < rob[4]
    if contact and not in_contact[j]:
        collisions[j] += 1
        if math.isnan(collision_t[j]):
            if i == 0:
                collision_t[j] = 0.0
            else:  # simulator._bisect_contact
                lo, hi = 0.0, dt
                for _ in range(_BISECT_ITERS):
                    mid = 0.5 * (lo + hi)
                    bx, by, _bt = integrate_unicycle(last_pose[j, 0], last_pose[j, 1], last_pose[j, 2],
                                                     v_prev[j], w_prev[j], mid)
                    if clearance(kind, safe, feat_r, feat_c, gf, segs, start, items, sf, si, bx, by) < rob[4]:
                        hi = mid
                    else:
                        lo = mid
                collision_t[j] = (i - 1) * dt + hi
    in_contact[j] = contact

    # lidar.simulate_scans: laser pose, cast a little beyond range_max, noise, REP-117 coding
    c, s = math.cos(th), math.sin(th)
    lx, ly, lth = x + c * lid[5] - s * lid[6], y + s * lid[5] + c * lid[6], th + lid[7]
    ranges, of, oi, ob = scratch[0][j], scratch[1][j], scratch[2][j], scratch[3][j]
    dx, dy = scratch[4][j], scratch[5][j]
    cast_scan(kind, safe, gf, segs, start, items, sf, si, lx, ly, lth, beam_angles, beam_cs, lid[3] + 4.0 * lid[4],
              ranges, dx, dy)
    noisy = lid[4] > 0
    gen = gl[j]  # once: an item of a typed list costs ~40 ns to take
    for b in range(beam_angles.size):
        r = ranges[b]
        too_close = r < lid[2]
        if noisy:
            r = r + lid[4] * gen.standard_normal()
        if r > lid[3]:
            r = np.inf
        if too_close or r < lid[2]:
            r = -np.inf
        ranges[b] = r

    controller_step(pf[j], pi[j], cs[j], ci[j], ranges, lid[0], lid[1], lid[2], lid[3], t, odom[j, 0], odom[j, 1],
                    odom[j, 2], t, of, oi, ob, False, directions)
    # robot.limit_command (non-finite requests are 0)
    v = of[O_V] if math.isfinite(of[O_V]) else 0.0
    w = of[O_OMEGA] if math.isfinite(of[O_OMEGA]) else 0.0
    v, w = np_clip(v, -rob[0], rob[0]), np_clip(w, -rob[1], rob[1])
    if not math.isnan(rob[2]):
        dv = rob[2] * dt
        v = np_clip(np_clip(v, v_prev[j] - dv, v_prev[j] + dv), -rob[0], rob[0])
    if not math.isnan(rob[3]):
        dw = rob[3] * dt
        w = np_clip(np_clip(w, w_prev[j] - dw, w_prev[j] + dw), -rob[1], rob[1])

    pose_true[j, i, 0], pose_true[j, i, 1], pose_true[j, i, 2] = x, y, th
    pose_odom[j, i, 0], pose_odom[j, i, 1], pose_odom[j, i, 2] = odom[j, 0], odom[j, 1], odom[j, 2]
    rec[0][j, i], rec[1][j, i], rec[2][j, i], rec[3][j, i] = of[O_V], of[O_OMEGA], v, w
    rec[4][j, i], rec[5][j, i] = of[O_D_WALL], of[O_THETA_ERR]
    rec[6][j, i], rec[7][j, i] = of[O_D_ERR], of[O_THETA_WALL]
    rec[8][j, i] = side_distance(kind, safe, gf, segs, start, items, sf, si, x, y, th, float(oi[R_SIDE]), lid[3])
    rec[9][j, i] = clear
    mode[j, i], side[j, i], saturated[j, i] = oi[R_MODE], oi[R_SIDE], oi[R_SATURATED] != 0
    codes[0, j, q], codes[1, j, q] = oi[R_REASON], oi[R_REASON_ARG]
    n_rec[j] = i + 1
    if keep_slot >= 0:  # simulator._keep_points: the laser end-points in the world frame, NaN for no return
        # a grid without yaw cast along these very directions (lth - 0.0 == lth)
        if not (kind == GRID and gf[2] == 0.0):
            fan(lth, beam_cs, dx, dy)
        for b in range(beam_angles.size):
            r = ranges[b]
            if math.isfinite(r):
                kept[j, keep_slot, b, 0] = lx + r * dx[b]
                kept[j, keep_slot, b, 1] = ly + r * dy[b]
            else:
                kept[j, keep_slot, b, 0] = np.nan

    if stop_on_collision and contact:
        active[j] = False
        return
    last_pose[j, 0], last_pose[j, 1], last_pose[j, 2] = x, y, th
    pose[j, 0], pose[j, 1], pose[j, 2] = integrate_unicycle(x, y, th, v, w, dt)
    gen = go[j]
    zv = gen.standard_normal()  # robot.advance_odometry: two draws, v then omega
    zw = gen.standard_normal()
    vm = odo[2] * v * (1.0 + odo[0] * zv)
    wm = odo[3] * w * (1.0 + odo[1] * zw)
    odom[j, 0], odom[j, 1], odom[j, 2] = integrate_unicycle(odom[j, 0], odom[j, 1], odom[j, 2], vm, wm, dt)
    v_prev[j], w_prev[j] = v, w


@njit(cache=True)
def make_scratch(n_rob, n_beams):
    """Per-robot rows for a step's ranges, the controller's float, int and (unused) beam outputs, and the ray
    directions of the cast."""
    return (np.empty((n_rob, n_beams)), np.empty((n_rob, N_OF)), np.empty((n_rob, N_OI), np.int64),
            np.empty((n_rob, N_OB, 1)), np.empty((n_rob, n_beams)), np.empty((n_rob, n_beams)))


@njit(cache=True)
def keep_slots(i0, i1, every):
    """The slot of ``kept`` of each step ``i0 .. i1 - 1`` (-1: its end-points are not kept)."""
    slots = np.full(i1 - i0, -1, np.int64)
    slot = 0
    for i in range(i0, i1):
        if every > 0 and i % every == 0:
            slots[i - i0], slot = slot, slot + 1
    return slots


@njit(cache=True)
def run_robot(j, i0, i1, dt, kind, safe, feat_r, feat_c, gf, segs, start, items, sf, si,
              lid, beam_angles, beam_cs, gl, go, rob, odo, stop_on_collision, pf, pi, cs, ci, pose, odom,
              last_pose, v_prev, w_prev, in_contact, active, collisions, collision_t, rec, pose_true, pose_odom,
              mode, side, saturated, n_rec, codes, kept, slots, directions, scratch):
    """Steps ``i0 .. i1 - 1`` of robot ``j`` while it is active."""
    for i in range(i0, i1):
        if not active[j]:
            return
        robot_step(j, i, i * dt, dt, kind, safe, feat_r, feat_c, gf, segs, start, items, sf, si, lid,
                   beam_angles, beam_cs, gl, go, rob, odo, stop_on_collision, pf, pi, cs, ci, pose, odom,
                   last_pose, v_prev, w_prev, in_contact, active, collisions, collision_t, rec, pose_true,
                   pose_odom, mode, side, saturated, n_rec, codes, kept, slots[i - i0], i - i0, directions,
                   scratch)


@njit(cache=True)
def chunk_end(i0, i1, active, n_rec):
    """The step the Python loop would stop at: ``i1``, or, when every robot has stopped, the step after the last
    one any robot recorded (``i0`` at least)."""
    if active.any():
        return i1
    return max(i0, n_rec.max())


@njit(cache=True)
def run_steps(i0, i1, dt, every, kind, safe, feat_r, feat_c, gf, segs, start, items, sf, si,
              lid, beam_angles, beam_cs, gl, go, rob, odo, stop_on_collision, pf, pi, cs, ci, pose, odom,
              last_pose, v_prev, w_prev, in_contact, active, collisions, collision_t, rec, pose_true, pose_odom,
              mode, side, saturated, n_rec, codes, kept):
    """Steps ``i0 .. i1 - 1`` for every active robot; returns the next step (earlier when none is active).

    The robots are independent, so each runs all the chunk's steps in turn (its map neighbourhood and controller
    state stay in cache): the records are those of stepping all robots step by step."""
    directions = shared_directions(pf, np.arange(pose.shape[0]), beam_angles.size, lid[0], lid[1])
    scratch = make_scratch(pose.shape[0], beam_angles.size)
    slots = keep_slots(i0, i1, every)
    for j in range(pose.shape[0]):
        run_robot(j, i0, i1, dt, kind, safe, feat_r, feat_c, gf, segs, start, items, sf, si, lid, beam_angles, beam_cs,
                  gl, go, rob, odo, stop_on_collision, pf, pi, cs, ci, pose, odom, last_pose, v_prev, w_prev,
                  in_contact, active, collisions, collision_t, rec, pose_true, pose_odom, mode, side, saturated, n_rec,
                  codes, kept, slots, directions, scratch)
    return chunk_end(i0, i1, active, n_rec)


@njit(cache=True, parallel=True)
def run_steps_parallel(i0, i1, dt, every, kind, safe, feat_r, feat_c, gf, segs, start, items, sf, si,
                       lid, beam_angles, beam_cs, gl, go, rob, odo, stop_on_collision, pf, pi, cs, ci, pose, odom,
                       last_pose, v_prev, w_prev, in_contact, active, collisions, collision_t, rec, pose_true,
                       pose_odom, mode, side, saturated, n_rec, codes, kept):
    """:func:`run_steps` with the robots spread over numba's threads."""
    directions = shared_directions(pf, np.arange(pose.shape[0]), beam_angles.size, lid[0], lid[1])
    scratch = make_scratch(pose.shape[0], beam_angles.size)
    slots = keep_slots(i0, i1, every)
    for j in prange(pose.shape[0]):  # an unsigned index: made int64 for the typed lists
        run_robot(np.int64(j), i0, i1, dt, kind, safe, feat_r, feat_c, gf, segs, start, items, sf, si, lid,
                  beam_angles, beam_cs, gl, go, rob, odo, stop_on_collision, pf, pi, cs, ci, pose, odom, last_pose,
                  v_prev, w_prev, in_contact, active, collisions, collision_t, rec, pose_true, pose_odom, mode, side,
                  saturated, n_rec, codes, kept, slots, directions, scratch)
    return chunk_end(i0, i1, active, n_rec)
