"""The layer above the contour follower: go to a goal around unknown obstacles (:class:`Navigator
<contourfollow.navigation.navigator.Navigator>`, Bug2 and a TangentBug-style leave rule). The follower knows
nothing of goals; this layer chooses its side, resets it at each contour and passes its commands on."""

from __future__ import annotations

from contourfollow.navigation.params import STRATEGIES, NavigatorParams

__all__ = ["STRATEGIES", "NavigatorParams"]
