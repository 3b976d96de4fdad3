"""The one angle convention of the house: headings and yaw in radians, wrapped to ``[-pi, pi)``.

Every room uses these (flight-software cores, guidance, simulator dynamics, ground tools), so a
heading means the same on both ends of a link. The functions take a float or a numpy array and
return the same kind; ``x % tau`` has the same (floor) semantics for both, so the two paths
give the same bits.
"""

from __future__ import annotations

import math

PI = math.pi
TAU = 2.0 * math.pi


def wrap_pi(angle_rad):
    """``angle_rad`` wrapped to ``[-pi, pi)`` (rad); float or array."""
    return (angle_rad + PI) % TAU - PI


def wrap_2pi(angle_rad):
    """``angle_rad`` wrapped to ``[0, 2 pi)`` (rad); float or array."""
    return angle_rad % TAU


def angle_diff_rad(a_rad, b_rad):
    """Four-quadrant difference ``a - b`` wrapped to ``[-pi, pi)`` (rad): opposite directions give
    ``-pi``, never 0 (thesis Fig. 4-5); float or array."""
    return wrap_pi(a_rad - b_rad)
