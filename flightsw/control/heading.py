"""PCON: heading-rate command to asymmetric deflection, then to lines.

With ``GncConfig.tracker`` 1-3 a TERGUID or FINAL plan is tracked by the PID, LQR or MPC of
thesis chapter 5 (flightsw/control/tracker.py: the plan's heading window from the vehicle's
place on it, flightsw/control/reference.py) and the Point-to-Target backup by the PID on the
constant heading to the target (6.1.3); the tracker's heading-rate target then goes through
PCON's saturation at ``hdr_max`` and back to a deflection through the inverse of the tracker's
own conversion (Fig. 5-3; flightsw/control/hdr_conversion.py), which hands the tracker's
delta_a through unchanged inside the rate limit. Otherwise, and in the other submodes, the heading
loop (25 Hz) is either
- pursuit of the guidance's target point: ``hdr = 2 V sin(eta) / L`` (the L1 law: the rate
  of the circle through the vehicle, tangent to its air velocity, and the target point;
  ``eta`` the bearing error, ``L`` the distance, both recomputed every frame from the air
  position, i.e. the position minus the wind drift since the plan was made), or
- heading hold: ``hdr = hdr_ff + k * sin(hdg_cmd - hdg)``,
saturated at ``hdr_max``. The inverse of the steady turn gain maps the rate to asymmetric deflection,
``delta_a = hdr / hdr_per_delta_a`` (the steady state of thesis eq. 48).

The symmetric deflection follows the submode (:func:`symmetric_deflection`): the cruise value
before the terminal phase, one constant value through TERGUID and Final Corrections (the fixed
flight-path angle of thesis chapter 5), and the full pull of the flare (no steering). In the
pre-flare (:func:`in_preflare`, off by default) the asymmetric deflection is limited so that the
canopy comes level into the flare. links.deflection mixes the two into left/right lines within
the stroke, steering first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flightsw.config import TRACKER_CODES, GncConfig
from flightsw.control import hdr_lut_data, heading_model_data
from flightsw.control.factory import make_tracker
from flightsw.control.hdr_conversion import LookupHdr
from flightsw.control.linear_model import HeadingModel, euler_heading_rate_rad_s
from flightsw.control.params import TrackerParams
from flightsw.control.reference import plan_tau_now_s, plan_window, window_offsets_s
from flightsw.control.tracker import Tracker, TrackerInput, TrackerOutput
from flightsw.guidance.interface import GuidanceOutput
from flightsw.modes.submode import Submode
from links.angles import angle_diff_rad
from links.messages import NavState
from links.deflection import NEUTRAL, LineDeflection, SymAsym, to_lines


MIN_PURSUIT_DISTANCE_M = 20.0
"""Pursuit distance floor (m): keeps the L1 rate bounded when the target point is close."""


TERMINAL_SUBMODES = (Submode.TERGUID, Submode.FINAL)
"""The terminal phase: its submodes fly one constant symmetric deflection, and their plan (or
Point-to-Target backup) is what a configured tracker flies."""


def symmetric_deflection(config: GncConfig, submode: Submode) -> float:
    """The symmetric deflection of ``submode`` (fraction of stroke): ``delta_s_flare`` in the
    flare, ``delta_s_terminal`` through TERGUID and Final Corrections, else ``delta_s_cruise``."""
    if submode == Submode.FLARE:
        return config.delta_s_flare
    if submode in TERMINAL_SUBMODES:
        return config.delta_s_terminal
    return config.delta_s_cruise


def in_preflare(config: GncConfig, submode: Submode, height_agl_m: float) -> bool:
    """True in the pre-flare: a terminal submode below ``h_preflare_m`` (not 0) above the ground."""
    return config.h_preflare_m > 0.0 and submode in TERMINAL_SUBMODES and height_agl_m <= config.h_preflare_m


def tracker_params(config: GncConfig) -> TrackerParams:
    """The trackers' parameters for ``config``: its heading model (gain and time constant of
    the vehicle knowledge) and, for the MPC, an iteration budget only (``mpc_max_iter``): a
    wall-clock limit would make lockstep flights and campaign shots depend on the machine."""
    return TrackerParams().replace(k_psi_deg_s=config.hdr_per_delta_a_deg_s, t_psi_s=config.t_hdr_s,
                                   mpc_time_limit_s=0.0, hdr_conversion="lut" if config.tracker_hdr else "model")


def _target_from_air_position_m(nav: NavState, g: GuidanceOutput) -> tuple[float, float]:
    """The guidance target (``g.target_ne_m``, in the air frame of ``g.t_plan_s``) from the
    vehicle's air position now, north and east (m): the position moved back by the wind drift
    since the plan was made."""
    dt_s = nav.t_s - g.t_plan_s
    air_n = nav.pos_ned_m[0] - g.wind_ne_mps[0] * dt_s
    air_e = nav.pos_ned_m[1] - g.wind_ne_mps[1] * dt_s
    return g.target_ne_m[0] - air_n, g.target_ne_m[1] - air_e


def shipped_heading_model() -> HeadingModel:
    """The fitted (phi, psi, p, r) heading model of the vehicle that flies
    (flightsw/control/heading_model_data.py)."""
    return HeadingModel.reduced(heading_model_data.A, heading_model_data.B, heading_model_data.STATE_NAMES)


def tracker_model(config: GncConfig) -> HeadingModel:
    """The heading model ``config.tracker_model`` names: the first-order model of the config's
    gain and time constant (0) or the shipped fitted model (1)."""
    if config.tracker_model:
        return shipped_heading_model()
    return HeadingModel.first_order(config.hdr_per_delta_a_deg_s, config.t_hdr_s)


def shipped_hdr_lut() -> LookupHdr:
    """The steady-turn table of the vehicle that flies (flightsw/control/hdr_lut_data.py)."""
    table = hdr_lut_data.TABLE_DELTA_A_HDR_DEG_S
    return LookupHdr([a for a, _ in table], [math.radians(h) for _, h in table])


@dataclass(slots=True)  # a per-frame input record: not frozen (a frozen one costs ~6x to build, 25 times a second)
class ControlInput:
    nav: NavState
    submode: Submode
    guidance: GuidanceOutput


@dataclass(frozen=True, slots=True)
class ControlOutput:
    hdr_cmd_rad_s: float
    command: SymAsym
    lines: LineDeflection


NEUTRAL_OUTPUT = ControlOutput(0.0, SymAsym(0.0, 0.0), NEUTRAL)


class HeadingControl:
    def __init__(self, config: GncConfig) -> None:
        self.config = config
        self.tracker: Tracker | None = None
        self.backup_tracker: Tracker | None = None
        self._active: Tracker | None = None
        self.last_tracker_output: TrackerOutput | None = None
        """The tracker's output of the last frame it flew (delta_a, heading-rate target, flags)."""
        if config.tracker:
            params = tracker_params(config)
            lut = shipped_hdr_lut() if config.tracker_hdr else None
            model = tracker_model(config)
            self.tracker = make_tracker(TRACKER_CODES[config.tracker], params, model, hdr_lut=lut)
            self.backup_tracker = make_tracker("pid", params, model, hdr_lut=lut)
            self._offsets_s = window_offsets_s(params.horizon_steps + 1, params.control_rate_hz)
            self._zero_rates = np.zeros(self._offsets_s.size)  # the backup's constant-heading window
            self._zero_rates.setflags(write=False)

    def reset(self) -> None:
        for tracker in (self.tracker, self.backup_tracker):
            if tracker is not None:
                tracker.reset()
        self._active = None

    def _tracked_hdr(self, inp: ControlInput) -> float | None:
        """The configured tracker's heading-rate target (rad/s), or None where no tracker flies
        (called only when a tracker is configured)."""
        g, nav = inp.guidance, inp.nav
        if inp.submode not in TERMINAL_SUBMODES:
            self._active = None
            return None
        if g.plan is not None:
            tracker = self.tracker
            hdg, hdr = plan_window(g.plan, plan_tau_now_s(g.plan_tau_s, g.t_plan_s, nav.t_s), self._offsets_s)
        elif g.target_ne_m is not None:  # Point-to-Target: the constant heading to the target's air position
            tracker = self.backup_tracker
            dn, de = _target_from_air_position_m(nav, g)
            hdg, hdr = np.full(self._offsets_s.size, math.atan2(de, dn)), self._zero_rates
        else:
            self._active = None
            return None
        if tracker is not self._active:  # a tracker taking over starts afresh (integrator, last command)
            tracker.reset()
            self._active = tracker
        self.last_tracker_output = tracker.update(TrackerInput(nav.t_s, nav, hdg, hdr))
        return self.last_tracker_output.hdr_cmd_rad_s

    def update(self, inp: ControlInput) -> ControlOutput:
        c, g = self.config, inp.guidance
        if not inp.nav.valid or inp.submode in (Submode.STANDBY, Submode.DEPLOY, Submode.LANDED):
            return NEUTRAL_OUTPUT  # DEPLOY: the canopy trims itself on neutral lines (thesis 2.1)
        nav = inp.nav
        hdr = g.hdr_ff_rad_s
        tracked = self._tracked_hdr(inp) if self.tracker is not None else None
        if tracked is not None:
            hdr = tracked
        elif g.target_ne_m is not None:
            dn, de = _target_from_air_position_m(nav, g)
            distance_m = max(math.hypot(dn, de), MIN_PURSUIT_DISTANCE_M)
            eta = angle_diff_rad(math.atan2(de, dn), nav.air_heading_rad)
            hdr += 2.0 * c.airspeed_mps * math.sin(eta) / distance_m
        else:
            hdr += c.k_heading_per_s * math.sin(angle_diff_rad(g.hdg_cmd_rad, nav.air_heading_rad))
        hdr_max = math.radians(c.hdr_max_deg_s)
        hdr = max(-hdr_max, min(hdr_max, hdr))
        if inp.submode == Submode.FLARE:
            # thesis 2.1: the flare is full symmetric deflection at once; wings level, no steering
            # (steering would take stroke from the symmetric pull through the mixer's priority)
            command = SymAsym(delta_s=symmetric_deflection(c, inp.submode), delta_a=0.0)
            return ControlOutput(0.0, command, to_lines(command))
        if tracked is not None:  # the inverse of the tracker's own conversion (hdr_conversion.py)
            out = self.last_tracker_output
            delta_a = self._active.hdr.delta_a_for(hdr, out.delta_a, out.hdr_cmd_rad_s)
        else:
            rate_error = hdr - euler_heading_rate_rad_s(nav) if c.k_hdr_rate else 0.0
            delta_a = (hdr + c.k_hdr_rate * rate_error) / math.radians(c.hdr_per_delta_a_deg_s)
        limit = c.preflare_delta_a_max if in_preflare(c, inp.submode, nav.height_agl_m) else 1.0
        delta_s = symmetric_deflection(c, inp.submode)
        if math.isfinite(g.delta_s_cmd):  # the guidance's brakes: Final Corrections', the backup's
            delta_s = g.delta_s_cmd
        command = SymAsym(delta_s=delta_s, delta_a=max(-limit, min(limit, delta_a)))
        return ControlOutput(hdr, command, to_lines(command))
