"""Independent checks of a returned plan, written from the issue's definitions only.

They read nothing but the plan's sampled path (t, north, east in the wind-fixed frame) and the
problem, and rebuild the class of section 4.4 (with ERRATA) from it.
"""

from __future__ import annotations

import math

import numpy as np

DEG = math.pi / 180.0


def wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def path_metrics(plan, step_s: float = 1.0) -> dict:
    rows = plan.path_samples(step_s, "wf")
    t, n, e = rows[:, 0], rows[:, 1], rows[:, 2]
    dn, de = np.diff(n), np.diff(e)
    chord_heading = np.arctan2(de, dn)
    rates = wrap(np.diff(chord_heading)) / (0.5 * (np.diff(t)[1:] + np.diff(t)[:-1]))
    return {
        "t": t, "north": n, "east": e,
        "start": (n[0], e[0]), "end": (n[-1], e[-1]),
        "heading_first": chord_heading[0], "heading_last": chord_heading[-1],
        "path_time": t[-1], "length": float(np.hypot(dn, de).sum()),
        "max_rate_deg_s": float(np.max(np.abs(rates))) / DEG if rates.size else 0.0,
    }


def independent_class(plan, problem, air_start, tr_max=0.01, lim1=7.0, lim2=10.0, heading_tol_deg=20.0):
    """Return (class, metrics, margin_ok). ``margin_ok`` is False when a figure sits so close to a
    threshold that sampling differences could legitimately flip the class."""
    m = path_metrics(plan)
    t_m = problem.maneuver_time
    tr = abs(m["path_time"] - t_m) / t_m
    err_i = abs(wrap(m["heading_first"] - problem.start.heading_rad)) / DEG
    err_f = abs(wrap(m["heading_last"] - problem.target.heading_rad)) / DEG
    rate = m["max_rate_deg_s"]
    if tr >= tr_max or rate >= lim2 or err_i > heading_tol_deg or err_f > heading_tol_deg:
        cls = "unacceptable"
    elif rate >= lim1:
        cls = "suboptimal"
    else:
        cls = "optimal"
    margin_ok = (abs(rate - lim1) > 0.3 and abs(rate - lim2) > 0.3 and abs(tr - tr_max) > 2e-4
                 and abs(err_i - heading_tol_deg) > 2 and abs(err_f - heading_tol_deg) > 2)
    return cls, m, margin_ok
