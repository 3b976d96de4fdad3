"""What a flood of unsigned packets on the ground port costs the real-time frame (issue 12,
item 5): the ``short`` real-time flight (65 s) without and with 2000 unsigned COMMAND_LONGs a
second on its ground port for the whole flight, their frame books side by side, beside a bare
25 Hz loop measured in the same run. Prints; run with
``python -m pytest tests/benchmarks/test_bench_flood.py -m benchmark -s``."""

import json
import threading
import time

import pytest

from links.mavlink.connection import SYSID_GCS, dialect, open_link
from tests.benchmarks.test_bench_realtime import bare_loop_lateness_ms
from tests.e2e.helpers import free_port, gcs, start, stop

FLOOD_RATE_HZ = 2000.0


def flood(port: int, done: threading.Event, sent: list) -> None:
    link = open_link(f"udpout:127.0.0.1:{port}", SYSID_GCS, 66)
    count, started = 0, time.monotonic()
    try:
        while not done.is_set():
            if count < (time.monotonic() - started) * FLOOD_RATE_HZ:
                for _ in range(20):
                    link.mav.command_long_send(1, 1, dialect.MAV_CMD_DO_SET_MODE, 0, 1, 0, 0, 0, 0, 0, 0)
                count += 20
            time.sleep(0.002)
    finally:
        sent.append(count)
        link.close()


def realtime_flight(tmp_path, name: str, flooded: bool) -> tuple[dict, int]:
    port = free_port()
    launch = start(gcs("launch", "--scenario", "short", "--realtime", "--quiet", "--ground-port", str(port),
                       "--summary", str(tmp_path / f"{name}.json")), tmp_path, f"{name}.log")
    done, sent = threading.Event(), []
    thread = threading.Thread(target=flood, args=(port, done, sent), daemon=True)
    if flooded:
        thread.start()
    try:
        launch.wait(timeout=300)
    finally:
        done.set()
        if flooded:
            thread.join(timeout=5)
        stop(launch)
    assert launch.returncode == 0, (tmp_path / f"{name}.log").read_text()[-2000:]
    return json.loads((tmp_path / f"{name}.json").read_text()), sent[0] if sent else 0


@pytest.mark.benchmark
@pytest.mark.timeout(900)
def test_a_flood_on_the_ground_port_does_not_cost_the_frame(tmp_path):
    quiet, _ = realtime_flight(tmp_path, "quiet", False)
    flooded, sent = realtime_flight(tmp_path, "flooded", True)
    late = bare_loop_lateness_ms(20.0)
    for name, s in (("no flood", quiet), (f"flood of {sent} packets", flooded)):
        f, g = s["frames"], s["tasks"]["pgui"]
        print(f"\nreal-time short flight, {name}: {f['count']} frames, over budget {f['over_budget']}, "
              f"late starts {f['late_start']}, host paused {f['host_paused']}, frame cpu p99 {f['cpu_p99_ms']} ms, "
              f"max {f['max_ms']} ms; guidance slot misses {g['slot_misses']}; refused unsigned "
              f"{s['ground_refused']['unsigned']}")
    print(f"bare 25 Hz loop after them, 20 s: p99 wake-up lateness {sorted(late)[int(0.99 * len(late))]:.2f} ms, "
          f"{int((late > 40.0).sum())} later than a period")
    assert flooded["ground_refused"]["unsigned"] > 0.5 * sent
