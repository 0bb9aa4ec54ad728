"""Resolving a validated config into model inputs: the :class:`~sspm_cli.model.design.Design`, its
motion limits and its step (e) specifications."""

from __future__ import annotations

import numpy as np

from ..model.design import Design, make_design
from ..model.specs import SpecEvaluation, evaluate_specs
from ..model.workspace import MotionLimits, motion_limits
from .schema import Config


def design_from_config(config: Config, **values) -> Design:
    """The resolved design of a validated config: a batch of one, or a batch over ``values``.

    ``values`` replace config parameters by arrays that broadcast together (for maps and samples):
    any of ``r_a``, ``n`` (then ``r_a = n r_b``, with ``r_b`` held unless also given), ``r_b``,
    ``alpha``, ``beta``, ``h``, the held length (``H`` for fixed_H, ``L`` for fixed_L), ``mass``,
    ``Ixx``, ``Iyy``, ``Izz`` and ``weights`` (effective w1..w5, (..., 5)).
    """
    g = config.geometry
    ixx, iyy, izz = config.payload.inertia
    held = config.held
    unknown = set(values) - {"r_a", "n", "r_b", "alpha", "beta", "h", held, "mass", "Ixx", "Iyy", "Izz", "weights"}
    if unknown:
        raise ValueError(f"cannot vary {sorted(unknown)} on a {g.constraint} design")
    r_b = values.get("r_b", g.r_b)
    if "n" in values:
        r_a = np.asarray(values["n"]) * r_b
    else:
        r_a = values.get("r_a", g.r_a if g.r_a is not None else g.n * np.asarray(r_b))
    held_value = values.get(held, getattr(g, held))
    return make_design(p=config.p, r_a=r_a, r_b=r_b, alpha=values.get("alpha", g.alpha),
                       beta=values.get("beta", g.beta), h=values.get("h", g.h),
                       mass=values.get("mass", config.payload.mass), Ixx=values.get("Ixx", ixx),
                       Iyy=values.get("Iyy", iyy), Izz=values.get("Izz", izz),
                       weights=np.asarray(values.get("weights", config.effective_weights())),
                       constraint=g.constraint, limb=config.limb, **{held: held_value})


def config_limits(config: Config, design: Design) -> MotionLimits | None:
    """The config's stroke and joint limits for ``design`` (``None`` without a stroke)."""
    limits = config.limits
    if limits.stroke is None:
        return None
    return motion_limits(design, limits.stroke, limits.joint_angle)


def config_specs(config: Config, design: Design | None = None) -> SpecEvaluation:
    """Every step (e) quantity of a config's design (or of ``design``, a batch) against its ``specs``."""
    design = design_from_config(config) if design is None else design
    return evaluate_specs(design, config_limits(config, design), config.specs.required(),
                          strut_diameter=config.limits.strut_diameter,
                          characteristic_length=config.limits.characteristic_length, coupling=True)
