"""One config's design evaluated: the model at the neutral pose (matrices, modes, theta, delta, each joint
part's theta, the damped-mode analysis) and step (e), as one typed :class:`ConfigEvaluation`.

``sspm evaluate`` and :func:`sspm_cli.evaluate` both start here; the ``--json`` object is made from the
result (:mod:`sspm_cli.reports.evaluate`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..config.resolve import config_specs, design_from_config
from ..config.schema import Config
from ..model.evaluate import Evaluation, damping_ratios, evaluate, natural_frequencies_hz
from ..model.joints import PARTS
from ..model.matrices import mass_matrix
from ..model.modal import MODE_LABELS
from ..model.specs import SpecEvaluation
from .simulate import dynamics_keys


@dataclass(frozen=True)
class ConfigEvaluation:
    """What ``sspm evaluate`` reports about one config, as numbers and arrays.

    Attributes
    ----------
    config : Config
        The evaluated config.
    theta_deg : float
        The damping coupling angle theta (paper eq. 17), degrees.
    delta : float
        The coupling ratio delta (eq. 4).
    theta_parts_deg : dict of str to float
        theta with the damping of one joint part alone (``cd1``, ``cd2``, ``cd3``, ``cr``, ...).
    M, K_unit, B, U, D : ndarray, shape (6, 6)
        Mass matrix, stiffness per unit leg stiffness ``J^T J``, task-space damping (eq. 23), modal
        matrix (eq. 14) and modal damping matrix ``D = U^T B U`` (eq. 15).
    modes : list of dict
        Per mode: ``label``, eigenvalue ``lambda`` and, with ``legs.stiffness``, ``frequency_hz``
        and ``damping_ratio``.
    specs : SpecEvaluation
        The step (e) quantities (a batch of one): ``values``, ``poses``, ``margins()``, ``passed``.
    dynamics : dict
        The damped-mode analysis: ``damped_modes`` (None without ``legs.stiffness``) and ``commutator``.
    evaluation : Evaluation
        The model's result (a batch of one), for the full arrays.
    """

    config: Config
    theta_deg: float
    delta: float
    theta_parts_deg: dict[str, float]
    M: np.ndarray = field(repr=False)
    K_unit: np.ndarray = field(repr=False)
    B: np.ndarray = field(repr=False)
    U: np.ndarray = field(repr=False)
    D: np.ndarray = field(repr=False)
    modes: list[dict] = field(repr=False)
    specs: SpecEvaluation = field(repr=False)
    dynamics: dict = field(repr=False)
    evaluation: Evaluation = field(repr=False)


def mode_rows(evaluation: Evaluation, leg_stiffness: float | None, index: int = 0) -> list[dict]:
    """Per mode: label, eigenvalue lambda of K/k u = lambda M u, and with ``k`` given the natural
    frequency (Hz) and damping ratio ``D_ii / (2 omega_i)``."""
    lam = evaluation.eigenvalues[index]
    if leg_stiffness:
        frequency = natural_frequencies_hz(lam, leg_stiffness)
        ratio = damping_ratios(evaluation.D, evaluation.eigenvalues, leg_stiffness)[index]
    rows = []
    for i, label in enumerate(MODE_LABELS):
        rows.append({"label": label, "lambda": float(lam[i]),
                     "frequency_hz": float(frequency[i]) if leg_stiffness else None,
                     "damping_ratio": float(ratio[i]) if leg_stiffness else None})
    return rows


def evaluate_config(config: Config, normalization: str = "stiffness") -> ConfigEvaluation:
    """Evaluate one config's design: the model (modes normalised by ``normalization``) and step (e)."""
    design = design_from_config(config)
    e = evaluate(design, normalization)
    assert e.theta_parts is not None  # evaluated with the joint parts
    k = config.legs.stiffness
    return ConfigEvaluation(
        config=config, theta_deg=float(np.degrees(e.theta[0])), delta=float(e.delta[0]),
        theta_parts_deg={name: float(np.degrees(e.theta_parts[0, j])) for j, name in enumerate(PARTS)},
        M=mass_matrix(e.design)[0], K_unit=e.K_unit.dense()[0], B=e.B.dense()[0], U=e.basis.U[0], D=e.D.dense()[0],
        modes=mode_rows(e, k), specs=config_specs(config, design), dynamics=dynamics_keys(e, k), evaluation=e)
