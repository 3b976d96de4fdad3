"""The rerun recording all processes log into: one application id, one recording id.

Each process opens its share here (``open_recording``); entity paths are ``/truth/...``
(simulator) and ``/fsw/...`` (flight software), on the ``sim_time`` timeline: the sensor
samples' time, seconds of simulation time in lockstep and of the shared monotonic clock in
real time, so both processes' entities line up in either mode. Each process saves its
own part file; ``parafoil-gcs launch --rrd FILE`` merges the parts into FILE with
``rerun rrd merge``. Streaming to a viewer uses ``rr.connect_grpc`` to a 127.0.0.1 URL.
"""

from __future__ import annotations

import math
import os
from urllib.parse import urlparse

APPLICATION_ID = "parafoil_stack"
TIMELINE = "sim_time"


class RecordingError(ValueError):
    """The recording cannot be opened (a file that cannot be written, a viewer URL that is not
    allowed); the message names the file or URL. A ValueError: it is bad input to a process."""


def check_viewer_url(connect_url: str) -> None:
    """RecordingError unless ``connect_url`` is a rerun gRPC URL on 127.0.0.1."""
    try:
        parsed = urlparse(connect_url)
        host = parsed.hostname
        parsed.port  # noqa: B018 - raises ValueError on a port that is not a number
    except ValueError as exc:
        raise RecordingError(f"rerun viewer URL {connect_url!r}: {exc}") from None
    if not parsed.scheme.startswith("rerun"):
        raise RecordingError(f"rerun viewer URL {connect_url!r}: expected rerun+http://127.0.0.1:PORT/proxy")
    if host not in ("127.0.0.1", "localhost"):
        raise RecordingError(f"rerun viewer URL {connect_url!r}: only 127.0.0.1 is allowed")


def check_output_file(path: str | os.PathLike, what: str = "recording") -> None:
    """RecordingError unless a file can be created at ``path`` (its folder exists, it is not a
    folder itself). For the ground to refuse an output before a flight rather than after it."""
    path = os.fspath(path)
    folder = os.path.dirname(path) or "."
    if os.path.isdir(path):
        raise RecordingError(f"{what} {path}: is a folder, expected a file name")
    if not os.path.isdir(folder):
        raise RecordingError(f"{what} {path}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise RecordingError(f"{what} {path}: folder {folder} is not writable")


def open_recording(role: str, recording_id: str, rrd_path: str | None, connect_url: str | None):
    """A rerun RecordingStream for this process, or None when neither a file nor a viewer is asked.

    RecordingError (naming the file or URL) if the file cannot be created or the URL is refused."""
    if not rrd_path and not connect_url:
        return None
    if connect_url:
        check_viewer_url(connect_url)
    if rrd_path:
        check_output_file(rrd_path)
    os.environ.setdefault("RERUN_ANALYTICS", "false")
    import rerun as rr

    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
    sinks = []
    if connect_url:
        sinks.append(rr.GrpcSink(connect_url))
    if rrd_path:
        sinks.append(rr.FileSink(rrd_path))
    try:
        rec.set_sinks(*sinks)
    except (RuntimeError, OSError) as exc:  # rerun reports a file it cannot create as RuntimeError
        raise RecordingError(f"recording {rrd_path or connect_url}: {exc}") from None
    rec.log(f"/{role}", rr.TextLog(f"{role} joined recording {recording_id}"), static=True)
    return rec


def default_blueprint():
    """The default view of a flight. Left, the 3D scene (NED, m, latest at the time cursor): the
    true flown path (red) and the navigation's (blue), the plan in force (orange, thick) and the
    earlier plans (thin, grey), the landing point with its approach arrow (green), the no-fly
    zones (red walls), the true and
    the estimated wind at the vehicle as arrows (red, blue; ``WIND_ARROW_S`` seconds of travel).
    Right: the submode by name on a state timeline, altitude, line commands, the wind estimate
    and its sigma."""
    import rerun.blueprint as rrb

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(name="flown path, plan in force, wind (NED, m)", origin="/",
                              contents=["/truth/path", "/truth/position", "/truth/wind", "/fsw/nav/path",
                                        "/fsw/nav/wind", "/fsw/guidance/planned_path",
                                        "/fsw/guidance/earlier_plans", "/landing/**"]),
            rrb.Vertical(
                rrb.StateTimelineView(name="submode", contents=["/fsw/modes/submode_name"]),
                rrb.TimeSeriesView(name="altitude (m)", contents=["/truth/altitude_m", "/fsw/nav/height_agl_m"]),
                rrb.TimeSeriesView(name="lines (fraction of stroke)",
                                   contents=["/fsw/control/line_left", "/fsw/control/line_right",
                                             "/truth/winch_left", "/truth/winch_right"]),
                rrb.TimeSeriesView(name="wind estimate and its sigma (m/s)",
                                   contents=["/fsw/nav/wind_north_mps", "/fsw/nav/wind_east_mps",
                                             "/fsw/nav/wind_sigma_mps"]),
                row_shares=[1, 2, 2, 2],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def write_blueprint_part(recording_id: str, rrd_path: str) -> None:
    """A part file with the default blueprint and the NED view coordinates of the world."""
    os.environ.setdefault("RERUN_ANALYTICS", "false")
    import rerun as rr

    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
    rec.save(rrd_path, default_blueprint=default_blueprint())
    rec.log("/", rr.ViewCoordinates.FRD, static=True)  # x north, y east, z down
    rec.flush()


PATH_EVERY_S = 1.0
"""The flown paths are logged again, one point longer, this often (s of the timeline)."""
WIND_ARROW_S = 30.0
"""A wind arrow is the air's travel in this many seconds (m per m/s): 10 m/s is a 300 m arrow, seen
across a scene of kilometres."""
APPROACH_ARROW_M = 300.0
"""Length of the approach arrow drawn into the landing point (m)."""
ZONE_WALL_M = 1500.0
"""A no-fly zone is drawn as its outline on the ground and at this height, joined at the
vertices (m): a wall the 3D view shows the paths pass beside."""


class _Path:
    """A flown path, re-logged as one line strip every ``PATH_EVERY_S``: a 3D view at the time
    cursor then shows the whole path so far with no time range (which would also pile up every
    plan ever made)."""

    def __init__(self, rec, entity: str, color: list[int]) -> None:
        self.rec, self.entity, self.color = rec, entity, color
        self.points: list[list[float]] = []
        self._last_t_s = -math.inf

    def add(self, t_s: float, pos_ned_m) -> bool:
        """Log the path with this point if ``PATH_EVERY_S`` has passed (True if it did)."""
        if t_s - self._last_t_s < PATH_EVERY_S:
            return False
        import rerun as rr

        self._last_t_s = t_s
        self.points.append([float(v) for v in pos_ned_m])
        self.rec.log(self.entity, rr.LineStrips3D([self.points], colors=[self.color], radii=1.5))
        return True


def _wind_arrow(rec, entity: str, pos_ned_m, wind_ne_mps, color: list[int]) -> None:
    import rerun as rr

    rec.log(entity, rr.Arrows3D(origins=[[float(v) for v in pos_ned_m]],
                                vectors=[[WIND_ARROW_S * float(wind_ne_mps[0]), WIND_ARROW_S * float(wind_ne_mps[1]), 0.0]],
                                colors=[color], radii=2.0))


def log_landing_point(rec, approach_heading_rad: float) -> None:
    """The landing point (the NED origin) and an arrow along the approach into it, static."""
    import rerun as rr

    c, s = math.cos(approach_heading_rad), math.sin(approach_heading_rad)
    rec.log("/landing/point", rr.Points3D([[0.0, 0.0, 0.0]], radii=8.0, colors=[[40, 200, 80]]), static=True)
    rec.log("/landing/approach", rr.Arrows3D(origins=[[-APPROACH_ARROW_M * c, -APPROACH_ARROW_M * s, 0.0]],
                                             vectors=[[APPROACH_ARROW_M * c, APPROACH_ARROW_M * s, 0.0]],
                                             colors=[[40, 200, 80]], radii=3.0), static=True)


def log_no_fly_zones(rec, polygons_ne_m) -> None:
    """The uplinked no-fly zones (landing-point NED, m; the uplinked outline, not the guidance's
    margin), static, red: outlines at the ground and at ``ZONE_WALL_M``, and the vertical edges.
    No polygons clears the drawing."""
    import rerun as rr

    strips = []
    for poly in polygons_ne_m:
        ring = list(poly) + [poly[0]]
        strips.append([[n, e, 0.0] for n, e in ring])
        strips.append([[n, e, -ZONE_WALL_M] for n, e in ring])
        strips += [[[n, e, 0.0], [n, e, -ZONE_WALL_M]] for n, e in poly]
    rec.log("/landing/no_fly_zones", rr.LineStrips3D(strips, colors=[[230, 30, 30]], radii=2.5), static=True)


def plan_label(out) -> str:
    """What the path in force is, for its label in the viewer: a direct-method plan's class and
    method ("optimal tpo"), else the law that made the output ("simple law", "backup", "final
    corrections"; flightsw/guidance/interface.py, GuidanceOutput.law)."""
    plan = out.guidance.plan
    return f"{plan.status} {plan.method}" if plan is not None else out.guidance.law


class TruthFrameLog:
    """The simulator's frame under the ``/truth/...`` paths of :func:`default_blueprint`: position
    (NED m) and the flown path, altitude above the landing point (m), airspeed (m/s), the winch
    positions and, when given, the true wind at the vehicle as an arrow. Set the timeline before
    calling :meth:`log`."""

    def __init__(self, rec) -> None:
        self.rec = rec
        self.path = _Path(rec, "/truth/path", [255, 60, 60])

    def log(self, t_s: float, truth, winches, wind_ned_mps=None) -> None:
        """``truth`` a VehicleTruth, ``winches`` a LineDeflection, ``wind_ned_mps`` the true wind (m/s) or None."""
        import rerun as rr

        rec = self.rec
        rec.log("/truth/position", rr.Points3D([truth.pos_ned_m.tolist()], radii=3.0, colors=[[255, 60, 60]]))
        if self.path.add(t_s, truth.pos_ned_m) and wind_ned_mps is not None:  # the arrow at the path's rate
            _wind_arrow(rec, "/truth/wind", truth.pos_ned_m, wind_ned_mps, [255, 60, 60])
        rec.log("/truth/altitude_m", rr.Scalars(-float(truth.pos_ned_m[2])))
        rec.log("/truth/airspeed_mps", rr.Scalars(float(truth.airspeed_mps)))
        rec.log("/truth/winch_left", rr.Scalars(winches.left))
        rec.log("/truth/winch_right", rr.Scalars(winches.right))


class FswFrameLog:
    """The flight software's frame under the ``/fsw/...`` paths of :func:`default_blueprint`, for
    the onboard process and the in-process replay alike (``out`` is a ``flightsw.pgnc.FrameOutputs``):
    navigated position, path and height, the wind estimate (an arrow at the vehicle and its
    components and sigma), the plan in force (logged when the guidance output changes, descending
    from the height of that moment to the ground at its end) and the earlier plans, line
    commands, heading rate command, and the submode as a number and by name. Set the timeline
    before calling."""

    def __init__(self, rec) -> None:
        import rerun as rr

        self._rr, self.rec = rr, rec
        self._last_guidance = None
        self._plan = None
        self._plan_strip: list[list[float]] | None = None
        self._earlier_plans: list[list[list[float]]] = []
        self._submode = None
        self.path = _Path(rec, "/fsw/nav/path", [40, 120, 255])

    def log(self, out) -> None:
        rr, rec, nav = self._rr, self.rec, out.nav
        if nav.valid:
            rec.log("/fsw/nav/position", rr.Points3D([list(nav.pos_ned_m)], radii=3.0, colors=[[40, 120, 255]]))
            if self.path.add(nav.t_s, nav.pos_ned_m):
                _wind_arrow(rec, "/fsw/nav/wind", nav.pos_ned_m, nav.wind_ne_mps, [40, 120, 255])
            rec.log("/fsw/nav/height_agl_m", rr.Scalars(nav.height_agl_m))
            rec.log("/fsw/nav/wind_north_mps", rr.Scalars(nav.wind_ne_mps[0]))
            rec.log("/fsw/nav/wind_east_mps", rr.Scalars(nav.wind_ne_mps[1]))
            if math.isfinite(nav.wind_sigma_ne_mps[0]):
                rec.log("/fsw/nav/wind_sigma_mps", rr.Scalars(max(nav.wind_sigma_ne_mps)))
                rec.log("/fsw/nav/pos_sigma_m", rr.Scalars(max(nav.pos_sigma_ned_m[:2])))
            if math.isfinite(nav.airspeed_sl_mps):
                rec.log("/fsw/nav/airspeed_sl_mps", rr.Scalars(nav.airspeed_sl_mps))
                rec.log("/fsw/nav/sink_sl_mps", rr.Scalars(nav.sink_sl_mps))
        if out.guidance is not self._last_guidance:
            self._last_guidance = out.guidance
            path = out.guidance.planned_path_ne_m
            if path:
                h = max(nav.height_agl_m, 0.0) if nav.valid else 0.0
                last = max(len(path) - 1, 1)
                strip = [[pn, pe, -h * (1.0 - i / last)] for i, (pn, pe) in enumerate(path)]
                plan = out.guidance.plan
                if plan is not None and plan is not self._plan:  # a new TERGUID plan: the last one is history
                    if self._plan_strip is not None:
                        self._earlier_plans.append(self._plan_strip)
                        rec.log("/fsw/guidance/earlier_plans",
                                rr.LineStrips3D(self._earlier_plans, colors=[[150, 150, 150, 90]], radii=0.5))
                    self._plan, self._plan_strip = plan, strip
                rec.log("/fsw/guidance/planned_path", rr.LineStrips3D([strip], colors=[[255, 170, 0]], radii=2.5,
                                                                      labels=[plan_label(out)]))
        rec.log("/fsw/control/line_left", rr.Scalars(out.control.lines.left))
        rec.log("/fsw/control/line_right", rr.Scalars(out.control.lines.right))
        rec.log("/fsw/control/hdr_cmd_deg_s", rr.Scalars(math.degrees(out.control.hdr_cmd_rad_s)))
        rec.log("/fsw/modes/submode", rr.Scalars(int(out.submode)))
        if out.submode != self._submode:
            self._submode = out.submode
            rec.log("/fsw/modes/submode_name", rr.StateChange(state=out.submode.name))
