"""The random draws that ``sspm tolerance`` and the ``weights_p90`` objective of ``sspm optimize`` share:
how the free joint weights are drawn (:class:`WeightSampling`) and the unit-uniform numbers of every
sample, by stream and block (:class:`Draws`; the reproducibility contract is in
:mod:`sspm_cli.studies.tolerance`'s docstring).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config.schema import WEIGHT_DISTRIBUTIONS as DEFAULT_WEIGHT_RANGES
from ..config.schema import Config, WeightTolerance
from ..config.load import InputError
from ..model.limbs import effective_weights, free_from_weights

#: Samples per block of draws and of evaluation.  Part of the reproducibility contract: changing it
#: changes which generator draws which sample.
BLOCK = 1 << 17
WEIGHT_DISTRIBUTIONS = tuple(DEFAULT_WEIGHT_RANGES)

#: Parameters a ``tolerance:`` section can perturb (``inertia`` perturbs Ixx, Iyy, Izz independently).
PERTURBED_PARAMETERS = ("r_a", "r_b", "alpha", "beta", "h", "H", "L", "mass", "Ixx", "Iyy", "Izz")
_STREAMS = ("weights",) + PERTURBED_PARAMETERS


class ToleranceError(InputError):
    """A bad argument of a tolerance run or of its weight draws: :class:`~sspm_cli.config.load.InputError`."""


@dataclass(frozen=True)
class WeightSampling:
    """How the free joint weights are drawn: independently uniform or log-uniform on [low, high]."""

    distribution: str = "uniform"
    low: float = 0.0
    high: float = 1.0

    def __post_init__(self):
        if self.distribution not in WEIGHT_DISTRIBUTIONS:
            raise ToleranceError("weights", f"use one of {', '.join(WEIGHT_DISTRIBUTIONS)}", value=self.distribution)
        given = f"{self.low:g}:{self.high:g}"
        if not (math.isfinite(self.low) and math.isfinite(self.high)):
            raise ToleranceError("weight_range", "both ends must be finite numbers", value=given)
        if self.low < 0:
            raise ToleranceError("weight_range", "weights are damping coefficients, give lo >= 0", value=given)
        if self.low >= self.high:
            raise ToleranceError("weight_range", "give lo < hi, for example 0:1", value=given)
        if self.distribution == "loguniform" and self.low <= 0:
            raise ToleranceError("weight_range", "a log-uniform range needs lo > 0, for example 0.01:1", value=given)

    def transform(self, unit):
        """Weights from unit-uniform numbers in [0, 1)."""
        if self.distribution == "uniform":
            return self.low + (self.high - self.low) * unit
        return np.exp(np.log(self.low) + (np.log(self.high) - np.log(self.low)) * unit)

    def describe(self) -> str:
        return f"{self.distribution} on [{self.low:g}, {self.high:g}]"


def weight_sampling(distribution: str = "uniform", weight_range: tuple[float, float] | None = None) -> WeightSampling:
    """The validated :class:`WeightSampling` of ``distribution`` on ``weight_range`` (``(low, high)``;
    default: :data:`DEFAULT_WEIGHT_RANGES` of the distribution)."""
    low, high = weight_range if weight_range is not None else DEFAULT_WEIGHT_RANGES.get(distribution, (0.0, 1.0))
    return WeightSampling(distribution, float(low), float(high))


def config_weight_sampling(weights: WeightTolerance | None) -> WeightSampling:
    """The weight distribution of a config's ``tolerance.weights`` (absent: uniform on [0, 1], Fig. 9)."""
    return weight_sampling() if weights is None else weight_sampling(weights.distribution, weights.bounds)


def chosen_weight_sampling(config: Config, distribution: str | None,
                           weight_range: tuple[float, float] | None) -> WeightSampling:
    """``--weights`` and ``--weight-range`` when either is given (the other at its default), else the
    config's ``tolerance.weights``."""
    if distribution is None and weight_range is None:
        return config_weight_sampling(config.tolerance.weights)
    return weight_sampling(distribution or "uniform", weight_range)


@dataclass(frozen=True)
class Draws:
    """The unit-uniform random numbers of ``samples`` samples, by stream and block (module docstring)."""

    samples: int
    seed: int = 0

    @property
    def blocks(self) -> int:
        return -(-self.samples // BLOCK)

    def block_range(self, block: int) -> tuple[int, int]:
        start = block * BLOCK
        return start, min(start + BLOCK, self.samples)

    def uniform(self, stream: str, block: int) -> np.ndarray:
        """Stream ``stream``'s numbers in [0, 1) for block ``block``: (size, 5) for weights, else (size,)."""
        start, stop = self.block_range(block)
        generator = np.random.Generator(np.random.PCG64(
            np.random.SeedSequence(self.seed, spawn_key=(_STREAMS.index(stream), block))))
        return generator.random((stop - start, 5) if stream == "weights" else stop - start)


def block_weights(config: Config, weights: WeightSampling, draws: Draws, block: int) -> np.ndarray:
    """Effective weights w1..w5 (size, 5) of one block: the limb's free weights drawn, then tied."""
    free = free_from_weights(config.limb, weights.transform(draws.uniform("weights", block)))
    return effective_weights(config.limb, free)
