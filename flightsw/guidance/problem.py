"""Typed input of the terminal guidance generator: the guidance problem.

Frames: positions are metres in the local NED horizontal plane with the origin at the landing
point (``north_m``, ``east_m``). When a wind table is given, ``start`` is the vehicle's *ground*
position and the solver moves it into the wind-fixed frame (thesis eqs. 199-201); without a
wind table the positions are taken as wind-fixed (air) positions. Headings are radians from
north towards east, heading rates rad/s (positive = right turn).

The wind table is the uplinked type itself (``links.wind_table.WindTable``, its arrays built
once when the table was made); ``WindTable.from_columns`` makes one from three columns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Union

import numpy as np

from links.wind_table import WindTable

MODES = ("spo", "tpo", "auto")


def _finite(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise TypeError(f"{name} must be a number")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite")
    return value


@dataclass(frozen=True)
class StartState:
    """Vehicle state at the start of the plan: position (m), air heading (rad), heading rate (rad/s)."""

    north_m: float
    east_m: float
    heading_rad: float
    heading_rate_rad_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("north_m", "east_m", "heading_rad", "heading_rate_rad_s"):
            object.__setattr__(self, name, _finite(f"start.{name}", getattr(self, name)))


@dataclass(frozen=True)
class TargetState:
    """Target of the terminal guidance: position (m) and final air heading (rad, into the ground wind)."""

    north_m: float
    east_m: float
    heading_rad: float

    def __post_init__(self) -> None:
        for name in ("north_m", "east_m", "heading_rad"):
            object.__setattr__(self, name, _finite(f"target.{name}", getattr(self, name)))


@dataclass(frozen=True)
class CircleZone:
    """Circular no-fly zone: centre (north_m, east_m) and radius_m, fixed to the ground (NED, LP origin)."""

    north_m: float
    east_m: float
    radius_m: float

    def __post_init__(self) -> None:
        for name in ("north_m", "east_m", "radius_m"):
            object.__setattr__(self, name, _finite(f"circle.{name}", getattr(self, name)))
        if self.radius_m <= 0.0:
            raise ValueError("circle.radius_m must be positive")


@dataclass(frozen=True)
class PolygonZone:
    """Polygonal no-fly zone fixed to the ground: vertices ``((north_m, east_m), ...)``, three or more, either order."""

    vertices_ne_m: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        verts = tuple((_finite("polygon vertex north_m", v[0]), _finite("polygon vertex east_m", v[1]))
                      for v in self.vertices_ne_m)
        if len(verts) < 3:
            raise ValueError("polygon needs at least three vertices")
        object.__setattr__(self, "vertices_ne_m", verts)


NoFlyZone = Union[CircleZone, PolygonZone]


@dataclass(frozen=True)
class GuidanceProblem:
    """One terminal-guidance problem (thesis section 4.3.1 with the modifications of 4.4).

    Give either ``maneuver_time_s`` (T_m, eq. 129) or ``altitude_m`` with ``sink_rate_mps``
    (then T_m = altitude / sink). A wind table needs the descent: ``sink_rate_mps`` and either
    ``altitude_m`` or ``maneuver_time_s``. ``wind_bias_ne_mps`` (m/s, only with a wind table, which
    may have no layers) is added to the table at every height: onboard, the table's knowledge
    error measured at the vehicle. ``nodes`` overrides ``GuidanceParams.nodes``.
    No-fly zones are fixed to the ground (NED, origin at the landing point): with a wind table
    the plan's ground track is checked against them, without one the two frames coincide.
    """

    start: StartState
    target: TargetState
    airspeed_mps: float
    maneuver_time_s: float | None = None
    altitude_m: float | None = None
    sink_rate_mps: float | None = None
    wind: WindTable | None = None
    no_fly_zones: tuple[NoFlyZone, ...] = field(default=())
    mode: str = "auto"
    nodes: int | None = None
    wind_bias_ne_mps: tuple[float, float] = (0.0, 0.0)
    wind_bias_correlation_m: float = math.inf
    """Height (m) over which the knowledge error ``wind_bias_ne_mps``, measured at the start's
    height, fades below it (flightsw/guidance/wind_frame.py); infinite: it holds to the ground."""

    def __post_init__(self) -> None:
        if _finite("airspeed_mps", self.airspeed_mps) <= 0.0:
            raise ValueError("airspeed_mps must be positive")
        for name in ("maneuver_time_s", "altitude_m", "sink_rate_mps"):
            value = getattr(self, name)
            if value is not None and _finite(name, value) <= 0.0:
                raise ValueError(f"{name} must be positive")
        if self.maneuver_time_s is None and (self.altitude_m is None or self.sink_rate_mps is None):
            raise ValueError("maneuver_time_s, or altitude_m with sink_rate_mps, is required")
        if self.wind is not None and (self.sink_rate_mps is None
                                      or (self.altitude_m is None and self.maneuver_time_s is None)):
            raise ValueError("a wind table needs sink_rate_mps and altitude_m (or maneuver_time_s)")
        if self.wind is not None and not isinstance(self.wind, WindTable):
            raise TypeError("wind must be a links.wind_table.WindTable")
        bias = tuple(_finite(f"wind_bias_ne_mps[{i}]", v) for i, v in enumerate(self.wind_bias_ne_mps))
        if len(bias) != 2:
            raise ValueError("wind_bias_ne_mps must be (north_mps, east_mps)")
        if self.wind is None and bias != (0.0, 0.0):
            raise ValueError("wind_bias_ne_mps needs a wind table")
        object.__setattr__(self, "wind_bias_ne_mps", bias)
        if not self.wind_bias_correlation_m > 0.0:
            raise ValueError("wind_bias_correlation_m must be positive (math.inf: the bias holds to the ground)")
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}")
        if self.nodes is not None and (isinstance(self.nodes, bool) or not isinstance(self.nodes, int)
                                       or self.nodes < 3):
            raise ValueError("nodes must be an integer >= 3")
        object.__setattr__(self, "no_fly_zones", tuple(self.no_fly_zones))

    @property
    def maneuver_time(self) -> float:
        """T_m in s: given, else altitude / sink rate (eq. 129)."""
        if self.maneuver_time_s is not None:
            return float(self.maneuver_time_s)
        return float(self.altitude_m) / float(self.sink_rate_mps)

    @property
    def descent_altitude_m(self) -> float | None:
        """Altitude above the landing point at the start (m), given or T_m * sink."""
        if self.altitude_m is not None:
            return float(self.altitude_m)
        if self.sink_rate_mps is not None:
            return self.maneuver_time * float(self.sink_rate_mps)
        return None
