"""Fuzzing every input handler with hypothesis (issue 12, item 6): the MAVLink handlers of both
links (the signed ground link's signing policy and upload receiver, the sensor intake), the CAN
decoder, and the file parsers (wind table, fence, scenario, campaign, vehicle, persistent
store, guidance problems). Each must take any input without a crash or a traceback, refuse
what is invalid with its own error class, and change nothing on an unsigned or invalid input.

The default run keeps ``PARAFOIL_FUZZ_EXAMPLES`` (200) inputs per handler; the full run, 10,000
per handler, is ``PARAFOIL_FUZZ_EXAMPLES=10000 python -m pytest tests/test_fuzz_handlers.py``.
File inputs are mutations of a valid file (a line replaced by a random value, deleted or
repeated, or random bytes spliced in), so that they get past the parser into the validators.
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path

import can
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flightsw.config import GncConfig
from flightsw.intake import SensorIntake
from flightsw.store import StoreError, Stored, decode, encode
from groundstation.guidance_tool.cli import ProblemError, parse_problem
from links.can import codec as can_codec
from links.fence import FenceError, make_fence, parse_csv as parse_fence_csv
from links.mavlink.connection import SignedGroundLink, dialect, parse_datagram, signing_timestamp
from links.mavlink.transfer import AnswerAgain, Complete, Failed, ListReceiver, Request
from links.deflection import LineDeflection
from links.messages import LandingPoint
from links.scenario import SCENARIO_DIR, ScenarioError, load as load_scenario
from links.wind_table import WindTableError, make_table, parse_csv as parse_wind_csv, WindLayer
from simulator.campaign.config import CONFIG_DIR, CampaignConfigError, parse as parse_campaign
from simulator.vehicles.loader import VehicleFileError, load_vehicle
from tests.links.test_signing import KEY, NOW_S, Endpoint, packet

EXAMPLES = int(os.environ.get("PARAFOIL_FUZZ_EXAMPLES", "200"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
"""Derandomized: the default run fuzzes the same inputs every time (a failure replays)."""

VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-(2**70), 2**70), st.booleans(),
    st.text(max_size=12), st.sampled_from(["nan", "inf", "-inf", "1e999", "", "[]", "[[1, 2]]", "{}", '"x"', "0x10",
                                           "1_000", "-0.0", "true", "[1, 2, 3, 4, 5, 6, 7, 8, 9]"]))


def _literal(value) -> str:
    """A TOML / CSV rendering of ``value`` (some of them invalid on purpose)."""
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return str(value).lower()
    return repr(value)


@st.composite
def mutated(draw, text: str, separator: str) -> str:
    """``text`` with a few lines changed: a value replaced, a line deleted or repeated, or bytes spliced in."""
    lines = text.splitlines()
    for _ in range(draw(st.integers(1, 3))):
        k = draw(st.integers(0, max(len(lines) - 1, 0)))
        how = draw(st.sampled_from(["value", "value", "value", "delete", "repeat", "splice"]))
        if not lines:
            lines = [""]
        line = lines[k]
        if how == "value" and separator in line:
            head, _, _ = line.partition(separator)
            cells = line.split(separator) if separator == "," else [head, ""]
            c = draw(st.integers(0, len(cells) - 1)) if separator == "," else 1
            cells[c] = (" " if separator != "," else "") + _literal(draw(VALUES))
            lines[k] = separator.join(cells)
        elif how == "delete":
            del lines[k]
        elif how == "repeat":
            lines.insert(k, line)
        else:
            cut = draw(st.integers(0, len(line)))
            lines[k] = line[:cut] + draw(st.text(max_size=8)) + line[cut:]
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """Where the fuzzed files are written (one file per handler, rewritten for each input)."""
    return tmp_path_factory.mktemp("fuzz")


def _write(folder: Path, text: str, name: str) -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    return path


WIND_CSV = "altitude_m,wind_north_mps,wind_east_mps\n0,1.0,2.0\n500,3.0,-1.0\n1500,4.5,0.5\n"
FENCE_CSV = "zone,lat_deg,lon_deg\nfield,43.5985,1.3680\nfield,43.5985,1.3720\nfield,43.6020,1.3700\n"


@FUZZ
@given(mutated(WIND_CSV, ","))
def test_wind_table_csv(folder, text):
    path = _write(folder, text, "wind.csv")
    try:
        layers = parse_wind_csv(path)
    except WindTableError as exc:
        assert str(exc).startswith(str(path))
    else:
        make_table(1, layers)  # what the parser accepts, the vehicle accepts


@FUZZ
@given(mutated(FENCE_CSV, ","))
def test_fence_csv(folder, text):
    path = _write(folder, text, "fence.csv")
    try:
        fence = parse_fence_csv(path)
    except FenceError as exc:
        assert str(exc).startswith(str(path))
    else:
        assert fence.polygons


@FUZZ
@given(mutated((SCENARIO_DIR / "no_fly_zone.toml").read_text(), "="))
def test_scenario_toml(folder, text):
    path = _write(folder, text, "scenario.toml")
    try:
        load_scenario(str(path))
    except ScenarioError as exc:
        assert str(path) in str(exc)


@FUZZ
@given(mutated((CONFIG_DIR / "windy.toml").read_text(), "="))
def test_campaign_toml(text):
    path = CONFIG_DIR / "fuzzed.toml"  # parsed in place of a shipped config (its base scenario resolves)
    try:
        parse_campaign(text, path)
    except CampaignConfigError as exc:
        assert str(path) in str(exc)


VEHICLE_DIR = Path(__file__).resolve().parents[1] / "simulator" / "vehicles"


@FUZZ
@given(mutated((VEHICLE_DIR / "space_rider_class.toml").read_text(), "="))
def test_vehicle_toml(folder, text):
    path = _write(folder, text, "vehicle.toml")
    try:
        load_vehicle(path)
    except VehicleFileError as exc:
        assert str(path) in str(exc)


STORE = encode(Stored(make_table(3, [WindLayer(0.0, 1.0, 2.0), WindLayer(800.0, 3.0, 4.0)]),
                      LandingPoint(43.6, 1.37, 150.0, 90.0),
                      make_fence([[(43.5985, 1.368), (43.5985, 1.372), (43.602, 1.37)]]), {(1, 255, 190): 12345}))


@FUZZ
@given(st.one_of(mutated(STORE, ":"), st.text(max_size=200)))
def test_persistent_store(text):
    try:
        decode(text, "state.json")
    except StoreError as exc:
        assert str(exc).startswith("state.json")


PROBLEM = {"start": {"north_m": -800.0, "east_m": 300.0, "heading_deg": 30.0},
           "target": {"north_m": 0.0, "east_m": 0.0, "heading_deg": 0.0},
           "airspeed_mps": 16.4, "maneuver_time_s": 250.0}


@FUZZ
@given(st.dictionaries(st.sampled_from(["start", "target", "airspeed_mps", "maneuver_time_s", "altitude_m",
                                        "sink_rate_mps", "mode", "nodes", "wind", "no_fly_zones", "extra"]),
                       st.one_of(VALUES, st.dictionaries(st.sampled_from(["north_m", "east_m", "heading_deg",
                                                                          "heading_rate_deg_s", "x"]), VALUES)),
                       max_size=4))
def test_guidance_problem(changes):
    """A problem object as ``json.loads`` gives it (NaN and infinities included: Python's JSON
    reads them) with fields replaced: a problem or a ProblemError, nothing else."""
    try:
        parse_problem({**PROBLEM, **changes})
    except ProblemError as exc:
        assert str(exc)


@FUZZ
@given(st.integers(0, 0x7FF), st.binary(max_size=8), st.booleans())
def test_can_line_command_decoder(arbitration_id, data, extended):
    rx = can_codec.LineCommandReceiver()
    good = can_codec.encode(LineDeflection(0.2, 0.3), 1, 10)
    assert rx.accept(good) is not None
    frame = rx.accept(can.Message(arbitration_id=arbitration_id, data=data, is_extended_id=extended))
    if frame is not None:  # only a frame that decodes to a valid command moves the receiver on
        assert 0.0 <= frame.lines.left <= 1.0 and 0.0 <= frame.lines.right <= 1.0


def _sensor_stream() -> bytes:
    """A valid sensor-link datagram (GPS, radar, attitude, IMU) from the simulator's own encoder."""
    from links.scenario import load
    from simulator.world import World, send_samples

    class Sink:
        carries_messages = False

        def __init__(self):
            self.mav = dialect.MAVLink(self, srcSystem=2, srcComponent=1)
            self.sent = []

        def write(self, data):
            self.sent.append(bytes(data))

    world, sink = World(load("default"), 0), Sink()
    send_samples(sink, world.samples(world.truth()))
    return b"".join(sink.sent)


SENSOR_BYTES = _sensor_stream()


@FUZZ
@given(st.lists(st.tuples(st.integers(0, len(SENSOR_BYTES) - 1), st.integers(0, 255)), max_size=6),
       st.binary(max_size=40))
def test_sensor_link_intake(flips, garbage):
    data = bytearray(SENSOR_BYTES)
    for k, value in flips:
        data[k] = value
    parser = dialect.MAVLink(None)
    parser.robust_parsing = True
    intake = SensorIntake(GncConfig())
    for msg in parse_datagram(parser, bytes(data) + garbage):  # as the fsw parses each datagram
        intake.take(msg, None, LandingPoint(43.6, 1.37, 150.0, 0.0))
    for sample in (intake.latest.gps, intake.latest.imu, intake.latest.radalt):
        if sample is not None:  # what the checks let through is finite
            numbers = [v for f in dataclasses.fields(sample) for v in _flat(getattr(sample, f.name))]
            assert all(math.isfinite(v) for v in numbers), sample


def _flat(value):
    if isinstance(value, (tuple, list)):
        for v in value:
            yield from _flat(v)
    elif isinstance(value, float):
        yield value


SIGNED = packet(timestamp_s=NOW_S, link_id=3)


@FUZZ
@given(st.lists(st.tuples(st.integers(0, len(SIGNED) - 1), st.integers(0, 255)), min_size=1, max_size=4),
       st.binary(max_size=30))
def test_signed_ground_link(flips, garbage):
    """A datagram of a signed packet with bytes changed, or garbage after it: refused (never a changed packet accepted),
    no exception; the untouched packet after it still passes. pymavlink hands on a message id
    it does not know as UNKNOWN_<id> without checking its CRC or signature; no handler acts on
    one, so only known messages count here."""
    end = Endpoint(1, 1)
    link = SignedGroundLink(end, KEY, clock=lambda: NOW_S)
    data = bytearray(SIGNED)
    for k, value in flips:
        data[k] = value
    accepted = [m for m in parse_datagram(end.mav, bytes(data) + garbage) if m.get_type() != "BAD_DATA"]
    if bytes(data) != SIGNED:
        assert [m for m in accepted if m.get_type() != "HEARTBEAT" and not m.get_type().startswith("UNKNOWN_")] == []
    assert end.mav.signing.timestamp <= signing_timestamp(NOW_S) + 1
    later = packet(timestamp_s=NOW_S + 1.0, link_id=3)
    assert [m.get_type() for m in parse_datagram(end.mav, later)] == ["COMMAND_LONG"]
    assert link.refused_total <= 1 + len(garbage)  # one refusal per packet at most, none for the good one


@FUZZ
@given(st.lists(st.tuples(st.sampled_from(["count", "item", "tick"]), st.integers(-2, 12), st.integers(0, 3),
                          st.floats(0.0, 0.5)), max_size=40))
def test_upload_receiver(events):
    """Any sequence of COUNT, ITEM and clock ticks: no exception, and a Complete only ever holds
    its list's count of items, in sequence."""
    rx = ListReceiver(max_items=8)
    now, counts = 0.0, {}
    for kind, number, version, dt in events:
        now += dt
        peer = (255, 190)
        if kind == "count":
            actions = []
            if number >= 0:
                counts[version] = number
                actions = rx.on_count(now, version, number, peer)
        elif kind == "item":
            actions = rx.on_item(now, version, number, ("item", number), peer)
        else:
            actions = rx.tick(now)
        for action in actions:
            assert isinstance(action, (Request, Complete, Failed, AnswerAgain))
            if isinstance(action, Complete):
                assert [item[1] for item in action.items] == list(range(len(action.items)))
                assert len(action.items) == counts[action.version]
                rx.answered(("ack", action.version))



# --------------------------------------------------------------------------- ground station handlers (issue 13)

WIRE_FLOATS = st.floats(width=32, allow_nan=True, allow_infinity=True)
"""What a float field of a MAVLink message can carry."""


@FUZZ
@given(st.one_of(st.sampled_from([p.param_id for p in __import__("flightsw.parameters").parameters.PARAMS]),
                 st.text(max_size=20)), WIRE_FLOATS)
def test_param_set(param_id, value):
    """Any PARAM_SET id and value: a valid configuration with only that field changed, or a
    ParamError; never an exception of another kind."""
    from flightsw import parameters as P

    base = GncConfig()
    try:
        config, p = P.set_param(base, param_id, value)
    except P.ParamError:
        return
    assert P.overrides(config, base).keys() <= {p.field}


@FUZZ
@given(WIRE_FLOATS, WIRE_FLOATS, st.integers(0, 255), st.integers(0, 255), st.booleans())
def test_stream_rates(msg_id, interval_us, stream_id, rate_hz, start):
    """SET_MESSAGE_INTERVAL and REQUEST_DATA_STREAM with any values: a MAV_RESULT, a short text,
    and every divider a whole number of frames (or stopped)."""
    from flightsw.streams import StreamRates

    rates = StreamRates()
    result, text = rates.set_interval(msg_id, interval_us)
    rates.data_stream(stream_id, rate_hz, start)
    assert result in (0, 2, 3) and len(text) <= 50
    assert all(d is None or (isinstance(d, int) and d >= 1) for d in rates.divider.values())


@FUZZ
@given(WIRE_FLOATS, WIRE_FLOATS, WIRE_FLOATS, st.booleans())
def test_inject_failure_command(unit, kind, instance, enabled):
    from flightsw.failures import InjectedFailures

    failures = InjectedFailures()
    result, text = failures.command(unit, kind, instance, enabled)
    assert result in (0, 2, 3) and len(text) <= 50
    assert (result == 0) == bool(failures.active) or (result == 0 and kind == 0)


MISSION_ITEMS = st.builds(
    lambda frame, command, p4, x, y, z: __import__("links.mission").mission.MissionItem(frame, command, 0, 1, 0.0, 0.0,
                                                                                         0.0, p4, x, y, z),
    st.sampled_from([0, 1, 3, 5, 6, 11]), st.sampled_from([16, 21, 22, 5002, 183]), WIRE_FLOATS,
    st.integers(-2**31, 2**31 - 1), st.integers(-2**31, 2**31 - 1), WIRE_FLOATS)


@FUZZ
@given(st.lists(MISSION_ITEMS, max_size=6))
def test_mission_landing_point(items):
    """Any mission list: a landing point (from its one NAV_LAND) or a MissionError naming why."""
    from links.mission import MissionError, landing_point_of

    try:
        lp, ignored = landing_point_of(items)
    except MissionError:
        return
    assert len(ignored) == len(items) - 1 and isinstance(lp, LandingPoint)


@FUZZ
@given(st.binary(max_size=260))
def test_mavftp_request(payload):
    """Any FILE_TRANSFER_PROTOCOL payload: a NAK of the wire's size, or nothing (too short, or
    an ACK/NAK itself)."""
    from links.mavlink.ftp import PAYLOAD_BYTES, nak

    reply = nak(payload)
    assert reply is None or (len(reply) == PAYLOAD_BYTES and reply[3] == 129)
