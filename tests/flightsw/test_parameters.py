"""The GNC configuration as MAVLink parameters (flightsw/parameters.py): ids that fit and are
unique, values as float32 carries them, sets validated as a --gnc file is, live sets flown by
the cores from the next frame, and the committed table in step with the record."""

import dataclasses
import struct

import pytest

from flightsw import parameters as P
from flightsw.config import GncConfig
from flightsw.paramdoc import TABLE_FILE, markdown
from flightsw.pgnc import FrameInputs, Pgnc
from links.mavlink.connection import dialect


def test_every_field_is_a_parameter_with_a_unique_id_that_fits():
    names = [f.name for f in dataclasses.fields(GncConfig)]
    assert [p.field for p in P.PARAMS] == names and [p.index for p in P.PARAMS] == list(range(len(names)))
    assert all(len(p.param_id) <= P.PARAM_ID_LEN and p.param_id == p.param_id.upper() for p in P.PARAMS)
    assert len(P.BY_ID) == len(P.PARAMS)
    assert set(P.SHORT_IDS) <= set(names) and P.AT_START <= set(names)
    assert (P.PARAM_TYPE_INT32, P.PARAM_TYPE_REAL32) == (dialect.MAV_PARAM_TYPE_INT32, dialect.MAV_PARAM_TYPE_REAL32)


def test_every_default_survives_float32():
    for p in P.PARAMS:
        value = P.value_of(GncConfig(), p)
        back = struct.unpack("<f", struct.pack("<f", value))[0]
        assert back == pytest.approx(value, rel=1e-6), p


def test_a_set_is_validated_as_a_gnc_file_is_and_names_the_reason():
    config, p = P.set_param(GncConfig(), "h_final_m\x00\x00", 380.0)
    assert p.param_id == "H_FINAL_M" and config.h_final_m == 380.0 and config.h_flare_m == GncConfig().h_flare_m
    assert P.set_param(GncConfig(), "TRACKER", 2.0)[0].tracker == 2
    for pid, value, words in (("H_FINAL_M", -3.0, "H_FINAL_M: must be positive"),
                              ("TRACKER", 1.5, "TRACKER: 1.5 is not an integer"),
                              ("TRACKER", 7.0, "TRACKER: must be one of 0 (pursuit)"),
                              ("NAV_FILTER", float("nan"), "NAV_FILTER: nan is not a finite number"),
                              ("H_PREFLARE_M", 1.0, "H_PREFLARE_M: must be 0 (off) or above h_flare_m"),
                              ("NO_SUCH", 1.0, "NO_SUCH: no such parameter")):
        with pytest.raises(P.ParamError, match=None) as info:
            P.set_param(GncConfig(), pid, value)
        assert words in str(info.value), str(info.value)


def test_overrides_are_what_differs_from_the_base():
    base = GncConfig(h_final_m=350.0)
    config = P.with_field(P.with_field(base, "h_flare_m", 12.0), "tracker", 3)
    assert P.overrides(config, base) == {"h_flare_m": 12.0, "tracker": 3}


def test_a_live_set_is_flown_by_the_frame_cores_from_the_next_frame_and_by_guidance_from_its_next_cycle():
    pgnc = Pgnc(GncConfig())
    pgnc.step(0, FrameInputs(0.0))
    new = P.with_field(pgnc.config, "h_flare_m", 12.0)
    pgnc.reconfigure(new)
    assert pgnc.modes.config is not new  # not in the middle of anything
    pgnc.step(1, FrameInputs(0.04))
    assert pgnc.config is new and all(c.config is new for c in (pgnc.nav, pgnc.modes, pgnc.control))
    for k in range(2, 12):  # the next guidance slot
        pgnc.step(k, FrameInputs(0.04 * k))
    assert all(c.config is new for c in (pgnc.guidance, pgnc.final, pgnc.terminal))


def test_the_committed_table_is_the_generated_one():
    assert TABLE_FILE.read_text() == markdown(), "regenerate: parafoil-fsw params > flightsw/PARAMETERS.md"
    assert "|  |" not in markdown()  # every parameter says what it is
