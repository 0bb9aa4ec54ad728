"""How far the answer's theta holds off its nominal point (:class:`Robustness`): theta's largest and mean
value over the workspace samples (needs ``limits.stroke``), and its median and 90th percentile over
random joint weights, for the answer and for the start design.

The weights are the draws of ``sspm tolerance --samples optimize.weight_samples --seed optimize.seed``
from ``tolerance.weights`` when the config has that section (the very draws of the ``weights_p90``
objective), else :func:`default_weight_draws`: each of the limb type's independent weights drawn
log-uniformly within a factor :data:`DEFAULT_WEIGHT_FACTOR` of its nominal value (the same
unit-uniform numbers, the ties applied after), a spread about the nominal design rather than the
whole [0, 1] range of Fig. 9.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...config.schema import Config
from ...model.evaluate import evaluate, theta_for_weights
from ...model.limbs import effective_weights, free_from_weights
from ...plain_data import finite_or_none
from ..weights import Draws
from .settings import ORDER
from .space import DesignSpace

#: The default weight draws: each independent weight times ``DEFAULT_WEIGHT_FACTOR ** (2u - 1)``.
DEFAULT_WEIGHT_FACTOR = 2.0
#: The percentiles of theta over the weight draws (numpy's linear interpolation, as ``sspm tolerance``).
PERCENTILES = (50.0, 90.0)


@dataclass(frozen=True)
class RobustDraws:
    """The effective weights (S, 5) of the robustness numbers and where they come from: ``source`` is
    ``"tolerance.weights"`` or ``"default"``; ``sampling`` the distribution (data, for the report's words)."""

    weights: np.ndarray
    source: str
    seed: int
    sampling: str

    @property
    def count(self) -> int:
        return int(self.weights.shape[0])


def default_weight_draws(config: Config) -> RobustDraws:
    """Each independent weight of the limb type drawn log-uniformly on [w / F, w F] around its nominal
    value w (F = :data:`DEFAULT_WEIGHT_FACTOR`), from the weight stream of ``sspm tolerance``'s draws
    (``optimize.weight_samples`` samples, seed ``optimize.seed``), then tied as the limb type ties them."""
    draws = Draws(config.optimize.weight_samples, config.optimize.seed)
    unit = draws.uniform("weights", 0)
    nominal = np.asarray(config.effective_weights(), dtype=float)
    factor = DEFAULT_WEIGHT_FACTOR ** (2.0 * unit - 1.0)
    weights = effective_weights(config.limb, free_from_weights(config.limb, nominal[None, :] * factor))
    return RobustDraws(weights=weights, source="default", seed=draws.seed,
                       sampling=f"loguniform within a factor {DEFAULT_WEIGHT_FACTOR:g} of the nominal weights")


def robust_draws(config: Config, space: DesignSpace) -> RobustDraws:
    """The config's ``tolerance.weights`` draws (those of ``weights_p90``) or the default ones."""
    if space.draws is None:
        return default_weight_draws(config)
    return RobustDraws(weights=space.draws.weights, source="tolerance.weights", seed=space.draws.seed,
                       sampling=space.draws.sampling)


@dataclass(frozen=True)
class DesignRobustness:
    """One design's numbers (deg; None where they cannot be computed)."""

    workspace_max_deg: float | None
    workspace_mean_deg: float | None
    weights_median_deg: float | None
    weights_p90_deg: float | None

    def to_dict(self) -> dict:
        return {"workspace_max_deg": self.workspace_max_deg, "workspace_mean_deg": self.workspace_mean_deg,
                "weights_median_deg": self.weights_median_deg, "weights_p90_deg": self.weights_p90_deg}


@dataclass(frozen=True)
class Robustness:
    """The answer's and the start's :class:`DesignRobustness`, the draws' source, count, seed and
    distribution, and whether the workspace numbers could be computed (``limits.stroke`` given)."""

    answer: DesignRobustness
    start: DesignRobustness
    weights_source: str
    weight_samples: int
    seed: int
    sampling: str
    workspace: bool

    def to_dict(self) -> dict:
        return self.answer.to_dict() | {"start": self.start.to_dict(), "weights_source": self.weights_source,
                                        "weight_samples": self.weight_samples, "seed": self.seed,
                                        "sampling": self.sampling, "workspace_given": self.workspace}


def weight_theta_deg(space: DesignSpace, point: dict, weights: np.ndarray) -> np.ndarray:
    """theta (deg) at the neutral pose of the design at ``point`` for each row of ``weights`` (S, 5)."""
    design = space.design({name: [point[name]] for name in ORDER})
    return np.degrees(theta_for_weights(evaluate(design, parts=True), weights))[0]


def design_robustness(space: DesignSpace, point: dict, draws: RobustDraws) -> DesignRobustness:
    """The workspace and weight-draw numbers of the design at ``point``."""
    design = space.design({name: [point[name]] for name in ORDER})
    workspace: list[float | None] = [None, None]
    if space.stroke is not None:
        workspace = [finite_or_none(float(space.measure(name, design)[0]))
                     for name in ("workspace_max", "workspace_mean")]
    theta = weight_theta_deg(space, point, draws.weights)
    median, p90 = (finite_or_none(float(v)) for v in np.percentile(theta, PERCENTILES)) if np.isfinite(
        theta).all() else (None, None)
    return DesignRobustness(workspace_max_deg=workspace[0], workspace_mean_deg=workspace[1],
                            weights_median_deg=median, weights_p90_deg=p90)


def robustness(config: Config, space: DesignSpace, start: dict, final: dict) -> Robustness:
    """:class:`Robustness` of the answer ``final`` beside the start design ``start``."""
    draws = robust_draws(config, space)
    return Robustness(answer=design_robustness(space, final, draws), start=design_robustness(space, start, draws),
                      weights_source=draws.source, weight_samples=draws.count, seed=draws.seed,
                      sampling=draws.sampling, workspace=space.stroke is not None)
