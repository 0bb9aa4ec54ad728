"""Where the neutral-pose checks of the step (e) specs fail on the maps of steps (c) and (d), at the
slice each map is drawn at (:func:`failing_region`): the region the figures shade, so that a reader
sees why the answer is not at the map's own optimum.  The checks are the necessary conditions of the
grid stage (:meth:`~.space.DesignSpace.neutral_bounds` and the neutral strut clearance): a point
outside the region may still fail a spec over the workspace."""

from __future__ import annotations

import numpy as np

from ..maps import MapResult
from .settings import ORDER
from .space import DesignSpace

#: Map points checked together (bounded memory at any strut count).
CHUNK = 4096
#: The checks are made on at most this many points per axis of the map (every k-th point, the last
#: kept), each map point shaded as its nearest checked point: a shade, not a number (about 0.2 s a map).
REGION_POINTS = 51


def _coarse(size: int) -> tuple[np.ndarray, np.ndarray]:
    """The checked indices of an axis of ``size`` points and, for each point, its nearest checked one."""
    stride = max(1, -(-(size - 1) // (REGION_POINTS - 1)))
    checked = np.unique(np.append(np.arange(0, size, stride), size - 1))
    nearest = np.abs(np.arange(size)[:, None] - checked[None, :]).argmin(axis=1)
    return checked, nearest


def failing_region(space: DesignSpace, result: MapResult, plane: dict) -> np.ndarray:
    """(len(x), len(y)) True where a design of the map (its two parameters at the grid point, the
    other two at ``plane``) with a value fails a neutral-pose check (checked on at most
    :data:`REGION_POINTS` points per axis, each point shaded as its nearest checked one)."""
    x, y = result.axes
    p1, p2 = result.params
    (ix, nx), (iy, ny) = _coarse(len(x)), _coarse(len(y))
    X, Y = np.meshgrid(np.asarray(x)[ix], np.asarray(y)[iy], indexing="ij")
    points = {name: np.full(X.size, float(plane[name])) for name in ORDER if name not in (p1, p2)}
    points[p1], points[p2] = X.ravel(), Y.ravel()
    ok = np.empty(X.size, dtype=bool)
    for start in range(0, X.size, CHUNK):
        part = space.design({name: points[name][start:start + CHUNK] for name in ORDER})
        ok[start:start + CHUNK] = space.neutral_bounds(part) & space.clearance_bound(part)
    return ~ok.reshape(X.shape)[np.ix_(nx, ny)] & (np.asarray(result.reason) == 0)


def failing_regions(space: DesignSpace, maps: dict, c_plane: dict, d_plane: dict) -> dict:
    """:func:`failing_region` of the (n, h) map at ``c_plane`` (alpha, beta of step (c)) and of the
    (alpha, beta) map at ``d_plane`` (the step (c) design's n, h); none without specs."""
    if not space.spec_names:
        return {}
    return {"n_h": failing_region(space, maps["n_h"], c_plane),
            "alpha_beta": failing_region(space, maps["alpha_beta"], d_plane)}
