"""Line deflections: the contract between the flight software's mixer and the winches.

Thesis section 3.2 and eq. (32). Both the flight software (mixer, after PCON) and the
simulator (winch model) use these functions, so the two sides cannot disagree on signs.

Conventions (all deflections non-dimensional, fraction of the maximum line stroke):
- ``left``, ``right`` in [0, 1]: 0 is no pull, 1 is the maximum stroke ``(delta_s)_max``.
- symmetric deflection ``delta_s = min(left, right)`` in [0, 1] (eq. 32, ``delta_s_bar``).
- asymmetric deflection ``delta_a = right - left`` in [-1, 1] (eq. 32, ``delta_a_bar``).
  Positive ``delta_a`` (right line pulled more) turns the vehicle right: positive heading
  rate in NED.
"""

from __future__ import annotations

from dataclasses import dataclass

import math

LINE_MIN = 0.0
LINE_MAX = 1.0


@dataclass(frozen=True, slots=True)
class LineDeflection:
    """Left and right line deflection, fraction of maximum stroke, each in [0, 1]."""

    left: float
    right: float


@dataclass(frozen=True, slots=True)
class SymAsym:
    """Symmetric ``delta_s`` in [0, 1] and asymmetric ``delta_a`` in [-1, 1] (eq. 32)."""

    delta_s: float
    delta_a: float


def to_sym_asym(lines: LineDeflection) -> SymAsym:
    """Left/right to symmetric/asymmetric: ``delta_s = min(l, r)``, ``delta_a = r - l``."""
    return SymAsym(delta_s=min(lines.left, lines.right), delta_a=lines.right - lines.left)


def to_lines(command: SymAsym) -> LineDeflection:
    """Symmetric/asymmetric to left/right, saturated to the stroke range.

    ``left = delta_s + max(-delta_a, 0)``, ``right = delta_s + max(delta_a, 0)``. When
    ``delta_s + |delta_a|`` exceeds the stroke, the asymmetric (steering) part keeps
    priority and the symmetric part is reduced: steering authority is what lands the
    vehicle. NaN is refused: a mixer must never forward a NaN to a winch.
    """
    if not (math.isfinite(command.delta_s) and math.isfinite(command.delta_a)):
        raise ValueError(f"non-finite deflection command {command!r}")
    delta_a = _clip(float(command.delta_a), -LINE_MAX, LINE_MAX)
    delta_s = _clip(float(command.delta_s), LINE_MIN, LINE_MAX - abs(delta_a))
    return LineDeflection(left=delta_s + max(-delta_a, 0.0), right=delta_s + max(delta_a, 0.0))


def saturate(lines: LineDeflection) -> LineDeflection:
    """Clip each line to [0, 1]; NaN becomes neutral (0) so a winch never receives it."""

    def clip(x: float) -> float:
        return _clip(float(x), LINE_MIN, LINE_MAX) if math.isfinite(x) else LINE_MIN

    return LineDeflection(left=clip(lines.left), right=clip(lines.right))


def _clip(x: float, lo: float, hi: float) -> float:
    """``x`` limited to [lo, hi] (scalars; numpy's clip costs microseconds per call)."""
    return lo if x < lo else hi if x > hi else x


NEUTRAL = LineDeflection(left=0.0, right=0.0)
