"""A rerun recording of one in-process flight (``parafoil-mc replay --rrd FILE``).

:class:`FlightRecorder` is an ``after_frame`` hook of :class:`InProcessFlight`: it reads the
world's truth and the flight software's outputs of each frame and logs them on the
``sim_time`` timeline under the entity paths the launched processes use (links/recording.py,
simulator/app.py, flightsw/app.py), so the default blueprint shows a replayed shot as it shows
a launched flight: ``/truth/position``, ``/truth/path``, ``/truth/wind``, ``/truth/altitude_m``,
``/truth/airspeed_mps``, ``/truth/winch_left|right``, ``/fsw/nav/position``, ``/fsw/nav/path``,
``/fsw/nav/wind``, ``/fsw/nav/height_agl_m``, ``/fsw/guidance/planned_path``,
``/fsw/guidance/earlier_plans``, ``/fsw/control/line_left|right``, ``/fsw/modes/submode`` and
``submode_name``, ``/landing/point`` and ``/landing/approach``.
It only reads: the flight is the same with or without it.
"""

from __future__ import annotations

import json
import uuid
from typing import Any

from links.recording import TIMELINE, FswFrameLog, TruthFrameLog, default_blueprint, log_landing_point, open_recording


class FlightRecorder:
    """Log each frame of an in-process flight to a rerun recording saved at ``rrd_path``."""

    def __init__(self, rrd_path: str, title: str) -> None:
        import rerun as rr

        self._rr = rr
        self.rec = open_recording("campaign", f"{title} {uuid.uuid4()}", rrd_path, None)
        self.rec.send_blueprint(default_blueprint())
        self.rec.log("/", rr.ViewCoordinates.FRD, static=True)  # x north, y east, z down
        self._fsw = FswFrameLog(self.rec)
        self._truth = TruthFrameLog(self.rec)
        self._landing_logged = False

    def __call__(self, k: int, flight, truth) -> None:
        rr, rec = self._rr, self.rec
        rr.set_time(TIMELINE, duration=flight.world.t_s, recording=rec)
        if not self._landing_logged:
            log_landing_point(rec, flight.landing_point.approach_heading_rad)
            self._landing_logged = True
        self._truth.log(flight.world.t_s, truth, flight.world.winches.position, flight.world.wind_now_ned_mps())
        out = flight.last_outputs
        if out is None:
            return
        self._fsw.log(out)

    def close(self, row: dict[str, Any]) -> None:
        """Log the shot's row (drawn values and results) as text, then flush the file."""
        self.rec.log("/campaign/row", self._rr.TextDocument(json.dumps(row, indent=1)), static=True)
        self.rec.flush()
