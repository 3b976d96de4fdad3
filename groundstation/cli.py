"""parafoil-gcs: the operator's command line.

    parafoil-gcs launch [--scenario NAME|FILE] [--realtime] [--rrd FILE] [--summary FILE]
                        [--sim-campaign DIR --sim-shot K]
    parafoil-gcs upload-wind FILE --target URL --key FILE [--version N]
    parafoil-gcs upload-landing --target URL --key FILE (--scenario NAME | --lat --lon --alt --approach)
    parafoil-gcs upload-fence (FILE | --scenario NAME | --clear) --target URL --key FILE
    parafoil-gcs monitor --target URL [--duration S]
    parafoil-gcs keygen FILE [--force] [--passphrase TEXT|-]
    parafoil-gcs rotate-key --target URL --key FILE --new-key FILE
    parafoil-gcs inject-failure --target URL --key FILE --unit gps|radalt|baro --type ok|off|stuck

Every command answers ``--help``. Errors are one line on stderr, exit code 2 for bad
input, 1 for a failed operation, 0 for success.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from links.mavlink.connection import (COMPID_GCS_MONITOR, COMPID_GCS_UPLOADER, COMPID_FSW, SYSID_GCS, SYSID_VEHICLE,
                                      LinkError, StatusTexts, dialect, generate_key, open_link, passphrase_key, read_key,
                                      sign_ground_session,
                                      signing_timestamp, write_key)
from links import scenario as scenario_mod
from links.fence import NO_FENCE, FenceError, fence_items
from links.fence import parse_csv as parse_fence_csv
from links.mavlink.transfer import FenceKind, MissionKind, UploadError, WindTableKind, upload
from links.messages import LandingPoint
from links.process import int_at_least
from links.wind_table import VERSION_MAX, WindTableError, check_version, parse_csv

STATUS_WAIT_S = 5.0
ROTATE_ATTEMPTS = 5
ROTATE_WAIT_S = 1.5
"""rotate-key: SETUP_SIGNING is sent up to ROTATE_ATTEMPTS times, each followed by this long
(s) of listening for a packet signed with the new key (the vehicle's heartbeats are 1 Hz)."""
"""How long a command waits for the vehicle's status before it says none came (s)."""
COMMAND_ATTEMPTS = 5
COMMAND_WAIT_S = 1.0
"""A COMMAND_LONG is sent up to COMMAND_ATTEMPTS times (``confirmation`` counting the
re-sends, as the MAVLink command protocol has it), each followed by this long (s) of waiting
for its COMMAND_ACK."""
FAILURE_UNITS = {"gps": dialect.FAILURE_UNIT_SENSOR_GPS, "radalt": dialect.FAILURE_UNIT_SENSOR_DISTANCE_SENSOR,
                 "baro": dialect.FAILURE_UNIT_SENSOR_BARO}
FAILURE_TYPES = {"ok": dialect.FAILURE_TYPE_OK, "off": dialect.FAILURE_TYPE_OFF, "stuck": dialect.FAILURE_TYPE_STUCK}


def _version_arg(text: str) -> int:
    """argparse type of ``--version``: an integer from 1 to VERSION_MAX (a uint32 on the link)."""
    try:
        return check_version(int(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: must be an integer from 1 to {VERSION_MAX}") from None


def _seed_arg(text: str) -> int:
    """argparse type of ``--seed``: an integer from 0 to SEED_MAX (the simulator's rule, checked here)."""
    try:
        return scenario_mod.check_seed(int(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: must be an integer from 0 to {scenario_mod.SEED_MAX}") from None


def _ground_link(target: str, key_path: str | None, component: int):
    conn = open_link(target, SYSID_GCS, component)
    if key_path:
        sign_ground_session(conn, read_key(Path(key_path)))
    conn.mav.heartbeat_send(dialect.MAV_TYPE_GCS, dialect.MAV_AUTOPILOT_INVALID, 0, 0, dialect.MAV_STATE_ACTIVE)
    return conn


def _upload(conn, kind, version: int, items: list):
    """Upload to the flight software, echoing what the vehicle says (UploadError on refusal)."""
    return upload(conn, kind, (SYSID_VEHICLE, COMPID_FSW), version, items,
                  on_text=lambda text: print(f"vehicle: {text}", file=sys.stderr))


def wait_status(conn, timeout_s: float):
    """The vehicle's next PARAFOIL_STATUS, or None (heartbeats are sent to stay known)."""
    deadline = time.monotonic() + timeout_s
    last_hb = 0.0
    while time.monotonic() < deadline:
        if time.monotonic() - last_hb > 0.5:
            conn.mav.heartbeat_send(dialect.MAV_TYPE_GCS, dialect.MAV_AUTOPILOT_INVALID, 0, 0, dialect.MAV_STATE_ACTIVE)
            last_hb = time.monotonic()
        msg = conn.recv_match(type="PARAFOIL_STATUS", blocking=True, timeout=0.1)
        if msg is not None:
            return msg
    return None


def cmd_upload_wind(args: argparse.Namespace) -> int:
    try:
        layers = parse_csv(args.file)
    except WindTableError as exc:
        print(f"parafoil-gcs upload-wind: refused: {exc}", file=sys.stderr)
        return 2
    try:
        conn = _ground_link(args.target, args.key, COMPID_GCS_UPLOADER)
    except LinkError as exc:
        print(f"parafoil-gcs upload-wind: {exc}", file=sys.stderr)
        return 2
    try:
        version = args.version
        if version is None:
            status = wait_status(conn, STATUS_WAIT_S)
            if status is None:
                print(f"parafoil-gcs upload-wind: no status from the vehicle at {args.target} within "
                      f"{STATUS_WAIT_S:.0f} s (wrong target, or a wrong key?); give --version to upload blind",
                      file=sys.stderr)
                return 1
            version = status.wind_table_version + 1
            if version > VERSION_MAX:
                print(f"parafoil-gcs upload-wind: the vehicle's active table is v{status.wind_table_version}, "
                      f"the last version there is ({VERSION_MAX}); no newer table can be uploaded", file=sys.stderr)
                return 1
        result = _upload(conn, WindTableKind(), version, layers)
    except UploadError as exc:
        print(f"parafoil-gcs upload-wind: {exc}", file=sys.stderr)
        return 1
    finally:
        conn.close()
    print(f"wind table v{version} ({len(layers)} layers) accepted in {result.round_trip_s * 1e3:.1f} ms"
          f" ({result.retries} retries)")
    return 0


def cmd_upload_landing(args: argparse.Namespace) -> int:
    try:
        if args.scenario:
            landing_point = scenario_mod.load(args.scenario).landing_point
        else:
            missing = [f"--{k}" for k in ("lat", "lon", "alt", "approach") if getattr(args, k) is None]
            if missing:
                raise ValueError(f"give --scenario, or all of --lat --lon --alt --approach (missing {' '.join(missing)})")
            landing_point = LandingPoint(args.lat, args.lon, args.alt, args.approach % 360.0)
        conn = _ground_link(args.target, args.key, COMPID_GCS_UPLOADER)
    except (scenario_mod.ScenarioError, ValueError, LinkError) as exc:
        print(f"parafoil-gcs upload-landing: {exc}", file=sys.stderr)
        return 2
    try:
        result = _upload(conn, MissionKind(), 0, [landing_point])
    except UploadError as exc:
        print(f"parafoil-gcs upload-landing: {exc}", file=sys.stderr)
        return 1
    finally:
        conn.close()
    print(f"landing point {landing_point.lat_deg:.6f}, {landing_point.lon_deg:.6f}, {landing_point.alt_m:.1f} m,"
          f" approach {landing_point.approach_heading_deg:.0f} deg accepted in {result.round_trip_s * 1e3:.1f} ms")
    return 0


def cmd_upload_fence(args: argparse.Namespace) -> int:
    sources = [name for name, given in (("FILE", args.file), ("--scenario", args.scenario), ("--clear", args.clear))
               if given]
    try:
        if len(sources) != 1:
            raise ValueError("give one of FILE, --scenario or --clear" + (f" (got {' and '.join(sources)})" if sources else ""))
        if args.clear:
            fence = NO_FENCE
        elif args.scenario:
            scn = scenario_mod.load(args.scenario)
            fence = scn.fence
            if not fence.polygons:
                raise ValueError(f"scenario {scn.name!r} has no [[no_fly_zone]]; use --clear to remove the fence")
        else:
            fence = parse_fence_csv(args.file)
        conn = _ground_link(args.target, args.key, COMPID_GCS_UPLOADER)
    except (scenario_mod.ScenarioError, FenceError, ValueError, LinkError) as exc:
        print(f"parafoil-gcs upload-fence: {exc}", file=sys.stderr)
        return 2
    items = fence_items(fence)
    try:
        result = _upload(conn, FenceKind(), 0, items)
    except UploadError as exc:
        print(f"parafoil-gcs upload-fence: {exc}", file=sys.stderr)
        return 1
    finally:
        conn.close()
    what = f"fence of {len(fence.polygons)} no-fly zones ({len(items)} vertices)" if fence.polygons else "fence clearing"
    print(f"{what} accepted in {result.round_trip_s * 1e3:.1f} ms ({result.retries} retries)")
    return 0


def cmd_monitor(args: argparse.Namespace) -> int:
    try:
        conn = _ground_link(args.target, args.key, COMPID_GCS_MONITOR)
    except LinkError as exc:
        print(f"parafoil-gcs monitor: {exc}", file=sys.stderr)
        return 2
    started = time.monotonic()
    end = started + args.duration if args.duration else float("inf")
    last_hb, pos, seen, heard, told = 0.0, None, False, False, False
    texts = StatusTexts()
    try:
        while time.monotonic() < end:
            if not heard and not told and time.monotonic() - started > STATUS_WAIT_S:
                told = True  # without --duration the monitor goes on waiting; say why it is quiet
                print(f"parafoil-gcs monitor: no vehicle heard at {args.target} yet (is the flight software "
                      "running, and is this its ground port?); still listening", file=sys.stderr, flush=True)
            if time.monotonic() - last_hb > 1.0:
                conn.mav.heartbeat_send(dialect.MAV_TYPE_GCS, dialect.MAV_AUTOPILOT_INVALID, 0, 0,
                                        dialect.MAV_STATE_ACTIVE)
                last_hb = time.monotonic()
            msg = conn.recv_match(blocking=True, timeout=0.2)
            if msg is None:
                continue
            heard = True
            kind = msg.get_type()
            if kind == "GLOBAL_POSITION_INT":
                pos = msg
            elif kind == "STATUSTEXT" and (text := texts.take(msg)) is not None:
                print(f"\nvehicle: {text}", flush=True)
            elif kind == "PARAFOIL_STATUS":
                seen = True
                mode = dialect.enums["PARAFOIL_SUBMODE"][msg.submode].name.replace("PARAFOIL_SUBMODE_", "")
                where = f"h {pos.relative_alt / 1e3:7.1f} m hdg {pos.hdg / 100:5.1f}" if pos else "no position"
                print(f"\rt {msg.time_usec / 1e6:7.1f} s  {mode:8s} {where}  frames {msg.frame_count}"
                      f" overruns {msg.overruns} p99 {msg.frame_p99_ms:.2f} ms  wind v{msg.wind_table_version}"
                      f"/{msg.wind_table_layers}  lines {msg.line_left:.2f}/{msg.line_right:.2f}   ",
                      end="", flush=True)
    except KeyboardInterrupt:
        pass
    finally:
        conn.close()
        if seen:
            print()
    if not seen:
        what = "no status (PARAFOIL_STATUS) from a vehicle" if heard else "no vehicle"
        print(f"parafoil-gcs monitor: {what} at {args.target} in {time.monotonic() - started:.1f} s "
              "(is the flight software running, and is this its ground port?)", file=sys.stderr)
        return 1
    return 0


def cmd_keygen(args: argparse.Namespace) -> int:
    path = Path(args.file)
    if path.is_dir():
        print(f"parafoil-gcs keygen: {path} is a folder; give the key file's name", file=sys.stderr)
        return 2
    if path.exists() and not args.force:
        print(f"parafoil-gcs keygen: {path} exists (use --force to replace it)", file=sys.stderr)
        return 2
    folder = path.parent
    if not folder.is_dir():
        print(f"parafoil-gcs keygen: {path}: folder {folder} does not exist (create it first)", file=sys.stderr)
        return 2
    try:
        if args.passphrase is None:
            key, origin = generate_key(), "random"
        else:
            passphrase = sys.stdin.readline().rstrip("\r\n") if args.passphrase == "-" else args.passphrase
            key, origin = passphrase_key(passphrase), "from the passphrase: SHA-256, as MAVProxy and QGroundControl"
    except ValueError as exc:
        print(f"parafoil-gcs keygen: --passphrase: {exc}", file=sys.stderr)
        return 2
    try:
        write_key(path, key)
    except OSError as exc:
        print(f"parafoil-gcs keygen: {path}: {exc.strerror}", file=sys.stderr)
        return 2
    print(f"wrote a 32-byte MAVLink 2 signing key to {path} (mode 600; {origin})")
    return 0


def cmd_launch(args: argparse.Namespace) -> int:
    from groundstation.launcher import launch

    return launch(args)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="parafoil-gcs", description="Parafoil ground station: launch flights, upload "
                                "wind tables, landing points and no-fly zones, monitor.")
    sub = p.add_subparsers(dest="command", required=True)

    lp = sub.add_parser("launch", help="start the CAN hub, simulator and flight software, fly to touchdown")
    lp.add_argument("--scenario", default="default", help="shipped scenario name or .toml path (default %(default)s)")
    lp.add_argument("--realtime", action="store_true", help="fly on the wall clock at 25 Hz instead of lockstep")
    lp.add_argument("--rrd", help="write the merged rerun recording (truth and fsw) to this file")
    lp.add_argument("--rerun-connect", help="also stream to a rerun viewer at this 127.0.0.1 gRPC URL")
    lp.add_argument("--summary", help="write the flight summary JSON to this file")
    lp.add_argument("--tlog", metavar="FILE", help="write the ground link's telemetry log (.tlog, both directions, "
                    "as MAVProxy writes it) to this file: pymavlink's mavlogdump.py reads it, "
                    "python -m links.mavlink.logdump with the project's messages")
    lp.add_argument("--plot", help="draw the ground track and altitude to this PNG")
    lp.add_argument("--key", help="signing key file (default: a fresh key for this flight)")
    lp.add_argument("--seed", type=_seed_arg, help=f"override the scenario's seed (0 to {scenario_mod.SEED_MAX})")
    lp.add_argument("--ground-port", type=int, help="UDP port of the flight software's ground link on 127.0.0.1, "
                    "for upload-wind, monitor or MAVProxy (default: a free port, printed at start)")
    lp.add_argument("--sensor-port", type=int, help="UDP port of the flight software's sensor link on 127.0.0.1 "
                    "(default: a free port); for tests that inject packets as a hostile peer would")
    lp.add_argument("--hub-port", type=int, help="TCP port of the CAN hub on 127.0.0.1 (default: a free port)")
    lp.add_argument("--cpus", help="pin the hub, flight software and simulator to these CPUs (comma list) or 'all' "
                    "for no pinning (default: lockstep on the last CPU, real time not pinned)")
    lp.add_argument("--timeout", type=float, default=900.0, help="give up after this many wall seconds (default %(default)s)")
    lp.add_argument("--quiet", action="store_true", help="no progress lines")
    lp.add_argument("--keep-logs", metavar="DIR", help="copy the processes' logs into this folder at the end, "
                    "whatever happens (created if missing)")
    lp.add_argument("--sim-campaign", metavar="DIR", help="the simulator flies a shot of the Monte Carlo campaign in "
                    "this folder (passed on as parafoil-sim --campaign DIR; --scenario must then be that shot's "
                    "scenario file); with --sim-shot")
    lp.add_argument("--sim-shot", type=int_at_least(0), metavar="K", help="the shot index within --sim-campaign "
                    "(passed on as parafoil-sim --shot K)")
    lp.set_defaults(func=cmd_launch)

    up = sub.add_parser("upload-wind", help="upload a wind-table CSV to the flight software (signed)")
    up.add_argument("file", help="CSV with header altitude_m,wind_north_mps,wind_east_mps")
    up.add_argument("--target", required=True, help="the flight software's ground link, e.g. udpout:127.0.0.1:14550")
    up.add_argument("--key", help="signing key file (without it the upload is unsigned and a signed vehicle refuses it)")
    up.add_argument("--version", type=_version_arg,
                    help=f"table version, 1 to {VERSION_MAX} (default: the active version + 1)")
    up.set_defaults(func=cmd_upload_wind)

    ul = sub.add_parser("upload-landing", help="upload the landing point and approach heading (signed)")
    ul.add_argument("--target", required=True, help="the flight software's ground link, e.g. udpout:127.0.0.1:14550")
    ul.add_argument("--key", help="signing key file")
    ul.add_argument("--scenario", help="take the landing point from this scenario (name or .toml)")
    ul.add_argument("--lat", type=float, help="latitude (deg, WGS-84)")
    ul.add_argument("--lon", type=float, help="longitude (deg, WGS-84)")
    ul.add_argument("--alt", type=float, help="altitude above mean sea level (m)")
    ul.add_argument("--approach", type=float, help="approach heading, the direction the ground wind blows from (deg)")
    ul.set_defaults(func=cmd_upload_landing)

    uf = sub.add_parser("upload-fence", help="upload no-fly zones (exclusion polygons) with the MAVLink fence "
                        "protocol (signed); the flight software replaces its whole fence or keeps the old one")
    uf.add_argument("file", nargs="?", help="CSV with header zone,lat_deg,lon_deg: one vertex per line, a zone's "
                    "lines together and in order around it")
    uf.add_argument("--scenario", help="upload this scenario's [[no_fly_zone]] polygons instead (name or .toml)")
    uf.add_argument("--clear", action="store_true", help="remove every no-fly zone")
    uf.add_argument("--target", required=True, help="the flight software's ground link, e.g. udpout:127.0.0.1:14550")
    uf.add_argument("--key", help="signing key file (without it the upload is unsigned and a signed vehicle refuses it)")
    uf.set_defaults(func=cmd_upload_fence)

    mo = sub.add_parser("monitor", help="a live status line from the flight software")
    mo.add_argument("--target", required=True, help="the flight software's ground link, e.g. udpout:127.0.0.1:14550")
    mo.add_argument("--key", help="signing key file (optional: telemetry is readable without it)")
    mo.add_argument("--duration", type=float, help="stop after this many seconds (default: until Ctrl-C)")
    mo.set_defaults(func=cmd_monitor)

    kg = sub.add_parser("keygen", help="write a new MAVLink 2 signing key file")
    kg.add_argument("file", help="where to write the key")
    kg.add_argument("--force", action="store_true", help="replace an existing file")
    kg.add_argument("--passphrase", metavar="TEXT", help="derive the key from this passphrase as MAVProxy's 'signing "
                    "key TEXT' and QGroundControl do (SHA-256); '-' reads it from the first line of stdin, which keeps "
                    "it out of the process list")
    kg.set_defaults(func=cmd_keygen)

    rk = sub.add_parser("rotate-key", help="replace the vehicle's signing key (SETUP_SIGNING signed with the key "
                        "in force; the vehicle keeps the new one in its --state-dir)")
    rk.add_argument("--target", required=True, help="the flight software's ground link, e.g. udpout:127.0.0.1:14550")
    rk.add_argument("--key", required=True, help="the key file in force")
    rk.add_argument("--new-key", required=True, help="the new key file (parafoil-gcs keygen)")
    rk.set_defaults(func=cmd_rotate_key)

    fi = sub.add_parser("inject-failure", help="make the flight software drop or freeze a sensor's samples "
                        "(MAV_CMD_INJECT_FAILURE, signed; the vehicle needs gnc.failure_injection = 1)")
    fi.add_argument("--target", required=True, help="the flight software's ground link, e.g. udpout:127.0.0.1:14550")
    fi.add_argument("--key", required=True, help="signing key file")
    fi.add_argument("--unit", required=True, choices=sorted(FAILURE_UNITS), help="the sensor")
    fi.add_argument("--type", required=True, choices=list(FAILURE_TYPES),
                    help="off: its samples are dropped; stuck: they keep the values of the first one; ok: clear")
    fi.set_defaults(func=cmd_inject_failure)
    return p


def cmd_rotate_key(args: argparse.Namespace) -> int:
    """Send SETUP_SIGNING with the new key, signed with the old one, until a packet from the
    vehicle verifies under the new key (its heartbeats are signed): then the rotation is done."""
    try:
        old, new = read_key(Path(args.key)), read_key(Path(args.new_key))
        if old == new:
            raise LinkError(f"{args.new_key} holds the key in force ({args.key})")
        conn = _ground_link(args.target, args.key, COMPID_GCS_UPLOADER)
    except LinkError as exc:
        print(f"parafoil-gcs rotate-key: {exc}", file=sys.stderr)
        return 2
    try:
        for attempt in range(1, ROTATE_ATTEMPTS + 1):
            conn.mav.signing.secret_key = old
            conn.mav.setup_signing_send(SYSID_VEHICLE, COMPID_FSW, list(new), signing_timestamp(time.time()))
            conn.mav.signing.secret_key = new  # the vehicle answers with the new key
            verified_before = conn.mav.signing.goodsig_count
            deadline = time.monotonic() + ROTATE_WAIT_S
            while time.monotonic() < deadline:
                msg = conn.recv_match(blocking=True, timeout=0.1)
                if msg is None or msg.get_type() == "BAD_DATA":
                    continue
                if msg.get_type() == "STATUSTEXT" and msg.text.startswith("signing key refused"):
                    print(f"parafoil-gcs rotate-key: vehicle: {msg.text}", file=sys.stderr)
                    return 1
                if msg.get_srcSystem() == SYSID_VEHICLE and conn.mav.signing.goodsig_count > verified_before:
                    print(f"signing key rotated (attempt {attempt}): use {args.new_key} from now on")
                    return 0
        print(f"parafoil-gcs rotate-key: no packet signed with the new key after {ROTATE_ATTEMPTS} attempts; "
              f"the key in force is still {args.key} (or the vehicle is not there)", file=sys.stderr)
        return 1
    finally:
        conn.close()


def send_command(conn, command: int, *params: float) -> int | None:
    """COMMAND_LONG to the flight software until its COMMAND_ACK: the MAV_RESULT, None if none came."""
    params = (list(params) + [0.0] * 7)[:7]
    texts = StatusTexts()
    for confirmation in range(COMMAND_ATTEMPTS):
        conn.mav.command_long_send(SYSID_VEHICLE, COMPID_FSW, command, confirmation, *params)
        deadline = time.monotonic() + COMMAND_WAIT_S
        while time.monotonic() < deadline:
            msg = conn.recv_match(type=["COMMAND_ACK", "STATUSTEXT"], blocking=True, timeout=0.1)
            if msg is None:
                continue
            if msg.get_type() == "STATUSTEXT":
                if (text := texts.take(msg)) is not None:
                    print(f"vehicle: {text}", file=sys.stderr)
            elif msg.command == command:
                return msg.result
    return None


def cmd_inject_failure(args: argparse.Namespace) -> int:
    """MAV_CMD_INJECT_FAILURE (flightsw/failures.py): the vehicle's flight software drops or
    freezes that sensor's samples from now on (``--type ok`` clears it)."""
    try:
        conn = _ground_link(args.target, args.key, COMPID_GCS_UPLOADER)
    except LinkError as exc:
        print(f"parafoil-gcs inject-failure: {exc}", file=sys.stderr)
        return 2
    try:
        result = send_command(conn, dialect.MAV_CMD_INJECT_FAILURE, FAILURE_UNITS[args.unit], FAILURE_TYPES[args.type], 0)
    finally:
        conn.close()
    if result == dialect.MAV_RESULT_ACCEPTED:
        print(f"{args.unit} {args.type}: accepted")
        return 0
    said = "no COMMAND_ACK" if result is None else dialect.enums["MAV_RESULT"][result].name
    print(f"parafoil-gcs inject-failure: {args.unit} {args.type}: {said}", file=sys.stderr)
    return 1


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())
