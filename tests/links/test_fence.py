"""The fence contract (links/fence.py): validation at both ends, the wire items, the CSV and
scenario forms, and the zones the guidance makes of it."""

import dataclasses
import math

import pytest

from flightsw.guidance.zones import crosses_any_zone, guidance_zones
from links import scenario as scenario_mod
from links.fence import (MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, NO_FENCE, FenceError, fence_from_items,
                         fence_from_ne, fence_items, make_fence, parse_csv, polygons_ne_m, uplinked,
                         zones_around_origin)
from links.messages import LandingPoint

LP = LandingPoint(43.6, 1.37, 150.0, 0.0)
SQUARE_NE = ((1000.0, -250.0), (1000.0, 250.0), (1500.0, 250.0), (1500.0, -250.0))
TRIANGLE_NE = ((-800.0, 600.0), (-500.0, 900.0), (-900.0, 1000.0))


def test_the_wire_round_trip_keeps_the_zones_to_a_centimetre():
    fence = fence_from_ne([SQUARE_NE, TRIANGLE_NE], LP)
    items = fence_items(fence)
    assert [i.vertex_count for i in items] == [4.0] * 4 + [3.0] * 3
    assert all(i.command == MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION and isinstance(i.lat_e7, int) for i in items)
    back = polygons_ne_m(fence_from_items(items), LP)
    for got, want in zip(back, (SQUARE_NE, TRIANGLE_NE)):
        for (n, e), (wn, we) in zip(got, want):
            assert math.hypot(n - wn, e - we) < 0.02
    assert uplinked(NO_FENCE) is NO_FENCE


def _items(fence):
    return fence_items(fence)


@pytest.mark.parametrize("edit, message, index", [
    (lambda items: [dataclasses.replace(items[0], command=5001)] + items[1:], "inclusion polygon vertex", 0),
    (lambda items: [dataclasses.replace(items[0], command=5004)] + items[1:], "exclusion circle", 0),
    (lambda items: items[:3], "vertex count 4.0", 0),                                  # the polygon is cut short
    (lambda items: items[:2] + [dataclasses.replace(items[2], vertex_count=3.0)] + items[3:], "item 2", 2),
    (lambda items: [dataclasses.replace(i, vertex_count=2.0) for i in items[:2]], "vertex count 2.0", 0),
    (lambda items: [dataclasses.replace(i, vertex_count=4.5) for i in items], "vertex count 4.5", 0),
    (lambda items: items[:1] + [dataclasses.replace(items[1], frame=1)] + items[2:], "frame 1", 1),
    (lambda items: [items[0], items[2], items[1], items[3]], "not a simple polygon", 0),  # a bow-tie
    (lambda items: [dataclasses.replace(i, lat_e7=i.lat_e7 + 900_000_000) for i in items], "not a latitude", 0),
])
def test_the_vehicle_refuses_a_bad_fence_naming_the_item(edit, message, index):
    items = edit(_items(fence_from_ne([SQUARE_NE], LP)))
    with pytest.raises(FenceError, match=message) as err:
        fence_from_items(items)
    assert err.value.index == index


def test_degenerate_polygons_are_refused_on_the_ground():
    with pytest.raises(FenceError, match="no area"):
        make_fence([[(43.6, 1.37), (43.601, 1.37), (43.602, 1.37)]])
    with pytest.raises(FenceError, match="repeats the first"):
        make_fence([[(43.6, 1.37), (43.601, 1.37), (43.601, 1.371), (43.6, 1.37)]])
    with pytest.raises(FenceError, match="zone 1: 2 vertices"):
        make_fence([[(43.6, 1.37), (43.601, 1.37), (43.601, 1.371)], [(43.6, 1.37), (43.601, 1.37)]])
    with pytest.raises(FenceError, match="limit is 200"):
        make_fence([[(43.6, 1.37 + k * 1e-4), (43.601, 1.37 + k * 1e-4), (43.601, 1.37005 + k * 1e-4)]
                    for k in range(67)])


def test_csv_fence_and_its_errors_name_file_and_line(tmp_path):
    good = tmp_path / "fence.csv"
    good.write_text("zone,lat_deg,lon_deg\nquarry,43.605,1.365\nquarry,43.605,1.375\nquarry,43.608,1.370\n\n"
                    "mast,43.59,1.36\nmast,43.59,1.361\nmast,43.591,1.361\nmast,43.591,1.36\n")
    fence = parse_csv(good)
    assert [len(p.vertices_deg) for p in fence.polygons] == [3, 4]
    assert fence.polygons[0].vertices_deg[1] == (43.605, 1.375)
    cases = {
        "zone,lat,lon\n": ":1: header",
        "zone,lat_deg,lon_deg\nq,43.6,1.37\nq,north,1.38\n": ":3: lat_deg 'north' is not a number",
        "zone,lat_deg,lon_deg\nq,43.6,1.37\nq,43.6\n": ":3: 2 fields",
        "zone,lat_deg,lon_deg\nq,43.6,1.37\nq,43.61,1.37\nr,43.6,1.3\nq,43.61,1.38\n": ":5: zone 'q' continues",
        "zone,lat_deg,lon_deg\nx,43.6,1.37\nq,43.6,1.37\nq,43.61,1.37\nq,43.6,1.38\nq,43.61,1.38\n": ":2: zone 'x'",
        "zone,lat_deg,lon_deg\nq,43.6,1.37\nq,43.61,1.37\nq,43.6,1.38\nq,43.61,1.38\n": ":2: zone 'q': not a simple",
        "zone,lat_deg,lon_deg\n": "no zones",
    }
    for k, (text, message) in enumerate(cases.items()):
        path = tmp_path / f"bad{k}.csv"
        path.write_text(text)
        with pytest.raises(FenceError) as err:
            parse_csv(path)
        assert str(path) in str(err.value) and message in str(err.value), (text, str(err.value))


def test_scenario_zones_load_validate_and_round_trip(tmp_path):
    scn = scenario_mod.load("no_fly_zone")
    assert scn.no_fly_zones_ne_m == (SQUARE_NE,)
    again = tmp_path / "again.toml"
    again.write_text(scenario_mod.to_toml(scn))
    assert dataclasses.replace(scenario_mod.load(str(again)), path=scn.path) == scn
    text = scenario_mod.to_toml(scn)
    for bad, replacement, message in (
            ("east_m = [-250.0, 250.0, 250.0, -250.0]", "east_m = [-250.0, 250.0, 250.0]",
             "north_m has 4 values and east_m 3"),
            ("north_m = [1000.0, 1000.0, 1500.0, 1500.0]", "north_m = [1000.0, 1500.0, 1000.0, 1500.0]",
             "not a simple polygon")):
        path = tmp_path / "bad.toml"
        path.write_text(text.replace(bad, replacement))
        with pytest.raises(scenario_mod.ScenarioError, match=message) as err:
            scenario_mod.load(str(path))
        assert str(path) in str(err.value)
    path = tmp_path / "bad_key.toml"
    path.write_text(text + "\n[[no_fly_zone]]\nnorth_m = [0.0, 1.0, 0.0]\neast_m = [0.0, 0.0, 1.0]\nheight_m = 3.0\n")
    with pytest.raises(scenario_mod.ScenarioError, match="unknown key.*height_m"):
        scenario_mod.load(str(path))


def test_the_guidance_zones_are_the_uplinked_ones_grown_by_the_margin():
    fence = uplinked(fence_from_ne([SQUARE_NE], LP))
    (outline,) = guidance_zones(fence, LP, 0.0)
    (grown,) = guidance_zones(fence, LP, 30.0)
    # a path 20 m outside the uplinked square passes the outline and is refused by the grown zone
    north, east = [980.0, 980.0], [-400.0, 400.0]
    assert not crosses_any_zone(north, east, [outline])
    assert crosses_any_zone(north, east, [grown])
    assert not crosses_any_zone([960.0, 960.0], [-400.0, 400.0], [grown])     # 40 m outside
    assert len(grown.vertices_ne_m) == 4                                       # mitred corners: still a square
    assert zones_around_origin(polygons_ne_m(fence, LP)) == ()
    assert zones_around_origin([((-10.0, -10.0), (-10.0, 10.0), (10.0, 0.0))]) == (0,)
