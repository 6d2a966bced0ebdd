"""Sensor and robot faults for the simulator: frozen, validated, seeded and composable.

Each fault is a small frozen dataclass with one *level* field (the number a campaign varies and ``--fault
NAME=LEVEL`` sets) and a few shape fields. A :class:`FaultSet` holds at most one fault of each kind; the simulator
applies it inside its compiled loop (:mod:`contourfollow.sim.fault_runtime` prepares it,
:mod:`contourfollow.sim._kfaults` applies it). All randomness comes from a
:class:`numpy.random.Generator` per robot, spawned from the run's seed, separate from the lidar and odometry
streams: a run without faults is byte-identical to one made before faults existed.

Faults (name: level field and its default; what it does):

* ``noise``: ``sigma_m`` (0.01) -- Gaussian range noise of the scanner (replaces ``lidar.sigma_m``);
* ``dropout``: ``prob`` (0.1) -- each beam independently returns ``inf`` or ``NaN`` (``value``);
* ``spikes``: ``prob`` (0.05) -- each beam independently returns a false echo, uniform between ``range_min`` and
  the true range, for one scan;
* ``mixed_pixels``: ``prob`` (0.5) -- at a range edge (neighbours differ by more than ``jump_m``) the far beam
  reads a value between the two surfaces (no return behind the edge counts as ``range_max``);
* ``frozen``: ``duration_s`` (1) -- every ``every_s`` the scanner repeats its last scan for ``duration_s`` (same
  stamp; with ``restamp`` new stamps and the same ranges);
* ``blackout``: ``duration_s`` (1) -- every ``every_s`` the scanner returns no return at all (all NaN);
* ``latency``: ``latency_s`` (0.1) -- the controller gets the scan taken ``latency_s`` earlier (stamped then);
* ``odom_scale``: ``error`` (0.05) -- odometry scale error, ``v_scale = omega_scale = 1 + error``;
* ``slip``: ``prob`` (0.05) -- each step, with ``prob``, the wheels slip: the robot moves only ``1 - frac`` of the
  command while the odometry counts all of it;
* ``lag``: ``tau_s`` (0.2) -- first-order actuator lag behind the rate-limited command;
* ``rate_limit``: ``scale`` (0.5) -- the acceleration limits multiplied by ``scale`` (tighter);
* ``glass``: ``fraction`` (0.1) -- walls are cut into panes of ``pane_m``; each is glass with ``fraction``: beams
  pass through, the robot does not (world obstacles may also say ``glass: true``);
* ``moving_obstacle``: ``speed_mps`` (0.2) -- a disc going back and forth on a line across the start heading,
  ``ahead_m`` ahead of the start (or on ``path``); seen by the laser, counts for collisions and clearance.

Examples
--------
>>> fs = FaultSet.parse({"dropout": 0.2, "latency": {"latency_s": 0.15}}, "example")
>>> fs.label()
'dropout=0.2 latency=0.15'
>>> FaultSet.from_cli(["spikes=0.1", "frozen.restamp=true"]).get(FrozenScanner).restamp
True
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import yaml

from contourfollow.errors import InputError
from contourfollow.io.inputs import check_keys, did_you_mean

#: the range of a probability or a fraction: [0, 1]
_UNIT = (0.0, 1.0, True, True)


class _Fault:
    """Shared validation: numeric fields in ``RANGES`` must be finite numbers inside their interval."""

    NAME: ClassVar[str]
    LEVEL: ClassVar[str]
    #: field -> (low, high, low inclusive, high inclusive)
    RANGES: ClassVar[dict[str, tuple[float, float, bool, bool]]] = {}

    def __post_init__(self) -> None:
        for name, (lo, hi, lo_in, hi_in) in self.RANGES.items():
            v = getattr(self, name)
            if v is None:
                continue
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            ok = ok and (v >= lo if lo_in else v > lo) and (v <= hi if hi_in else v < hi)
            if not ok:
                raise self._error(name, f"a number in {'[' if lo_in else '('}{lo:g}, {hi:g}{']' if hi_in else ')'}")
            object.__setattr__(self, name, float(v))

    def _error(self, name: str, allowed: str) -> InputError:
        """The InputError naming the field, the fault, the allowed values and the value got."""
        return InputError(
            f"{name} of {type(self).__name__} (fault {self.NAME!r}) must be {allowed}; got {getattr(self, name)!r}"
        )

    @property
    def level(self) -> float:
        """The value of the fault's level field."""
        return float(getattr(self, self.LEVEL))


@dataclass(frozen=True)
class RangeNoise(_Fault):
    """Gaussian range noise of standard deviation ``sigma_m`` (replaces the scanner's own)."""

    NAME = "noise"
    LEVEL = "sigma_m"
    RANGES = {"sigma_m": _UNIT}
    sigma_m: float = 0.01


@dataclass(frozen=True)
class Dropout(_Fault):
    """Each beam independently returns no return with probability ``prob``: ``inf``, ``nan`` or either."""

    NAME = "dropout"
    LEVEL = "prob"
    RANGES = {"prob": _UNIT}
    prob: float = 0.1
    value: str = "mixed"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.value not in ("inf", "nan", "mixed"):
            raise self._error("value", "'inf', 'nan' or 'mixed'")


@dataclass(frozen=True)
class Spikes(_Fault):
    """Each beam independently, with ``prob``, reads a false echo uniform in [range_min, true range] for one scan."""

    NAME = "spikes"
    LEVEL = "prob"
    RANGES = {"prob": _UNIT}
    prob: float = 0.05


@dataclass(frozen=True)
class MixedPixels(_Fault):
    """At a range edge (|r_k - r_k+1| > ``jump_m``), with ``prob``, the far beam reads between the two surfaces."""

    NAME = "mixed_pixels"
    LEVEL = "prob"
    RANGES = {"prob": _UNIT, "jump_m": (0.0, 100.0, False, True)}
    prob: float = 0.5
    jump_m: float = 0.2


@dataclass(frozen=True)
class _Episodes(_Fault):
    """Episodes of ``duration_s`` every ``every_s`` (first at ``start_s``, or a random phase; ``every_s=None``: one
    episode only)."""

    RANGES = {
        "duration_s": (0.0, 1e6, False, True),
        "every_s": (0.0, 1e6, False, True),
        "start_s": (0.0, 1e6, True, True),
    }
    duration_s: float = 1.0
    every_s: float | None = 20.0
    start_s: float | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.every_s is not None and self.duration_s >= self.every_s:
            raise self._error("duration_s", f"< every_s ({self.every_s:g})")


@dataclass(frozen=True)
class FrozenScanner(_Episodes):
    """Every ``every_s`` (first at ``start_s``, or a random phase) the scanner repeats its last scan for ``duration_s``.

    ``restamp=False``: the same message again (same stamp); ``True``: the same ranges with new stamps.
    ``every_s=None``: one episode only.
    """

    NAME = "frozen"
    LEVEL = "duration_s"
    restamp: bool = False

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.restamp, bool):
            raise self._error("restamp", "true or false")


@dataclass(frozen=True)
class Blackout(_Episodes):
    """Every ``every_s`` (first at ``start_s``, or a random phase) the scanner sees nothing (all NaN) for
    ``duration_s``."""

    NAME = "blackout"
    LEVEL = "duration_s"


@dataclass(frozen=True)
class Latency(_Fault):
    """The controller gets the scan taken ``latency_s`` earlier (at the pose and time of then, stamped then)."""

    NAME = "latency"
    LEVEL = "latency_s"
    RANGES = {"latency_s": (0.0, 10.0, True, True)}
    latency_s: float = 0.1


@dataclass(frozen=True)
class OdometryScale(_Fault):
    """Odometry scale error: the odometry integrates ``(1 + error) v`` and ``(1 + error) omega``."""

    NAME = "odom_scale"
    LEVEL = "error"
    RANGES = {"error": (-0.5, 0.5, True, True)}
    error: float = 0.05


@dataclass(frozen=True)
class Slip(_Fault):
    """Each step, with ``prob``, the robot moves only ``1 - frac`` of the applied command (odometry counts it all)."""

    NAME = "slip"
    LEVEL = "prob"
    RANGES = {"prob": _UNIT, "frac": _UNIT}
    prob: float = 0.05
    frac: float = 0.5


@dataclass(frozen=True)
class ActuatorLag(_Fault):
    """First-order lag of time constant ``tau_s`` between the rate-limited command and the wheels."""

    NAME = "lag"
    LEVEL = "tau_s"
    RANGES = {"tau_s": (0.0, 100.0, True, True)}
    tau_s: float = 0.2


@dataclass(frozen=True)
class RateLimit(_Fault):
    """The robot's acceleration limits (linear and angular) multiplied by ``scale`` (< 1: tighter)."""

    NAME = "rate_limit"
    LEVEL = "scale"
    RANGES = {"scale": (0.0, 1.0, False, True)}
    scale: float = 0.5


@dataclass(frozen=True)
class Glass(_Fault):
    """Every wall is cut into panes of ``pane_m``; each pane is glass with probability ``fraction`` (per run seed)."""

    NAME = "glass"
    LEVEL = "fraction"
    RANGES = {"fraction": _UNIT, "pane_m": (0.0, 1e3, False, True)}
    fraction: float = 0.1
    pane_m: float = 1.0


@dataclass(frozen=True)
class MovingObstacle(_Fault):
    """A disc of ``radius_m`` going back and forth at ``speed_mps`` on a line.

    The line is ``path`` (``[[x0, y0], [x1, y1]]``, world frame) or, by default, ``span_m`` long, across the start
    heading of the (first) robot and centred ``ahead_m`` ahead of its start; the disc starts at the first end
    (the left end for the default line) at ``start_s``.
    """

    NAME = "moving_obstacle"
    LEVEL = "speed_mps"
    RANGES = {
        "speed_mps": (0.0, 100.0, True, True),
        "radius_m": (0.0, 100.0, False, True),
        "ahead_m": (0.0, 1e3, True, True),
        "span_m": (0.0, 1e3, False, True),
        "start_s": (0.0, 1e6, True, True),
    }
    speed_mps: float = 0.2
    radius_m: float = 0.2
    ahead_m: float = 2.5
    span_m: float = 3.0
    start_s: float = 0.0
    path: tuple[tuple[float, float], tuple[float, float]] | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.path is None:
            return
        try:
            (x0, y0), (x1, y1) = ((float(a), float(b)) for a, b in self.path)
        except (TypeError, ValueError):
            raise self._error("path", "[[x0, y0], [x1, y1]]") from None
        if not all(math.isfinite(v) for v in (x0, y0, x1, y1)) or (x0, y0) == (x1, y1):
            raise self._error("path", "two distinct finite points")
        object.__setattr__(self, "path", ((x0, y0), (x1, y1)))


FAULTS: dict[str, type[_Fault]] = {
    c.NAME: c
    for c in (
        RangeNoise,
        Dropout,
        Spikes,
        MixedPixels,
        FrozenScanner,
        Blackout,
        Latency,
        OdometryScale,
        Slip,
        ActuatorLag,
        RateLimit,
        Glass,
        MovingObstacle,
    )
}


def _build(name: str, value: Any, where: str) -> _Fault:
    if name not in FAULTS:
        raise InputError(f"unknown fault {name!r} in {where}{did_you_mean(name, FAULTS)}; known: {', '.join(FAULTS)}")
    cls = FAULTS[name]
    if isinstance(value, Mapping):
        kw = dict(value)
    elif value is None or value is True:
        kw = {}
    else:
        kw = {cls.LEVEL: value}
    fields = dataclasses.fields(cls)  # type: ignore[arg-type]  # every fault is a dataclass (_Fault is its mixin)
    check_keys(kw, [f.name for f in fields], f"{where}: {name}", list_known=True)
    try:
        return cls(**kw)
    except TypeError as exc:
        raise InputError(f"bad fault {name!r} in {where}: {exc}") from None


@dataclass(frozen=True)
class FaultSet:
    """At most one fault of each kind, in :data:`FAULTS` order. Empty: no faults."""

    faults: tuple[_Fault, ...] = ()

    def __post_init__(self) -> None:
        kinds = [type(f) for f in self.faults]
        for f in self.faults:
            if not isinstance(f, _Fault):
                raise InputError(f"faults of FaultSet must be fault objects; got {type(f).__name__}")
        if len(set(kinds)) != len(kinds):
            raise InputError("faults of FaultSet must hold at most one fault of each kind")
        order = list(FAULTS.values())
        object.__setattr__(self, "faults", tuple(sorted(self.faults, key=lambda f: order.index(type(f)))))

    def __bool__(self) -> bool:
        return bool(self.faults)

    def get(self, cls: type[Any]) -> Any:
        """The fault of class ``cls``, or None."""
        return next((f for f in self.faults if isinstance(f, cls)), None)

    def merged(self, other: FaultSet) -> FaultSet:
        """This set with the faults of ``other`` added (``other`` wins for a kind in both)."""
        kinds = {type(f) for f in other.faults}
        return FaultSet(tuple(f for f in self.faults if type(f) not in kinds) + other.faults)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """``{name: {field: value}}`` (YAML/JSON-ready; :meth:`parse` reads it back)."""
        out = {}
        for f in self.faults:
            d = dataclasses.asdict(f)  # type: ignore[call-overload]  # every fault is a dataclass (_Fault is its mixin)
            if d.get("path") is not None:
                d["path"] = [list(p) for p in d["path"]]
            out[f.NAME] = d
        return out

    def label(self) -> str:
        """Short text: ``name=level`` per fault, ``none`` when empty."""
        return " ".join(f"{f.NAME}={f.level:g}" for f in self.faults) or "none"

    @classmethod
    def parse(cls, data: Mapping[str, Any] | None, where: str = "faults") -> FaultSet:
        """From a mapping ``{name: level | {field: value} | null}`` (the ``faults:`` section of a scenario)."""
        if data is None:
            return cls()
        if not isinstance(data, Mapping):
            raise InputError(f"{where} must be a mapping of fault name to level or fields; got {type(data).__name__}")
        return cls(tuple(_build(str(k), v, where) for k, v in data.items()))

    @classmethod
    def from_cli(cls, items: Sequence[str] | None, where: str = "--fault") -> FaultSet:
        """From ``NAME=LEVEL``, ``NAME.FIELD=VALUE`` or ``NAME`` (defaults) strings; values are read as YAML."""
        spec: dict[str, dict[str, Any]] = {}
        for text in items or ():
            key, sep, raw = str(text).partition("=")
            name, _, fld = key.strip().partition(".")
            if not name:
                raise InputError(f"{where} must be NAME=LEVEL, NAME.FIELD=VALUE or NAME; got {text!r}")
            entry = spec.setdefault(name, {})
            if not sep:
                continue
            try:
                value = yaml.safe_load(raw)
            except yaml.YAMLError:
                raise InputError(f"{where} value in {text!r} is not a number or word") from None
            if name in FAULTS:
                entry[fld or FAULTS[name].LEVEL] = value
            else:
                entry[fld or "level"] = value
        return cls.parse(spec, where)
