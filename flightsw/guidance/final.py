"""Final Corrections (``GncConfig.final_law = 1``): onto the approach line, brakes for the along-track error.

Thesis section 2.1 gives Final Corrections the job of correcting "the residual heading, the
lateral and longitudinal errors" before the flare; its section 7.2 traces the campaigns'
along-track dispersion to its absence. The law, in the landing-point frame (x along the
approach heading ``a``, into the ground wind; y to the right of it; the landing point at 0):

- lateral: the ground track is steered onto the approach line. The cross-track ground velocity
  wanted is ``-V y / L`` (``L = fc_lateral_lookahead_m``), at most ``V sin(fc_intercept_max_deg)``;
  the air velocity that gives it in the estimated wind is ``v_air_y = v_y - w_y`` and
  ``v_air_x = sqrt(V^2 - v_air_y^2)``; the air-heading command is ``a + atan2(v_air_y, v_air_x)``
  (the crab into the crosswind comes out of it). PCON holds that heading.
- along the approach: with the time to the ground ``T`` (ISA fall time at the navigation's
  estimated sink as it is, not the planning floor: a slow canopy's long glide must not look
  short), the touchdown point straight ahead is ``x_td = x + v_air_x T + D_x``, ``D`` the wind
  drift of the rest of the descent (the uplinked table below the vehicle with the knowledge
  error measured at it, the drift TERGUID plans with: flightsw/guidance/wind_frame.py). Braking
  slows the canopy by ``fc_airspeed_per_delta_s_mps`` per unit of deflection (the trim table of
  the vehicle file: 16.97 m/s at 0, 15.22 m/s at 0.5) at about the same sink, so it shortens the
  glide by that times ``T``: ``delta_s = delta_s_terminal + x_td / (T fc_airspeed_per_delta_s_mps)``
  within ``[0, fc_delta_s_max]`` (``x_td`` is predicted at the planning airspeed, the one of
  ``delta_s_terminal``). An undershoot is flown out only down to no brakes at all: with
  ``terguid_final_leg`` and ``fc_delta_s_trim`` the final glide is planned braked, so there
  is some to let off.

Pure: GuidanceInput in, GuidanceOutput out (``hdg_cmd_rad`` and ``delta_s_cmd``).
"""

from __future__ import annotations

import math

from flightsw.config import GncConfig
from flightsw.guidance.interface import (GuidanceInput, GuidanceOutput, bias_correlation_m, planning_air_data,
                                         wind_bias_ne_mps)
from flightsw.guidance.wind_frame import descent_drift_ne_m, descent_time_and_airspeed


def overshoot_brakes(config: GncConfig, overshoot_m: float, t_s: float) -> float:
    """The symmetric deflection that flies out a predicted overshoot of ``overshoot_m`` (m along
    the glide) in the ``t_s`` seconds to the ground: braking slows the canopy by
    ``fc_airspeed_per_delta_s_mps`` per unit of deflection about ``delta_s_terminal``, within
    ``[0, fc_delta_s_max]`` (an undershoot lets the brakes off, down to none)."""
    delta_s = config.delta_s_terminal + overshoot_m / (t_s * config.fc_airspeed_per_delta_s_mps)
    return max(0.0, min(config.fc_delta_s_max, delta_s))


class FinalCorrections:
    def __init__(self, config: GncConfig) -> None:
        self.config = config

    def update(self, inp: GuidanceInput) -> GuidanceOutput:
        c, nav = self.config, inp.nav
        a = inp.approach_heading_rad
        ca, sa = math.cos(a), math.sin(a)
        n, e = nav.pos_ned_m[0], nav.pos_ned_m[1]
        x, y = n * ca + e * sa, -n * sa + e * ca
        wn, we = nav.wind_ne_mps
        w_y = -wn * sa + we * ca
        v_sl, sink_sl = planning_air_data(c, nav, floor=False)
        t_s, airspeed = descent_time_and_airspeed(nav.height_agl_m, v_sl, sink_sl, inp.landing_alt_m)
        v_y_max = airspeed * math.sin(math.radians(c.fc_intercept_max_deg))
        v_y = max(-v_y_max, min(v_y_max, -airspeed * y / c.fc_lateral_lookahead_m))
        v_air_y = max(-airspeed, min(airspeed, v_y - w_y))
        v_air_x = math.sqrt(max(airspeed * airspeed - v_air_y * v_air_y, 0.0))
        heading = a + math.atan2(v_air_y, v_air_x)
        drift = descent_drift_ne_m(inp.wind_table, nav.height_agl_m, sink_sl, inp.landing_alt_m,
                                   wind_bias_ne_mps(nav), bias_correlation_m(c))
        x_td = x + v_air_x * t_s + drift[0] * ca + drift[1] * sa
        delta_s = overshoot_brakes(c, x_td, t_s)
        return GuidanceOutput(heading, 0.0, None, nav.t_s, nav.wind_ne_mps, 0.0, math.hypot(n, e),
                              (-drift[0], -drift[1]), ((n, e), (0.0, 0.0)), drift, delta_s_cmd=delta_s,
                              law="final corrections")
