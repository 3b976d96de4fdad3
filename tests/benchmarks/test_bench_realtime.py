"""Real-time figures of this machine: how late a bare 25 Hz loop wakes up, and the frame
statistics of a real-time flight. Prints; run with -m benchmark -s.

On the development VM a bare loop misses its deadline by up to ~200 ms about once a second
(the vCPU is paused by the host; a C busy loop sees the same gaps), which is why the
zero-overrun real-time check cannot pass there."""

import json
import time

import pytest

from tests.e2e.helpers import gcs, run

LOOP_SECONDS = 20.0
PERIOD_S = 0.04


@pytest.mark.benchmark
def test_bare_loop_wakeup_lateness():
    deadline = time.monotonic()
    late_ms = []
    end = deadline + LOOP_SECONDS
    while deadline < end:
        while (remaining := deadline - time.monotonic()) > 0:
            time.sleep(min(remaining, 0.005))
        late_ms.append((time.monotonic() - deadline) * 1e3)
        deadline += PERIOD_S
    missed = [x for x in late_ms if x > PERIOD_S * 1e3]
    print(f"\nbare 25 Hz loop, {LOOP_SECONDS:.0f} s: {len(late_ms)} wake-ups, {len(missed)} later than one period, "
          f"max {max(late_ms):.1f} ms, p99 {sorted(late_ms)[int(0.99 * len(late_ms))]:.2f} ms")
    assert len(late_ms) >= LOOP_SECONDS / PERIOD_S - 1


@pytest.mark.benchmark
def test_realtime_flight_frame_figures(tmp_path):
    result = run(gcs("launch", "--scenario", "short", "--realtime", "--quiet", "--summary", str(tmp_path / "s.json")),
                 tmp_path, 300)
    assert result.returncode == 0, result.stderr
    frames = json.loads((tmp_path / "s.json").read_text())["frames"]
    print(f"\nreal-time flight: {frames}")
