"""The model pipeline: resolved design -> matrices -> modal result -> coupling indices.

One code path for one design or a million: every array carries the batch axis first, and every
step is elementwise over it (no per-design Python loop).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .design import Design
from .geometry import generating_strut
from .matrices import SymmetricTaskMatrix, damping_matrix, damping_parts, mass_diagonal, stiffness_unit
from .modal import ModalBasis, ModalDamping, coupling_angle, coupling_ratio, modal_basis, modal_damping


@dataclass(frozen=True)
class Evaluation:
    """Everything the model says about a batch of designs (angles in radians)."""

    design: Design
    K_unit: SymmetricTaskMatrix       # J^T J, entries (N,)
    parts: SymmetricTaskMatrix | None  # C_cd1 .. C_cr, entries (N, 5)
    B: SymmetricTaskMatrix            # entries (N,)
    basis: ModalBasis
    D: ModalDamping
    theta: np.ndarray                 # (N,)
    delta: np.ndarray                 # (N,)
    theta_parts: np.ndarray | None    # (N, 5): theta with B replaced by each part alone
    valid: np.ndarray                 # (N,) geometry exists and K is positive definite

    @property
    def eigenvalues(self):
        return self.basis.eigenvalues


def evaluate(design: Design, normalization: str = "stiffness", parts: bool = True) -> Evaluation:
    """Build K/k, the five damping parts, B (eq. 23), the modes (eq. 14), D (eq. 15), theta (eq. 17),
    delta (eq. 4) and, with ``parts``, each part's theta alone.  Invalid designs (no geometry, a
    vertical strut, a singular K) get NaN indices and ``valid = False``."""
    with np.errstate(invalid="ignore", divide="ignore"):
        strut = generating_strut(design)
        K_unit = stiffness_unit(design, strut)
        C = damping_parts(design, strut)
        B = damping_matrix(C, design.weights)
        basis = modal_basis(K_unit, mass_diagonal(design), normalization)
        D = modal_damping(basis, B)
        theta = coupling_angle(D)
        delta = coupling_ratio(D)
        theta_parts = coupling_angle(modal_damping(basis, C)) if parts else None
    positive = basis.eigenvalues[..., 0] > 0  # all six > 0, without a small-axis reduction
    for k in range(1, 6):
        positive &= basis.eigenvalues[..., k] > 0
    valid = design.exists & positive & np.isfinite(theta)
    return Evaluation(
        design=design, K_unit=K_unit, parts=C if parts else None, B=B, basis=basis, D=D,
        theta=np.where(valid, theta, np.nan), delta=np.where(valid, delta, np.nan),
        theta_parts=None if theta_parts is None else np.where(valid[:, None], theta_parts, np.nan),
        valid=valid)


def theta_for_weights(evaluation: Evaluation, weights) -> np.ndarray:
    """theta (rad, eq. 17) of every design of ``evaluation`` (evaluated with ``parts``) for every row of
    effective weights ``weights`` (S, 5): (N, S), NaN where the design is not valid.

    ``B = sum_j w_j C_j`` (eq. 23) and ``D`` is linear in ``B`` for fixed modes (eq. 15), so
    ``D(w) = sum_j w_j D(C_j)``: the modes and the parts' modal damping are computed once per design
    and only combined per weight row (the modes do not depend on the weights)."""
    assert evaluation.parts is not None, "evaluate(design, parts=True) keeps the parts"
    weights = np.asarray(weights, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        parts = modal_damping(evaluation.basis, evaluation.parts)       # entries (N, 5, 6) and (N, 5, 4)
        diagonal = np.einsum("njk,sj->nsk", parts.diagonal, weights)
        coupling = np.einsum("njk,sj->nsk", parts.coupling, weights)
        theta = coupling_angle(ModalDamping(diagonal=diagonal, coupling=coupling))
    return np.where(evaluation.valid[:, None], theta, np.nan)


def natural_frequencies_hz(eigenvalues, leg_stiffness):
    """Undamped natural frequencies ``sqrt(k lambda) / 2 pi`` in Hz (eq. 13)."""
    return np.sqrt(leg_stiffness * np.asarray(eigenvalues)) / (2.0 * np.pi)


def damping_ratios(D: ModalDamping, eigenvalues, leg_stiffness):
    """Modal damping ratios ``D_ii / (2 omega_i)`` of the proportional approximation."""
    omega = np.sqrt(leg_stiffness * np.asarray(eigenvalues))
    return D.diagonal / (2.0 * omega)
