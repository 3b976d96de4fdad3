"""The persistent store (flightsw/store.py): a round trip, atomic writes, and files that fail
the uploads' validation refused with the file and the field named."""

import json

import pytest

from flightsw.store import STATE_FILE, Stored, StoreError, decode, encode, load, save
from links.fence import make_fence
from links.messages import LandingPoint
from links.mission import MissionItem, landing_mission
from links.submodes import Submode
from links.wind_table import make_table, WindLayer

HOME = MissionItem(0, 16, 1, 1, 0.0, 0.0, 0.0, 0.0, 435990000, 13600000, 152.0)
LAND = MissionItem(3, 21, 0, 1, 0.0, 0.0, 0.0, 270.0, 436000000, 13700000, -2.0)  # 152 m - 2 m
LP = LandingPoint(436000000 * 1e-7, 13700000 * 1e-7, 150.0, 270.0)  # as the vehicle holds LAND
STORED = Stored(make_table(7, [WindLayer(0.0, 1.0, -2.0), WindLayer(900.0, 4.5, 3.25)]), LP,
                make_fence([[(43.5985, 1.368), (43.5985, 1.372), (43.602, 1.37)]]),
                {(0, 255, 191): 123456789, (17, 255, 190): 2**40}, Submode.TERGUID, bytes(range(1, 33)), (HOME, LAND),
                {"h_final_m": 380.0, "tracker": 3})


def test_a_store_reads_back_as_written_and_leaves_no_temporary_file(tmp_path):
    path = tmp_path / STATE_FILE
    assert load(path) is None  # none yet
    save(path, STORED)
    assert load(path) == STORED
    assert path.stat().st_mode & 0o777 == 0o600  # it holds the signing key
    save(path, Stored())  # replaced whole
    assert load(path) == Stored()
    assert sorted(p.name for p in tmp_path.iterdir()) == [STATE_FILE]


@pytest.mark.parametrize("edit, names", [
    (lambda d: d["wind_table"]["layers"][1].__setitem__(0, -5.0), "wind_table"),
    (lambda d: d["wind_table"]["layers"][0].__setitem__(1, "fast"), "wind_table.layers[0]"),
    (lambda d: d["landing_point"].__setitem__("lat_deg", 123.0), "landing_point"),
    (lambda d: d["fence"][0].pop(), "fence: zone 0: 2 vertices"),
    (lambda d: d["signing_streams"][0].__setitem__(3, -1), "signing_streams[0]"),
    (lambda d: d.__setitem__("submode", "CRUISE"), "submode 'CRUISE'"),
    (lambda d: d.__setitem__("format", 3), "format 3"),
    (lambda d: d["mission"][1].__setitem__(8, 436100000), "mission: its NAV_LAND is not the stored landing point"),
    (lambda d: d["mission"].pop(), "mission: no MAV_CMD_NAV_LAND"),
    (lambda d: d["mission"][0].pop(), "mission.0.: expected the 11 fields"),
    (lambda d: d["mission"].clear(), "mission: empty, but a landing point is stored"),
    (lambda d: d["params"].__setitem__("h_final_m", "high"), "params.h_final_m: expected a finite number"),
    (lambda d: d.pop("fence"), "keys"),
    (lambda d: d.__setitem__("signing_key", "00" * 32), "signing_key"),
    (lambda d: d.__setitem__("signing_key", "zz"), "signing_key"),
])
def test_a_store_that_fails_validation_is_refused_naming_the_field(edit, names):
    doc = json.loads(encode(STORED))
    edit(doc)
    with pytest.raises(StoreError, match=rf"^state\.json: .*{names.replace('[', '.').replace(']', '.')}"):
        decode(json.dumps(doc), "state.json")


def test_a_format_1_store_reads_as_the_one_item_mission_of_its_landing_point():
    doc = json.loads(encode(STORED))
    doc["format"] = 1
    del doc["mission"], doc["params"]
    assert decode(json.dumps(doc), "state.json").mission == landing_mission(LP)


def test_a_truncated_store_is_not_json():
    with pytest.raises(StoreError, match="state.json: not JSON"):
        decode(encode(STORED)[:40], "state.json")
