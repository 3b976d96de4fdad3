"""``parafoil-guidance``: the terminal guidance generator as a command-line tool.

* ``parafoil-guidance solve [FILE|-]`` reads JSON Lines problems and writes one JSON Lines result
  per problem, in order. A bad line gives ``{"id", "error"}`` naming the field; the tool goes on
  and exits 2 at the end.
* ``parafoil-guidance sweep`` varies one boundary condition (thesis Figs. 4-4, 4-10, 4-11), draws
  the plans coloured by class and the max heading rate, missing time and final heading rate
  against the swept value (Figs. 4-12 to 4-14) to a PNG.
* ``parafoil-guidance mc --cases N --seed S`` runs the Monte Carlo of section 4.4.3 and prints the
  class table of Table 7 for SPO, TPO and auto with latency percentiles.

This module is the only impure part of the guidance package (files, stdout, clock).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from typing import Any, Sequence, TextIO

import numpy as np

from .cost import DEG
from .params import GuidanceParams
from .plan import Plan
from .problem import (MODES, CircleZone, GuidanceProblem, PolygonZone, StartState, TargetState,
                      WindTable)
from .solver import solve

#: Table 7 of the thesis (percent): optimal, sub-optimal, not acceptable.
THESIS_TABLE7 = {"spo": (43.16, 15.71, 41.13), "tpo": (85.35, 9.38, 5.27)}


class ProblemError(ValueError):
    """A problem line that cannot be used; the message names the field."""


# ----------------------------------------------------------------------------------------------
# parsing


def _number(obj: dict, key: str, where: str, *, required: bool = True, default: float | None = None,
            positive: bool = False) -> float | None:
    name = f"{where}{key}"
    if key not in obj:
        if required:
            raise ProblemError(f"{name}: missing")
        return default
    value = obj[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ProblemError(f"{name}: must be a number, got {type(value).__name__}")
    value = float(value)
    if not math.isfinite(value):
        raise ProblemError(f"{name}: must be finite")
    if positive and value <= 0.0:
        raise ProblemError(f"{name}: must be positive")
    return value


def _object(obj: dict, key: str, allowed: set[str], where: str = "") -> dict:
    if key not in obj:
        raise ProblemError(f"{where}{key}: missing")
    value = obj[key]
    if not isinstance(value, dict):
        raise ProblemError(f"{where}{key}: must be an object")
    unknown = sorted(set(value) - allowed)
    if unknown:
        raise ProblemError(f"{where}{key}.{unknown[0]}: unknown field")
    return value


_TOP = {"id", "start", "target", "airspeed_mps", "maneuver_time_s", "altitude_m", "sink_rate_mps",
        "wind", "no_fly_zones", "mode", "nodes"}


def parse_problem(obj: Any) -> GuidanceProblem:
    """Build a :class:`GuidanceProblem` from one decoded JSON problem (degrees in, radians inside).

    Raises :class:`ProblemError` naming the first bad field.
    """
    if not isinstance(obj, dict):
        raise ProblemError("problem: must be a JSON object")
    unknown = sorted(set(obj) - _TOP)
    if unknown:
        raise ProblemError(f"{unknown[0]}: unknown field")
    s = _object(obj, "start", {"north_m", "east_m", "heading_deg", "heading_rate_deg_s"})
    start = StartState(_number(s, "north_m", "start."), _number(s, "east_m", "start."),
                       _number(s, "heading_deg", "start.") * DEG,
                       _number(s, "heading_rate_deg_s", "start.", required=False, default=0.0) * DEG)
    t = _object(obj, "target", {"north_m", "east_m", "heading_deg"})
    target = TargetState(_number(t, "north_m", "target."), _number(t, "east_m", "target."),
                         _number(t, "heading_deg", "target.") * DEG)
    airspeed = _number(obj, "airspeed_mps", "", positive=True)
    t_m = _number(obj, "maneuver_time_s", "", required=False, positive=True)
    altitude = _number(obj, "altitude_m", "", required=False, positive=True)
    sink = _number(obj, "sink_rate_mps", "", required=False, positive=True)
    if t_m is None and (altitude is None or sink is None):
        missing = "maneuver_time_s" if altitude is None and sink is None else (
            "sink_rate_mps" if sink is None else "altitude_m")
        raise ProblemError(f"{missing}: missing (give maneuver_time_s, or altitude_m and sink_rate_mps)")
    wind = None
    if "wind" in obj:
        w = _object(obj, "wind", {"table"})
        table = w.get("table") if "table" in w else None
        if table is None:
            raise ProblemError("wind.table: missing")
        if not isinstance(table, list) or not table:
            raise ProblemError("wind.table: must be a non-empty list of [altitude_m, north_mps, east_mps]")
        rows = []
        for i, row in enumerate(table):
            if (not isinstance(row, list) or len(row) != 3
                    or any(isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x)
                           for x in row)):
                raise ProblemError(f"wind.table[{i}]: must be [altitude_m, north_mps, east_mps], finite numbers")
            rows.append(row)
        arr = np.array(rows, dtype=float)
        if np.any(np.diff(arr[:, 0]) <= 0.0):
            raise ProblemError("wind.table: altitudes must be strictly increasing")
        if sink is None:
            raise ProblemError("sink_rate_mps: missing (a wind table needs the sink rate)")
        wind = WindTable(arr[:, 0], arr[:, 1], arr[:, 2])
    zones = []
    if "no_fly_zones" in obj:
        if not isinstance(obj["no_fly_zones"], list):
            raise ProblemError("no_fly_zones: must be a list")
        for i, z in enumerate(obj["no_fly_zones"]):
            where = f"no_fly_zones[{i}]"
            if not isinstance(z, dict) or len(z) != 1 or not ({"polygon", "circle"} & set(z)):
                raise ProblemError(f"{where}: must be {{\"polygon\": [...]}} or {{\"circle\": {{...}}}}")
            if "polygon" in z:
                verts = z["polygon"]
                if (not isinstance(verts, list) or len(verts) < 3
                        or any(not isinstance(v, list) or len(v) != 2
                               or any(isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x)
                                      for x in v) for v in verts)):
                    raise ProblemError(f"{where}.polygon: must be at least three [north_m, east_m] pairs")
                zones.append(PolygonZone(tuple((float(v[0]), float(v[1])) for v in verts)))
            else:
                c = _object(z, "circle", {"north_m", "east_m", "radius_m"}, f"{where}.")
                zones.append(CircleZone(_number(c, "north_m", f"{where}.circle."),
                                        _number(c, "east_m", f"{where}.circle."),
                                        _number(c, "radius_m", f"{where}.circle.", positive=True)))
    mode = obj.get("mode", "auto") if "mode" in obj else "auto"
    if not isinstance(mode, str) or mode not in MODES:
        raise ProblemError(f"mode: must be one of {', '.join(MODES)}")
    nodes = None
    if "nodes" in obj:
        nodes = obj["nodes"]
        if isinstance(nodes, bool) or not isinstance(nodes, int) or nodes < 3 or nodes > 1000:
            raise ProblemError("nodes: must be an integer from 3 to 1000")
    try:
        return GuidanceProblem(start, target, airspeed, t_m, altitude, sink, wind, tuple(zones), mode, nodes)
    except (TypeError, ValueError) as exc:  # any remaining consistency rule of the dataclass
        raise ProblemError(str(exc)) from exc


def _json_params(plan: Plan) -> dict:
    out = {}
    for key, value in plan.params.items():
        if key == "coefficients":
            continue
        out[key] = value
    return out


def result_record(problem_id: Any, plan: Plan, step_s: float = 1.0) -> dict:
    """The JSON result of one solved problem: ``path`` in the wind-fixed frame, rows
    ``[t_s, north_m, east_m]``; with a wind table also ``path_ground`` over the ground."""
    path = plan.path_samples(step_s, "wf")
    out = {
        "id": problem_id,
        "status": plan.status,
        "method": plan.method,
        "fallback_used": plan.fallback_used,
        "solve_ms": round(plan.solve_ms, 4),
        "max_hdr_deg_s": round(plan.max_hdr_deg_s, 6),
        "maneuver_time_s": plan.maneuver_time_s,
        "path_time_s": plan.path_time_s,
        "params": _json_params(plan),
        "drift_ne_m": list(plan.drift_ne_m),
        "path": [[round(float(t), 4), round(float(n), 4), round(float(e), 4)] for t, n, e in path],
    }
    if plan.drift_ne_m != (0.0, 0.0):
        # with a wind table: the same samples over the ground (NED, origin at the landing point)
        out["path_ground"] = [[round(float(t), 4), round(float(n), 4), round(float(e), 4)]
                              for t, n, e in plan.path_samples(step_s, "ground")]
    return out


def _solve_stream(lines: TextIO, out: TextIO, params: GuidanceParams, step_s: float) -> int:
    bad = 0
    for raw in lines:
        if not raw.strip():
            continue
        problem_id = None
        try:
            try:
                obj = json.loads(raw)
            except json.JSONDecodeError as exc:
                raise ProblemError(f"line: not JSON ({exc.msg})") from exc
            if isinstance(obj, dict):
                problem_id = obj.get("id")
            problem = parse_problem(obj)
        except ProblemError as exc:
            bad += 1
            out.write(json.dumps({"id": problem_id, "error": str(exc)}) + "\n")
            out.flush()
            continue
        plan = solve(problem, params)
        out.write(json.dumps(result_record(problem_id, plan, step_s)) + "\n")
        out.flush()
    return 2 if bad else 0


# ----------------------------------------------------------------------------------------------
# mc


def _percent(statuses: Sequence[str], name: str) -> float:
    return 100.0 * sum(1 for s in statuses if s == name) / max(len(statuses), 1)


def run_mc(cases: int, seed: int, params: GuidanceParams, reference: bool, out: TextIO,
           spread_overrides: dict | None = None) -> dict:
    """Monte Carlo of section 4.4.3: class table for SPO, TPO, auto and latency percentiles."""
    from . import scenarios

    known = {f.name for f in dataclasses.fields(scenarios.ScenarioSpread)}
    unknown = sorted(set(spread_overrides or {}) - known)
    if unknown:
        raise KeyError(f"unknown spread field(s): {', '.join(unknown)}")
    spread = scenarios.ScenarioSpread(**(spread_overrides or {}))
    rng = np.random.default_rng(seed)
    problems = [scenarios.random_problem(rng, "auto", spread) for _ in range(cases)]
    physical = np.array([scenarios.physical_limit(p) for p in problems])
    summary: dict[str, Any] = {"cases": cases, "seed": seed, "spread": dataclasses.asdict(spread)}
    rows = {}
    for mode in ("spo", "tpo", "auto"):
        statuses, times, fallback = [], [], 0
        for p in problems:
            plan = solve(dataclasses.replace(p, mode=mode), params)
            statuses.append(plan.status)
            times.append(plan.solve_ms)
            fallback += plan.fallback_used
        t = np.array(times)
        st = np.array(statuses)
        rows[mode] = {
            "optimal": _percent(statuses, "optimal"), "suboptimal": _percent(statuses, "suboptimal"),
            "unacceptable": _percent(statuses, "unacceptable"), "backup": _percent(statuses, "backup"),
            "optimal_inside_physical_limit": 100.0 * float(np.mean(st[physical] == "optimal")) if physical.any() else float("nan"),
            "fallback": 100.0 * fallback / cases,
            "p50_ms": float(np.percentile(t, 50)), "p99_ms": float(np.percentile(t, 99)), "max_ms": float(t.max()),
        }
    summary["modes"] = rows
    summary["physical_limit_percent"] = 100.0 * float(physical.mean())
    if reference:
        fam = np.array([scenarios.family_reference(p, params) for p in problems])
        summary["family_reference"] = {"optimal": 100.0 * float(np.mean(fam == 0)),
                                       "suboptimal": 100.0 * float(np.mean(fam == 1)),
                                       "unacceptable": 100.0 * float(np.mean(fam == 2))}
        for name, two in (("thesis_fminsearch_spo", False), ("thesis_fminsearch_tpo", True)):
            cls = np.array([scenarios.thesis_local_search(p, params, two) for p in problems])
            summary[name] = {"optimal": 100.0 * float(np.mean(cls == 0)),
                             "suboptimal": 100.0 * float(np.mean(cls == 1)),
                             "unacceptable": 100.0 * float(np.mean(cls == 2))}
    w = out.write
    w(f"parafoil-guidance mc: {cases} problems, seed {seed} (spreads: flightsw/guidance/scenarios.py)\n")
    w(f"{'mode':<6}{'optimal %':>11}{'sub-opt %':>11}{'not acc %':>11}{'backup %':>10}"
      f"{'thesis T7 (opt/sub/not)':>26}{'opt|phys %':>12}{'fallback %':>12}{'p50 ms':>9}{'p99 ms':>9}{'max ms':>9}\n")
    for mode, r in rows.items():
        thesis = THESIS_TABLE7.get(mode)
        ref = f"{thesis[0]:.1f} / {thesis[1]:.1f} / {thesis[2]:.1f}" if thesis else "-"
        w(f"{mode:<6}{r['optimal']:>11.1f}{r['suboptimal']:>11.1f}{r['unacceptable']:>11.1f}{r['backup']:>10.1f}"
          f"{ref:>26}{r['optimal_inside_physical_limit']:>12.1f}{r['fallback']:>12.1f}"
          f"{r['p50_ms']:>9.2f}{r['p99_ms']:>9.2f}{r['max_ms']:>9.2f}\n")
    w(f"physical limit (Dubins at 6.5 deg/s no longer than V*T_m): {summary['physical_limit_percent']:.1f} % of problems\n")
    if reference:
        f = summary["family_reference"]
        w(f"exhaustive scan of the thesis family (|psidot_f| <= {params.psidot_f_max_deg_s} deg/s): "
          f"optimal {f['optimal']:.1f} %, sub-optimal {f['suboptimal']:.1f} %, not acceptable {f['unacceptable']:.1f} %\n")
        for name, label in (("thesis_fminsearch_spo", "SPO"), ("thesis_fminsearch_tpo", "TPO")):
            f = summary[name]
            w(f"thesis' local search (Nelder-Mead, 50 iterations, tau_f0 = pi/2 * distance), {label}: "
              f"optimal {f['optimal']:.1f} %, sub-optimal {f['suboptimal']:.1f} %, not acceptable {f['unacceptable']:.1f} %\n")
    return summary


# ----------------------------------------------------------------------------------------------
# sweep

_SWEEP_FIELDS = ("start.heading_deg", "start.north_m", "start.east_m", "start.heading_rate_deg_s",
                 "target.heading_deg", "target.north_m", "target.east_m", "airspeed_mps", "maneuver_time_s")

_DEFAULT_BASE = {"start": {"north_m": -800.0, "east_m": 600.0, "heading_deg": 180.0},
                 "target": {"north_m": 0.0, "east_m": 0.0, "heading_deg": 0.0},
                 "airspeed_mps": 15.0, "maneuver_time_s": 300.0}


def run_sweep(base: dict, field: str, values: np.ndarray, modes: Sequence[str], params: GuidanceParams,
              png: str | None, out: TextIO) -> dict:
    """Solve the base problem for each value of ``field``; optionally draw the figure."""
    results: dict[str, list[dict]] = {}
    for mode in modes:
        rows = []
        for v in values:
            obj = json.loads(json.dumps(base))
            section, _, key = field.rpartition(".")
            (obj[section] if section else obj)[key] = float(v)
            obj["mode"] = mode
            plan = solve(parse_problem(obj), params)
            rows.append({"value": float(v), "status": plan.status, "method": plan.method,
                         "max_hdr_deg_s": plan.max_hdr_deg_s,
                         "missing_time_s": plan.path_time_s - plan.maneuver_time_s,
                         "final_hdr_deg_s": float(plan.params.get("psidot_f_deg_s", 0.0)),
                         "north_m": plan.north_wf_m[::25].tolist(), "east_m": plan.east_wf_m[::25].tolist()})
        results[mode] = rows
        counts = {s: sum(r["status"] == s for r in rows) for s in ("optimal", "suboptimal", "unacceptable", "backup")}
        out.write(f"{mode}: " + ", ".join(f"{k} {v}/{len(rows)}" for k, v in counts.items()) + "\n")
    if png:
        _draw_sweep(results, field, png, base)
        out.write(f"wrote {png}\n")
    return results


def _draw_sweep(results: dict, field: str, png: str, base: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = {"optimal": "tab:green", "suboptimal": "gold", "unacceptable": "tab:red", "backup": "tab:purple"}
    modes = list(results)
    fig = plt.figure(figsize=(6 * len(modes), 14))
    grid = fig.add_gridspec(4, len(modes), height_ratios=[3, 1, 1, 1])
    for col, mode in enumerate(modes):
        ax = fig.add_subplot(grid[0, col])
        for r in results[mode]:
            ax.plot(r["east_m"], r["north_m"], color=colours[r["status"]], lw=0.7, alpha=0.8)
        ax.plot([base["start"]["east_m"]], [base["start"]["north_m"]], "bo")
        ax.plot([base["target"]["east_m"]], [base["target"]["north_m"]], "b*", ms=12)
        ax.set_aspect("equal")
        ax.set_title(f"{mode.upper()}: plans while {field} varies (green optimal, yellow sub-optimal, red not acceptable)", fontsize=8)
        ax.set_xlabel("east_m (wind-fixed)")
        ax.set_ylabel("north_m (wind-fixed)")
        x = [r["value"] for r in results[mode]]
        for row, (key, label, log) in enumerate((("max_hdr_deg_s", "max heading rate, deg/s", True),
                                                 ("missing_time_s", "missing time MT (204), s", False),
                                                 ("final_hdr_deg_s", "final heading rate, deg/s", False)), start=1):
            axr = fig.add_subplot(grid[row, col])
            y = np.array([max(r[key], 1e-3) if log else r[key] for r in results[mode]])
            axr.scatter(x, y, c=[colours[r["status"]] for r in results[mode]], s=8)
            axr.plot(x, y, color="0.6", lw=0.5)
            if log:
                axr.set_yscale("log")
            axr.set_ylabel(label, fontsize=8)
            axr.set_xlabel(field)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


# ----------------------------------------------------------------------------------------------
# entry point


def _load_params(path: str | None) -> GuidanceParams:
    if path is None:
        return GuidanceParams()
    with open(path, encoding="utf-8") as fh:
        return GuidanceParams.from_mapping(json.load(fh))


def main(argv: Sequence[str] | None = None) -> int:
    """``parafoil-guidance solve|sweep|mc``; returns the exit code (2 if any problem line was bad)."""
    parser = argparse.ArgumentParser(prog="parafoil-guidance", description="Parafoil terminal guidance generator (PGUI core)")
    parser.add_argument("--params", help="JSON file of guidance parameters (unknown keys are errors)")
    sub = parser.add_subparsers(dest="command", required=True)
    p_solve = sub.add_parser("solve", help="solve JSON Lines problems")
    p_solve.add_argument("file", nargs="?", default="-", help="JSON Lines file, or - for stdin")
    p_solve.add_argument("--step-s", type=float, default=1.0, help="path sample step in the output, s (<= 1)")
    p_mc = sub.add_parser("mc", help="Monte Carlo of section 4.4.3 (Table 7)")
    p_mc.add_argument("--cases", type=int, default=1000)
    p_mc.add_argument("--seed", type=int, default=0)
    p_mc.add_argument("--reference", action="store_true", help="also run the exhaustive family scan (slow)")
    p_mc.add_argument("--json", help="write the summary as JSON to this file")
    p_mc.add_argument("--spread", default="{}", help="JSON object overriding ScenarioSpread fields, e.g. '{\"range_mean_m\": 2500}'")
    p_sw = sub.add_parser("sweep", help="vary one boundary condition and plot (Figs. 4-4, 4-10 to 4-14)")
    p_sw.add_argument("--base", help="JSON file with one base problem (default: a 180-degree geometry)")
    p_sw.add_argument("--vary", default="start.heading_deg", choices=_SWEEP_FIELDS)
    p_sw.add_argument("--from", dest="start", type=float, default=0.0)
    p_sw.add_argument("--to", dest="stop", type=float, default=360.0)
    p_sw.add_argument("--steps", type=int, default=100)
    p_sw.add_argument("--modes", default="spo,tpo", help="comma-separated modes to compare")
    p_sw.add_argument("--png", default="guidance_sweep.png", help="output figure ('' for none)")
    args = parser.parse_args(argv)
    try:
        params = _load_params(args.params)
    except (OSError, KeyError, TypeError, ValueError) as exc:
        print(f"parafoil-guidance: bad --params: {exc}", file=sys.stderr)
        return 2
    if args.command == "solve":
        if not 0.0 < args.step_s <= 1.0:
            print("parafoil-guidance: --step-s must be in (0, 1]", file=sys.stderr)
            return 2
        if args.file == "-":
            return _solve_stream(sys.stdin, sys.stdout, params, args.step_s)
        with open(args.file, encoding="utf-8") as fh:
            return _solve_stream(fh, sys.stdout, params, args.step_s)
    if args.command == "mc":
        if args.cases < 1:
            print("parafoil-guidance: --cases must be positive", file=sys.stderr)
            return 2
        try:
            overrides = json.loads(args.spread)
            if not isinstance(overrides, dict):
                raise ValueError("--spread must be a JSON object")
            summary = run_mc(args.cases, args.seed, params, args.reference, sys.stdout, overrides)
        except (KeyError, TypeError, ValueError) as exc:
            print(f"parafoil-guidance: bad --spread: {exc}", file=sys.stderr)
            return 2
        if args.json:
            with open(args.json, "w", encoding="utf-8") as fh:
                json.dump(summary, fh, indent=2)
        return 0
    if args.command == "sweep":
        base = _DEFAULT_BASE
        if args.base:
            with open(args.base, encoding="utf-8") as fh:
                base = json.load(fh)
            parse_problem(base)
        modes = [m.strip() for m in args.modes.split(",") if m.strip()]
        if not modes or any(m not in MODES for m in modes):
            print(f"parafoil-guidance: --modes must be from {', '.join(MODES)}", file=sys.stderr)
            return 2
        run_sweep(base, args.vary, np.linspace(args.start, args.stop, max(args.steps, 1)), modes, params,
                  args.png or None, sys.stdout)
        return 0
    return 2  # pragma: no cover


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
