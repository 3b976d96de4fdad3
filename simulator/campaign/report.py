"""The landing-dispersion report of Monte Carlo campaigns (``parafoil-mc report``), after the
thesis' Fig. 7-4 to 7-6 and Table 8.

    load_shots(directory) -> dict[str, numpy.ndarray]       one campaign's per-shot table
    statistics(table) -> dict                                its accuracy figures
    write_report(dirs, out, labels=None) -> dict[str, dict]  figures, report.md, summary.json

With more than one campaign the report also says how well each figure is known (bootstrap
intervals) and, for campaigns flown on the same draws as the first, the difference shot for
shot (simulator/campaign/uncertainty.py).

A campaign directory holds ``shots.parquet`` (written at the end) and/or ``shots.jsonl`` (one
JSON object a line, appended as shots finish: a partial campaign has only this) and
``campaign.json`` (config name, seed, shots). The parquet file is read if present, else the
jsonl one. Touchdown is in the landing-point frame (LPF): x = ``north_m`` along the approach
(into the ground wind), y = ``east_m`` to its right (x, y, z-down right-handed).

The statistics (``DEFINITIONS`` says the same in words, the report prints it). Only shots that
landed count in the accuracy figures. With p_i = (x_i, y_i) the touchdown points and p_mean
their mean, r_i = |p_i - p_mean| is the radial distance about the mean touchdown point and
m_i = ``miss_m`` the distance to the landing point. P_q(v) is the nearest-rank percentile: the
smallest value of v such that at least q % of the shots are at or below it.

* 1-sigma = P_68.27(r), 3-sigma = P_99.73(r): circles about the MEAN touchdown point holding
  the two-sided normal 1-sigma and 3-sigma fractions of the shots. That is the only reading of
  "radial about the mean point" that fits the thesis' Table 8, whose 3-sigma/1-sigma ratios are
  3.07, 1.87 and 2.34: a definition 3-sigma = 3 x (any 1-sigma) would give 3 every time.
  ``rms_radial_m`` = sqrt(mean(r^2)) is given beside them (3 x it is the "3 x RMS" reading).
* CEP = P_50(m), the 99.87 percentile = P_99.87(m), both about the LANDING POINT. With
  fewer than 770 landed shots P_99.87 is the maximum miss (``p9987_is_max``), as the thesis
  notes for its 100-shot figures; likewise P_99.73 is the maximum below 371 shots.
* heading error p50/p99: P_50 and P_99 of |``heading_err_deg``| over the landed shots.
* within 150 m: landed shots with m <= 150 m, in % of the landed shots.
* backup rate: shots with ``backup_used``, in % of all shots with a value.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

REQUIRED = ("shot", "landed", "north_m", "east_m", "miss_m")
"""Columns every shots file must have; any other column is optional (its figure says n/a)."""

REQUIREMENT_M = 150.0
"""The mission's landing-accuracy requirement: 150 m (3-sigma) about the landing point."""

SIGMA1_PCT, SIGMA3_PCT, TAIL_PCT = 68.27, 99.73, 99.87

THESIS_TABLE_8 = (("PID without wind", 43.1, 132.4), ("LQR without wind", 25.6, 47.8),
                  ("LQR with wind", 62.3, 146.0))
"""The thesis' Table 8 (1000 shots a case): (case, 1-sigma m, 3-sigma m)."""

DEFINITIONS = (
    "Only landed shots count in the accuracy figures. 1σ and 3σ are radial about the mean touchdown "
    "point p̄: the radii of the circles about p̄ holding 68.27 % and 99.73 % of the touchdown points "
    "(nearest-rank percentiles of |p_i − p̄|), as the thesis draws them (circles centred at the mean "
    "point; its Table 8 ratios 3σ/1σ of 3.07, 1.87 and 2.34 rule out 3σ = 3 × 1σ). RMS radial = "
    "sqrt(mean |p_i − p̄|²). CEP and the 99.87 % figure are nearest-rank percentiles (50 % and "
    "99.87 %) of the miss distance about the landing point; below 770 landed shots the 99.87 % "
    "figure is the largest miss, below 371 the 3σ figure is the largest radial distance. Mean "
    "offset: p̄ as x (along the approach), y, and |p̄|. Heading error: 50th/99th percentile of "
    "|touchdown ground-track heading − approach heading|. Backup rate: shots whose guidance used "
    "the backup solution, of all shots. Within 150 m: landed shots with a miss of at most 150 m, "
    "of the landed shots.")


class ReportError(ValueError):
    """A campaign directory or shots file that cannot be reported on; the message names it."""


# ----------------------------------------------------------------------------------------------
# loading


def load_shots(directory: str | Path) -> dict[str, np.ndarray]:
    """The per-shot table of the campaign in ``directory``: column name -> numpy array, one
    element per shot, sorted by ``shot``.

    Reads ``shots.parquet`` if present, else ``shots.jsonl``. Columns whose values are all
    true/false are bool arrays, all-integer ones int64, other numbers float64 (a value missing
    from a row, or null, is NaN; a true/false column with gaps is float 1/0/NaN), anything else
    an object array. A last jsonl line without its newline that does not parse is a shot being
    written and is skipped; any other bad line raises :class:`ReportError` naming file and line.
    So does a missing directory or shots file, a missing required column, a shot index given
    twice, and a landed shot without a finite touchdown.
    """
    path = _shots_file(Path(directory))
    rows = _read_parquet(path) if path.suffix == ".parquet" else _read_jsonl(path)
    table = _columns(rows)
    _check(table, path)
    order = np.argsort(table["shot"], kind="stable")
    return {name: values[order] for name, values in table.items()}


def _shots_file(directory: Path) -> Path:
    if not directory.is_dir():
        raise ReportError(f"{directory}: no such campaign directory")
    for name in ("shots.parquet", "shots.jsonl"):
        if (directory / name).is_file():
            return directory / name
    raise ReportError(f"{directory}: no shots.parquet or shots.jsonl (has the campaign flown a shot?)")


def _read_parquet(path: Path) -> list[dict]:
    import pyarrow.parquet as pq

    try:
        return pq.read_table(path).to_pylist()
    except Exception as exc:  # pyarrow raises its own error types for a damaged file
        raise ReportError(f"{path}: not a readable parquet file ({exc})") from None


def _read_jsonl(path: Path) -> list[dict]:
    text = path.read_text(encoding="utf-8")
    lines = text.split("\n")
    rows = []
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError as exc:
            if number == len(lines) and not text.endswith("\n"):
                break  # the shot being appended right now
            raise ReportError(f"{path}:{number}: not a JSON object ({exc.msg})") from None
        if not isinstance(row, dict):
            raise ReportError(f"{path}:{number}: not a JSON object")
        rows.append(row)
    return rows


def _columns(rows: list[dict]) -> dict[str, np.ndarray]:
    names = list(dict.fromkeys(name for row in rows for name in row))
    return {name: _column([row.get(name) for row in rows]) for name in names}


def _column(values: list) -> np.ndarray:
    present = [v for v in values if v is not None]
    if all(isinstance(v, bool) for v in present):
        if len(present) == len(values):
            return np.array(values, dtype=bool)
        return np.array([np.nan if v is None else float(v) for v in values])
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
        if len(present) == len(values) and all(isinstance(v, int) for v in values):
            return np.array(values, dtype=np.int64)
        return np.array([np.nan if v is None else float(v) for v in values])
    return np.array(values, dtype=object)


def _check(table: dict[str, np.ndarray], path: Path) -> None:
    for name in REQUIRED:
        if name not in table:
            raise ReportError(f"{path}: no column {name!r} (required: {', '.join(REQUIRED)})")
    if table["shot"].dtype != np.int64:
        raise ReportError(f"{path}: column 'shot' must hold an integer in every row")
    if table["landed"].dtype != bool:
        raise ReportError(f"{path}: column 'landed' must hold true or false in every row")
    shots, counts = np.unique(table["shot"], return_counts=True)
    if np.any(counts > 1):
        raise ReportError(f"{path}: shot {int(shots[counts > 1][0])} appears more than once")
    for name in ("north_m", "east_m", "miss_m"):
        values = table[name]
        if values.dtype == object:
            raise ReportError(f"{path}: column {name!r} must hold numbers")
        bad = table["landed"] & ~np.isfinite(values)
        if np.any(bad):
            raise ReportError(f"{path}: shot {int(table['shot'][bad][0])} landed but has no finite {name}")


# ----------------------------------------------------------------------------------------------
# statistics


def nearest_rank(ordered: np.ndarray, q: float) -> np.ndarray:
    """The nearest-rank percentile ``q`` along the last axis of ``ordered`` (sorted, not empty):
    the smallest value with at least ``q`` % of them at or below it (the largest once fewer
    than 100/(100 - q) values are given). Vectorised for the bootstrap (uncertainty.py)."""
    rank = max(1, math.ceil(q * ordered.shape[-1] / 100.0 - 1e-9))
    return ordered[..., rank - 1]


def percentile(values, q: float) -> float | None:
    """Nearest-rank percentile (:func:`nearest_rank`) of ``values``; None if empty."""
    ordered = np.sort(np.asarray(values, dtype=float))
    if ordered.size == 0:
        return None
    return float(nearest_rank(ordered, q))


def is_maximum(count: int, q: float) -> bool:
    """Whether the ``q`` percentile of ``count`` values is their maximum (nearest rank)."""
    return count > 0 and math.ceil(q * count / 100.0 - 1e-9) >= count


def statistics(table: dict[str, np.ndarray]) -> dict:
    """The accuracy figures of one campaign's table (see the module docstring for the exact
    definitions). Distances in m, angles in deg, rates in %; None where a figure cannot be
    computed (no landed shot, or its optional column absent)."""
    landed = np.asarray(table["landed"], dtype=bool)
    x = np.asarray(table["north_m"], dtype=float)[landed]
    y = np.asarray(table["east_m"], dtype=float)[landed]
    miss = np.asarray(table["miss_m"], dtype=float)[landed]
    stats = {"shots": int(landed.size), "landed": int(landed.sum()), "not_landed": int((~landed).sum())}
    stats.update(_dispersion(x, y))
    stats.update(_about_landing_point(miss))
    stats.update(_heading(table, landed))
    stats["backup_rate_pct"] = _rate(table.get("backup_used"))
    stats["books"] = _books(table, landed)
    return stats


def _dispersion(x: np.ndarray, y: np.ndarray) -> dict:
    if x.size == 0:
        return dict.fromkeys(("mean_x_m", "mean_y_m", "mean_offset_m", "sigma1_m", "sigma3_m", "rms_radial_m",
                              "sigma3_is_max"))
    mean_x, mean_y = float(np.mean(x)), float(np.mean(y))
    radial = np.hypot(x - mean_x, y - mean_y)
    return {"mean_x_m": mean_x, "mean_y_m": mean_y, "mean_offset_m": float(math.hypot(mean_x, mean_y)),
            "sigma1_m": percentile(radial, SIGMA1_PCT), "sigma3_m": percentile(radial, SIGMA3_PCT),
            "rms_radial_m": float(np.sqrt(np.mean(radial**2))), "sigma3_is_max": is_maximum(x.size, SIGMA3_PCT)}


def _about_landing_point(miss: np.ndarray) -> dict:
    within = float(100.0 * np.mean(miss <= REQUIREMENT_M)) if miss.size else None
    return {"cep_m": percentile(miss, 50.0), "p9987_m": percentile(miss, TAIL_PCT),
            "p9987_is_max": is_maximum(miss.size, TAIL_PCT) if miss.size else None,
            "max_miss_m": float(np.max(miss)) if miss.size else None, "within_requirement_pct": within}


def _heading(table: dict[str, np.ndarray], landed: np.ndarray) -> dict:
    values = table.get("heading_err_deg")
    if values is None or values.dtype == object:
        return {"heading_err_p50_deg": None, "heading_err_p99_deg": None}
    err = np.abs(np.asarray(values, dtype=float)[landed])
    err = err[np.isfinite(err)]
    return {"heading_err_p50_deg": percentile(err, 50.0), "heading_err_p99_deg": percentile(err, 99.0)}


def _rate(values) -> float | None:
    """Percentage of true among the values given (NaN = no value); None without any."""
    if values is None or values.dtype == object:
        return None
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    return float(100.0 * np.mean(values)) if values.size else None


def _books(table: dict[str, np.ndarray], landed: np.ndarray) -> dict:
    """Speeds at touchdown (landed shots), flight time, solver and frame timing (worst shot's
    p99), mean time per submode and plan counts per status (all shots); keys only for the
    columns present."""
    books = {}
    for name in ("ground_speed_mps", "sink_mps"):
        values = _finite(table, name, landed)
        if values is not None:
            books[name] = {"p50": percentile(values, 50.0), "max": float(np.max(values)) if values.size else None}
    flight = _finite(table, "flight_s")
    if flight is not None:
        books["flight_s_p50"] = percentile(flight, 50.0)
    for name in ("solve_ms_p50", "solve_ms_p99", "frame_ms_p99"):
        values = _finite(table, name)
        if values is not None:
            books[f"{name}_worst"] = float(np.max(values)) if values.size else None
    books["submode_mean_s"] = _by_prefix(table, "t_", "_s", np.mean)
    books["plans_total"] = _by_prefix(table, "plans_", "", np.sum)
    return books


def _finite(table: dict[str, np.ndarray], name: str, rows: np.ndarray | None = None) -> np.ndarray | None:
    values = table.get(name)
    if values is None or values.dtype == object:
        return None
    values = np.asarray(values, dtype=float)
    values = values if rows is None else values[rows]
    return values[np.isfinite(values)]


def _by_prefix(table: dict[str, np.ndarray], prefix: str, suffix: str, reduce) -> dict:
    out = {}
    for name in table:
        if name.startswith(prefix) and name.endswith(suffix) and len(name) > len(prefix) + len(suffix):
            values = _finite(table, name)
            if values is not None and values.size:
                out[name[len(prefix):len(name) - len(suffix)]] = float(reduce(values))
    return out


# ----------------------------------------------------------------------------------------------
# the report


def write_report(dirs: list[Path], out: Path, labels: list[str] | None = None,
                 resamples: int | None = None) -> dict[str, dict]:
    """Report on the campaigns in ``dirs`` (the first one and those it is compared --against)
    into ``out`` (created if missing): ``touchdown.png``, ``miss_histogram.png``, ``report.md``
    and ``summary.json``. ``labels`` name the campaigns (default: the config name in
    campaign.json, else the directory name; made unique). ``resamples``: bootstrap resamples
    of the intervals (default uncertainty.BOOTSTRAP_RESAMPLES; 0: no intervals). Returns
    label -> :func:`statistics`."""
    from simulator.campaign import uncertainty  # it reads this module's definitions

    dirs = [Path(d) for d in dirs]
    if not dirs:
        raise ReportError("no campaign directory given")
    if labels is not None and len(labels) != len(dirs):
        raise ReportError(f"{len(labels)} labels for {len(dirs)} campaign directories")
    campaigns = [_campaign(d) for d in dirs]
    names = _unique_labels(labels or [c["label"] for c in campaigns], dirs)
    for campaign, name in zip(campaigns, names):
        campaign["label"] = name
    resamples = uncertainty.BOOTSTRAP_RESAMPLES if resamples is None else resamples
    first = campaigns[0]["table"]
    for index, campaign in enumerate(campaigns):
        campaign["intervals"] = uncertainty.figure_intervals(campaign["table"], resamples)
        if index:
            pair = uncertainty.pairing(first, campaign["table"])
            campaign["paired"] = {"paired": pair.paired, "reason": pair.reason,
                                  "differences": uncertainty.paired_differences(first, campaign["table"], pair,
                                                                                resamples)}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    _plot_touchdown(campaigns, out / "touchdown.png")
    _plot_miss_histogram(campaigns, out / "miss_histogram.png")
    (out / "report.md").write_text(_markdown(campaigns, resamples), encoding="utf-8")
    (out / "summary.json").write_text(json.dumps(_summary(campaigns), indent=2) + "\n", encoding="utf-8")
    return {c["label"]: c["stats"] for c in campaigns}


def _campaign(directory: Path) -> dict:
    table = load_shots(directory)
    meta = _campaign_meta(directory)
    config = meta.get("config")
    label = config.get("name") if isinstance(config, dict) else config
    if isinstance(label, str) and label.endswith(".toml"):
        label = Path(label).stem  # a config given as a file
    return {"dir": directory, "table": table, "stats": statistics(table), "meta": meta,
            "label": str(label or meta.get("name") or directory.resolve().name)}


def _campaign_meta(directory: Path) -> dict:
    path = directory / "campaign.json"
    if not path.is_file():
        return {}
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ReportError(f"{path}:{exc.lineno}: not valid JSON ({exc.msg})") from None
    if not isinstance(meta, dict):
        raise ReportError(f"{path}: not a JSON object")
    return meta


def _unique_labels(labels: list[str], dirs: list[Path]) -> list[str]:
    out = []
    for label, directory in zip(labels, dirs):
        name = str(label)
        if labels.count(label) > 1:
            name = f"{label} ({directory})"
        while name in out:
            name += "'"
        out.append(name)
    return out


def _fmt(value, digits: int = 1, suffix: str = "") -> str:
    return "n/a" if value is None else f"{round(value, digits) + 0.0:.{digits}f}{suffix}"  # no "-0.0"


def _planned(campaign: dict) -> str:
    planned = campaign["meta"].get("shots")
    done = campaign["stats"]["shots"]
    if isinstance(planned, int) and planned > done:
        return f"{done} of {planned} (partial)"
    return str(done)


def _row(campaign: dict) -> str:
    s = campaign["stats"]
    tail = _fmt(s["p9987_m"]) + (" (max)" if s["p9987_is_max"] else "")
    sigma3 = _fmt(s["sigma3_m"]) + (" (max)" if s["sigma3_is_max"] else "")
    offset = "n/a" if s["mean_x_m"] is None else \
        f"{_fmt(s['mean_x_m'])}, {_fmt(s['mean_y_m'])} ({_fmt(s['mean_offset_m'])})"
    heading = f"{_fmt(s['heading_err_p50_deg'])} / {_fmt(s['heading_err_p99_deg'])}"
    cells = [campaign["label"], _planned(campaign), str(s["landed"]), _fmt(s["sigma1_m"]), sigma3,
             _fmt(s["rms_radial_m"]), _fmt(s["cep_m"]), tail, offset, heading, _fmt(s["backup_rate_pct"]),
             _fmt(s["within_requirement_pct"])]
    return "| " + " | ".join(cells) + " |"


TABLE_HEADER = ("| Campaign | Shots | Landed | 1σ (m) | 3σ (m) | RMS radial (m) | CEP (m) | 99.87 % (m) | "
                "Mean offset x, y (norm) (m) | Heading error p50 / p99 (deg) | Backup rate (%) | "
                "Within 150 m (%) |")


def _markdown(campaigns: list[dict], resamples: int) -> str:
    lines = ["# Landing dispersion", ""]
    lines += [f"- **{c['label']}**: `{c['dir']}`" + _meta_text(c) for c in campaigns]
    lines += ["", TABLE_HEADER, "|" + "---|" * TABLE_HEADER.count(" | ") + "---|"]
    lines += [_row(c) for c in campaigns]
    lines += ["", f"**Definitions.** {DEFINITIONS}", ""]
    lines += [f"- {c['label']}: {c['stats']['not_landed']} of {c['stats']['shots']} shots did not land "
              "(left out of the accuracy figures)." for c in campaigns]
    lines += ["", *_uncertainty_section(campaigns, resamples)]
    lines += ["", "## Flight books", "", *_books_table(campaigns), ""]
    lines += ["## Thesis, Table 8 (1000 shots a case), for reference", "",
              "| Case | 1σ (m) | 3σ (m) |", "|---|---|---|"]
    lines += [f"| {case} | {s1:.1f} | {s3:.1f} |" for case, s1, s3 in THESIS_TABLE_8]
    lines += ["", f"Requirement: {REQUIREMENT_M:.0f} m (3σ) about the landing point.", "",
              "![touchdown points](touchdown.png)", "", "![miss distance](miss_histogram.png)", ""]
    return "\n".join(lines)


def _interval_text(interval, digits: int = 1, signed: bool = False) -> str:
    """`` [low, high]``, or nothing without an interval."""
    if interval is None:
        return ""
    fmt = (lambda v: f"{round(v, digits) + 0.0:+.{digits}f}") if signed else (lambda v: _fmt(v, digits))
    return f" [{fmt(interval[0])}, {fmt(interval[1])}]"


def _uncertainty_section(campaigns: list[dict], resamples: int) -> list[str]:
    """The bootstrap intervals of each campaign's figures and, against the first, the paired
    differences (bold where the interval leaves out 0: a difference the shots resolve)."""
    from simulator.campaign import uncertainty

    titles = [title for _, title in uncertainty.FIGURES]
    percent = f"{100 * uncertainty.CONFIDENCE:.0f} %"
    method = (f"{percent} bootstrap intervals ({resamples} resamples of the landed shots, seed "
              f"{uncertainty.BOOTSTRAP_SEED}; simulator/campaign/uncertainty.py). A 3σ of fewer than 371 shots is the "
              "largest radial distance, and its interval mostly says how few shots there are.") if resamples else \
        "No intervals (`--bootstrap 0`)."
    lines = ["## How well the figures are known", "", method, "",
             "| Campaign | " + " | ".join(titles) + " |", "|---|" + "---|" * len(titles)]
    for c in campaigns:
        cells = [_fmt(c["stats"][key]) + _interval_text(c["intervals"][key]) for key, _ in uncertainty.FIGURES]
        lines.append(f"| {c['label']} | " + " | ".join(cells) + " |")
    if len(campaigns) < 2:
        return lines + [""]
    first = campaigns[0]["label"]
    lines += ["", f"## Shot for shot against {first}", "",
              f"Each campaign's figure minus {first}'s on the shots both flew with the same draws and both "
              f"landed, with the {percent} paired bootstrap interval (the same resample for both). Bold: "
              "the interval leaves out 0 (never for a 3σ of fewer than 371 shots, a maximum).", "",
              "| Campaign | Pairing | " + " | ".join(f"Δ {t}" for t in titles) + " |",
              "|---|---|" + "---|" * len(titles)]
    for c in campaigns[1:]:
        paired, differences = c["paired"], c["paired"]["differences"]
        cells = []
        for key, _ in uncertainty.FIGURES:
            d = differences.get(key)
            if d is None:
                cells.append("n/a")
                continue
            text = f"{round(d['delta'], 1) + 0.0:+.1f}" + _interval_text(d["interval"], signed=True)
            cells.append(f"**{text}**" if d["resolved"] else text)
        pairing_text = paired["reason"] if paired["paired"] else f"not paired: {paired['reason']}"
        lines.append(f"| {c['label']} | {pairing_text} | " + " | ".join(cells) + " |")
    return lines + [""]


def _meta_text(campaign: dict) -> str:
    meta = campaign["meta"]
    parts = [f"{key} {meta[key]}" for key in ("seed", "shots") if isinstance(meta.get(key), (int, float, str))]
    return f" ({', '.join(parts)})" if parts else ""


def _books_table(campaigns: list[dict]) -> list[str]:
    header = ["Campaign", "Ground speed p50 / max (m/s)", "Sink p50 / max (m/s)", "Flight p50 (s)",
              "Solve p99, worst shot (ms)", "Frame p99, worst shot (ms)", "Mean time per submode (s)",
              "Plans by status"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for c in campaigns:
        b = c["stats"]["books"]
        speeds = [f"{_fmt(b[k]['p50'])} / {_fmt(b[k]['max'])}" if k in b else "n/a"
                  for k in ("ground_speed_mps", "sink_mps")]
        cells = [c["label"], *speeds, _fmt(b.get("flight_s_p50"), 0), _fmt(b.get("solve_ms_p99_worst"), 2),
                 _fmt(b.get("frame_ms_p99_worst"), 2), _pairs(b["submode_mean_s"], 1),
                 _pairs(b["plans_total"], 0)]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _pairs(values: dict, digits: int) -> str:
    return ", ".join(f"{k} {v:.{digits}f}" for k, v in values.items()) or "n/a"


def _summary(campaigns: list[dict]) -> dict:
    return {"definitions": DEFINITIONS, "requirement_m": REQUIREMENT_M,
            "thesis_table_8": [{"case": case, "sigma1_m": s1, "sigma3_m": s3} for case, s1, s3 in THESIS_TABLE_8],
            "campaigns": [{"label": c["label"], "dir": str(c["dir"]), "campaign": c["meta"], "statistics": c["stats"],
                           "intervals": c["intervals"], **({"against_first": c["paired"]} if "paired" in c else {})}
                          for c in campaigns]}


# ----------------------------------------------------------------------------------------------
# figures


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _landed_points(campaign: dict) -> tuple[np.ndarray, np.ndarray]:
    table = campaign["table"]
    return table["north_m"][table["landed"]].astype(float), table["east_m"][table["landed"]].astype(float)


def _half_span(campaigns: list[dict]) -> float:
    """Half the side of the square every touchdown panel shows, about the landing point (m)."""
    reach = [REQUIREMENT_M]
    for c in campaigns:
        x, y = _landed_points(c)
        s = c["stats"]
        reach += [float(np.max(np.abs(x))), float(np.max(np.abs(y)))] if x.size else []
        if s["sigma3_m"] is not None:
            reach.append(math.hypot(s["mean_x_m"], s["mean_y_m"]) + s["sigma3_m"])
            reach.append(s["p9987_m"])
    return 1.1 * max(reach)


def _plot_touchdown(campaigns: list[dict], path: Path) -> None:
    """One panel a campaign, side by side, same limits: a top view of the LPF (x up, along the
    approach; y right), so the wanted touchdown velocity points up."""
    plt = _pyplot()
    n = len(campaigns)
    fig, axes = plt.subplots(1, n, figsize=(6.2 * n, 6.4), squeeze=False)
    half = _half_span(campaigns)
    for ax, campaign in zip(axes[0], campaigns):
        _touchdown_panel(ax, campaign, half)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _touchdown_panel(ax, campaign: dict, half: float) -> None:
    s = campaign["stats"]
    x, y = _landed_points(campaign)
    ax.plot(y, x, ".", color="tab:blue", ms=4, label=f"touchdown ({s['landed']} landed)", zorder=2)
    _velocity_ticks(ax, campaign, 0.04 * half)
    _circle(ax, (0.0, 0.0), REQUIREMENT_M, color="red", ls="-", label=f"requirement {REQUIREMENT_M:.0f} m about LP")
    if s["sigma1_m"] is not None:
        centre = (s["mean_y_m"], s["mean_x_m"])
        _circle(ax, centre, s["sigma1_m"], color="gold", ls="--", label=f"1σ {s['sigma1_m']:.1f} m about mean")
        _circle(ax, centre, s["sigma3_m"], color="darkorange", ls="--", label=f"3σ {s['sigma3_m']:.1f} m about mean")
        tail = " (max)" if s["p9987_is_max"] else ""
        _circle(ax, (0.0, 0.0), s["p9987_m"], color="purple", ls=":", label=f"99.87 % {s['p9987_m']:.1f} m{tail} about LP")
        ax.plot(centre[0], centre[1], "x", color="darkorange", ms=9, mew=2, label="mean touchdown point", zorder=5)
    ax.plot(0.0, 0.0, "+", color="red", ms=12, mew=2, label="landing point", zorder=5)
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_aspect("equal")
    ax.set_xlabel("y_LPF = east_m (m, right of the approach)")
    ax.set_ylabel("x_LPF = north_m (m, along the approach)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=7)
    ax.set_title(f"{campaign['label']}: {s['shots']} shots, {s['landed']} landed")


def _velocity_ticks(ax, campaign: dict, length: float) -> None:
    """The horizontal touchdown velocity's direction (not its size) as a short line from each point."""
    table = campaign["table"]
    if "v_north_mps" not in table or "v_east_mps" not in table:
        ax.plot([], [], color="tab:green", label="velocity direction: n/a")
        return
    from matplotlib.collections import LineCollection

    landed = table["landed"]
    x, y = _landed_points(campaign)
    vx, vy = (np.asarray(table[k], dtype=float)[landed] for k in ("v_north_mps", "v_east_mps"))
    speed = np.hypot(vx, vy)
    ok = np.isfinite(speed) & (speed > 0)
    ux, uy = vx[ok] / speed[ok] * length, vy[ok] / speed[ok] * length
    segments = np.stack([np.column_stack([y[ok], x[ok]]), np.column_stack([y[ok] + uy, x[ok] + ux])], axis=1)
    ax.add_collection(LineCollection(segments, colors="tab:green", linewidths=0.8, zorder=3,
                                     label="velocity direction"))


def _circle(ax, centre: tuple[float, float], radius: float, **style) -> None:
    angle = np.linspace(0.0, 2.0 * math.pi, 361)
    ax.plot(centre[0] + radius * np.cos(angle), centre[1] + radius * np.sin(angle), lw=1.4, zorder=4, **style)


def _plot_miss_histogram(campaigns: list[dict], path: Path) -> None:
    """Miss distance about the landing point of the landed shots, campaigns overlaid (same bins)."""
    plt = _pyplot()
    misses = [c["table"]["miss_m"][c["table"]["landed"]].astype(float) for c in campaigns]
    top = max([REQUIREMENT_M] + [float(np.max(m)) for m in misses if m.size]) * 1.05
    bins = np.linspace(0.0, top, 41)
    fig, ax = plt.subplots(figsize=(8.0, 4.8))
    for campaign, miss in zip(campaigns, misses):
        ax.hist(miss, bins=bins, histtype="step", lw=1.6,
                label=f"{campaign['label']} ({miss.size} landed, CEP {_fmt(campaign['stats']['cep_m'])} m)")
    ax.axvline(REQUIREMENT_M, color="red", lw=1.5, label=f"requirement {REQUIREMENT_M:.0f} m")
    ax.set_xlabel("miss distance about the landing point (m)")
    ax.set_ylabel("shots")
    ax.set_title("Miss distance, " + " vs ".join(c["label"] for c in campaigns))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
