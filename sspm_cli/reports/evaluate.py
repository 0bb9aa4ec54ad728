"""Plain-data reports of model results (the ``--json`` objects and what the tables show).

Kept free of any rendering library so that tables, JSON and files all show the same numbers.
"""

from __future__ import annotations

import numpy as np

from ..config.resolve import config_specs, design_from_config
from ..config.schema import Config
from ..labels import AXES
from ..model.evaluate import Evaluation, evaluate
from ..model.pose_coupling import pose_modes
from ..studies.evaluate import ConfigEvaluation, evaluate_config
from ..studies.pose import PoseInputError, check_pose, pose_text
from .specs import specs_report


def design_parameters(evaluation: Evaluation, index: int = 0) -> dict:
    """The resolved design of one member of a batch: r_a, r_b, n, alpha, beta, h, H, L."""
    return design_parameters_of(evaluation.design, index)


def design_parameters_of(d, index: int = 0) -> dict:
    """:func:`design_parameters` of a :class:`~sspm_cli.model.design.Design`."""
    return {key: float(getattr(d, key)[index]) for key in ("r_a", "r_b")} | {
        "n": float(d.n[index])} | {key: float(getattr(d, key)[index]) for key in ("alpha", "beta", "h", "H", "L")}


def model_report(result: ConfigEvaluation) -> dict:
    """The model's keys of the ``sspm evaluate --json`` object (all but the step (e) ``specs``)."""
    config, e = result.config, result.evaluation
    ixx, iyy, izz = (float(getattr(e.design, k)[0]) for k in ("Ixx", "Iyy", "Izz"))
    return {
        "name": config.display_name,
        "limb": config.limb,
        "struts": config.struts,
        "constraint": config.geometry.constraint,
        "normalization": e.basis.normalization,
        "design": design_parameters(e),
        "payload": {"mass": float(e.design.mass[0]), "inertia": [ixx, iyy, izz]},
        "weights": [float(w) for w in e.design.weights[0]],
        "leg_stiffness": config.legs.stiffness,
        "theta_deg": result.theta_deg,
        "delta": result.delta,
        "theta_parts_deg": dict(result.theta_parts_deg),
        "M": result.M,
        "K_unit": result.K_unit,
        "B": result.B,
        "U": result.U,
        "D": result.D,
        "modes": result.modes,
        **result.dynamics,  # damped_modes, commutator
    }


def evaluation_report(result: ConfigEvaluation) -> dict:
    """The ``sspm evaluate --json`` object of an evaluated config, with step (e): ``specs``, ``specs_summary``."""
    return model_report(result) | specs_report(result.config, result.specs)


def evaluate_report(config: Config, normalization: str = "stiffness", pose=None) -> dict:
    """The report of a config (the ``sspm evaluate --json`` object), with step (e); with ``pose`` (six
    floats x, y, z, rx, ry, rz) the report at that pose (:func:`pose_report`)."""
    if pose is not None:
        return pose_report(config, pose, normalization)
    return evaluation_report(evaluate_config(config, normalization))


def pose_mode_rows(eigenvalues, D, leg_stiffness: float | None) -> list[dict]:
    """Per mode (ascending eigenvalue): label, lambda, and with ``k`` the frequency and damping ratio."""
    rows = []
    for i, lam in enumerate(eigenvalues):
        omega = np.sqrt(leg_stiffness * lam) if leg_stiffness else None
        rows.append({"label": f"mode {i + 1}", "lambda": float(lam),
                     "frequency_hz": None if omega is None else float(omega / (2 * np.pi)),
                     "damping_ratio": None if omega is None else float(D[i, i] / (2 * omega))})
    return rows


def pose_report(config: Config, pose, normalization: str = "stiffness") -> dict:
    """The ``sspm evaluate --pose`` object: the neutral report's design, payload and specs keys, and
    theta, delta, ``M``, ``K_unit``, ``B``, ``U``, ``D`` and the modes at the pose (``pose``: six
    floats).  The joint parts and the damped-mode analysis are neutral-pose quantities (``None``)."""
    pose = tuple(float(v) for v in pose)
    design = design_from_config(config)
    with np.errstate(all="ignore"):  # a pose of 1e300 overflows on its way to being refused
        warning = check_pose(config, design, pose)
        modes = pose_modes(design, np.asarray(pose)[None, None, :], normalization)
    if not modes.valid[0, 0]:
        raise PoseInputError("pose", "the model is undefined there (singular stiffness or a U joint at its gimbal "
                             "lock); give a pose nearer neutral", value=pose_text(pose))
    pick = lambda X: X[0, 0]  # noqa: E731
    ixx, iyy, izz = config.payload.inertia
    report = {
        "name": config.display_name, "limb": config.limb, "struts": config.struts,
        "constraint": config.geometry.constraint, "normalization": normalization,
        "pose": dict(zip(AXES, pose)), "pose_warning": warning,
        "design": design_parameters_of(design),
        "payload": {"mass": float(design.mass[0]), "inertia": [float(ixx), float(iyy), float(izz)]},
        "weights": [float(w) for w in design.weights[0]], "leg_stiffness": config.legs.stiffness,
        "theta_deg": float(np.degrees(pick(modes.theta))), "delta": float(pick(modes.delta)),
        "theta_parts_deg": None,
        "M": pick(modes.M), "K_unit": pick(modes.K_unit), "B": pick(modes.B), "U": pick(modes.U),
        "D": pick(modes.D),
        "modes": pose_mode_rows(pick(modes.eigenvalues), pick(modes.D), config.legs.stiffness),
        "damped_modes": None, "commutator": None,
    }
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


#: A design is near-singular when its stiffest and softest modes are this far apart in frequency
#: (sqrt(lambda_max / lambda_min) of K u = lambda M u) ...
NEAR_SINGULAR_SPREAD = 100.0


def near_singular_warning(report: dict) -> str | None:
    """A warning for a design close to a singular stiffness (docs/commands/evaluate.md's criterion): the frequency
    spread ``sqrt(lambda_max / lambda_min)`` above :data:`NEAR_SINGULAR_SPREAD`, or, with a leg
    stiffness, a mode whose exact damping ratio exceeds 1 (overdamped: the joint damping, not the
    struts, holds it).  None for a healthy design."""
    lambdas = [mode["lambda"] for mode in report["modes"]]
    spread = (max(lambdas) / min(lambdas)) ** 0.5 if min(lambdas) > 0 else float("inf")
    overdamped = [row["label"] for row in report.get("damped_modes") or [] if row["damping_ratio"] > 1]
    reasons = []
    if spread > NEAR_SINGULAR_SPREAD:
        softest = report["modes"][lambdas.index(min(lambdas))]["label"]
        reasons.append(f"its {softest} mode is {spread:.3g} times softer in frequency than its stiffest")
    if overdamped:
        reasons.append(f"mode {', '.join(overdamped)} is overdamped (damping ratio > 1)")
    if not reasons:
        return None
    return (f"warning: {report['name']} is close to a singular design: {'; '.join(reasons)}; theta and the "
            f"modes of such a design mean little (the struts barely hold it)")
