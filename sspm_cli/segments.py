"""Exact distance between line segments, batched (for strut-to-strut interference).

The closest points of two segments ``P(s) = p1 + s (q1 - p1)`` and ``Q(t) = p2 + t (q2 - p2)``,
``s, t`` in ``[0, 1]``, minimise the convex quadratic ``|P(s) - Q(t)|^2``.  The closed form with
clamping (Lumelsky 1985; the formulation of Ericson, *Real-Time Collision Detection*, 5.1.9) takes
the unconstrained ``s`` of the two infinite lines, clamps it to ``[0, 1]``, takes the ``t`` closest
to that point and, when that ``t`` leaves ``[0, 1]``, clamps ``t`` and recomputes ``s`` for it.
Parallel segments (``|d1 x d2|`` zero to round-off) start from ``s = 0``: every ``s`` of the overlap
is then equally close, and the clamping finds the endpoint case.  Segments must have non-zero length.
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
    parallel = denom <= 1e-14 * a * e
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(parallel, 0.0, np.clip((b * f - c * e) / np.where(parallel, 1.0, denom), 0.0, 1.0))
        t = (b * s + f) / e
        # the t of the clamped s left segment 2: clamp t, then s is the point of segment 1 closest to it
        s = np.where(t < 0.0, np.clip(-c / a, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / a, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    gap = (p1 + s[..., None] * d1) - (p2 + t[..., None] * d2)
    return np.linalg.norm(gap, axis=-1), s, t
