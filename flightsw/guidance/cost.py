"""Cost function (198) of the modified direct method and its pieces (thesis section 4.4.1).

``J = (dt_tot - T_m)^2 + k_psidot * sum_{|psidot_j| >= lim2} |psidot_j|
      + k_psi * (dpsi_i^2 + dpsi_f^2) + k_N * dN``

* time error in s (squared, s^2);
* the heading-rate penalty (196) sums |psidot_j| in deg/s over the nodes at or beyond
  ``psidot_lim2`` (ERRATA: the absolute value, a fast left turn is as bad as a right one);
* the heading penalties (194)-(195) use the four-quadrant angle difference (rad) between the
  path's own heading (187, the direction of flight) at its first/last node and the boundary
  headings: opposite directions give pi, never 0 (Fig. 4-5, unphysical solutions);
* ``dN`` is 1 when the path (its polyline through the nodes, every segment) touches a no-fly
  zone (polygon or circle), else 0.

All functions are vectorised over leading axes and pure.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from links.angles import angle_diff_rad

from .params import GuidanceParams
from .problem import NoFlyZone
from .zones import crosses_any_zone

DEG = np.pi / 180.0


def segment_directions_rad(north_m: np.ndarray, east_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Direction (rad from north) of the first and of the last segment of each path (..., M)."""
    first = np.arctan2(east_m[..., 1] - east_m[..., 0], north_m[..., 1] - north_m[..., 0])
    last = np.arctan2(east_m[..., -1] - east_m[..., -2], north_m[..., -1] - north_m[..., -2])
    return first, last


@dataclass(frozen=True, eq=False)
class CostTerms:
    """The terms of (198) for a batch (all arrays of the batch shape).

    ``time_error_s`` = dt_tot - T_m (the missing time MT of eq. 204); ``rate_sum_deg_s`` the sum of
    (196); ``max_hdr_deg_s`` max |psidot_j|; ``heading_error_i_rad``/``_f_rad`` the four-quadrant
    differences; ``nfz_hit`` dN; ``total`` J.
    """

    time_error_s: np.ndarray
    rate_sum_deg_s: np.ndarray
    max_hdr_deg_s: np.ndarray
    heading_error_i_rad: np.ndarray
    heading_error_f_rad: np.ndarray
    nfz_hit: np.ndarray
    total: np.ndarray


def cost_terms(north_m, east_m, total_time_s, hdr_rad_s, path_heading_i_rad, path_heading_f_rad,
               heading_i_rad, heading_f_rad, maneuver_time_s: float, params: GuidanceParams,
               zones: Sequence[NoFlyZone] = (), zone_ne_m: tuple[np.ndarray, np.ndarray] | None = None) -> CostTerms:
    """Evaluate J (198) for paths ``(..., M)`` with heading rates ``(..., M-1)`` (rad/s).

    ``path_heading_i_rad``/``path_heading_f_rad`` are the path's own heading at its first and
    last node (eq. 187); ``heading_i_rad``/``heading_f_rad`` the boundary conditions.
    ``zone_ne_m`` optionally gives the node positions in the frame of the no-fly zones (the
    ground frame when there is wind); by default the path positions are used.
    """
    rate_deg = np.abs(np.asarray(hdr_rad_s)) / DEG
    over = rate_deg >= params.psidot_lim2_deg_s
    rate_sum = np.where(over, np.where(np.isfinite(rate_deg), rate_deg, 1e6), 0.0).sum(axis=-1)
    max_rate = rate_deg.max(axis=-1)
    dpsi_i = angle_diff_rad(path_heading_i_rad, heading_i_rad)
    dpsi_f = angle_diff_rad(path_heading_f_rad, heading_f_rad)
    if zones:
        zn, ze = zone_ne_m if zone_ne_m is not None else (north_m, east_m)
        hit = crosses_any_zone(zn, ze, zones)
    else:
        hit = np.zeros(np.shape(total_time_s), dtype=bool)
    time_err = np.asarray(total_time_s) - maneuver_time_s
    total = (time_err ** 2 + params.k_psidot * rate_sum
             + params.k_psi * (dpsi_i ** 2 + dpsi_f ** 2) + params.k_nfz * hit)
    return CostTerms(time_err, rate_sum, max_rate, dpsi_i, dpsi_f, hit, total)


#: Class names, best first (section 4.4; ERRATA for the thresholds).
CLASSES = ("optimal", "suboptimal", "unacceptable")


def classify(time_error_s, max_hdr_deg_s, heading_error_i_rad, heading_error_f_rad, nfz_hit,
             maneuver_time_s: float, params: GuidanceParams) -> np.ndarray:
    """Class index (0 optimal, 1 sub-optimal, 2 not acceptable) per section 4.4 with ERRATA.

    Not acceptable: ``TR >= TR_max`` or ``max|psidot| >= lim2`` or an unphysical end direction
    (|heading error| above ``heading_tol_deg``) or a no-fly-zone hit. Sub-optimal:
    ``lim1 <= max|psidot| < lim2``. Optimal: the rest.
    """
    tr = np.abs(np.asarray(time_error_s)) / maneuver_time_s
    tol = params.heading_tol_deg * DEG
    bad = ((tr >= params.tr_max) | ~(np.asarray(max_hdr_deg_s) < params.psidot_lim2_deg_s)
           | (np.abs(heading_error_i_rad) > tol) | (np.abs(heading_error_f_rad) > tol)
           | np.asarray(nfz_hit, dtype=bool))
    sub = np.asarray(max_hdr_deg_s) >= params.psidot_lim1_deg_s
    return np.where(bad, 2, np.where(sub, 1, 0))
