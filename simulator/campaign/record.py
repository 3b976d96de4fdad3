"""A rerun recording of one in-process flight (``parafoil-mc replay --rrd FILE``).

:class:`FlightRecorder` is an ``after_frame`` hook of :class:`InProcessFlight`: it reads the
world's truth and the flight software's outputs of each frame and logs them on the
``sim_time`` timeline under the entity paths the launched processes use (links/recording.py,
simulator/app.py, flightsw/app.py), so the default blueprint shows a replayed shot as it shows
a launched flight: ``/truth/position``, ``/truth/altitude_m``, ``/truth/airspeed_mps``,
``/truth/winch_left|right``, ``/fsw/nav/position``, ``/fsw/nav/height_agl_m``,
``/fsw/guidance/planned_path``, ``/fsw/control/line_left|right``, ``/fsw/modes/submode``.
It only reads: the flight is the same with or without it.
"""

from __future__ import annotations

import json
import math
import uuid
from typing import Any

from links.recording import TIMELINE, default_blueprint, open_recording


class FlightRecorder:
    """Log each frame of an in-process flight to a rerun recording saved at ``rrd_path``."""

    def __init__(self, rrd_path: str, title: str) -> None:
        import rerun as rr

        self._rr = rr
        self.rec = open_recording("campaign", f"{title} {uuid.uuid4()}", rrd_path, None)
        self.rec.send_blueprint(default_blueprint())
        self.rec.log("/", rr.ViewCoordinates.FRD, static=True)  # x north, y east, z down
        self._last_guidance = None

    def __call__(self, k: int, flight, truth) -> None:
        rr, rec = self._rr, self.rec
        rr.set_time(TIMELINE, duration=flight.world.t_s, recording=rec)
        rec.log("/truth/position", rr.Points3D([truth.pos_ned_m.tolist()], radii=3.0, colors=[[255, 60, 60]]))
        rec.log("/truth/altitude_m", rr.Scalars(-float(truth.pos_ned_m[2])))
        rec.log("/truth/airspeed_mps", rr.Scalars(float(truth.airspeed_mps)))
        winches = flight.world.winches.position
        rec.log("/truth/winch_left", rr.Scalars(winches.left))
        rec.log("/truth/winch_right", rr.Scalars(winches.right))
        out = flight.last_outputs
        if out is None:
            return
        nav = out.nav
        if nav.valid:
            rec.log("/fsw/nav/position", rr.Points3D([list(nav.pos_ned_m)], radii=3.0, colors=[[40, 120, 255]]))
            rec.log("/fsw/nav/height_agl_m", rr.Scalars(nav.height_agl_m))
        if out.guidance is not self._last_guidance:
            self._last_guidance = out.guidance
            path = out.guidance.planned_path_ne_m
            if path:
                h = max(nav.height_agl_m, 0.0) if nav.valid else 0.0
                last = max(len(path) - 1, 1)
                strip = [[pn, pe, -h * (1.0 - i / last)] for i, (pn, pe) in enumerate(path)]
                rec.log("/fsw/guidance/planned_path", rr.LineStrips3D([strip], colors=[[255, 170, 0]]))
        rec.log("/fsw/control/line_left", rr.Scalars(out.control.lines.left))
        rec.log("/fsw/control/line_right", rr.Scalars(out.control.lines.right))
        rec.log("/fsw/control/hdr_cmd_deg_s", rr.Scalars(math.degrees(out.control.hdr_cmd_rad_s)))
        rec.log("/fsw/modes/submode", rr.Scalars(int(out.submode)))

    def close(self, row: dict[str, Any]) -> None:
        """Log the shot's row (drawn values and results) as text, then flush the file."""
        self.rec.log("/campaign/row", self._rr.TextDocument(json.dumps(row, indent=1)), static=True)
        self.rec.flush()
