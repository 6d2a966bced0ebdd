"""The contour follower compiled with numba (the ``sim`` extra): same API and results as the reference.

:class:`FastContourFollower` is :class:`~contourfollow.controller.follower.ContourFollower` on flat arrays: one control step
costs a few microseconds, and :class:`FollowerBatch` steps many robots in one call. The kernels (``_k*.py``)
mirror the reference modules function by function; ``tests/unit/fast`` checks them against each other. Without
numba, ``FastContourFollower(params)`` gives the reference controller.
"""

from contourfollow.controller.compiled.follower import BatchStep, FastContourFollower, FollowerBatch, has_numba

__all__ = ["BatchStep", "FastContourFollower", "FollowerBatch", "has_numba"]
