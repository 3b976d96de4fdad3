"""The flight software's persistent store: what the ground uploaded, the signing streams and
the submode, kept across a restart (a flight software killed mid-flight comes back with the
same wind table, landing point and fence, refuses the replay of an upload it had already seen,
and resumes the flight instead of waiting for a deployment).

One JSON file (readable by its owner only: it may hold the signing key), written atomically: a temporary file in the same folder, fsync, rename over the
old one, fsync the folder. A crash at any point leaves the old file or the new one, never half
of either. At start the file is read back through the same validators an upload passes
(``make_table``, ``LandingPoint``, ``make_fence``): a file that fails names itself and
the field, and nothing of it is used.

:func:`encode` and :func:`decode` are pure (text in, text out); :func:`save` and :func:`load`
do the file system's part.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from links.fence import NO_FENCE, Fence, FenceError, make_fence
from links.messages import LandingPoint
from links.mission import MissionError, MissionItem, landing_mission, landing_point_of
from links.submodes import Submode
from links.wind_table import NO_TABLE, WindLayer, WindTable, WindTableError, make_table

STORE_FORMAT = 2
"""Version of the file's layout (``format``): 2 adds the mission list and the parameters set; a format-1 file (the
landing point without it) is read as the one-item mission of its landing point; another is refused."""
STATE_FILE = "state.json"
"""The store's file name in the flight software's ``--state-dir``."""


class StoreError(ValueError):
    """The store's file could not be read back; the message names the file and the field."""


@dataclass(frozen=True, slots=True)
class Stored:
    """What a restart brings back."""

    wind_table: WindTable = NO_TABLE
    landing_point: LandingPoint | None = None
    fence: Fence = NO_FENCE
    signing_streams: dict[tuple[int, int, int], int] = field(default_factory=dict)
    """Last accepted signing timestamp (10 us units since 2015) per stream (link id, system, component)."""
    submode: Submode = Submode.STANDBY
    """The last submode (kept at each change): past DEPLOY, a restart resumes the flight."""
    signing_key: bytes | None = None
    """The ground link's key after a rotation (a signed SETUP_SIGNING): it replaces ``--key``
    at a restart. None: never rotated."""
    mission: tuple[MissionItem, ...] = ()
    """The accepted mission list (links/mission.py): ``landing_point`` is its NAV_LAND."""
    params: dict[str, float] = field(default_factory=dict)
    """GNC parameters set from the ground (PARAM_SET), field -> value: a restart flies them over
    its ``--gnc`` configuration (flightsw/parameters.py)."""


def encode(stored: Stored) -> str:
    """The store's file text for ``stored``."""
    lp = stored.landing_point
    doc = {
        "format": STORE_FORMAT,
        "wind_table": {"version": stored.wind_table.version,
                       "layers": [[w.altitude_m, w.wind_north_mps, w.wind_east_mps] for w in stored.wind_table.layers]},
        "landing_point": None if lp is None else {"lat_deg": lp.lat_deg, "lon_deg": lp.lon_deg, "alt_m": lp.alt_m,
                                                  "approach_heading_deg": lp.approach_heading_deg},
        "fence": [[list(v) for v in p.vertices_deg] for p in stored.fence.polygons],
        "signing_streams": [[*stream, ts] for stream, ts in sorted(stored.signing_streams.items())],
        "submode": stored.submode.name,
        "signing_key": None if stored.signing_key is None else stored.signing_key.hex(),
        "mission": [item.row() for item in stored.mission],
        "params": dict(sorted(stored.params.items())),
    }
    return json.dumps(doc, indent=1) + "\n"


def _number(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise StoreError(f"{where}: expected a finite number, got {value!r}")
    return float(value)


def _integer(value, where: str, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise StoreError(f"{where}: expected an integer from {low} to {high}, got {value!r}")
    return value


def _list(value, where: str) -> list:
    if not isinstance(value, list):
        raise StoreError(f"{where}: expected a list, got {value!r}")
    return value


def decode(text: str, where: str) -> Stored:
    """The store in ``text`` (``where`` names it in errors), validated as uploads are."""
    try:
        doc = json.loads(text)
    except ValueError as exc:
        raise StoreError(f"{where}: not JSON ({exc})") from None
    if not isinstance(doc, dict):
        raise StoreError(f"{where}: expected an object")
    if doc.get("format") not in (1, STORE_FORMAT):
        raise StoreError(f"{where}: format {doc.get('format')!r}, expected {STORE_FORMAT} (or 1)")
    expected = {"format", "wind_table", "landing_point", "fence", "signing_streams", "submode", "signing_key",
                *(("mission", "params") if doc["format"] == STORE_FORMAT else ())}
    if set(doc) != expected:
        raise StoreError(f"{where}: keys {sorted(doc)}, expected {sorted(expected)}")
    wt = doc["wind_table"]
    if not isinstance(wt, dict) or set(wt) != {"version", "layers"}:
        raise StoreError(f"{where}: wind_table: expected version and layers")
    layers = []
    for k, row in enumerate(_list(wt["layers"], f"{where}: wind_table.layers")):
        row = _list(row, f"{where}: wind_table.layers[{k}]")
        if len(row) != 3:
            raise StoreError(f"{where}: wind_table.layers[{k}]: expected [altitude_m, north_mps, east_mps]")
        layers.append(WindLayer(*(_number(x, f"{where}: wind_table.layers[{k}]") for x in row)))
    version = _integer(wt["version"], f"{where}: wind_table.version", 0, 2**32 - 1)
    try:
        table = make_table(version, layers) if version else NO_TABLE
    except WindTableError as exc:
        raise StoreError(f"{where}: wind_table: {exc}") from None
    if version == 0 and layers:
        raise StoreError(f"{where}: wind_table: version 0 (none) with layers")
    lp = None
    if doc["landing_point"] is not None:
        raw = doc["landing_point"]
        names = ("lat_deg", "lon_deg", "alt_m", "approach_heading_deg")
        if not isinstance(raw, dict) or set(raw) != set(names):
            raise StoreError(f"{where}: landing_point: expected {', '.join(names)}")
        try:
            lp = LandingPoint(*(_number(raw[n], f"{where}: landing_point.{n}") for n in names))
        except ValueError as exc:
            if isinstance(exc, StoreError):
                raise
            raise StoreError(f"{where}: landing_point: {exc}") from None
    polygons = []
    for k, raw in enumerate(_list(doc["fence"], f"{where}: fence")):
        vertices = []
        for j, v in enumerate(_list(raw, f"{where}: fence[{k}]")):
            v = _list(v, f"{where}: fence[{k}][{j}]")
            if len(v) != 2:
                raise StoreError(f"{where}: fence[{k}][{j}]: expected [lat_deg, lon_deg]")
            vertices.append(tuple(_number(x, f"{where}: fence[{k}][{j}]") for x in v))
        polygons.append(vertices)
    try:
        fence = make_fence(polygons)
    except FenceError as exc:
        raise StoreError(f"{where}: fence: {exc}") from None
    streams = {}
    for k, row in enumerate(_list(doc["signing_streams"], f"{where}: signing_streams")):
        row = _list(row, f"{where}: signing_streams[{k}]")
        if len(row) != 4:
            raise StoreError(f"{where}: signing_streams[{k}]: expected [link_id, system, component, timestamp]")
        link, system, component = (_integer(x, f"{where}: signing_streams[{k}]", 0, 255) for x in row[:3])
        streams[(link, system, component)] = _integer(row[3], f"{where}: signing_streams[{k}]", 0, 2**48 - 1)
    if doc["submode"] not in Submode.__members__:
        raise StoreError(f"{where}: submode {doc['submode']!r}: expected one of {', '.join(Submode.__members__)}")
    key = doc["signing_key"]
    if key is not None:
        try:
            key = bytes.fromhex(key) if isinstance(key, str) else None
        except ValueError:
            key = None
        if key is None or len(key) != 32 or not any(key):
            raise StoreError(f"{where}: signing_key: expected 64 hex digits, not all zero")
    mission = _mission(doc.get("mission"), lp, where)
    params = doc.get("params", {})
    if not isinstance(params, dict):
        raise StoreError(f"{where}: params: expected an object")
    for name, value in params.items():  # the values are checked with the configuration they join, at start
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise StoreError(f"{where}: params.{name}: expected a finite number, got {value!r}")
    return Stored(table, lp, fence, streams, Submode[doc["submode"]], key, mission, dict(params))


def _mission(rows, lp: LandingPoint | None, where: str) -> tuple[MissionItem, ...]:
    """The stored mission list, checked as an upload is and against the stored landing point
    (None: a format-1 file, whose mission is its landing point's one item)."""
    if rows is None:
        return landing_mission(lp) if lp is not None else ()
    items = []
    for k, row in enumerate(_list(rows, f"{where}: mission")):
        row = _list(row, f"{where}: mission[{k}]")
        if len(row) != 11:
            raise StoreError(f"{where}: mission[{k}]: expected the 11 fields of MISSION_ITEM_INT")
        ints = [_integer(row[i], f"{where}: mission[{k}][{i}]", -2**31, 2**32 - 1) for i in (0, 1, 2, 3, 8, 9)]
        floats = [_number(row[i], f"{where}: mission[{k}][{i}]") for i in (4, 5, 6, 7, 10)]
        items.append(MissionItem(*ints[:4], *floats[:4], *ints[4:], floats[4]))
    if not items:
        if lp is not None:
            raise StoreError(f"{where}: mission: empty, but a landing point is stored")
        return ()
    try:
        derived, _ = landing_point_of(items)
    except MissionError as exc:
        raise StoreError(f"{where}: mission: {exc}") from None
    if derived != lp:
        raise StoreError(f"{where}: mission: its NAV_LAND is not the stored landing point")
    return tuple(items)


def save(path: Path, stored: Stored) -> None:
    """Write ``stored`` to ``path`` atomically (write, fsync, rename, fsync the folder)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    try:
        os.write(fd, encode(stored).encode())
        os.fsync(fd)
    finally:
        os.close(fd)
    os.replace(tmp, path)
    folder = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(folder)
    finally:
        os.close(folder)


def load(path: Path) -> Stored | None:
    """The store at ``path``; None if there is none yet (StoreError if it cannot be used)."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise StoreError(f"{path}: {exc.strerror}") from None
    return decode(text, str(path))
