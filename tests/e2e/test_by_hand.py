"""The processes started by hand as the README says: hub, flight software, ground CLI uploads."""

import sys

from links.can.bus import hub_channel
from tests.e2e.helpers import free_port, gcs, run, start, start_hub, stop

CSV = "altitude_m,wind_north_mps,wind_east_mps\n0,0,0\n3000,0,0\n"


def test_uploads_and_monitor_against_a_flight_software_started_by_hand(tmp_path):
    hub, hub_port = start_hub(tmp_path)
    ground = free_port()
    assert run(gcs("keygen", str(tmp_path / "k.key")), tmp_path).returncode == 0
    fsw = start([sys.executable, "-m", "flightsw.app", "--sensors", f"udpin:127.0.0.1:{free_port()}",
                 "--ground", f"udpin:127.0.0.1:{ground}", "--key", str(tmp_path / "k.key"),
                 "--can-channel", hub_channel(hub_port)], tmp_path, "fsw.log")
    (tmp_path / "w.csv").write_text(CSV)
    target = ["--target", f"udpout:127.0.0.1:{ground}", "--key", str(tmp_path / "k.key")]
    try:
        landing = run(gcs("upload-landing", *target, "--lat", "43.6", "--lon", "1.37", "--alt", "150",
                          "--approach", "270"), tmp_path)
        incomplete = run(gcs("upload-landing", *target, "--lat", "43.6"), tmp_path)
        first = run(gcs("upload-wind", str(tmp_path / "w.csv"), *target), tmp_path)
        second = run(gcs("upload-wind", str(tmp_path / "w.csv"), *target), tmp_path)
        stale = run(gcs("upload-wind", str(tmp_path / "w.csv"), *target, "--version", "1"), tmp_path)
        monitor = run(gcs("monitor", "--target", f"udpout:127.0.0.1:{ground}", "--duration", "3"), tmp_path)
    finally:
        stop(fsw)
        stop(hub)
    assert landing.returncode == 0 and "approach 270 deg accepted" in landing.stdout, landing.stderr
    assert incomplete.returncode == 2 and "missing --lon --alt --approach" in incomplete.stderr
    assert first.returncode == 0 and "wind table v1 (2 layers) accepted" in first.stdout, first.stderr
    assert second.returncode == 0 and "wind table v2" in second.stdout
    assert stale.returncode == 1 and "WIND_TABLE_ERROR_VERSION" in stale.stderr
    assert monitor.returncode == 0 and "wind v2/2" in monitor.stdout, monitor.stdout
    log = (tmp_path / "fsw.log").read_text()
    assert "landing point set, approach 270 deg" in log and "wind table v2 active" in log
