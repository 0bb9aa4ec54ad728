"""Undamped modal analysis in the symmetry-adapted basis and the damping coupling indices.

At the neutral pose of a symmetric SSPM, ``K`` and ``M`` split into the blocks ``{rz}``, ``{y, rx}``,
``{z}``, ``{x, ry}`` (docs/model.md, "Modal analysis and the index").  The eigenproblem ``K u = lambda M u`` (eq. 12) is solved inside each
block, which is the basis of the paper's eq. (14): modes never mix across blocks, so when
``Ixx = Iyy`` the degenerate (y, rx) and (x, ry) pairs are still resolved deterministically.
Inside a 2x2 block the eigenvectors are the rotation by ``phi = 0.5 atan2(2 b, a - d)`` of the
mass-scaled block ``[[a, b], [b, d]]``, which picks the coordinate axes when the block itself is
degenerate (``b = 0``, ``a = d``).

Mode order (the paper's): yaw, y-rx 1, y-rx 2, heave, x-ry 1, x-ry 2, the lower eigenvalue first
inside a pair.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..labels import MODE_LABELS  # noqa: F401  (the model's names for the modes)
from .matrices import SymmetricTaskMatrix

NORMALIZATIONS = ("stiffness", "mass")

# (mode columns (low, high), twist indices (translation, rotation), sign of the coupling entry)
_PAIRS = (((1, 2), (1, 3), 1.0), ((4, 5), (0, 4), -1.0))
_SINGLES = ((0, 5), (3, 2))  # (mode column, twist index): yaw -> rz, heave -> z


@dataclass(frozen=True)
class ModalBasis:
    """The symmetry-adapted modes of a batch.

    ``eigenvalues`` (..., 6) of ``K_unit u = lambda M u``; ``angles`` (..., 2) the in-block rotation of
    the (y, rx) and (x, ry) pairs; ``mass`` (..., 6) the diagonal of ``M``.
    """

    eigenvalues: np.ndarray
    angles: np.ndarray
    mass: np.ndarray
    normalization: str

    def mass_normalised_U(self) -> np.ndarray:
        """``U`` (..., 6, 6) scaled to ``U^T M U = I``."""
        shape = self.eigenvalues.shape[:-1]
        U = np.zeros(shape + (6, 6))
        root_m = np.sqrt(self.mass)
        for column, index in _SINGLES:
            U[..., index, column] = 1.0 / root_m[..., index]
        for k, ((low, high), (i, j), _) in enumerate(_PAIRS):
            c, s = np.cos(self.angles[..., k]), np.sin(self.angles[..., k])
            U[..., i, high], U[..., j, high] = c / root_m[..., i], s / root_m[..., j]
            U[..., i, low], U[..., j, low] = -s / root_m[..., i], c / root_m[..., j]
        return U

    @property
    def U(self) -> np.ndarray:
        """``U`` (..., 6, 6) in this basis' normalisation (eq. 14 for ``"stiffness"``)."""
        U = self.mass_normalised_U()
        if self.normalization == "stiffness":
            with np.errstate(divide="ignore", invalid="ignore"):
                U = U / np.sqrt(self.eigenvalues)[..., None, :]
        return U

    @property
    def modal_mass(self) -> np.ndarray:
        """The diagonal of ``M_d = U^T M U``: ``1 / lambda`` (stiffness-normalised) or 1."""
        if self.normalization == "stiffness":
            with np.errstate(divide="ignore"):
                return 1.0 / self.eigenvalues
        return np.ones_like(self.eigenvalues)


def _mass_scaled(matrix: SymmetricTaskMatrix, mass):
    """The non-zero entries of ``M^-1/2 X M^-1/2`` for a task matrix ``X`` (``K_unit`` in eq. 13,
    ``B`` in eq. 15) and the diagonal ``mass`` of ``M``: the uncoupled rz and z entries, and per coupled
    pair of :data:`_PAIRS` its 2x2 block ``[[a, b], [b, d]]`` as ``(a, b, d)``."""
    blocks = [(matrix.t / mass[..., i], sign * matrix.c / np.sqrt(mass[..., i] * mass[..., j]), matrix.r / mass[..., j])
              for _, (i, j), sign in _PAIRS]
    return matrix.rz / mass[..., 5], matrix.tz / mass[..., 2], blocks


def modal_basis(stiffness_unit: SymmetricTaskMatrix, mass, normalization: str = "stiffness") -> ModalBasis:
    """Symmetry-adapted modes of ``K_unit u = lambda M u`` (eqs. 12-14).

    ``mass`` is the diagonal (..., 6) of ``M_t``.  ``normalization="stiffness"`` scales the modes to
    ``U^T K_unit U = I`` (eq. 14, so ``U^T K U = k I``); ``"mass"`` to ``U^T M U = I``.
    """
    if normalization not in NORMALIZATIONS:
        raise ValueError(f"normalization must be one of {NORMALIZATIONS}")
    K = stiffness_unit
    mass = np.asarray(mass, dtype=float)
    lam = np.zeros(np.shape(K.t) + (6,))
    angles = np.zeros(np.shape(K.t) + (2,))
    lam[..., 0], lam[..., 3], blocks = _mass_scaled(K, mass)
    for k, (((low, high), _, _), (a, b, d)) in enumerate(zip(_PAIRS, blocks)):
        mean = 0.5 * (a + d)
        radius = np.hypot(0.5 * (a - d), b)
        lam[..., low] = mean - radius
        lam[..., high] = mean + radius
        angles[..., k] = 0.5 * np.arctan2(2.0 * b, a - d)
    return ModalBasis(eigenvalues=lam, angles=angles, mass=mass, normalization=normalization)


@dataclass(frozen=True)
class ModalDamping:
    """The modal damping matrix ``D`` of eq. (16) by its non-zero entries.

    ``diagonal`` (..., 6); ``coupling`` (..., 4) = ``D[y-rx 1, y-rx 2]``, ``D[y-rx 2, y-rx 1]``,
    ``D[x-ry 1, x-ry 2]``, ``D[x-ry 2, x-ry 1]`` (the paper's rho_xxy, rho_yxx, rho_yyx, rho_xyy).
    """

    diagonal: np.ndarray
    coupling: np.ndarray

    def dense(self) -> np.ndarray:
        out = np.zeros(self.diagonal.shape + (6,))
        for i in range(6):
            out[..., i, i] = self.diagonal[..., i]
        for k, ((low, high), _, _) in enumerate(_PAIRS):
            out[..., low, high] = self.coupling[..., 2 * k]
            out[..., high, low] = self.coupling[..., 2 * k + 1]
        return out


def modal_damping(basis: ModalBasis, damping: SymmetricTaskMatrix) -> ModalDamping:
    """``D = M_d^-1 U^T B U`` (eq. 15), in the basis' normalisation.

    With mass-normalised modes ``D~ = U~^T B U~`` is symmetric; stiffness-normalised modes are
    ``u_i = u~_i / sqrt(lambda_i)``, which gives ``D_ij = sqrt(lambda_i / lambda_j) D~_ij``.
    ``damping`` may carry extra axes (for example the five parts) after the batch axes of the basis.
    """
    B = damping
    extra = np.ndim(B.t) - basis.eigenvalues.ndim + 1

    def expand(x):
        return x.reshape(x.shape[:-1] + (1,) * extra + x.shape[-1:])

    mass = expand(basis.mass)
    lam = expand(basis.eigenvalues)
    angles = expand(basis.angles)
    diagonal = np.zeros(np.shape(B.t) + (6,))
    coupling = np.zeros(np.shape(B.t) + (4,))
    diagonal[..., 0], diagonal[..., 3], blocks = _mass_scaled(B, mass)
    for k, (((low, high), _, _), (a, b, d)) in enumerate(zip(_PAIRS, blocks)):
        c, s = np.cos(angles[..., k]), np.sin(angles[..., k])
        # V = [v_low, v_high] = [[-s, c], [c, s]]; D~ = V^T [[a, b], [b, d]] V
        diagonal[..., low] = a * s * s - 2.0 * b * s * c + d * c * c
        diagonal[..., high] = a * c * c + 2.0 * b * s * c + d * s * s
        cross = (d - a) * s * c + b * (c * c - s * s)
        if basis.normalization == "stiffness":
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.sqrt(lam[..., low] / lam[..., high])
            coupling[..., 2 * k] = cross * ratio
            coupling[..., 2 * k + 1] = cross / ratio
        else:
            coupling[..., 2 * k] = coupling[..., 2 * k + 1] = cross
    return ModalDamping(diagonal=diagonal, coupling=coupling)


def _sum_last(x):
    """``x.sum(axis=-1)`` for a short last axis, column by column: the same additions in the same order
    (from +0.0, as numpy's reduction starts), without a small-axis reduction's cost on a large batch."""
    total = x[..., 0] + 0.0
    for k in range(1, x.shape[-1]):
        total = total + x[..., k]
    return total


def coupling_angle(D: ModalDamping):
    """theta = atan(sum_{i != j} |D_ij| / sum_i D_ii) in radians (eq. 17)."""
    return np.arctan2(_sum_last(np.abs(D.coupling)), _sum_last(D.diagonal))


def coupling_ratio(D: ModalDamping):
    """delta = sum_{i != j} |D_ij| / sum_ij |D_ij| (eq. 4)."""
    off = _sum_last(np.abs(D.coupling))
    with np.errstate(invalid="ignore", divide="ignore"):
        return off / (off + _sum_last(np.abs(D.diagonal)))
