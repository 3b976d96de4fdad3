"""Left/right line winches: first-order lag, rate limit and stroke saturation (thesis section 3.2).

Positions are fractions of the maximum stroke, [0, 1] (see links.deflection). Each winch
follows its (saturated) command through a first-order lag of time constant
``time_constant_s`` and never faster than ``rate_limit_per_s`` strokes per second:
``move = clip((goal - pos) (1 - exp(-dt / T)), -rate dt, +rate dt)`` per step (the exact
discretisation of the lag over ``dt``, then the rate limit). ``time_constant_s = 0`` gives the
pure rate limiter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from links.deflection import LineDeflection, saturate


@dataclass(frozen=True, slots=True)
class WinchParams:
    rate_limit_per_s: float = 0.5
    """Maximum line speed, full strokes per second (2 s from neutral to full pull)."""
    time_constant_s: float = 0.2
    """First-order lag of the winch servo (s): an engineering figure for a large brake winch."""

    def __post_init__(self) -> None:
        if not (np.isfinite(self.rate_limit_per_s) and self.rate_limit_per_s > 0):
            raise ValueError(f"winch rate_limit_per_s must be positive, got {self.rate_limit_per_s!r}")
        if not (np.isfinite(self.time_constant_s) and self.time_constant_s >= 0):
            raise ValueError(f"winch time_constant_s must be >= 0, got {self.time_constant_s!r}")


class WinchPair:
    """The two winches; ``step`` moves them towards the commanded lines for ``dt_s`` seconds."""

    def __init__(self, params: WinchParams | None = None, initial: LineDeflection | None = None) -> None:
        self.params = params if params is not None else WinchParams()
        self.position = initial if initial is not None else LineDeflection(0.0, 0.0)

    def step(self, command: LineDeflection, dt_s: float) -> LineDeflection:
        target = saturate(command)
        max_move = self.params.rate_limit_per_s * dt_s
        tau = self.params.time_constant_s
        fraction = 1.0 if tau == 0.0 else -math.expm1(-dt_s / tau)

        def move(current: float, goal: float) -> float:
            return current + min(max((goal - current) * fraction, -max_move), max_move)

        self.position = LineDeflection(move(self.position.left, target.left), move(self.position.right, target.right))
        return self.position
