"""Parameters of the layer above the contour follower that goes to a goal."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from contourfollow.errors import InputError

#: the leave rules of :class:`~contourfollow.navigation.navigator.Navigator`, the default first
STRATEGIES = ("tangent", "bug2")


def _positive(owner: object, *names: str) -> None:
    for name in names:
        value = getattr(owner, name)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
            raise InputError(f"{name} of {type(owner).__name__} must be > 0; got {value!r}")


@dataclass(frozen=True)
class NavigatorParams:
    """How :class:`~contourfollow.navigation.navigator.Navigator` drives to a goal and when it leaves a contour.

    Parameters
    ----------
    strategy : str
        The leave rule: ``"tangent"`` (leave when the laser shows a way to a point nearer the goal than the nearest
        point met on the contour; the default) or ``"bug2"`` (leave on the start-goal line, nearer the goal than
        where the contour was met).
    side : str
        ``"auto"``: each contour is kept on the side that turns the robot towards the goal; ``"right"`` or
        ``"left"``: always that side; ``"centre"``: as ``"auto"``, and where a corridor's two walls are seen the
        robot holds its middle (:class:`~contourfollow.controller.centre.CentreFollower`).
    goal_tolerance_m : float
        The goal is reached when the odometry puts the robot within this distance of it.
    heading_gain_per_s : float
        Turn rate per radian of heading error while driving towards the goal.
    hit_margin_m : float
        An obstacle in the robot's swept corridor nearer than ``d_des + hit_margin_m`` ends the drive towards the
        goal: the contour is followed from there.
    corridor_margin_m : float
        The swept corridor is the robot's diameter plus this on each side.
    leave_clear_m : float
        A contour is left only when the corridor towards the goal is free this far beyond the hit distance (or up
        to the goal).
    leave_progress_m : float
        Bug2 leaves only this much nearer the goal than the hit point; the tangent rule only when it can reach a
        point this much nearer than the nearest point met on the contour.
    mline_tolerance_m : float
        Bug2: the robot is on the start-goal line within this distance.
    min_follow_m : float
        Path followed along a contour before any leave rule is looked at.
    loop_tolerance_m, loop_drift_frac : float
        The loop is closed (the contour was gone round without a leave) when the robot is back within
        ``loop_tolerance_m + loop_drift_frac * followed path`` (at most three times ``loop_tolerance_m``) of where it
        settled on the contour, heading the same way within ``loop_heading_rad``: odometry drifts with the path.
    loop_heading_rad : float
        See above.
    loop_reference_m : float
        The loop's reference pose is taken this far along the contour after the hit (once the follower runs).
    """

    strategy: str = "tangent"
    side: str = "auto"
    goal_tolerance_m: float = 0.25
    heading_gain_per_s: float = 1.5
    hit_margin_m: float = 0.25
    corridor_margin_m: float = 0.05
    leave_clear_m: float = 0.8
    leave_progress_m: float = 0.3
    mline_tolerance_m: float = 0.15
    min_follow_m: float = 0.5
    loop_tolerance_m: float = 0.5
    loop_drift_frac: float = 0.01
    loop_heading_rad: float = math.pi / 4
    loop_reference_m: float = 0.5

    def __post_init__(self) -> None:
        if self.strategy not in STRATEGIES:
            raise InputError(
                f"strategy of NavigatorParams must be one of {', '.join(STRATEGIES)}; got {self.strategy!r}"
            )
        if self.side not in ("auto", "right", "left", "centre"):
            raise InputError(f"side of NavigatorParams must be 'auto', 'right', 'left' or 'centre'; got {self.side!r}")
        _positive(
            self,
            *(
                f.name
                for f in fields(self)
                if f.name not in ("strategy", "side", "loop_drift_frac", "corridor_margin_m")
            ),
        )
        for name in ("loop_drift_frac", "corridor_margin_m"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not (math.isfinite(value) and value >= 0)
            ):
                raise InputError(f"{name} of NavigatorParams must be >= 0; got {value!r}")
        if not self.loop_heading_rad <= math.pi:
            raise InputError(f"loop_heading_rad of NavigatorParams must be <= pi; got {self.loop_heading_rad!r}")
