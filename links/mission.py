"""The mission contract: which uploaded mission items make the landing point, and the list a
download returns (pure; both ends and the store use it).

A parafoil flies to one place: the landing point. Its mission is the one ``MAV_CMD_NAV_LAND``
item of the list (anywhere in it), with ``param4`` the approach heading (deg from north, the
direction flown on final) and its position in a global frame. The list may carry what standard
tools write around it, and the vehicle says what it ignores:

- item 0 as home, the ArduPilot convention that MAVProxy and QGroundControl follow in QGC WPL
  files (``MAV_CMD_NAV_WAYPOINT`` in a global frame). Its altitude (above mean sea level) is the
  reference of a NAV_LAND given in a relative-altitude frame;
- any other item (waypoints, DO_ and CONDITION_ commands): the guidance plans its own path, so
  none is flown.

Refused, with the item named: no NAV_LAND, more than one, a NAV_LAND in a local frame, in a
relative-altitude frame without a global home at item 0, or whose position or heading is not a
landing point (``LandingPoint``'s checks). A download (``wp list``) returns the accepted list as
it came, so a tool reads back what it wrote.
"""

from __future__ import annotations

import math
from dataclasses import astuple, dataclass

from links.messages import LandingPoint

# MAVLink common.xml values (this module is shared with the pure cores, which do not load the
# MAVLink stack; tests/links/test_mission.py checks them against the generated dialect)
MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_LAND = 21
FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT_INT = 0, 3, 5, 6
AMSL_FRAMES = (FRAME_GLOBAL, FRAME_GLOBAL_INT)
"""Frames whose altitude is above mean sea level."""
RELATIVE_FRAMES = (FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT)
"""Frames whose altitude is above home (item 0)."""
MAX_MISSION_ITEMS = 64
"""Longest mission list taken (home, the NAV_LAND and what tools write around them)."""
DEG_E7 = 1e7
"""MISSION_ITEM_INT's ``x``/``y``: degrees times this."""
DEG_PER_E7 = 1e-7


class MissionError(ValueError):
    """A mission that gives no landing point; the message names the item."""


@dataclass(frozen=True, slots=True)
class MissionItem:
    """One mission item, the fields of MISSION_ITEM_INT (``x``, ``y``: degE7; ``z``: m)."""

    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float

    @classmethod
    def of(cls, msg) -> "MissionItem":
        """The item of a MISSION_ITEM_INT message (or anything with its fields)."""
        return cls(int(msg.frame), int(msg.command), int(msg.current), int(msg.autocontinue), float(msg.param1),
                   float(msg.param2), float(msg.param3), float(msg.param4), int(msg.x), int(msg.y), float(msg.z))

    def row(self) -> list:
        """The item as a list of its fields in order (the store's form)."""
        return list(astuple(self))


def landing_mission(lp: LandingPoint) -> tuple[MissionItem, ...]:
    """The one-item mission of a landing point (``parafoil-gcs upload-landing`` sends it)."""
    return (MissionItem(FRAME_GLOBAL_INT, MAV_CMD_NAV_LAND, 0, 1, 0.0, 0.0, 0.0, float(lp.approach_heading_deg),
                        int(round(lp.lat_deg * DEG_E7)), int(round(lp.lon_deg * DEG_E7)), float(lp.alt_m)),)


def _is_home(items: tuple[MissionItem, ...]) -> bool:
    return bool(items) and items[0].command == MAV_CMD_NAV_WAYPOINT and items[0].frame in AMSL_FRAMES


def landing_point_of(items) -> tuple[LandingPoint, list[str]]:
    """The landing point of a mission list, and what of the list was ignored (one short phrase
    per item, "0 home", "2 cmd 16"); MissionError naming the item otherwise."""
    items = tuple(items)
    if len(items) > MAX_MISSION_ITEMS:
        raise MissionError(f"{len(items)} items, the limit is {MAX_MISSION_ITEMS}")
    lands = [k for k, item in enumerate(items) if item.command == MAV_CMD_NAV_LAND]
    if not lands:
        raise MissionError("no MAV_CMD_NAV_LAND item (the landing point)")
    if len(lands) > 1:
        raise MissionError(f"{len(lands)} NAV_LAND items ({', '.join(map(str, lands))}); one landing point only")
    k = lands[0]
    land = items[k]
    if land.frame in AMSL_FRAMES:
        alt_m = land.z
    elif land.frame in RELATIVE_FRAMES:
        if not _is_home(items) or k == 0:
            raise MissionError(f"item {k}: NAV_LAND altitude relative to home (frame {land.frame}) without a home "
                               "(a global NAV_WAYPOINT at item 0)")
        alt_m = items[0].z + land.z
    else:
        raise MissionError(f"item {k}: NAV_LAND in frame {land.frame}; a global frame is needed (0, 3, 5 or 6)")
    if not math.isfinite(land.param4):
        raise MissionError(f"item {k}: param4 (the approach heading, deg) is {land.param4!r}")
    try:
        # degE7 times 1e-7, as every other reader of a MISSION_ITEM_INT position here computes it
        # (simulator/campaign/inprocess.py: uplinked_landing_point): the same float to the last bit
        lp = LandingPoint(land.x * DEG_PER_E7, land.y * DEG_PER_E7, alt_m, land.param4 % 360.0)
    except ValueError as exc:
        raise MissionError(f"item {k}: {exc}") from None
    ignored = [f"{j} home" if j == 0 and _is_home(items) else f"{j} cmd {item.command}"
               for j, item in enumerate(items) if j != k]
    return lp, ignored
