"""The inputs of ``optimize.objective`` that come from the config: the joint-weight draws of
``weights_p90``.  The objectives themselves (names, words, measures) are the registry
:data:`sspm_cli.model.objectives.OBJECTIVES`.

``weights_p90`` takes theta at the neutral pose over ``optimize.weight_samples`` draws of the joint
weights from ``tolerance.weights``: the draws of ``sspm tolerance --samples N --seed S`` (seed
``optimize.seed``, :mod:`sspm_cli.studies.weights`), made once and shared by every design (common
random numbers: the objective is a deterministic function of the design).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config.schema import Config
from ..model.objectives import OBJECTIVES as OBJECTIVES, Objective as Objective
from .weights import Draws, block_weights, config_weight_sampling


@dataclass(frozen=True)
class WeightDraws:
    """The effective weights (S, 5) of ``weights_p90`` and how they were drawn, in words."""

    weights: np.ndarray
    seed: int
    sampling: str              # "uniform on [0, 1]"

    @property
    def count(self) -> int:
        return int(self.weights.shape[0])

    def describe(self) -> str:
        return f"{self.count:,} draws of tolerance.weights, {self.sampling}, seed {self.seed}, the same for every design"


def weight_draws(config: Config) -> WeightDraws | None:
    """The draws of ``weights_p90`` for ``config`` (None without ``tolerance.weights``): the first
    ``optimize.weight_samples`` samples' weights of ``sspm tolerance --seed optimize.seed``, after the
    limb type's ties."""
    if config.tolerance.weights is None:
        return None
    sampling = config_weight_sampling(config.tolerance.weights)
    draws = Draws(config.optimize.weight_samples, config.optimize.seed)
    assert draws.blocks == 1  # weight_samples is at most one block of draws
    return WeightDraws(weights=block_weights(config, sampling, draws, 0), seed=draws.seed,
                       sampling=sampling.describe())
