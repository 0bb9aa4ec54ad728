"""Exact distance between line segments, batched (for strut-to-strut interference).

The closest points of two segments ``P(s) = p1 + s (q1 - p1)`` and ``Q(t) = p2 + t (q2 - p2)``,
``s, t`` in ``[0, 1]``, minimise the convex quadratic ``|P(s) - Q(t)|^2`` over the unit square (the
closed form with clamping of Lumelsky 1985; Ericson, *Real-Time Collision Detection*, 5.1.9).  The
minimum is either the common perpendicular of the two lines, when its feet lie on both segments,
or on an edge of the square, where the one-dimensional minimum is a clamped projection: the point of
one segment closest to an endpoint of the other.  All five candidates are evaluated and the least
kept, so (nearly) parallel segments, where the perpendicular is ill-defined, are exact too: their
minimum is always on an edge.  Segments must have non-zero length.

:func:`segment_minimum` gives the least of the five as :func:`segment_candidates` computes them, bit
for bit, from one corner of the square wherever convexity proves it the least.
"""

from __future__ import annotations

import numpy as np


def _dot(u, v):
    """``u . v`` of component tuples, summed as ``(u0 v0 + u2 v2) + u1 v1`` (the order of numpy's einsum)."""
    return (u[0] * v[0] + u[2] * v[2]) + u[1] * v[1]


def segment_candidates(d1, d2, r):
    """The five candidate closest-point pairs of segments with directions ``d1 = q1 - p1``,
    ``d2 = q2 - p2`` and offset ``r = p1 - p2`` (component tuples, each (...)): their distances, ``s``
    and ``t``, each (5, ...): the clamped common perpendicular, then the edges s = 0, s = 1, t = 0, t = 1."""
    a = _dot(d1, d1)
    e = _dot(d2, d2)
    b = _dot(d1, d2)
    c = _dot(d1, r)
    f = _dot(d2, r)
    denom = a * e - b * b  # = |d1 x d2|^2 >= 0
    with np.errstate(divide="ignore", invalid="ignore"):
        # the common perpendicular (clamped into the square: any point of the square is a candidate)
        s_line = np.where(denom > 0, np.clip((b * f - c * e) / np.where(denom > 0, denom, 1.0), 0.0, 1.0), 0.0)
        t_line = np.clip((b * s_line + f) / e, 0.0, 1.0)
        # the edges s = 0, s = 1, t = 0, t = 1: the clamped projections
        zero, one = np.zeros_like(a), np.ones_like(a)
        s = np.stack([s_line, zero, one, np.clip(-c / a, 0.0, 1.0), np.clip((b - c) / a, 0.0, 1.0)])
        t = np.stack([t_line, np.clip(f / e, 0.0, 1.0), np.clip((b + f) / e, 0.0, 1.0), zero, one])
    square = 0.0
    for k in range(3):
        gap = r[k] + s * d1[k] - t * d2[k]
        square = square + gap * gap
    return np.sqrt(square), s, t


#: A corner of the square is proven the least of the five candidates where the derivatives there point
#: into the square by more than this times ``M^2 = |r|^2 + |d1|^2 + |d2|^2`` (and the perpendicular's
#: numerator clears its clamp by this times ``M^4``): ~4500 eps, over 100 times the round-off of the
#: computed squares, of the dot products and of the perpendicular's numerator (a few tens of eps each).
CORNER_MARGIN = 1e-12
#: Fewer segment pairs than this take the five candidates directly in :func:`segment_minimum`.
FEW_PAIRS = 64


def segment_minimum(d1, d2, r):
    """``np.min(segment_candidates(d1, d2, r)[0], axis=0)``, bit for bit, with less arithmetic where the
    closest points are both segments' start points (``s = t = 0``) or both end points (``s = t = 1``).

    ``f(s, t) = |r + s d1 - t d2|^2`` is convex, so a corner where its gradient points into the square
    (``c = d1 . r > 0`` and ``f = d2 . r < 0`` at ``(0, 0)``; ``d1 . g < 0 < d2 . g`` at ``(1, 1)``,
    ``g = r + d1 - d2``) is its minimum over the square, and any candidate point ``z`` elsewhere on an
    edge lies above it by at least ``2 |c|`` or ``2 |f|`` (their counterparts at ``(1, 1)``).  Where that
    is more than the round-off of the computed squares (:data:`CORNER_MARGIN`) and the perpendicular
    clamps to the corner, the clamps of :func:`segment_candidates` land exactly on the corner, the other
    candidates compute larger, and the least of the five is the corner's ``|r|`` (``|g|``), computed here
    with the same arithmetic; elsewhere all five are computed.  The strut clearance's tied candidates are
    such corners: two struts' neighbouring lower joints, or upper joints.  Below :data:`FEW_PAIRS` pairs
    the five are computed at once (fewer numpy calls than the proof).
    """
    if np.size(d1[0]) < FEW_PAIRS:
        return np.atleast_1d(np.min(segment_candidates(d1, d2, r)[0], axis=0))
    a = _dot(d1, d1)
    e = _dot(d2, d2)
    b = _dot(d1, d2)
    c = _dot(d1, r)
    f = _dot(d2, r)
    size = _dot(r, r) + a + e
    scale = CORNER_MARGIN * size
    with np.errstate(invalid="ignore", over="ignore"):
        # the perpendicular's numerator b f - c e (against its denominator a e - b^2 at (1, 1)): ~M^4
        low = (c > scale) & (f < -scale) & (b * f - c * e < -scale * size)
        high = (c + a - b < -scale) & (f + b - e > scale) & (b * (b + f) - e * (a + c) > scale * size)
    proven = np.atleast_1d(np.isfinite(scale) & (low | high))
    square = 0.0
    for k in range(3):
        gap = np.where(high, (r[k] + d1[k]) - d2[k], r[k])  # r + s d1 - t d2 at s = t = 1 and at s = t = 0
        square = square + gap * gap
    distance = np.atleast_1d(np.sqrt(square))
    rest = np.nonzero(~proven)
    if rest[0].size:
        subset = (tuple(x[k][rest] for k in range(3)) for x in (d1, d2, r))
        distance[rest] = np.min(segment_candidates(*subset)[0], axis=0)
    return distance


def segment_distance(p1, q1, p2, q2):
    """Distance (...) between segments ``[p1, q1]`` and ``[p2, q2]`` (each (..., 3), broadcast together),
    and the parameters ``s``, ``t`` (...) of the closest points ``p1 + s (q1 - p1)``, ``p2 + t (q2 - p2)``.
    """
    p1, q1, p2, q2 = (np.asarray(x, dtype=float) for x in (p1, q1, p2, q2))
    d1, d2, r = (tuple(x[..., k] for k in range(3)) for x in (q1 - p1, q2 - p2, p1 - p2))
    distance, s, t = segment_candidates(d1, d2, r)
    best = np.argmin(distance, axis=0)[None]
    return tuple(np.take_along_axis(x, best, axis=0)[0] for x in (distance, s, t))


def segment_distance_squared(d1, d2, r, a, e):
    """The squared distance for component-major inputs, by one clamped candidate instead of five (the
    closed form of Ericson 5.1.9: the perpendicular's ``s`` clamped, ``t`` from it, and where ``t``
    leaves ``[0, 1]`` it is clamped and ``s`` re-projected).  ``d1``, ``d2``, ``r``: tuples of the
    three components of ``q1 - p1``, ``q2 - p2``, ``p1 - p2``; ``a = |d1|^2``, ``e = |d2|^2``.

    The square of :func:`segment_distance` up to round-off (``~eps`` times the squared lengths); a third
    of its arithmetic, for screening many segment pairs (the strut clearance takes its minimum from
    :func:`segment_minimum`).
    """
    b = d1[0] * d2[0] + d1[1] * d2[1] + d1[2] * d2[2]
    c = d1[0] * r[0] + d1[1] * r[1] + d1[2] * r[2]
    f = d2[0] * r[0] + d2[1] * r[1] + d2[2] * r[2]
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 0, (b * f - c * e) / denom, 0.0)
        np.clip(s, 0.0, 1.0, out=s)
        t = (b * s + f) / e
        s = np.where(t < 0, -c / a, np.where(t > 1, (b - c) / a, s))
    np.clip(s, 0.0, 1.0, out=s)
    np.clip(t, 0.0, 1.0, out=t)
    gap = r[0] + s * d1[0] - t * d2[0]
    square = gap * gap
    for k in (1, 2):
        gap = r[k] + s * d1[k] - t * d2[k]
        square += gap * gap
    return square
