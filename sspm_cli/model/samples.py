"""Workspace samples: the poses at which step (e) takes its workspace indices and the coupling over
the workspace (docs/reference/specs.md).

The neutral pose; Gauss-Jacobi radial nodes on the rays of a sphere rule (the volume quadrature of
:mod:`sspm_cli.model.workspace`), the boundary point of each ray; and points along all twelve
single-axis excursions up to their limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .design import Design
from .workspace import MotionLimits, design_ray_limits, excursions, radial_rule, sphere_rule


#: Default sample resolution: polar nodes of the sphere rule, radial nodes per ray, and fractions of
#: each single-axis excursion.
SAMPLE_POLAR = 16
SAMPLE_RADIAL = 3
PATH_FRACTIONS = (0.25, 0.5, 0.75, 1.0)


@dataclass(frozen=True)
class WorkspaceSamples:
    """Sample poses of a batch's workspace: ``pose`` (Q, N, 6) pose vectors, ``weight`` (Q, N) volume
    weights (summing to the workspace volume; 0 for the neutral, boundary and excursion samples)."""

    pose: np.ndarray
    weight: np.ndarray

    @property
    def count(self) -> int:
        return int(self.pose.shape[0])


def workspace_samples(design: Design, limits: MotionLimits, excursion_result=None, polar: int = SAMPLE_POLAR,
                      radial: int = SAMPLE_RADIAL, fractions=PATH_FRACTIONS) -> WorkspaceSamples:
    """The neutral pose; on every ray ``u`` of :func:`sphere_rule` ``(polar, p)`` the Gauss-Jacobi nodes
    ``t_j r*(u) u`` (weights ``w_u r*^3 w_j``, :func:`radial_rule`) and the boundary point ``r*(u) u``;
    and ``fractions`` of each of the twelve single-axis excursions."""
    u, w = sphere_rule(polar, design.p)
    reach = design_ray_limits(design, limits, u).reach.T                 # (K, N)
    t, wt = radial_rule(radial)
    t = np.append(t, 1.0)
    wt = np.append(wt, 0.0)
    positions = t[:, None, None, None] * reach[None, :, :, None] * u[None, :, None, :]   # (J, K, N, 3)
    weights = wt[:, None, None] * w[None, :, None] * reach[None] ** 3                     # (J, K, N)
    if excursion_result is None:
        excursion_result = excursions(design, limits)
    path = excursion_result.path_poses(fractions)                        # (F, N, 12, 6)
    path = np.moveaxis(path, 2, 1).reshape(-1, design.size, 6)
    positions = positions.reshape(-1, design.size, 3)
    pose = np.concatenate([np.zeros((1, design.size, 6)),
                           np.concatenate([positions, np.zeros_like(positions)], axis=-1), path])
    weight = np.concatenate([np.zeros((1, design.size)), weights.reshape(-1, design.size),
                             np.zeros(path.shape[:2])])
    return WorkspaceSamples(pose=pose, weight=weight)
