"""Real-time figures of this machine: how late a bare 25 Hz loop wakes up, the frame and task
books of a real-time flight, and what the guidance worker thread's share of the GIL costs the
frame. Prints; run with ``python -m pytest tests/benchmarks/test_bench_realtime.py -m benchmark -s``.

Read a real-time flight's ``late_start`` beside the bare loop's lateness measured in the same
run: a frame that starts late because the host did not run the process is not our code's
time; ``over_budget`` is."""

import json
import time

import numpy as np
import pytest

from flightsw.executive import InlineRunner, ThreadRunner
from links.scenario import load
from simulator.campaign.inprocess import InProcessFlight
from tests.e2e.helpers import gcs, run

LOOP_SECONDS = 20.0
PERIOD_S = 0.04


def bare_loop_lateness_ms(seconds: float) -> np.ndarray:
    deadline = time.monotonic()
    late_ms = []
    end = deadline + seconds
    while deadline < end:
        while (remaining := deadline - time.monotonic()) > 0:
            time.sleep(min(remaining, 0.005))
        late_ms.append((time.monotonic() - deadline) * 1e3)
        deadline += PERIOD_S
    return np.array(late_ms)


@pytest.mark.benchmark
def test_bare_loop_wakeup_lateness():
    late_ms = bare_loop_lateness_ms(LOOP_SECONDS)
    print(f"\nbare 25 Hz loop, {LOOP_SECONDS:.0f} s: {late_ms.size} wake-ups, "
          f"{int(np.sum(late_ms > PERIOD_S * 1e3))} later than one period, "
          f"p99 {np.percentile(late_ms, 99):.2f} ms, max {late_ms.max():.1f} ms")
    assert late_ms.size >= LOOP_SECONDS / PERIOD_S - 1


@pytest.mark.benchmark
@pytest.mark.timeout(900)  # the default flight takes 5.5 minutes in real time
@pytest.mark.parametrize("scenario", ["short", "default"])
def test_realtime_flight_frame_and_task_figures(tmp_path, scenario):
    result = run(gcs("launch", "--scenario", scenario, "--realtime", "--quiet", "--summary", str(tmp_path / "s.json")),
                 tmp_path, 900)
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "s.json").read_text())
    print(f"\nreal-time {scenario} flight: frames {summary['frames']}")
    for name, t in summary["tasks"].items():
        print(f"  {name}: runs {t['runs']}, p50 {t['p50_ms']} / p99 {t['p99_ms']} / max {t['max_ms']} ms, "
              f"over budget {t['over_budget']}, slot misses {t['slot_misses']}, faults {t['faults']}")
    assert summary["frames"]["count"] > 0


def frame_times_ms(flight: InProcessFlight) -> np.ndarray:
    """Per-frame execution time of the frame thread's work (Pgnc.step), guidance slots excluded."""
    times, step = [], flight.pgnc.step

    def timed(k, inputs):
        start = time.perf_counter()
        out = step(k, inputs)
        if k % flight.config.guidance_divider:
            times.append((time.perf_counter() - start) * 1e3)
        return out

    flight.pgnc.step = timed
    flight.run()
    return np.array(times)


@pytest.mark.benchmark
def test_what_the_guidance_thread_costs_the_frame():
    """The same flight with PGUI inline (run inside its slot frame) and on the worker thread
    (beside the frame, sharing the GIL); the frames compared are the ones without a slot, so the
    difference is the frame thread waiting for the GIL while the worker computes."""
    inline = InProcessFlight(load("default"))
    inline_ms = frame_times_ms(inline)
    threaded = InProcessFlight(load("default"))
    threaded.pgnc.executive.runner = ThreadRunner("pgui")
    import sys
    sys.setswitchinterval(0.0005)  # as the onboard process sets it (flightsw/app.py)
    try:
        threaded_ms = frame_times_ms(threaded)
    finally:
        threaded.pgnc.executive.runner.close()
        sys.setswitchinterval(0.005)
    assert isinstance(inline.pgnc.executive.runner, InlineRunner)
    for name, ms in (("inline", inline_ms), ("worker thread", threaded_ms)):
        print(f"\nframes without a guidance slot, PGUI {name}: p50 {np.percentile(ms, 50):.3f} "
              f"p99 {np.percentile(ms, 99):.3f} max {ms.max():.2f} ms over {ms.size} frames")
    assert inline_ms.size == threaded_ms.size > 1000
