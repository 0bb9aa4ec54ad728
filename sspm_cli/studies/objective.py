"""What step (e) of ``sspm optimize`` minimises: ``optimize.objective``.

- ``neutral``: theta (eq. 17) at the neutral pose, the paper's measure.
- ``workspace_max``, ``workspace_mean``: the largest and the mean theta over the step (e) workspace
  samples (:func:`sspm_cli.model.specs.workspace_samples`, the samples of the
  ``coupling_over_workspace`` spec; the mean volume-weighted,
  :func:`sspm_cli.model.pose_coupling.workspace_coupling`).  The neutral pose is one of the samples,
  so theta at neutral is a lower bound of the largest.
- ``weights_p90``: the 90th percentile (numpy's linear interpolation, as ``sspm tolerance``) of theta at
  the neutral pose over ``optimize.weight_samples`` draws of the joint weights from
  ``tolerance.weights``: the draws of ``sspm tolerance --samples N --seed S`` (seed
  ``optimize.seed``), made once and shared by every design (common random numbers: the objective is a
  deterministic function of the design).  Like theta it depends on n, h and alpha + beta only (the
  alpha + beta theorem holds for every part ``C_j``, so for any weights).

Every function takes a batch of designs and returns (N,) values in degrees, NaN where the measure
is undefined (an invalid design, a neutral pose outside the stroke).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config.schema import OPTIMIZE_OBJECTIVES, Config
from ..model.design import Design
from ..model.evaluate import evaluate, theta_for_weights
from ..model.pose_coupling import workspace_coupling
from ..model.specs import PATH_FRACTIONS, SAMPLE_POLAR, SAMPLE_RADIAL, WorkspaceSamples
from ..model.workspace import MotionLimits, sphere_rule
from .tolerance import Draws, block_weights, config_weight_sampling

#: The percentile of ``weights_p90``.
PERCENTILE = 90.0
#: Designs x draws combined at once by :func:`weights_p90_deg` (about 8 MB of arrays).
PERCENTILE_BUDGET = 100_000


@dataclass(frozen=True)
class Objective:
    """One of :data:`OBJECTIVES`: its name, words for tables and sentences, and what it depends on."""

    name: str
    label: str                 # "largest theta over the workspace samples"
    short: str                 # a column heading: "workspace max"
    split_free: bool           # depends on n, h and alpha + beta only (not on the split of alpha + beta)
    workspace: bool            # needs the step (e) workspace samples


OBJECTIVES = {
    "neutral": Objective("neutral", "theta at the neutral pose", "neutral theta", True, False),
    "workspace_max": Objective("workspace_max", "largest theta over the workspace samples", "workspace max",
                               False, True),
    "workspace_mean": Objective("workspace_mean", "mean theta over the workspace samples (volume-weighted)",
                                "workspace mean", False, True),
    "weights_p90": Objective("weights_p90", "90th percentile of theta over the joint-weight draws", "weights p90",
                             True, False),
}
assert set(OBJECTIVES) == set(OPTIMIZE_OBJECTIVES)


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


def weights_p90_deg(design: Design, draws: WeightDraws) -> np.ndarray:
    """``weights_p90`` (deg) of a batch: the :data:`PERCENTILE` th percentile of theta over ``draws``,
    in chunks of designs (bounded memory)."""
    chunk = max(1, PERCENTILE_BUDGET // draws.count)
    parts = []
    for start in range(0, design.size, chunk):
        part = design if design.size <= chunk else design.take(slice(start, start + chunk))
        theta = np.degrees(theta_for_weights(evaluate(part, parts=True), draws.weights))
        parts.append(np.percentile(theta, PERCENTILE, axis=-1))
    return np.concatenate(parts)


def workspace_objective_deg(name: str, design: Design, limits: MotionLimits,
                            samples: WorkspaceSamples | None = None) -> np.ndarray:
    """``workspace_max`` or ``workspace_mean`` of a batch over its workspace ``samples`` (computed
    when None)."""
    result = workspace_coupling(design, limits, samples)
    return result.max_deg if name == "workspace_max" else result.mean_deg


def workspace_sample_count(p: int) -> int:
    """Workspace samples per design of a machine with ``p``-fold symmetry (the neutral pose, the
    radial nodes and boundary point of every ray, four fractions of each of the twelve excursions)."""
    rays = sphere_rule(SAMPLE_POLAR, p)[0].shape[0]
    return 1 + (SAMPLE_RADIAL + 1) * rays + 12 * len(PATH_FRACTIONS)
