"""The no-fly zones as the guidance sees them (issue 11, item 5).

The uplinked fence (links/fence.py: geodetic exclusion polygons) becomes, at a landing point,
:class:`~flightsw.guidance.problem.PolygonZone` s in its NED frame, each grown by a margin
(:func:`guidance_zones`); a path is checked against them segment by segment
(:func:`crosses_any_zone`, shapely/GEOS), so a plan whose samples all lie outside a zone but
whose chord cuts its corner is a crossing. The simple law's straight legs (WPACQ, HOMING) go
around the zones by the shortest path through their corners (:func:`detour_point_ne_m`, a
visibility graph). Pure; the geometries are cached per zone.
"""

from __future__ import annotations

import functools
import heapq
from typing import Sequence

import numpy as np
import shapely

from links.fence import Fence, polygons_ne_m
from links.messages import LandingPoint

from .problem import CircleZone, NoFlyZone, PolygonZone

DETOUR_CLEARANCE_M = 20.0
"""The detour's corners lie this far outside the (grown) zones' corners (m), so that a leg
from one corner to the next only touches a zone where it really passes through it."""
MITRE_LIMIT = 2.0
"""Corners of a grown zone are mitred out to at most this many margins from the corner (a
sharp corner is bevelled beyond it, not extended into a long spike)."""


@functools.lru_cache(maxsize=256)
def zone_geometry(zone: NoFlyZone):
    """The zone as a prepared shapely geometry (cached per zone; zones are frozen and hashable):
    a polygon (made valid if its vertices cross), or the centre point of a circle."""
    if isinstance(zone, CircleZone):
        geometry = shapely.Point(zone.north_m, zone.east_m)
    elif isinstance(zone, PolygonZone):
        geometry = shapely.make_valid(shapely.Polygon(zone.vertices_ne_m))
    else:  # pragma: no cover - typed input
        raise TypeError(f"unknown no-fly zone {zone!r}")
    shapely.prepare(geometry)
    return geometry


def crosses_any_zone(north_m, east_m, zones: Sequence[NoFlyZone]) -> np.ndarray:
    """True for each path (samples on the last axis, leading axes a batch) that touches a
    no-fly zone anywhere along it: every segment between consecutive samples is checked
    (shapely/GEOS, exact for the polyline), not only the samples, so a chord that cuts a
    corner of a zone between two samples is a crossing. A single sample is a point. A path
    with a non-finite sample counts as crossing (its track is unknown)."""
    n = np.asarray(north_m, dtype=float)
    e = np.asarray(east_m, dtype=float)
    n, e = np.broadcast_arrays(n, e)
    if n.ndim == 0:
        n, e = n[None], e[None]
    batch = n.shape[:-1]
    coords = np.stack([n, e], axis=-1).reshape(-1, n.shape[-1], 2)
    out = ~np.isfinite(coords).all(axis=(1, 2))
    if not zones or out.all():
        return (out if zones else np.zeros_like(out)).reshape(batch)
    good = np.flatnonzero(~out)
    c = coords[good]
    paths = shapely.points(c[:, 0]) if c.shape[1] == 1 else shapely.linestrings(c)
    hit = np.zeros(good.size, dtype=bool)
    for zone in zones:
        geometry = zone_geometry(zone)
        if isinstance(zone, CircleZone):
            hit |= shapely.dwithin(paths, geometry, zone.radius_m)
        else:
            hit |= shapely.intersects(paths, geometry)
    out[good] = hit
    return out.reshape(batch)


def guidance_zones(fence: Fence, landing_point: LandingPoint, margin_m: float) -> tuple[PolygonZone, ...]:
    """The fence's polygons in the landing point's NED frame (m), each grown outwards by
    ``margin_m`` (the tracking and navigation error the plan must leave room for; 0 keeps the
    uplinked outline)."""
    zones = []
    for vertices in polygons_ne_m(fence, landing_point):
        polygon = shapely.Polygon(vertices)
        if margin_m > 0.0:
            polygon = polygon.buffer(margin_m, join_style="mitre", mitre_limit=MITRE_LIMIT)
        zones.append(PolygonZone(tuple((float(n), float(e)) for n, e in polygon.exterior.coords[:-1])))
    return tuple(zones)


def detour_point_ne_m(start_ne_m, goal_ne_m, zones: Sequence[PolygonZone]) -> tuple[float, float] | None:
    """The next point to fly to from ``start_ne_m`` towards ``goal_ne_m`` (both NED m, ground)
    around the polygon ``zones``, or None when the straight leg crosses none (or a detour cannot
    help: the goal inside a zone, or no way round). From inside a zone (the tracking error takes
    the vehicle into a zone's margin) the point is the nearest one outside it.

    The shortest path in the plane around polygons runs through their corners: the nodes are
    the zones' corners pushed ``DETOUR_CLEARANCE_M`` outwards, an edge joins two nodes (or the
    start or the goal) whose leg crosses no zone (one vectorised shapely check for all legs),
    and Dijkstra's algorithm gives the path; its first corner is returned."""
    start, goal = (float(start_ne_m[0]), float(start_ne_m[1])), (float(goal_ne_m[0]), float(goal_ne_m[1]))
    polygons = [z for z in zones if isinstance(z, PolygonZone)]
    if not polygons or not crosses_any_zone([start[0], goal[0]], [start[1], goal[1]], polygons):
        return None
    if crosses_any_zone([goal[0]], [goal[1]], polygons):
        return None
    for zone in polygons:  # inside a zone (its margin, by the tracking error): out by the nearest way first
        geometry = zone_geometry(zone)
        if geometry.intersects(shapely.Point(start)):
            ring = geometry.buffer(DETOUR_CLEARANCE_M, join_style="mitre", mitre_limit=MITRE_LIMIT).exterior
            out = ring.interpolate(ring.project(shapely.Point(start)))
            return (float(out.x), float(out.y))
    corners = []
    for zone in polygons:
        grown = zone_geometry(zone).buffer(DETOUR_CLEARANCE_M, join_style="mitre", mitre_limit=MITRE_LIMIT)
        for geom in getattr(grown, "geoms", [grown]):
            corners += [tuple(map(float, c)) for c in geom.exterior.coords[:-1]]
    nodes = np.array([start, goal, *corners])
    k = len(nodes)
    i, j = np.triu_indices(k, 1)
    legs_n = np.stack([nodes[i, 0], nodes[j, 0]], axis=1)
    legs_e = np.stack([nodes[i, 1], nodes[j, 1]], axis=1)
    free = ~crosses_any_zone(legs_n, legs_e, polygons)
    length = np.hypot(legs_n[:, 1] - legs_n[:, 0], legs_e[:, 1] - legs_e[:, 0])
    neighbours: list[list[tuple[float, int]]] = [[] for _ in range(k)]
    for a, b, d in zip(i[free], j[free], length[free]):
        neighbours[a].append((float(d), int(b)))
        neighbours[b].append((float(d), int(a)))
    dist = [float("inf")] * k
    previous = [-1] * k
    dist[0] = 0.0
    queue = [(0.0, 0)]
    while queue:
        d, a = heapq.heappop(queue)
        if a == 1:
            break
        if d > dist[a]:
            continue
        for step, b in neighbours[a]:
            if d + step < dist[b]:
                dist[b], previous[b] = d + step, a
                heapq.heappush(queue, (d + step, b))
    if previous[1] < 0:
        return None
    node = 1
    while previous[node] != 0:
        node = previous[node]
    return (float(nodes[node][0]), float(nodes[node][1]))
