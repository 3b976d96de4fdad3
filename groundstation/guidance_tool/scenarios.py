"""Random thesis-style terminal-guidance problems and the two reference checks (section 4.4.3).

The thesis' Monte Carlo (Table 7) varies "all boundary conditions using Gaussian distributions"
around the geometry of Figs. 4-10/4-11 but gives no spreads. The spreads below are ours,
chosen so that the problems look like a TERGUID entry of a Space-Rider-class vehicle (T_m about
300 s from about 1.5 km at 4-5 m/s, airspeed 10-20 m/s, landing into the wind) and documented
here so that every figure can be reproduced. Randomness only through the caller's
``numpy.random.Generator``.

References for "which problems have a plan at all":

* :func:`family_reference` - a dense exhaustive scan of the thesis' family (every root of
  ``dt_tot = T_m`` over a dense ``tau_f`` scan for 41 values of ``psidot_f``), classified on a
  finer grid than the solver's;
* :func:`physical_limit` - the Dubins shortest path at ``turn_rate_deg_s`` (6.5 deg/s) is no
  longer than ``V T_m``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flightsw.guidance import direct_method as dm
from flightsw.guidance.cost import DEG, classify, cost_terms
from flightsw.guidance.dubins import shortest_length_m
from flightsw.guidance.params import GuidanceParams
from flightsw.guidance.problem import GuidanceProblem, StartState, TargetState
from flightsw.guidance.roots import refine_brackets


@dataclass(frozen=True)
class ScenarioSpread:
    """Gaussian spreads of the Monte Carlo problems (1 sigma unless said otherwise).

    Start position relative to the landing point, polar: range ~ N(range_mean_m, range_sigma_m)
    (folded to be positive), bearing uniform. Start heading ~ N(bearing to the target + 180 deg,
    heading_sigma_deg) (the vehicle usually flies downwind past the target after energy
    management, as in Figs. 4-10/4-11), target heading ~ N(0, target_heading_sigma_deg) (into
    the wind), airspeed ~ N(airspeed_mean_mps, airspeed_sigma_mps) clipped to [10, 20] m/s,
    T_m ~ N(maneuver_time_mean_s, maneuver_time_sigma_s), start heading rate
    ~ N(0, heading_rate_sigma_deg_s).
    """

    range_mean_m: float = 900.0
    range_sigma_m: float = 450.0
    heading_sigma_deg: float = 60.0
    target_heading_sigma_deg: float = 15.0
    airspeed_mean_mps: float = 15.0
    airspeed_sigma_mps: float = 1.5
    maneuver_time_mean_s: float = 300.0
    maneuver_time_sigma_s: float = 20.0
    heading_rate_sigma_deg_s: float = 0.5


def random_problem(rng: np.random.Generator, mode: str = "auto",
                   spread: ScenarioSpread = ScenarioSpread()) -> GuidanceProblem:
    """One random problem in the wind-fixed frame (no wind table)."""
    rng_m = abs(rng.normal(spread.range_mean_m, spread.range_sigma_m))
    bearing = rng.uniform(-np.pi, np.pi)                    # of the start as seen from the target
    north, east = rng_m * np.cos(bearing), rng_m * np.sin(bearing)
    to_target = np.arctan2(-east, -north)
    heading_i = to_target + np.pi + rng.normal(0.0, spread.heading_sigma_deg * DEG)
    heading_i = float(np.mod(heading_i + np.pi, 2 * np.pi) - np.pi)
    heading_f = float(rng.normal(0.0, spread.target_heading_sigma_deg * DEG))
    airspeed = float(np.clip(rng.normal(spread.airspeed_mean_mps, spread.airspeed_sigma_mps), 10.0, 20.0))
    t_m = float(max(rng.normal(spread.maneuver_time_mean_s, spread.maneuver_time_sigma_s), 60.0))
    rate_i = float(rng.normal(0.0, spread.heading_rate_sigma_deg_s) * DEG)
    return GuidanceProblem(StartState(float(north), float(east), heading_i, rate_i),
                           TargetState(0.0, 0.0, heading_f), airspeed, t_m, mode=mode)


def physical_limit(problem: GuidanceProblem, turn_rate_deg_s: float = 6.5) -> bool:
    """True when the Dubins shortest path at ``turn_rate_deg_s`` fits in ``V T_m`` (no wind)."""
    v = problem.airspeed_mps
    radius = v / (turn_rate_deg_s * DEG)
    length = shortest_length_m((problem.start.north_m, problem.start.east_m), problem.start.heading_rad,
                               (problem.target.north_m, problem.target.east_m), problem.target.heading_rad,
                               radius)
    return bool(length <= v * problem.maneuver_time)


def family_reference(problem: GuidanceProblem, params: GuidanceParams, tau_points: int = 512,
                     psidot_f_points: int = 41, oversample: int = 8) -> int:
    """Best class (0 optimal, 1 sub-optimal, 2 not acceptable) over a dense exhaustive scan of the
    thesis' family with ``|psidot_f| <= params.psidot_f_max_deg_s`` (no wind)."""
    v, t_m = problem.airspeed_mps, problem.maneuver_time
    nodes = problem.nodes or params.nodes
    u = dm.virtual_grid(nodes, oversample)
    pf = np.linspace(-1.0, 1.0, psidot_f_points) * params.psidot_f_max_deg_s * DEG
    p0 = np.array([problem.start.north_m, problem.start.east_m])
    pt = np.array([problem.target.north_m, problem.target.east_m])
    bc = dm.boundary_conditions(p0, problem.start.heading_rad, problem.start.heading_rate_rad_s, pt,
                                problem.target.heading_rad, pf, v)
    tau = t_m * np.geomspace(0.02, 8.0, tau_points)
    model = dm.ChordModel(bc, u, v)
    g = model.total_time_s(np.broadcast_to(tau, (pf.size, tau.size))) - t_m
    fi, ki = np.nonzero(np.sign(g[:, :-1]) != np.sign(g[:, 1:]))
    if fi.size == 0:
        return 2
    # the dense scan is the independent part; each bracket is refined to 1 us of dt_tot
    root, _ = refine_brackets(lambda x, rows: model.total_time_s(x, fi[rows]) - t_m, tau[ki], tau[ki + 1],
                              g[fi, ki], g[fi, ki + 1], tol=1e-6, iterations=200)
    coef = dm.coefficients(bc[fi], root)
    traj = dm.evaluate(coef, v, u, tau_f=root)
    terms = cost_terms(traj.north_m, traj.east_m, traj.total_time_s, traj.hdr_rad_s, traj.heading_rad[:, 0],
                       traj.heading_rad[:, -1], problem.start.heading_rad, problem.target.heading_rad, t_m,
                       params, problem.no_fly_zones)
    cls = classify(terms.time_error_s, terms.max_hdr_deg_s, terms.heading_error_i_rad,
                   terms.heading_error_f_rad, terms.nfz_hit, t_m, params)
    return int(cls.min())


def thesis_local_search(problem: GuidanceProblem, params: GuidanceParams, two_parameter: bool,
                        max_iterations: int = 50) -> int:
    """Class reached by the thesis' own optimiser: Nelder-Mead (``fminsearch``) on J (198), at most
    ``max_iterations`` iterations, from ``tau_f0 = (pi/2) * distance`` (182) and ``psidot_f0 = 0``.

    A reference for what the root enumeration of the solver gains; classified like the solver's
    candidates (evaluation grid, no wind). Returns 0 optimal, 1 sub-optimal, 2 not acceptable.
    """
    from scipy.optimize import minimize

    v, t_m = problem.airspeed_mps, problem.maneuver_time
    nodes = problem.nodes or params.nodes
    u = dm.virtual_grid(nodes, params.oversample)
    bases = dm.basis(u)[:2]
    p0 = np.array([problem.start.north_m, problem.start.east_m])
    pt = np.array([problem.target.north_m, problem.target.east_m])
    pf_max = params.psidot_f_max_deg_s * DEG

    def terms(x):
        tau = float(x[0])
        pf = float(np.clip(x[1], -pf_max, pf_max)) if two_parameter else 0.0
        bc = dm.boundary_conditions(p0, problem.start.heading_rad, problem.start.heading_rate_rad_s, pt,
                                    problem.target.heading_rad, pf, v)
        traj = dm.evaluate(dm.coefficients(bc, tau), v, u, tau_f=tau, bases=bases)
        return cost_terms(traj.north_m, traj.east_m, traj.total_time_s, traj.hdr_rad_s, traj.heading_rad[0],
                          traj.heading_rad[-1], problem.start.heading_rad, problem.target.heading_rad, t_m,
                          params, problem.no_fly_zones)

    x0 = [0.5 * np.pi * float(np.hypot(*(pt - p0))) or t_m] + ([0.0] if two_parameter else [])
    res = minimize(lambda x: float(terms(x).total), x0, method="Nelder-Mead",
                   options={"maxiter": max_iterations, "xatol": 1e-3, "fatol": 1e-6,
                            "initial_simplex": None if not two_parameter else
                            np.array([x0, [x0[0] * 1.05, 0.0], [x0[0], 0.5 * pf_max]])})
    t = terms(res.x)
    return int(classify(t.time_error_s, t.max_hdr_deg_s, t.heading_error_i_rad, t.heading_error_f_rad,
                        t.nfz_hit, t_m, params))
