"""The layer above the contour follower: go to a goal around unknown obstacles (:class:`Navigator`, Bug2 and a
TangentBug-style leave rule) and hold a corridor's centre (:class:`CorridorCentre`). The follower knows nothing of
goals; these layers choose its side and distance and pass its commands on."""

from __future__ import annotations

from contourfollow.navigation.params import STRATEGIES, CentreParams, NavigatorParams

__all__ = ["STRATEGIES", "CentreParams", "NavigatorParams"]
