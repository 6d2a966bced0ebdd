"""The closed loop, compiled: :func:`sense` and :func:`act` for one robot and one step, and the loops over them.

One step of robot ``j`` at ``t = i dt``:

* :func:`sense` -- clearance and contact (the time of first contact by bisection; each contact onset counted as
  the robot's own move into it or as something running into the robot), the scan the controller gets:
  cast from the laser's pose (of ``latency`` earlier, with the moving disc of then) in the laser's world (glass
  removed), noise and REP-117 coding, the scan faults; it records the true and odometry poses;
* the controller: the compiled follower (:func:`contourfollow.sim._kctrl.control`, in :func:`run_steps`) or a
  Python object stepped by :mod:`contourfollow.sim.loop` between :func:`sense_rows` and :func:`act_rows`; either
  fills the robot's row of the command table ``cmd``;
* :func:`act` -- the actuator limits and lag, the records, the kept laser end-points, then (unless the robot
  stopped at a contact) the true motion (with wheel slip) and the odometry.

Arguments are grouped in tuples built by :mod:`contourfollow.sim.loop`: worlds ``wd`` (true geometry) and ``ws``
(what the laser sees), ``cfg = (dt, lid, beam_angles, beam_cs, rob, odo, fp, stop_on_collision)`` with
``lid = [angle_min, increment, range_min, range_max, sigma, mount x, y, theta]``, the state ``st``, the
Generators ``rng = (lidar, odometry, faults)`` (numba typed lists, one per robot), the fault state ``fst``, the
records ``rec`` and per-robot scratch rows ``scr``. The noise comes from each robot's own Generators, drawn here
one number at a time in numpy's order.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from contourfollow.sim._kctrl import C_MODE, C_OMEGA, C_SAT, C_SIDE, C_V, control, directions, scratch
from contourfollow.sim._kfaults import F_LAG, F_LATENCY, disc_at, lag, pose_at, remember, scan_faults, slip_keep
from contourfollow.sim._kstep import (
    APPROACH_MIN_MPS,
    approach,
    clearance,
    code_range,
    contact_time,
    fan,
    limit,
    odometry_input,
    side_distance,
    unicycle,
)
from contourfollow.sim._kstep import cast_scan as cast_world


@njit(cache=True)
def sense(j, i, wd, ws, cfg, st, rng, fst, rec, scr):
    """Contact check and scan of robot ``j`` at step ``i`` (the ranges in ``scr[0][j]``, the stamp in ``st[10]``)."""
    dt, lid, beams, beam_cs, rob, odo, fp, stop = cfg
    pose, odom, last_pose, v_prev, w_prev, in_contact, active, collisions, collision_t, n_rec, stamp, clear, kinds = st
    ep, last_r, last_stamp, has_last, start, hist_t, hist_p, hist_v, hist_n = fst
    t = i * dt
    x, y, th = pose[j, 0], pose[j, 1], pose[j, 2]
    disc = disc_at(fp, t)
    c_now = clearance(wd, disc, x, y)
    contact = c_now < rob[4]
    if contact and not in_contact[j]:
        collisions[j] += 1
        # the robot's own contact (kinds[j, 0]) or something ran into it (kinds[j, 1])
        moved = approach(wd, disc, last_pose[j, 0], last_pose[j, 1], x, y) > APPROACH_MIN_MPS * dt
        kinds[j, 0 if moved else 1] += 1
        if math.isnan(collision_t[j]):
            if i == 0:
                collision_t[j] = 0.0
            else:
                collision_t[j] = (i - 1) * dt + contact_time(
                    wd, disc, last_pose[j, 0], last_pose[j, 1], last_pose[j, 2], v_prev[j], w_prev[j], dt, rob[4]
                )
    in_contact[j] = contact
    clear[j] = c_now
    rec[1][j, i, 0], rec[1][j, i, 1], rec[1][j, i, 2] = x, y, th
    rec[2][j, i, 0], rec[2][j, i, 1], rec[2][j, i, 2] = odom[j, 0], odom[j, 1], odom[j, 2]

    t_scan = t - fp[F_LATENCY]
    sx, sy, sth = x, y, th
    if fp[F_LATENCY] > 0.0:
        sx, sy, sth = pose_at(j, t_scan, dt, start, hist_t, hist_p, hist_v, hist_n)
    c, s = math.cos(sth), math.sin(sth)
    lx, ly, lth = sx + c * lid[5] - s * lid[6], sy + s * lid[5] + c * lid[6], sth + lid[7]
    ranges = scr[0][j]
    cast_world(
        ws, disc_at(fp, t_scan), lx, ly, lth, beams, beam_cs, lid[3] + 4.0 * lid[4], ranges, scr[1][j], scr[2][j]
    )
    noisy = lid[4] > 0
    gen = rng[0][j]  # once: an item of a typed list costs ~40 ns to take
    for b in range(beams.size):
        ranges[b] = code_range(ranges[b], lid[4] * gen.standard_normal() if noisy else 0.0, lid[2], lid[3])
    stamp[j] = scan_faults(
        j,
        ranges,
        t,
        t_scan,
        t_scan,
        fp,
        rng[2][j],
        ep,
        last_r,
        last_stamp,
        has_last,
        scr[3][j],
        scr[4][j],
        scr[5][j],
        lid[2],
        lid[3],
    )


@njit(cache=True)
def act(j, i, slot, wd, cfg, st, rng, fst, rec, scr, cmd, kept):
    """Limits, records and motion of robot ``j`` at step ``i`` from its command row ``cmd[j]``; ``slot >= 0``: keep
    the scan's end-points in ``kept[j, slot]``."""
    dt, lid, beams, beam_cs, rob, odo, fp, stop = cfg
    pose, odom, last_pose, v_prev, w_prev, in_contact, active, collisions, collision_t, n_rec, stamp, clear, kinds = st
    ep, last_r, last_stamp, has_last, start, hist_t, hist_p, hist_v, hist_n = fst
    rf, pose_true, pose_odom, mode, side, saturated = rec
    t = i * dt
    x, y, th = pose[j, 0], pose[j, 1], pose[j, 2]
    c = cmd[j]
    v, w = limit(c[C_V], c[C_OMEGA], v_prev[j], w_prev[j], dt, rob)
    v, w = lag(v, v_prev[j], fp[F_LAG]), lag(w, w_prev[j], fp[F_LAG])
    rf[0][j, i], rf[1][j, i], rf[2][j, i], rf[3][j, i] = c[C_V], c[C_OMEGA], v, w
    for k in range(4):
        rf[4 + k][j, i] = c[2 + k]
    rf[8][j, i] = side_distance(wd, disc_at(fp, t), x, y, th, c[C_SIDE], lid[3])
    rf[9][j, i] = clear[j]
    mode[j, i], side[j, i], saturated[j, i] = int(c[C_MODE]), int(c[C_SIDE]), c[C_SAT] != 0.0
    n_rec[j] = i + 1
    if slot >= 0:  # the laser end-points in the world frame (from the pose of now), NaN for no return
        ranges, dx, dy = scr[0][j], scr[1][j], scr[2][j]
        cs, sn = math.cos(th), math.sin(th)
        lx, ly, lth = x + cs * lid[5] - sn * lid[6], y + sn * lid[5] + cs * lid[6], th + lid[7]
        fan(lth, beam_cs, dx, dy)
        for b in range(beams.size):
            r = ranges[b]
            if math.isfinite(r):
                kept[j, slot, b, 0] = lx + r * dx[b]
                kept[j, slot, b, 1] = ly + r * dy[b]
            else:
                kept[j, slot, b, 0] = np.nan
    if stop and in_contact[j]:
        active[j] = False
        return
    last_pose[j, 0], last_pose[j, 1], last_pose[j, 2] = x, y, th
    keep = slip_keep(fp, rng[2][j])
    vt, wt = v * keep, w * keep
    if fp[F_LATENCY] > 0.0:
        remember(j, t, x, y, th, vt, wt, fp[F_LATENCY], dt, hist_t, hist_p, hist_v, hist_n)
    pose[j, 0], pose[j, 1], pose[j, 2] = unicycle(x, y, th, vt, wt, dt)
    gen = rng[1][j]
    zv = gen.standard_normal()  # two draws, v then omega
    zw = gen.standard_normal()
    vm, wm = odometry_input(v, w, zv, zw, odo)
    odom[j, 0], odom[j, 1], odom[j, 2] = unicycle(odom[j, 0], odom[j, 1], odom[j, 2], vm, wm, dt)
    v_prev[j], w_prev[j] = v, w


@njit(cache=True)
def sense_rows(idx, i, wd, ws, cfg, st, rng, fst, rec, scr):
    """:func:`sense` for the robots ``idx``."""
    for q in range(idx.size):
        sense(idx[q], i, wd, ws, cfg, st, rng, fst, rec, scr)


@njit(cache=True)
def act_rows(idx, i, slot, wd, cfg, st, rng, fst, rec, scr, cmd, kept):
    """:func:`act` for the robots ``idx``."""
    for q in range(idx.size):
        act(idx[q], i, slot, wd, cfg, st, rng, fst, rec, scr, cmd, kept)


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
def run_robot(j, i0, i1, slots, wd, ws, cfg, st, rng, fst, rec, scr, bank, out, dirs, cmd, codes, kept):
    """Steps ``i0 .. i1 - 1`` of robot ``j`` with the compiled follower, while it is active."""
    lid, odom, stamp = cfg[1], st[1], st[10]
    pf, pi, sf, si = bank
    of, oi, ob = out
    for i in range(i0, i1):
        if not st[6][j]:
            return
        sense(j, i, wd, ws, cfg, st, rng, fst, rec, scr)
        control(
            j,
            pf,
            pi,
            sf,
            si,
            scr[0][j],
            lid,
            stamp[j],
            odom[j, 0],
            odom[j, 1],
            odom[j, 2],
            i * cfg[0],
            of,
            oi,
            ob,
            dirs,
            cmd,
            codes,
            i - i0,
        )
        act(j, i, slots[i - i0], wd, cfg, st, rng, fst, rec, scr, cmd, kept)


@njit(cache=True)
def chunk_end(i0, i1, active, n_rec):
    """``i1``, or, when every robot has stopped, the step after the last one any robot recorded (``i0`` at least)."""
    if active.any():
        return i1
    return max(i0, n_rec.max())


@njit(cache=True)
def run_steps(i0, i1, every, wd, ws, cfg, st, rng, fst, rec, scr, bank, cmd, codes, kept):
    """Steps ``i0 .. i1 - 1`` of every active robot; returns the next step (earlier when none is active). Each
    robot runs all the chunk's steps in turn (its map neighbourhood and controller state stay in cache)."""
    n = st[0].shape[0]
    dirs = directions(bank[0], cfg[2].size, cfg[1][0], cfg[1][1])
    out = scratch(n)
    slots = keep_slots(i0, i1, every)
    for j in range(n):
        run_robot(j, i0, i1, slots, wd, ws, cfg, st, rng, fst, rec, scr, bank, out, dirs, cmd, codes, kept)
    return chunk_end(i0, i1, st[6], st[9])


@njit(cache=True, parallel=True)
def run_steps_parallel(i0, i1, every, wd, ws, cfg, st, rng, fst, rec, scr, bank, cmd, codes, kept):
    """:func:`run_steps` with the robots spread over numba's threads. A parallel loop takes arrays, not tuples of
    them: the tuples are opened here and made again inside the loop."""
    n = st[0].shape[0]
    dirs = directions(bank[0], cfg[2].size, cfg[1][0], cfg[1][1])
    of, oi, ob = scratch(n)
    slots = keep_slots(i0, i1, every)
    w0, w1, w2, w3, w4, w5, w6, w7, w8, w9 = wd
    z0, z1, z2, z3, z4, z5, z6, z7, z8, z9 = ws
    c0, c1, c2, c3, c4, c5, c6, c7 = cfg
    s0, s1, s2, s3, s4, s5, s6, s7, s8, s9, s10, s11, s12 = st
    g0, g1, g2 = rng
    f0, f1, f2, f3, f4, f5, f6, f7, f8 = fst
    (r0, r1, r2, r3, r4, r5, r6, r7, r8, r9), p1, p2, p3, p4, p5 = rec
    x0, x1, x2, x3, x4, x5 = scr
    b0, b1, b2, b3 = bank
    for j in prange(n):  # an unsigned index: made int64 for the typed lists
        run_robot(
            np.int64(j),
            i0,
            i1,
            slots,
            (w0, w1, w2, w3, w4, w5, w6, w7, w8, w9),
            (z0, z1, z2, z3, z4, z5, z6, z7, z8, z9),
            (c0, c1, c2, c3, c4, c5, c6, c7),
            (s0, s1, s2, s3, s4, s5, s6, s7, s8, s9, s10, s11, s12),
            (g0, g1, g2),
            (f0, f1, f2, f3, f4, f5, f6, f7, f8),
            ((r0, r1, r2, r3, r4, r5, r6, r7, r8, r9), p1, p2, p3, p4, p5),
            (x0, x1, x2, x3, x4, x5),
            (b0, b1, b2, b3),
            (of, oi, ob),
            dirs,
            cmd,
            codes,
            kept,
        )
    return chunk_end(i0, i1, st[6], st[9])
