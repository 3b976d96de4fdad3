"""The one root refiner of the guidance: many brackets refined at once, vectorised.

Used by the direct method (roots of ``dt_tot(tau_f) = T_m``, solver.py) and by the lengthened
Dubins paths (roots of ``L(d) = length``, dubins.py). Each bracket ``[a, b]`` holds a sign
change of ``f``; every step evaluates ``f`` once for all brackets still running, and each
bracket stops on its own once ``|f(b)| <= tol``.

A bracket takes Illinois (regula falsi) steps while they converge. A function may also jump
(the Dubins distance does where the optimal word changes), and Illinois only creeps towards a
jump: a bracket whose last step neither halved the error nor the bracket, or across which
``f`` changes faster than ``jump_slope`` per unit of the argument, is cut into ``sections + 1``
parts instead and the first part with a sign change is kept. That isolates a root from a jump
beside it in a few steps; a steep bracket narrower than ``jump_width`` with both ends still
off by more than ``jump_tol`` holds a jump, not a root, and stops there.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

#: inner points of one cut of a stalled or steep bracket (it narrows SECTIONS + 1 times)
SECTIONS = 15


def refine_brackets(f: Callable[[np.ndarray, np.ndarray], np.ndarray], a: np.ndarray, b: np.ndarray,
                    fa: np.ndarray, fb: np.ndarray, *, tol: float, iterations: int,
                    jump_slope: float = np.inf, jump_width: float = 0.0, jump_tol: float = np.inf,
                    min_width: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Refine the brackets ``[a, b]`` (``fa``, ``fb`` the values of ``f`` at the ends, of opposite
    signs) towards roots of ``f``.

    ``f(x, rows)`` evaluates ``f`` of the brackets ``rows`` (indices into ``a``) at ``x`` (same
    length). Returns the refined ends ``b`` and their values ``fb``: a bracket with ``|fb|``
    above ``tol`` after ``iterations`` steps, or stopped at a jump, holds no root to report.
    A bracket also stops when narrower than ``min_width``. Inputs are left alone."""
    a, b, fa, fb = (np.array(x, dtype=float) for x in (a, b, fa, fb))
    f_a = fa.copy()                  # f(a) (fa is Illinois' scaled copy of it)
    width = np.abs(b - a)
    steep = np.abs(fb - f_a) > jump_slope * width
    stalled = np.zeros(a.size, dtype=bool)
    running = np.abs(fb) > tol
    frac = np.arange(1, SECTIONS + 1) / (SECTIONS + 1.0)
    for _ in range(iterations):
        smooth = np.nonzero(running & ~steep & ~stalled)[0]
        cut = np.nonzero(running & (steep | stalled))[0]
        if smooth.size == 0 and cut.size == 0:
            break
        ai, bi, fai, fbi = a[smooth], b[smooth], fa[smooth], fb[smooth]
        with np.errstate(divide="ignore", invalid="ignore"):
            c = bi - fbi * (bi - ai) / (fbi - fai)
        c = np.where(np.isfinite(c), np.clip(c, np.minimum(ai, bi), np.maximum(ai, bi)), 0.5 * (ai + bi))
        lo, hi = np.minimum(a[cut], b[cut]), np.maximum(a[cut], b[cut])
        inner = lo[:, None] + (hi - lo)[:, None] * frac[None, :]
        if cut.size:
            f_all = f(np.concatenate([c, inner.ravel()]), np.concatenate([smooth, np.repeat(cut, SECTIONS)]))
        else:
            f_all = f(c, smooth)
        # smooth brackets: Illinois update
        fc = f_all[:smooth.size]
        opposite = np.sign(fc) != np.sign(fbi)
        a[smooth] = np.where(opposite, bi, ai)
        fa[smooth] = np.where(opposite, fbi, 0.5 * fai)
        f_a[smooth] = np.where(opposite, fbi, f_a[smooth])
        b[smooth], fb[smooth] = c, fc
        w = np.abs(c - a[smooth])
        stalled[smooth] = (np.abs(fc) > 0.5 * np.abs(fbi)) & (w > 0.5 * width[smooth])
        width[smooth] = w
        # steep or stalled brackets: keep the first part with a sign change, its better end as b
        if cut.size:
            f_lo = np.where(a[cut] <= b[cut], f_a[cut], fb[cut])
            f_hi = np.where(a[cut] <= b[cut], fb[cut], f_a[cut])
            xs = np.concatenate([lo[:, None], inner, hi[:, None]], axis=1)
            fx = np.concatenate([f_lo[:, None], f_all[smooth.size:].reshape(cut.size, SECTIONS), f_hi[:, None]],
                                axis=1)
            change = ((fx[:, :-1] <= 0.0) & (fx[:, 1:] > 0.0)) | ((fx[:, :-1] >= 0.0) & (fx[:, 1:] < 0.0))
            k = np.argmax(change, axis=1)
            rows = np.arange(cut.size)
            x0, x1, f0, f1 = xs[rows, k], xs[rows, k + 1], fx[rows, k], fx[rows, k + 1]
            swap = np.abs(f0) < np.abs(f1)
            a[cut], b[cut] = np.where(swap, x1, x0), np.where(swap, x0, x1)
            f_a[cut], fb[cut] = np.where(swap, f1, f0), np.where(swap, f0, f1)
            fa[cut] = f_a[cut]
            width[cut] = np.abs(x1 - x0)
            stalled[cut] = False
        done = np.concatenate([smooth, cut])
        steep[done] = np.abs(fb[done] - f_a[done]) > jump_slope * width[done]
        jump = steep[done] & (width[done] < jump_width) & (np.minimum(np.abs(f_a[done]), np.abs(fb[done])) > jump_tol)
        running[done] = ~((np.abs(fb[done]) <= tol) | jump | (width[done] < min_width))
    return b, fb
