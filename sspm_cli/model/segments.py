"""Exact distance between line segments, batched (for strut-to-strut interference).

The closest points of two segments ``P(s) = p1 + s (q1 - p1)`` and ``Q(t) = p2 + t (q2 - p2)``,
``s, t`` in ``[0, 1]``, minimise the convex quadratic ``|P(s) - Q(t)|^2`` over the unit square (the
closed form with clamping of Lumelsky 1985; Ericson, *Real-Time Collision Detection*, 5.1.9).  The
minimum is either the common perpendicular of the two lines, when its feet lie on both segments,
or on an edge of the square, where the one-dimensional minimum is a clamped projection: the point of
one segment closest to an endpoint of the other.  All five candidates are evaluated and the least
kept, so (nearly) parallel segments, where the perpendicular is ill-defined, are exact too: their
minimum is always on an edge.  Segments must have non-zero length.
"""

from __future__ import annotations

import numpy as np


def _dot(u, v):
    return np.einsum("...i,...i->...", u, v)


def segment_distance(p1, q1, p2, q2):
    """Distance (...) between segments ``[p1, q1]`` and ``[p2, q2]`` (each (..., 3), broadcast together),
    and the parameters ``s``, ``t`` (...) of the closest points ``p1 + s (q1 - p1)``, ``p2 + t (q2 - p2)``.
    """
    p1, q1, p2, q2 = (np.asarray(x, dtype=float) for x in (p1, q1, p2, q2))
    d1 = q1 - p1
    d2 = q2 - p2
    r = p1 - p2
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
    s = np.stack([s_line, np.zeros_like(a), np.ones_like(a), np.clip(-c / a, 0.0, 1.0), np.clip((b - c) / a, 0.0, 1.0)])
    t = np.stack([t_line, np.clip(f / e, 0.0, 1.0), np.clip((b + f) / e, 0.0, 1.0), np.zeros_like(a), np.ones_like(a)])
    distance = np.linalg.norm(r + s[..., None] * d1 - t[..., None] * d2, axis=-1)
    best = np.argmin(distance, axis=0)[None]
    return tuple(np.take_along_axis(x, best, axis=0)[0] for x in (distance, s, t))
