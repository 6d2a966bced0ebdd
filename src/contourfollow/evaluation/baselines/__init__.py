"""Registry of the controllers that ``contourfollow compare`` runs side by side: the paper's switching controller
and the baselines people use today, each behind the ContourFollower interface
(``step(scan, odom_pose, t_s) -> (Command, Status)``, ``reset()``).

Every entry is built from a scenario's :class:`~contourfollow.controller.params.FollowerParams` (distance, speed, side,
control
period, laser mount and robot limits); the baselines bring their own tuned gains (docs/baselines.md).

Examples
--------
>>> from contourfollow.controller.params import FollowerParams
>>> sorted(controller_names())
['contour-follower', 'pid-two-beam', 'state-machine', 'wall-law-only']
>>> make_controller("pid-two-beam", FollowerParams(d_des_m=0.38, v_mps=0.15)).params.d_des_m
0.38
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from contourfollow.controller.params import FollowerParams
from contourfollow.errors import InputError
from contourfollow.io.inputs import did_you_mean

if TYPE_CHECKING:  # the controllers do not import the simulator
    from contourfollow.sim.simulator import Controller


@dataclass(frozen=True)
class ControllerSpec:
    """A registered controller: a one-line description and how to build it for a scenario.

    ``make(base, **changes)`` builds it from a scenario's follower parameters; ``changes`` replace single tuned
    parameters (the grid search uses them; the paper's controller takes none).
    """

    name: str
    description: str
    make: Callable[..., Controller]


def _contour_follower(base: FollowerParams, **changes: Any) -> Controller:
    from contourfollow.controller.follower import ContourFollower

    if changes:
        raise InputError(f"contour-follower takes its parameters from the scenario; got {sorted(changes)}")
    return ContourFollower(base)


def _pid(base: FollowerParams, **changes: Any) -> Controller:
    from contourfollow.evaluation.baselines.pid import TwoBeamPID, TwoBeamPIDParams

    return TwoBeamPID(TwoBeamPIDParams.from_follower(base, **changes))


def _state_machine(base: FollowerParams, **changes: Any) -> Controller:
    from contourfollow.evaluation.baselines.state_machine import StateMachineFollower, StateMachineParams

    return StateMachineFollower(StateMachineParams.from_follower(base, **changes))


def _wall_law(base: FollowerParams, **changes: Any) -> Controller:
    from contourfollow.evaluation.baselines.wall_law import WallLawOnly, wall_law_params

    return WallLawOnly(wall_law_params(base, **changes))


CONTROLLERS: dict[str, ControllerSpec] = {
    s.name: s
    for s in (
        ControllerSpec(
            "contour-follower",
            "the paper's switching controller (ContourFollower, the scenario's preset)",
            _contour_follower,
        ),
        ControllerSpec(
            "pid-two-beam", "F1TENTH lab 3: two-beam distance and look-ahead, PID, speed stepped down", _pid
        ),
        ControllerSpec(
            "state-machine", "Crazyflie / bug state machine: forward, find, align, follow, corner, arc", _state_machine
        ),
        ControllerSpec("wall-law-only", "the paper's wall-following law and filter without the supervisor", _wall_law),
    )
}


def controller_names() -> list[str]:
    """Names of the registered controllers, in registry order."""
    return list(CONTROLLERS)


def spec(name: str) -> ControllerSpec:
    """The registered controller ``name``; an unknown name is an InputError with a suggestion."""
    try:
        return CONTROLLERS[name]
    except KeyError:
        raise InputError(
            f"unknown controller {name!r}{did_you_mean(name, CONTROLLERS)}; known: {', '.join(CONTROLLERS)}"
        ) from None


def make_controller(name: str, base: FollowerParams, **changes: Any) -> Controller:
    """Build the controller ``name`` for a scenario whose follower parameters are ``base`` (``changes``: single
    tuned parameters replaced)."""
    return spec(name).make(base, **changes)
