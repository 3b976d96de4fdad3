"""How far a campaign's accuracy figures can be trusted: bootstrap confidence intervals, and the
paired difference of two campaigns flown on the same shots.

    figure_intervals(table) -> dict        each headline figure with its confidence interval
    pairing(table_a, table_b) -> Pairing   whether two campaigns flew the same draws
    paired_differences(a, b, pairing) -> dict   figure(b) - figure(a) on the shots both landed

A 100-shot campaign's 1-sigma moves by 10-15 % from one seed set to another, more than most
GNC changes are worth. Two campaigns of the same config and seed fly the same draws shot for
shot (simulator/campaign/dispersions.py: each shot from (seed, index) alone), so their
*difference* is much better known than either figure: the shots that are hard for one are
hard for the other. The paired bootstrap resamples the common shots, the same resample for
both campaigns, and takes the difference of the figures on each.

The method: the percentile bootstrap, ``BOOTSTRAP_RESAMPLES`` resamples of the landed shots
with replacement, drawn from ``numpy.random.default_rng(BOOTSTRAP_SEED)`` so a report is the
same every time it is written; the interval holds the central ``CONFIDENCE`` of the resampled
figures. Each figure is computed on a resample exactly as simulator/campaign/report.py computes
it on the campaign (nearest-rank percentiles, radial about the resample's own mean point).
A 3-sigma of fewer than 371 shots is their largest radial distance, and its interval says
mostly how few shots there are.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simulator.campaign.report import REQUIREMENT_M, SIGMA1_PCT, SIGMA3_PCT, is_maximum, nearest_rank

BOOTSTRAP_RESAMPLES = 2000
"""Resamples per interval (a 95 % interval's ends move by about 1 % of its width between seeds)."""
BOOTSTRAP_SEED = 0
"""The generator's seed: the same campaigns give the same intervals."""
CONFIDENCE = 0.95
"""The central fraction of the resampled figures an interval holds."""
FIGURES = (("sigma1_m", "1σ (m)"), ("sigma3_m", "3σ (m)"), ("cep_m", "CEP (m)"),
           ("heading_err_p50_deg", "Heading error p50 (deg)"), ("within_requirement_pct", "Within 150 m (%)"))
"""The figures given with an interval: key (as in report.statistics) and column title."""


def _nearest_rank_finite(ordered: np.ndarray, q: float) -> np.ndarray:
    """report.nearest_rank over the finite values only (``ordered`` sorted, NaN last); NaN
    where a row has none."""
    count = np.isfinite(ordered).sum(axis=-1)
    rank = np.maximum(1, np.ceil(q * count / 100.0 - 1e-9).astype(int))
    picked = np.take_along_axis(ordered, np.expand_dims(rank - 1, -1), axis=-1)[..., 0]
    return np.where(count > 0, picked, np.nan)


def _figures(x: np.ndarray, y: np.ndarray, miss: np.ndarray, heading: np.ndarray) -> dict[str, np.ndarray]:
    """The figures of :data:`FIGURES` for each row of the ``(resamples, shots)`` arrays: the
    touchdown in the landing-point frame ``x``, ``y`` (m), the miss (m) and the absolute heading
    error (deg, NaN where a shot has none: left out of that figure)."""
    radial = np.hypot(x - x.mean(axis=-1, keepdims=True), y - y.mean(axis=-1, keepdims=True))
    radial.sort(axis=-1)
    ordered_miss = np.sort(miss, axis=-1)
    out = {"sigma1_m": nearest_rank(radial, SIGMA1_PCT), "sigma3_m": nearest_rank(radial, SIGMA3_PCT),
           "cep_m": nearest_rank(ordered_miss, 50.0),
           "within_requirement_pct": 100.0 * np.mean(miss <= REQUIREMENT_M, axis=-1)}
    out["heading_err_p50_deg"] = _nearest_rank_finite(np.sort(heading, axis=-1), 50.0)
    return out


def _landed_columns(table: dict[str, np.ndarray], rows: np.ndarray) -> tuple[np.ndarray, ...]:
    """x, y, miss and |heading error| of the given rows (a boolean or index array)."""
    heading = table.get("heading_err_deg")
    x = np.asarray(table["north_m"], dtype=float)[rows]
    if heading is None or heading.dtype == object:
        heading = np.full(x.size, np.nan)
    else:
        heading = np.abs(np.asarray(heading, dtype=float)[rows])
    return (x, np.asarray(table["east_m"], dtype=float)[rows], np.asarray(table["miss_m"], dtype=float)[rows],
            heading)


def _interval(values: np.ndarray) -> tuple[float, float] | None:
    values = values[np.isfinite(values)]
    if values.size == 0:
        return None
    tail = 0.5 * (1.0 - CONFIDENCE)
    low, high = np.quantile(values, [tail, 1.0 - tail])
    return float(low), float(high)


def _resample_index(n: int, resamples: int) -> np.ndarray:
    return np.random.default_rng(BOOTSTRAP_SEED).integers(0, n, size=(resamples, n))


def figure_intervals(table: dict[str, np.ndarray], resamples: int = BOOTSTRAP_RESAMPLES) -> dict[str, tuple[float, float] | None]:
    """The :data:`CONFIDENCE` bootstrap interval of each figure of :data:`FIGURES` over the
    landed shots of ``table`` (a report.load_shots table); None for every figure with fewer
    than two landed shots."""
    landed = np.asarray(table["landed"], dtype=bool)
    if landed.sum() < 2 or resamples <= 0:
        return dict.fromkeys(key for key, _ in FIGURES)
    columns = _landed_columns(table, landed)
    idx = _resample_index(int(landed.sum()), resamples)
    figures = _figures(*(c[idx] for c in columns))
    return {key: _interval(figures[key]) for key, _ in FIGURES}


@dataclass(frozen=True)
class Pairing:
    """Whether two campaigns flew the same draws, and on which rows of each."""

    paired: bool
    reason: str
    """Why they are (or are not) paired, for the report."""
    rows_a: np.ndarray
    """Indices into campaign a of the shots both campaigns flew with the same draws and both landed."""
    rows_b: np.ndarray


def _dispersion_columns(table: dict[str, np.ndarray]) -> list[str]:
    return sorted(name for name in table if name.startswith("d_"))


def pairing(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> Pairing:
    """Shots of ``a`` and ``b`` with the same (``seed``, ``shot``) are the same draw when every
    drawn dispersion (the ``d_`` columns, shot.py's rows carry them all) is equal; the campaigns
    are paired when all their common shots are (a campaign of another config, or the same
    config edited, is not: a paired difference would then mean nothing). Tables without drawn
    dispersions are never paired."""
    empty = np.array([], dtype=int)
    if "seed" not in a or "seed" not in b:
        return Pairing(False, "a table has no seed column", empty, empty)
    keys_a = {(int(s), int(k)): i for i, (s, k) in enumerate(zip(a["seed"], a["shot"]))}
    keys_b = {(int(s), int(k)): i for i, (s, k) in enumerate(zip(b["seed"], b["shot"]))}
    common = sorted(keys_a.keys() & keys_b.keys())
    if not common:
        return Pairing(False, "no shot in common (seed and shot index)", empty, empty)
    ia = np.array([keys_a[k] for k in common])
    ib = np.array([keys_b[k] for k in common])
    drawn_a, drawn_b = _dispersion_columns(a), _dispersion_columns(b)
    if drawn_a != drawn_b:
        return Pairing(False, "the two tables draw different dispersions", empty, empty)
    if not drawn_a:
        return Pairing(False, "no drawn dispersions to compare", empty, empty)
    for name in drawn_a:
        va, vb = a[name][ia], b[name][ib]
        same = (va == vb) | (_isnan(va) & _isnan(vb))
        if not np.all(same):
            return Pairing(False, f"the draws differ ({name} of shot {int(a['shot'][ia[~same][0]])})", empty, empty)
    both = np.asarray(a["landed"], dtype=bool)[ia] & np.asarray(b["landed"], dtype=bool)[ib]
    return Pairing(True, f"{len(common)} shots in common, the same draws, {int(both.sum())} landed in both",
                   ia[both], ib[both])


def _isnan(values: np.ndarray) -> np.ndarray:
    """NaN test that is False for non-numbers (a column of strings has no NaN)."""
    if values.dtype.kind == "f":
        return np.isnan(values)
    return np.zeros(values.shape, dtype=bool)


def paired_differences(a: dict[str, np.ndarray], b: dict[str, np.ndarray], pair: Pairing,
                       resamples: int = BOOTSTRAP_RESAMPLES) -> dict[str, dict]:
    """``figure(b) - figure(a)`` on the shots both landed (``pair``), each with its paired
    bootstrap interval (the same resample of the common shots for both): key -> {"delta",
    "interval", "a", "b", "resolved"}; empty when not paired or fewer than two common landed
    shots. ``resolved``: the interval leaves out 0, never for a 3-sigma that is the largest
    radial distance (fewer than 371 shots: the bootstrap of a maximum cannot tell)."""
    if not pair.paired or pair.rows_a.size < 2:
        return {}
    cols_a, cols_b = _landed_columns(a, pair.rows_a), _landed_columns(b, pair.rows_b)
    point_a, point_b = _figures(*cols_a), _figures(*cols_b)
    intervals: dict[str, tuple[float, float] | None] = dict.fromkeys(key for key, _ in FIGURES)
    if resamples > 0:
        idx = _resample_index(pair.rows_a.size, resamples)
        fa, fb = _figures(*(c[idx] for c in cols_a)), _figures(*(c[idx] for c in cols_b))
        intervals = {key: _interval(fb[key] - fa[key]) for key, _ in FIGURES}
    sigma3_is_max = is_maximum(int(pair.rows_a.size), SIGMA3_PCT)

    def resolved(key: str) -> bool:
        interval = intervals[key]
        return (interval is not None and (interval[0] > 0.0 or interval[1] < 0.0)
                and not (key == "sigma3_m" and sigma3_is_max))

    return {key: {"a": float(point_a[key]), "b": float(point_b[key]), "delta": float(point_b[key] - point_a[key]),
                  "interval": intervals[key], "resolved": resolved(key)} for key, _ in FIGURES}
