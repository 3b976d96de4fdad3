"""Run a campaign: shots on a local process pool or a Dask cluster, written as they finish.

A campaign folder ``DIR`` holds:

- ``campaign.json``: what the campaign is (the config's name, path and SHA-256, the SHA-256 of
  the scenario and vehicle files it flies, the seed, the shot count); a rerun into ``DIR`` with
  another config or seed is refused (:class:`CampaignError`);
- ``config.toml``: the config's text as flown (``parafoil-mc replay`` reads it from here);
- ``shots.jsonl``: one JSON line per finished shot (simulator/campaign/shot.py: the row),
  appended and flushed the moment the shot finishes, in the order they finish. A rerun with
  the same config and seed skips the shots already there; a last line cut short by a killed
  process is dropped when the folder is opened again;
- ``shots.parquet``: the rows sorted by shot (written at the end, also after an interruption);
- ``summary.json``: counts, miss distance p50/p99/max, wall time and shots per minute, and the
  accuracy figures of simulator/campaign/report.py (``statistics``: 1-sigma and 3-sigma about
  the mean point, CEP, 99.87 %, heading error, backup rate).

Workers: ``concurrent.futures.ProcessPoolExecutor`` (``workers`` processes, default
``os.cpu_count()``), or with ``scheduler`` a ``dask.distributed.Client`` to that address
running the same :func:`simulator.campaign.shot.fly_shot`. Either way a shot depends on
(config, seed, index) only, so the table is the same for any worker count or cluster
(timing columns aside, ``shot.TIMING_COLUMNS``). Ctrl-C (KeyboardInterrupt) cancels the shots
not started, writes the table and summary of the shots done and raises
:class:`CampaignInterrupted`; rerunning the same command resumes.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np

from simulator.campaign.config import CampaignConfig, parse
from simulator.campaign.shot import fly_shot

FORMAT = 1
"""Version of the campaign folder layout (``campaign.json: format``)."""
CAMPAIGN_FILE = "campaign.json"
CONFIG_FILE = "config.toml"
SHOTS_FILE = "shots.jsonl"
TABLE_FILE = "shots.parquet"
SUMMARY_FILE = "summary.json"


class CampaignError(ValueError):
    """A campaign folder cannot be used (another campaign, unreadable files); names the file."""


class WorkerError(RuntimeError):
    """A worker failed under a shot (a pool process died, a Dask worker was lost): not the
    shot's own failure, which is a row (``fly_shot`` catches it). The folder keeps what is done."""


class CampaignInterrupted(KeyboardInterrupt):
    """The campaign stopped on Ctrl-C; the folder holds a valid partial result (``summary``)."""

    def __init__(self, summary: dict[str, Any]) -> None:
        super().__init__(f"interrupted after {summary['done']} of {summary['shots']} shots")
        self.summary = summary


@dataclass(frozen=True)
class Campaign:
    """What ``campaign.json`` says about a campaign folder."""

    config_path: str
    config_name: str
    config_sha256: str
    inputs_sha256: dict[str, str]
    seed: int
    shots: int

    def as_dict(self) -> dict[str, Any]:
        return {"format": FORMAT, "config": self.config_name, "config_path": self.config_path,
                "config_sha256": self.config_sha256, "inputs_sha256": self.inputs_sha256, "seed": self.seed,
                "shots": self.shots}


def describe(config: CampaignConfig, seed: int, shots: int) -> Campaign:
    return Campaign(str(config.path.resolve()), config.name, config.sha256, config.input_files(), seed, shots)


def read_campaign(out_dir: Path) -> Campaign:
    """``DIR/campaign.json`` (CampaignError naming the file if it is missing or malformed)."""
    path = Path(out_dir) / CAMPAIGN_FILE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        if data.get("format") != FORMAT:
            raise CampaignError(f"{path}: format {data.get('format')!r}, expected {FORMAT}")
        return Campaign(str(data["config_path"]), str(data["config"]), str(data["config_sha256"]),
                        dict(data["inputs_sha256"]), int(data["seed"]), int(data["shots"]))
    except FileNotFoundError:
        raise CampaignError(f"{path}: no campaign here (run parafoil-mc run --out {out_dir} first)") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        if isinstance(exc, CampaignError):
            raise
        raise CampaignError(f"{path}: not a campaign file ({type(exc).__name__}: {exc})") from None


def stored_config(out_dir: Path) -> CampaignConfig:
    """The config a campaign folder was flown with (its ``config.toml``, parsed as if it lay at
    the original path, so a relative scenario path resolves as it did)."""
    campaign = read_campaign(out_dir)
    path = Path(out_dir) / CONFIG_FILE
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise CampaignError(f"{path}: {exc.strerror}") from None
    if hashlib.sha256(text.encode("utf-8")).hexdigest() != campaign.config_sha256:
        raise CampaignError(f"{path}: does not match the config_sha256 of {Path(out_dir) / CAMPAIGN_FILE}")
    return parse(text, Path(campaign.config_path))


def read_rows(out_dir: Path, repair: bool = False) -> dict[int, dict[str, Any]]:
    """The rows of ``DIR/shots.jsonl`` by shot index (the first row of a shot wins). A last line
    without its newline (a process killed while writing it) is dropped, and with ``repair``
    cut from the file; any other bad line is a CampaignError naming the file and line."""
    path = Path(out_dir) / SHOTS_FILE
    if not path.exists():
        return {}
    raw = path.read_bytes()
    complete = raw.rfind(b"\n") + 1
    if complete < len(raw) and repair:
        with path.open("r+b") as fh:
            fh.truncate(complete)
    rows: dict[int, dict[str, Any]] = {}
    for number, line in enumerate(raw[:complete].decode("utf-8").splitlines(), start=1):
        try:
            row = json.loads(line)
            index = row["shot"]
        except (ValueError, KeyError, TypeError) as exc:
            raise CampaignError(f"{path}:{number}: not a shot row ({type(exc).__name__}: {exc})") from None
        rows.setdefault(int(index), row)
    return rows


def _prepare(config: CampaignConfig, seed: int, shots: int, out_dir: Path) -> dict[int, dict[str, Any]]:
    """Create or reopen ``out_dir`` for this campaign; the rows already flown."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise CampaignError(f"{out_dir}: is a file, expected a campaign folder")
    out_dir.mkdir(parents=True, exist_ok=True)
    mine = describe(config, seed, shots)
    if (out_dir / CAMPAIGN_FILE).exists():
        theirs = read_campaign(out_dir)
        if theirs.config_sha256 != mine.config_sha256:
            raise CampaignError(f"{out_dir / CAMPAIGN_FILE}: holds a campaign of another config "
                                f"({theirs.config_name}, {theirs.config_path}, sha256 {theirs.config_sha256[:12]}...; "
                                f"this is {mine.config_path}, sha256 {mine.config_sha256[:12]}...): use another --out")
        if theirs.seed != seed:
            raise CampaignError(f"{out_dir / CAMPAIGN_FILE}: holds the campaign of seed {theirs.seed}, not {seed}: "
                                "use another --out")
        for name, digest in mine.inputs_sha256.items():
            if theirs.inputs_sha256.get(name) != digest:
                raise CampaignError(f"{out_dir / CAMPAIGN_FILE}: the {name} file changed since this campaign "
                                    "started (its shots would not be the same): use another --out")
    (out_dir / CONFIG_FILE).write_text(config.text, encoding="utf-8")
    (out_dir / CAMPAIGN_FILE).write_text(json.dumps(mine.as_dict(), indent=2) + "\n", encoding="utf-8")
    return read_rows(out_dir, repair=True)


# ---------------------------------------------------------------------------------------------- workers


def _result(future, index: int) -> dict[str, Any]:
    """The row of a finished future; WorkerError if the worker, not the shot, failed."""
    try:
        return future.result()
    except Exception as exc:  # noqa: BLE001 - fly_shot catches the shot's own errors: this is the worker
        raise WorkerError(f"shot {index}: the worker failed ({type(exc).__name__}: {exc})") from exc


def _ignore_sigint() -> None:
    """Pool workers leave Ctrl-C to the campaign process, which cancels and writes what is done."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class _LocalPool:
    """Shots on a ``ProcessPoolExecutor`` (spawned workers: nothing inherited but the arguments)."""

    def __init__(self, workers: int) -> None:
        self.executor = ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"),
                                            initializer=_ignore_sigint)
        self.futures: set = set()

    def run(self, config: CampaignConfig, seed: int, indices: list[int]) -> Iterator[dict[str, Any]]:
        index = {self.executor.submit(fly_shot, config, seed, i): i for i in indices}
        self.futures = set(index)
        while self.futures:
            done, self.futures = wait(self.futures, return_when=FIRST_COMPLETED)
            for future in done:
                yield _result(future, index[future])

    def cancel(self) -> None:
        for future in self.futures:
            future.cancel()

    def close(self) -> None:
        self.executor.shutdown(wait=True, cancel_futures=True)


class _DaskCluster:
    """Shots on a Dask distributed cluster (``dask.distributed.Client(address)``)."""

    def __init__(self, address: str) -> None:
        from dask.distributed import Client

        try:
            self.client = Client(address, timeout="20s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise CampaignError(f"--scheduler {address}: cannot connect ({type(exc).__name__}: {exc})") from None
        self.futures: list = []

    def run(self, config: CampaignConfig, seed: int, indices: list[int]) -> Iterator[dict[str, Any]]:
        from dask.distributed import as_completed

        shared = self.client.scatter(config, broadcast=True)
        index = {self.client.submit(fly_shot, shared, seed, i, key=f"shot-{config.sha256[:16]}-{seed}-{i}",
                                    pure=False): i for i in indices}
        self.futures = list(index)
        for future in as_completed(self.futures):
            yield _result(future, index[future])

    def cancel(self) -> None:
        if self.futures:
            self.client.cancel(self.futures)

    def close(self) -> None:
        self.client.close()


# ---------------------------------------------------------------------------------------------- tables


def write_table(rows: list[dict[str, Any]], path: Path) -> None:
    """The rows (sorted by shot) as a Parquet table (pyarrow)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    ordered = sorted(rows, key=lambda r: r["shot"])
    pq.write_table(pa.Table.from_pylist(ordered), path)


def read_table(out_dir: Path) -> list[dict[str, Any]]:
    """``DIR/shots.parquet`` as rows (sorted by shot)."""
    import pyarrow.parquet as pq

    path = Path(out_dir) / TABLE_FILE
    try:
        return pq.read_table(path).to_pylist()
    except (OSError, ValueError) as exc:
        raise CampaignError(f"{path}: {exc}") from None


def _percentile(values: list[float], q: float) -> float | None:
    return round(float(np.percentile(values, q)), 3) if values else None


def summarize(rows: list[dict[str, Any]], campaign: Campaign, wall_s: float, flown: int) -> dict[str, Any]:
    """Counts, miss distance p50/p99/max of the landed shots, wall time and shots per minute
    (without the report's ``statistics``, which :func:`_finish` adds from the written table)."""
    miss = [r["miss_m"] for r in rows if r["landed"]]
    return {
        "config": campaign.config_name, "seed": campaign.seed, "shots": campaign.shots, "done": len(rows),
        "complete": len(rows) == campaign.shots, "landed": len(miss),
        "errors": sum(1 for r in rows if r["error"]), "backup_used": sum(1 for r in rows if r["backup_used"]),
        "miss_m": {"p50": _percentile(miss, 50), "p99": _percentile(miss, 99),
                   "max": round(max(miss), 3) if miss else None},
        "wall_s": round(wall_s, 2), "shots_flown": flown,
        "shots_per_min": round(60.0 * flown / wall_s, 2) if wall_s > 0 and flown else None,
    }


def _finish(out_dir: Path, rows: dict[int, dict[str, Any]], campaign: Campaign, wall_s: float,
            flown: int) -> dict[str, Any]:
    mine = [rows[i] for i in sorted(rows) if i < campaign.shots]
    write_table(mine, out_dir / TABLE_FILE)
    summary = summarize(mine, campaign, wall_s, flown)
    if mine:
        from simulator.campaign.report import load_shots, statistics

        summary["statistics"] = statistics(load_shots(out_dir))
    (out_dir / SUMMARY_FILE).write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return summary


# ---------------------------------------------------------------------------------------------- run


def run_campaign(config: CampaignConfig, seed: int, out_dir: Path, shots: int | None = None,
                 workers: int | None = None, scheduler: str | None = None, progress: bool = True,
                 on_row: Callable[[dict[str, Any]], None] | None = None) -> dict[str, Any]:
    """Fly shots ``0 .. shots - 1`` (default ``config.shots``) of ``(config, seed)`` into ``out_dir``
    and return the summary. Shots already in ``out_dir/shots.jsonl`` are not flown again.

    ``workers``: local worker processes (default ``os.cpu_count()``); ``scheduler``: a Dask
    scheduler address instead. ``progress``: a tqdm bar on stderr. ``on_row(row)`` is called
    after each row is written (raising KeyboardInterrupt there stops the campaign as Ctrl-C does).
    Raises CampaignError (bad folder, seed, counts) before any shot flies; CampaignInterrupted
    on Ctrl-C and WorkerError when a worker dies, both after writing the partial table and summary."""
    from tqdm import tqdm

    shots = config.shots if shots is None else shots
    if isinstance(shots, bool) or not isinstance(shots, int) or shots < 1:
        raise CampaignError(f"shots {shots!r}: must be a positive integer")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise CampaignError(f"seed {seed!r}: must be a non-negative integer")
    if scheduler is None:
        workers = (os.cpu_count() or 1) if workers is None else workers
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise CampaignError(f"workers {workers!r}: must be a positive integer")
    out_dir = Path(out_dir)
    rows = _prepare(config, seed, shots, out_dir)
    campaign = describe(config, seed, shots)
    pending = [i for i in range(shots) if i not in rows]
    start = time.perf_counter()
    flown = 0
    interrupted = False
    bar = tqdm(total=shots, initial=shots - len(pending), unit="shot", desc=config.name, file=sys.stderr,
               disable=not progress, smoothing=0.1, dynamic_ncols=True)
    backend = None
    try:
        if pending:
            backend = _DaskCluster(scheduler) if scheduler is not None else _LocalPool(min(workers, len(pending)))
            with (out_dir / SHOTS_FILE).open("a", encoding="utf-8") as sink:
                for row in backend.run(config, seed, pending):
                    sink.write(json.dumps(row, allow_nan=False) + "\n")
                    sink.flush()
                    rows[row["shot"]] = row
                    flown += 1
                    bar.update(1)
                    if on_row is not None:
                        on_row(row)
    except KeyboardInterrupt:
        interrupted = True
        if backend is not None:
            backend.cancel()
    finally:
        bar.close()
        # the table of what is done first (also when a worker broke), then wait for the workers
        summary = _finish(out_dir, rows, campaign, time.perf_counter() - start, flown)
        if backend is not None:
            backend.close()
    if interrupted:
        raise CampaignInterrupted(summary)
    return summary

