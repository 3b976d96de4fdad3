"""Optional numba acceleration of the dynamics kernels.

``njit`` compiles a pure scalar-numpy kernel with numba when numba is installed (the 6DOF
benchmark goal of >= 1000x real time needs it); without numba the same Python source runs
unchanged, only slower. Kernels decorated with it must be pure (no I/O, no globals that change).

Cached kernels are found again by the next process (a simulator starts in 0.3 s, not 1.7 s).
numba checks only the kernel's own source file for changes, not the files of the kernels it
calls: after editing ``integrate.py`` or ``links/angles.py``, delete the ``__pycache__``
``*.nbi``/``*.nbc`` files of ``simulator/dynamics`` (a fresh clone has none).
"""

from __future__ import annotations

try:  # pragma: no cover - which branch runs depends on the environment
    import numba as _numba

    HAVE_NUMBA = True

    def njit(func=None, *, cache: bool = True):
        """Compile ``func`` with numba (nopython, no fastmath), cached on disk unless ``cache`` is
        False; usable as ``@njit`` or ``@njit(cache=False)``."""
        if func is None:
            return lambda f: _numba.njit(cache=cache, nogil=True)(f)
        return _numba.njit(cache=cache, nogil=True)(func)

except ImportError:  # pragma: no cover
    HAVE_NUMBA = False

    def njit(func=None, *, cache: bool = True):
        """numba is not installed: run the Python source as it is."""
        if func is None:
            return lambda f: f
        return func
