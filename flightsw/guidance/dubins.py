"""Curvature-bounded paths in the horizontal plane: Dubins shortest paths and lengthened paths.

Frame and conventions (used by every function here):

* positions are ``(north_m, east_m)`` in whatever horizontal frame the caller uses (for the
  guidance this is the wind-fixed frame, section 4.4.2 of the thesis);
* headings are radians, measured from north towards east (NED convention), so a *right* turn
  (clockwise seen from above) makes the heading grow; turn rate ``+V/R`` is a right turn;
* segment kinds are ``"R"`` (right arc, heading increasing), ``"L"`` (left arc, heading
  decreasing) and ``"S"`` (straight); every segment length is in metres of arc length.

Mathematically ``(north, east, heading)`` is the usual ``(x, y, theta)`` of the Dubins
literature with theta counter-clockwise from x; the usual "L" (theta increasing) is therefore
our "R". The six words are computed in closed form (Shkel & Lumelsky 2001; the formulas follow
A. Walker's public-domain ``dubins.c``), vectorised over arrays of problems.

This module is pure: no I/O, no clock, no randomness.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from links.angles import TAU as TWO_PI, wrap_2pi

from .roots import refine_brackets

#: round-off allowance on the existence tests of the words (normalised units)
_EPS = 1e-9
#: most refinement steps of one bracket of :func:`lengthened_paths`
ROOT_ITERATIONS = 40
#: a bracket of :func:`lengthened_paths` across which the length changes faster than this
#: (m/m) is taken to hold a jump of L(d) and cut into parts (roots.py): the families' own slopes stay below about
#: 15 (a wider turn adds at most its turn angles, 4 pi, per metre of radius)
JUMP_SLOPE = 1000.0
#: a bracket narrower than this fraction of the wanted length whose both ends are still off by
#: more than the tolerance holds a jump of L(d), not a root (a continuous L would need a slope
#: above 200 there)
JUMP_WIDTH = 1e-6

#: The six Dubins words, in the literature's letters (math frame, "L" = theta increasing).
_WORDS_MATH = ("LSL", "LSR", "RSL", "RSR", "RLR", "LRL")
#: Our physical letters for the same words (NED: theta increasing is a right turn).
WORDS = tuple(w.translate(str.maketrans("LR", "RL")) for w in _WORDS_MATH)

#: array size from which :func:`_mod2pi_near` is faster than ``np.mod`` (fewer calls, more of them)
_NEAR_MOD_MIN_SIZE = 800


def _mod2pi_near(a: np.ndarray) -> np.ndarray:
    """``np.mod(a, 2 pi)`` bit for bit for ``a`` in ``[-4 pi, 4 pi)``, about three times faster.

    ``np.mod`` is ``fmod`` (exact) plus ``2 pi`` where that is negative; within this range
    ``fmod`` is one exact subtraction or addition of ``2 pi`` (Sterbenz), so the same steps
    with comparisons give the same bits (``+ 0.0`` turns ``-0.0`` into ``+0.0`` as ``np.mod``
    does). The word formulas' angle arguments lie in this range by construction (sums of
    angles in [0, 2 pi) and of arctangents in [-pi, pi])."""
    r = np.where(a >= TWO_PI, a - TWO_PI, a)
    r = np.where(r <= -TWO_PI, r + TWO_PI, r)
    return np.where(r < 0.0, r + TWO_PI, r) + 0.0


@dataclass(frozen=True)
class Segment:
    """One piece of a curvature-bounded path: kind ``"R"``, ``"L"`` or ``"S"``; ``length_m`` >= 0;
    an arc's ``radius_m``, 0 meaning the path's (a wider arc than the path's bound is legal)."""

    kind: str
    length_m: float
    radius_m: float = 0.0


@dataclass(frozen=True)
class SegmentPath:
    """A path of arcs (radius ``radius_m``) and straights from a start pose.

    ``start_ne_m`` is ``(north_m, east_m)``, ``start_heading_rad`` from north towards east.
    Use :meth:`sample` to get positions and headings at given arc lengths.
    """

    start_ne_m: tuple[float, float]
    start_heading_rad: float
    radius_m: float
    segments: tuple[Segment, ...]
    word: str = ""

    @property
    def length_m(self) -> float:
        """Total arc length, m."""
        return float(sum(s.length_m for s in self.segments))

    def _segment_starts(self) -> list[tuple[float, float, float]]:
        """Pose (north_m, east_m, heading_rad) at the start of each segment."""
        poses = []
        n, e, h = float(self.start_ne_m[0]), float(self.start_ne_m[1]), float(self.start_heading_rad)
        for seg in self.segments:
            poses.append((n, e, h))
            n, e, h = _advance(n, e, h, seg.kind, seg.length_m, seg.radius_m or self.radius_m)
        poses.append((n, e, h))
        return poses

    @property
    def end_pose(self) -> tuple[float, float, float]:
        """(north_m, east_m, heading_rad) at the end of the path (heading not wrapped)."""
        return self._segment_starts()[-1]

    def sample(self, s_m: np.ndarray | Sequence[float] | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions and headings at arc lengths ``s_m`` (clipped to ``[0, length_m]``).

        Returns ``(north_m, east_m, heading_rad)`` arrays; the heading is continuous
        (not wrapped), so its differences are turn angles.
        """
        s = np.minimum(np.maximum(np.atleast_1d(np.asarray(s_m, dtype=float)), 0.0), self.length_m)  # np.clip, cheaper
        if not self.segments:
            return (np.full_like(s, self.start_ne_m[0]), np.full_like(s, self.start_ne_m[1]),
                    np.full_like(s, self.start_heading_rad))
        poses = np.array(self._segment_starts()[:-1])
        bounds = np.cumsum([0.0] + [seg.length_m for seg in self.segments])
        sign = np.array([1.0 if seg.kind == "R" else -1.0 if seg.kind == "L" else 0.0 for seg in self.segments])
        # index of the segment that holds each s (the last segment holds s == length)
        idx = np.minimum(np.maximum(np.searchsorted(bounds, s, side="right") - 1, 0), len(self.segments) - 1)
        n0, e0, h0, sg = poses[idx, 0], poses[idx, 1], poses[idx, 2], sign[idx]
        ds = s - bounds[idx]
        # _advance on every sample at once: arcs where sign != 0, straights elsewhere
        if any(seg.radius_m for seg in self.segments):
            r = np.array([seg.radius_m or self.radius_m for seg in self.segments])[idx]
        else:
            r = self.radius_m
        h = h0 + sg * ds / r
        sin0, cos0 = np.sin(h0), np.cos(h0)
        arc = sg != 0.0
        north = np.where(arc, n0 + sg * r * (np.sin(h) - sin0), n0 + ds * cos0)
        east = np.where(arc, e0 - sg * r * (np.cos(h) - cos0), e0 + ds * sin0)
        heading = np.where(arc, h, h0 + 0.0 * ds)
        return north, east, heading

    def sample_uniform(self, step_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Samples every ``step_m`` of arc length, always including both ends.

        Returns ``(s_m, north_m, east_m, heading_rad)``.
        """
        if step_m <= 0.0:
            raise ValueError("step_m must be positive")
        count = max(int(np.ceil(self.length_m / step_m)), 1)
        s = np.linspace(0.0, self.length_m, count + 1)
        n, e, h = self.sample(s)
        return s, n, e, h

    def turn_rates_rad_s(self, airspeed_mps: float) -> list[float]:
        """Heading rate of each segment when flown at ``airspeed_mps`` (rad/s, right positive)."""
        return [0.0 if s.kind == "S" else (1.0 if s.kind == "R" else -1.0) * airspeed_mps / (s.radius_m or self.radius_m)
                for s in self.segments]


def _advance(n0: float, e0: float, h0: float, kind: str, s: float, radius: float) -> tuple[float, float, float]:
    """Pose (north_m, east_m, heading_rad) after arc length ``s`` (m) on a segment of the given
    kind from the pose ``(n0, e0, h0)``; scalars (``math``: the same values as the vectorised
    formulas of :meth:`SegmentPath.sample`, without numpy's per-call cost)."""
    if kind == "S":
        return n0 + s * math.cos(h0), e0 + s * math.sin(h0), h0 + 0.0 * s
    sign = 1.0 if kind == "R" else -1.0
    h = h0 + sign * s / radius
    # centre of the turn circle is at heading h0 + sign*pi/2
    return (n0 + sign * radius * (math.sin(h) - math.sin(h0)),
            e0 - sign * radius * (math.cos(h) - math.cos(h0)),
            h)


def _normalised(start_ne_m, start_heading_rad, end_ne_m, end_heading_rad, radius_m):
    """The Dubins problem in its normal form: headings ``alpha``, ``beta`` relative to the chord
    (rad, [0, 2 pi)), chord length ``d`` in radii, broadcast together; and the radius (m)."""
    p0 = np.asarray(start_ne_m, dtype=float)
    p1 = np.asarray(end_ne_m, dtype=float)
    r = np.asarray(radius_m, dtype=float)
    dn = p1[..., 0] - p0[..., 0]
    de = p1[..., 1] - p0[..., 1]
    dist = np.hypot(dn, de)
    theta = np.where(dist > 0.0, wrap_2pi(np.arctan2(de, dn)), 0.0)
    alpha = wrap_2pi(np.asarray(start_heading_rad, dtype=float) - theta)
    beta = wrap_2pi(np.asarray(end_heading_rad, dtype=float) - theta)
    alpha, beta, d = np.broadcast_arrays(alpha, beta, dist / r)
    return alpha, beta, d, r


def word_lengths(start_ne_m, start_heading_rad, end_ne_m, end_heading_rad, radius_m):
    """Normalised segment lengths of all six Dubins words, vectorised.

    Inputs broadcast against each other (``start_ne_m``/``end_ne_m`` have a trailing axis of 2,
    north and east, m; headings rad; radius m). Returns ``(t, p, q)`` arrays of shape
    ``(..., 6)`` in units of the radius (multiply by ``radius_m`` for metres), NaN where a word
    does not exist, in the order of :data:`WORDS`.
    """
    alpha, beta, d, _ = _normalised(start_ne_m, start_heading_rad, end_ne_m, end_heading_rad, radius_m)
    sa, sb, ca, cb = np.sin(alpha), np.sin(beta), np.cos(alpha), np.cos(beta)
    c_ab = np.cos(alpha - beta)
    nan = np.full(d.shape, np.nan)
    out_t, out_p, out_q = [], [], []
    with np.errstate(invalid="ignore"):
        # LSL
        tmp0 = d + sa - sb
        p_sq = 2.0 + d * d - 2.0 * c_ab + 2.0 * d * (sa - sb)
        tmp1 = np.arctan2(cb - ca, tmp0)
        ok = p_sq >= -_EPS
        out_t.append(np.where(ok, wrap_2pi(tmp1 - alpha), nan))
        out_p.append(np.where(ok, np.sqrt(np.maximum(p_sq, 0.0)), nan))
        out_q.append(np.where(ok, wrap_2pi(beta - tmp1), nan))
        # LSR
        p_sq = -2.0 + d * d + 2.0 * c_ab + 2.0 * d * (sa + sb)
        ok = p_sq >= -_EPS
        p = np.sqrt(np.maximum(p_sq, 0.0))
        tmp0 = np.arctan2(-ca - cb, d + sa + sb) - np.arctan2(-2.0, p)
        out_t.append(np.where(ok, wrap_2pi(tmp0 - alpha), nan))
        out_p.append(np.where(ok, p, nan))
        out_q.append(np.where(ok, wrap_2pi(tmp0 - beta), nan))
        # RSL
        p_sq = -2.0 + d * d + 2.0 * c_ab - 2.0 * d * (sa + sb)
        ok = p_sq >= -_EPS
        p = np.sqrt(np.maximum(p_sq, 0.0))
        tmp0 = np.arctan2(ca + cb, d - sa - sb) - np.arctan2(2.0, p)
        out_t.append(np.where(ok, wrap_2pi(alpha - tmp0), nan))
        out_p.append(np.where(ok, p, nan))
        out_q.append(np.where(ok, wrap_2pi(beta - tmp0), nan))
        # RSR
        tmp0 = d - sa + sb
        p_sq = 2.0 + d * d - 2.0 * c_ab + 2.0 * d * (sb - sa)
        ok = p_sq >= -_EPS
        tmp1 = np.arctan2(ca - cb, tmp0)
        out_t.append(np.where(ok, wrap_2pi(alpha - tmp1), nan))
        out_p.append(np.where(ok, np.sqrt(np.maximum(p_sq, 0.0)), nan))
        out_q.append(np.where(ok, wrap_2pi(tmp1 - beta), nan))
        # RLR
        tmp0 = (6.0 - d * d + 2.0 * c_ab + 2.0 * d * (sa - sb)) / 8.0
        phi = np.arctan2(ca - cb, d - sa + sb)
        ok = np.abs(tmp0) <= 1.0 + _EPS
        p = wrap_2pi(TWO_PI - np.arccos(np.clip(tmp0, -1.0, 1.0)))
        t = wrap_2pi(alpha - phi + wrap_2pi(p / 2.0))
        out_t.append(np.where(ok, t, nan))
        out_p.append(np.where(ok, p, nan))
        out_q.append(np.where(ok, wrap_2pi(alpha - beta - t + wrap_2pi(p)), nan))
        # LRL
        tmp0 = (6.0 - d * d + 2.0 * c_ab + 2.0 * d * (sb - sa)) / 8.0
        phi = np.arctan2(ca - cb, d + sa - sb)
        ok = np.abs(tmp0) <= 1.0 + _EPS
        p = wrap_2pi(TWO_PI - np.arccos(np.clip(tmp0, -1.0, 1.0)))
        t = wrap_2pi(-alpha - phi + p / 2.0)
        out_t.append(np.where(ok, t, nan))
        out_p.append(np.where(ok, p, nan))
        out_q.append(np.where(ok, wrap_2pi(beta - alpha - t + wrap_2pi(p)), nan))
    return np.stack(out_t, -1), np.stack(out_p, -1), np.stack(out_q, -1)


def _word_lengths_scalar(n0: float, e0: float, h0: float, n1: float, e1: float, h1: float,
                         radius: float) -> list[tuple[float, float, float] | None]:
    """Scalar twin of :func:`word_lengths` (plain floats, ``math``), for single paths."""
    dn, de = n1 - n0, e1 - e0
    dist = math.hypot(dn, de)
    d = dist / radius
    theta = math.atan2(de, dn) % TWO_PI if dist > 0.0 else 0.0
    a = (h0 - theta) % TWO_PI
    b = (h1 - theta) % TWO_PI
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    c_ab = math.cos(a - b)
    out: list[tuple[float, float, float] | None] = []
    # LSL
    p_sq = 2.0 + d * d - 2.0 * c_ab + 2.0 * d * (sa - sb)
    if p_sq >= -_EPS:
        t1 = math.atan2(cb - ca, d + sa - sb)
        out.append(((t1 - a) % TWO_PI, math.sqrt(max(p_sq, 0.0)), (b - t1) % TWO_PI))
    else:
        out.append(None)
    # LSR
    p_sq = -2.0 + d * d + 2.0 * c_ab + 2.0 * d * (sa + sb)
    if p_sq >= -_EPS:
        p = math.sqrt(max(p_sq, 0.0))
        t0 = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        out.append(((t0 - a) % TWO_PI, p, (t0 - b) % TWO_PI))
    else:
        out.append(None)
    # RSL
    p_sq = -2.0 + d * d + 2.0 * c_ab - 2.0 * d * (sa + sb)
    if p_sq >= -_EPS:
        p = math.sqrt(max(p_sq, 0.0))
        t0 = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        out.append(((a - t0) % TWO_PI, p, (b - t0) % TWO_PI))
    else:
        out.append(None)
    # RSR
    p_sq = 2.0 + d * d - 2.0 * c_ab + 2.0 * d * (sb - sa)
    if p_sq >= -_EPS:
        t1 = math.atan2(ca - cb, d - sa + sb)
        out.append(((a - t1) % TWO_PI, math.sqrt(max(p_sq, 0.0)), (t1 - b) % TWO_PI))
    else:
        out.append(None)
    # RLR
    tmp = (6.0 - d * d + 2.0 * c_ab + 2.0 * d * (sa - sb)) / 8.0
    if abs(tmp) <= 1.0 + _EPS:
        phi = math.atan2(ca - cb, d - sa + sb)
        p = (TWO_PI - math.acos(min(max(tmp, -1.0), 1.0))) % TWO_PI
        t = (a - phi + (p / 2.0) % TWO_PI) % TWO_PI
        out.append((t, p, (a - b - t + p % TWO_PI) % TWO_PI))
    else:
        out.append(None)
    # LRL
    tmp = (6.0 - d * d + 2.0 * c_ab + 2.0 * d * (sb - sa)) / 8.0
    if abs(tmp) <= 1.0 + _EPS:
        phi = math.atan2(ca - cb, d + sa - sb)
        p = (TWO_PI - math.acos(min(max(tmp, -1.0), 1.0))) % TWO_PI
        t = (-a - phi + p / 2.0) % TWO_PI
        out.append((t, p, (b - a - t + p % TWO_PI) % TWO_PI))
    else:
        out.append(None)
    return out


def _shortest_normalised(alpha: np.ndarray, beta: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Normalised length ``t + p + q`` of the shortest of the six words (units of the radius).

    ``alpha``/``beta`` are the start/end headings relative to the start-to-end direction (rad,
    in [0, 2 pi)), ``d`` the distance over the radius. The same formulas, in the same
    floating-point order, as :func:`word_lengths` (so the result is bit for bit
    ``nanmin(t + p + q)``), without building the per-word arrays: the length scans of
    :func:`lengthened_paths` call this thousands of times per plan."""
    sa, sb, ca, cb = np.sin(alpha), np.sin(beta), np.cos(alpha), np.cos(beta)
    a_b = alpha - beta
    c_ab = np.cos(a_b)
    dd = d * d
    # the subexpressions the words share, each computed once (the same operations in the same
    # order as written out per word, so the same bits)
    two_c_ab, two_d = 2.0 * c_ab, 2.0 * d
    d_sa_sb = two_d * (sa - sb)         # 2 d (sa - sb): LSL, RLR
    d_sb_sa = two_d * (sb - sa)         # 2 d (sb - sa): RSR, LRL
    d_sa_plus_sb = two_d * (sa + sb)    # 2 d (sa + sb): LSR, RSL
    straight_same = 2.0 + dd - two_c_ab     # LSL, RSR
    straight_cross = -2.0 + dd + two_c_ab   # LSR, RSL
    three_arcs = 6.0 - dd + two_c_ab        # RLR, LRL
    ca_cb = ca - cb
    d_plus_sa_sb = d + sa - sb          # LSL, LRL
    # RSR's tmp1 and RLR's phi: the same arctangent
    atan_rsr = np.arctan2(ca_cb, d - sa + sb)
    # every angle argument below lies in [-4 pi, 4 pi); the comparisons pay off on long arrays
    _m = _mod2pi_near if d.size > _NEAR_MOD_MIN_SIZE else wrap_2pi
    with np.errstate(invalid="ignore"):
        # LSL
        p_sq = straight_same + d_sa_sb
        tmp1 = np.arctan2(cb - ca, d_plus_sa_sb)
        best = np.where(p_sq >= -_EPS, _m(tmp1 - alpha) + np.sqrt(np.maximum(p_sq, 0.0))
                        + _m(beta - tmp1), np.nan)
        # a word that does not exist leaves best as it is (fmin with NaN, written as where=)
        # LSR
        p_sq = straight_cross + d_sa_plus_sb
        p = np.sqrt(np.maximum(p_sq, 0.0))
        tmp0 = np.arctan2(-ca - cb, d + sa + sb) - np.arctan2(-2.0, p)
        np.fmin(best, _m(tmp0 - alpha) + p + _m(tmp0 - beta), out=best, where=p_sq >= -_EPS)
        # RSL
        p_sq = straight_cross - d_sa_plus_sb
        p = np.sqrt(np.maximum(p_sq, 0.0))
        tmp0 = np.arctan2(ca + cb, d - sa - sb) - np.arctan2(2.0, p)
        np.fmin(best, _m(alpha - tmp0) + p + _m(beta - tmp0), out=best, where=p_sq >= -_EPS)
        # RSR
        p_sq = straight_same + d_sb_sa
        tmp1 = atan_rsr
        np.fmin(best, _m(alpha - tmp1) + np.sqrt(np.maximum(p_sq, 0.0)) + _m(tmp1 - beta), out=best,
                where=p_sq >= -_EPS)
        # RLR
        tmp0 = (three_arcs + d_sa_sb) / 8.0
        phi = atan_rsr
        p = _m(TWO_PI - np.arccos(np.minimum(np.maximum(tmp0, -1.0), 1.0)))   # np.clip, cheaper
        t = _m(alpha - phi + p / 2.0)       # p in [0, 2 pi): p / 2 needs no wrap
        np.fmin(best, t + p + _m(a_b - t + p), out=best, where=np.abs(tmp0) <= 1.0 + _EPS)
        # LRL
        tmp0 = (three_arcs + d_sb_sa) / 8.0
        phi = np.arctan2(ca_cb, d_plus_sa_sb)
        p = _m(TWO_PI - np.arccos(np.minimum(np.maximum(tmp0, -1.0), 1.0)))
        t = _m(-alpha - phi + p / 2.0)
        np.fmin(best, t + p + _m(beta - alpha - t + p), out=best, where=np.abs(tmp0) <= 1.0 + _EPS)
    return best


def shortest_length_m(start_ne_m, start_heading_rad, end_ne_m, end_heading_rad, radius_m) -> np.ndarray:
    """Length (m) of the Dubins shortest path, vectorised over broadcast inputs (see
    :func:`word_lengths`; the same value bit for bit, computed without the per-word arrays)."""
    alpha, beta, d, r = _normalised(start_ne_m, start_heading_rad, end_ne_m, end_heading_rad, radius_m)
    return _shortest_normalised(alpha, beta, d) * r


def shortest_path(start_ne_m, start_heading_rad: float, end_ne_m, end_heading_rad: float,
                  radius_m: float) -> SegmentPath:
    """Dubins shortest path from a start pose to an end pose with minimum turn radius ``radius_m``.

    ``start_ne_m``/``end_ne_m`` are ``(north_m, east_m)``; headings in radians from north towards
    east. Returns a :class:`SegmentPath` with ``length_m``, ``segments`` (three, zero-length ones
    kept so the word is visible), ``word`` (e.g. ``"RSL"``) and a ``sample(s_m)`` method.
    Deterministic: ties between words are broken by the fixed order of :data:`WORDS`.
    """
    if not radius_m > 0.0 or not np.isfinite(radius_m):
        raise ValueError("radius_m must be positive and finite")
    words = _word_lengths_scalar(float(start_ne_m[0]), float(start_ne_m[1]), float(start_heading_rad),
                                 float(end_ne_m[0]), float(end_ne_m[1]), float(end_heading_rad),
                                 float(radius_m))
    k = min((i for i, w in enumerate(words) if w is not None), key=lambda i: sum(words[i]))
    word = WORDS[k]
    lengths = tuple(x * radius_m for x in words[k])
    segments = tuple(Segment(kind, float(length)) for kind, length in zip(word, lengths))
    return SegmentPath((float(start_ne_m[0]), float(start_ne_m[1])), float(start_heading_rad),
                       float(radius_m), segments, word)


def _concat(first: SegmentPath, second: SegmentPath) -> SegmentPath:
    segs = tuple(s for s in first.segments + second.segments if s.length_m > 0.0)
    return SegmentPath(first.start_ne_m, first.start_heading_rad, first.radius_m, segs,
                       first.word + "+" + second.word)


def lengthened_path(start_ne_m, start_heading_rad: float, end_ne_m, end_heading_rad: float,
                    radius_m: float, length_m: float, rel_tol: float = 1e-6,
                    scan_points: int = 129) -> SegmentPath | None:
    """The first path of :func:`lengthened_paths`, or ``None`` when there is none."""
    return next(lengthened_paths(start_ne_m, start_heading_rad, end_ne_m, end_heading_rad, radius_m,
                                 length_m, rel_tol, scan_points), None)


def lengthened_paths(start_ne_m, start_heading_rad: float, end_ne_m, end_heading_rad: float,
                     radius_m: float, length_m: float, rel_tol: float = 1e-6,
                     scan_points: int = 129, batch: bool = False):
    """A curvature-bounded path of (nearly) exactly ``length_m`` from the start to the end pose.

    This is the planner beyond the thesis that is used when the direct method's trajectory
    family has no optimal member. Every returned path is made of arcs of radius ``radius_m`` and
    straights, so its heading rate at airspeed ``V`` never exceeds ``V / radius_m``.

    Construction (tried in this order, first success wins, so the result is deterministic):

    1. *final-approach extension*: an intermediate pose ``W(d)`` lies ``d`` metres behind the end
       point on the approach line, with the end heading; the path is the Dubins shortest path to
       ``W(d)`` followed by a straight final of length ``d`` (a landing pattern: the excess is
       flown as downwind/base legs and a long final);
    2. *initial extension*: a straight of length ``d`` along the start heading, then the Dubins
       shortest path to the end pose;
    3. *offset extension*: ``W(d)`` is ``d`` metres to the side of the approach line (both sides);
    4. *wider turns*: the Dubins shortest path with radius ``radius_m + d`` (still a legal turn);
    5. *bulges*: two Dubins legs through the middle pose of the shortest path pushed ``d`` to either
       side (continuous from the shortest length for the short, nearly closed geometries);
    6. further two-leg families through ``W(d)`` ahead of the start (heading reversed), beside the
       start (both sides, same heading) and behind the target (heading reversed), for the rare
       geometries where the first families' ``L(d)`` jumps over the wanted length.

    For each family the length ``L(d)`` is scanned on ``scan_points`` values of ``d``, every
    bracket of ``L(d) = length_m`` is refined (roots.py: Illinois steps, brackets across
    a jump cut into parts), and a candidate is kept only if its length error is below
    ``rel_tol * length_m`` (the Dubins distance has jumps; a bracket that straddles a jump is
    rejected, not returned). With ``batch`` all families are scanned and refined together, one
    vectorised length evaluation per step for all of them (:class:`_FamilyLengths`): the
    cheapest way to get many paths; without it family after family, the cheapest way to get
    the first few. The paths and their order are the same either way.

    A generator: yields every valid path, family by family, smallest ``d`` first, so a caller can
    skip candidates (for instance those crossing a no-fly zone). Yields nothing when
    ``length_m`` is below the Dubins shortest length.
    """
    if not radius_m > 0.0 or not np.isfinite(radius_m) or not np.isfinite(length_m):
        raise ValueError("radius_m and length_m must be positive and finite")
    p0 = np.asarray(start_ne_m, dtype=float)
    p1 = np.asarray(end_ne_m, dtype=float)
    h0, h1 = float(start_heading_rad), float(end_heading_rad)
    base = shortest_path(p0, h0, p1, h1, radius_m)
    tol = rel_tol * length_m
    if base.length_m > length_m + tol:
        return
    if abs(base.length_m - length_m) <= tol:
        yield base
        return
    # scan denser near zero, where the Dubins distance varies fastest; any extension longer than
    # the whole path cannot help
    grid = length_m * np.linspace(0.0, 1.0, scan_points) ** 2
    families = _families(p0, h0, p1, h1, radius_m, base)
    # every bracket is refined on its own, so the grouping changes the cost, not the paths
    for group in ([families] if batch else [(f,) for f in families]):
        yield from _family_paths([make() for make in group], radius_m, length_m, grid, tol)


def loitered_paths(start_ne_m, start_heading_rad: float, end_ne_m, end_heading_rad: float,
                   radius_m: float, length_m: float, near_m: float, turn_sign: float = 0.0,
                   rel_tol: float = 1e-6, scan_points: int = 129, per_count: int = 2):
    """Paths of (nearly) exactly ``length_m`` that spend the excess near the end.

    The lengthened paths of :func:`lengthened_paths` spend the excess over the shortest path by
    flying away from the end and back (their first family: a long straight final from far out).
    From the far point on no air path is to spare, so the first shortfall (a faster sink, a
    stronger headwind than planned) leaves the end out of reach. These paths instead:

    1. fly the shortest path to the *loiter pose* ``Q``: the start itself when it lies within
       ``near_m`` of the end, else the first pose of the shortest path that does (sub-paths of
       shortest paths are shortest, so re-planning along the way finds the same ``Q``);
    2. turn ``k`` whole circles at ``Q`` (back to the same pose), all of the radius that makes
       the length exact, at least ``radius_m``: ``k`` the most that fit, so the radius is
       below ``radius_m (k + 1) / k``; turning the way of ``turn_sign`` (> 0 right, < 0 left,
       0: left first, then right), so a vehicle already circling goes on round its circle;
    3. fly the shortest path from ``Q`` to the end.

    With less than one circle of excess (``k`` = 0) the path is a lengthened path from the start
    (:func:`lengthened_paths`, all its families): the first ``per_count`` of those that keep
    nearest the end (the least largest distance). With
    ``k`` >= 2, the paths of ``k - 1`` wider circles follow those of ``k``: a re-plan's choice
    among them (the closest to the plan in force) keeps its plan continuous where the excess
    crosses a whole number of circles. Yields nothing when no pose of the shortest path comes
    within ``near_m`` of the end or ``length_m`` is below its length.
    """
    if not near_m > 0.0:
        raise ValueError("near_m must be positive")
    p0 = np.asarray(start_ne_m, dtype=float)
    p1 = np.asarray(end_ne_m, dtype=float)
    h0, h1 = float(start_heading_rad), float(end_heading_rad)
    circle_m = 2.0 * np.pi * radius_m
    tol = rel_tol * length_m
    base = shortest_path(p0, h0, p1, h1, radius_m)
    if base.length_m > length_m + tol:
        return
    if float(np.hypot(*(p0 - p1))) <= near_m:
        lead, q, hq = None, p0, h0
    else:
        _, n, e, h = base.sample_uniform(0.25 * radius_m)
        inside = np.nonzero(np.hypot(n - p1[0], e - p1[1]) <= near_m)[0]
        if inside.size == 0:
            return
        i = int(inside[0])
        q, hq = np.array([n[i], e[i]]), float(h[i])
        lead = shortest_path(p0, h0, q, hq, radius_m)
    lead_m = lead.length_m if lead is not None else 0.0
    rest = shortest_path(q, hq, p1, h1, radius_m)
    excess_m = length_m - lead_m - rest.length_m
    most = int(np.floor((excess_m + tol) / circle_m))
    if most == 0:  # the whole path a pattern from the start (each within tol: lengthened_paths checks)
        yield from sorted(lengthened_paths(p0, h0, p1, h1, radius_m, length_m, rel_tol=rel_tol,
                                           scan_points=scan_points, batch=True),
                          key=lambda r: _farthest_m(r, p1))[:per_count]
        return
    kinds = ("R", "L") if turn_sign > 0.0 else ("L", "R")
    for k in (most, most - 1):
        if k < 1:
            continue
        radius_k = max(excess_m / (2.0 * np.pi * k), radius_m)
        for kind in kinds:
            loops = SegmentPath((float(q[0]), float(q[1])), hq, float(radius_m),
                                (Segment(kind, max(excess_m, k * circle_m), radius_k),), f"{k}{kind}O")
            path = _concat(loops if lead is None else _concat(lead, loops), rest)
            if abs(path.length_m - length_m) <= tol:
                yield path


def _farthest_m(path: SegmentPath, point: np.ndarray) -> float:
    """The largest distance of ``path`` from ``point`` (m), on samples a quarter radius apart."""
    _, n, e, _ = path.sample_uniform(0.25 * path.radius_m)
    return float(np.max(np.hypot(n - point[0], e - point[1])))


def _families(p0: np.ndarray, h0: float, p1: np.ndarray, h1: float, radius_m: float, base: SegmentPath) -> tuple:
    """The families of :func:`lengthened_paths` in their yield order, each a callable that makes
    its :class:`_Family` when needed (the later ones only matter in rare geometries)."""
    u1 = np.array([np.cos(h1), np.sin(h1)])
    u0 = np.array([np.cos(h0), np.sin(h0)])
    side = np.array([-np.sin(h1), np.cos(h1)])
    side0 = np.array([-np.sin(h0), np.cos(h0)])
    zero = np.zeros(2)

    def build_final(d):
        w = p1 - d * u1
        first = shortest_path(p0, h0, w, h1, radius_m)
        return _concat(first, SegmentPath(tuple(w), h1, radius_m, (Segment("S", float(d)),), "S"))

    def build_initial(d):
        w = p0 + d * u0
        second = shortest_path(w, h0, p1, h1, radius_m)
        return _concat(SegmentPath(tuple(p0), h0, radius_m, (Segment("S", float(d)),), "S"), second)

    def build_radius(d):
        return shortest_path(p0, h0, p1, h1, radius_m + d)

    def via(origin, direction, heading) -> _Family:
        """Two Dubins legs through an intermediate pose ``origin + d * direction`` with ``heading``."""
        def build(d):
            w = origin + d * direction
            return _concat(shortest_path(p0, h0, w, heading, radius_m), shortest_path(w, heading, p1, h1, radius_m))
        return _Family(((p0, zero, h0, origin, direction, heading, 0.0),
                        (origin, direction, heading, p1, zero, h1, 0.0)), 0.0, build)

    def bulge(sign) -> _Family:
        mn, me, mh = (float(x[0]) for x in base.sample(0.5 * base.length_m))
        return via(np.array([mn, me]), sign * np.array([-np.sin(mh), np.cos(mh)]), mh)

    return (
        lambda: _Family(((p0, zero, h0, p1, -u1, h1, 0.0),), 1.0, build_final),     # final-approach extension
        lambda: _Family(((p0, u0, h0, p1, zero, h1, 0.0),), 1.0, build_initial),    # initial extension
        lambda: via(p1, 1.0 * side, h1), lambda: via(p1, -1.0 * side, h1),         # offset extension, both sides
        lambda: _Family(((p0, zero, h0, p1, zero, h1, 1.0),), 0.0, build_radius),   # wider turns
        lambda: bulge(1.0), lambda: bulge(-1.0),                                   # bulge the shortest path
        lambda: via(p0, u0, h0 + np.pi),                                           # fly ahead, turn back
        lambda: via(p0, side0, h0), lambda: via(p0, -side0, h0),
        lambda: via(p1, -u1, h1 + np.pi))                                          # overfly the target, come back


def _family_paths(fams: list, radius_m: float, length_m: float, grid: np.ndarray, tol: float):
    """Paths of the families ``fams`` whose length is ``length_m`` within ``tol`` (m): every sign
    change of ``L(d) - length`` on ``grid`` (m of ``d``) refined, family by family, smallest ``d``
    first."""
    lengths = _FamilyLengths(fams, radius_m)
    values = (lengths(np.tile(grid, len(fams)), np.repeat(np.arange(len(fams)), grid.size))
              - length_m).reshape(len(fams), grid.size)
    fam, k = np.nonzero((values[:, :-1] <= 0.0) & (values[:, 1:] > 0.0)
                        | (values[:, :-1] >= 0.0) & (values[:, 1:] < 0.0))
    if fam.size == 0:
        return
    b, fb = refine_brackets(lambda d, rows: lengths(d, fam[rows]) - length_m, grid[k], grid[k + 1],
                            values[fam, k], values[fam, k + 1], tol=0.1 * tol, iterations=ROOT_ITERATIONS,
                            jump_slope=JUMP_SLOPE, jump_width=JUMP_WIDTH * length_m, jump_tol=tol,
                            min_width=1e-9 * length_m)
    for j in np.nonzero(np.abs(fb) <= tol)[0]:
        path = fams[fam[j]].build(float(b[j]))
        if abs(path.length_m - length_m) <= tol:
            yield path


@dataclass(frozen=True)
class _Family:
    """A one-parameter family of paths for :func:`lengthened_paths`, ``d`` >= 0 in metres.

    ``legs`` are one or two Dubins legs, each ``(start0, start1, start_heading, end0, end1,
    end_heading, radius_slope)``: the leg runs from ``start0 + d * start1`` to ``end0 + d * end1``
    (``(north_m, east_m)``, headings rad) with radius ``R + d * radius_slope``. The family's
    length is the sum of the legs plus ``straight * d`` (a straight of length ``d``);
    ``build(d)`` makes the path itself."""

    legs: tuple
    straight: float
    build: object


class _FamilyLengths:
    """``L(d)`` of several families, vectorised over (d, family index) pairs (m).

    The legs of all families are stored flat (the affine data of :class:`_Family`), and one
    :func:`shortest_length_m` call evaluates every leg the pairs need. Bit for bit the
    per-family formulas (``D(p0, h0, p1 - d u1, h1, R) + d`` and so on): adding a zero offset,
    a unit or zero slope and a zero straight is exact."""

    def __init__(self, families: Sequence[_Family], radius_m: float):
        legs = [leg for f in families for leg in f.legs]
        self.first = np.cumsum([0] + [len(f.legs) for f in families[:-1]])   # first leg of each family
        self.two = np.array([len(f.legs) == 2 for f in families])
        self.straight = np.array([f.straight for f in families])
        self.radius = float(radius_m)
        self.s0, self.s1, self.hs, self.e0, self.e1, self.he, self.r1 = (
            np.array([np.asarray(leg[i], dtype=float) for leg in legs]) for i in range(7))

    def __call__(self, d: np.ndarray, family: np.ndarray) -> np.ndarray:
        d = np.asarray(d, dtype=float)
        second = np.nonzero(self.two[family])[0]          # pairs whose family has a second leg
        leg = np.concatenate([self.first[family], self.first[family[second]] + 1])
        dl = np.concatenate([d, d[second]])
        start = self.s0[leg] + dl[:, None] * self.s1[leg]
        end = self.e0[leg] + dl[:, None] * self.e1[leg]
        lengths = shortest_length_m(start, self.hs[leg], end, self.he[leg], self.radius + dl * self.r1[leg])
        total = lengths[:d.size].copy()
        total[second] = total[second] + lengths[d.size:]
        return total + self.straight[family] * d
