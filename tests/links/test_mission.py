"""The mission contract (links/mission.py): the landing point is the one NAV_LAND of the list,
home at item 0 and whatever else tools write around it are ignored and named, and a mission
that gives no landing point is refused with the item named."""

import math

import pytest

from links import mission as m
from links.mavlink.connection import dialect
from links.messages import LandingPoint
from links.mission import MissionError, MissionItem, landing_mission, landing_point_of

LP = LandingPoint(43.6, 1.37, 150.0, 90.0)
UPLINKED = LandingPoint(436000000 * 1e-7, 13700000 * 1e-7, 150.0, 90.0)
"""LP as the vehicle holds it: degE7 times 1e-7, as the in-process flight computes it, to the last bit."""


def item(command, frame=m.FRAME_GLOBAL_INT, lat=43.6, lon=1.37, z=150.0, param4=0.0):
    return MissionItem(frame, command, 0, 1, 0.0, 0.0, 0.0, param4, round(lat * 1e7), round(lon * 1e7), z)


HOME = item(m.MAV_CMD_NAV_WAYPOINT, m.FRAME_GLOBAL, lat=43.59, lon=1.36, z=152.0)


def test_the_codes_are_mavlinks():
    assert (m.MAV_CMD_NAV_WAYPOINT, m.MAV_CMD_NAV_LAND) == (dialect.MAV_CMD_NAV_WAYPOINT, dialect.MAV_CMD_NAV_LAND)
    assert (m.FRAME_GLOBAL, m.FRAME_GLOBAL_RELATIVE_ALT, m.FRAME_GLOBAL_INT, m.FRAME_GLOBAL_RELATIVE_ALT_INT) == (
        dialect.MAV_FRAME_GLOBAL, dialect.MAV_FRAME_GLOBAL_RELATIVE_ALT, dialect.MAV_FRAME_GLOBAL_INT,
        dialect.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)


def test_our_one_item_mission_is_its_landing_point():
    from simulator.campaign.inprocess import uplinked_landing_point

    assert landing_point_of(landing_mission(LP)) == (UPLINKED, []) and uplinked_landing_point(LP) == UPLINKED


def test_home_and_other_items_are_ignored_and_named_and_relative_altitudes_are_above_home():
    land = item(m.MAV_CMD_NAV_LAND, m.FRAME_GLOBAL_RELATIVE_ALT, z=-2.0, param4=450.0)
    lp, ignored = landing_point_of([HOME, item(m.MAV_CMD_NAV_WAYPOINT), land, item(dialect.MAV_CMD_DO_SET_SERVO)])
    assert lp == UPLINKED  # home 152 m - 2 m; 450 deg is 90
    assert ignored == ["0 home", "1 cmd 16", f"3 cmd {dialect.MAV_CMD_DO_SET_SERVO}"]


BAD = {
    "no landing point": ([HOME], "no MAV_CMD_NAV_LAND"),
    "two landing points": ([HOME, item(m.MAV_CMD_NAV_LAND), item(m.MAV_CMD_NAV_LAND)], "2 NAV_LAND items (1, 2)"),
    "relative without home": ([item(m.MAV_CMD_NAV_LAND, m.FRAME_GLOBAL_RELATIVE_ALT_INT, z=0.0)],
                              "item 0: NAV_LAND altitude relative to home"),
    "local frame": ([HOME, item(m.MAV_CMD_NAV_LAND, dialect.MAV_FRAME_LOCAL_NED)], "item 1: NAV_LAND in frame 1"),
    "heading not a number": ([item(m.MAV_CMD_NAV_LAND, param4=math.nan)], "item 0: param4"),
    "latitude out of range": ([HOME, item(m.MAV_CMD_NAV_LAND, lat=95.0)], "item 1: "),
    "too long": ([HOME] * 64 + [item(m.MAV_CMD_NAV_LAND)], "65 items, the limit is 64"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_mission_without_a_landing_point_is_refused_naming_the_item(case):
    items, words = BAD[case]
    with pytest.raises(MissionError, match=None) as info:
        landing_point_of(items)
    assert words in str(info.value), str(info.value)
