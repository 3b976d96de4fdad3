"""Geodetic <-> local NED conversion at the link boundaries (pymap3d, WGS-84).

The local frame is NED with its origin at the landing point (LP): north, east, down in
metres. Altitudes are metres above mean sea level (ellipsoid heights in pymap3d terms; the
difference does not matter over a few kilometres).
"""

from __future__ import annotations

import pymap3d


def geodetic_to_ned(lat_deg: float, lon_deg: float, alt_m: float,
                    lat0_deg: float, lon0_deg: float, alt0_m: float) -> tuple[float, float, float]:
    n, e, d = pymap3d.geodetic2ned(lat_deg, lon_deg, alt_m, lat0_deg, lon0_deg, alt0_m)
    return float(n), float(e), float(d)


def ned_to_geodetic(north_m: float, east_m: float, down_m: float,
                    lat0_deg: float, lon0_deg: float, alt0_m: float) -> tuple[float, float, float]:
    lat, lon, alt = pymap3d.ned2geodetic(north_m, east_m, down_m, lat0_deg, lon0_deg, alt0_m)
    return float(lat), float(lon), float(alt)
