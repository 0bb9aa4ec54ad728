"""The matrices a modal-space controller needs (written as JSON, CSV or NPZ by :mod:`sspm_cli.render.controller_files`).

With the stiffness-normalised modes ``U`` of eq. (14) (``U^T J^T J U = I``), ``x = U q`` turns
``M x'' + B x' + K x = W`` (``W = J^T f`` the wrench of the strut forces ``f``) into

    M_d q'' + U^T B U q' + k q = U^T W,   i.e.   q'' + D q' + Omega^2 q = M_d^-1 f_q,

with ``M_d = U^T M U = diag(1 / lambda_i)`` (eq. 15), ``D = M_d^-1 U^T B U`` (eq. 15),
``Omega = diag(sqrt(k lambda_i))`` and the modal force ``f_q = U^T W``.  To first order about the
neutral pose the strut length errors are ``e = J x``, so

- strut length errors to modal coordinates: ``q = U^-1 J^+ e`` (``T_lq = U^-1 J^+``);
- modal forces to strut forces: ``f = J^+T U^-T f_q`` (``T_fq``), the least-norm strut forces whose
  modal force is ``f_q`` (``U^T J^T T_fq = I``; for 2p = 6 the only ones).

``J^+ = (J^T J)^-1 J^T`` is ``J^-1`` when ``2p = 6``.  Everything is batched: arrays (N, rows, columns).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config.schema import Config
from ..errors import ConfigError
from ..config.resolve import design_from_config
from .simulate import require_leg_stiffness
from ..model.matrices import strut_jacobian
from ..labels import AXES, MODE_LABELS
from ..model.evaluate import Evaluation, evaluate

FORMATS = ("json", "csv", "npz")


@dataclass(frozen=True)
class MatrixInfo:
    rows: str       # "struts", "axes" or "modes"
    columns: str
    unit: str
    definition: str


#: Every exported matrix: row and column meaning, unit and definition (docs/commands/export.md).
MATRICES = {
    "J": MatrixInfo("struts", "axes", "1 in the x, y, z columns; m/rad in the rx, ry, rz columns",
                    "strut extension rates from the platform twist: row i = [n_i^T, (a_i x n_i)^T] (eq. 1)"),
    "J_pinv": MatrixInfo("axes", "struts", "1 in the x, y, z rows; rad/m in the rx, ry, rz rows",
                         "(J^T J)^-1 J^T: the twist from strut rates (J^-1 when 2p = 6)"),
    "U": MatrixInfo("axes", "modes", "1 in the x, y, z rows; rad/m in the rx, ry, rz rows",
                    "undamped modes, columns, stiffness-normalised: U^T J^T J U = I (eq. 14); x = U q"),
    "U_inv": MatrixInfo("modes", "axes", "1 in the x, y, z columns; m/rad in the rx, ry, rz columns",
                        "U^-1: modal coordinates from the pose, q = U^-1 x"),
    "Omega": MatrixInfo("modes", "modes", "rad/s", "diag(sqrt(k lambda_i)): undamped natural frequencies"),
    "M_d": MatrixInfo("modes", "modes", "kg", "U^T M U = diag(1 / lambda_i): modal masses (eq. 15)"),
    "D": MatrixInfo("modes", "modes", "1/s", "M_d^-1 U^T B U: modal damping matrix (eqs. 15, 16)"),
    "T_lq": MatrixInfo("modes", "struts", "1", "U^-1 J^+: strut length errors (m) to modal coordinates (m)"),
    "T_fq": MatrixInfo("struts", "modes", "1", "J^+T U^-T: modal forces f_q = U^T W (N) to strut forces (N)"),
}


def strut_labels(struts: int) -> tuple[str, ...]:
    return tuple(f"s{i}" for i in range(struts))


def labels(kind: str, struts: int) -> tuple[str, ...]:
    return {"struts": strut_labels(struts), "axes": AXES, "modes": MODE_LABELS}[kind]


def controller_matrices(evaluation: Evaluation, leg_stiffness: float) -> dict[str, np.ndarray]:
    """The matrices of :data:`MATRICES` for every design of the batch, arrays (N, rows, columns).

    ``U`` is always stiffness-normalised (eq. 14), whatever the evaluation's normalisation.
    """
    basis = evaluation.basis
    lam = basis.eigenvalues
    U = basis.mass_normalised_U() / np.sqrt(lam)[:, None, :]
    U_inv = np.linalg.inv(U)
    J = strut_jacobian(evaluation.design)
    J_pinv = np.linalg.solve(np.swapaxes(J, -1, -2) @ J, np.swapaxes(J, -1, -2))
    M_d = np.eye(6) / lam[:, None, :]
    # D in the stiffness normalisation (the evaluation's D may be mass-normalised)
    D = lam[:, :, None] * (np.swapaxes(U, -1, -2) @ evaluation.B.dense() @ U)  # M_d^-1 = diag(lambda)
    return {
        "J": J,
        "J_pinv": J_pinv,
        "U": U,
        "U_inv": U_inv,
        "Omega": np.eye(6) * np.sqrt(leg_stiffness * lam)[:, None, :],
        "M_d": M_d,
        "D": D,
        "T_lq": U_inv @ J_pinv,
        "T_fq": np.swapaxes(J_pinv, -1, -2) @ np.swapaxes(U_inv, -1, -2),
    }


@dataclass(frozen=True)
class ControllerExport:
    """What ``sspm export`` writes of one config's design: its name, limb type, strut count, leg stiffness
    ``k`` (N/m) and theta (deg), and its :func:`controller_matrices` (a batch of one)."""

    name: str
    limb: str
    struts: int
    leg_stiffness: float
    theta_deg: float
    matrices: dict[str, np.ndarray]


def controller_export(config: Config) -> ControllerExport:
    """The :class:`ControllerExport` of a config's design (its legs.stiffness is needed, and valid modes)."""
    k = require_leg_stiffness(config, "export")
    evaluation = evaluate(design_from_config(config))
    if not evaluation.valid[0]:
        raise ConfigError(f"{config.display_name}: the design has no valid modes (no geometry or a singular K)")
    return ControllerExport(name=config.display_name, limb=config.limb, struts=config.struts, leg_stiffness=k,
                            theta_deg=float(evaluation.theta[0] * 180.0 / 3.141592653589793),
                            matrices=controller_matrices(evaluation, k))


def matrix_records(matrices: dict[str, np.ndarray], index: int = 0) -> dict[str, dict]:
    """One design's matrices with their labels, unit and definition (the JSON form)."""
    struts = matrices["J"].shape[-2]
    return {name: {"rows": list(labels(info.rows, struts)), "columns": list(labels(info.columns, struts)),
                   "unit": info.unit, "definition": info.definition, "values": matrices[name][index]}
            for name, info in MATRICES.items()}
