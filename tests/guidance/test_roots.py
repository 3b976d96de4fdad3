"""The one root refiner (flightsw/guidance/roots.py): smooth roots to tolerance, every bracket on
its own, a jump told from a root."""

import numpy as np

from flightsw.guidance.roots import refine_brackets


def test_smooth_brackets_converge_each_to_its_root():
    roots = np.array([0.3, 1.7, 2.2, 5.0])
    f = lambda x, rows: np.tanh(3.0 * (x - roots[rows])) * (1.0 + rows)      # noqa: E731
    a, b = roots - 0.25, roots + 0.4
    rows = np.arange(4)
    b_out, fb = refine_brackets(f, a, b, f(a, rows), f(b, rows), tol=1e-10, iterations=60)
    np.testing.assert_allclose(b_out, roots, atol=1e-9)
    assert np.all(np.abs(fb) <= 1e-10)
    assert np.array_equal(a, roots - 0.25)          # inputs left alone


def test_a_jump_is_not_reported_as_a_root():
    # f jumps from -1 to +1 at x = 1 (no root) and crosses zero smoothly at x = 3
    steps_on_the_jump = []

    def f(x, rows):
        steps_on_the_jump.append(int(np.any(rows == 0)))
        return np.where(rows == 0, np.where(x < 1.0, -1.0, 1.0), x - 3.0)

    a, b = np.array([0.0, 2.0]), np.array([2.0, 4.5])
    rows = np.arange(2)
    b_out, fb = refine_brackets(f, a, b, f(a, rows), f(b, rows), tol=1e-9, iterations=40,
                                jump_slope=1000.0, jump_width=1e-6, jump_tol=1e-3)
    assert abs(fb[0]) == 1.0 and abs(b_out[0] - 1.0) < 1e-5     # stopped at the jump, error still 1
    assert sum(steps_on_the_jump) - 2 < 12                       # cut down in a few steps, then left
    assert abs(b_out[1] - 3.0) < 1e-9 and abs(fb[1]) <= 1e-9


def test_illinois_does_not_creep_on_a_one_sided_function():
    # a very convex function: plain regula falsi keeps one end; Illinois and the cuts must not
    f = lambda x, rows: x ** 9 - 1e-3               # noqa: E731
    a, b = np.array([0.0]), np.array([1.5])
    r = np.arange(1)
    b_out, fb = refine_brackets(f, a, b, f(a, r), f(b, r), tol=1e-12, iterations=40)
    assert abs(b_out[0] - 1e-3 ** (1 / 9)) < 1e-9
