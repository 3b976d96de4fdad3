"""The uplinked wind table: layers of horizontal wind against altitude above the landing point.

Both ends validate with the same rules: the ground CLI before it sends (errors name the CSV
file and line), the flight software before it swaps a received table in (errors name the
layer). A table is immutable; the flight software replaces the whole table or nothing.

:class:`WindTable` is the one wind-table type from the uplink to the guidance solver (and the
simulator's believed table): when a table is made (``make_table``, on acceptance onboard) it
builds, once, the read-only arrays the guidance integrates (the columns and the integral of the
wind in altitude at the layers), so the guidance snapshot shares it across threads as it is.

CSV format (one header line, then one layer per line)::

    altitude_m,wind_north_mps,wind_east_mps
    0,0.0,-3.0
    500,1.0,-5.5
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from links.textfile import TextFileError, csv_rows

CSV_HEADER = ("altitude_m", "wind_north_mps", "wind_east_mps")
MAX_LAYERS = 200
MAX_WIND_SPEED_MPS = 60.0
"""Horizontal speeds above this are refused as implausible (no parafoil flies in them)."""
MIN_ALTITUDE_M = -500.0
MAX_ALTITUDE_M = 20000.0
VERSION_MAX = 2**32 - 1
"""Largest table version: WIND_TABLE_COUNT carries it as a uint32."""
MAX_CSV_BYTES = 1 << 20
"""A wind-table CSV larger than this (bytes) is refused unread: MAX_LAYERS lines fit in a few kB."""


class WindTableError(ValueError):
    """A table failed validation; ``index`` is the offending layer (0-based) or None."""

    def __init__(self, message: str, index: int | None = None) -> None:
        super().__init__(message)
        self.index = index


@dataclass(frozen=True, slots=True)
class WindLayer:
    altitude_m: float
    """Altitude above the landing point (m)."""
    wind_north_mps: float
    """Air-mass velocity towards north (m/s)."""
    wind_east_mps: float
    """Air-mass velocity towards east (m/s)."""


def _read_only(values) -> np.ndarray:
    arr = np.array(values, dtype=float)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, slots=True)
class WindTable:
    """Layers of wind against altitude above the landing point: linear in between, held constant
    beyond the first and the last layer (no layers: no wind).

    Built once with the table, read-only: ``altitude_m``, ``north_mps``, ``east_mps`` (the
    columns, m and m/s) and ``knots_m`` / ``integral_ne_m2_s``, the integral of the wind from 0
    to each knot (0 and the layer altitudes above it; m^2/s, shape (knots, 2)), and
    ``wind_at_knots_ne_mps``, the wind there (m/s, shape (knots, 2)), from which
    :meth:`integral_ne_m2_s_at` gives the integral to any height exactly."""

    version: int
    layers: tuple[WindLayer, ...]
    altitude_m: np.ndarray = field(init=False, repr=False, compare=False)
    north_mps: np.ndarray = field(init=False, repr=False, compare=False)
    east_mps: np.ndarray = field(init=False, repr=False, compare=False)
    knots_m: np.ndarray = field(init=False, repr=False, compare=False)
    integral_ne_m2_s: np.ndarray = field(init=False, repr=False, compare=False)
    wind_at_knots_ne_mps: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        layers = tuple(self.layers)
        alt = _read_only([l.altitude_m for l in layers])
        north = _read_only([l.wind_north_mps for l in layers])
        east = _read_only([l.wind_east_mps for l in layers])
        # trapezoids between 0 and the layers above it: exact for the piecewise-linear wind
        knots = _read_only(np.concatenate([[0.0], alt[alt > 0.0]]))
        if layers:
            wind = np.stack([np.interp(knots, alt, north), np.interp(knots, alt, east)], axis=-1)
            steps = 0.5 * (wind[1:] + wind[:-1]) * np.diff(knots)[:, None]
            integral = np.concatenate([np.zeros((1, 2)), np.cumsum(steps, axis=0)])
        else:
            wind, integral = np.zeros((1, 2)), np.zeros((1, 2))
        for name, value in (("layers", layers), ("altitude_m", alt), ("north_mps", north), ("east_mps", east),
                            ("knots_m", knots), ("integral_ne_m2_s", _read_only(integral)),
                            ("wind_at_knots_ne_mps", _read_only(wind))):
            object.__setattr__(self, name, value)

    def __reduce__(self):
        return (WindTable, (self.version, self.layers))  # rebuilt (and read-only again) on unpickling

    def wind_ne_mps(self, altitude_m: float) -> tuple[float, float]:
        """Linear interpolation in altitude, held constant beyond the first and last layer."""
        layers = self.layers
        if not layers:
            return (0.0, 0.0)
        if altitude_m <= layers[0].altitude_m:
            return (layers[0].wind_north_mps, layers[0].wind_east_mps)
        for lo, hi in zip(layers, layers[1:]):
            if altitude_m <= hi.altitude_m:
                f = (altitude_m - lo.altitude_m) / (hi.altitude_m - lo.altitude_m)
                return (lo.wind_north_mps + f * (hi.wind_north_mps - lo.wind_north_mps),
                        lo.wind_east_mps + f * (hi.wind_east_mps - lo.wind_east_mps))
        return (layers[-1].wind_north_mps, layers[-1].wind_east_mps)

    def integral_ne_m2_s_at(self, heights_m) -> np.ndarray:
        """``F(h) = int_0^h W(h') dh'`` (m^2/s) for each height (negative heights count as 0),
        both components, shape ``heights.shape + (2,)``; exact for the piecewise-linear table."""
        h = np.maximum(np.asarray(heights_m, dtype=float), 0.0)
        out = np.zeros(h.shape + (2,))
        if not self.layers:
            return out
        knots, alt = self.knots_m, self.altitude_m
        k = np.searchsorted(knots, h, side="right") - 1
        dh = h - knots[k]
        # inside a knot interval the wind is linear, so the integral is quadratic: integrate exactly
        at_knot = self.wind_at_knots_ne_mps[k]
        for axis, column in enumerate((self.north_mps, self.east_mps)):
            out[..., axis] = self.integral_ne_m2_s[k, axis] + 0.5 * (at_knot[..., axis] + np.interp(h, alt, column)) * dh
        return out

    @classmethod
    def from_columns(cls, altitude_m, north_mps, east_mps, version: int = 1) -> "WindTable":
        """A validated table from three columns (offline tools and tests; WindTableError otherwise)."""
        columns = [np.asarray(c, dtype=float).reshape(-1) for c in (altitude_m, north_mps, east_mps)]
        if not columns[0].size == columns[1].size == columns[2].size:
            raise WindTableError("wind table columns must have the same length")
        return make_table(version, [WindLayer(float(a), float(n), float(e)) for a, n, e in zip(*columns)])


NO_TABLE = WindTable(version=0, layers=())


def validate_layers(layers: list[WindLayer] | tuple[WindLayer, ...]) -> None:
    """Raise WindTableError naming the first bad layer; see the module doc for the rules."""
    if not layers:
        raise WindTableError("wind table is empty")
    if len(layers) > MAX_LAYERS:
        raise WindTableError(f"wind table has {len(layers)} layers, the limit is {MAX_LAYERS}")
    previous = None
    for i, layer in enumerate(layers):
        values = (layer.altitude_m, layer.wind_north_mps, layer.wind_east_mps)
        for name, value in zip(CSV_HEADER, values):
            if not math.isfinite(value):
                raise WindTableError(f"layer {i}: {name} is not a finite number ({value!r})", i)
        if not MIN_ALTITUDE_M <= layer.altitude_m <= MAX_ALTITUDE_M:
            raise WindTableError(f"layer {i}: altitude_m {layer.altitude_m} outside [{MIN_ALTITUDE_M}, {MAX_ALTITUDE_M}]", i)
        speed = math.hypot(layer.wind_north_mps, layer.wind_east_mps)
        if speed > MAX_WIND_SPEED_MPS:
            raise WindTableError(f"layer {i}: wind speed {speed:.1f} m/s exceeds {MAX_WIND_SPEED_MPS:.0f} m/s", i)
        if previous is not None:
            if layer.altitude_m == previous:
                raise WindTableError(f"layer {i}: duplicate altitude {layer.altitude_m} m", i)
            if layer.altitude_m < previous:
                raise WindTableError(f"layer {i}: altitude {layer.altitude_m} m is below the previous layer "
                                     f"({previous} m); altitudes must increase", i)
        previous = layer.altitude_m


def check_version(version: int, what: str = "wind table version") -> int:
    """``version`` if it is an integer from 1 to VERSION_MAX, else WindTableError naming it."""
    if isinstance(version, bool) or not isinstance(version, int) or not 1 <= version <= VERSION_MAX:
        raise WindTableError(f"{what} {version!r}: must be an integer from 1 to {VERSION_MAX}")
    return version


def make_table(version: int, layers: list[WindLayer] | tuple[WindLayer, ...]) -> WindTable:
    """A validated table (WindTableError otherwise)."""
    check_version(version)
    validate_layers(layers)
    return WindTable(version=version, layers=tuple(layers))


def parse_csv(path: Path | str) -> list[WindLayer]:
    """Read and validate a wind-table CSV; WindTableError names ``file:line`` of the problem."""
    path = Path(path)
    try:
        rows = csv_rows(path, f"a CSV file (at most {MAX_LAYERS} layers)", MAX_CSV_BYTES, CSV_HEADER)
    except TextFileError as exc:
        raise WindTableError(str(exc)) from None
    layers: list[WindLayer] = []
    lines: list[int] = []
    for line_no, row in rows:
        values = []
        for name, cell in zip(CSV_HEADER, row):
            try:
                values.append(float(cell))
            except ValueError:
                raise WindTableError(f"{path}:{line_no}: {name} {cell.strip()!r} is not a number") from None
        layers.append(WindLayer(*values))
        lines.append(line_no)
    try:
        validate_layers(layers)
    except WindTableError as exc:
        where = f"{path}:{lines[exc.index]}" if exc.index is not None else str(path)
        raise WindTableError(f"{where}: {exc}", exc.index) from None
    return layers
