"""Optional numba acceleration of the dynamics kernels.

``njit`` compiles a pure scalar-numpy kernel with numba when numba is installed (the 6DOF
benchmark goal of >= 1000x real time needs it); without numba the same Python source runs
unchanged, only slower. Kernels decorated with it must be pure (no I/O, no globals that change).
"""

from __future__ import annotations

try:  # pragma: no cover - which branch runs depends on the environment
    import numba as _numba

    HAVE_NUMBA = True

    def njit(func):
        """Compile ``func`` with numba (nopython, cached on disk by numba, no fastmath)."""
        return _numba.njit(cache=True, nogil=True)(func)

except ImportError:  # pragma: no cover
    HAVE_NUMBA = False

    def njit(func):
        """numba is not installed: run the Python source as it is."""
        return func
