"""Every threshold and tuning value of the terminal guidance generator (PGUI core), with units.

One frozen dataclass, :class:`GuidanceParams`. Build it from a mapping with
:meth:`GuidanceParams.from_mapping`, which rejects unknown keys and checks types and ranges;
defaults are the thesis' values where the thesis gives one (section 4.4, chapter 6).
"""

from __future__ import annotations

from dataclasses import dataclass

from flightsw.paramtable import ParamTable, param as _p
from links.timebase import FRAME_HZ


@dataclass(frozen=True)
class GuidanceParams(ParamTable):
    """Parameters of the direct-method terminal guidance (thesis ch. 4 and 6.1).

    Each field carries ``unit`` and ``doc`` in its dataclass metadata (``fields_table()`` lists
    them). Angles and rates are in degrees / degrees per second here for readability; the code
    converts them once.
    """

    WHAT = "guidance"  # names the record in messages (not a field: no annotation)

    # --- classification, section 4.4 (eq. 192 and the class list; see ERRATA) ---
    tr_max: float = _p(0.01, "1", "time-ratio limit TR_max of eq. (192): TR = |T_m - dt_tot|/T_m must be below it", low=0.0, low_open=True)
    psidot_lim1_deg_s: float = _p(7.0, "deg/s", "psidot_lim1: optimal when max |heading rate| is below it", low=0.0, low_open=True)
    psidot_lim2_deg_s: float = _p(10.0, "deg/s", "psidot_lim2: sub-optimal below it, not acceptable at or above; also the onset of the rate penalty (196)", low=0.0, low_open=True)
    heading_tol_deg: float = _p(20.0, "deg", "largest |four-quadrant angle difference| between the path's first/last direction and the boundary heading before a plan counts as unphysical (Fig. 4-5)", low=0.0, low_open=True)

    # --- the direct method, section 4.3.2 ---
    nodes: int = _p(20, "1", "N, the number of nodes along the virtual arc (eq. 173)", low=3)
    oversample: int = _p(4, "1", "evaluation points per node interval for time (178-180), heading (187) and rate (189); 1 reproduces the thesis exactly, more makes the time and the rate check converge to the flown path", low=1)

    # --- cost, eq. (198) ---
    k_psidot: float = _p(1.0e3, "s^2/(deg/s)", "k_psidot of (198): weight of the sum of |heading rate| over nodes at or beyond psidot_lim2 (196)", low=0.0)
    k_psi: float = _p(1.0e5, "s^2/rad^2", "k_psi of (198): weight of the squared initial and final heading errors (194-195)", low=0.0)
    k_nfz: float = _p(1.0e7, "s^2", "k_N of (198): penalty when the path through the nodes touches a no-fly zone (every segment checked)", low=0.0)

    # --- optimisation, sections 4.3.2 and 4.4.3 ---
    tau_scan_points: int = _p(64, "1", "points of the log-spaced scan of tau_f used to bracket every root of T(tau_f) = T_m", low=8)
    tau_min_ratio: float = _p(0.05, "1", "lowest tau_f scanned, as a fraction of T_m", low=0.0, low_open=True)
    tau_max_ratio: float = _p(4.0, "1", "highest tau_f scanned, as a multiple of T_m", low=0.0, low_open=True)
    root_iterations: int = _p(30, "1", "maximum iterations of the bracketed (Illinois) root refinement", low=1)
    root_tol_s: float = _p(1.0e-3, "s", "root refinement stops when |T(tau_f) - T_m| is below this", low=0.0, low_open=True)
    psidot_f_max_deg_s: float = _p(2.0, "deg/s", "TPO bound on the free final heading rate |psidot_f| (section 4.4.3: it stays within 1.5-2 deg/s)", low=0.0)
    psidot_f_scan_points: int = _p(9, "1", "values of psidot_f scanned by TPO across [-max, +max] (odd keeps 0)", low=1)
    psidot_f_refine_iterations: int = _p(4, "1", "half-width, in points, of the local psidot_f grid (2n+1 values over +-one scan step) refining the best scanned TPO value; 0 disables", low=0)
    tie_rate_deg_s: float = _p(2.0, "deg/s", "candidates of the same class whose max heading rate is within this of the best are near-equal; among them the one closest to the previous plan is kept", low=0.0)

    # --- beyond the thesis: curvature-bounded fallback (issue 4, item 7) ---
    auto_margin_deg_s: float = _p(0.5, "deg/s", "auto prefers the fallback to a new family plan whose max heading rate is within this of psidot_lim1 (a thin plan would turn sub-optimal at the next re-plan and jump); a plan of the stage already in force is kept", low=0.0)
    use_fallback: bool = _p(True, "-", "in auto mode, fly a Dubins path lengthened to the maneuver time when SPO and TPO give no optimal plan")
    fallback_turn_rate_deg_s: float = _p(6.5, "deg/s", "turn rate of the fallback's arcs (radius = airspeed / rate); keep it below psidot_lim1", low=0.0, low_open=True)
    fallback_candidates: int = _p(6, "1", "with a previous plan (or with fallback_margin_guard_s), the fallback compares this many valid lengthened paths and keeps the closest to it (the one of most wind margin)", low=1)
    fallback_margin_guard_s: float = _p(0.0, "s", "0: the fallback flies the first valid lengthened path (with a plan in force, the closest of fallback_candidates to it); > 0: of the first fallback_candidates valid paths, the one of most wind margin (solver.wind_margin_mps) over its part more than this long before its end", low=0.0)
    fallback_margin_floor_mps: float = _p(0.0, "m/s", "with fallback_margin_guard_s > 0: 0, the candidate of most wind margin; > 0, the usual choice (the first valid path, or the closest to the plan in force) among the candidates of at least this margin, and the one of most margin when none has it", low=0.0)
    fallback_loiter_radii: float = _p(0.0, "radii", "0: off; > 0: the fallback first tries paths that spend the excess in whole circles at the first pose within this many turn radii of the target's air position (dubins.loitered_paths), the usual lengthened paths after them", low=0.0)
    fallback_length_tol: float = _p(1.0e-4, "1", "relative length error allowed for the lengthened fallback path", low=0.0, low_open=True)

    # --- backup Point-to-Target, section 6.1.2 ---
    precheck_margin_s: float = _p(0.0, "s", "feasibility pre-check (227) with margin: plan only when T_vertical >= (1 - tr_max) T_horizontal + margin, else Point-to-Target (the TR slack lets an exact straight-in pass)")

    # --- output ---
    plan_eval_hz: float = _p(2.0, "Hz", "rate at which the chosen analytic path is evaluated before linear resampling to the control rate (heading error of the resampling is below 0.01 deg at 10 deg/s)", low=0.0, low_open=True)
    max_plan_samples: int = _p(100_000, "1", "cap on the samples of a plan (66 min at 25 Hz); only an absurdly long backup line is sampled more coarsely", low=100)
    control_rate_hz: float = _p(FRAME_HZ, "Hz", "rate of the resampled heading and heading-rate sequences for the tracker (the PGNC frame rate, links/timebase.py)", low=0.0, low_open=True)

    def __post_init__(self) -> None:
        self.check_fields()
        if self.psidot_lim1_deg_s > self.psidot_lim2_deg_s:
            raise ValueError("psidot_lim1_deg_s must not exceed psidot_lim2_deg_s")
        if self.tau_min_ratio >= self.tau_max_ratio:
            raise ValueError("tau_min_ratio must be below tau_max_ratio")
