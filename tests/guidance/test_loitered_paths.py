"""The Dubins fallback's loitered paths (dubins.loitered_paths): the excess spent near the end."""

import math

import numpy as np
import pytest

from flightsw.guidance.dubins import lengthened_path, loitered_paths, shortest_length_m, shortest_path
from links.angles import angle_diff_rad

R = 145.0
CIRCLE = 2.0 * math.pi * R


def _pose_error(path, end, heading):
    n, e, h = path.end_pose
    return max(abs(n - end[0]), abs(e - end[1]), abs(angle_diff_rad(h, heading)))


def _farthest(path, point=(0.0, 0.0)):
    _, n, e, _ = path.sample_uniform(5.0)
    return float(np.max(np.hypot(n - point[0], e - point[1])))


def test_loitered_paths_have_the_length_reach_the_end_and_stay_near_it():
    rng = np.random.default_rng(3)
    checked, farthest, farthest_usual = 0, [], []
    for _ in range(60):
        p0 = rng.uniform(-700.0, 700.0, 2)
        h0, h1 = rng.uniform(-math.pi, math.pi, 2)
        base = shortest_length_m(p0, h0, (0.0, 0.0), h1, R)
        want = base + rng.uniform(0.2, 3.5) * CIRCLE
        paths = list(loitered_paths(p0, h0, (0.0, 0.0), h1, R, want, near_m=6.0 * R))
        usual = lengthened_path(p0, h0, (0.0, 0.0), h1, R, want)
        if not paths or usual is None:
            continue
        checked += 1
        for path in paths:
            assert path.length_m == pytest.approx(want, rel=1e-6)
            assert _pose_error(path, (0.0, 0.0), h1) < 1e-6
            _, n, e, h = path.sample_uniform(5.0)
            assert np.all(np.abs(np.diff(h)) <= 5.0 / R + 1e-9)  # no turn tighter than R
        first = paths[0]
        # the most whole circles that fit, flown at the start when it is within near_m of the
        # end, else after the shortest path's run-in
        most = int((want - base) // CIRCLE)
        if most:
            words = first.word.split("+")
            assert words[0 if np.hypot(*p0) <= 6.0 * R else 1] in (f"{most}LO", f"{most}RO")
        # never further out than the start plus the widest circles (radius below 2 R) or, with
        # less than one circle of excess, a pattern of half a circle out and back
        assert _farthest(first) <= float(np.hypot(*p0)) + max(4 * R, 0.5 * CIRCLE + 2 * R)
        farthest.append(_farthest(first))
        farthest_usual.append(_farthest(usual))
    assert checked >= 50
    # the usual first path flies the whole excess out and back: on the whole, much further out
    assert np.mean(farthest) < 0.7 * np.mean(farthest_usual)


def test_the_circles_turn_the_way_the_vehicle_already_turns_and_replanning_keeps_the_circle():
    p0, h0, want = np.array([-300.0, 100.0]), 0.3, 4000.0
    right = next(loitered_paths(p0, h0, (0.0, 0.0), 0.0, R, want, near_m=4 * R, turn_sign=0.1))
    left = next(loitered_paths(p0, h0, (0.0, 0.0), 0.0, R, want, near_m=4 * R, turn_sign=-0.1))
    assert right.segments[0].kind == "R" and left.segments[0].kind == "L"
    # the circles take the whole excess: as many as fit, widened to make the length exact
    excess = want - shortest_length_m(p0, h0, (0.0, 0.0), 0.0, R)
    k = math.floor(excess / CIRCLE)
    assert right.word.split("+")[0] == f"{k}RO"
    assert right.segments[0].length_m == pytest.approx(excess)
    assert right.segments[0].radius_m == pytest.approx(excess / (2 * math.pi * k))
    assert R <= right.segments[0].radius_m < R * (k + 1) / k
    # the next candidates: one circle fewer, wider still (a re-plan's continuity)
    words = [p.word.split("+")[0] for p in loitered_paths(p0, h0, (0.0, 0.0), 0.0, R, want, near_m=4 * R,
                                                          turn_sign=0.1)]
    assert words[:4] == [f"{k}RO", f"{k}LO", f"{k - 1}RO", f"{k - 1}LO"]
    # a quarter of the way round the circle, the re-plan (the same air path less the part flown)
    # goes on round the same circle: the same centre, the same sense
    flown = 0.25 * CIRCLE
    n, e, h = (float(x[0]) for x in right.sample(flown))
    again = next(loitered_paths((n, e), h, (0.0, 0.0), 0.0, R, want - flown, near_m=4 * R, turn_sign=0.1))
    assert again.segments[0].kind == "R"
    r0, r1 = right.segments[0].radius_m, again.segments[0].radius_m
    centre = np.array([p0[0] - r0 * math.sin(h0), p0[1] + r0 * math.cos(h0)])      # right of the start
    centre_again = np.array([n - r1 * math.sin(h), e + r1 * math.cos(h)])
    assert np.allclose(centre, centre_again, atol=0.05 * R)
    # and it ends at the same point of the air path as the first plan
    assert again.length_m == pytest.approx(want - flown, rel=1e-6)


def test_a_far_start_flies_the_shortest_path_in_before_circling():
    p0, h0 = np.array([-4000.0, 0.0]), 0.0
    want = shortest_length_m(p0, h0, (0.0, 0.0), 0.0, R) + 2.5 * CIRCLE
    path = next(loitered_paths(p0, h0, (0.0, 0.0), 0.0, R, want, near_m=3 * R))
    assert "2LO" in path.word.split("+")
    # the circles start where the straight run-in comes within 3 radii of the end
    lead = path.segments[0]
    assert lead.kind == "S" and 4000.0 - lead.length_m == pytest.approx(3 * R, abs=0.25 * R + 1e-9)
    assert _farthest(path, (0.0, 0.0)) <= 4000.0 + 1e-6


def test_nothing_below_the_shortest_length_and_patterns_below_one_circle():
    base = shortest_path((-1000.0, 0.0), 0.0, (0.0, 0.0), 0.0, R).length_m
    assert list(loitered_paths((-1000.0, 0.0), 0.0, (0.0, 0.0), 0.0, R, base - 1.0, near_m=3 * R)) == []
    # less than one circle over the shortest: no circle, the patterns that keep nearest the end
    some = list(loitered_paths((-1000.0, 0.0), 0.0, (0.0, 0.0), 0.0, R, base + 0.5 * CIRCLE, near_m=3 * R))
    assert some and all("O" not in w for p in some for w in p.word.split("+"))
    assert [_farthest(p) for p in some] == sorted(_farthest(p) for p in some)
    usual = lengthened_path((-1000.0, 0.0), 0.0, (0.0, 0.0), 0.0, R, base + 0.5 * CIRCLE)
    assert _farthest(some[0]) <= _farthest(usual) + 1e-6
    with pytest.raises(ValueError):
        next(loitered_paths((-1000.0, 0.0), 0.0, (0.0, 0.0), 0.0, R, base + CIRCLE, near_m=0.0))
