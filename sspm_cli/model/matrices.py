"""Task-space mass, stiffness and passive-joint damping matrices at the neutral pose.

``M_t = diag(m, m, m, Ixx, Iyy, Izz)``; ``K_t = k J^T J`` with rows ``[n_i^T, (a_i x n_i)^T]`` of the
leg Jacobian (eq. 1); ``B_t = w1 C_cd1 + w2 C_cd2 + w3 C_cu1 + w4 C_cu2 + w5 C_cr`` (eqs. 10, 23), each
``C`` the sum over struts of ``g g^T`` for one joint-rate row ``g`` (:mod:`sspm_cli.model.joints`).

Every strut is a C_p rotation about z of strut 0 or of its mirror image in the xz-plane, so for
p >= 3 the sum over the 2p struts of ``g g^T`` has only five independent entries, all fixed by the
row ``g`` of strut 0 (the structure of eqs. 11 and B1-B6):

- ``t  = M[x, x] = M[y, y] = p (g_x^2 + g_y^2)``
- ``tz = M[z, z] = 2 p g_z^2``
- ``r  = M[rx, rx] = M[ry, ry] = p (g_rx^2 + g_ry^2)``
- ``rz = M[rz, rz] = 2 p g_rz^2``
- ``c  = M[y, rx] = -M[x, ry] = p (g_y g_rx - g_x g_ry)``

(the traceless part of each 3x3 block averages out over C_p, the mirror cancels the odd entries).
:class:`SymmetricTaskMatrix` holds these five arrays; the tests check them against the explicit
sum over all struts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .design import Design
from .geometry import generating_strut, joint_points, strut_vectors
from .joints import cross_components, joint_rate_rows

INVARIANTS = ("t", "tz", "r", "rz", "c")


@dataclass(frozen=True)
class SymmetricTaskMatrix:
    """A 6x6 task-space matrix of a symmetric SSPM at its neutral pose, by its five entries."""

    t: np.ndarray
    tz: np.ndarray
    r: np.ndarray
    rz: np.ndarray
    c: np.ndarray

    @classmethod
    def from_row(cls, row, p: int) -> "SymmetricTaskMatrix":
        """The sum over all 2p struts of ``g g^T`` given the row ``g`` (..., 6) of strut 0."""
        if p < 3:
            raise ValueError("the C_p symmetry of the strut sum needs p >= 3")
        gx, gy, gz, grx, gry, grz = np.moveaxis(np.asarray(row), -1, 0)
        return cls(t=p * (gx * gx + gy * gy), tz=2 * p * gz * gz, r=p * (grx * grx + gry * gry),
                   rz=2 * p * grz * grz, c=p * (gy * grx - gx * gry))

    def stack(self) -> np.ndarray:
        """The five entries as one array (..., 5) in the order of :data:`INVARIANTS`."""
        return np.stack([self.t, self.tz, self.r, self.rz, self.c], axis=-1)

    @classmethod
    def from_stack(cls, values) -> "SymmetricTaskMatrix":
        return cls(*np.moveaxis(np.asarray(values), -1, 0))

    def weighted_sum(self, weights) -> "SymmetricTaskMatrix":
        """``sum_j w_j C_j`` over the last axis of each entry of a stack of parts (..., 5) (eq. 23).

        Summed part by part from +0.0, the order of ``np.einsum("...j,...jk->...k", w, stack)``
        (the same numbers), without building the (..., 5, 5) stack.
        """
        weights = np.asarray(weights, dtype=float)

        def total(entry):
            out = 0.0 + weights[..., 0] * entry[..., 0]
            for j in range(1, entry.shape[-1]):
                out = out + weights[..., j] * entry[..., j]
            return out

        return SymmetricTaskMatrix(*(total(getattr(self, name)) for name in INVARIANTS))

    def dense(self) -> np.ndarray:
        """The full (..., 6, 6) matrix, order x, y, z, rx, ry, rz."""
        out = np.zeros(np.shape(self.t) + (6, 6))
        for i in (0, 1):
            out[..., i, i] = self.t
        out[..., 2, 2] = self.tz
        for i in (3, 4):
            out[..., i, i] = self.r
        out[..., 5, 5] = self.rz
        out[..., 1, 3] = out[..., 3, 1] = self.c
        out[..., 0, 4] = out[..., 4, 0] = -self.c
        return out


def leg_jacobian(a, n):
    """Leg Jacobian rows ``[n^T, (a x n)^T]`` (..., 6): strut extension rates from the twist.

    Built component by component (the arithmetic of ``np.cross``) in component-major memory, the
    layout :meth:`SymmetricTaskMatrix.from_row` reads fastest.
    """
    a, n = np.asarray(a, dtype=float), np.asarray(n, dtype=float)
    n_xyz = (n[..., 0], n[..., 1], n[..., 2])
    moment = cross_components((a[..., 0], a[..., 1], a[..., 2]), n_xyz)
    out = np.empty((6,) + np.broadcast_shapes(a.shape[:-1], n.shape[:-1]))
    for k, value in enumerate(n_xyz + moment):
        out[k] = value
    return np.moveaxis(out, 0, -1)


def strut_jacobian(design: Design):
    """The full leg Jacobian ``J`` (N, 2p, 6) of every strut at the neutral pose."""
    a, b = joint_points(design)
    n, _ = strut_vectors(a, b)
    return leg_jacobian(a, n)


def mass_diagonal(design: Design):
    """The diagonal ``(m, m, m, Ixx, Iyy, Izz)`` (N, 6) of ``M_t``."""
    return np.stack([design.mass, design.mass, design.mass, design.Ixx, design.Iyy, design.Izz], axis=-1)


def mass_matrix(design: Design):
    """``M_t = diag(m, m, m, Ixx, Iyy, Izz)`` (N, 6, 6)."""
    return mass_diagonal(design)[..., :, None] * np.eye(6)


def stiffness_unit(design: Design, strut=None) -> SymmetricTaskMatrix:
    """``J^T J``: the task-space stiffness per unit leg stiffness ``k`` (eq. 1).

    ``strut`` is ``generating_strut(design)`` when the caller already has it (saves recomputing it).
    """
    a, n, _ = generating_strut(design) if strut is None else strut
    return SymmetricTaskMatrix.from_row(leg_jacobian(a, n), design.p)


def damping_parts(design: Design, strut=None) -> SymmetricTaskMatrix:
    """The five unit-coefficient parts ``C_cd1, C_cd2, C_cu1, C_cu2, C_cr`` (arrays (N, 5)), eq. (23).

    ``strut`` is ``generating_strut(design)`` when the caller already has it.
    """
    a, n, length = generating_strut(design) if strut is None else strut
    return SymmetricTaskMatrix.from_row(joint_rate_rows(a, n, length), design.p)


def damping_matrix(parts: SymmetricTaskMatrix, weights) -> SymmetricTaskMatrix:
    """``B_t = sum_j w_j C_j`` (eq. 23) from the parts (N, 5) and weights (N, 5)."""
    return parts.weighted_sum(weights)
