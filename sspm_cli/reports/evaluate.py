"""Plain-data reports of model results (the ``--json`` objects and what the tables show).

Kept free of any rendering library so that tables, JSON and files all show the same numbers.
"""

from __future__ import annotations

import numpy as np

from ..config.schema import Config
from ..config.resolve import design_from_config
from ..studies.simulate import dynamics_keys
from ..model.joints import PARTS
from ..model.matrices import mass_matrix
from ..model.modal import MODE_LABELS
from ..model.evaluate import Evaluation, damping_ratios, evaluate, natural_frequencies_hz


def design_parameters(evaluation: Evaluation, index: int = 0) -> dict:
    """The resolved design of one member of a batch: r_a, r_b, n, alpha, beta, h, H, L."""
    return design_parameters_of(evaluation.design, index)


def design_parameters_of(d, index: int = 0) -> dict:
    """:func:`design_parameters` of a :class:`~sspm_cli.model.design.Design`."""
    return {key: float(getattr(d, key)[index]) for key in ("r_a", "r_b")} | {
        "n": float(d.n[index])} | {key: float(getattr(d, key)[index]) for key in ("alpha", "beta", "h", "H", "L")}


def mode_table(evaluation: Evaluation, leg_stiffness: float | None, index: int = 0) -> list[dict]:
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


def evaluation_report(config: Config, evaluation: Evaluation, index: int = 0) -> dict:
    """The ``sspm evaluate --json`` object for member ``index`` of an evaluation of ``config``."""
    e = evaluation
    ixx, iyy, izz = (float(getattr(e.design, k)[index]) for k in ("Ixx", "Iyy", "Izz"))
    return {
        "name": config.display_name,
        "limb": config.limb,
        "struts": config.struts,
        "constraint": config.geometry.constraint,
        "normalization": e.basis.normalization,
        "design": design_parameters(e, index),
        "payload": {"mass": float(e.design.mass[index]), "inertia": [ixx, iyy, izz]},
        "weights": [float(w) for w in e.design.weights[index]],
        "leg_stiffness": config.legs.stiffness,
        "theta_deg": float(np.degrees(e.theta[index])),
        "delta": float(e.delta[index]),
        "theta_parts_deg": {name: float(np.degrees(e.theta_parts[index, j])) for j, name in enumerate(PARTS)},
        "M": mass_matrix(e.design)[index],
        "K_unit": e.K_unit.dense()[index],
        "B": e.B.dense()[index],
        "U": e.basis.U[index],
        "D": e.D.dense()[index],
        "modes": mode_table(e, config.legs.stiffness, index),
        **dynamics_keys(e, config.legs.stiffness, index),  # damped_modes, commutator
    }


def evaluate_config(config: Config, normalization: str = "stiffness", pose=None) -> dict:
    """Evaluate a config and return its report (with step (e): ``specs``, ``specs_summary``); with
    ``pose`` (six floats x, y, z, rx, ry, rz) the report at that pose
    (:func:`sspm_cli.studies.pose.pose_report`)."""
    from .specs import config_specs, specs_report

    if pose is not None:
        from ..studies.pose import pose_report

        return pose_report(config, pose, normalization)

    design = design_from_config(config)
    report = evaluation_report(config, evaluate(design, normalization))
    return report | specs_report(config, config_specs(config, design))


def bundled_config_summaries() -> list[dict]:
    """Name, title, limb, struts, constraint and theta of each bundled config."""
    from ..config.load import bundled_configs, load_config

    rows = []
    for name, path in sorted(bundled_configs().items()):
        config = load_config(str(path))
        # only theta is listed: the model alone, not the whole evaluate report with its workspace specs
        theta = evaluate(design_from_config(config), parts=False).theta[0]
        rows.append({"config": name, "name": config.display_name, "limb": config.limb,
                     "struts": config.struts, "constraint": config.geometry.constraint,
                     "theta_deg": float(np.degrees(theta)), "path": str(path)})
    return rows
