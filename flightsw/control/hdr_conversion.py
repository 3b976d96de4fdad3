"""Heading-rate target from delta_a (thesis section 5.3, Figs. 5-3 and 5-4; issue 10 item 5).

PCON is not bypassed (Fig. 5-3): the tracker's delta_a becomes the heading-rate (HDR) target of
PCON's original rate loop. Two conversions, selectable by name (:func:`make_hdr_conversion`):

- ``"model"`` (:class:`ModelHdr`, the thesis' choice): "the current state x and the output
  delta_a of the LQR within the linearised state-space system". We take the model's heading
  rate one control step ahead, ``c_rate @ (Ad x + Bd delta_a)``: it starts from the current rate
  and moves toward the steady rate of delta_a with the model's dynamics, which is the initial
  transient Fig. 5-4 shows for the model-based curve (it starts from a null HDR), and it is
  what the vehicle can actually do in the next frame.
- ``"lut"`` (:class:`LookupHdr`): a table ``delta_a -> steady heading rate`` from open-loop
  runs (Fig. 3-3), linearly interpolated and clipped at its ends; it ignores the state
  (Fig. 5-4: it jumps at once to the steady rate of delta_a).

Both take ``x`` relative to the current heading (heading state 0), as the trackers hold it.

PCON turns the (saturated) heading-rate target back into a deflection with the *same*
conversion, inverted (:meth:`HdrConversion.delta_a_for`): the thesis' "original PCON" maps HDR
to delta_a through the model it was given, and only the inverse of the conversion the tracker
used hands the tracker's delta_a through unchanged while the target is inside ``hdr_max``. A
static inverse (``hdr / K``) after the one-step-ahead conversion would fly the *current* turn
rate plus one frame of the model's response: on a big canopy (heading rate 63 % in 0.7 s) that
is 2 % of the tracker's correction per frame, and the vehicle falls behind every planned turn.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from flightsw.control.linear_model import DiscreteHeadingModel


class HdrConversion(Protocol):
    name: str

    def __call__(self, delta_a: float, x: np.ndarray) -> float:
        """Heading-rate target (rad/s) for ``delta_a`` (1) at model state ``x``."""
        ...

    def delta_a_for(self, hdr_rad_s: float, delta_a: float, hdr_of_delta_a_rad_s: float) -> float:
        """The deflection (1, not clipped) this conversion maps to ``hdr_rad_s`` at the state where
        ``delta_a`` gave ``hdr_of_delta_a_rad_s``: PCON's inverse of the target."""
        ...


class ModelHdr:
    """``c_rate @ (Ad x + Bd delta_a)``: the model's heading rate one step ahead (rad/s)."""

    name = "model"

    def __init__(self, model: DiscreteHeadingModel) -> None:
        self._rate_ad = model.c_rate @ model.ad  # (n,)
        self._rate_bd = float(model.c_rate @ model.bd)

    def __call__(self, delta_a: float, x: np.ndarray) -> float:
        return float(self._rate_ad @ x) + self._rate_bd * delta_a

    def delta_a_for(self, hdr_rad_s: float, delta_a: float, hdr_of_delta_a_rad_s: float) -> float:
        """Affine in delta_a at a given state: ``delta_a + (hdr - hdr(delta_a)) / (c_rate Bd)``."""
        return delta_a + (hdr_rad_s - hdr_of_delta_a_rad_s) / self._rate_bd


class LookupHdr:
    """Table ``delta_a (1) -> steady heading rate (rad/s)``: ``np.interp``, clipped at the ends."""

    name = "lut"

    def __init__(self, delta_a, hdr_rad_s) -> None:
        da = np.array(delta_a, dtype=float).reshape(-1)
        hdr = np.array(hdr_rad_s, dtype=float).reshape(-1)
        if da.shape != hdr.shape or da.size < 2:
            raise ValueError("the look-up table needs two arrays of the same length, at least 2 points")
        if not (np.isfinite(da).all() and np.isfinite(hdr).all()):
            raise ValueError("the look-up table must be finite")
        if np.any(np.diff(da) <= 0.0):
            raise ValueError("the look-up table's delta_a must increase strictly")
        if np.any(np.diff(hdr) <= 0.0):
            raise ValueError("the look-up table's heading rates must increase strictly with delta_a (PCON reads it backwards)")
        self.delta_a, self.hdr_rad_s = da, hdr
        for arr in (da, hdr):
            arr.setflags(write=False)

    @classmethod
    def linear(cls, hdr_per_delta_a_rad_s: float) -> "LookupHdr":
        """The two-point table of a linear steady gain (rad/s at delta_a = 1)."""
        return cls([-1.0, 1.0], [-hdr_per_delta_a_rad_s, hdr_per_delta_a_rad_s])

    def __call__(self, delta_a: float, x: np.ndarray) -> float:
        return float(np.interp(delta_a, self.delta_a, self.hdr_rad_s))

    def delta_a_for(self, hdr_rad_s: float, delta_a: float, hdr_of_delta_a_rad_s: float) -> float:
        """The table read backwards (its rates increase with delta_a), clipped at its ends."""
        return float(np.interp(hdr_rad_s, self.hdr_rad_s, self.delta_a))


def make_hdr_conversion(name: str, model: DiscreteHeadingModel, lut: LookupHdr | None = None) -> HdrConversion:
    """``"model"`` or ``"lut"`` (then ``lut`` is required)."""
    if name == "model":
        return ModelHdr(model)
    if name == "lut":
        if lut is None:
            raise ValueError("hdr_conversion 'lut' needs a LookupHdr table (delta_a -> steady heading rate)")
        return lut
    raise ValueError(f"unknown heading-rate conversion {name!r}; known: 'model', 'lut'")

