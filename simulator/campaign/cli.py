"""``parafoil-mc``: Monte Carlo campaigns of in-process flights (run, replay, report).

    parafoil-mc run --config windy --shots 1000 --seed 0 --out runs/windy [--workers K] [--scheduler ADDRESS]
    parafoil-mc replay runs/windy --shot 17 [--rrd shot17.rrd] [--hil [--work DIR]]
    parafoil-mc report runs/windy [--against runs/calm ...] [--out DIR] [--bootstrap N]

Exit codes: 0 done; 1 a replay that does not reproduce its row, or a worker (process or Dask
worker) that died (the folder holds the finished shots: rerun to resume); 2 bad input (a config refused
with the key named, a missing or foreign campaign folder, a bad option); 130 interrupted by
Ctrl-C or SIGTERM (the folder holds a valid partial result: rerun the same command to resume).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Sequence

from links.process import int_at_least, stop_on_signals
from links.recording import RecordingError, check_output_file
from simulator.campaign.config import CampaignConfigError, load
from simulator.campaign.runner import (
    CampaignError,
    CampaignInterrupted,
    WorkerError,
    read_campaign,
    read_rows,
    run_campaign,
    stored_config,
)

EXIT_MISMATCH = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


class InputError(ValueError):
    """Bad input to a subcommand (the message names the file, folder or option)."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="parafoil-mc", description="Monte Carlo campaigns: dispersed shots of the real flight-software cores "
        "flown in-process, lockstep, against the simulated world (thesis chapter 7).")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="fly a campaign (resumes into a folder that holds part of it)",
                         description="Fly shots 0..N-1 of (config, seed) into DIR: shots.jsonl as they finish, "
                         "shots.parquet and summary.json at the end. Shots already in DIR are skipped.")
    run.add_argument("--config", required=True, help="campaign config: a shipped name (calm, windy, smoke) or a .toml path")
    run.add_argument("--shots", type=int_at_least(1), help="number of shots (default: the config's shots)")
    run.add_argument("--seed", type=int_at_least(0), default=0, help="campaign seed (default 0); shot k is "
                     "drawn from (seed, k) alone")
    run.add_argument("--out", required=True, help="campaign folder (created if missing)")
    run.add_argument("--workers", type=int_at_least(1), help="local worker processes (default: the CPU count)")
    run.add_argument("--scheduler", help="a Dask scheduler address (tcp://HOST:PORT): fly the shots on that "
                     "cluster instead of local workers")
    run.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")

    replay = sub.add_parser("replay", help="fly one shot of a campaign again and compare it with its row",
                            description="Fly shot K again in-process from the folder's config and seed, print "
                            "its row and whether it equals the stored one (timing columns aside).")
    replay.add_argument("dir", help="campaign folder")
    replay.add_argument("--shot", type=int_at_least(0), required=True, help="shot index")
    replay.add_argument("--rrd", help="write the flight's rerun recording to this file")
    replay.add_argument("--hil", action="store_true",
                        help="fly the shot through the three processes (parafoil-gcs launch, lockstep) instead, and "
                             "compare its touchdown with the stored row's (the codecs' quantisation apart)")
    replay.add_argument("--work", help="with --hil: folder for the shot's scenario, summary and process logs "
                                       "(default: DIR/hil)")

    report = sub.add_parser("report", help="figures and the Table 8 style table of one or more campaigns",
                            description="Write the landing-dispersion report of DIR (simulator/campaign/report.py), "
                            "with other campaigns side by side.")
    report.add_argument("dir", help="campaign folder")
    report.add_argument("--against", nargs="+", default=[], metavar="DIR", help="campaign folders to compare with")
    report.add_argument("--out", help="report folder (default: DIR/report)")
    report.add_argument("--bootstrap", type=int_at_least(0), default=None, metavar="N",
                        help="bootstrap resamples of the confidence intervals and of the shot-for-shot "
                             "differences against DIR (default 2000; 0: none)")
    return parser


def _interrupt() -> None:
    """SIGTERM and SIGINT stop a campaign as Ctrl-C does: pending shots cancelled, the partial
    table written. SIGINT is handled too, not left to Python: a campaign started as a background
    job without job control (``nohup parafoil-mc run ... &``, a CI runner) inherits it ignored,
    and ``kill -INT PID`` then did nothing."""
    raise KeyboardInterrupt


def _run(args: argparse.Namespace) -> int:
    config = load(args.config)
    if args.scheduler is not None and args.workers is not None:
        raise InputError("--workers and --scheduler: give one (the cluster has its own workers)")
    stop_on_signals(_interrupt)
    try:
        summary = run_campaign(config, args.seed, Path(args.out), shots=args.shots, workers=args.workers,
                               scheduler=args.scheduler, progress=not args.no_progress)
    except CampaignInterrupted as exc:
        print(json.dumps(exc.summary, indent=2))
        print(f"parafoil-mc: interrupted after {exc.summary['done']} of {exc.summary['shots']} shots; "
              f"{args.out} holds them: rerun the same command to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    except WorkerError as exc:
        print(f"parafoil-mc: {exc}; {args.out} holds the finished shots: rerun the same command to resume",
              file=sys.stderr)
        return EXIT_MISMATCH
    print(json.dumps(summary, indent=2))
    return 0


def _campaign_dir(text: str) -> Path:
    path = Path(text)
    if not path.is_dir():
        raise InputError(f"{path}: no such campaign folder")
    return path


def _replay(args: argparse.Namespace) -> int:
    from simulator.campaign.shot import TIMING_COLUMNS, differences, fly_shot

    out_dir = _campaign_dir(args.dir)
    campaign = read_campaign(out_dir)
    config = stored_config(out_dir)
    if args.shot >= campaign.shots:
        raise InputError(f"--shot {args.shot}: the campaign in {out_dir} has shots 0 to {campaign.shots - 1}")
    if args.rrd:
        try:
            check_output_file(args.rrd)
        except RecordingError as exc:
            raise InputError(str(exc)) from None
    for name, digest in config.input_files().items():
        if campaign.inputs_sha256.get(name) != digest:
            print(f"parafoil-mc: warning: the {name} file changed since the campaign ran; the shot may differ",
                  file=sys.stderr)
    stored = read_rows(out_dir).get(args.shot)
    if args.hil:
        return _replay_hil(args, out_dir, stored)
    recorder = None
    if args.rrd:
        from simulator.campaign.record import FlightRecorder

        recorder = FlightRecorder(args.rrd, f"{config.name} seed {campaign.seed} shot {args.shot}")
    row = fly_shot(config, campaign.seed, args.shot, after_frame=recorder)
    if recorder is not None:
        recorder.close(row)
    print(json.dumps(row, indent=2))
    if stored is None:
        print(f"parafoil-mc: shot {args.shot} is not in {out_dir} yet: nothing to compare with", file=sys.stderr)
        return 0
    differ = differences(row, stored)
    if differ:
        print(f"parafoil-mc: replay of shot {args.shot} differs from the stored row in: "
              + ", ".join(f"{k} ({stored.get(k)!r} stored, {row.get(k)!r} now)" for k in differ), file=sys.stderr)
        return EXIT_MISMATCH
    print(f"parafoil-mc: replay of shot {args.shot} equals the stored row exactly "
          f"(every column but the timing ones: {', '.join(TIMING_COLUMNS)})", file=sys.stderr)
    return 0


HIL_AGREEMENT_M = 3.0
"""A shot flown through the three processes agrees with its in-process row within this (m)."""


def _replay_hil(args: argparse.Namespace, out_dir: Path, stored: dict | None) -> int:
    """``replay --hil``: the shot through the three processes; its touchdown beside the row's."""
    from simulator.campaign.hil import HilError, ShotInputError, fly_hil

    work = Path(args.work) if args.work else out_dir / "hil"
    if work.exists() and not work.is_dir():
        raise InputError(f"--work {work}: is a file, expected a folder")
    work.mkdir(parents=True, exist_ok=True)
    try:
        summary = fly_hil(out_dir, args.shot, work, rrd=args.rrd)
    except ShotInputError as exc:
        raise InputError(str(exc)) from None
    except HilError as exc:
        print(f"parafoil-mc: replay --hil of shot {args.shot}: {exc}", file=sys.stderr)
        return EXIT_MISMATCH
    td = summary.get("touchdown")
    print(json.dumps(summary, indent=2))
    if td is None or stored is None or not stored.get("landed"):
        print(f"parafoil-mc: shot {args.shot} through the three processes: "
              f"{'no touchdown' if td is None else 'landed'}; {'no stored row' if stored is None else 'stored row did not land'}"
              " to compare with", file=sys.stderr)
        return 0 if (td is None) == (stored is None or not stored.get("landed")) else EXIT_MISMATCH
    diff = math.hypot(td["north_m"] - stored["north_ned_m"], td["east_m"] - stored["east_ned_m"])
    print(f"parafoil-mc: shot {args.shot} through the three processes lands {diff:.3f} m from its in-process "
          f"touchdown (agreement bound {HIL_AGREEMENT_M} m; logs in {work})", file=sys.stderr)
    return 0 if diff <= HIL_AGREEMENT_M else EXIT_MISMATCH


def _report(args: argparse.Namespace) -> int:
    out_dir = _campaign_dir(args.dir)
    against = [_campaign_dir(d) for d in args.against]
    for folder in (out_dir, *against):
        read_campaign(folder)  # a folder without a campaign is refused naming it
    from simulator.campaign.report import ReportError, write_report

    out = Path(args.out) if args.out else out_dir / "report"
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: is a file, expected a folder")
    if any(out.resolve() == folder.resolve() for folder in (out_dir, *against)):
        raise InputError(f"--out {out}: is a campaign folder; the report's summary.json would replace the "
                         "campaign's (give another folder)")
    try:
        write_report([out_dir, *against], out, resamples=args.bootstrap)
    except ReportError as exc:
        raise InputError(str(exc)) from None
    for name in ("report.md", "touchdown.png", "miss_histogram.png", "summary.json"):
        print(out / name)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``parafoil-mc run|replay|report``; returns the exit code."""
    args = build_parser().parse_args(argv)
    try:
        return {"run": _run, "replay": _replay, "report": _report}[args.command](args)
    except (CampaignConfigError, CampaignError, InputError) as exc:
        print(f"parafoil-mc: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
