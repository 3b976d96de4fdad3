"""Terminal guidance solver: SPO, TPO, auto, the curvature-bounded fallback and the backup.

Public API (what the flight software's guidance slot calls)::

    solve(problem: GuidanceProblem, params: GuidanceParams, previous: Plan | None = None) -> Plan

How the non-convexity of the thesis' cost is handled (issue 4, item 7). The thesis minimised
J (198) with ``fminsearch`` from ``tau_f0 = (pi/2) * distance`` and reports that the local
search misses solutions and that the plan jumps between shapes. Here:

1. *Enumerate, don't descend.* With the nodes fixed, ``dt_tot(tau_f)`` (eq. 180) is a smooth
   scalar function. It is evaluated on a log-spaced scan of ``tau_f`` (vectorised over the whole
   scan, and over a grid of ``psidot_f`` for TPO), every sign change of ``dt_tot - T_m`` is
   bracketed and refined by a vectorised Illinois (regula falsi) iteration, so *every* root in
   the scanned range is found, not the one nearest a guess. The scan uses the N thesis nodes
   (cheap); the roots are refined on the evaluation grid (N nodes refined ``oversample`` times),
   where time (178-180), heading (187) and rate (189) are computed. Each root is a member with
   zero time error; the best class wins, then the lowest J (198), then (near-equal set, see 3)
   the smallest |psidot_f|, then the lowest max heading rate. The chosen member is resampled
   to the control rate and classified again on that sequence (the class reported is the class
   of what the tracker gets).
2. *TPO* does the same for each scanned ``psidot_f`` (roots form curves in the
   ``(tau_f, psidot_f)`` plane) and then refines ``psidot_f`` on a local grid around the best
   root, following the root.
3. *Stability* (Fig. 6-7, the plan jumping between shapes). With the plan in force passed as
   ``previous``: (a) among near-equal candidates (same class, J within ``J_TIE_S2``, max rate
   within ``tie_rate_deg_s`` of the best) the one whose path is closest to it (RMS distance over
   the remaining time) is taken; (b) TPO also scans the previous plan's ``psidot_f`` and a local
   grid around its ``(tau_f, psidot_f)``, so the branch in force is always among the candidates
   (continuation); (c) auto first tries the stage that made the plan in force (hysteresis), and
   prefers the fallback to a *new* family plan that is optimal by less than
   ``auto_margin_deg_s`` (such a plan turns sub-optimal at the next re-plan and would jump);
   (d) the fallback keeps the lengthened path closest to the previous plan, and re-planning
   along a fallback path reproduces it (sub-paths of shortest paths are shortest).
4. *Determinism.* Fixed grids, fixed iteration counts and a stable sort: same input, same plan.

What closes the gap of the family (issue 4, item 7): when neither SPO nor TPO gives an optimal
member and ``params.use_fallback`` is set, auto flies a Dubins path with the
``fallback_turn_rate_deg_s`` radius lengthened to ``V * T_m`` (see
:func:`flightsw.guidance.dubins.lengthened_paths`); ``Plan.fallback_used`` flags it.

The core is pure; the only clock read is ``time.perf_counter`` for ``Plan.solve_ms``.
"""

from __future__ import annotations

import functools
import itertools
import math
import time
from dataclasses import dataclass, replace

import numpy as np

from links.angles import angle_diff_rad, wrap_pi

from . import direct_method as dm
from .backup import point_to_target, precheck
from .cost import CLASSES, DEG, classify, cost_terms
from .dubins import lengthened_paths, loitered_paths
from .params import GuidanceParams
from .plan import Plan, time_base
from .problem import GuidanceProblem
from .roots import refine_brackets
from .wind_frame import drift_ne_m, ground_track_ne_m
from .zones import crosses_any_zone


#: Two members whose J (198) differ by less than this (s^2, i.e. under a second of time error)
#: are equally good for the selection.
J_TIE_S2 = 0.25


@dataclass(frozen=True, eq=False)
class _Context:
    """A problem moved into the wind-fixed frame, with its grids."""

    p0: np.ndarray          # air start (north_m, east_m)
    psi_i: float            # rad
    r_i: float              # rad/s
    pf: np.ndarray          # target (north_m, east_m)
    psi_f: float            # rad
    v: float                # airspeed, m/s
    t_m: float              # maneuver time, s
    zones: tuple
    params: GuidanceParams
    nodes: int
    u: np.ndarray           # evaluation grid in u = tau/tau_f
    u_nodes: np.ndarray     # the N nodes (173)-(175)
    chord_fine: np.ndarray  # np.diff(basis(u)).T, (6, M-1)
    chord_nodes: np.ndarray  # the same on the nodes
    phi: np.ndarray         # basis values on u, (M, 6)
    dphi: np.ndarray        # their derivatives in u, (M, 6)
    drift: np.ndarray       # (north_m, east_m) wind drift, eq. (200)
    problem: GuidanceProblem

    @functools.cached_property
    def bc_ends(self) -> np.ndarray:
        """Boundary conditions (2, 6) of the ends (psidot_f = 0), computed once per solve when needed."""
        return dm.boundary_conditions(self.p0, self.psi_i, self.r_i, self.pf, self.psi_f, 0.0, self.v)


@functools.lru_cache(maxsize=32)
def _grids(nodes: int, oversample: int) -> tuple[np.ndarray, ...]:
    """Evaluation grid, node grid and their basis matrices (read-only, cached: pure functions of
    the two integers)."""
    u = dm.virtual_grid(nodes, oversample)
    u_nodes = dm.virtual_grid(nodes, 1)
    phi, dphi, _ = dm.basis(u)
    out = (u, u_nodes, np.diff(phi, axis=0).T.copy(), np.diff(dm.basis(u_nodes)[0], axis=0).T.copy(), phi, dphi)
    for arr in out:
        arr.setflags(write=False)
    return out


@functools.lru_cache(maxsize=64)
def _spaced(kind: str, start: float, stop: float, num: int) -> np.ndarray:
    """``np.linspace`` (``kind`` "lin") or ``np.geomspace`` ("geom") of ``(start, stop, num)``,
    read-only and cached: the scans use the same few grids on every solve."""
    out = (np.linspace if kind == "lin" else np.geomspace)(start, stop, num)
    out.setflags(write=False)
    return out


def _context(problem: GuidanceProblem, params: GuidanceParams) -> _Context:
    nodes = problem.nodes if problem.nodes is not None else params.nodes
    start = np.array([problem.start.north_m, problem.start.east_m])
    if problem.wind is not None:
        drift = drift_ne_m(problem.wind, problem.descent_altitude_m, float(problem.sink_rate_mps),
                           problem.wind_bias_ne_mps, problem.wind_bias_correlation_m)
    else:
        drift = np.zeros(2)
    u, u_nodes, chord_fine, chord_nodes, phi, dphi = _grids(nodes, params.oversample)
    return _Context(start + drift, problem.start.heading_rad, problem.start.heading_rate_rad_s,
                    np.array([problem.target.north_m, problem.target.east_m]), problem.target.heading_rad,
                    float(problem.airspeed_mps), problem.maneuver_time, problem.no_fly_zones, params,
                    nodes, u, u_nodes, chord_fine, chord_nodes, phi, dphi, drift, problem)


# ----------------------------------------------------------------------------------------------
# root enumeration


def _bc(ctx: _Context, psidot_f) -> np.ndarray:
    """Boundary conditions ``(..., 2, 6)`` of the context for final heading rates ``psidot_f``
    (rad/s): ``dm.boundary_conditions``, the ends' part computed once per solve."""
    return dm.with_final_rates(ctx.bc_ends, ctx.psi_f, psidot_f, ctx.v)


def _roots(ctx: _Context, psidot_f: np.ndarray, tau_grid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All roots of ``dt_tot(tau_f; psidot_f) = T_m`` bracketed on ``tau_grid`` for each psidot_f.

    ``tau_grid`` is (K,) shared, or (F, K) per psidot_f. Returns flat arrays ``(tau_f, psidot_f)``;
    also includes, per psidot_f, the scan point of smallest |time error| (a member to report
    when no root exists).
    """
    params = ctx.params
    psidot_f = np.asarray(psidot_f, dtype=float)
    bc = _bc(ctx, psidot_f)
    grid = np.broadcast_to(tau_grid, (len(psidot_f), np.shape(tau_grid)[-1]))
    # scan on the N nodes (cheap), refine on the evaluation grid (the time that is reported)
    poly = dm.coefficient_polynomial(bc)
    coarse = dm.ChordModel(bc, ctx.u_nodes, ctx.v, ctx.chord_nodes, poly) if ctx.params.oversample > 1 else None
    model = dm.ChordModel(bc, ctx.u, ctx.v, ctx.chord_fine, poly)
    g = (coarse or model).total_time_s(grid) - ctx.t_m       # (F, K)
    lo_neg = (g[:, :-1] <= 0.0) & (g[:, 1:] > 0.0)
    lo_pos = (g[:, :-1] >= 0.0) & (g[:, 1:] < 0.0)
    fi, ki = np.nonzero(lo_neg | lo_pos)
    best_k = np.argmin(np.abs(g), axis=1)
    extra_tau = grid[np.arange(len(psidot_f)), best_k]
    if fi.size == 0:
        return extra_tau, psidot_f
    a, b = grid[fi, ki].copy(), grid[fi, ki + 1].copy()
    if coarse is not None:
        # the node time is slightly shorter than the refined one: move the bracket ends onto the
        # refined function, widening by one scan cell where the sign no longer changes
        k_lo = np.maximum(ki - 1, 0)
        k_hi = np.minimum(ki + 2, grid.shape[1] - 1)
        fa = model.total_time_s(a, fi) - ctx.t_m
        fb = model.total_time_s(b, fi) - ctx.t_m
        same = np.sign(fa) == np.sign(fb)
        if np.any(same):
            a2, b2 = grid[fi, k_lo], grid[fi, k_hi]
            fa2 = model.total_time_s(a2, fi) - ctx.t_m
            fb2 = model.total_time_s(b2, fi) - ctx.t_m
            use_lo = same & (np.sign(fa2) != np.sign(fb))
            use_hi = same & ~use_lo & (np.sign(fb2) != np.sign(fa))
            a, fa = np.where(use_lo, a2, a), np.where(use_lo, fa2, fa)
            b, fb = np.where(use_hi, b2, b), np.where(use_hi, fb2, fb)
            keep = ~same | use_lo | use_hi
            a, b, fa, fb, fi = a[keep], b[keep], fa[keep], fb[keep], fi[keep]
            if fi.size == 0:
                return extra_tau, psidot_f
    else:
        fa, fb = g[fi, ki].copy(), g[fi, ki + 1].copy()
    sub = model.rows(fi)

    def time_error_s(tau: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """dt_tot - T_m of the brackets ``rows`` at ``tau`` (all of them in order: no gather)."""
        return (sub if rows.size == fi.size else sub.rows(rows)).row_time_s(tau) - ctx.t_m

    b, _ = refine_brackets(time_error_s, a, b, fa, fb, tol=params.root_tol_s, iterations=params.root_iterations)
    return np.concatenate([b, extra_tau]), np.concatenate([psidot_f[fi], psidot_f])


@dataclass(frozen=True, eq=False)
class _Candidates:
    tau: np.ndarray
    psidot_f: np.ndarray
    cls: np.ndarray
    cost: np.ndarray
    max_rate: np.ndarray
    traj: dm.Trajectories


def _evaluate(ctx: _Context, tau: np.ndarray, psidot_f: np.ndarray) -> _Candidates:
    ok = np.isfinite(tau) & (tau > 0.0)
    tau, psidot_f = tau[ok], psidot_f[ok]
    # stable order (tau, psidot_f), duplicates (same root found twice) removed
    kt, kp = np.round(tau, 6), np.round(psidot_f / DEG, 9)
    srt = np.lexsort((kp, kt))
    dup = np.zeros(srt.size, dtype=bool)
    dup[1:] = (kt[srt][1:] == kt[srt][:-1]) & (kp[srt][1:] == kp[srt][:-1])
    order = np.sort(srt[~dup])
    tau, psidot_f = tau[order], psidot_f[order]
    bc = _bc(ctx, psidot_f)
    coef = dm.coefficients(bc, tau)
    traj = dm.evaluate(coef, ctx.v, ctx.u, tau_f=tau, bases=(ctx.phi, ctx.dphi))
    zone_ne = None
    if ctx.zones and ctx.problem.wind is not None:
        g = _ground(ctx, traj.time_s, np.stack([traj.north_m, traj.east_m], -1))
        zone_ne = (g[..., 0], g[..., 1])
    terms = cost_terms(traj.north_m, traj.east_m, traj.total_time_s, traj.hdr_rad_s,
                       traj.heading_rad[:, 0], traj.heading_rad[:, -1], ctx.psi_i, ctx.psi_f,
                       ctx.t_m, ctx.params, ctx.zones, zone_ne)
    cls = classify(terms.time_error_s, terms.max_hdr_deg_s, terms.heading_error_i_rad,
                   terms.heading_error_f_rad, terms.nfz_hit, ctx.t_m, ctx.params)
    return _Candidates(tau, psidot_f, cls, terms.total, terms.max_hdr_deg_s, traj)


def _ground(ctx: _Context, t_s: np.ndarray, air_ne_m: np.ndarray) -> np.ndarray:
    """Ground positions of air positions flown at plan times (identity without wind)."""
    problem = ctx.problem
    if problem.wind is None:
        return air_ne_m
    return ground_track_ne_m(t_s, air_ne_m, problem.wind, problem.descent_altitude_m, float(problem.sink_rate_mps),
                             problem.wind_bias_ne_mps, problem.wind_bias_correlation_m)


def _distance_to_previous(ctx: _Context, traj: dm.Trajectories, idx: np.ndarray, previous: Plan) -> np.ndarray:
    """RMS distance (m) between candidate paths and the previous plan over the remaining time."""
    elapsed = max(previous.maneuver_time_s - ctx.t_m, 0.0)
    t = traj.time_s[idx] + elapsed
    pn = np.interp(t, previous.t_s, previous.north_wf_m)
    pe = np.interp(t, previous.t_s, previous.east_wf_m)
    return np.sqrt(np.mean((traj.north_m[idx] - pn) ** 2 + (traj.east_m[idx] - pe) ** 2, axis=-1))


def _select(ctx: _Context, cand: _Candidates, previous: Plan | None) -> int:
    """Index of the chosen candidate.

    Best class first, then J (198) within ``J_TIE_S2`` of the lowest; among those, the
    near-equal set is the members whose max heading rate is within ``tie_rate_deg_s`` of the
    lowest. From the near-equal set: the one closest to ``previous`` when given, else the
    smallest |psidot_f| (the smoothest arrival, psidot_f = 0 being the thesis' own condition 138),
    then the lowest rate; remaining ties by scan order (deterministic)."""
    best_cls = cand.cls.min()
    idx = np.nonzero(cand.cls == best_cls)[0]
    j = cand.cost[idx]
    idx = idx[j <= j.min() + J_TIE_S2]
    rate = cand.max_rate[idx]
    near = idx[rate <= rate.min() + ctx.params.tie_rate_deg_s]
    if previous is not None and near.size > 1 and previous.t_s.size > 1:
        d = _distance_to_previous(ctx, cand.traj, near, previous)
        return int(near[np.argmin(d)])
    order = np.lexsort((cand.max_rate[near], np.round(np.abs(cand.psidot_f[near]) / DEG, 9)))
    return int(near[order[0]])


def _tau_grid(ctx: _Context) -> np.ndarray:
    p = ctx.params
    return ctx.t_m * _spaced("geom", p.tau_min_ratio, p.tau_max_ratio, p.tau_scan_points)


def _spo(ctx: _Context) -> _Candidates:
    tau, pf = _roots(ctx, np.array([0.0]), _tau_grid(ctx))
    return _evaluate(ctx, tau, pf)


def _tpo(ctx: _Context, previous: Plan | None, refine: bool = True) -> _Candidates:
    p = ctx.params
    pf_max = p.psidot_f_max_deg_s * DEG
    pf_grid = _spaced("lin", -pf_max, pf_max, p.psidot_f_scan_points) if p.psidot_f_scan_points > 1 else np.array([0.0])
    scan = pf_grid
    prev_pf = _previous_psidot_f(previous)
    if prev_pf is not None and abs(prev_pf) <= pf_max and not np.any(np.isclose(pf_grid, prev_pf)):
        # continuation: the branch of the plan in force is scanned too
        scan = np.append(pf_grid, prev_pf)
    tau, pf = _roots(ctx, scan, _tau_grid(ctx))
    cand = _evaluate(ctx, tau, pf)
    step = (pf_grid[1] - pf_grid[0]) if pf_grid.size > 1 else pf_max
    if prev_pf is not None and p.psidot_f_refine_iterations > 0 and pf_max > 0.0:
        # continuation: follow the branch of the plan in force on a local grid around it
        prev_tau = float(previous.params["tau_f_s"]) * ctx.t_m / max(previous.maneuver_time_s, 1e-9)
        local_pf = np.clip(prev_pf + _spaced("lin", -step, step, 2 * p.psidot_f_refine_iterations + 1), -pf_max, pf_max)
        tau2, pf2 = _roots(ctx, local_pf, prev_tau * _spaced("geom", 0.8, 1.25, 9))
        cand = _merge(cand, _evaluate(ctx, tau2, pf2))
    return _tpo_refine(ctx, cand) if refine else cand


def _tpo_refine(ctx: _Context, cand: _Candidates) -> _Candidates:
    """Refine psidot_f on a local grid (one scan step either side) around the best-class member
    of lowest heading rate, following its root; only when the scan found no optimal member (the
    refinement can only move the class)."""
    p = ctx.params
    pf_max = p.psidot_f_max_deg_s * DEG
    best_cls = cand.cls.min()
    if p.psidot_f_refine_iterations == 0 or pf_max == 0.0 or best_cls == 0:
        return cand
    step = 2.0 * pf_max / (p.psidot_f_scan_points - 1) if p.psidot_f_scan_points > 1 else pf_max
    in_cls = np.nonzero(cand.cls == best_cls)[0]
    k = int(in_cls[np.argmin(cand.max_rate[in_cls])])
    local_pf = np.clip(cand.psidot_f[k] + _spaced("lin", -step, step, 2 * p.psidot_f_refine_iterations + 1),
                       -pf_max, pf_max)
    tau2, pf2 = _roots(ctx, local_pf, cand.tau[k] * _spaced("geom", 0.8, 1.25, 9))
    return _merge(cand, _evaluate(ctx, tau2, pf2))


def _previous_psidot_f(previous: Plan | None) -> float | None:
    if previous is None or previous.method not in ("spo", "tpo"):
        return None
    return float(previous.params["psidot_f_deg_s"]) * DEG


def _merge(a: _Candidates, b: _Candidates) -> _Candidates:
    if b.tau.size == 0:
        return a
    ta, tb = a.traj, b.traj
    traj = dm.Trajectories(ta.u, *(np.concatenate([getattr(ta, n), getattr(tb, n)])
                                   for n in ("north_m", "east_m", "heading_rad", "dt_s", "time_s",
                                             "total_time_s", "hdr_rad_s")))
    return _Candidates(*(np.concatenate([getattr(a, n), getattr(b, n)])
                         for n in ("tau", "psidot_f", "cls", "cost", "max_rate")), traj)


# ----------------------------------------------------------------------------------------------
# plans


def _rates(t: np.ndarray, hdg: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (hdg[1:] - hdg[:-1]) / (t[1:] - t[:-1])    # np.diff, without its wrapper
    r = np.where(np.isfinite(r), r, 0.0)
    return np.concatenate([r, r[-1:]]) if r.size else np.zeros_like(t)


def _unwrap(hdg: np.ndarray) -> np.ndarray:
    """Continuous headings (rad): the first one, then the first plus the wrapped differences."""
    if hdg.size < 2:
        return hdg
    if math.isfinite(hdg[0]) and (hdg == hdg[0]).all():
        # a constant heading (Point to Target): its differences wrap to 0.0 exactly, so the
        # sum is hdg[0] + 0.0 everywhere, without the long modulo
        out = np.full_like(hdg, hdg[0] + 0.0)
        out[0] = hdg[0]
        return out
    return np.concatenate([hdg[:1], hdg[0] + np.cumsum(wrap_pi(hdg[1:] - hdg[:-1]))])


def _eval_times(path_time: float, params: GuidanceParams) -> np.ndarray:
    """Times at which the analytic path is evaluated before resampling to the control rate."""
    return time_base(path_time, min(params.plan_eval_hz, params.control_rate_hz), params.max_plan_samples)


def _finish(ctx: _Context, method: str, t_eval: np.ndarray, n_eval: np.ndarray, e_eval: np.ndarray,
            hdg_eval: np.ndarray, path_time: float, params_out: dict, cost: float, fallback: bool,
            started: float, mode: str, flags: dict, nodes=None, status: str | None = None) -> Plan:
    """Resample an evaluated path to the control rate, classify it on that sequence, wrap it up."""
    t = time_base(path_time, ctx.params.control_rate_hz, ctx.params.max_plan_samples)
    if t_eval.size == t.size and np.array_equal(t_eval, t):
        n_wf, e_wf, hdg = n_eval, e_eval, _unwrap(hdg_eval)
    else:
        n_wf = np.interp(t, t_eval, n_eval)
        e_wf = np.interp(t, t_eval, e_eval)
        hdg = np.interp(t, t_eval, _unwrap(hdg_eval))
    hdr = _rates(t, hdg)
    max_rate = float(np.max(np.abs(hdr[:-1]))) / DEG if t.size > 2 else float(np.abs(hdr).max()) / DEG
    time_error = path_time - ctx.t_m
    ground = _ground(ctx, t, np.stack([n_wf, e_wf], -1))
    n_g, e_g = ground[:, 0], ground[:, 1]
    if status is None:
        hit = bool(crosses_any_zone(n_g, e_g, ctx.zones)) if ctx.zones else False
        err_i = angle_diff_rad(hdg[0], ctx.psi_i)
        err_f = angle_diff_rad(hdg[-1], ctx.psi_f)
        status = CLASSES[int(classify(time_error, max_rate, err_i, err_f, hit, ctx.t_m, ctx.params))]
        flags = dict(flags, nfz_hit=hit)
    node_kw = {}
    if nodes is not None:
        node_kw = dict(zip(("node_t_s", "node_north_wf_m", "node_east_wf_m", "node_hdg_rad", "node_hdr_rad_s"), nodes))
    return Plan(status=status, method=method, maneuver_time_s=ctx.t_m, path_time_s=float(path_time),
                time_ratio=abs(time_error) / ctx.t_m, max_hdr_deg_s=max_rate, t_s=t, north_wf_m=n_wf,
                east_wf_m=e_wf, north_m=n_g, east_m=e_g, hdg_rad=hdg, hdr_rad_s=hdr,
                drift_ne_m=(float(ctx.drift[0]), float(ctx.drift[1])), params=params_out, cost=float(cost),
                solve_ms=(time.perf_counter() - started) * 1e3, fallback_used=fallback, mode=mode,
                flags=flags, **node_kw)


def _family_plan(ctx: _Context, cand: _Candidates, k: int, method: str, started: float, mode: str) -> Plan:
    tau, pf = float(cand.tau[k]), float(cand.psidot_f[k])
    coef = dm.coefficients(_bc(ctx, pf), tau)
    traj = dm.evaluate(coef, ctx.v, ctx.u, tau_f=tau, bases=(ctx.phi, ctx.dphi))
    path_time = float(traj.total_time_s)
    t = _eval_times(path_time, ctx.params)
    n, e, hdg, _ = dm.evaluate_dense(coef, ctx.u, traj.time_s, t)
    os_ = ctx.params.oversample
    node_t = traj.time_s[::os_]
    node_hdg = _unwrap(traj.heading_rad[::os_])
    with np.errstate(divide="ignore", invalid="ignore"):
        node_hdr = np.diff(node_hdg) / np.diff(node_t)          # eq. (189) on the N nodes
    nodes = (node_t, traj.north_m[::os_], traj.east_m[::os_], node_hdg, np.concatenate([[ctx.r_i], node_hdr]))
    out = {"tau_f_s": tau, "psidot_f_deg_s": pf / DEG, "coefficients": coef.tolist(),
           "candidates": int(cand.tau.size)}
    return _finish(ctx, method, t, n, e, hdg, path_time, out, float(cand.cost[k]), False, started, mode,
                   {"scan_class": CLASSES[int(cand.cls[k])]}, nodes)


def _plan_distance(ctx: _Context, t: np.ndarray, n: np.ndarray, e: np.ndarray, previous: Plan) -> float:
    """RMS distance (m) between a sampled path and the previous plan over the remaining time."""
    elapsed = max(previous.maneuver_time_s - ctx.t_m, 0.0)
    pn = np.interp(t + elapsed, previous.t_s, previous.north_wf_m)
    pe = np.interp(t + elapsed, previous.t_s, previous.east_wf_m)
    return float(np.sqrt(np.mean((n - pn) ** 2 + (e - pe) ** 2)))


def _path_class(ctx: _Context, path, hdg: np.ndarray, path_time: float) -> int:
    """Class index (0 optimal) of a lengthened Dubins path (``path``, a
    :class:`~flightsw.guidance.dubins.SegmentPath`) sampled with headings ``hdg`` (rad).

    The test of :func:`_finish` without resampling: the heading rate of arcs and straights is
    ``V / R`` or 0 (the control-rate sequence interpolates the samples, so its rates are that
    or averages of it), the start and end headings are the samples', the time error the
    path's. A path that passes here fails in :func:`_finish` only on a no-fly zone that the
    control-rate resampling touches (a finer polyline than the evaluation samples)."""
    turning = any(s.kind != "S" and s.length_m > 0.0 for s in path.segments)
    max_rate = ctx.v / path.radius_m / DEG if turning else 0.0
    err_i = angle_diff_rad(float(hdg[0]), ctx.psi_i)
    err_f = angle_diff_rad(float(hdg[-1]), ctx.psi_f)
    return int(classify(path_time - ctx.t_m, max_rate, err_i, err_f, False, ctx.t_m, ctx.params))


def wind_margin_mps(t_s: np.ndarray, north_m: np.ndarray, east_m: np.ndarray, path_time_s: float,
                    target_ne_m, airspeed_mps: float, guard_s: float) -> float:
    """The wind margin of an air path (m/s, wind-fixed frame): over its samples more than
    ``guard_s`` before its end, the least ``(V T_rem - d) / T_rem``, where ``T_rem`` is the
    time still to fly and ``d`` the straight distance to the target. It is the steady extra
    headwind the vehicle could meet from that sample on and still reach the target; 0 where
    the path is a straight line at the target (a long final flown from downwind), and 0 when
    no sample is that far from the end."""
    rem_s = path_time_s - np.asarray(t_s, dtype=float)
    far = rem_s > guard_s
    if not far.any():
        return 0.0
    d_m = np.hypot(np.asarray(north_m)[far] - target_ne_m[0], np.asarray(east_m)[far] - target_ne_m[1])
    return float(np.min((airspeed_mps * rem_s[far] - d_m) / rem_s[far]))


def _fallback_plan(ctx: _Context, started: float, mode: str, previous: Plan | None = None) -> Plan | None:
    """The curvature-bounded fallback (beyond the thesis): the first optimal lengthened Dubins
    path clear of the no-fly zones; with a previous plan, the closest of the first
    ``fallback_candidates`` such paths (continuity between re-plans). With
    ``params.fallback_margin_guard_s`` > 0, the one of most :func:`wind_margin_mps` of the first
    ``fallback_candidates`` (the first of equals), with or without a previous plan; with
    ``params.fallback_margin_floor_mps`` > 0 as well, the usual choice among those of at least
    that margin, and the one of most margin only when none has it.

    Candidates are judged on their evaluation samples (:func:`_path_class`, the distance to
    the previous plan); only the one chosen is resampled to the control rate (:func:`_finish`)
    and, should that show a zone hit after all, the next closest is taken."""
    p = ctx.params
    radius = ctx.v / (p.fallback_turn_rate_deg_s * DEG)
    with_previous = previous is not None and previous.t_s.size >= 2
    by_margin = p.fallback_margin_guard_s > 0.0
    floor = p.fallback_margin_floor_mps
    if by_margin and floor > 0.0 and not with_previous:  # the path flown without the guard, if it has the margin
        usual = _fallback_plan(replace(ctx, params=p.replace(fallback_margin_guard_s=0.0)), started, mode)
        if usual is None or wind_margin_mps(usual.t_s, usual.north_wf_m, usual.east_wf_m, usual.path_time_s, ctx.pf,
                                            ctx.v, p.fallback_margin_guard_s) >= floor:
            return usual
    compare = with_previous or by_margin
    candidates: list[tuple[float, float, np.ndarray, np.ndarray, np.ndarray, np.ndarray, object]] = []

    def finish(path_time, t, n, e, hdg, path) -> Plan:
        out = {"radius_m": radius, "word": path.word,
               "segments": [[s.kind, s.length_m] for s in path.segments]}
        return _finish(ctx, "dubins", t, n, e, hdg, path_time, out, 0.0, True, started, mode, {})

    # with a previous plan several paths are compared: all families at once (same paths)
    paths = ((1, path) for path in lengthened_paths(ctx.p0, ctx.psi_i, ctx.pf, ctx.psi_f, radius, ctx.v * ctx.t_m,
                                                    rel_tol=p.fallback_length_tol, batch=compare))
    if p.fallback_loiter_radii > 0.0:  # paths that spend the excess near the end first, before any usual one
        near = ((0, path) for path in loitered_paths(ctx.p0, ctx.psi_i, ctx.pf, ctx.psi_f, radius, ctx.v * ctx.t_m,
                                                     p.fallback_loiter_radii * radius, ctx.r_i,
                                                     rel_tol=p.fallback_length_tol))
        paths = itertools.chain(near, paths)
    for tier, path in paths:
        path_time = path.length_m / ctx.v
        t = _eval_times(path_time, p)
        n, e, hdg = path.sample(ctx.v * t)
        if ctx.zones:
            g = _ground(ctx, t, np.stack([n, e], -1))
            if crosses_any_zone(g[:, 0], g[:, 1], ctx.zones):
                continue
        if _path_class(ctx, path, hdg, path_time) != 0:
            continue
        if not compare:
            plan = finish(path_time, t, n, e, hdg, path)
            if plan.status == "optimal":
                return plan
            continue
        if by_margin:
            margin = wind_margin_mps(t, n, e, path_time, ctx.pf, ctx.v, p.fallback_margin_guard_s)
            if floor > 0.0 and margin >= floor:  # the usual order among those over the floor
                key = (tier, 0, _plan_distance(ctx, t, n, e, previous) if with_previous else 0.0)
            else:
                key = (tier, 1, -margin)
        else:
            key = (tier, _plan_distance(ctx, t, n, e, previous))
        candidates.append((key, path_time, t, n, e, hdg, path))
        if len(candidates) >= p.fallback_candidates:
            break
    for _, *sampled in sorted(candidates, key=lambda c: c[0]):   # stable: the first of equals
        plan = finish(*sampled)
        if plan.status == "optimal":
            return plan
    return None


def _backup_plan(ctx: _Context, started: float, mode: str, flags: dict) -> Plan:
    t, n, e, hdg, path_time = point_to_target(ctx.p0, ctx.pf, ctx.psi_i, ctx.v, ctx.params.control_rate_hz,
                                              ctx.params.max_plan_samples)
    return _finish(ctx, "point_to_target", t, n, e, hdg, path_time, {}, float("nan"), False, started, mode,
                   flags, status="backup")


def _rank(plan: Plan) -> tuple:
    return (CLASSES.index(plan.status) if plan.status in CLASSES else 3, plan.cost)


def _auto(ctx: _Context, previous: Plan | None, started: float) -> Plan:
    """Auto mode: the thesis' strategy (SPO, then TPO when SPO is not optimal), then the fallback.

    Hysteresis against branching: when the plan in force came from TPO or from the fallback and
    that stage still gives an optimal plan, it is tried first (TPO's candidates include SPO's),
    so a re-plan does not hop to another shape only because an earlier stage also succeeds.
    """
    params = ctx.params
    stages = ["spo", "tpo"] + (["dubins"] if params.use_fallback else [])
    if previous is not None and previous.method in stages and previous.method != "spo":
        stages.remove(previous.method)
        stages.insert(0, previous.method)
        if previous.method == "tpo":
            stages.remove("spo")
    pending: list[tuple[_Candidates, int, str]] = []
    thin: Plan | None = None       # optimal, but closer to psidot_lim1 than the auto margin
    limit = params.psidot_lim1_deg_s - params.auto_margin_deg_s
    for stage in stages:
        if stage == "dubins":
            plan = _fallback_plan(ctx, started, "auto", previous)
            if plan is not None:
                return plan
            continue
        # with the fallback still to come, TPO's local refinement waits until it is needed
        fallback_left = "dubins" in stages[stages.index(stage):]
        cand = _spo(ctx) if stage == "spo" else _tpo(ctx, previous, refine=not fallback_left)
        k = _select(ctx, cand, previous)
        if cand.cls[k] == 0:
            plan = _family_plan(ctx, cand, k, stage, started, "auto")
            if plan.status == "optimal":
                if plan.max_hdr_deg_s < limit or (previous is not None and previous.method == stage):
                    return plan
                thin = thin or plan
        pending.append((cand, k, stage))
    if thin is not None:
        return thin
    # nothing optimal so far: TPO with its refinement (it includes SPO's candidates)
    scanned = [c for c, _, stage in pending if stage == "tpo"]
    cand = _tpo_refine(ctx, scanned[0]) if scanned else _tpo(ctx, previous)
    pending = [(c, k, stage) for c, k, stage in pending if stage != "tpo"]
    pending.append((cand, _select(ctx, cand, previous), "tpo"))
    if cand.cls[pending[-1][1]] == 0:
        plan = _family_plan(ctx, cand, pending[-1][1], "tpo", started, "auto")
        if plan.status == "optimal":
            return plan
    # nothing optimal: the best family member found (TPO's candidates include SPO's)
    plans = [_family_plan(ctx, cand, k, stage, started, "auto") for cand, k, stage in pending if stage == "tpo"]
    return min(plans, key=_rank)


def solve(problem: GuidanceProblem, params: GuidanceParams, previous: Plan | None = None) -> Plan:
    """Plan the terminal-guidance trajectory for ``problem`` (thesis ch. 4 and 6.1).

    ``problem.mode``: ``"spo"`` (tau_f only, psidot_f = 0), ``"tpo"`` (tau_f and psidot_f in
    ``+-psidot_f_max``) or ``"auto"`` (SPO; TPO when SPO is not optimal; then, if
    ``params.use_fallback``, the lengthened Dubins path when TPO is not optimal either).
    The feasibility pre-check (227) runs first: when ``T_vertical < T_horizontal + margin`` the
    Point-to-Target backup (6.1.2) is returned with status ``"backup"``.
    ``previous`` (the plan in force) breaks ties between near-equal candidates and, in auto,
    puts the stage that made it first (hysteresis against branching, Fig. 6-7).
    Deterministic; pure apart from measuring ``solve_ms``.
    """
    started = time.perf_counter()
    ctx = _context(problem, params)
    mode = problem.mode
    ok, t_vert, t_horiz = precheck(ctx.p0, ctx.pf, ctx.v, ctx.t_m, params.precheck_margin_s, params.tr_max)
    flags = {"t_vertical_s": t_vert, "t_horizontal_s": t_horiz}
    if not ok:
        return _backup_plan(ctx, started, mode, dict(flags, precheck_ok=False))
    best: Plan | None = None
    if mode == "spo":
        cand = _spo(ctx)
        best = _family_plan(ctx, cand, _select(ctx, cand, previous), "spo", started, mode)
    elif mode == "tpo":
        cand = _tpo(ctx, previous)
        best = _family_plan(ctx, cand, _select(ctx, cand, previous), "tpo", started, mode)
    else:
        best = _auto(ctx, previous, started)
    flags = dict(best.flags, **flags)
    # restamp the solve time so that it covers everything that ran
    return Plan(**{**best.__dict__, "flags": flags, "solve_ms": (time.perf_counter() - started) * 1e3})
