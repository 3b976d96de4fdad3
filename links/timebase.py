"""The house's time base: the PGNC frame rate and the lockstep frame rule, declared once.

Both processes (flight software and simulator), the in-process flight and the tools use these,
so a frame means the same everywhere. Frame ``k`` covers ``[k T, (k + 1) T)`` with
``T = FRAME_PERIOD_S``; in lockstep the simulator's sensor samples for frame ``k`` carry the
time ``k T`` and the flight software answers with a line command tagged ``k`` (the tag rule:
:func:`frame_index` of the sample time, modulo the CAN field's range in ``links/can/codec.py``).
"""

from __future__ import annotations

FRAME_HZ = 25.0
"""PGNC frame rate (Hz): the thesis' 25 Hz frame (section 2.3)."""
FRAME_PERIOD_S = 1.0 / FRAME_HZ
"""One frame (s)."""


def frame_index(t_s: float) -> int:
    """Index of the frame whose sample time is ``t_s`` (s): ``round(t / T)``, the lockstep tag."""
    return int(round(t_s / FRAME_PERIOD_S))


def frame_time_s(k: int) -> float:
    """Sample time of frame ``k`` (s): ``k T``."""
    return k * FRAME_PERIOD_S


def frames_in(duration_s: float) -> int:
    """Whole frames in ``duration_s`` (s), rounded to the nearest."""
    return int(round(duration_s / FRAME_PERIOD_S))
