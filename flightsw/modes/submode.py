"""PMNG: the submode manager (thesis sections 2.1 and 6.2), run every frame.

Transitions (each condition a named GncConfig parameter):

    STANDBY  -> DEPLOY   navigation valid (GPS fix, IMU, landing point uploaded), not yet trimmed
                         (after a restart in flight, :meth:`SubmodeManager.resume`: TERGUID if
                         the flight was in its terminal phase, else by height)
    STANDBY/DEPLOY -> WPACQ  navigation valid and trimmed (body rates within trim_rate_max, bank
                         within trim_roll_max; DEPLOY ends after deploy_max_s in any case),
                         above h_waypoints_min; -> HOMING lower down
    WPACQ    -> LOITER   within the capture distance of the loiter circle about WP1
    WPACQ/LOITER -> HOMING   the loiter's end height is reached, or the reachability guard trips
                         (the landing point's air position nearly out of the glide's reach)
    WPACQ/LOITER -> TERGUID  forced below h_LimE2T
    HOMING   -> ENEMNG   within the loiter radius of the aim point
    HOMING/ENEMNG -> TERGUID   below h_ThrsE2T with an optimal terminal plan (and an energy
                         excess of at most terguid_excess_max_m, unless the orbit would
                         cross a no-fly zone: :func:`energy_held`), or forced below
                         h_LimE2T (eqs. 228-229); with the simple approach instead: air-path
                         length left <= planned path + margin
    TERGUID  -> FINAL    h <= h_ThrsT2FC and |heading - approach heading| <= DeltaHDG_ThrsT2FC,
                         decided once where h first comes below h_ThrsT2FC (``final_gate_once``;
                         a heading error beyond it there: TERGUID flies on to the flare, eq. 231);
                         never with ``final_corrections = 0``
    any flying -> FLARE  h <= h_flare
    FLARE    -> LANDED   h <= h_landed

Every transition needs its condition on ``transition_confirm_frames`` consecutive frames,
so one bad sample never latches a submode (the flare needs a confirmed low height).
The energy figures come from the guidance's last cycle (2.5 Hz); PMNG itself is cheap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from flightsw.config import GncConfig
from links.angles import angle_diff_rad
from links.messages import NavState
from links.submodes import Submode  # the dialect's numbers, without the MAVLink stack


@dataclass(slots=True)  # a per-frame input record: not frozen (a frozen one costs ~6x to build, 25 times a second)
class ModeInput:
    nav: NavState
    approach_heading_rad: float
    energy_excess_m: float
    """Air path available minus air path needed for the approach (m), from guidance; NaN if unknown."""
    dist_to_aim_m: float
    """Distance still to fly to the energy-management orbit (m), 0 when on it; from guidance."""
    optimal_plan_available: bool = False
    """The terminal guidance's last search found an optimal plan (section 6.2)."""
    loiter_excess_m: float = float("nan")
    """Height to spare above the loiter's end (m), from guidance (GuidanceOutput); NaN unknown."""
    reach_margin_m: float = float("nan")
    """The reachability guard's margin (m of air path), from guidance; NaN unknown."""
    orbit_clear: bool = True
    """The energy-management orbit keeps out of the no-fly zones (from guidance): else no energy hold."""


def energy_held(config: GncConfig, energy_excess_m: float, orbit_clear: bool) -> bool:
    """The energy hold (``terguid_excess_max_m``): ENEMNG goes on orbiting while the simple law's
    energy excess (m of air path) is above the limit and the orbit keeps out of the no-fly zones."""
    return bool(config.terguid_excess_max_m) and energy_excess_m > config.terguid_excess_max_m and orbit_clear


class SubmodeManager:
    def __init__(self, config: GncConfig) -> None:
        self.config = config
        self.submode = Submode.STANDBY
        self._candidate: Submode | None = None
        self._confirmations = 0
        self._deploy_t0_s: float | None = None
        """When DEPLOY started (s of navigation time)."""
        self._below_final_frames = 0
        """Consecutive TERGUID frames below h_ThrsT2FC (the once-only gate decides on the confirmed count)."""
        self.final_declined = False
        """The TERGUID exit gate was passed with the heading off: no Final Corrections, on to the flare."""
        self.resumed: Submode | None = None
        """Restarted in flight (:meth:`resume`): the submode before; DEPLOY is skipped."""

    def resume(self, last: Submode) -> None:
        """A restart in flight, ``last`` the submode before it (past DEPLOY): no trim wait; from
        STANDBY, once the navigation is valid, back to TERGUID if the flight was in its terminal
        phase (TERGUID, FINAL, FLARE: the plan is searched afresh, and the 400 m gate and the
        flare height decide again), else the height picks WPACQ or HOMING as at a deployment."""
        self.resumed = last

    def reset_confirmations(self) -> None:
        """Forget a transition being confirmed (after a fault); the submode is kept."""
        self._candidate, self._confirmations = None, 0

    def update(self, inp: ModeInput) -> Submode:
        """The submode after this frame: a transition condition met on enough consecutive frames."""
        wanted = self._wanted(inp)
        if wanted == self.submode:
            self.reset_confirmations()
            return self.submode
        if wanted != self._candidate:
            self._candidate, self._confirmations = wanted, 0
        self._confirmations += 1
        if self._confirmations >= self.config.transition_confirm_frames:
            self.submode = wanted
            self.reset_confirmations()
            if wanted == Submode.DEPLOY:
                self._deploy_t0_s = inp.nav.t_s
        return self.submode

    def _wanted(self, inp: ModeInput) -> Submode:
        """The submode this frame's conditions call for (thesis 2.1, 6.2; eqs. 228-231)."""
        c, nav, mode = self.config, inp.nav, self.submode
        if mode == Submode.LANDED or not nav.valid:
            return mode  # keep the mode through a navigation drop-out; guidance holds its last output
        h = nav.height_agl_m
        if mode == Submode.FLARE:
            if h <= c.h_landed_m:
                mode = Submode.LANDED
        elif h <= c.h_flare_m:
            mode = Submode.FLARE
        elif mode in (Submode.STANDBY, Submode.DEPLOY):
            rate_deg_s = math.degrees(max(abs(w) for w in nav.omega_body_rad_s))
            untrimmed = rate_deg_s > c.trim_rate_max_deg_s or abs(math.degrees(nav.euler_rad[0])) > c.trim_roll_max_deg
            timed_out = mode == Submode.DEPLOY and nav.t_s - self._deploy_t0_s >= c.deploy_max_s
            if self.resumed in (Submode.TERGUID, Submode.FINAL, Submode.FLARE) and c.terminal_guidance:
                mode = Submode.TERGUID
            elif untrimmed and not timed_out and self.resumed is None:
                mode = Submode.DEPLOY
            else:
                mode = Submode.WPACQ if h > c.h_waypoints_min_m else Submode.HOMING
        elif mode in (Submode.WPACQ, Submode.LOITER):
            if c.terminal_guidance and h <= c.h_lim_e2t_m:
                mode = Submode.TERGUID
            elif inp.loiter_excess_m <= 0.0 or inp.reach_margin_m < 0.0:
                mode = Submode.HOMING
            elif mode == Submode.WPACQ and inp.dist_to_aim_m <= 0.0:
                mode = Submode.LOITER
        elif mode in (Submode.HOMING, Submode.ENEMNG):
            if c.terminal_guidance:
                enter = (h <= c.h_terguid_m and inp.optimal_plan_available and not energy_held(c, inp.energy_excess_m,
                                                                                              inp.orbit_clear)) \
                    or h <= c.h_lim_e2t_m
            else:
                enter = h <= c.h_terguid_m and inp.energy_excess_m <= c.energy_margin_m
            if enter:
                mode = Submode.TERGUID
            elif mode == Submode.HOMING and inp.dist_to_aim_m <= 0.0:
                mode = Submode.ENEMNG
        elif mode == Submode.TERGUID and c.final_corrections and not self.final_declined:
            self._below_final_frames = self._below_final_frames + 1 if h <= c.h_final_m else 0
            dhdg = abs(angle_diff_rad(nav.air_heading_rad, inp.approach_heading_rad))
            if h <= c.h_final_m and dhdg <= math.radians(c.dhdg_final_deg):
                mode = Submode.FINAL
            elif c.final_gate_once and self._below_final_frames >= c.transition_confirm_frames:
                self.final_declined = True  # the gate said no: TERGUID to the flare
        return mode
