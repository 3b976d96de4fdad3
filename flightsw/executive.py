"""The executive: a fixed-rate frame scheduler with a task table, budgets and timing.

Like ArduPilot's scheduler table, every task's rate divider and time budget is declared
in one place (flightsw/pgnc.py: TASK_TABLE). Each frame runs the due tasks in order and
records per-task and whole-frame execution times; a task over its budget and a frame over
the frame budget are counted as overruns, never hidden.

Two clocks drive frames:
- lockstep: the caller runs a frame when the simulator's sensor sample for it arrives;
  the frame time is the sample time;
- real time (:class:`RealTimeClock`): monotonic deadlines advance by a fixed period
  (``next += period``, never ``next = now + period``), so lateness does not accumulate.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

HISTOGRAM_BIN_MS = 0.005
"""Width of the frame-time histogram bins (ms): percentiles are exact to this."""
HISTOGRAM_TOP_MS = 200.0
"""Frame times above this fall in the last bin (the maximum is kept exactly)."""


@dataclass(frozen=True, slots=True)
class TaskSpec:
    name: str
    divider: int
    """Run on frames where ``frame_index % divider == offset``."""
    budget_ms: float
    offset: int = 0


@dataclass
class TaskStats:
    runs: int = 0
    overruns: int = 0
    total_ms: float = 0.0
    max_ms: float = 0.0


@dataclass(frozen=True, slots=True)
class FrameStats:
    count: int
    overruns: int
    p50_ms: float
    p99_ms: float
    max_ms: float

    def as_dict(self) -> dict[str, float]:
        return {"count": self.count, "overruns": self.overruns, "p50_ms": round(self.p50_ms, 4),
                "p99_ms": round(self.p99_ms, 4), "max_ms": round(self.max_ms, 4)}


@dataclass
class Executive:
    """Runs the task table frame by frame and keeps the timing books."""

    tasks: tuple[TaskSpec, ...]
    functions: dict[str, Callable[[], None]]
    frame_budget_ms: float
    task_stats: dict[str, TaskStats] = field(default_factory=dict)
    frame_count: int = 0
    overruns: int = 0
    _histogram: np.ndarray = field(default_factory=lambda: np.zeros(int(HISTOGRAM_TOP_MS / HISTOGRAM_BIN_MS) + 1,
                                                                    dtype=np.int64))
    _max_ms: float = 0.0

    def __post_init__(self) -> None:
        missing = [t.name for t in self.tasks if t.name not in self.functions]
        if missing:
            raise ValueError(f"task table names tasks without a function: {missing}")
        self.task_stats = {t.name: TaskStats() for t in self.tasks}

    def run_frame(self, frame_index: int, clock: Callable[[], float] = time.perf_counter) -> float:
        """Run the tasks due on ``frame_index``; returns the frame's execution time (ms)."""
        frame_start = clock()
        for task in self.tasks:
            if frame_index % task.divider != task.offset:
                continue
            start = clock()
            self.functions[task.name]()
            elapsed_ms = (clock() - start) * 1e3
            stats = self.task_stats[task.name]
            stats.runs += 1
            stats.total_ms += elapsed_ms
            stats.max_ms = max(stats.max_ms, elapsed_ms)
            if elapsed_ms > task.budget_ms:
                stats.overruns += 1
        return (clock() - frame_start) * 1e3

    def record_frame(self, elapsed_ms: float, late: bool = False) -> None:
        """Book a whole frame (cores plus I/O); over budget or late counts as an overrun."""
        self._histogram[min(int(elapsed_ms / HISTOGRAM_BIN_MS), self._histogram.size - 1)] += 1
        self.frame_count += 1
        self._max_ms = max(self._max_ms, elapsed_ms)
        if late or elapsed_ms > self.frame_budget_ms:
            self.overruns += 1

    def stats(self) -> FrameStats:
        """Whole-flight frame statistics from the histogram: cheap enough for every telemetry frame."""
        if self.frame_count == 0:
            return FrameStats(0, 0, 0.0, 0.0, 0.0)
        cumulative = np.cumsum(self._histogram)
        p50, p99 = ((np.searchsorted(cumulative, q * self.frame_count) + 1) * HISTOGRAM_BIN_MS for q in (0.5, 0.99))
        return FrameStats(self.frame_count, self.overruns, min(float(p50), self._max_ms), min(float(p99), self._max_ms),
                          self._max_ms)


class RealTimeClock:
    """Monotonic frame deadlines: frame k starts at ``t0 + k * period``."""

    def __init__(self, period_s: float, now: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self.period_s = period_s
        self._now = now
        self._sleep = sleep
        self.t0 = now()
        self.next_deadline = self.t0
        self.frame_index = 0

    def wait_next(self, idle: Callable[[float], None] | None = None) -> tuple[int, float]:
        """Block until the next frame's start; returns (frame index, lateness in s).

        ``idle(timeout_s)`` is called while waiting (the app polls its links there); it
        must return within the timeout.
        """
        while True:
            remaining = self.next_deadline - self._now()
            if remaining <= 0:
                break
            if idle is not None:
                idle(min(remaining, 0.005))
            else:
                self._sleep(remaining)
        index = self.frame_index
        lateness = self._now() - self.next_deadline
        self.frame_index += 1
        self.next_deadline += self.period_s
        return index, lateness

    def deadline_of(self, frame_index: int) -> float:
        """End of frame ``frame_index`` (monotonic s): its output must be out by then."""
        return self.t0 + (frame_index + 1) * self.period_s
