"""No-fly zones over the real links: the fence protocol against a flight software started by
hand (signed uploads accepted, unsigned and invalid ones refused with the old fence kept), and
the no_fly_zone scenario flown lockstep through ``parafoil-gcs launch``, its plans read back
from the real rerun recording."""

import json

import numpy as np
import pytest
from rerun.chunk import RrdReader

from flightsw.guidance.problem import PolygonZone
from flightsw.guidance.zones import crosses_any_zone
from links import scenario as scenario_mod
from links.fence import fence_from_ne, fence_items
from links.mavlink.connection import COMPID_FSW, SYSID_GCS, SYSID_VEHICLE, open_link, read_key
from links.mavlink.transfer import FenceKind, UploadError, upload
from links.messages import LandingPoint
from tests.e2e.helpers import gcs, project_processes, run, start_fsw_by_hand, stop

# a triangle around the landing point (43.6, 1.37), about 300 m across
FENCE_CSV = "zone,lat_deg,lon_deg\nfield,43.5985,1.3680\nfield,43.5985,1.3720\nfield,43.6020,1.3700\n"


def test_fence_uploads_to_a_flight_software_started_by_hand(tmp_path):
    hub, fsw, ground, _ = start_fsw_by_hand(tmp_path)
    (tmp_path / "fence.csv").write_text(FENCE_CSV)
    (tmp_path / "bad.csv").write_text(FENCE_CSV + "field,43.6,north\n")
    target = ["--target", f"udpout:127.0.0.1:{ground}"]
    key = ["--key", str(tmp_path / "k.key")]
    try:
        landing = run(gcs("upload-landing", *target, *key, "--lat", "43.6", "--lon", "1.37", "--alt", "150",
                          "--approach", "0"), tmp_path)
        signed = run(gcs("upload-fence", str(tmp_path / "fence.csv"), *target, *key), tmp_path)
        unsigned_clear = run(gcs("upload-fence", "--clear", *target), tmp_path)
        bad_file = run(gcs("upload-fence", str(tmp_path / "bad.csv"), *target, *key), tmp_path)
        neither = run(gcs("upload-fence", *target, *key), tmp_path)
        # bypass the CLI's own check: the vehicle must refuse a bow-tie by itself, and keep its fence
        conn = open_link(f"udpout:127.0.0.1:{ground}", SYSID_GCS, 191)
        conn.setup_signing(read_key(tmp_path / "k.key"), sign_outgoing=True)
        square = fence_items(fence_from_ne([((500, 0), (500, 100), (600, 100), (600, 0))],
                                           LandingPoint(43.6, 1.37, 150.0, 0.0)))
        try:
            upload(conn, FenceKind(), (SYSID_VEHICLE, COMPID_FSW), 0, [square[0], square[2], square[1], square[3]])
            bow_tie = "accepted"
        except UploadError as exc:
            bow_tie = str(exc)
        finally:
            conn.close()
        status_log = (tmp_path / "fsw.log").read_text()
        signed_clear = run(gcs("upload-fence", "--clear", *target, *key), tmp_path)
    finally:
        stop(fsw)
        stop(hub)
    assert landing.returncode == 0, landing.stderr
    assert signed.returncode == 0 and "fence of 1 no-fly zones (3 vertices) accepted" in signed.stdout, signed.stderr
    assert unsigned_clear.returncode == 1 and "refused unsigned MISSION_COUNT" in unsigned_clear.stderr
    assert bad_file.returncode == 2 and f"{tmp_path / 'bad.csv'}:5: lon_deg 'north'" in bad_file.stderr
    assert neither.returncode == 2 and "give one of FILE, --scenario or --clear" in neither.stderr
    assert "MAV_MISSION_INVALID" in bow_tie and "not a simple polygon" in bow_tie, bow_tie
    assert signed_clear.returncode == 0 and "fence clearing accepted" in signed_clear.stdout
    # one fence set, never cleared by the unsigned upload nor replaced by the refused one
    assert status_log.count("fence set, 1 no-fly zones") == 1 and "fence cleared" not in status_log
    assert "landing point inside no-fly zone 0" in status_log
    assert "fence cleared" in (tmp_path / "fsw.log").read_text()


def _recorded_paths(rrd):
    """(sim time s, label, (K, 3) NED points) of every path in force the flight software drew,
    and the true flown path (its last, longest strip)."""
    paths, truth = [], None
    for chunk in RrdReader(rrd).stream().to_chunks():
        entity = str(chunk.entity_path)
        if entity not in ("/fsw/guidance/planned_path", "/truth/path"):
            continue
        batch = chunk.to_record_batch()
        times = batch.column("sim_time").cast("int64").to_numpy() * 1e-9
        strips = batch.column("LineStrips3D:strips").to_pylist()
        if entity == "/truth/path":
            truth = np.array(strips[int(np.argmax(times))][0])
            continue
        labels = batch.column("LineStrips3D:labels").to_pylist()
        paths += [(t, label[0], np.array(strip[0])) for t, label, strip in zip(times, labels, strips)]
    return paths, truth


@pytest.mark.slow  # 24 s; in the default run, the same flight's plans and track against the zone in process
#                   (tests/flightsw/test_no_fly_zone_flight.py) and launched with MAVProxy's fence (test_mavproxy)
def test_the_no_fly_zone_flight_over_the_hil_stack(tmp_path):
    result = run(gcs("launch", "--scenario", "no_fly_zone", "--summary", str(tmp_path / "summary.json"),
                     "--rrd", str(tmp_path / "flight.rrd"), "--quiet"), tmp_path)
    assert result.returncode == 0, result.stderr
    assert project_processes() == []
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert "fence" in summary["uploads_ms"] and summary["touchdown"]["miss_m"] < 150.0
    zone = PolygonZone(scenario_mod.load("no_fly_zone").no_fly_zones_ne_m[0])   # the uplinked outline
    paths, truth = _recorded_paths(tmp_path / "flight.rrd")
    plans = [(t, label, p) for t, label, p in paths if label.split(" ")[0] in ("optimal", "suboptimal")]
    assert len(plans) > 100  # the plan in force, drawn at every guidance cycle from TERGUID to the flare
    assert any(label == "simple law" for _, label, _ in paths)  # HOMING's, before the first plan
    crossing = [(t, label) for t, label, p in paths if crosses_any_zone(p[:, 0], p[:, 1], [zone])]
    assert crossing == []  # no path in force, the simple law's included
    assert truth is not None and len(truth) > 200
    assert not crosses_any_zone(truth[:, 0], truth[:, 1], [zone])
    # the Point-to-Target backup ignores the zones: it may take over only in the last seconds,
    # for the plan lost over the flare
    backup_s = [t for t, label, _ in paths if label == "backup"]
    assert all(t >= summary["touchdown"]["t_s"] - 10.0 for t in backup_s), (backup_s, summary["touchdown"]["t_s"])
