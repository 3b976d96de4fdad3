"""The processes started by hand as the README says: hub, flight software, ground CLI uploads."""

from tests.e2e.helpers import gcs, run, start_fsw_by_hand, stop

CSV = "altitude_m,wind_north_mps,wind_east_mps\n0,0,0\n3000,0,0\n"


def test_uploads_and_monitor_against_a_flight_software_started_by_hand(tmp_path):
    hub, fsw, ground, _ = start_fsw_by_hand(tmp_path)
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
