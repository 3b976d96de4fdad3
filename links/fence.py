"""No-fly zones: exclusion polygons uplinked with the MAVLink fence protocol.

Wire (the mission protocol of links/mavlink/transfer.py with ``mission_type`` =
``MAV_MISSION_TYPE_FENCE``): each polygon is ``n`` consecutive MISSION_ITEM_INT items with
command ``MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION``, ``param1 = n`` (the polygon's vertex
count), frame ``MAV_FRAME_GLOBAL_INT`` (or GLOBAL), ``x``/``y`` the vertex's latitude and
longitude in degE7, as PX4 and ArduPilot store fences. MISSION_CLEAR_ALL with the fence type
removes every zone. Only exclusion polygons are taken: inclusion zones, circles and return
points are refused, naming the item.

Both ends validate with the same rules (:func:`validate_polygon`): the ground before it sends
(errors name the CSV file and line, or the scenario's zone), the flight software before it
replaces its fence (errors name the item). A :class:`Fence` is immutable; the flight software
replaces the whole fence or keeps the old one.

Frames: vertices are geodetic (WGS-84 degrees); :func:`polygons_ne_m` gives them in the local
NED frame of a landing point (metres north and east of it), the frame of the guidance.

CSV format of ``parafoil-gcs upload-fence`` (one header line, then one vertex per line; a
zone's vertices in order around it, zones in file order, any label per zone)::

    zone,lat_deg,lon_deg
    quarry,43.6050,1.3650
    quarry,43.6050,1.3750
    quarry,43.6080,1.3700
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import shapely

from links.geodesy import geodetic_to_ned, ned_to_geodetic
from links.messages import LandingPoint
from links.textfile import TextFileError, csv_rows

CSV_HEADER = ("zone", "lat_deg", "lon_deg")
MAX_FENCE_ITEMS = 200
"""Most vertices a fence holds, over all its polygons (the onboard list's size)."""
MIN_VERTICES = 3
MAX_CSV_BYTES = 1 << 20
"""A fence CSV larger than this (bytes) is refused unread."""
DEG_E7 = 1e7
"""Vertices travel as integers of 1e-7 degree (about 1 cm)."""

# the dialect's numbers (common.xml), here so that links.fence needs no MAVLink module
MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002
MAV_FRAME_GLOBAL = 0
MAV_FRAME_GLOBAL_INT = 5
_FENCE_COMMANDS = {5000: "a return point", 5001: "an inclusion polygon vertex",
                   5003: "an inclusion circle", 5004: "an exclusion circle"}


class FenceError(ValueError):
    """A fence failed validation; ``index`` is the offending item (0-based) or None."""

    def __init__(self, message: str, index: int | None = None) -> None:
        super().__init__(message)
        self.index = index


@dataclass(frozen=True, slots=True)
class ExclusionPolygon:
    """A no-fly zone: a simple polygon, vertices ``(lat_deg, lon_deg)`` in order around it."""

    vertices_deg: tuple[tuple[float, float], ...]


@dataclass(frozen=True, slots=True)
class Fence:
    """The uplinked no-fly zones (none: nothing forbidden)."""

    polygons: tuple[ExclusionPolygon, ...] = ()

    @property
    def vertex_count(self) -> int:
        return sum(len(p.vertices_deg) for p in self.polygons)


NO_FENCE = Fence()


@dataclass(frozen=True, slots=True)
class FenceItem:
    """One fence item as it travels (the fields of MISSION_ITEM_INT the fence uses)."""

    command: int
    vertex_count: float
    """``param1``: the vertex count of the item's polygon."""
    lat_e7: int
    lon_e7: int
    frame: int = MAV_FRAME_GLOBAL_INT


def validate_polygon(vertices_deg, where: str) -> None:
    """FenceError unless ``vertices_deg`` ((lat, lon) degrees) is a usable exclusion polygon:
    at least three finite vertices in range, no repeated closing vertex, a simple polygon
    (edges do not cross) of non-zero area. ``where`` starts the message ("zone 2")."""
    if len(vertices_deg) < MIN_VERTICES:
        raise FenceError(f"{where}: {len(vertices_deg)} vertices, a polygon needs at least {MIN_VERTICES}")
    for k, (lat, lon) in enumerate(vertices_deg):
        if not (math.isfinite(lat) and math.isfinite(lon) and -90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
            raise FenceError(f"{where}: vertex {k} ({lat!r}, {lon!r}) is not a latitude and longitude in degrees")
    if vertices_deg[0] == vertices_deg[-1]:
        raise FenceError(f"{where}: the last vertex repeats the first; give each vertex once (the polygon closes itself)")
    polygon = shapely.Polygon([(lon, lat) for lat, lon in vertices_deg])
    if polygon.convex_hull.area == 0.0:
        raise FenceError(f"{where}: the vertices enclose no area (they lie on one line)")
    if not polygon.is_valid:
        raise FenceError(f"{where}: not a simple polygon ({shapely.is_valid_reason(polygon)}); "
                         "give the vertices in order around the zone")


def make_fence(polygons, names=None) -> Fence:
    """A validated fence from polygons of (lat_deg, lon_deg) vertices; FenceError otherwise,
    ``index`` the offending polygon, named in the message by ``names`` (else its number)."""
    out = []
    for z, vertices in enumerate(polygons):
        vertices = tuple((float(lat), float(lon)) for lat, lon in vertices)
        try:
            validate_polygon(vertices, f"zone {names[z]!r}" if names else f"zone {z}")
        except FenceError as exc:
            raise FenceError(str(exc), z) from None
        out.append(ExclusionPolygon(vertices))
    fence = Fence(tuple(out))
    if fence.vertex_count > MAX_FENCE_ITEMS:
        raise FenceError(f"the fence has {fence.vertex_count} vertices, the limit is {MAX_FENCE_ITEMS}")
    return fence


def fence_items(fence: Fence) -> list[FenceItem]:
    """The items that carry ``fence`` (vertices rounded to degE7, as on the wire)."""
    return [FenceItem(MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, float(len(p.vertices_deg)),
                      int(round(lat * DEG_E7)), int(round(lon * DEG_E7)))
            for p in fence.polygons for lat, lon in p.vertices_deg]


def fence_from_items(items) -> Fence:
    """The fence a complete list of received items describes (FenceItem, or anything with the
    MISSION_ITEM_INT fields ``command``, ``param1``, ``x``, ``y``, ``frame``); FenceError
    naming the first bad item otherwise."""
    if len(items) > MAX_FENCE_ITEMS:
        raise FenceError(f"{len(items)} items, the limit is {MAX_FENCE_ITEMS}")
    rows = [item if isinstance(item, FenceItem) else
            FenceItem(item.command, item.param1, item.x, item.y, item.frame) for item in items]
    polygons = []
    i = 0
    while i < len(rows):
        first = rows[i]
        if first.command != MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION:
            what = _FENCE_COMMANDS.get(first.command, "not a fence item")
            raise FenceError(f"item {i}: command {first.command} ({what}) is not supported; "
                             "only exclusion polygon vertices", i)
        count = first.vertex_count
        if not (math.isfinite(count) and count == int(count) and MIN_VERTICES <= count <= len(rows) - i):
            raise FenceError(f"item {i}: vertex count {count!r} (param1) is not a whole number from "
                             f"{MIN_VERTICES} to the {len(rows) - i} items left", i)
        count = int(count)
        vertices = []
        for k in range(i, i + count):
            row = rows[k]
            if row.command != first.command or row.vertex_count != first.vertex_count:
                raise FenceError(f"item {k}: the polygon that starts at item {i} has {count} vertices, but item {k} "
                                 f"is command {row.command} with param1 {row.vertex_count!r}", k)
            if row.frame not in (MAV_FRAME_GLOBAL, MAV_FRAME_GLOBAL_INT):
                raise FenceError(f"item {k}: frame {row.frame} is not global (latitude and longitude)", k)
            vertices.append((row.lat_e7 / DEG_E7, row.lon_e7 / DEG_E7))
        try:
            validate_polygon(tuple(vertices), f"items {i}-{i + count - 1}")
        except FenceError as exc:
            raise FenceError(str(exc), i) from None
        polygons.append(ExclusionPolygon(tuple(vertices)))
        i += count
    return Fence(tuple(polygons))


def uplinked(fence: Fence) -> Fence:
    """``fence`` as the vehicle holds it after the upload (vertices rounded to degE7)."""
    return fence_from_items(fence_items(fence)) if fence.polygons else NO_FENCE


def polygons_ne_m(fence: Fence, landing_point: LandingPoint) -> tuple[tuple[tuple[float, float], ...], ...]:
    """The fence's polygons in the landing point's NED frame: ((north_m, east_m), ...) per zone."""
    lp = landing_point
    return tuple(tuple(geodetic_to_ned(lat, lon, lp.alt_m, lp.lat_deg, lp.lon_deg, lp.alt_m)[:2]
                       for lat, lon in p.vertices_deg) for p in fence.polygons)


def zones_around_origin(polygons_ne) -> tuple[int, ...]:
    """Indexes of the polygons ((north_m, east_m) vertices) that contain or touch the origin
    of their frame (the landing point)."""
    origin = shapely.Point(0.0, 0.0)
    return tuple(k for k, poly in enumerate(polygons_ne) if shapely.Polygon(poly).intersects(origin))


def fence_from_ne(polygons_ne, landing_point: LandingPoint) -> Fence:
    """A validated fence of polygons given in the landing point's NED frame ((north_m, east_m)
    vertices per zone, metres): a scenario's zones, placed on the map at its landing point."""
    lp = landing_point
    return make_fence([[ned_to_geodetic(n, e, 0.0, lp.lat_deg, lp.lon_deg, lp.alt_m)[:2] for n, e in zone]
                       for zone in polygons_ne])


def parse_csv(path: Path | str) -> Fence:
    """Read and validate a fence CSV (the module doc's format); FenceError names ``file:line``."""
    path = Path(path)
    try:
        rows = csv_rows(path, f"a fence CSV file (at most {MAX_FENCE_ITEMS} vertices)", MAX_CSV_BYTES, CSV_HEADER)
    except TextFileError as exc:
        raise FenceError(str(exc)) from None
    zones: dict[str, list[tuple[float, float]]] = {}
    first_line: dict[str, int] = {}
    last_label = None
    for line_no, row in rows:
        label = row[0].strip()
        if not label:
            raise FenceError(f"{path}:{line_no}: empty zone label")
        if label in zones and label != last_label:
            raise FenceError(f"{path}:{line_no}: zone {label!r} continues after another zone "
                             f"(its vertices start on line {first_line[label]}); keep a zone's lines together")
        values = []
        for name, cell in zip(CSV_HEADER[1:], row[1:]):
            try:
                values.append(float(cell))
            except ValueError:
                raise FenceError(f"{path}:{line_no}: {name} {cell.strip()!r} is not a number") from None
        zones.setdefault(label, []).append((values[0], values[1]))
        first_line.setdefault(label, line_no)
        last_label = label
    if not zones:
        raise FenceError(f"{path}: no zones (to remove the fence, use --clear)")
    labels = list(zones)
    try:
        return make_fence(zones.values(), labels)
    except FenceError as exc:
        where = f"{path}:{first_line[labels[exc.index]]}" if exc.index is not None else str(path)
        raise FenceError(f"{where}: {exc}") from None
