"""One campaign shot flown in-process, and its row of the campaign table.

:func:`fly_shot` draws shot ``index`` of the campaign ``(config, seed)``
(simulator/campaign/dispersions.py) and flies it with :class:`InProcessFlight`: the real
flight-software cores, executive and task table against the real world models, lockstep,
through the in-process link. It returns one flat row (:func:`shot_row`, JSON- and
Parquet-ready: numbers, booleans, strings, None for what a shot that did not land lacks).

Columns (units in the names; the landing-point frame LPF has x along the approach heading, into
the ground wind, and y to the right of it, thesis section 3.3.1):

- ``shot``, ``seed``; ``landed``; ``error`` (empty, or the exception that ended the flight);
- ``north_m``, ``east_m``: the touchdown in the LPF, x and y (m): ``x = n cos(a) + e sin(a)``,
  ``y = -n sin(a) + e cos(a)`` with ``a`` the approach heading; ``north_ned_m``, ``east_ned_m``
  the touchdown in NED from the landing point; ``miss_m`` the horizontal distance to it;
- ``heading_err_deg``: the ground-track heading at touchdown minus the approach heading,
  wrapped to [-180, 180) (deg; the thesis' requirement: ground speed along +x of the LPF);
- ``v_north_mps``, ``v_east_mps``: the horizontal ground velocity at touchdown in the LPF
  (x, y); ``ground_speed_mps``, ``sink_mps`` (positive down);
- ``backup_used`` (the Point-to-Target backup flew), ``backup_from_height_m`` (true height when
  it first did, m); ``t_<submode>_s`` the time spent in each submode (s, zero if not flown);
  ``plans_<status>`` the terminal-guidance searches by plan class (optimal, suboptimal,
  unacceptable, backup); ``frames``; ``core_faults``; ``refused`` (samples refused at the link
  boundary); ``flight_s`` (simulated time to touchdown, s);
- timing, measured on the machine that flew the shot (the only columns a replay does not
  reproduce, :data:`TIMING_COLUMNS`): ``solve_ms_p50``, ``solve_ms_p99`` (terminal-guidance
  search wall time, ms), ``frame_ms_p99`` (the cores' time per frame, ms), ``wall_s``;
- every drawn value, ``d_...`` (dispersions.py).
"""

from __future__ import annotations

import math
import time
import traceback
from pathlib import Path
from typing import Any, Callable

import numpy as np

from flightsw.guidance.plan import STATUSES
from links.submodes import Submode
from simulator.campaign.config import CampaignConfig
from simulator.campaign.dispersions import Shot, draw_shot
from simulator.campaign.inprocess import FlightResult, InProcessFlight

TIMING_COLUMNS = ("solve_ms_p50", "solve_ms_p99", "frame_ms_p99", "wall_s")
"""Columns measured by the clock of the machine that flew the shot: not reproducible, left out
when a replay or another worker count is compared with the stored table."""
SUBMODE_COLUMNS = tuple(f"t_{m.name.lower()}_s" for m in Submode)
PLAN_COLUMNS = tuple(f"plans_{status}" for status in STATUSES)


def _lpf(north: float, east: float, approach_deg: float) -> tuple[float, float]:
    """NED horizontal components in the landing-point frame (x along the approach, y right of it)."""
    a = math.radians(approach_deg)
    return north * math.cos(a) + east * math.sin(a), -north * math.sin(a) + east * math.cos(a)


def wrap_deg(angle_deg: float) -> float:
    """``angle_deg`` wrapped to [-180, 180) (deg)."""
    return (angle_deg + 180.0) % 360.0 - 180.0


def submode_times_s(changes: list[tuple[float, str]], end_s: float) -> dict[str, float]:
    """Time in each submode (s) from the submode changes ``(t_s, name)`` (STANDBY before the
    first) to ``end_s``, a ``t_<name>_s`` entry for every submode (LANDED: from the flight
    software's landing detection, 0.5 m up, to the touchdown)."""
    times = {column: 0.0 for column in SUBMODE_COLUMNS}
    edges = [(0.0, Submode.STANDBY.name), *changes]
    for (t0, name), (t1, _) in zip(edges, [*edges[1:], (end_s, "")]):
        times[f"t_{name.lower()}_s"] += max(t1 - t0, 0.0)
    return {k: round(v, 2) for k, v in times.items()}


def _percentile(values: list[float], q: float) -> float | None:
    return round(float(np.percentile(values, q)), 4) if values else None


def shot_row(shot: Shot, result: FlightResult | None, error: str = "", wall_s: float | None = None) -> dict[str, Any]:
    """The campaign-table row of ``shot`` flown to ``result`` (None: the flight raised ``error``)."""
    row: dict[str, Any] = {"shot": shot.index, "seed": shot.seed, "landed": False, "error": error}
    td = result.touchdown if result is not None else None
    approach = shot.scenario.landing_point.approach_heading_deg
    touch: dict[str, Any] = dict.fromkeys(("north_m", "east_m", "north_ned_m", "east_ned_m", "miss_m", "heading_err_deg",
                                           "v_north_mps", "v_east_mps", "ground_speed_mps", "sink_mps"))
    if td is not None and result.touchdown_v_ned_mps is not None:
        vn, ve, _ = result.touchdown_v_ned_mps
        x, y = _lpf(td["north_m"], td["east_m"], approach)
        vx, vy = _lpf(vn, ve, approach)
        touch.update(north_m=round(x, 3), east_m=round(y, 3), north_ned_m=td["north_m"], east_ned_m=td["east_m"],
                     miss_m=td["miss_m"], heading_err_deg=round(wrap_deg(math.degrees(math.atan2(ve, vn)) - approach), 2),
                     v_north_mps=round(vx, 3), v_east_mps=round(vy, 3), ground_speed_mps=td["ground_speed_mps"],
                     sink_mps=td["sink_mps"])
        row["landed"] = True
    row.update(touch)
    if result is not None:
        tasks = result.books.get("tasks", {})
        row.update(backup_used=result.backup_used,
                   backup_from_height_m=result.backup_from[1] if result.backup_from is not None else None,
                   **submode_times_s(result.submodes, result.flight_s),
                   **{f"plans_{s}": int(result.plans.get(s, 0)) for s in STATUSES},
                   frames=result.frames, core_faults=int(sum(t["faults"] for t in tasks.values())),
                   refused=int(sum(result.integrity.get("refused", {}).values())),
                   flight_s=round(result.flight_s, 3),
                   solve_ms_p50=_percentile(result.search_ms, 50), solve_ms_p99=_percentile(result.search_ms, 99),
                   frame_ms_p99=result.books["frames"]["p99_ms"] if result.books["frames"]["count"] else None)
    else:
        row.update(backup_used=False, backup_from_height_m=None, **dict.fromkeys(SUBMODE_COLUMNS, 0.0),
                   **dict.fromkeys(PLAN_COLUMNS, 0), frames=0, core_faults=0, refused=0, flight_s=None,
                   solve_ms_p50=None, solve_ms_p99=None, frame_ms_p99=None)
    row["wall_s"] = round(wall_s, 3) if wall_s is not None else None
    row.update(shot.drawn)
    return row


def describe_error(exc: BaseException) -> str:
    """``Type: message (file.py:line in function)``, the innermost frame named by file name only
    (the same text on any machine, so a replay elsewhere compares equal)."""
    frames = traceback.extract_tb(exc.__traceback__)
    where = f" ({Path(frames[-1].filename).name}:{frames[-1].lineno} in {frames[-1].name})" if frames else ""
    return f"{type(exc).__name__}: {exc}{where}"


def fly(shot: Shot, config: CampaignConfig,
        after_frame: Callable[[int, InProcessFlight, Any], None] | None = None) -> FlightResult:
    """Fly ``shot`` in-process with the campaign's GNC configuration (``after_frame``: a recorder)."""
    flight = InProcessFlight(shot.scenario, config=config.gnc, vehicle=shot.vehicle, sensor_noise=shot.sensor_noise,
                             sensor_bias=shot.sensor_bias, start_perturbation=shot.start_perturbation,
                             after_frame=after_frame)
    return flight.run()


def fly_shot(config: CampaignConfig, seed: int, index: int,
             after_frame: Callable[[int, InProcessFlight, Any], None] | None = None) -> dict[str, Any]:
    """Draw and fly shot ``index`` of the campaign ``(config, seed)``; its row.

    A flight that raises is a row too (``landed`` false, ``error`` the exception), so one bad
    shot never ends a campaign; it replays the same way. Runs in a worker process (a local pool
    or a Dask worker): it reads no file and depends on nothing but its arguments."""
    shot = draw_shot(config, seed, index)
    start = time.perf_counter()
    try:
        result, error = fly(shot, config, after_frame), ""
    except Exception as exc:  # noqa: BLE001 - recorded in the row; the campaign goes on
        result, error = None, describe_error(exc)
    return shot_row(shot, result, error, time.perf_counter() - start)


def deterministic(row: dict[str, Any]) -> dict[str, Any]:
    """``row`` without the :data:`TIMING_COLUMNS` (what a replay must reproduce exactly)."""
    return {k: v for k, v in row.items() if k not in TIMING_COLUMNS}


def differences(row: dict[str, Any], stored: dict[str, Any]) -> list[str]:
    """The columns (timing ones aside) whose values differ between two rows of the same shot,
    a column missing from one of them included, sorted; empty when the rows are the same."""
    a, b = deterministic(row), deterministic(stored)
    return sorted(k for k in set(a) | set(b) if k not in a or k not in b or a[k] != b[k]
                  or type(a[k]) is not type(b[k]))
