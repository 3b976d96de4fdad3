"""One protocol for the trajectory trackers of PCON (thesis chapter 5, Fig. 5-3; issue 10 item 1).

A tracker takes, every 25 Hz frame, the navigation state and the plan's reference window on the
control grid (:class:`TrackerInput`) and returns the asymmetric deflection and the heading-rate
target handed to PCON's original rate-to-deflection conversion (:class:`TrackerOutput`).

Reference window: ``hdg_ref_rad`` holds ``H_p + 1`` air headings (rad from north, any
wrapping), sample ``j`` is the plan ``j`` control steps after the vehicle's place on the plan now
(sample 0); the caller pads past the plan's end (with its last heading). ``hdr_ref_rad_s`` is the
matching heading rate (finite differences, eq. 189).

Headings wrap: :func:`relative_window` unwraps the window about the current heading (sample 0
within +-pi of it, each later sample within +-pi of the one before), so a window crossing north
never makes a 360 deg error. The model-based trackers then work with the heading state set to 0
(the models are heading-invariant, ``linear_model``).

NaN policy (all trackers): a non-finite number in the navigation fields a tracker reads, in the
window or in the time raises ``ValueError`` naming it, *before* any internal state changes (the
flight executive catches it as a core fault; the next good frame is served as if the bad one had
not happened). Finite but extreme values are made harmless: rates are clipped to
``rate_limit_deg_s``, angles are wrapped, so no output is ever NaN or out of range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from flightsw.control.hdr_conversion import HdrConversion
from links.messages import NavState

TWO_PI = 2.0 * math.pi


@dataclass(slots=True)  # a per-frame input record: not frozen (a frozen one costs ~6x to build, 25 times a second)
class TrackerInput:
    """One frame's input. ``t_s``: frame time (s); ``nav``: navigation state; ``hdg_ref_rad``:
    ``H_p + 1`` reference air headings (rad from north); ``hdr_ref_rad_s``: their heading rates (rad/s)."""

    t_s: float
    nav: NavState
    hdg_ref_rad: np.ndarray
    hdr_ref_rad_s: np.ndarray


@dataclass(frozen=True, slots=True)
class TrackerOutput:
    """``delta_a`` in [-delta_a_max, delta_a_max] (positive turns right); ``hdr_cmd_rad_s``: the
    heading-rate target for PCON (Fig. 5-3); ``saturated``: the command sits on a bound;
    ``fallback``: the MPC flew the saturated LQR command this frame."""

    delta_a: float
    hdr_cmd_rad_s: float
    saturated: bool
    fallback: bool = False


@runtime_checkable
class Tracker(Protocol):
    """A trajectory tracker: ``update`` once per frame, ``reset`` at a new flight or phase."""

    name: str
    hdr: HdrConversion
    """The delta_a -> heading-rate conversion of its output (PCON inverts the same one)."""

    def update(self, inp: TrackerInput) -> TrackerOutput: ...

    def reset(self) -> None: ...


def wrap_pi(angle_rad: float) -> float:
    """``angle`` wrapped into [-pi, pi] (rad); finite for any finite input."""
    return math.remainder(angle_rad, TWO_PI)


def heading_error_rad(ref_rad: float, psi_rad: float) -> float:
    """``wrap(ref - psi)`` (rad), each wrapped first: finite for any finite pair."""
    return wrap_pi(wrap_pi(ref_rad) - wrap_pi(psi_rad))


def check_window(inp: TrackerInput, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """The two reference arrays as float arrays of ``samples`` entries, or ``ValueError``."""
    hdg = np.asarray(inp.hdg_ref_rad, dtype=float)
    hdr = np.asarray(inp.hdr_ref_rad_s, dtype=float)
    if hdg.shape != (samples,) or hdr.shape != (samples,):
        raise ValueError(f"the reference window must hold H_p + 1 = {samples} samples, "
                         f"got hdg {hdg.shape} and hdr {hdr.shape}")
    if not (np.isfinite(hdg).all() and np.isfinite(hdr).all()):
        raise ValueError("the reference window holds a non-finite heading or heading rate")
    if not math.isfinite(inp.t_s):
        raise ValueError(f"non-finite frame time t_s = {inp.t_s!r}")
    return hdg, hdr


def relative_window(hdg_ref_rad: np.ndarray, psi_rad: float) -> np.ndarray:
    """The window as heading *errors* about ``psi_rad`` (rad), unwrapped: sample 0 is
    ``wrap(ref_0 - psi)``, each later one adds the wrapped step from the sample before."""
    wrapped = np.remainder(hdg_ref_rad, TWO_PI)  # first, so that no difference of finite headings overflows
    steps = np.remainder(np.diff(wrapped) + math.pi, TWO_PI) - math.pi
    out = np.empty_like(wrapped)
    out[0] = heading_error_rad(float(hdg_ref_rad[0]), psi_rad)
    np.cumsum(steps, out=out[1:])
    out[1:] += out[0]
    return out


def check_finite_state(x: np.ndarray, names: tuple[str, ...]) -> None:
    """``ValueError`` naming the first non-finite model state."""
    if not np.isfinite(x).all():
        bad = [n for n, v in zip(names, x) if not math.isfinite(v)]
        raise ValueError(f"non-finite navigation input for state(s) {bad}")


def sanitise_state(x: np.ndarray, names: tuple[str, ...], heading_index: int, rate_limit_rad_s: float) -> np.ndarray:
    """The model state relative to the current heading: heading 0, angles wrapped, rates clipped
    to +-``rate_limit_rad_s`` (in place, returned)."""
    for j, name in enumerate(names):
        if j == heading_index:
            x[j] = 0.0
        elif name in ("phi", "theta"):
            x[j] = wrap_pi(x[j])
        else:
            x[j] = min(rate_limit_rad_s, max(-rate_limit_rad_s, x[j]))
    return x
