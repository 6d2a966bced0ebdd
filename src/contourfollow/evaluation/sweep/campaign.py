"""Campaigns: scenarios x seeds x fault settings x parameter variants, read from validated YAML.

A campaign file::

    name: robustness
    description: every fault on every paper scenario
    scenarios: all                 # 'all' = every shipped scenario (`contourfollow list`), or a list of names / files
    seeds: 20                      # seeds 0..19, or a list of seeds
    duration_s: null               # optional: cap every run at this simulated time (default: the scenario's)
    baseline: true                 # also run without faults
    faults:                        # one setting per level; 'default' is the acceptance level, 'ladder' the rest
      dropout: {default: 0.1, ladder: [0.2, 0.3, 0.5]}
      frozen: {default: 1.0, ladder: [2.0, 5.0], fields: {restamp: false}}
    variants:                      # controller variations (default: one variant 'default' with no change)
      default: {}
      fast: {speed_mps: 0.3}       # keys: preset, speed_mps, distance_m, side, params
      stiff: {params: {turn: {k_theta_per_rad: 6.0}}}   # params: overrides as in a parameter file

Unknown keys are errors naming the file and the key, with a did-you-mean suggestion. :func:`expand` turns a
campaign into :class:`RunSpec` s, each with a unique ``key`` (the primary key of the results store).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from contourfollow.controller.params import from_dict
from contourfollow.errors import InputError
from contourfollow.io.inputs import check_keys, did_you_mean, read_yaml
from contourfollow.sim.faults import FAULTS, FaultSet

_KEYS = ("name", "description", "scenarios", "seeds", "duration_s", "baseline", "faults", "variants")
_FAULT_KEYS = ("default", "ladder", "fields")
_VARIANT_KEYS = ("preset", "speed_mps", "distance_m", "side", "params")


@dataclass(frozen=True)
class FaultSetting:
    """One fault at one level (``fault`` is '' for the baseline); ``is_default``: the campaign's acceptance level."""

    fault: str
    level: float
    is_default: bool
    faults: FaultSet

    @property
    def label(self) -> str:
        return self.faults.label()


@dataclass(frozen=True)
class RunSpec:
    """Everything one run needs, picklable; ``key`` identifies it in the store."""

    scenario: str
    variant: str
    overrides: dict[str, Any]
    setting: FaultSetting
    seed: int
    duration_s: float | None

    @property
    def key(self) -> str:
        faults = json.dumps(self.setting.faults.to_dict(), sort_keys=True, separators=(",", ":"))
        dur = "scenario" if self.duration_s is None else f"{self.duration_s:g}"
        return f"{self.scenario}|{self.variant}|{faults}|seed={self.seed}|duration={dur}"


@dataclass(frozen=True)
class Campaign:
    """A validated campaign (see the module docstring)."""

    name: str
    description: str
    source: str
    scenarios: tuple[str, ...]
    seeds: tuple[int, ...]
    duration_s: float | None
    settings: tuple[FaultSetting, ...]
    variants: dict[str, dict[str, Any]] = field(default_factory=lambda: {"default": {}})


def _number(value: Any, what: str, low: float = -math.inf) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < low:
        raise InputError(f"{what} must be a finite number >= {low:g}; got {value!r}")
    return float(value)


def _settings(data: Any, where: str) -> list[FaultSetting]:
    if data is None:
        return []
    if not isinstance(data, Mapping):
        raise InputError(f"faults in {where} must be a mapping of fault name to {{default, ladder, fields}}")
    out = []
    for name, spec in data.items():
        if name not in FAULTS:
            raise InputError(f"unknown fault {name!r} in {where}: faults{did_you_mean(name, FAULTS)}")
        spec = {"default": spec} if not isinstance(spec, Mapping) else dict(spec)
        check_keys(spec, _FAULT_KEYS, f"{where}: faults.{name}")
        fields = spec.get("fields") or {}
        if not isinstance(fields, Mapping):
            raise InputError(f"faults.{name}.fields in {where} must be a mapping")
        level_field = FAULTS[name].LEVEL
        if level_field in fields:
            raise InputError(
                f"faults.{name}.fields in {where} must not set the level {level_field!r}; use default/ladder"
            )
        ladder = spec.get("ladder") or []
        if not isinstance(ladder, Sequence) or isinstance(ladder, str):
            raise InputError(f"faults.{name}.ladder in {where} must be a list of levels; got {ladder!r}")
        levels = ([(spec["default"], True)] if spec.get("default") is not None else []) + [(v, False) for v in ladder]
        if not levels:
            raise InputError(f"faults.{name} in {where} needs a default level or a ladder")
        seen = set()
        for value, is_default in levels:
            fs = FaultSet.parse({name: {**fields, level_field: value}}, f"{where}: faults")
            lv = fs.faults[0].level
            if lv in seen:
                raise InputError(f"faults.{name} in {where} lists level {lv:g} twice")
            seen.add(lv)
            out.append(FaultSetting(name, lv, is_default, fs))
    return out


def parse(data: Any, source: str = "campaign") -> Campaign:
    """A :class:`Campaign` from a mapping (as read from YAML)."""
    from contourfollow.scenarios import builtin_names, load

    if not isinstance(data, Mapping):
        raise InputError(f"{source} must hold a mapping of keys; got {type(data).__name__}")
    check_keys(data, _KEYS, source)
    sc = data.get("scenarios", "all")
    names = builtin_names() if sc == "all" else sc
    if isinstance(names, str) or not isinstance(names, Sequence) or not names:
        raise InputError(f"scenarios in {source} must be 'all' or a non-empty list of scenario names or files")
    base = Path(source).parent
    scenarios = []
    for n in names:
        text = str(n)
        if text.endswith((".yaml", ".yml")) and not Path(text).is_absolute() and (base / text).is_file():
            text = str(base / text)
        load(text)  # validates now, not in a worker
        scenarios.append(text)
    seeds_v = data.get("seeds", 10)
    if isinstance(seeds_v, int) and not isinstance(seeds_v, bool):
        if seeds_v < 1:
            raise InputError(f"seeds in {source} must be >= 1 or a list of seeds; got {seeds_v!r}")
        seeds = tuple(range(seeds_v))
    elif isinstance(seeds_v, Sequence) and seeds_v and all(isinstance(s, int) and s >= 0 for s in seeds_v):
        seeds = tuple(dict.fromkeys(int(s) for s in seeds_v))
    else:
        raise InputError(f"seeds in {source} must be a count >= 1 or a list of ints >= 0; got {seeds_v!r}")
    dur = data.get("duration_s")
    duration = None if dur is None else _number(dur, f"duration_s in {source}", 0.1)
    baseline = data.get("baseline", True)
    if not isinstance(baseline, bool):
        raise InputError(f"baseline in {source} must be true or false; got {baseline!r}")
    settings = ([FaultSetting("", 0.0, True, FaultSet())] if baseline else []) + _settings(data.get("faults"), source)
    if not settings:
        raise InputError(f"{source} runs nothing: no baseline and no faults")
    variants_v = data.get("variants") or {"default": {}}
    if not isinstance(variants_v, Mapping):
        raise InputError(f"variants in {source} must be a mapping of name to overrides")
    variants = {}
    for vname, ov in variants_v.items():
        ov = ov or {}
        if not isinstance(ov, Mapping):
            raise InputError(f"variants.{vname} in {source} must be a mapping")
        check_keys(ov, _VARIANT_KEYS, f"{source}: variants.{vname}")
        if "params" in ov:  # checked now rather than in every run
            from_dict(ov["params"] or {}, source=f"{source}: variants.{vname}.params")
        variants[str(vname)] = {("preset_name" if k == "preset" else k): v for k, v in ov.items()}
    return Campaign(
        str(data.get("name", Path(source).stem)),
        str(data.get("description", "")),
        source,
        tuple(scenarios),
        seeds,
        duration,
        tuple(settings),
        variants,
    )


def load(path: str | Path) -> Campaign:
    """Read and validate a campaign YAML file."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"campaign file not found: {p}")
    return parse(read_yaml(p), str(p))


def expand(
    c: Campaign, *, seeds: int | None = None, ladder_seeds: int | None = None, max_duration_s: float | None = None
) -> list[RunSpec]:
    """Every run of the campaign, seed by seed.

    ``seeds`` keeps the first N seeds, ``ladder_seeds`` the first M of those for the ladder levels (the baseline
    and the default levels keep all), ``max_duration_s`` caps the runs' simulated time.
    """
    from contourfollow.scenarios import load as load_scenario

    if seeds is not None and seeds < 1:
        raise InputError(f"--seeds must be >= 1; got {seeds}")
    if ladder_seeds is not None and ladder_seeds < 1:
        raise InputError(f"--ladder-seeds must be >= 1; got {ladder_seeds}")
    if max_duration_s is not None and not (math.isfinite(max_duration_s) and max_duration_s > 0):
        raise InputError(f"--max-duration must be > 0; got {max_duration_s}")
    chosen = c.seeds[:seeds] if seeds is not None else c.seeds
    durations = {}
    for sc in c.scenarios:
        dur = c.duration_s
        if max_duration_s is not None and (dur or load_scenario(sc).duration_s) > max_duration_s:
            dur = max_duration_s
        durations[sc] = dur
    # seed-major: a campaign stopped early has covered every scenario and setting for its first seeds
    ladder = set(chosen[:ladder_seeds] if ladder_seeds is not None else chosen)
    return [
        RunSpec(sc, vname, dict(ov), setting, int(seed), durations[sc])
        for seed in chosen
        for sc in c.scenarios
        for vname, ov in c.variants.items()
        for setting in c.settings
        if setting.is_default or seed in ladder
    ]
