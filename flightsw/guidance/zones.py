"""The no-fly zones as the guidance sees them (issue 11, item 5).

The uplinked fence (links/fence.py: geodetic exclusion polygons) becomes, at a landing point,
:class:`~flightsw.guidance.problem.PolygonZone` s in its NED frame, each grown by a margin
(:func:`guidance_zones`); a path is checked against them segment by segment
(:func:`crosses_any_zone`, shapely/GEOS), so a plan whose samples all lie outside a zone but
whose chord cuts its corner is a crossing. Pure; the geometries are cached per zone.
"""

from __future__ import annotations

import functools
from typing import Sequence

import numpy as np
import shapely

from links.fence import Fence, polygons_ne_m
from links.messages import LandingPoint

from .problem import CircleZone, NoFlyZone, PolygonZone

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
