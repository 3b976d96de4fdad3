"""GNC configuration: every rate, budget and threshold of the flight software, with units.

One validated, frozen record. ``from_mapping`` (used for the ``[gnc]`` table of a scenario
and, through ``from_toml``, for ``parafoil-fsw --gnc FILE``) rejects unknown keys and wrong
types with the key named, so a typo never silently falls back to a default. Thesis values are
cited by section.

A ``--gnc`` file holds the keys of the record at its top level (what a scenario's ``[gnc]``
table holds; ``parafoil-gcs launch`` writes that table to such a file for the flight
software)::

    h_final_m = 350.0
    opt_sol_cycles = 12

The vehicle knowledge below (airspeed, sink, turn rate at full deflection, turn-sink factor)
is checked against the trim of the vehicle it is meant for by tests/test_gnc_config.py.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from links.textfile import TextFileError, read_toml
from links.timebase import FRAME_PERIOD_S


class ConfigError(ValueError):
    """A configuration key is unknown, mistyped or out of range (the message names it)."""


_MAY_BE_ZERO = frozenset({"sink_per_hdr_m", "sink_plan_band_still_mps", "terguid_excess_max_m", "terminal_guidance", "terminal_time_margin", "terminal_time_margin_low", "terminal_time_margin_calm_mps", "backup_brakes", "backup_final_law", "terguid_brakes", "fault_hold_s",
                          "radalt_gps_tolerance_fraction", "tracker", "tracker_hdr", "guidance_fallback", "fallback_margin_guard_s", "fallback_margin_floor_mps", "fallback_loiter_radii", "final_corrections", "failure_injection",
                          "tracker_model", "h_preflare_m", "preflare_delta_a_max",
                          "k_hdr_rate", "nav_filter", "nav_air_data", "final_law",
                          "wind_bias_correlation_m", "nfz_margin_m", "final_gate_once",
                          "wp1_upwind_m", "loiter_exit_margin_m", "terguid_final_leg",
                          "sink_plan_floor", "sink_plan_band_mps", "fc_delta_s_trim",
                          "sink_still_air_rms_mps", "nav_brake_airspeed"})

_SWITCHES = ("terminal_guidance", "guidance_fallback", "final_corrections", "tracker_hdr", "tracker_model", "nav_filter",
             "nav_air_data", "sink_plan_floor", "final_law", "final_gate_once", "terguid_final_leg",
             "failure_injection", "backup_brakes", "backup_final_law", "terguid_brakes", "nav_brake_airspeed")
"""The on/off parameters: integers 0 or 1."""

_SIGNED = frozenset({"wp1_upwind_m", "wp1_cross_m", "terminal_time_margin_low_still"})
"""Offsets that may take either sign (WP1 downwind of the landing point, or to its left)."""

TRACKER_CODES = {0: "pursuit", 1: "pid", 2: "lqr", 3: "mpc"}
"""``GncConfig.tracker`` codes (a number, as every GNC parameter: the parameter protocol carries numbers)."""


@dataclass(frozen=True, slots=True)
class GncConfig:
    # --- executive (thesis section 2.3) ---
    guidance_divider: int = 10
    """PGUI runs every this many frames: 2.5 Hz at 25 Hz. Its own rate group: a cycle started
    at one slot is taken up at the next."""
    guidance_budget_ms: float = 20.0
    """Worker time budget of one PGUI cycle (ms); an active TERGUID cycle solves up to twice."""
    fault_hold_s: float = 1.0
    """After a core fault the frame commands the last good lines for up to this long (s), then
    neutral lines, until the chain runs clean again."""
    failure_injection: int = 0
    """1: MAV_CMD_INJECT_FAILURE from the ground is taken (a test bench's switch, as PX4's
    SYS_FAILURE_EN; flightsw/failures.py); 0: every injection is denied."""

    # --- vehicle knowledge used by guidance and control ---
    # defaults: the Space-Rider-class canopy at delta_s = 0, sea level, still air
    # (simulator/vehicles/space_rider_class.toml trims to V 16.97 m/s along the path, 16.40 m/s
    # horizontal, sink 4.37 m/s, 6.81 deg/s and 4.79 m/s sink at full asymmetric deflection;
    # tests/test_gnc_config.py holds these defaults to that trim)
    airspeed_mps: float = 16.4
    """Planning horizontal airspeed (m/s)."""
    sink_mps: float = 4.37
    """Planning vertical airspeed, positive down (m/s)."""
    sink_per_hdr_m: float = 3.49
    """Extra sink per heading rate in a turn (m/s per rad/s), K_psidot of thesis eq. 50: (sink in
    the full turn - sink in the glide) / heading rate of the full turn, the vehicle file's
    ``[reduced] k_psidot`` (3.49 m). The extra sink grows about as the square of the rate, so
    this secant of the full turn overestimates it in gentle turns (1.76 m at half the rate)."""
    hdr_per_delta_a_deg_s: float = 6.8
    """Steady heading rate at full asymmetric deflection (deg/s): the inverse control gain."""
    t_hdr_s: float = 0.68
    """Time constant of the heading rate's response to asymmetric deflection (s): Jann's
    first-order turn-rate model (thesis eq. 48), with ``hdr_per_delta_a_deg_s`` its gain; the
    model the PID, LQR and MPC trackers stand on (the vehicle file's ``[reduced] t_psi``, 0.68 s
    since the big-canopy yaw damping and inertia of issue 10 item 10; a least-squares first-order
    fit of the same step gives 0.77 s, and the turn settles within 5 % only after 14 s)."""

    # --- navigation (PNAV) ---
    nav_filter: int = 0
    """1: the navigation filter (flightsw/nav/estimator.py: a strapdown Kalman filter on the IMU
    corrected by GPS, baro and radar, and the wind and air-data filter); 0: the pass-through
    navigation (flightsw/nav/passthrough.py: the last fix, the IMU, a low-passed wind, the still-air sink). The
    filter's tuning: flightsw/nav/params.py. Not yet the default: on the tuning seeds (windy,
    seed 1, first 56 shots) it flew the miss p50/p90 from 85.8/428.9 m to 104.2/604.0 m. Its
    estimates are better (the airspeed within 0.5 m/s, the sink of a canopy 27 % off the
    planning one found in 20 s), but TERGUID carries the wind knowledge error at the vehicle
    unchanged down to the ground (eq. 200 with a constant bias), so a small change of the
    estimate moves the whole remaining drift by the bias times the fall time, and the plans
    of both navigations fly kilometres away on such shots (issue 11's work list)."""
    nav_air_data: int = 1
    """1: TERGUID plans with the navigation's estimated sea-level airspeed and sink (thesis Fig.
    7-3: a canopy heavier or draggier than the planning one sinks faster, so the plan's time to
    the ground is wrong by as much), each where the navigation has one: the filter estimates
    both, the pass-through navigation the sink only; 0, or without an estimate: the configured
    ``airspeed_mps`` and ``sink_mps``."""
    sink_plan_floor: int = 1
    """1: the sink TERGUID and Final Corrections plan with is at least the configured
    ``sink_mps``: the estimate where it is faster (beyond ``sink_plan_band_mps``), ``sink_mps``
    where it is slower. The two errors are not alike: a time to the ground over-predicted lets a
    plan spend the excess in loops far from the target, and the shortfall found later cannot be
    flown back; one under-predicted leaves an excess that the re-plans spend near it. Tuning
    seeds, the pass-through navigation's sink estimate (``windy`` seed 1, 60 shots): 1σ 143.8 m
    with the configured sink alone, 180.1 m with the estimate as it is, 111.4 m with this floor
    and band; (``calm`` seed 1, 40 shots) 68.4 m against 46.1 m. The reporting seeds: README.
    0: the estimate as it is."""
    sink_plan_band_mps: float = 0.3
    """With ``sink_plan_floor``: the estimated sink replaces ``sink_mps`` only when it is faster by
    more than this (m/s). Light turbulence moves the estimate of a canopy that sinks as configured
    by +-0.15 m/s (the ``no_fly_zone`` flight: 4.21-4.52 m/s about 4.37), and a plan on the edge
    of its time would take each such move as a shortfall."""
    sink_plan_band_still_mps: float = 0.0
    """With ``sink_plan_floor``, where the air is vertically still (``sink_still_air_rms_mps``):
    the band instead of ``sink_plan_band_mps`` (m/s). The band is there for the gusts' moves of
    the estimate; in still air the estimate does not move, and a canopy that sinks 0.1-0.3 m/s
    faster than configured (4.5 against 4.37 m/s) was planned for the configured sink and came
    to the end of each plan short (calm seed 1, shot 9: 104 m short, its plan from 800 m failing
    at 390 m). 0: in still air the estimate as soon as it is faster than ``sink_mps``."""
    sink_still_air_rms_mps: float = 0.35
    """Where the navigation finds the air vertically still (its ``sink_rough_mps`` below this,
    m/s): the plans take the estimated sink once it is faster than ``sink_mps`` by
    ``sink_plan_band_still_mps`` (their floor stays), and with ``terguid_final_leg`` the final
    approach fix is placed for the estimated sink as it is, slower than ``sink_mps`` too, so a
    slow canopy's longer glide is planned for. In gusty air the band and the floor hold: the
    vertical gusts of the final glide are not foreseen by any estimate above. 0.35: the still air of the calm
    campaign reads 0.06-0.38 m/s after the first 100 s, light turbulence 0.45-0.75, moderate
    0.87-1.8 (windy seed 1). 0: off."""

    # --- guidance (simple homing / energy management / final approach) ---
    wind_bias_correlation_m: float = 500.0
    """Correlation length in height of the wind table's knowledge error the guidance assumes (m):
    the error measured at the vehicle (estimate minus table) is added to the table below it as
    ``b exp(-(h_vehicle - h) / L)``, the expected error of a table whose error is a Gauss-Markov
    process in height (flightsw/guidance/wind_frame.py); 500 m, the correlation the windy
    campaigns draw the table error with (REFERENCES.md gives none for a real upload). 0: the
    thesis' rule, the error held unchanged to the ground (eq. 200 with a constant correction,
    the thesis configurations keep it). On the tuning seeds (windy, seed 1, 53 shots) 500 m
    flew the miss p50/p90/max/mean from 84.9/411.6/880.5/164.7 m to 77.6/317.1/714.2/134.8 m."""
    hdr_plan_deg_s: float = 5.0
    """Turn rate the planner assumes (deg/s), below psidot_lim1 = 7 deg/s (thesis 4.4) for margin."""
    hdr_loiter_deg_s: float = 3.5
    """Turn rate while losing height in energy management (deg/s)."""
    loiter_enter_radii: float = 1.0
    """Energy management starts within this many planning turn radii of the loiter orbit."""
    # --- the mission's first part: deployment, waypoints, loiter (thesis 2.1) ---
    trim_rate_max_deg_s: float = 8.0
    """Deployment and trim: the vehicle is trimmed when its largest body rate is at most this
    (deg/s) and its bank within ``trim_roll_max_deg``; until then (DEPLOY) the lines stay
    neutral. A start already trimmed skips DEPLOY."""
    trim_roll_max_deg: float = 10.0
    """Deployment and trim: largest bank of a trimmed vehicle (deg; the straight glide's is 0)."""
    deploy_max_s: float = 30.0
    """Deployment and trim: DEPLOY ends after this long even if the rates have not settled (s;
    turbulence that keeps them up must not keep the lines neutral for the whole flight)."""
    h_waypoints_min_m: float = 2500.0
    """Waypoint Acquisition and Loiter only from above this height (m): lower down the flight
    goes from trim straight to HOMING (there is not enough height for a loiter to be worth it)."""
    wp1_upwind_m: float = 1500.0
    """WP1, the loiter's centre: this far upwind of the landing point along the approach (m,
    ground-fixed, the landing point frame's x): drifting while it loiters carries the vehicle
    towards the landing point, never away from it."""
    wp1_cross_m: float = 0.0
    """WP1's offset across the approach (m, to the right of it)."""
    loiter_radius_m: float = 400.0
    """Radius of the ground-fixed loiter circle about WP1 (m): wide enough that the turn rate the
    circle takes downwind in a 12 m/s wind (ground speed 27 m/s) stays within hdr_max."""
    loiter_exit_margin_m: float = 150.0
    """The loiter ends this much height (m) above what homing from there to the landing point
    and arriving at h_ThrsE2T needs (the homing height is the air distance over the glide ratio)."""
    reach_reserve_m: float = 1500.0
    """Reachability guard (WPACQ, LOITER): the waypoint phase ends as soon as the air path the
    height still allows, V T(h), exceeds the air path to the landing point's air position (the
    table plus the knowledge error the vehicle measures) by less than this (m)."""
    energy_margin_m: float = 1500.0
    """With the simple approach (``terminal_guidance = 0``) ENEMNG ends when the air path the
    height still allows exceeds the shortest approach path by no more than this (m): about one
    loiter orbit, which the lengthened approach path then absorbs."""
    terminal_guidance: int = 1
    """1: TERGUID flies the direct-method plan (thesis ch. 4 and 6); 0: the simple Dubins approach."""
    h_terguid_m: float = 1500.0
    """h_ThrsE2T: no terminal guidance above this height (m), thesis eq. 228."""
    terguid_excess_max_m: float = 1500.0
    """Above h_LimE2T, ENEMNG hands over to TERGUID only when the air path the height still
    allows exceeds the simple law's shortest approach path by at most this (m); until then the
    vehicle orbits upwind of the landing point's air position (flightsw/guidance/simple.py) and
    no plan search runs. From 1500 m that excess is 4-5 km, and the thesis' condition alone (an
    optimal plan below h_ThrsE2T) takes a plan that spends it on loops far from the target,
    where an error in the sink or the wind below leaves the vehicle out of reach. With 1500 m
    the hold lasts to h_LimE2T in most flights (the excess there is about 2.3 km): the plan
    starts near the target. In wind the touchdown heading error p50 halves on both seed sets
    (windy reporting seeds 29.0 -> 12.8 deg, the paired difference -16.2 deg [-22.3, -7.2]),
    the miss figures do not move beyond their intervals, and a quarter of the searches go
    (README, issue 11). Where the orbit would cross a no-fly zone the hold gives way
    (``GuidanceOutput.orbit_clear``). 0: off, the thesis' condition alone."""
    h_lim_e2t_m: float = 800.0
    """h_LimE2T: TERGUID is forced below this height even without an optimal plan (m), eq. 229."""
    terminal_time_margin: float = 0.10
    """Fraction of the time still to fly above h_final_m that the TERGUID plan keeps in hand (-):
    a plan that needs exactly all of it fails at the first shortfall (a stronger headwind, a turn
    that sinks more); re-planning every 6 s spends the slack, and none is left at h_final_m."""
    terminal_time_margin_low: float = 0.06
    """Fraction of the time to the ground the TERGUID plan keeps in hand below h_final_m (-),
    and of the time from h_final_m kept on top of ``terminal_time_margin`` above it (so the
    slack is continuous there): ``T_m = T - m (T - T_final) - m_low min(T, T_final)``. With
    ``terminal_time_margin`` alone the last 1.4 km of air path is planned with no slack, and a
    canopy that sinks faster or meets more headwind than planned comes to the end of it short,
    its plan lost near h_final_m (windy seed 0: 42 of 100 shots more than 100 m short). Slack
    not needed is spent by the next re-plans. 0.06 (0.03 and 0.10 compared on the tuning seeds)
    with ``terminal_time_margin_low_still`` 0: windy reporting seeds 1σ 134.9 -> 107.5 m, the
    paired difference -27.4 m [-48.6, -7.5]; calm unchanged (README, issue 11). 0: none below
    h_final_m."""
    terminal_time_margin_low_still: float = -1.0
    """Where the navigation finds the air vertically still (``sink_rough_mps`` below
    ``sink_still_air_rms_mps``): ``terminal_time_margin_low`` instead of that one (-). Negative
    (the default): the same as ``terminal_time_margin_low``. Without ``terguid_brakes``, slack
    that a re-plan cannot spend on a straight final is landed long in still air (calm tuning
    seeds with 0.06 everywhere: 31 m long on average, against 11 m short), and 0 was the
    default; with the brakes to fly it off, 0.06 everywhere (README, "Brakes for the slack")."""
    terminal_time_margin_calm_mps: float = 0.0
    """> 0: ``terminal_time_margin_low_still`` only where the estimated wind at the vehicle is
    below this as well (m/s): smooth air in a strong wind still has the table's knowledge
    error below the vehicle to allow for. 0: wherever the air is vertically still."""
    terguid_final_leg: int = 0
    """1: above h_ThrsT2FC the TERGUID plan ends at the final approach fix, the start of the
    straight glide from h_ThrsT2FC along the approach (flightsw/guidance/terminal.py), so the
    vehicle reaches the gate of section 6.2 on the approach heading; 0: the plan ends at the
    landing point (the thesis' problem, eqs. 199-201), and the heading at 400 m is wherever the
    plan's last turn leaves it."""
    nfz_margin_m: float = 30.0
    """The no-fly zones the plans keep out of are the uplinked polygons grown by this (m;
    flightsw/guidance/zones.py): room for the tracking error about the plan and the ground
    track's error from the wind knowledge error between re-plans. 0: the uplinked outline."""
    guidance_fallback: int = 1
    """1: when SPO and TPO give no optimal plan, TERGUID flies the lengthened Dubins path (beyond
    the thesis, flightsw/guidance/solver.py); 0: the thesis' strategy alone, SPO then TPO (6.1)."""
    fallback_margin_guard_s: float = 0.0
    """With ``guidance_fallback``: > 0, of the first candidate lengthened Dubins paths the one
    that keeps the most wind margin, the steady extra headwind (m/s) it could still absorb and
    reach the target, over its part more than this long before its end (s;
    flightsw/guidance/solver.py ``wind_margin_mps``); 0, the first path found, whose family
    order puts the excess into a longer final flown from far downwind with no margin, where an
    error in the wind below puts the target out of reach. 60 s shortened the windy tail on the
    tuning seeds, but it stays off: its paths turn late, and the no_fly_zone scenario then ends
    in the backup (README, issue 11)."""
    fallback_margin_floor_mps: float = 0.0
    """With ``fallback_margin_guard_s`` > 0: 0, the candidate of most wind margin; > 0 (m/s), the
    path the fallback flies without the guard (the first, or the closest to the plan in force)
    unless its margin is under this floor: then the first closest of those at or over it, and
    with none, the one of most margin."""
    fallback_loiter_radii: float = 0.0
    """With ``guidance_fallback``: > 0, the lengthened Dubins fallback first tries paths that spend
    the excess in whole circles of its turn radius at the first pose within this many radii of
    the landing point's air position, then a pattern of less than one circle's excess
    (flightsw/guidance/dubins.py ``loitered_paths``); the usual paths after them. The usual
    first path puts the excess into a long final flown back from far out, with no air path to
    spare from its far point on (calm seed 0, shot 87: from 800 m out to 1.4 km at 420 m, then
    197 m short). 0: off."""
    final_corrections: int = 1
    """1: TERGUID hands over to Final Corrections at h_final_m (6.2); 0: TERGUID flies on to the
    flare, as the thesis' Monte Carlo campaigns flew (section 7.2: Final Corrections off)."""
    opt_sol_cycles: int = 15
    """OptSolCycles: PGUI cycles between plan recomputations in TERGUID (15 = 6 s), section 6.3."""
    suboptimal_trg_thrs: int = 1
    """SuboptimalTrgThrs (section 6.3): a sub-optimal plan is accepted only when it ends this many
    failed searches in a row (a sub-optimal result counts as one); before, the plan in force is
    kept. The thesis uses 5; 1 (the default until a campaign says otherwise) accepts it at once."""
    backup_trg_thrs: int = 25
    """BackupTrgThrs: failed searches in a row before the Point-to-Target backup, section 6.3."""
    backup_final_law: int = 0
    """1: below ``h_final_m`` TERGUID's backup flies the Final Corrections law
    (flightsw/guidance/final.py: onto the approach line, the crab into the crosswind, brakes for
    the overshoot) instead of the Point-to-Target line: the flights whose plan is lost in the
    last few hundred metres (most of them) then touch down on the approach heading. 0: the
    Point-to-Target backup to the flare (thesis 6.1.2)."""
    backup_brakes: int = 0
    """1: below ``h_final_m`` TERGUID's Point-to-Target backup brakes for its predicted overshoot,
    as Final Corrections' law does (flightsw/guidance/final.py): the air path the height leaves
    at the estimated sink as it is, less the distance to the landing point's air position,
    shortened by ``fc_airspeed_per_delta_s_mps`` per unit of deflection, within ``[0,
    fc_delta_s_max]``. The backup takes over from a plan lost in the last few hundred metres
    (a third of the calm flights from 300-450 m), and a plan that kept time in hand
    (``terminal_time_margin_low``) hands it over with that slack unspent. 0: the backup flies
    at the submode's deflection (thesis 6.1.2)."""
    terguid_brakes: int = 1
    """1: below ``h_final_m`` TERGUID (and Final Corrections on its plan, ``final_law = 0``)
    brake for the predicted overshoot of the plan in force, as Final Corrections' law does
    (flightsw/guidance/final.py ``overshoot_brakes``): the air path the height leaves at the
    estimated sink as it is, less the plan's air path still ahead of the vehicle. The slack of
    ``terminal_time_margin_low`` is then flown off with the brakes on a straight final, where a
    re-plan cannot spend it, and given back (brakes off) where the air sinks faster than
    foreseen. With the slack in still air too (``terminal_time_margin_low_still`` negative),
    reporting seeds (seed 0, 100 shots, paired): calm 1σ 48.6 -> 34.8 m (-13.8 [-26.8, -1.4]),
    windy 107.5 -> 93.0 m (-14.4 [-25.9, +4.0]). 0: the submode's deflection (thesis 5: one
    flight-path angle)."""
    final_law: int = 0
    """How Final Corrections fly (below ``h_final_m``): 0 on the TERGUID plan, re-planned to the
    landing point; 1 the Final Corrections law (flightsw/guidance/final.py: onto the approach
    line, brakes for the overshoot), thesis 2.1 and 7.2."""
    fc_lateral_lookahead_m: float = 150.0
    """Final Corrections: distance over which a lateral offset from the approach line is flown out (m)."""
    fc_intercept_max_deg: float = 40.0
    """Final Corrections: largest angle of the ground track to the approach line (deg)."""
    fc_airspeed_per_delta_s_mps: float = 3.5
    """Final Corrections: airspeed lost per unit of symmetric deflection at about the same sink
    (m/s): the Space-Rider-class trim, 16.97 m/s at 0 and 15.22 m/s at 0.5 (README's trim table)."""
    fc_delta_s_max: float = 0.5
    """Final Corrections: the most symmetric deflection the brakes use for an overshoot (fraction
    of stroke); above it the turn rate falls off (2.97 deg/s at 0.5) and steering would suffer."""
    fc_delta_s_trim: float = 0.0
    """Final Corrections with ``terguid_final_leg``: the symmetric deflection the straight final
    glide from ``h_final_m`` is planned at (fraction of stroke). The final approach fix is placed
    for the airspeed ``fc_airspeed_per_delta_s_mps`` times (this - ``delta_s_terminal``) slower
    than the planning airspeed, so Final Corrections reach it holding this deflection and can
    let the brakes off for an undershoot as well as pull them for an overshoot. 0: planned
    unbraked, an undershoot cannot be flown out."""
    h_final_m: float = 400.0
    """h_ThrsT2FC: final corrections below this height (m), thesis eq. 230."""
    dhdg_final_deg: float = 10.0
    """DeltaHDG_ThrsT2FC: heading error allowed to enter final corrections (deg), thesis eq. 231."""
    final_gate_once: int = 1
    """1: the TERGUID exit is decided once, where the height first comes below ``h_final_m``
    (confirmed on ``transition_confirm_frames`` frames): Final Corrections if the heading error
    is within ``dhdg_final_deg`` there, else TERGUID flies on to the flare (section 6.2: "a
    direct transition from TERGUID to flare"). 0: the gate is checked on every frame below
    ``h_final_m``, and Final Corrections start whenever the heading comes within it."""
    h_flare_m: float = 10.0
    """Flare (full symmetric deflection) below this height (m)."""
    lookahead_s: float = 8.0
    """Pure-pursuit look-ahead along the planned path (s of flight)."""

    # --- control (PCON) ---
    tracker: int = 2
    """How PCON tracks a TERGUID plan (thesis chapter 5): 0 pursuit of a look-ahead point on the
    plan (beyond the thesis), 1 PID on the heading with the finite-difference rate (5.1), 2 LQR
    over the prediction horizon (5.3, eqs. 217-224), 3 constrained MPC (5.2, eqs. 206-211). With
    1-3 the Point-to-Target backup is tracked by the PID on the constant heading to the target
    (6.1.3); the other submodes keep their laws. The trackers' own gains: flightsw/control/params.py.
    The LQR is the default since the big-canopy vehicle (issue 10): on the tuning seeds (windy,
    seed 1, 100 shots) it cut the miss p90 from 876 to 421 m against pursuit, mostly through the
    backup's PID on the constant heading to the target."""
    tracker_hdr: int = 0
    """How a tracker's delta_a becomes PCON's heading-rate target (thesis 5.3, Fig. 5-3): 0 the
    heading model one step ahead from the current state (the thesis' choice), 1 the look-up
    table of the vehicle's steady turns (Fig. 3-3; flightsw/control/hdr_lut_data.py, built by
    ``parafoil-sim hdr-lut``)."""
    tracker_model: int = 1
    """The heading model the PID, LQR and MPC trackers stand on: 0 Jann's first-order turn-rate
    model (thesis eq. 48: gain ``hdr_per_delta_a_deg_s``, time constant ``t_hdr_s``), 1 the
    (phi, psi, p, r) model of the vehicle that flies, fitted to its 9-state linearisation
    (flightsw/control/heading_model_data.py, built by ``parafoil-sim tracker-model``): it keeps
    the roll-yaw oscillation a big canopy's turn goes through (the dip of the heading-rate
    step), which the first-order model has not."""
    k_heading_per_s: float = 0.25
    """Heading-loop gain (1/s): heading-rate command per sin(heading error); 2 / lookahead_s
    makes the pure-pursuit loop fly circles of the planned radius."""
    k_hdr_rate: float = 1.0
    """Gain of PCON's heading-rate loop (1) for the pursuit and heading-hold laws: ``delta_a =
    (hdr_cmd + k (hdr_cmd - hdr)) / K``, ``hdr`` the measured heading rate (body rates through
    the Euler kinematics); 0 is the open-loop inverse of the steady turn. 1 on the tuning seeds
    (calm, seed 1, 100 shots, pursuit): miss p50 46.5 -> 36.3 m, the big canopy's slow rate
    response otherwise lags every heading correction."""
    hdr_max_deg_s: float = 6.8
    """Heading-rate command saturation (deg/s)."""
    delta_s_cruise: float = 0.0
    """Symmetric deflection in gliding flight before the terminal phase, fraction of stroke."""
    delta_s_terminal: float = 0.0
    """Symmetric deflection held through TERGUID and Final Corrections, fraction of stroke: the
    terminal phase flies one constant symmetric command, i.e. one flight-path angle (thesis 3.2,
    5: "a fixed value of FPA is considered"). ``sink_mps``, ``airspeed_mps`` and the trackers'
    model (``parafoil-sim tracker-model``) are those of this deflection: change them together."""
    delta_s_flare: float = 1.0
    """Symmetric deflection in the flare, fraction of stroke (thesis 2.1: the maximum, at once)."""
    h_preflare_m: float = 0.0
    """Pre-flare (thesis 2.1: "the parafoil is stabilized to prepare it for the flare"): below
    this height (m) and above ``h_flare_m`` the asymmetric deflection is limited to
    ``preflare_delta_a_max``, so the canopy comes level into the flare instead of in a turn.
    0 turns it off (the default: the thesis' campaigns steer to the flare)."""
    preflare_delta_a_max: float = 0.3
    """Largest |delta_a| in the pre-flare (fraction of the full asymmetric stroke)."""

    # --- landing detection ---
    h_landed_m: float = 0.5
    """Height below which the vehicle is on the ground (m)."""
    transition_confirm_frames: int = 3
    """A submode transition needs its condition on this many consecutive frames (-): one sample
    never latches a submode (a flare needs a confirmed low height: 3 frames, 0.12 s, 0.5 m of sink)."""

    # --- input checks at the link boundary (flightsw/nav/sample_check.py) ---
    sample_lead_max_s: float = 0.5
    """A sample stamped more than this after the last frame time is refused as from the future (s).
    Lockstep samples lead the last frame by one period (0.04 s)."""
    gps_speed_max_mps: float = 150.0
    """Largest ground speed a fix may report, and the largest speed between two fixes (m/s)."""
    gps_jump_tolerance_m: float = 50.0
    """A fix farther than this plus ``gps_velocity_change_max_mps`` x elapsed time from where the
    last good fix's velocity carries it is refused as a jump (m)."""
    gps_velocity_change_max_mps: float = 40.0
    """Largest change of ground velocity between two fixes (m/s): more than twice the airspeed, a
    full turn in a gust. The bound was once ``gps_speed_max_mps`` (150 m/s) about the last fix
    itself; with it a 400 m glitch became reachable after 2.7 s and was believed."""
    gps_jump_reanchor: int = 25
    """After this many fixes in a row refused as jumps, the next consistent pair is believed (-):
    the last good fix was the wrong one. 25 fixes are 5 s at 5 Hz, as long as a GPS dropout the
    navigation dead-reckons through: a glitch shorter than that is refused whole. With 5 (1 s)
    the ``sensor_faults`` scenario's 3 s, 400 m glitch was believed after 1 s, the navigation
    jumped 400 m for 2 s, and the flight landed 122.7 m out instead of 75.0 m."""
    altitude_range_m: float = 40000.0
    """GPS altitudes beyond +-this (m above mean sea level) are refused."""
    accel_max_mps2: float = 200.0
    """Largest specific force accepted from the IMU (m/s^2, about 20 g)."""
    gyro_max_rad_s: float = 10.0
    """Largest body rate accepted from the IMU (rad/s)."""
    pressure_range_hpa: float = 1100.0
    """Static pressures outside (0, this] are refused (hPa)."""
    quat_norm_tolerance: float = 0.01
    """|q| must be within 1 +- this for the attitude to be accepted (-)."""
    radalt_range_max_m: float = 1600.0
    """Radar heights above this are refused (m; the sensor is valid to 1500 m)."""
    radalt_gps_tolerance_m: float = 25.0
    """A radar height differing from the GPS height above the landing point by more than this
    plus ``radalt_gps_tolerance_fraction`` of it is refused (m)."""
    radalt_gps_tolerance_fraction: float = 0.05
    """... plus this fraction of the GPS height (-): the radar's tolerance grows with height."""
    nav_brake_airspeed: int = 1
    """1: the pass-through navigation's wind estimate (GPS ground velocity minus the air
    velocity along the yaw) takes the airspeed at the symmetric deflection commanded on the
    frame before: ``airspeed_mps`` less ``fc_airspeed_per_delta_s_mps`` per unit of deflection
    beyond ``delta_s_terminal`` (the deflection within ``[0, fc_delta_s_max]``, the brakes'
    own model). 0: ``airspeed_mps`` whatever the brakes, so the airspeed they take off reads as
    a headwind (1.75 m/s at 0.5; calm seed 1, shot 6: -1.7 m/s read in still air, the brakes
    held at 0.5 from 390 m, 58 m long): the guidance then predicts a shorter glide over the
    ground than the canopy flies. Tuning seeds, paired: calm (seed 1, 100 shots) 1σ 35.8 ->
    25.6 m, windy (seed 1, 200 shots) 88.5 -> 80.9 m; reporting seeds: README."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ConfigError(f"gnc.{f.name}: expected a finite number, got {value!r}")
            if f.name.startswith("delta_s"):
                if not 0.0 <= value <= 1.0:
                    raise ConfigError(f"gnc.{f.name}: must be within [0, 1], got {value!r}")
            elif f.name in _SIGNED:
                pass
            elif value < 0 or (value == 0 and f.name not in _MAY_BE_ZERO):
                raise ConfigError(f"gnc.{f.name}: must be positive, got {value!r}")
        for name in _SWITCHES:
            if getattr(self, name) not in (0, 1):
                raise ConfigError(f"gnc.{name}: must be 0 or 1, got {getattr(self, name)!r}")
        if self.fc_delta_s_max > 1.0 or self.fc_intercept_max_deg >= 90.0:
            raise ConfigError(f"gnc.fc_delta_s_max must be within (0, 1] and gnc.fc_intercept_max_deg below 90, got "
                              f"{self.fc_delta_s_max!r} and {self.fc_intercept_max_deg!r}")
        if self.fc_delta_s_trim > self.fc_delta_s_max:
            raise ConfigError(f"gnc.fc_delta_s_trim: must be at most gnc.fc_delta_s_max ({self.fc_delta_s_max!r}), "
                              f"got {self.fc_delta_s_trim!r}")
        for low in ("terminal_time_margin_low", "terminal_time_margin_low_still"):
            if self.terminal_time_margin + getattr(self, low) >= 1.0:
                raise ConfigError(f"gnc.terminal_time_margin + gnc.{low}: must be below 1 (the plan keeps no time to "
                                  f"fly), got {self.terminal_time_margin!r} + {getattr(self, low)!r}")
        if self.preflare_delta_a_max > 1.0:
            raise ConfigError(f"gnc.preflare_delta_a_max: must be within [0, 1], got {self.preflare_delta_a_max!r}")
        if 0.0 < self.h_preflare_m <= self.h_flare_m:
            raise ConfigError(f"gnc.h_preflare_m: must be 0 (off) or above h_flare_m ({self.h_flare_m!r}), "
                              f"got {self.h_preflare_m!r}")
        if self.tracker not in TRACKER_CODES:
            raise ConfigError(f"gnc.tracker: must be one of {', '.join(f'{k} ({v})' for k, v in TRACKER_CODES.items())}, "
                              f"got {self.tracker!r}")
        for name in ("guidance_divider", "opt_sol_cycles", "backup_trg_thrs", "suboptimal_trg_thrs",
                     "transition_confirm_frames", "gps_jump_reanchor", "tracker", *_SWITCHES):
            if not isinstance(getattr(self, name), int):
                raise ConfigError(f"gnc.{name}: expected an integer, got {getattr(self, name)!r}")

    def braked_airspeed_mps(self, airspeed_mps: float, delta_s: float) -> float:
        """The airspeed (m/s) at symmetric deflection ``delta_s`` of a canopy that flies
        ``airspeed_mps`` at ``delta_s_terminal``: ``fc_airspeed_per_delta_s_mps`` lost per unit
        of deflection beyond it (the brakes' model of Final Corrections, the navigation and the
        final approach fix)."""
        return airspeed_mps - self.fc_airspeed_per_delta_s_mps * (delta_s - self.delta_s_terminal)

    @property
    def frame_period_s(self) -> float:
        """The PGNC frame (s): links/timebase.py, not configurable (both processes share it)."""
        return FRAME_PERIOD_S

    @property
    def plan_radius_m(self) -> float:
        """Turn radius at the planning turn rate (m)."""
        return self.airspeed_mps / math.radians(self.hdr_plan_deg_s)

    @classmethod
    def from_toml(cls, path: str | Path) -> "GncConfig":
        """The record from a ``--gnc`` TOML file (keys at the top level, see the module doc);
        ConfigError naming the file (and the key) if it cannot be read or is refused."""
        path = Path(path)
        try:
            values = read_toml(path, "a TOML file")
        except TextFileError as exc:
            raise ConfigError(str(exc)) from None
        tables = sorted(k for k, v in values.items() if isinstance(v, dict))
        if tables:
            raise ConfigError(f"{path}: table(s) {', '.join(tables)}: the gnc keys go at the top level of the file")
        return cls.from_mapping(values, where=f"{path}: gnc")

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any], where: str = "gnc") -> "GncConfig":
        known = {f.name: f for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - set(known))
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {', '.join(unknown)}")
        kwargs = {}
        for key, value in values.items():
            default = getattr(cls(), key)
            if isinstance(default, int) and not isinstance(default, bool) and not isinstance(value, int):
                raise ConfigError(f"{where}.{key}: expected an integer, got {value!r}")
            if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
                try:
                    value = float(value)
                except OverflowError:
                    raise ConfigError(f"{where}.{key}: expected a finite number, got an integer of "
                                      f"{value.bit_length()} bits") from None
            kwargs[key] = value
        try:
            return cls(**kwargs)
        except ConfigError as exc:
            raise ConfigError(str(exc).replace("gnc.", f"{where}.", 1)) from None
