"""Dubins shortest paths and the lengthened curvature-bounded paths."""

import math

import numpy as np
import pytest

from flightsw.guidance.dubins import (WORDS, lengthened_path, lengthened_paths, shortest_length_m,
                                      shortest_path, word_lengths)
from links.angles import angle_diff_rad


def _pose_error(path, end, heading):
    n, e, h = path.end_pose
    return max(abs(n - end[0]), abs(e - end[1]), abs(angle_diff_rad(h, heading)))


def test_known_lengths():
    assert shortest_path((0, 0), 0.0, (100, 0), 0.0, 50).length_m == pytest.approx(100.0, abs=1e-9)
    # quarter turn to the right (heading north -> east) and to the left
    assert shortest_path((0, 0), 0.0, (100, 100), math.pi / 2, 100).length_m == pytest.approx(50 * math.pi, abs=1e-9)
    assert shortest_path((0, 0), 0.0, (100, -100), -math.pi / 2, 100).length_m == pytest.approx(50 * math.pi, abs=1e-9)
    # a U-turn to a point 2R to the right: half a circle
    p = shortest_path((0, 0), 0.0, (0, 200), math.pi, 100)
    assert p.length_m == pytest.approx(100 * math.pi, abs=1e-9)
    assert set(p.word) <= {"R", "S"}


def test_right_turn_is_heading_increasing():
    p = shortest_path((0, 0), 0.0, (100, 100), math.pi / 2, 100)
    n, e, h = p.sample(np.linspace(0, p.length_m, 11))
    assert np.all(np.diff(h) >= -1e-12) and h[-1] == pytest.approx(math.pi / 2)
    assert np.all(e >= -1e-9)  # a right turn from north goes east


def test_random_paths_reach_the_end_pose_and_are_shortest_of_the_six_words():
    rng = np.random.default_rng(1)
    for _ in range(500):
        p0, p1 = rng.normal(0, 500, 2), rng.normal(0, 500, 2)
        h0, h1 = rng.uniform(-4, 4, 2)
        radius = rng.uniform(50, 300)
        path = shortest_path(p0, h0, p1, h1, radius)
        assert _pose_error(path, p1, h1) < 1e-8
        assert path.length_m >= np.hypot(*(p1 - p0)) - 1e-9
        t, q, r = word_lengths(p0, h0, p1, h1, radius)
        assert path.length_m == pytest.approx(np.nanmin(t + q + r) * radius, abs=1e-8)
        assert shortest_length_m(p0, h0, p1, h1, radius) == pytest.approx(path.length_m, abs=1e-8)
        # every existing word reaches the end pose too (the formulas, not only the winner)
        for k, word in enumerate(WORDS):
            if np.isfinite(t[k]):
                from flightsw.guidance.dubins import Segment, SegmentPath
                segs = tuple(Segment(c, float(x * radius)) for c, x in zip(word, (t[k], q[k], r[k])))
                assert _pose_error(SegmentPath(tuple(p0), h0, radius, segs), p1, h1) < 1e-7


def test_vectorised_lengths_broadcast():
    ends = np.array([[100.0, 0.0], [0.0, 200.0], [500.0, 500.0]])
    lengths = shortest_length_m((0.0, 0.0), 0.0, ends, np.array([0.0, math.pi, 1.0]), 100.0)
    assert lengths.shape == (3,)
    assert lengths[0] == pytest.approx(100.0) and lengths[1] == pytest.approx(100 * math.pi)


def test_lengthened_path_has_the_requested_length_and_bounded_turn():
    rng = np.random.default_rng(2)
    found = 0
    for _ in range(100):
        p0, p1 = rng.normal(0, 1500, 2), np.zeros(2)
        h0, h1 = rng.uniform(-4, 4, 2)
        radius = 140.0
        base = shortest_length_m(p0, h0, p1, h1, radius)
        want = base * rng.uniform(1.0, 3.0) + rng.uniform(0, 2000)
        path = lengthened_path(p0, h0, p1, h1, radius, want)
        if path is None:
            continue
        found += 1
        assert path.length_m == pytest.approx(want, rel=1e-6)
        assert _pose_error(path, p1, h1) < 1e-6
        assert all(s.kind in "RLS" and s.length_m >= 0 for s in path.segments)
        s, n, e, h = path.sample_uniform(5.0)
        assert np.all(np.abs(np.diff(h)) <= 5.0 / radius + 1e-9)  # curvature bound
        assert np.allclose(np.hypot(np.diff(n), np.diff(e)), np.diff(s), rtol=1e-3, atol=1e-6)
    assert found >= 97


def test_lengthened_path_below_the_shortest_length_is_none():
    assert lengthened_path((0, 0), 0.0, (1000, 0), 0.0, 100, 900.0) is None
    assert list(lengthened_paths((0, 0), 0.0, (1000, 0), 0.0, 100, 900.0)) == []


def test_lengthened_paths_find_a_root_beside_a_jump():
    # From a windy flight: on the final-approach family L(d) reaches the wanted length 7 cm
    # before it jumps up by 880 m; the root is a valid path and must not be taken for the jump
    p0, h0, radius, want = (-931.89869606, -163.24588886), 1.6024288978356425, 146.59737537878144, 1032.8451618749966
    path = lengthened_path(p0, h0, (0.0, 0.0), 0.0, radius, want, rel_tol=1e-4)
    assert path is not None and path.word == "RSL+S"
    assert path.length_m == pytest.approx(want, rel=1e-4)
    assert _pose_error(path, (0.0, 0.0), 0.0) < 1e-6


def test_lengthened_paths_are_the_per_family_roots():
    # every yielded path is a root of its own family, however the families were batched
    rng = np.random.default_rng(5)
    for _ in range(40):
        p0, h0, h1 = rng.normal(0, 800, 2), rng.uniform(-4, 4), rng.uniform(-4, 4)
        radius = rng.uniform(100, 200)
        want = shortest_length_m(p0, h0, (0.0, 0.0), h1, radius) * rng.uniform(1.05, 3.0)
        paths = list(lengthened_paths(p0, h0, (0.0, 0.0), h1, radius, want, rel_tol=1e-4))
        assert paths
        for path in paths:
            assert abs(path.length_m - want) <= 1e-4 * want
            assert _pose_error(path, (0.0, 0.0), h1) < 1e-6
            assert all(s.length_m >= 0.0 for s in path.segments)
