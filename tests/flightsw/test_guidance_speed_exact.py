"""The guidance speed-ups change no bit: each faster form against the form it replaced.

The replaced forms are kept here verbatim (or as the plain numpy expression they were), and
both are run on inputs that reach the edge cases (jumps and stalls of the root refiner, both
array sizes of the Dubins length, constant headings, signed zeros)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from flightsw.guidance import direct_method as dm
from flightsw.guidance import solver
from flightsw.guidance.dubins import _NEAR_MOD_MIN_SIZE, _shortest_normalised, word_lengths
from flightsw.guidance.roots import SECTIONS, refine_brackets
from links.angles import wrap_pi


def same_bits(x, y) -> bool:
    x, y = np.asarray(x), np.asarray(y)
    return x.shape == y.shape and np.array_equal(x.view(np.int64), y.view(np.int64))


def _reference_refine_brackets(f: Callable[[np.ndarray, np.ndarray], np.ndarray], a: np.ndarray, b: np.ndarray,
                    fa: np.ndarray, fb: np.ndarray, *, tol: float, iterations: int,
                    jump_slope: float = np.inf, jump_width: float = 0.0, jump_tol: float = np.inf,
                    min_width: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """roots.refine_brackets before the speed-up (commit 01c2300), verbatim."""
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


def _step_function(x, rows, offsets, jumps):
    """A smooth function with a jump per row: f = x - offset + jump * (x > offset + 0.3)."""
    o, j = offsets[rows], jumps[rows]
    return (x - o) ** 3 + 0.1 * (x - o) + j * (x > o + 0.3)


@pytest.mark.parametrize("kw", [
    dict(tol=1e-9, iterations=30),
    dict(tol=1e-6, iterations=40, jump_slope=50.0, jump_width=1e-3, jump_tol=1e-4, min_width=1e-9),
    dict(tol=1e-12, iterations=5, jump_slope=5.0, jump_width=0.5, jump_tol=0.0, min_width=1e-3),
])
def test_refine_brackets_matches_the_replaced_implementation(kw):
    rng = np.random.default_rng(9)
    n = 200
    offsets = rng.uniform(-1.0, 1.0, n)
    jumps = np.where(rng.random(n) < 0.4, rng.choice([-2.0, 2.0], n), 0.0)
    a = offsets - rng.uniform(0.05, 2.0, n)
    b = offsets + rng.uniform(0.05, 2.0, n)
    a[::7], b[::7] = b[::7], a[::7]                       # reversed brackets
    f = lambda x, rows: _step_function(x, rows, offsets, jumps)   # noqa: E731
    fa, fb = f(a, np.arange(n)), f(b, np.arange(n))
    keep = np.sign(fa) != np.sign(fb)
    a, b, fa, fb = a[keep], b[keep], fa[keep], fb[keep]
    offsets, jumps = offsets[keep], jumps[keep]
    f = lambda x, rows: _step_function(x, rows, offsets, jumps)   # noqa: E731
    got = refine_brackets(f, a, b, fa, fb, **kw)
    want = _reference_refine_brackets(f, a, b, fa, fb, **kw)
    assert SECTIONS == 15
    assert same_bits(got[0], want[0]) and same_bits(got[1], want[1])


@pytest.mark.parametrize("n", [7, _NEAR_MOD_MIN_SIZE + 500])
def test_shortest_normalised_is_the_nanmin_of_the_word_lengths(n):
    rng = np.random.default_rng(n)
    p0 = rng.uniform(-3000.0, 3000.0, (n, 2))
    p1 = rng.uniform(-3000.0, 3000.0, (n, 2))
    p1[:5] = p0[:5]                                       # zero distance
    h0, h1 = rng.uniform(-7.0, 7.0, n), rng.uniform(-7.0, 7.0, n)
    radius = rng.uniform(20.0, 400.0, n)
    t, p, q = word_lengths(p0, h0, p1, h1, radius)
    want = np.nanmin(t + p + q, axis=-1)
    from flightsw.guidance.dubins import _normalised
    alpha, beta, d, _ = _normalised(p0, h0, p1, h1, radius)
    assert same_bits(_shortest_normalised(alpha, beta, d), want)


def test_unwrap_of_a_constant_heading_is_the_generic_sum():
    def generic(hdg):
        return np.concatenate([hdg[:1], hdg[0] + np.cumsum(wrap_pi(hdg[1:] - hdg[:-1]))])
    for h0 in (-0.0, 0.0, 1.0, -np.pi, np.pi, 7.5, -100.0, 1e-300):
        for n in (2, 3, 500):
            hdg = np.full(n, h0)
            if h0 == 0.0:
                hdg[1::2] = -h0                           # mixed signed zeros
            assert same_bits(solver._unwrap(hdg), generic(hdg))
    hdg = np.array([0.1, 0.1, 0.2, 6.5, -3.0])
    assert same_bits(solver._unwrap(hdg), generic(hdg))


def test_final_rates_and_chord_scan_match_the_full_formulas():
    rng = np.random.default_rng(3)
    p0, pf = rng.uniform(-2000.0, 2000.0, 2), np.zeros(2)
    psi_i, r_i, psi_f, v = 1.2, 0.03, -2.5, 13.0
    rates = np.linspace(-0.035, 0.035, 9)
    ends = dm.boundary_conditions(p0, psi_i, r_i, pf, psi_f, 0.0, v)
    full = dm.boundary_conditions(p0, psi_i, r_i, pf, psi_f, rates, v)
    assert same_bits(dm.with_final_rates(ends, psi_f, rates, v), full)
    assert same_bits(dm.with_final_rates(ends, psi_f, 0.02, v), dm.boundary_conditions(p0, psi_i, r_i, pf, psi_f,
                                                                                         0.02, v))
    u = dm.virtual_grid(20, 4)
    model = dm.ChordModel(full, u, v)
    tau = np.broadcast_to(300.0 * np.geomspace(0.05, 4.0, 64), (9, 64))
    d0, d1, d2 = (model.d[k][:, :, None, :] for k in range(3))
    t = tau[:, None, :, None]
    dd = d0 + t * (d1 + t * d2)
    want = np.sqrt(dd[:, 0] ** 2 + dd[:, 1] ** 2).sum(axis=-1) / model.v
    assert same_bits(model.total_time_s(tau), want)
    poly = dm.coefficient_polynomial(full)
    assert same_bits(dm.ChordModel(full, u, v, poly=poly).d, model.d)
