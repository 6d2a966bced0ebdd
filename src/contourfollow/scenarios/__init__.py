"""Scenarios: a world, a start, controller settings and acceptance thresholds, read from validated YAML.

A scenario file (``scenarios/*.yaml`` here, or the user's own) has the keys::

    name, description            # text
    world: {obstacles: [...]}     # a segment world (sim.world.world_from_dict), or
    map: PATH                     # a ROS map_server YAML: relative to the scenario file, a shipped map name, or
                                  # ${CONTOURFOLLOW_SHARED_DIR}/... (data the package does not ship; see shared_dir)
    start: [x_m, y_m, theta_deg] | auto
    duration_s: float
    controller: {preset: NAME, ...FollowerParams fields}
    robot: {...RobotParams fields}   lidar: {...LidarParams fields}   odometry: {...OdometryModel fields}
    lap_centre: [x, y]            # optional: laps are counted around it
    acceptance: {settled_p95_max_m, collisions_max, min_settled_fraction, all_p95_max_m, min_laps,
                 reach: [x, y, radius], return_to: [x, y, radius], min_path_fraction, max_idle_s}
    faults: {dropout: 0.1, latency: {latency_s: 0.2}, ...}   # optional: sensor and robot faults (sim.faults)

``acceptance.settled_p95_cells`` adds that many cells of the map to ``settled_p95_max_m``. ``collisions_max``
bounds the collisions the robot drove into (``collisions_robot_moving``; one where an obstacle ran into it is
reported, not held against the controller). ``min_settled_fraction`` and ``all_p95_max_m`` (defaults in
:class:`Acceptance`) judge the whole run: the share of steps that are settled wall following, and the p95 of the
distance error over all wall-following samples, transients included; like progress, they are judged on runs of
the scenario's whole duration only (``runner.progress_judged``). A ROS map_server YAML given instead of a
scenario runs with the :data:`MAP_DEFAULTS` (0.3 m/s, 0.4 m, auto start, 600 s; accepted when settled p95 < 50 mm
+ one cell, settled share >= 2.5 %, path >= 60 % of v t, never 60 s without moving 1 m).
Unknown keys are errors that name the file and the key and suggest the closest known one.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, cast

from contourfollow.controller.params import FollowerParams, from_dict, preset
from contourfollow.errors import InputError
from contourfollow.io.inputs import check_keys, did_you_mean, read_yaml
from contourfollow.sim.faults import FaultSet
from contourfollow.types import Pose2D

_KEYS = (
    "name",
    "description",
    "world",
    "map",
    "start",
    "duration_s",
    "controller",
    "robot",
    "lidar",
    "odometry",
    "lap_centre",
    "acceptance",
    "seeds",
    "faults",
)
_ACCEPT_KEYS = (
    "settled_p95_max_m",
    "collisions_max",
    "min_laps",
    "reach",
    "return_to",
    "min_path_fraction",
    "max_idle_s",
    "idle_distance_m",
    "settled_p95_cells",
    "min_settled_fraction",
    "all_p95_max_m",
)


@dataclass(frozen=True)
class Acceptance:
    """Thresholds a scenario's runs must meet (checked by :func:`contourfollow.scenarios.runner.check_acceptance`).

    ``min_settled_fraction`` and ``all_p95_max_m`` hold a run to its whole length, so that a few settled samples
    cannot pass a run that chatters between modes. Their defaults come from the no-fault runs of the paper's eight
    scenarios (10 seeds each) and of the building maps (20 seeds each), which all pass them:

    * ``min_settled_fraction`` 0.3: those paper runs have 0.61 (office) to 0.99 (near-circle) of their steps
      settled; a run of the office at 1 m/s that switches 451 times in 320 s has 0.0003. The maps, where doors and
      furniture keep interrupting the walls, have 0.056 to 0.45 and are held to 0.025 (:data:`MAP_DEFAULTS`).
    * ``all_p95_max_m`` 0.2 m: the p95 of the error over all wall-following samples is 0.12 m at most (the
      straight wall, whose start is 0.3 m off on purpose), 0.07 m on the other paper scenarios and 0.09 m on the
      maps; that office run at 1 m/s has 0.35 m.
    """

    settled_p95_max_m: float = 0.05
    settled_p95_cells: float = 0.0  # added to settled_p95_max_m, in cells of the map (0 for segment worlds)
    collisions_max: int = 0  # collisions the robot drove into (collisions_robot_moving)
    min_settled_fraction: float = 0.3  # share of all steps that are settled wall-following samples
    all_p95_max_m: float | None = 0.2  # p95 of the error over all wall-following samples (None: not judged)
    min_laps: float | None = None
    reach: tuple[float, float, float] | None = None  # (x, y, radius): reached at some time
    return_to: tuple[float, float, float] | None = None  # reached after ``reach``
    min_path_fraction: float | None = None  # path length >= this * v * duration
    max_idle_s: float | None = None  # never this long without moving idle_distance_m
    idle_distance_m: float = 1.0

    def __post_init__(self) -> None:
        _number(self, "settled_p95_max_m", 0.0)
        _number(self, "settled_p95_cells", 0.0)
        value = self.collisions_max
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise InputError(f"collisions_max of acceptance must be an integer >= 0; got {value!r}")
        _number(self, "min_settled_fraction", 0.0, 1.0)
        _number(self, "all_p95_max_m", 0.0, optional=True)
        _number(self, "min_laps", 0.0, optional=True)
        _number(self, "min_path_fraction", 0.0, optional=True)
        _number(self, "max_idle_s", 0.0, optional=True)
        _number(self, "idle_distance_m", 0.0)


def _number(acc: Acceptance, name: str, lo: float, hi: float = math.inf, optional: bool = False) -> None:
    """Check that field ``name`` of ``acc`` is a finite number in ``[lo, hi]`` (or None when ``optional``)."""
    value = getattr(acc, name)
    if value is None and optional:
        return
    ok = not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)
    if not (ok and lo <= value <= hi):
        span = f"in [{lo:g}, {hi:g}]" if math.isfinite(hi) else f">= {lo:g}"
        raise InputError(f"{name} of acceptance must be a number {span}{' or null' if optional else ''}; got {value!r}")


@dataclass(frozen=True)
class Scenario:
    """A runnable scenario. ``world`` is the YAML mapping of the world, or None when ``map_path`` is set."""

    name: str
    description: str
    source: str
    world: dict[str, Any] | None
    map_path: Path | None
    start: Pose2D | None  # None = auto
    duration_s: float
    controller: FollowerParams
    robot: dict[str, Any] = field(default_factory=dict)
    lidar: dict[str, Any] = field(default_factory=dict)
    odometry: dict[str, Any] = field(default_factory=dict)
    lap_centre: tuple[float, float] | None = None
    acceptance: Acceptance = field(default_factory=Acceptance)
    unavailable: str | None = None  # why the scenario cannot run here (its map is not on this machine)
    seeds: int = 10
    faults: FaultSet = field(default_factory=FaultSet)


#: Environment variable naming the folder of data the package does not ship (default: ``../shared`` next to the
#: project checkout); scenario maps written ``${CONTOURFOLLOW_SHARED_DIR}/...`` are read from it.
SHARED_ENV = "CONTOURFOLLOW_SHARED_DIR"

#: Settings of a bare ROS map_server YAML run as a scenario (the real-map scenarios write the same ones).
MAP_DEFAULTS: dict[str, Any] = {
    "duration_s": 600.0,
    "v_mps": 0.3,
    "d_des_m": 0.4,
    "seeds": 5,
    "acceptance": {
        "settled_p95_max_m": 0.05,
        "settled_p95_cells": 1.0,
        "min_settled_fraction": 0.025,  # see Acceptance: the maps' no-fault runs have 0.056 and more
        "min_path_fraction": 0.6,
        "max_idle_s": 60.0,
    },
}


def shared_dir() -> Path | None:
    """The folder of unshipped data: ``$CONTOURFOLLOW_SHARED_DIR``, else ``../shared`` beside a source checkout."""
    if os.environ.get(SHARED_ENV):
        return Path(os.environ[SHARED_ENV]).expanduser()
    root = Path(__file__).resolve().parents[3]
    return root.parent / "shared" if (root / "pyproject.toml").is_file() else None


def builtin_dir() -> Path:
    """Folder of the shipped scenario YAMLs."""
    return Path(str(resources.files("contourfollow.scenarios")))


def builtin_names() -> list[str]:
    """Names of the shipped scenarios, sorted."""
    return sorted(p.stem for p in builtin_dir().glob("*.yaml"))


def list_scenarios() -> list[tuple[str, str]]:
    """(name, one-line description) of every shipped scenario; says when one cannot run on this machine."""
    out = []
    for name in builtin_names():
        sc = load(name)
        out.append(
            (name, sc.description if sc.unavailable is None else f"{sc.description} [unavailable: {sc.unavailable}]")
        )
    return out


def load(name_or_path: str | Path) -> Scenario:
    """A shipped scenario by name, or a scenario / map_server YAML file by path.

    Raises
    ------
    InputError
        Missing file, malformed YAML, unknown key or scenario name (with a suggestion), bad values.
    """
    text = str(name_or_path)
    path = Path(text)
    if not (text.endswith((".yaml", ".yml")) or path.exists()):
        names = builtin_names()
        if text not in names:
            raise InputError(f"unknown scenario {text!r}{did_you_mean(text, names)}; see `contourfollow list`")
        path = builtin_dir() / f"{text}.yaml"
    if not path.is_file():
        raise InputError(f"scenario file not found: {path}")
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise InputError(f"{path} must hold a mapping of keys; got {type(data).__name__}")
    if "image" in data and "resolution" in data:
        return _from_map_yaml(path)
    return _from_dict(data, path)


def _from_map_yaml(path: Path) -> Scenario:
    """A bare ROS map_server YAML: follow the interior contour with the :data:`MAP_DEFAULTS`."""
    d = MAP_DEFAULTS
    params = preset("default").with_overrides(v_mps=d["v_mps"], d_des_m=d["d_des_m"])
    return Scenario(
        name=path.stem,
        description=f"map {path.name}",
        source=str(path),
        world=None,
        map_path=path,
        start=None,
        duration_s=float(d["duration_s"]),
        controller=params,
        acceptance=Acceptance(**d["acceptance"]),
        seeds=int(d["seeds"]),
    )


def _tuple(value: Any, n: int, what: str, source: Path) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise InputError(f"{what} in {source} must be a list of {n} numbers; got {value!r}") from None
    if len(out) != n or not all(math.isfinite(v) for v in out):
        raise InputError(f"{what} in {source} must be a list of {n} finite numbers; got {value!r}")
    return out


def parse_start(value: Any, source: str = "start") -> Pose2D | None:
    """``auto``/None -> None; ``[x, y, theta_deg]`` or ``"x,y,theta_deg"`` -> Pose2D (theta in degrees)."""
    if value is None or (isinstance(value, str) and value.strip().lower() == "auto"):
        return None
    if isinstance(value, str):
        value = value.split(",")
    x, y, th = _tuple(value, 3, "start", Path(source))
    return Pose2D(x, y, math.radians(th))


def _from_dict(data: dict[str, Any], path: Path) -> Scenario:
    check_keys(data, _KEYS, str(path))
    if ("world" in data) == ("map" in data):
        raise InputError(f"{path} needs exactly one of 'world' and 'map'")
    ctrl = dict(data.get("controller") or {})
    base = preset(str(ctrl.pop("preset", "default")))
    params = from_dict(ctrl, base, f"{path}: controller")
    acc_data = data.get("acceptance") or {}
    check_keys(acc_data, _ACCEPT_KEYS, f"{path}: acceptance")
    acc_kw: dict[str, Any] = {}
    for key, value in acc_data.items():
        if key in ("reach", "return_to"):
            acc_kw[key] = _tuple(value, 3, f"acceptance.{key}", path)
        else:
            acc_kw[key] = value
    map_path, unavailable = None, None
    if "map" in data:
        map_path, unavailable = _resolve_map(str(data["map"]), path)
    for key in ("robot", "lidar", "odometry"):
        if data.get(key) is not None and not isinstance(data[key], dict):
            raise InputError(f"{key} in {path} must be a mapping")
    duration = data.get("duration_s", 120.0)
    if not isinstance(duration, (int, float)) or not duration > 0:
        raise InputError(f"duration_s in {path} must be > 0; got {duration!r}")
    return Scenario(
        name=str(data.get("name", path.stem)),
        description=str(data.get("description", "")),
        source=str(path),
        world=data.get("world"),
        map_path=map_path,
        start=parse_start(data.get("start", "auto"), str(path)),
        duration_s=float(duration),
        controller=params,
        robot=dict(data.get("robot") or {}),
        lidar=dict(data.get("lidar") or {}),
        odometry=dict(data.get("odometry") or {}),
        lap_centre=cast("tuple[float, float]", _tuple(data["lap_centre"], 2, "lap_centre", path))
        if "lap_centre" in data
        else None,
        acceptance=_acceptance(acc_kw, path),
        unavailable=unavailable,
        seeds=int(data.get("seeds", 10)),
        faults=FaultSet.parse(data.get("faults"), f"{path}: faults"),
    )


def _acceptance(kw: dict[str, Any], source: Path) -> Acceptance:
    """:class:`Acceptance` from a scenario file's ``acceptance`` mapping; a bad value names the file."""
    try:
        return Acceptance(**kw)
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None


def _resolve_map(text: str, scenario_path: Path) -> tuple[Path, str | None]:
    """The map's path, and why it is unavailable (None when it is there).

    A map under ``${CONTOURFOLLOW_SHARED_DIR}`` that is absent makes the scenario unavailable (listed, not
    runnable); any other missing map is an error.
    """
    var = "${" + SHARED_ENV + "}"
    if text.startswith(var):
        base = shared_dir()
        rel = text[len(var) :].lstrip("/\\")
        if base is not None and (base / rel).is_file():
            return (base / rel).resolve(), None
        where = f"{base / rel}" if base is not None else f"${SHARED_ENV}/{rel}"
        return Path(where), (
            f"its map {rel} is not on this machine (it is not shipped with contourfollow); set {SHARED_ENV} to "
            f"the folder that holds {rel} (default: ../shared beside the checkout)"
        )
    candidate = (scenario_path.parent / text).resolve()
    if candidate.is_file():
        return candidate, None
    from contourfollow.sim.grid import shipped_map

    try:
        return shipped_map(text), None
    except InputError:
        raise InputError(f"map {text!r} named in {scenario_path} not found") from None


def build_dataclass(cls: type, data: dict[str, Any], where: str) -> Any:
    """``cls(**data)`` with unknown keys reported as errors that suggest the closest field."""
    check_keys(data, [f.name for f in dataclasses.fields(cls)], where)
    kw = dict(data)
    if "mount" in kw:
        kw["mount"] = Pose2D(*_tuple(kw["mount"], 3, f"{where}.mount", Path(where)))
    return cls(**kw)
