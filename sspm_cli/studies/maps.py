"""Coupling maps: theta over a grid of two (or one) design parameters, and the refined optimum.

This is the computation behind the paper's "3D maps" (Figs. 3-7): every other parameter is the
config's, the mapped ones run over a grid, and each grid point is a full design evaluated by
:func:`sspm_cli.model.evaluate.evaluate` (eq. 17).  The grid is evaluated in chunks of whole batches (no
per-point Python loop, bounded memory).  Grid points whose geometry does not exist are masked and
counted by reason, never given a value.

theta has sharp V-shaped minima where an off-diagonal term of ``D`` crosses zero (the ``|D_ij|`` of
eq. 17), so the best grid point is only a start: :func:`refine_map` refines the grid's lowest local
minima (:func:`refine_optimum`), each by a batched zoom search (a moving, shrinking window of points
that assumes no smoothness) and then an exact polish: eq. 17 is ``|G_1| + |G_2|`` of two smooth
functions, whose epigraph form SciPy's SLSQP minimises to full precision at the V.  On an
(alpha, beta) map theta depends on alpha + beta only (docs/model.md, "The alpha + beta theorem"):
the optimum is the line ``alpha + beta = s*``, found by a 1-D search over the sum, and that line is
what is reported.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..config.resolve import design_from_config
from ..config.schema import Config
from ..model.epigraph import SINGULAR_RCOND, coupling_pieces, epigraph_constraints, grid_axes as linspace_axes
from ..model.evaluate import evaluate
from ..model.joints import PARTS
from .map_space import (MASK_REASONS, POSE_PARAMETERS, check_params, check_parts, check_points, check_resolution,
                        config_point, resolve_ranges)
from .map_space import MASK_DESCRIPTIONS as MASK_DESCRIPTIONS  # the map's vocabulary, read here by its callers
from .map_space import PARAMETERS as PARAMETERS
from .map_optimum import RefinedOptimum
from .pose import pose_point_theta


#: Designs per batch: large enough that per-call overhead is negligible, small enough that the
#: temporaries of one batch stay in cache (measured fastest on the development machine).
CHUNK = 8192
#: Refinement tolerance in each parameter, relative to the span of its range.
XTOL = 1e-9


# ---------------------------------------------------------------------------------------------
# one code path for every point: grid, config point, refinement

def design_values(params, columns) -> dict:
    """``design_from_config`` keyword values for mapped parameters ``params`` taking ``columns``.

    ``n`` holds ``r_b`` (``r_a = n r_b``); mapped with ``r_a`` it is ``r_b = r_a / n`` instead.
    """
    values = dict(zip(params, columns))
    if "n" in values and "r_a" in values:
        n = values.pop("n")
        values["r_b"] = values["r_a"] / n
    return values


@dataclass(frozen=True)
class PointValues:
    """theta (deg) and the mask reason (0 = valid) of a flat batch of designs."""

    theta_deg: np.ndarray
    theta_parts_deg: np.ndarray | None
    reason: np.ndarray


def evaluate_points(config: Config, params, columns, parts: bool = False) -> PointValues:
    """Evaluate the designs of ``config`` with ``params`` set to ``columns`` (flat arrays of one length).

    Masked designs (see :data:`MASK_REASONS`) get NaN.  No loop over designs: one batch.  With pose
    coordinates among ``params``, theta at those poses (:func:`evaluate_pose_points`).
    """
    if set(params) & set(POSE_PARAMETERS):
        return evaluate_pose_points(config, params, columns, parts)
    result, reason = _evaluate(config, params, columns, parts)
    ok = reason == 0
    theta = np.where(ok, np.degrees(result.theta), np.nan)
    theta_parts = None
    if parts:
        theta_parts = np.where(ok[:, None], np.degrees(result.theta_parts), np.nan)
    return PointValues(theta_deg=theta, theta_parts_deg=theta_parts, reason=reason)


def evaluate_pose_points(config: Config, params, columns, parts: bool = False) -> PointValues:
    """theta (deg) at points that set pose coordinates and at most one design parameter: the design's
    own mask reasons (at neutral), then ``outside_limits`` where the pose leaves the config's stroke
    or joint limits, then ``undefined`` where the model at the pose is (a singular K there)."""
    check_parts(params, parts)
    chosen = dict(zip(params, columns))
    design_params = [name for name in params if name not in POSE_PARAMETERS]
    design_columns = [np.asarray(chosen[name], dtype=float) for name in design_params]
    _, reason = _evaluate(config, design_params, design_columns)
    _, theta, valid, inside = pose_point_theta(
        config, design_values(design_params, design_columns),
        {name: np.asarray(chosen[name], dtype=float) for name in params if name in POSE_PARAMETERS})
    reason = np.broadcast_to(reason, theta.shape).copy()
    for name, flag in (("outside_limits", ~inside), ("undefined", ~valid)):
        reason[(reason == 0) & flag] = MASK_REASONS.index(name) + 1
    return PointValues(theta_deg=np.where(reason == 0, np.degrees(theta), np.nan), theta_parts_deg=None,
                       reason=reason)


def _evaluate(config: Config, params, columns, parts: bool = False):
    """The model's :class:`~sspm_cli.model.evaluate.Evaluation` of the designs and each one's mask reason."""
    design = design_from_config(config, **design_values(params, [np.asarray(c, dtype=float) for c in columns]))
    result = evaluate(design, parts=parts)
    return result, mask_codes(design, result, inertia=bool({"Ixx", "Iyy", "Izz"} & set(params)))


def mask_codes(design, result, inertia: bool = True) -> np.ndarray:
    """(N,) int8 mask code of each design of an evaluation: 0 valid, k: ``MASK_REASONS[k - 1]``, the first
    reason that applies.  ``inertia``: also mask inertias that violate the triangle inequality."""
    lam = result.eigenvalues
    with np.errstate(invalid="ignore"):
        low, high = lam[:, 0], lam[:, 0]
        for k in range(1, lam.shape[1]):  # column by column: a small-axis reduction is slow on big batches
            low, high = np.minimum(low, lam[:, k]), np.maximum(high, lam[:, k])
        ok = result.valid & (low > SINGULAR_RCOND * high)
        if inertia:
            ixx, iyy, izz = design.Ixx, design.Iyy, design.Izz
            ok &= (ixx + iyy >= izz) & (iyy + izz >= ixx) & (izz + ixx >= iyy)
    reason = np.zeros(design.size, dtype=np.int8)
    bad = np.flatnonzero(~ok)
    if bad.size:  # why, for the few that failed: the first reason that applies, in the order of MASK_REASONS
        sub = design.take(bad)
        with np.errstate(invalid="ignore"):
            no_geometry = ~(np.isfinite(sub.H) & (sub.H > 0))
            flags = (no_geometry, ~no_geometry & ~sub.exists, ~(low[bad] > SINGULAR_RCOND * high[bad]),
                     (sub.Ixx + sub.Iyy < sub.Izz) | (sub.Iyy + sub.Izz < sub.Ixx) | (sub.Izz + sub.Ixx < sub.Iyy),
                     np.ones(bad.size, dtype=bool))
        codes = np.zeros(bad.size, dtype=np.int8)
        for code, flag in reversed(list(enumerate(flags, 1))):
            codes[flag] = code
        reason[bad] = codes
    return reason


# ---------------------------------------------------------------------------------------------
# the map

@dataclass(frozen=True)
class MapResult:
    """theta over a grid.  Arrays are indexed ``[i1, i2]`` along ``axes[0]``, ``axes[1]``."""

    config: Config
    params: tuple[str, ...]
    ranges: tuple[tuple[float, float], ...]
    axes: tuple[np.ndarray, ...]
    theta_deg: np.ndarray
    theta_parts_deg: np.ndarray | None  # grid shape + (5,), in the order of joints.PARTS
    reason: np.ndarray                  # grid shape, int8 codes (0 valid, k: MASK_REASONS[k - 1])
    seconds: float                      # evaluation time of the grid

    @property
    def resolution(self) -> tuple[int, ...]:
        return self.theta_deg.shape

    @property
    def points(self) -> int:
        return int(self.theta_deg.size)

    @property
    def masked(self) -> int:
        return int(np.count_nonzero(self.reason))

    def masked_by_reason(self) -> dict[str, int]:
        counts = np.bincount(self.reason.ravel(), minlength=len(MASK_REASONS) + 1)
        return {name: int(counts[k + 1]) for k, name in enumerate(MASK_REASONS) if counts[k + 1]}

    def point(self, index) -> dict[str, float]:
        """Parameter values of the grid point at ``index`` (a tuple of axis indices)."""
        return {name: float(axis[i]) for name, axis, i in zip(self.params, self.axes, index)}

    def best_index(self) -> tuple[int, ...] | None:
        if self.masked == self.points:
            return None
        return tuple(int(i) for i in np.unravel_index(np.nanargmin(self.theta_deg), self.theta_deg.shape))

    def spacing(self) -> tuple[float, ...]:
        return tuple(float(axis[1] - axis[0]) for axis in self.axes)

    def largest_index(self) -> tuple[int, ...] | None:
        """The grid point of the largest theta (what matters over poses); None when every point is masked."""
        if self.masked == self.points:
            return None
        return tuple(int(i) for i in np.unravel_index(np.nanargmax(self.theta_deg), self.theta_deg.shape))

    @functools.cached_property
    def refined(self) -> RefinedOptimum | None:
        """The refined optimum (:func:`refine_map`), computed on first use: None when every grid point is
        masked, and over poses (where the largest theta matters, not a refined minimum)."""
        best = refine_map(self)
        return None if best is None else RefinedOptimum.of(best, self.params)

    @functools.cached_property
    def at_config(self) -> PointValues:
        """theta and each joint part's theta (deg) of the config's own design (pose maps: at neutral)."""
        point = config_point(self.config)
        design_params = [name for name in self.params if name not in POSE_PARAMETERS]
        return evaluate_points(self.config, design_params, [np.atleast_1d(point[name]) for name in design_params],
                               parts=True)


def grid_axes(ranges, resolution) -> tuple[np.ndarray, ...]:
    return linspace_axes(ranges, resolution)


def _grid_chunks(axes, shape, chunk):
    """(begin, end, columns) of consecutive batches of at most ``chunk`` grid points in C order:
    whole rows at a time when a row fits (no index arithmetic), else flat index ranges."""
    total = math.prod(shape)
    if len(shape) == 2 and shape[1] <= chunk:
        rows = chunk // shape[1]
        for first in range(0, shape[0], rows):
            last = min(first + rows, shape[0])
            yield (first * shape[1], last * shape[1],
                   [np.repeat(axes[0][first:last], shape[1]), np.tile(axes[1], last - first)])
        return
    for begin in range(0, total, chunk):
        end = min(begin + chunk, total)
        index = np.unravel_index(np.arange(begin, end), shape)
        yield begin, end, [axis[i] for axis, i in zip(axes, index)]


def coupling_map(config: Config, params, ranges=None, resolution=201, parts: bool = False,
                 chunk: int = CHUNK, progress: Callable[[int, int], None] | None = None) -> MapResult:
    """theta (deg) of ``config`` over a grid of ``params`` (one or two names of :data:`PARAMETERS`).

    ``ranges``: ``{name: (low, high)}`` overriding the defaults (:func:`~sspm_cli.studies.map_space.default_range`);
    ``resolution``: points per axis (an int, or a tuple of one per axis); ``parts``: also theta of each
    joint part alone (the paper's Figs. 3, 4).  The grid is evaluated in batches of ``chunk`` designs;
    ``progress(done, total)`` is called after each.
    """
    params = check_params(config, params)
    ranges = resolve_ranges(config, params, ranges)
    shape = check_points(check_resolution(resolution, len(params)), parts)
    total = math.prod(shape)
    axes = grid_axes(ranges, shape)
    theta = np.empty(total)
    theta_parts = np.empty((total, len(PARTS))) if parts else None
    reason = np.empty(total, dtype=np.int8)
    start = time.perf_counter()
    for begin, end, columns in _grid_chunks(axes, shape, chunk):
        values = evaluate_points(config, params, columns, parts)
        theta[begin:end] = values.theta_deg
        reason[begin:end] = values.reason
        if theta_parts is not None:
            theta_parts[begin:end] = values.theta_parts_deg
        if progress is not None:
            progress(end, total)
    seconds = time.perf_counter() - start
    return MapResult(config=config, params=params, ranges=ranges, axes=axes, theta_deg=theta.reshape(shape),
                     theta_parts_deg=None if theta_parts is None else theta_parts.reshape(shape + (len(PARTS),)),
                     reason=reason.reshape(shape), seconds=seconds)


# ---------------------------------------------------------------------------------------------
# refinement of the best grid point
#
# Both stages work in normalised coordinates u in [0, 1]^d (u = (x - low) / span).
# 1. A batched zoom search from the grid point (no smoothness assumed).
# 2. An exact polish that knows where theta is not smooth.  D's off-diagonal entries come in two
#    pairs, one per coupled block ((y, rx) and (x, ry)), and the two entries of a pair are
#    cross * ratio and cross / ratio with ratio > 0 (modal.modal_damping), so eq. 17 is
#    tan(theta) = |G_1| + |G_2| with G_k = (D_pair_k_a + D_pair_k_b) / sum_i D_ii smooth.  The V
#    of a minimum is a zero of G_1 or G_2.  Minimising t_1 + t_2 subject to t_k >= +-G_k (the
#    epigraph of |G_1| + |G_2|) is a smooth problem that SLSQP solves to full precision at the V.

#: Points per axis of each window of the zoom search (odd: the centre is a grid point).
ZOOM_POINTS = 21
#: The window shrinks to this many of its cells when its best point lies within them (else it moves).
ZOOM_KEEP_CELLS = 4
#: The zoom stops at this half-width (in u); the polish takes it from there to ``XTOL``.
ZOOM_TOL = 1e-7
#: Central-difference step (in u) of the polish's constraint Jacobian.
FD_STEP = 1e-7
#: How many of the grid's local minima are refined (theta has many narrow valleys; the deepest
#: refined minimum is not always in the best grid cell).
REFINE_STARTS = 6


class _Objective:
    """theta and the smooth pieces G_1, G_2 of a design family on normalised points u (M, d)."""

    def __init__(self, config: Config, params, low, span, transform=None):
        self.config, self.params = config, params
        self.low, self.span = np.asarray(low, dtype=float), np.asarray(span, dtype=float)
        self.transform = transform

    def x(self, u):
        return self.low + np.atleast_2d(u) * self.span

    def _result(self, u):
        x = self.x(np.clip(np.atleast_2d(u), 0.0, 1.0))
        columns = [x[:, k] for k in range(x.shape[1])] if self.transform is None else self.transform(x)
        return _evaluate(self.config, self.params, columns)

    def theta(self, u):
        """theta (deg) at each point; masked points are +inf (never chosen)."""
        result, reason = self._result(u)
        return np.where(reason == 0, np.degrees(result.theta), np.inf)

    def pieces(self, u):
        """G (M, 2): tan(theta) = |G_1| + |G_2| (NaN where masked)."""
        result, reason = self._result(u)
        return np.where((reason == 0)[:, None], coupling_pieces(result), np.nan)


def _zoom_search(objective: _Objective, start, half, tolerance=ZOOM_TOL):
    """Minimise theta from ``start`` (u) with a moving, shrinking window of grid points.

    Each step evaluates ``ZOOM_POINTS`` per axis over ``centre +- half`` (clipped to the box) in
    one batch.  The centre moves to the window's best point; the window shrinks to
    ``ZOOM_KEEP_CELLS`` of its cells when that point is near the centre, and keeps its size when it
    is near the edge (following a valley).  Stops when the half-width is below ``tolerance``.
    """
    x = np.array(start, dtype=float)
    fx = float(objective.theta(x)[0])
    half = float(half)
    dims = x.size
    offsets = np.stack([g.ravel() for g in np.meshgrid(*[np.linspace(-1, 1, ZOOM_POINTS)] * dims,
                                                       indexing="ij")], axis=-1)
    cells = (ZOOM_POINTS - 1) / 2
    for _ in range(400):
        if half <= tolerance:
            break
        centre = x
        points = np.clip(x + half * offsets, 0.0, 1.0)
        values = objective.theta(points)
        k = int(np.argmin(values))
        if values[k] < fx:
            x, fx = points[k], float(values[k])
        # the best point's own displacement, not its offset: at the box's edge the clipped offsets
        # all land on the edge, and the window would move along it without ever shrinking
        if np.max(np.abs(points[k] - centre)) / half * cells <= ZOOM_KEEP_CELLS + 1e-9:
            half *= ZOOM_KEEP_CELLS / cells
    return x, fx


def _epigraph_polish(objective: _Objective, start):
    """Minimise |G_1| + |G_2| from ``start`` (u) as the smooth problem min t_1 + t_2, t_k >= +-G_k."""
    dims = len(start)
    eye = np.eye(dims)
    cache: dict[tuple, Any] = {}

    def jacobian_batch(u):
        key = tuple(u)
        if key not in cache:
            points = np.vstack([u[None], np.clip(u + FD_STEP * eye, 0, 1), np.clip(u - FD_STEP * eye, 0, 1)])
            G = objective.pieces(points)
            step = points[1:dims + 1] - points[dims + 1:]
            dG = (G[1:dims + 1] - G[dims + 1:]) / np.diag(step)[:, None]  # (dims, 2)
            cache.clear()
            cache[key] = (G[0], dG.T)  # (2,), (2, dims)
        return cache[key]

    def constraints(z):
        G, _ = jacobian_batch(z[:dims])
        return epigraph_constraints(G, z[dims:])

    def constraints_jacobian(z):
        _, dG = jacobian_batch(z[:dims])
        top = np.hstack([-dG, np.eye(2)])
        bottom = np.hstack([dG, np.eye(2)])
        return np.vstack([top, bottom])

    G0, _ = jacobian_batch(np.asarray(start, dtype=float))
    if not np.all(np.isfinite(G0)):
        return None
    z0 = np.concatenate([start, np.abs(G0)])
    gradient = np.concatenate([np.zeros(dims), np.ones(2)])
    from scipy.optimize import minimize  # imported here: keeps `sspm --help` fast

    with np.errstate(invalid="ignore", divide="ignore"):
        result = minimize(lambda z: z[dims] + z[dims + 1], z0, jac=lambda z: gradient, method="SLSQP",
                          bounds=[(0.0, 1.0)] * dims + [(0.0, None)] * 2,
                          constraints=[{"type": "ineq", "fun": constraints, "jac": constraints_jacobian}],
                          options={"ftol": 1e-16, "maxiter": 200})
    u = np.clip(result.x[:dims], 0.0, 1.0)
    return u if np.all(np.isfinite(u)) else None


def _refine(objective: _Objective, start_u, half):
    """Zoom, then the exact polish; the lower of the two (by theta as the model computes it)."""
    x, fx = _zoom_search(objective, start_u, half)
    polished = _epigraph_polish(objective, x)
    if polished is not None:
        fp = float(objective.theta(polished)[0])
        if fp <= fx:
            x, fx = polished, fp
    # an optimum within round-off of the box's edge is on it (0.0 reads better than 3.7e-17)
    snapped = np.where(x < XTOL, 0.0, np.where(x > 1.0 - XTOL, 1.0, x))
    if np.any(snapped != x):
        fs = float(objective.theta(snapped)[0])
        if fs <= fx:
            x, fx = snapped, fs
    return x, fx


def refine_optimum(config: Config, params, ranges, start, step=None) -> dict:
    """Refine a (grid) optimum of theta to about ``XTOL`` times each range's span.

    ``ranges``: one (low, high) per parameter (or ``{name: (low, high)}``); ``start``: the starting
    point ({name: value} or a sequence in the order of ``params``); ``step``: the grid spacing there
    (default 1/200 of each range), which sizes the first search window.
    Returns ``{name: value, ..., "theta_deg": ..., "start_theta_deg": ...}``.
    An (alpha, beta) pair is refined along alpha + beta only (:func:`refine_alpha_beta`).
    """
    params = check_params(config, params)
    ranges = resolve_ranges(config, params, ranges if isinstance(ranges, dict) else dict(zip(params, ranges)))
    if set(params) == {"alpha", "beta"}:
        return refine_alpha_beta(config, params, ranges, start, step)
    x0 = np.array([start[name] for name in params] if isinstance(start, dict) else start, dtype=float)
    low = np.array([r[0] for r in ranges])
    span = np.array([r[1] for r in ranges]) - low
    step = span / 200 if step is None else np.asarray(step, dtype=float)
    objective = _Objective(config, params, low, span)
    u0 = (x0 - low) / span
    f0 = float(objective.theta(u0)[0])
    u, fu = _refine(objective, u0, 2 * float(np.max(step / span)))
    x = objective.x(u)[0]
    return {name: float(v) for name, v in zip(params, x)} | {
        "theta_deg": fu if math.isfinite(fu) else math.nan, "start_theta_deg": f0 if math.isfinite(f0) else math.nan}


def alpha_beta_segment(s, ranges, toward):
    """The point of ``alpha + beta = s`` inside the box ``ranges`` ((alpha range), (beta range))
    nearest to ``toward`` = (alpha, beta); ``s`` may be an array.  Returns (alpha, beta)."""
    (a_lo, a_hi), (b_lo, b_hi) = ranges
    s = np.asarray(s, dtype=float)
    alpha = np.clip((s + toward[0] - toward[1]) / 2, np.maximum(a_lo, s - b_hi), np.minimum(a_hi, s - b_lo))
    return alpha, s - alpha


def refine_alpha_beta(config: Config, params, ranges, start=None, step=None) -> dict:
    """The optimal line ``alpha + beta = s*`` of an (alpha, beta) map.

    theta depends on alpha and beta only through s = alpha + beta (docs/model.md, "The alpha + beta
    theorem"), so the search is 1-D over s in [alpha_lo + beta_lo, alpha_hi + beta_hi]: a batched
    profile of s, then the zoom and exact polish from its lowest local minima.  Returns ``alpha_plus_beta`` and the line's two ends
    inside the box, ``theta_deg``, and under the names alpha, beta the point of the line nearest to
    the config's own (alpha, beta) (a representative: every point of the line has the same theta).
    """
    order = [params.index("alpha"), params.index("beta")]
    box = [ranges[order[0]], ranges[order[1]]]
    point = config_point(config)
    toward = (point["alpha"], point["beta"])
    s_low, s_high = box[0][0] + box[1][0], box[0][1] + box[1][1]

    def transform(x):
        alpha, beta = alpha_beta_segment(x[:, 0], box, toward)
        return [alpha, beta] if order == [0, 1] else [beta, alpha]

    objective = _Objective(config, params, [s_low], [s_high - s_low], transform)
    profile_u = np.linspace(0.0, 1.0, 4001)
    profile = objective.theta(profile_u[:, None])
    f0 = math.nan
    if start is not None:
        s0 = (start["alpha"] + start["beta"]) if isinstance(start, dict) else float(start[order[0]] + start[order[1]])
        f0 = float(objective.theta(np.array([[(s0 - s_low) / (s_high - s_low)]]))[0])
    best_u, best_f = None, math.inf
    for k in _local_minima(np.where(np.isinf(profile), np.nan, profile), REFINE_STARTS):
        u, f = _refine(objective, profile_u[k:k + 1], 2 * (profile_u[1] - profile_u[0]))
        if f < best_f:
            best_u, best_f = u, f
    if best_u is None:
        return {"alpha": math.nan, "beta": math.nan, "theta_deg": math.nan, "start_theta_deg": f0,
                "alpha_plus_beta": math.nan, "line": None}
    s = float(objective.x(best_u)[0, 0])
    ends = [max(box[0][0], s - box[1][1]), min(box[0][1], s - box[1][0])]
    alpha, beta = alpha_beta_segment(s, box, toward)
    return {"alpha": float(alpha), "beta": float(beta), "theta_deg": best_f, "start_theta_deg": f0,
            "alpha_plus_beta": s,
            "line": {"alpha_plus_beta": s, "from": {"alpha": ends[0], "beta": s - ends[0]},
                     "to": {"alpha": ends[1], "beta": s - ends[1]}}}


def _local_minima(values, count):
    """Flat indices of up to ``count`` grid points no higher than any neighbour, lowest first
    (NaN cells excluded)."""
    values = np.where(np.isnan(values), np.inf, values)
    padded = np.pad(values, 1, mode="constant", constant_values=np.inf)
    is_min = np.isfinite(values)
    for offset in np.ndindex(*(3,) * values.ndim):
        if any(o != 1 for o in offset):
            is_min &= values <= padded[tuple(slice(o, o + s) for o, s in zip(offset, values.shape))]
    flat = np.flatnonzero(is_min)
    return flat[np.argsort(values.ravel()[flat], kind="stable")[:count]]


def refine_map(result: MapResult, starts: int = REFINE_STARTS) -> dict | None:
    """The refined optimum of a map: :func:`refine_optimum` from each of the ``starts`` lowest local
    minima of the grid, the lowest result kept, with ``grid`` (the best grid point) added.  None
    when every grid point is masked."""
    best_index = result.best_index()
    if best_index is None or set(result.params) & set(POSE_PARAMETERS):
        return None  # over poses the largest theta matters, not a refined minimum (map_report)
    grid_best = result.point(best_index) | {"theta_deg": float(result.theta_deg[best_index])}
    step = result.spacing()
    if set(result.params) == {"alpha", "beta"}:
        best = refine_alpha_beta(result.config, result.params, result.ranges, grid_best, step)
    else:
        best = None
        for flat in _local_minima(result.theta_deg, starts):
            start = result.point(np.unravel_index(flat, result.theta_deg.shape))
            candidate = refine_optimum(result.config, result.params, result.ranges, start, step)
            if best is None or candidate["theta_deg"] < best["theta_deg"]:
                best = candidate
        assert best is not None  # the grid's best point is among the local minima
        best["start_theta_deg"] = grid_best["theta_deg"]
    assert best is not None
    best["grid"] = grid_best
    return best


# ---------------------------------------------------------------------------------------------
# the acceptable region and the report

def acceptable_region(result: MapResult, threshold_deg: float) -> dict:
    """Where theta <= threshold: the fraction of grid points (masked points count as not acceptable),
    the fraction of the valid ones, and the extent along each axis (None when empty)."""
    acceptable = result.theta_deg <= threshold_deg  # NaN compares False
    count = int(np.count_nonzero(acceptable))
    valid = result.points - result.masked
    extent = {}
    for k, (name, axis) in enumerate(zip(result.params, result.axes)):
        other = tuple(j for j in range(acceptable.ndim) if j != k)
        along = np.any(acceptable, axis=other) if other else acceptable
        extent[name] = [float(axis[along].min()), float(axis[along].max())] if along.any() else None
    return {"acceptable_fraction": count / result.points,
            "acceptable_fraction_of_valid": count / valid if valid else None,
            "acceptable_points": count, "acceptable_extent": extent}


#: An optimum within this fraction of a range's span of its end is on the edge (the refinement
#: resolves the optimum to 1e-6 of each range).
EDGE_TOLERANCE = 1e-6


def optimum_at_edge(result: MapResult, best: RefinedOptimum) -> list[str]:
    """The parameters whose range ends where the refined optimum lies: widening that range may move
    the optimum, so it is the best inside the map, not a minimum.  The lower end 0 of alpha and
    beta is the geometry's own limit and does not count.  On an (alpha, beta) map the optimum is
    the line alpha + beta = s*: ``alpha_plus_beta`` when s* is at an end of what the box reaches."""
    if set(result.params) == {"alpha", "beta"}:
        (a_low, a_high), (b_low, b_high) = result.ranges
        low, high = a_low + b_low, a_high + b_high
        s = best.alpha_plus_beta
        near = EDGE_TOLERANCE * (high - low)
        if s is None:
            return []
        return ["alpha_plus_beta"] if (s >= high - near or (low > 0 and s <= low + near)) else []
    edges = []
    for name, (low, high) in zip(result.params, result.ranges):
        near = EDGE_TOLERANCE * (high - low)
        value = best.point[name]
        hard_low = name in ("alpha", "beta") and low == 0
        if value >= high - near or (value <= low + near and not hard_low):
            edges.append(name)
    return edges
