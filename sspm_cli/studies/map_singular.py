"""The cells of a coupling map that the singular line ``alpha + beta = pi/p`` crosses.

There every strut points at the axis (the horizontal chord's angle ``pi/p - alpha - beta`` is 0), the
yaw stiffness vanishes and K is singular (:data:`sspm_cli.model.epigraph.SINGULAR_RCOND`): the
designs on the line are masked, but a grid point is on it only by chance, and those beside it are
real, nearly singular designs whose theta runs up to 90 deg, a bright ridge one cell wide.  A map's
figure draws the cells the line crosses as masked, each one checked by the model: the design of
the cell on the line must be singular by the same rule that masks grid points.
"""

from __future__ import annotations

import numpy as np

from .map_space import MASK_REASONS, POSE_PARAMETERS, config_point
from .maps import MapResult, evaluate_points

#: The mask code of a singular K.
SINGULAR_CODE = MASK_REASONS.index("singular_K") + 1


def singular_cells(result: MapResult) -> np.ndarray | None:
    """(grid shape) bool: the cells (a grid point +- half a spacing) that hold a design with
    ``alpha + beta = pi/p`` whose K is singular; None when no cell does (a map over neither alpha nor
    beta, or over poses)."""
    mapped = [name for name in ("alpha", "beta") if name in result.params]
    if not mapped or set(result.params) & set(POSE_PARAMETERS) or result.theta_deg.ndim != 2:
        return None
    grids = dict(zip(result.params, np.meshgrid(*result.axes, indexing="ij")))
    point = config_point(result.config)
    total = grids.get("alpha", point["alpha"]) + grids.get("beta", point["beta"])
    gap = np.broadcast_to(np.pi / (result.config.struts // 2) - total, result.theta_deg.shape)
    half = {name: abs(step) / 2 for name, step in zip(result.params, result.spacing()) if name in mapped}
    reach = sum(half.values())
    near = np.nonzero(np.abs(gap) <= reach)
    if not near[0].size:
        return None
    # the cell's design on the line: each mapped angle moved by its share of the gap (within its half spacing)
    columns = [grids[name][near] + (gap[near] * half[name] / reach if name in half else 0.0)
               for name in result.params]
    codes = evaluate_points(result.config, result.params, columns).reason
    cells = np.zeros(result.theta_deg.shape, dtype=bool)
    cells[near] = codes == SINGULAR_CODE
    return cells if cells.any() else None
