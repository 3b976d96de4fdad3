"""The persistent store (flightsw/store.py): a round trip, atomic writes, and files that fail
the uploads' validation refused with the file and the field named."""

import json

import pytest

from flightsw.store import STATE_FILE, Stored, StoreError, decode, encode, load, save
from links.fence import make_fence
from links.messages import LandingPoint
from links.submodes import Submode
from links.wind_table import make_table, WindLayer

STORED = Stored(make_table(7, [WindLayer(0.0, 1.0, -2.0), WindLayer(900.0, 4.5, 3.25)]),
                LandingPoint(43.6, 1.37, 150.0, 270.0),
                make_fence([[(43.5985, 1.368), (43.5985, 1.372), (43.602, 1.37)]]),
                {(0, 255, 191): 123456789, (17, 255, 190): 2**40}, Submode.TERGUID, bytes(range(1, 33)))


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
    (lambda d: d.__setitem__("format", 2), "format 2"),
    (lambda d: d.pop("fence"), "keys"),
    (lambda d: d.__setitem__("signing_key", "00" * 32), "signing_key"),
    (lambda d: d.__setitem__("signing_key", "zz"), "signing_key"),
])
def test_a_store_that_fails_validation_is_refused_naming_the_field(edit, names):
    doc = json.loads(encode(STORED))
    edit(doc)
    with pytest.raises(StoreError, match=rf"^state\.json: .*{names.replace('[', '.').replace(']', '.')}"):
        decode(json.dumps(doc), "state.json")


def test_a_truncated_store_is_not_json():
    with pytest.raises(StoreError, match="state.json: not JSON"):
        decode(encode(STORED)[:40], "state.json")
