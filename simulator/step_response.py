"""Heading-rate step response of a vehicle: the 6DOF model against its linear models and a first-order lag.

``parafoil-sim step-response --vehicle NAME [--delta-a 1.0] [--duration 60] [--out-png F]
[--out-csv F]`` starts the 6DOF model in its straight-glide trim (``delta_s = 0``, still air,
sea level unless ``--rho``), steps the asymmetric deflection from 0 to ``delta_a`` at t = 0
and records the heading rate ``psi' = (sin(phi) q + cos(phi) r) / cos(theta)`` (eq. 5; deg/s,
NED, positive right) every frame. Beside it, from the same trim:

- the reduced linear model (phi, psi, p, r) of eq. (120) (central differences, the model the
  trackers use), heading rate ``psi' = A[psi, :] x``;
- the 9-state linear model of section 3.6.2 (central differences), ``psi'`` its third state rate;
- Jann's first-order turn-rate model (eq. 48, thesis reference [13]) twice: with the vehicle
  file's ``[reduced]`` gain and time constant (what the 3DOF/4DOF models fly) and as the
  least-squares fit of a first-order lag to the 6DOF curve (gain fixed to the steady turn).

Both linear models are discretised by zero-order hold at the frame period (exact for a
piecewise-constant deflection). Time constants printed: the 63.2 % rise time of each curve
(the definition of :func:`simulator.trim.fit_reduced_models`), the 6DOF settling time (5 %
band), the least-squares first-order ``T``, and the eigenvalues of the reduced model's
(phi, p, r) block. A response with a dip (roll-yaw coupling) is not first order: the 63 % rise,
the settling time and the LSQ ``T`` then say different things, and all three are printed.

:func:`heading_rate_step` is the pure core (no files); :func:`main` parses and writes.
"""

from __future__ import annotations

import argparse
import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

from links.deflection import SymAsym
from links.timebase import FRAME_PERIOD_S, frames_in
from simulator.linearize import numerical_9state, numerical_reduced, zoh
from simulator.trim import FIRST_ORDER_RISE, SEA_LEVEL_RHO_KGPM3, glide_start_state, turn_trim

DEFAULT_DELTA_A = 1.0
"""Step size of the asymmetric deflection (the ``[reduced]`` fit uses the full deflection)."""
DEFAULT_DURATION_S = 60.0
"""Length of the recorded response (s)."""
PSI_ROW_REDUCED = 1
"""Row of psi in the reduced (phi, psi, p, r) model."""
PHI_ROW = 0
"""Row of phi in both linear models."""
PSI_ROW_NINE = 2
"""Row of psi in the 9-state (phi, theta, psi, p, q, r, u, v, w) model."""
DELTA_A_INPUT = 1
"""Column of delta_a in the 9-state model's B (inputs delta_s, delta_a)."""
CSV_FIELDS = ("t_s", "hdr_6dof_deg_s", "hdr_reduced_deg_s", "hdr_nine_deg_s", "hdr_first_order_file_deg_s",
              "hdr_first_order_fit_deg_s", "phi_6dof_deg", "phi_reduced_deg")


@dataclass(frozen=True, slots=True)
class StepResponse:
    """Heading rate (deg/s) and roll (deg) after a ``delta_a`` step at t = 0, per model; time constants in s."""

    vehicle: str
    delta_a: float
    t_s: np.ndarray
    hdr_6dof_deg_s: np.ndarray
    hdr_reduced_deg_s: np.ndarray
    hdr_nine_deg_s: np.ndarray
    hdr_first_order_file_deg_s: np.ndarray
    hdr_first_order_fit_deg_s: np.ndarray
    phi_6dof_deg: np.ndarray
    phi_reduced_deg: np.ndarray
    steady_hdr_6dof_deg_s: float
    """The steady turn of the 6DOF model at this deflection (:func:`simulator.trim.turn_trim`)."""
    t63_6dof_s: float
    t_settle_6dof_s: float
    """Time after which the 6DOF heading rate stays within ``SETTLE_BAND`` of the steady turn."""
    t63_reduced_s: float
    t63_nine_s: float
    t_first_order_fit_s: float
    """Least-squares time constant of ``K (1 - exp(-t / T))`` on the 6DOF curve, K = the steady turn."""
    t_first_order_file_s: float
    """The vehicle file's ``[reduced] t_psi`` (eq. 48)."""
    reduced_poles_1_s: np.ndarray
    """Eigenvalues of the reduced model's (phi, p, r) block (1/s); psi is a pure integrator."""


def rise_time_s(t_s: np.ndarray, y: np.ndarray, final: float) -> float:
    """First time ``y`` reaches ``FIRST_ORDER_RISE * final`` (NaN if never, or if ``final`` is 0)."""
    if final == 0.0:
        return math.nan
    reached = np.nonzero(y / final >= FIRST_ORDER_RISE)[0]
    return float(t_s[reached[0]]) if reached.size else math.nan


FIT_GRID_POINTS = 200
"""Log-spaced time constants tried before the bounded refinement: the cost of a response with a
dip (roll-yaw coupling) has more than one local minimum in T."""


SETTLE_BAND = 0.05
"""Settling band of the heading rate about its steady value (fraction)."""


def settling_time_s(t_s: np.ndarray, y: np.ndarray, final: float, band: float = SETTLE_BAND) -> float:
    """Time after which ``y`` stays within ``band * |final|`` of ``final`` (NaN if it never does by the end)."""
    outside = np.nonzero(np.abs(y - final) > band * abs(final))[0]
    if outside.size == 0:
        return float(t_s[0])
    if outside[-1] == t_s.size - 1:
        return math.nan
    return float(t_s[outside[-1] + 1])


def first_order_fit_s(t_s: np.ndarray, y: np.ndarray, gain: float) -> float:
    """Time constant T (s) of the least-squares fit ``y ~ gain (1 - exp(-t / T))``, T in [one frame, duration].

    Global over the interval: the best of a log-spaced grid, refined by a bounded scalar search
    between its neighbours."""
    t_max = float(t_s[-1])

    def cost(tau: float) -> float:
        return float(np.sum((y - gain * (1.0 - np.exp(-t_s / tau))) ** 2))

    grid = np.geomspace(FRAME_PERIOD_S, t_max, FIT_GRID_POINTS)
    best = int(np.argmin([cost(tau) for tau in grid]))
    lo, hi = grid[max(best - 1, 0)], grid[min(best + 1, grid.size - 1)]
    return float(minimize_scalar(cost, bounds=(lo, hi), method="bounded", options={"xatol": 1e-4}).x)


def linear_step_rates(a: np.ndarray, b: np.ndarray, u: float, n_frames: int, rows: tuple[int, ...]) -> np.ndarray:
    """Rates ``(A x + B u)[rows]`` after each of ``n_frames`` ZOH frames from ``x = 0``; shape (n_frames, len(rows))."""
    ad, bd = zoh(a, b, FRAME_PERIOD_S)
    x = np.zeros(a.shape[0])
    out = np.empty((n_frames, len(rows)))
    for i in range(n_frames):
        x = ad @ x + bd[:, 0] * u
        out[i] = (a @ x + b[:, 0] * u)[list(rows)]
    return out


def heading_rate_step(model, delta_a: float = DEFAULT_DELTA_A, duration_s: float = DEFAULT_DURATION_S,
                      rho_kgpm3: float = SEA_LEVEL_RHO_KGPM3) -> StepResponse:
    """Step ``delta_a`` from the straight glide (``delta_s = 0``, still air) on the 6DOF ``model`` and its linear models."""
    if not 0.0 < abs(delta_a) <= 1.0:
        raise ValueError(f"delta_a must be in [-1, 1] and not 0, got {delta_a}")
    if not duration_s > FRAME_PERIOD_S:
        raise ValueError(f"duration must exceed one frame ({FRAME_PERIOD_S} s), got {duration_s}")
    p = model.params
    still = np.zeros(3)
    x = glide_start_state(model, rho_kgpm3)
    nine = numerical_9state(model, x, (0.0, 0.0), rho_kgpm3)
    reduced = numerical_reduced(nine)
    n = frames_in(duration_s)
    t = FRAME_PERIOD_S * np.arange(1, n + 1)
    hdr = np.empty(n)
    phi = np.empty(n)
    command = SymAsym(0.0, delta_a)
    for i in range(n):
        x = model.step(x, FRAME_PERIOD_S, command, still, rho_kgpm3)
        roll, pitch = x[3], x[4]
        q, r = x[10], x[11]
        hdr[i] = (math.sin(roll) * q + math.cos(roll) * r) / math.cos(pitch)
        phi[i] = roll
    red = linear_step_rates(reduced.a, reduced.b, delta_a, n, (PSI_ROW_REDUCED,))[:, 0]
    red_phi = np.empty(n)
    ad, bd = zoh(reduced.a, reduced.b, FRAME_PERIOD_S)
    xr = np.zeros(4)
    for i in range(n):
        xr = ad @ xr + bd[:, 0] * delta_a
        red_phi[i] = xr[PHI_ROW]
    b9 = nine.b[:, DELTA_A_INPUT:DELTA_A_INPUT + 1]
    nine_hdr = linear_step_rates(nine.a, b9, delta_a, n, (PSI_ROW_NINE,))[:, 0]
    steady = turn_trim(model, 0.0, delta_a, rho_kgpm3).heading_rate_rad_s
    hdr_deg, red_deg, nine_deg = np.degrees(hdr), np.degrees(red), np.degrees(nine_hdr)
    steady_deg = math.degrees(steady)
    t_fit = first_order_fit_s(t, hdr_deg, steady_deg)
    file_gain = math.degrees(p.k_psi_rad_s) * delta_a
    keep = [0, 2, 3]
    return StepResponse(
        vehicle=p.name, delta_a=delta_a, t_s=t, hdr_6dof_deg_s=hdr_deg, hdr_reduced_deg_s=red_deg,
        hdr_nine_deg_s=nine_deg,
        hdr_first_order_file_deg_s=file_gain * (1.0 - np.exp(-t / p.t_psi_s)),
        hdr_first_order_fit_deg_s=steady_deg * (1.0 - np.exp(-t / t_fit)),
        phi_6dof_deg=np.degrees(phi), phi_reduced_deg=np.degrees(red_phi),
        steady_hdr_6dof_deg_s=steady_deg,
        t63_6dof_s=rise_time_s(t, hdr_deg, steady_deg),
        t_settle_6dof_s=settling_time_s(t, hdr_deg, steady_deg),
        t63_reduced_s=rise_time_s(t, red_deg, float(red_deg[-1])),
        t63_nine_s=rise_time_s(t, nine_deg, float(nine_deg[-1])),
        t_first_order_fit_s=t_fit, t_first_order_file_s=p.t_psi_s,
        reduced_poles_1_s=np.linalg.eigvals(reduced.a[np.ix_(keep, keep)]),
    )


def write_csv(resp: StepResponse, path: Path) -> None:
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(CSV_FIELDS)
        for i in range(resp.t_s.size):
            writer.writerow([f"{getattr(resp, name)[i]:.6g}" for name in CSV_FIELDS])


def write_png(resp: StepResponse, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax_phi) = plt.subplots(2, 1, figsize=(7.5, 6.5), sharex=True)
    ax.plot(resp.t_s, resp.hdr_6dof_deg_s, "k-", lw=2, label=f"6DOF (63 % at {resp.t63_6dof_s:.2f} s)")
    ax.plot(resp.t_s, resp.hdr_reduced_deg_s, "C0--", label=f"reduced linear (phi, psi, p, r) ({resp.t63_reduced_s:.2f} s)")
    ax.plot(resp.t_s, resp.hdr_nine_deg_s, "C2:", label=f"9-state linear ({resp.t63_nine_s:.2f} s)")
    ax.plot(resp.t_s, resp.hdr_first_order_fit_deg_s, "C1-.",
            label=f"first order, LSQ fit T = {resp.t_first_order_fit_s:.2f} s")
    ax.plot(resp.t_s, resp.hdr_first_order_file_deg_s, "C3-", lw=0.8,
            label=f"eq. 48, file [reduced] T = {resp.t_first_order_file_s:.2f} s")
    ax.set_ylabel("heading rate (deg/s)")
    ax.set_title(f"{resp.vehicle}: delta_a step 0 -> {resp.delta_a:g} from the straight glide")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax_phi.plot(resp.t_s, resp.phi_6dof_deg, "k-", lw=2, label="6DOF")
    ax_phi.plot(resp.t_s, resp.phi_reduced_deg, "C0--", label="reduced linear")
    ax_phi.set_xlabel("time after the step (s)")
    ax_phi.set_ylabel("roll (deg)")
    ax_phi.grid(True, alpha=0.3)
    ax_phi.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def summary(resp: StepResponse) -> str:
    poles = ", ".join(f"{z.real:.3f}{z.imag:+.3f}j" if abs(z.imag) > 1e-9 else f"{z.real:.3f}"
                      for z in sorted(resp.reduced_poles_1_s, key=lambda z: z.real))
    return (f"{resp.vehicle}: delta_a {resp.delta_a:g}, steady heading rate {resp.steady_hdr_6dof_deg_s:.3f} deg/s; "
            f"63 % rise 6DOF {resp.t63_6dof_s:.2f} s (within {100 * SETTLE_BAND:.0f} % after "
            f"{resp.t_settle_6dof_s:.2f} s), reduced linear {resp.t63_reduced_s:.2f} s, 9-state "
            f"{resp.t63_nine_s:.2f} s; first-order LSQ T {resp.t_first_order_fit_s:.2f} s (file t_psi "
            f"{resp.t_first_order_file_s:.2f} s); reduced (phi, p, r) poles {poles} 1/s")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="parafoil-sim step-response",
        description="Heading-rate response to an asymmetric-deflection step from the straight glide: the 6DOF model "
                    "against its reduced and 9-state linear models and Jann's first-order model (eq. 48).")
    parser.add_argument("--vehicle", required=True, help="vehicle name (simulator/vehicles/<name>.toml) or a .toml path")
    parser.add_argument("--delta-a", type=float, default=DEFAULT_DELTA_A, help="step size, in [-1, 1] (default %(default)s)")
    parser.add_argument("--duration", type=float, default=DEFAULT_DURATION_S, help="recorded time, s (default %(default)s)")
    parser.add_argument("--rho", type=float, default=SEA_LEVEL_RHO_KGPM3, help="air density, kg/m^3 (default ISA sea level)")
    parser.add_argument("--out-png", type=Path, default=None, help="PNG to write (default: <vehicle>_step.png)")
    parser.add_argument("--out-csv", type=Path, default=None, help="CSV to write (default: <vehicle>_step.csv)")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``parafoil-sim step-response``; returns the process exit code."""
    from simulator.vehicle_tool import run_on_vehicle

    args = build_parser().parse_args(argv)
    outcome = run_on_vehicle("parafoil-sim step-response", args.vehicle, args.rho,
                             lambda model: heading_rate_step(model, args.delta_a, args.duration, args.rho))
    if isinstance(outcome, int):
        return outcome
    params, resp = outcome
    out_png = args.out_png if args.out_png is not None else Path(f"{params.name}_step.png")
    out_csv = args.out_csv if args.out_csv is not None else Path(f"{params.name}_step.csv")
    write_csv(resp, out_csv)
    write_png(resp, out_png)
    print(summary(resp))
    print(f"wrote {out_png} and {out_csv}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
