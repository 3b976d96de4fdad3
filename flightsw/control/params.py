"""Every gain, weight, horizon, bound and budget of the trajectory trackers (PCON, thesis ch. 5).

One frozen dataclass, :class:`TrackerParams`, in the style of ``flightsw/guidance/params.py``:
build it from a mapping with :meth:`TrackerParams.from_mapping` (unknown keys rejected, named);
each field carries ``unit`` and ``doc`` in its metadata (``fields_table()`` lists them).

The defaults are tuned for the vehicle that flies, with the trackers standing on its fitted
(phi, psi, p, r) model (GncConfig.tracker_model 1, flightsw/control/heading_model_data.py): in
closed loop on the 6DOF, on a tuning plan other than the benchmark's
(tests/benchmarks/test_bench_tracking_6dof.py; README, trajectory tracking). The first-order
fields ``k_psi_deg_s``/``t_psi_s`` are the model when none is given (GncConfig.tracker_model 0
passes the config's gain and time constant). tests/flightsw/control/test_trackers_step.py steps
fast and slow first-order plants and the fitted model.
"""

from __future__ import annotations

from dataclasses import dataclass

from flightsw.paramtable import ParamTable, param as _p
from links.timebase import FRAME_HZ

HDR_CONVERSIONS = ("model", "lut")


@dataclass(frozen=True)
class TrackerParams(ParamTable):
    """Parameters of the PID, LQR and MPC trackers (thesis sections 5.1-5.3, 6.3)."""

    WHAT = "tracker"  # names the record in messages (not a field: no annotation)

    # --- timing and horizon (sections 5.3, 6.3) ---
    control_rate_hz: float = _p(FRAME_HZ, "Hz", "rate of the tracker and of its reference window (the PGNC frame, links/timebase.py); the model is discretised at 1/rate", low=0.0, low_open=True)
    horizon_steps: int = _p(30, "1", "prediction horizon H_p in control steps (section 5.3: 30); the reference window holds H_p + 1 samples", low=1, high=200)

    # --- the linear model (first-order, eq. 48/49; the default when no model is given) ---
    k_psi_deg_s: float = _p(6.806, "deg/s", "first-order model gain K: steady heading rate at delta_a = 1 (space_rider_class.toml [reduced])", low=0.0, low_open=True)
    t_psi_s: float = _p(0.08, "s", "first-order model time constant T of the heading rate (space_rider_class.toml [reduced])", low=0.0, low_open=True)

    # --- command bounds (eqs. 210-211) ---
    delta_a_max: float = _p(1.0, "1", "bound on |delta_a| (eq. 210), also the saturation of PID and LQR", low=0.0, high=1.0, low_open=True)
    delta_a_step_max: float = _p(0.04, "1/step", "MPC bound on |delta_a(k+1) - delta_a(k)| per control step (eq. 211), the step from the last applied command included; 0.04 at 25 Hz is 1.0/s, the two winches' 0.5 stroke/s in opposition", low=0.0, low_open=True)

    # --- LQR / MPC cost (eqs. 207, 221) ---
    q_hdg_per_rad2: float = _p(1.0, "1/rad^2", "Q: weight of each squared heading error over the horizon (Q = q I, eq. 207)", low=0.0, low_open=True)
    r_delta_a: float = _p(0.1, "1", "R: weight of each squared delta_a over the horizon (R = r I, eq. 207)", low=0.0, low_open=True)
    r_reference_ff: float = _p(1.0, "1", "R weighs (U - f U_turn) instead of U (eq. 207): U_turn the steady-turn deflection of the reference heading rate, f this fraction. 0 is eq. 207 as printed (the tracker then lags a steady turn: 1-2 deg at 5 deg/s); 1 weighs only the deflection beyond what the planned turn needs", low=0.0, high=1.0)
    terminal_weight: float = _p(3.0, "1", "scale of the terminal cost (x_N - x_ref)^T P (x_N - x_ref), P from the discrete Riccati equation with the same Q (on the heading) and R: the infinite-horizon cost-to-go beyond H_p; 0 gives eq. (224) exactly. Needed when H_p (1.2 s) is shorter than the turn-rate response (a big canopy)", low=0.0)

    # --- PID (section 5.1, Fig. 5-2) ---
    pid_kp_per_rad: float = _p(12.0, "1/rad", "PID proportional gain on the heading error", low=0.0)
    pid_ki_per_rad_s: float = _p(0.05, "1/(rad s)", "PID integral gain on the heading error", low=0.0)
    pid_kd_s_per_rad: float = _p(6.0, "s/rad", "PID derivative gain on the heading-rate error (finite-difference reference rate, eq. 189, minus the measured rate)", low=0.0)
    pid_k_ff: float = _p(1.0, "1", "PID feed-forward: fraction of the steady-turn deflection of the reference heading rate (delta_a = hdr_ref / K)", low=0.0)
    pid_integral_max: float = _p(0.3, "1", "anti-windup: bound on |ki * integral| (a share of delta_a); the integrator is also frozen while the output saturates in the same direction (clamping)", low=0.0)
    pid_dt_max_s: float = _p(0.2, "s", "largest time step the PID integrates in one frame (a gap in the frames is not integrated beyond it); a repeated or backwards time integrates nothing", low=0.0, low_open=True)

    # --- input plausibility ---
    rate_limit_deg_s: float = _p(120.0, "deg/s", "measured and reference rates (heading rate, body rates) are clipped to +-this before use: keeps extreme navigation values finite through the gains", low=0.0, low_open=True)

    # --- MPC solver (OSQP) ---
    mpc_time_limit_s: float = _p(0.004, "s", "OSQP's own time_limit per solve: beyond it the frame falls back on the saturated LQR command (counted); 0 disables it. With a limit, OSQP's iterations (hence the last bits of delta_a) depend on the machine's load: set 0 where runs must replay bit for bit (max_iter then bounds the work)", low=0.0)
    mpc_max_iter: int = _p(1000, "1", "OSQP max_iter per solve (status max-iter -> LQR fallback); the benchmark plan needs up to ~700 on a few frames (a 30 deg step into the bounds), 25 at p50", low=1)
    mpc_eps_abs: float = _p(1e-4, "1", "OSQP absolute tolerance (delta_a units)", low=0.0, low_open=True)
    mpc_eps_rel: float = _p(1e-4, "1", "OSQP relative tolerance", low=0.0, low_open=True)
    mpc_adaptive_rho_interval: int = _p(25, "iterations", "OSQP adaptive-rho interval; fixed (not OSQP's time-based 0) so that a solve does not depend on the machine's speed and lockstep stays repeatable", low=1)

    # --- heading-rate conversion (section 5.3, Fig. 5-3) ---
    hdr_conversion: str = _p("model", "-", "how delta_a becomes the heading-rate target handed to PCON: 'model' (the state-space model one step ahead, the thesis' choice) or 'lut' (delta_a -> steady heading rate table)", choices=HDR_CONVERSIONS)

    def __post_init__(self) -> None:
        self.check_fields()

    @property
    def dt_s(self) -> float:
        """Control step (s)."""
        return 1.0 / self.control_rate_hz
