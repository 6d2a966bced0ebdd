"""``contourfollow bench [--json FILE] [--quick]``: the speed of the casters, the closed loop and the controller.

One run measures side by side (medians of repeats):

1. scans per second (181 beams, 8 m) of the project's casters and of straightforward references on segment
   worlds of 50, 200 and 1000 segments and on the Willow grid (:mod:`contourfollow.evaluation.bench.casting`);
2. the closed loop on Willow: simulated seconds per wall second for one robot, robot-steps per second for a batch
   of 1000 (:mod:`contourfollow.evaluation.bench.loop`), each also with a controller that costs nothing;
3. one ``ContourFollower.step()`` in microseconds;
4. how the cost grows with beams, map size and robots; and, when IR-SIM is installed, the same Willow loop in
   IR-SIM (:mod:`contourfollow.evaluation.bench.irsim`) with the ratio.

Numba threads: every caster and the batch run with 1 thread, and again with 2 (``parallel=True``) when the machine
has them. The JSON (written after every stage, atomically, so Ctrl-C keeps what was measured) holds the machine,
date, versions, the command and all numbers; the table shows the speed targets against the measurements.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

# Work per closed-loop measurement in robot-steps (10 a simulated second): the reference controller costs about
# 0.5 ms a step, the others 0.02-0.5 ms, so each gets enough steps to swamp the fixed cost of a run (seeding a
# batch of 1000 robots, its results: about 0.2 s; 300 steps a robot make it 5 %).
SIZES: dict[str, dict[str, Any]] = {
    "full": {
        "segments": [50, 200, 1000],
        "scans": 2000,
        "reference_scans": 40,
        "repeats": 5,
        "min_time_s": 0.2,
        "beams": [91, 181, 361, 720],
        "map_factors": [1, 2, 4],
        "robots": [1, 10, 100, 1000],
        "single_steps": {"ContourFollower": 600, "other": 6000},
        "batch_steps": {"ContourFollower": 30_000, "other": 300_000},
        "batch_repeats": {"ContourFollower": 1, "other": 3},
        "scaling_steps": 10_000,
        "willow_steps": 600,
        "wall_steps": 3000,
        "irsim_sim_s": 60.0,
    },
    "quick": {
        "segments": [50, 200],
        "scans": 64,
        "reference_scans": 4,
        "repeats": 2,
        "min_time_s": 0.005,
        "beams": [91, 181],
        "map_factors": [1],
        "robots": [1, 8],
        "single_steps": {"ContourFollower": 20, "other": 20},
        "batch_steps": {"ContourFollower": 40, "other": 40},
        "batch_repeats": {"ContourFollower": 1, "other": 1},
        "scaling_steps": 40,
        "willow_steps": 40,
        "wall_steps": 100,
        "irsim_sim_s": None,
    },
}
TARGETS = {
    "willow_scans_per_s": 40_000.0,
    "single_robot_sim_s_per_wall_s": 2_000.0,
    "batch_1000_robot_steps_per_s": 50_000.0,
}


def run(quick: bool, *, stage: Callable[[str, dict[str, Any]], None] | None = None) -> dict[str, Any]:
    """Measure everything; ``stage(name, report)`` is called after each stage with the report so far."""
    from contourfollow.evaluation.bench import casting, loop
    from contourfollow.evaluation.bench.timing import machine_info, numba_threads_available

    size = SIZES["quick" if quick else "full"]
    two = numba_threads_available() >= 2
    report: dict[str, Any] = {
        "schema": 1,
        "quick": quick,
        "complete": False,
        "machine": machine_info(),
        "sizes": size,
        "targets": TARGETS,
    }

    def done(name: str) -> None:
        if stage is not None:
            stage(name, report)

    report["scans"] = casting.caster_rows(size, size["repeats"], size["min_time_s"], two)
    done("ray casting")
    grid = loop.willow()
    n_max = max(size["robots"])
    poses = loop.starts(grid, n_max)
    names = [*loop.controllers(), loop.NONE]

    def steps(kind: str, c: str) -> int:
        return size[kind].get(c, size[kind]["other"])

    report["single_robot"] = [
        loop.batch_rate(grid, poses[:1], steps("single_steps", c), controller=c, threads=1, repeats=3) for c in names
    ]
    done("one robot")
    report["batch"] = [
        loop.batch_rate(
            grid, poses, steps("batch_steps", c), controller=c, threads=t, repeats=steps("batch_repeats", c)
        )
        for t in ((1, 2) if two else (1,))
        for c in names
    ]
    done("batch")
    report["controller_step"] = loop.controller_step(grid, poses[0], size["willow_steps"], size["wall_steps"])
    done("controller step")
    fast = loop.fastest()
    report["scaling"] = {
        "beams": casting.beam_scaling(size["beams"], size["scans"], size["repeats"], size["min_time_s"]),
        "map_size": casting.map_scaling(size["map_factors"], size["scans"], size["repeats"], size["min_time_s"]),
        "segments": [
            {
                "n_segments": r["n_segments"],
                "caster": r["caster"],
                "threads": r["threads"],
                "scans_per_s": r["scans_per_s"],
            }
            for r in report["scans"]
            if "n_segments" in r and "rate" in r
        ],
        "robots": [],
    }
    for n in size["robots"]:
        for c in (fast, loop.NONE):
            known = [b for b in report["batch"] if (b["robots"], b["threads"], b["controller"]) == (n, 1, c)]
            report["scaling"]["robots"].append(
                known[0]
                if known
                else loop.batch_rate(grid, poses[:n], size["scaling_steps"], controller=c, threads=1, repeats=1)
            )
    done("scaling")
    report["irsim"] = _irsim(grid, poses[0], size)
    done("IR-SIM")
    report["complete"] = True
    report["checks"] = target_checks(report)
    return report


def _irsim(grid: Any, pose: Any, size: dict[str, Any]) -> dict[str, Any]:
    from contourfollow.evaluation.bench import irsim as irsim_mod
    from contourfollow.evaluation.bench import loop

    reason = irsim_mod.absent_reason()
    if reason is not None:
        return {"absent": reason}
    if size["irsim_sim_s"] is None:
        return {"skipped": "not run with --quick (building IR-SIM's Willow world alone takes ~15 s)"}
    res = irsim_mod.closed_loop(
        grid, pose, loop.map_params(), size["irsim_sim_s"], make=loop.controllers()[loop.fastest()]
    )
    res["controller"] = loop.fastest()
    same = loop.batch_rate(grid, [pose], res["steps"], controller=loop.fastest(), threads=1, repeats=1)
    res["contourfollow_sim_s_per_wall_s"] = same["sim_s_per_wall_s"]
    res["contourfollow_path_length_m"] = same["mean_path_length_m"]
    res["ratio_contourfollow_over_irsim"] = same["sim_s_per_wall_s"] / res["sim_s_per_wall_s"]
    return res


def target_checks(report: dict[str, Any]) -> dict[str, Any]:
    """Each speed target with the best measured value and whether it is met."""
    from contourfollow.evaluation.bench.loop import NONE

    willow = max(
        (
            r["scans_per_s"]
            for r in report["scans"]
            if r["world"] == "willow" and r["caster"].startswith("contourfollow")
        ),
        default=0.0,
    )
    single = max(b["sim_s_per_wall_s"] for b in report["single_robot"] if b["controller"] != NONE)
    full = [b for b in report["batch"] if b["controller"] != NONE]
    batch = max((b["robot_steps_per_s"] for b in full), default=0.0)
    measured = {
        "willow_scans_per_s": willow,
        "single_robot_sim_s_per_wall_s": single,
        "batch_1000_robot_steps_per_s": batch,
    }
    return {k: {"target": TARGETS[k], "measured": v, "met": v >= TARGETS[k]} for k, v in measured.items()}


# --- output -------------------------------------------------------------------------------------------------------


def _fmt(v: float) -> str:
    return f"{v:,.0f}" if v >= 100 else f"{v:,.1f}" if v >= 1 else f"{v:.3g}"


def tables(report: dict[str, Any]) -> list[tuple[str, list[str], list[list[str]]]]:
    """(title, header, rows) of every table of the report."""
    out = []
    rows = []
    for r in report["scans"]:
        if "absent" in r:
            rows.append([r["world"], r["caster"], "-", "-", "-", r["absent"]])
            continue
        diff = r["max_diff_vs_project_m"]
        rows.append(
            [
                r["world"],
                r["caster"],
                str(r["threads"]),
                _fmt(r["scans_per_s"]),
                _fmt(r["rate"]["max"]),
                "-" if diff == 0.0 else f"{diff:.1e} m",
            ]
        )
    out.append(
        (
            "Ray casting, 181 beams, 8 m",
            ["world", "caster", "threads", "scans/s (median)", "best", "max |diff| vs project"],
            rows,
        )
    )
    rows = [
        [
            f"{b['robots']}",
            b["controller"],
            str(b["threads"]),
            _fmt(b["sim_s_per_wall_s"]),
            _fmt(b["robot_steps_per_s"]),
            f"{b['cpu_us_per_robot_step']:.1f}",
        ]
        for b in report["single_robot"] + report["batch"]
    ]
    out.append(
        (
            "Closed loop on Willow (scan + controller + robot)",
            ["robots", "controller", "threads", "sim-s per wall-s", "robot-steps/s", "CPU us per robot-step"],
            rows,
        )
    )
    rows = [
        [c["controller"], c["inputs"], str(c["calls"]), f"{c['median_us']:.1f}", f"{c['p90_us']:.1f}"]
        for c in report["controller_step"]
    ]
    out.append(("One controller step()", ["controller", "inputs", "calls", "median us", "p90 us"], rows))
    sc = report["scaling"]
    rows = [
        ["beams", str(b["beams"]), _fmt(b["scans_per_s"]), f"{_fmt(b['beams_per_s'])} beams/s"] for b in sc["beams"]
    ]
    rows += [
        ["map", f"{m['map']} ({m['cells']:,} cells)", _fmt(m["scans_per_s"]), f"EDT build {m['build_s']:.2f} s"]
        for m in sc["map_size"]
    ]
    rows += [
        [
            "robots",
            f"{r['robots']} ({r['controller']})",
            _fmt(r["robot_steps_per_s"]) + " robot-steps/s",
            f"{_fmt(r['sim_s_per_wall_s'])} sim-s/wall-s",
        ]
        for r in sc["robots"]
    ]
    out.append(("How the cost grows (1 thread; segments: first table)", ["with", "size", "scans/s", "note"], rows))
    ir = report["irsim"]
    if "sim_s_per_wall_s" in ir:
        rows = [
            [
                "IR-SIM",
                _fmt(ir["sim_s_per_wall_s"]),
                f"path {ir['path_length_m']:.1f} m; world built in {ir['setup_s']:.1f} s",
            ],
            [
                "contourfollow",
                _fmt(ir["contourfollow_sim_s_per_wall_s"]),
                f"path {ir['contourfollow_path_length_m']:.1f} m; {ir['ratio_contourfollow_over_irsim']:,.0f} x faster",
            ],
        ]
    else:
        rows = [["IR-SIM", "-", ir.get("absent") or ir.get("skipped", "")]]
    out.append(
        (
            f"Same Willow loop in IR-SIM ({ir.get('sim_s', '-')} sim-s, {ir.get('controller', '-')})",
            ["simulator", "sim-s per wall-s", "note"],
            rows,
        )
    )
    if "checks" in report:
        rows = [
            [k, _fmt(c["target"]), _fmt(c["measured"]), "yes" if c["met"] else "NO"]
            for k, c in report["checks"].items()
        ]
        out.append(("Targets", ["what", "target", "measured", "met"], rows))
    return out


def _md_row(cells: list[str]) -> str:
    return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"


def markdown(report: dict[str, Any]) -> str:
    """The report as a Markdown page: the command, the machine and the date, the targets, then every table of
    :func:`tables`."""
    m = report["machine"]
    versions = ", ".join(f"{k} {v}" for k, v in m["versions"].items() if v is not None)
    load = ", ".join(f"{x:.2f}" for x in m["load_average_1_5_15"])
    lines = [
        "# Benchmarks",
        "",
        f"Made by `{report['command']}` on {m['date']}{' (quick sizes)' if report.get('quick') else ''}: "
        f"{m['cpu']}, {m['cpu_count']} cores (load {load} at the start), {m['platform']}, Python {m['python']}, "
        f"{versions}, {m['numba_threads_available']} numba threads.",
        "",
        "Medians of repeats on one machine at one time. The machine's speed moves from hour to hour: compare two "
        "versions of the code only side by side in one run (`benchmarks/side_by_side.py`). What each table "
        "measures: docs/guide/benchmarks.md.",
        "",
    ]
    if "checks" in report:
        said = [
            f"{k.replace('_', ' ')} {_fmt(c['measured'])} (target {_fmt(c['target'])}: "
            f"{'met' if c['met'] else 'not met'})"
            for k, c in report["checks"].items()
        ]
        lines += ["**Targets:** " + "; ".join(said) + ".", ""]
    for title, header, rows in tables(report):
        lines += [f"## {title}", "", _md_row(header), "|" + "---|" * len(header)]
        lines += [_md_row(r) for r in rows]
        lines.append("")
    return "\n".join(lines)
