"""The contour follower: parameters (``params``), perception, estimation (the Kalman filter), the laws, the
saturation bounds, the supervisor, the turn-response measure, the one state record (``state``), the composed step
(``step``) and the class over it (``follower``). Every function of the step is compiled with numba from this one
source and callable from Python as it is.
"""

from contourfollow.controller import jitcache

jitcache.refresh()  # before any kernel is compiled or loaded from numba's cache
