"""The one fixed-step integrator of the dynamics models: classical RK4 with substeps.

Every model (3DOF, 4DOF, 6DOF) writes its right-hand side as a compiled kernel
``rhs(x, args, dx)`` that stores ``dx/dt`` of state ``x`` into ``dx``; ``args`` is a tuple of
whatever the kernel holds constant over the step (deflections, wind NED m/s, density kg/m^3,
parameter arrays). :func:`rk4_stepper` then integrates it with numba (see ``_jit``) or as plain
Python when numba is absent; the same source, the same bits.
"""

from __future__ import annotations

import math

import numpy as np

from links import angles
from simulator.dynamics._jit import njit

wrap_pi = njit(angles.wrap_pi)
"""links.angles.wrap_pi compiled, for the kernels (the same source: one angle wrap)."""


def substeps_for(dt_s: float, rate_hz: float) -> int:
    """Equal RK4 substeps that split ``dt_s`` (s) at no less than ``rate_hz`` (Hz); at least one."""
    return max(1, math.ceil(dt_s * rate_hz - 1e-9))


def rk4_stepper(rhs):
    """The compiled classical RK4 integrator of the compiled right-hand side ``rhs(x, args, dx)``:
    ``step(x0, dt_s, substeps, args)`` is ``x0`` advanced by ``dt_s`` (s) in ``substeps`` equal
    steps with ``args`` held; a new array (``x0`` is left alone).

    ``rhs`` is bound as a closure constant, not passed as a value: numba cannot cache a kernel
    that passes a compiled function as a value (numba issues #2956, #6972), and so each model's
    step compiled again in every new simulator and campaign worker (1.2-1.7 s). Call the stepper
    from a model's own cached ``@njit`` kernel, never from Python: the stepper's own cache key
    holds a per-process id of ``rhs``, so only its callers' cache entries are found again."""

    @njit
    def step(x0, dt_s, substeps, args):
        n = x0.shape[0]
        x = x0.copy()
        k1 = np.empty(n)
        k2 = np.empty(n)
        k3 = np.empty(n)
        k4 = np.empty(n)
        xt = np.empty(n)
        h = dt_s / substeps
        for _ in range(substeps):
            rhs(x, args, k1)
            for i in range(n):
                xt[i] = x[i] + 0.5 * h * k1[i]
            rhs(xt, args, k2)
            for i in range(n):
                xt[i] = x[i] + 0.5 * h * k2[i]
            rhs(xt, args, k3)
            for i in range(n):
                xt[i] = x[i] + h * k3[i]
            rhs(xt, args, k4)
            for i in range(n):
                x[i] = x[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        return x

    return step
