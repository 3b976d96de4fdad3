"""Left/right line winches: rate limit and stroke saturation (thesis section 3.2).

Positions are fractions of the maximum stroke, [0, 1] (see links.deflection). The winch
follows its command at no more than ``rate_limit_per_s`` strokes per second.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from links.deflection import LineDeflection, saturate


@dataclass(frozen=True, slots=True)
class WinchParams:
    rate_limit_per_s: float = 0.5
    """Maximum line speed, full strokes per second (2 s from neutral to full pull)."""

    def __post_init__(self) -> None:
        if not (np.isfinite(self.rate_limit_per_s) and self.rate_limit_per_s > 0):
            raise ValueError(f"winch rate_limit_per_s must be positive, got {self.rate_limit_per_s!r}")


class WinchPair:
    """The two winches; ``step`` moves them towards the commanded lines for ``dt_s`` seconds."""

    def __init__(self, params: WinchParams | None = None, initial: LineDeflection | None = None) -> None:
        self.params = params if params is not None else WinchParams()
        self.position = initial if initial is not None else LineDeflection(0.0, 0.0)

    def step(self, command: LineDeflection, dt_s: float) -> LineDeflection:
        target = saturate(command)
        max_move = self.params.rate_limit_per_s * dt_s

        def move(current: float, goal: float) -> float:
            return current + float(np.clip(goal - current, -max_move, max_move))

        self.position = LineDeflection(move(self.position.left, target.left), move(self.position.right, target.right))
        return self.position
