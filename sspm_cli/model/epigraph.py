"""What ``sspm map``'s refinement and ``sspm optimize``'s step (e) share: the regularity test of K,
theta of a batch where it is defined, the two smooth pieces of theta's epigraph, and grid axes.

theta has V-shaped minima (the ``|D_ij|`` of eq. 17): ``tan(theta) = |G_1| + |G_2|`` with
``G_1 = (D_x,ry + D_y,rx) / tr D`` and ``G_2`` the same of the other coupled pair, each a smooth
function of the design.  Minimising ``t_1 + t_2`` subject to ``t_k >= +-G_k`` (the epigraph of
``|G_1| + |G_2|``) is then a smooth problem that a constrained minimiser solves at the V.
"""

from __future__ import annotations

import numpy as np

from .design import Design
from .evaluate import Evaluation, evaluate

#: K counts as singular when its smallest eigenvalue is below this fraction of its largest (all
#: eigenvalues of K u = lambda M u are in 1/kg, so the ratio is dimensionless).  At alpha + beta =
#: pi/p the yaw eigenvalue is round-off (~1e-32 relative); any real design is far above 1e-14.
SINGULAR_RCOND = 1e-14


def regular_stiffness(eigenvalues: np.ndarray) -> np.ndarray:
    """(N,) True where K's eigenvalues (N, 6) are not singular (:data:`SINGULAR_RCOND`)."""
    with np.errstate(invalid="ignore"):
        return eigenvalues.min(axis=-1) > SINGULAR_RCOND * eigenvalues.max(axis=-1)


def usable_theta_deg(design: Design) -> tuple[np.ndarray, Evaluation]:
    """theta (deg, eq. 17) of a batch, NaN where the design is invalid or K is singular, and the
    evaluation."""
    result = evaluate(design, parts=False)
    ok = result.valid & regular_stiffness(result.eigenvalues)
    return np.where(ok, np.degrees(result.theta), np.nan), result


def coupling_pieces(result: Evaluation) -> np.ndarray:
    """G (N, 2): the two coupled blocks of eq. 17, ``tan(theta) = |G_1| + |G_2|``."""
    coupling, total = result.D.coupling, result.D.diagonal.sum(axis=-1)
    return np.stack([coupling[:, 0] + coupling[:, 1], coupling[:, 2] + coupling[:, 3]], axis=-1) / total[:, None]


def epigraph_constraints(G: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The epigraph constraints ``t_k - G_k >= 0`` and ``t_k + G_k >= 0`` (4,) of ``t_1 + t_2``."""
    return np.concatenate([t - G, t + G])


def grid_axes(ranges, counts) -> tuple[np.ndarray, ...]:
    """Evenly spaced points of each ``(low, high)`` range, ``count`` each (both ends included)."""
    return tuple(np.linspace(low, high, count) for (low, high), count in zip(ranges, counts))
