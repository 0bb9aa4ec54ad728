"""Monte-Carlo robustness of a design's decoupling: the paper's Fig. 9 and build tolerances.

The paper (section 6, Fig. 9) draws random combinations of the five joint weights w1..w5 and checks
that theta (eq. 17) stays below 15 deg, "proportional damping in engineering".  This module does that
for any design, respecting the limb type's ties (:mod:`sspm_cli.model.limbs`: an SPS machine has two free
weights, not five), and optionally perturbs the design itself by the config's ``tolerance:`` section
(build and payload tolerances), so the answer becomes "how bad can theta get once the machine is built
and loaded".

Random numbers.  Every sample owns one unit-uniform number per *stream*: five for the weights
(columns w1..w5) and one for each perturbable parameter of :data:`PERTURBED_PARAMETERS`.  Streams are
generated block by block of :data:`BLOCK` samples, block ``b`` of stream ``s`` by its own generator
``PCG64(SeedSequence(seed, spawn_key=(s, b)))``.  So the draws do not depend on the design, on which
tolerances are given, or on the sample count: sample ``i`` is the same in every run with the same
seed, and ``--compare`` applies exactly the same numbers to a second design.  A limb type takes its
free weights from the columns of the first weight of each tied group (UPS: w1, w2, w3 for w_up; SPS:
w1 for w_low and w3 for w_up), so two designs with different limbs still share the draws of the
joints they have in common.

Evaluation is batched by blocks (memory stays bounded whatever the sample count): the
perturbed parameters of a block become one batch of designs (a batch of one when nothing is
perturbed, whose geometry the model then broadcasts against the block's weight rows), evaluated by
:func:`sspm_cli.model.evaluate.evaluate`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.special import ndtri

from ..config.schema import Config, Perturbation, Tolerance
from ..errors import InputRef
from ..config.resolve import design_from_config
from ..model.limbs import FREE_WEIGHTS, free_from_weights
from ..model.evaluate import evaluate
# the weight draws are shared with the weights_p90 objective; the names stay importable from here
from .weights import BLOCK, PERTURBED_PARAMETERS as PERTURBED_PARAMETERS, WEIGHT_DISTRIBUTIONS as WEIGHT_DISTRIBUTIONS
from .weights import Draws, ToleranceError, WeightSampling, block_weights
from .weights import chosen_weight_sampling as chosen_weight_sampling, config_weight_sampling as config_weight_sampling
from .weights import weight_sampling as weight_sampling

MAX_SAMPLES = 20_000_000
DEFAULT_SAMPLES = 1000
DEFAULT_THRESHOLD_DEG = 15.0  # the paper's "proportional damping in engineering" (section 6)

#: Why a perturbed sample is not a machine (status codes 1.. of :attr:`ToleranceRun.status`).
NOT_BUILDABLE = (
    "r_a or r_b <= 0",
    "|alpha| or |beta| >= pi/p (joint pairs overlap)",
    "mass <= 0",
    "inertia not positive or violates the triangle inequality",
    "no geometry (L not longer than the chord, H <= 0, or a vertical strut)",
    "model undefined (K not positive definite)",
)
STATUS_NO_GEOMETRY = 5
STATUS_MODEL_UNDEFINED = 6

WILSON_Z = 1.959963984540054  # the 97.5 % quantile of the standard normal: a 95 % interval


def tolerance_parameters(key: str) -> tuple[str, ...]:
    """The design parameters a ``tolerance:`` key perturbs."""
    return ("Ixx", "Iyy", "Izz") if key == "inertia" else (key,)


# ---------------------------------------------------------------------------------------------
# options

def check_seed(seed: int) -> int:
    if seed < 0:
        raise ToleranceError("seed", "give a whole number >= 0", value=str(seed))
    return seed


def check_threshold(threshold_deg: float) -> float:
    if not (math.isfinite(threshold_deg) and 0 < threshold_deg < 90):
        raise ToleranceError("threshold", "theta lies in [0, 90) deg, give 0 < DEG < 90", value=f"{threshold_deg:g}")
    return threshold_deg


def check_tolerance_applies(tolerance: Tolerance, config: Config, compare: str) -> None:
    """A ``tolerance:`` section perturbs H or L, whichever the design holds (the config check, for a
    second design, ``compare`` as its name was given, that gets the first config's section)."""
    held = config.held
    other = "L" if held == "H" else "H"
    if getattr(tolerance, other) is not None:
        raise ToleranceError("compare", (
            f"this design is {config.geometry.constraint}, but the tolerance section of ",
            InputRef("config", "the first config"), f" perturbs {other}; perturb {held} there instead, or compare "
            "designs with the same constraint"), value=compare)


# ---------------------------------------------------------------------------------------------
# draws

def nominal_values(config: Config) -> dict[str, float]:
    """The config's value of every perturbable parameter (the held length only: H or L)."""
    g = config.geometry
    ixx, iyy, izz = config.payload.inertia
    held = config.held
    return {"r_a": g.radius_a, "r_b": g.r_b, "alpha": g.alpha, "beta": g.beta, "h": g.h,
            held: getattr(g, held), "mass": config.payload.mass, "Ixx": ixx, "Iyy": iyy, "Izz": izz}


def parameter_offset(perturbation: Perturbation, parameter: str, nominal: dict, draws: Draws,
                     block: int) -> np.ndarray:
    """Offsets from the nominal of one perturbed parameter in one block.

    Uniform: ``amount * (2u - 1)``, on +-amount.  Normal: ``amount * Phi^-1(u)``, standard deviation
    ``amount``.  A relative amount is a fraction of ``|nominal|``.
    """
    u = draws.uniform(parameter, block)
    if perturbation.distribution == "uniform":
        unit = 2.0 * u - 1.0
    else:
        unit = ndtri(np.maximum(u, 2.0**-54))  # random() may return exactly 0; keep Phi^-1 finite
    scale = perturbation.amount * (abs(nominal[parameter]) if perturbation.relative else 1.0)
    return scale * unit


def perturbed_parameters(tolerance: Tolerance) -> list[tuple[str, Perturbation]]:
    """(parameter, perturbation) of every perturbed design parameter, in the section's order."""
    return [(parameter, perturbation) for key, perturbation in tolerance.items()
            for parameter in tolerance_parameters(key)]


@dataclass(frozen=True)
class SampleBlock:
    """One block of samples for one design: effective weights (size, 5) and parameter offsets."""

    start: int
    weights: np.ndarray
    offsets: dict[str, np.ndarray]


def sample_block(config: Config, weights: WeightSampling, tolerance: Tolerance, draws: Draws,
                 block: int) -> SampleBlock:
    """The weights (after the limb's ties) and perturbations of block ``block`` for ``config``."""
    nominal = nominal_values(config)
    offsets = {parameter: parameter_offset(perturbation, parameter, nominal, draws, block)
               for parameter, perturbation in perturbed_parameters(tolerance)}
    return SampleBlock(start=draws.block_range(block)[0], weights=block_weights(config, weights, draws, block),
                       offsets=offsets)


# ---------------------------------------------------------------------------------------------
# evaluation

def buildability(config: Config, values: dict) -> np.ndarray:
    """Status per sample from the perturbed parameter values: 0 if it is a machine, else the 1-based
    index of the first reason of :data:`NOT_BUILDABLE` that applies (the geometry and model checks
    come after evaluation)."""
    limit = math.pi / config.p
    size = max(np.size(v) for v in values.values())
    v = {k: np.broadcast_to(np.asarray(x, dtype=float), (size,)) for k, x in values.items()}
    inertia_ok = ((v["Ixx"] > 0) & (v["Iyy"] > 0) & (v["Izz"] > 0) & (v["Ixx"] + v["Iyy"] >= v["Izz"])
                  & (v["Iyy"] + v["Izz"] >= v["Ixx"]) & (v["Izz"] + v["Ixx"] >= v["Iyy"]))
    conditions = [(v["r_a"] <= 0) | (v["r_b"] <= 0),
                  (np.abs(v["alpha"]) >= limit) | (np.abs(v["beta"]) >= limit),
                  v["mass"] <= 0,
                  ~inertia_ok]
    return np.select(conditions, np.arange(1, len(conditions) + 1), 0).astype(np.int8)


def evaluate_samples(config: Config, offsets: dict[str, np.ndarray], weights) -> tuple[np.ndarray, np.ndarray]:
    """theta (deg, NaN where not evaluated) and status codes of samples with the given effective
    weights (size, 5) and parameter offsets (each (size,), or none).

    Without offsets the design is a batch of one whose geometry :func:`~sspm_cli.model.evaluate.evaluate`
    broadcasts against the weight rows: the matrices are built once, not once per sample.
    """
    weights = np.atleast_2d(np.asarray(weights, dtype=float))
    nominal = nominal_values(config)
    values = {key: nominal[key] + offsets[key] if key in offsets else nominal[key] for key in nominal}
    design = design_from_config(config, **values).with_values(weights=weights)
    status = buildability(config, values)
    status = np.broadcast_to(status, (weights.shape[0],)).copy()
    evaluation = evaluate(design, parts=False)
    exists = np.broadcast_to(design.exists, status.shape)
    status[(status == 0) & ~exists] = STATUS_NO_GEOMETRY
    status[(status == 0) & ~evaluation.valid] = STATUS_MODEL_UNDEFINED
    theta = np.where(status == 0, np.degrees(evaluation.theta), np.nan)
    return theta, status


@dataclass
class ToleranceRun:
    """theta (deg) and status of every sample of one design."""

    config: Config
    source: str
    weights: WeightSampling
    tolerance: Tolerance
    draws: Draws
    theta_deg: np.ndarray = field(repr=False)
    status: np.ndarray = field(repr=False)

    @property
    def valid(self) -> np.ndarray:
        return self.status == 0

    def block(self, block: int) -> SampleBlock:
        return sample_block(self.config, self.weights, self.tolerance, self.draws, block)

    def summary(self, threshold_deg: float = DEFAULT_THRESHOLD_DEG) -> ToleranceSummary:
        """The share of samples with theta <= ``threshold_deg`` (with its 95 % interval), theta's
        statistics and the worst sample (this design's entry of the ``sspm tolerance`` report)."""
        return summarise(self, threshold_deg)


def run_tolerance(config: Config, weights: WeightSampling, tolerance: Tolerance, draws: Draws,
                  source: str | None = None, progress=None) -> ToleranceRun:
    """Draw and evaluate every sample of ``draws`` for ``config``, block by block.

    ``progress(done, total)`` is called after each block when given.
    """
    theta = np.empty(draws.samples)
    status = np.empty(draws.samples, dtype=np.int8)
    for block in range(draws.blocks):
        start, stop = draws.block_range(block)
        samples = sample_block(config, weights, tolerance, draws, block)
        theta[start:stop], status[start:stop] = evaluate_samples(config, samples.offsets, samples.weights)
        if progress is not None:
            progress(stop, draws.samples)
    return ToleranceRun(config=config, source=source or config.display_name, weights=weights,
                        tolerance=tolerance, draws=draws, theta_deg=theta, status=status)


#: From this many samples on, each design's evaluation is announced (it takes seconds).
ANNOUNCE_SAMPLES = 200_000


def run_tolerance_designs(configs: list[Config], sources: list[str], weights: WeightSampling, draws: Draws,
                          progress=None) -> list[ToleranceRun]:
    """:func:`run_tolerance` for each design on the same draws and with the first config's
    ``tolerance:`` section (``--compare`` perturbs both designs alike).

    ``progress(text)`` announces each design of a run of :data:`ANNOUNCE_SAMPLES` samples or more.
    """
    runs = []
    for config, source in zip(configs, sources):
        if progress is not None and draws.samples >= ANNOUNCE_SAMPLES:
            progress(f"evaluating {draws.samples:,} samples of {config.display_name} ...")
        runs.append(run_tolerance(config, weights, configs[0].tolerance, draws, source=source))
    return runs


# ---------------------------------------------------------------------------------------------
# statistics

def wilson_interval(successes: int, trials: int, z: float = WILSON_Z) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (95 % for the default ``z``):
    ``(p + z^2/2n +- z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)`` with ``p = successes / trials``."""
    if trials <= 0:
        return (math.nan, math.nan)
    p = successes / trials
    denominator = 1.0 + z * z / trials
    centre = (p + z * z / (2.0 * trials)) / denominator
    half = z * math.sqrt(p * (1.0 - p) / trials + z * z / (4.0 * trials * trials)) / denominator
    return (max(0.0, centre - half), min(1.0, centre + half))


def theta_statistics(theta_deg) -> dict[str, float | None]:
    """min, median, mean, 90th and 99th percentile (numpy's linear interpolation) and max; None
    without samples."""
    theta_deg = np.asarray(theta_deg, dtype=float)
    if theta_deg.size == 0:
        return {key: None for key in ("min", "median", "mean", "p90", "p99", "max")}
    p50, p90, p99 = np.percentile(theta_deg, [50, 90, 99])
    return {"min": float(theta_deg.min()), "median": float(p50), "mean": float(theta_deg.mean()),
            "p90": float(p90), "p99": float(p99), "max": float(theta_deg.max())}


@dataclass(frozen=True)
class WorstSample:
    """The evaluated sample with the largest theta: its index, theta, weights w1..w5 and the limb type's
    free weights, and its parameters' offsets and perturbed values."""

    index: int
    theta_deg: float
    weights: list[float]
    free_weights: dict[str, float]
    offsets: dict[str, float]
    values: dict[str, float]


def worst_sample(run: ToleranceRun) -> WorstSample | None:
    """The evaluated sample with the largest theta (None when no sample was evaluated)."""
    if not run.valid.any():
        return None
    index = int(np.nanargmax(run.theta_deg))
    block = run.block(index // BLOCK)
    row = index - block.start
    names = FREE_WEIGHTS[run.config.limb]
    free = free_from_weights(run.config.limb, block.weights[row])
    nominal = nominal_values(run.config)
    return WorstSample(index=index, theta_deg=float(run.theta_deg[index]),
                       weights=[float(w) for w in block.weights[row]],
                       free_weights={name: float(w) for name, w in zip(names, free)},
                       offsets={key: float(value[row]) for key, value in block.offsets.items()},
                       values={key: float(nominal[key] + value[row]) for key, value in block.offsets.items()})


@dataclass(frozen=True)
class ToleranceSummary:
    """The statistics of one design's run at a threshold: ``evaluated`` samples (the others are not
    buildable, counted by reason), ``count_below`` and ``fraction_below`` with theta <= ``threshold_deg``
    and its 95 % Wilson interval (None without samples), theta's :func:`theta_statistics` and the worst
    sample."""

    threshold_deg: float
    evaluated: int
    not_buildable: int
    not_buildable_reasons: dict[str, int]
    count_below: int
    fraction_below: float | None
    fraction_below_ci95: tuple[float | None, float | None]
    stats: dict[str, float | None]
    worst: WorstSample | None


def summarise(run: ToleranceRun, threshold_deg: float) -> ToleranceSummary:
    """:class:`ToleranceSummary` of one design's run."""
    valid = run.valid
    theta = run.theta_deg[valid]
    below = int(np.count_nonzero(theta <= threshold_deg))
    low, high = wilson_interval(below, theta.size) if theta.size else (None, None)
    codes, counts = np.unique(run.status[~valid], return_counts=True)
    return ToleranceSummary(
        threshold_deg=threshold_deg, evaluated=int(theta.size), not_buildable=int(run.status.size - theta.size),
        not_buildable_reasons={NOT_BUILDABLE[c - 1]: int(n) for c, n in zip(codes, counts)}, count_below=below,
        fraction_below=below / theta.size if theta.size else None, fraction_below_ci95=(low, high),
        stats=theta_statistics(theta), worst=worst_sample(run))


# ---------------------------------------------------------------------------------------------
# the samples as a table

WEIGHT_COLUMNS = ("w1", "w2", "w3", "w4", "w5")


def sample_columns(run: ToleranceRun) -> list[str]:
    """Column names of the samples file: sample, w1..w5, offsets d_<parameter>, theta_deg, status."""
    offsets = [f"d_{parameter}" for parameter, _ in perturbed_parameters(run.tolerance)]
    return ["sample", *WEIGHT_COLUMNS, *offsets, "theta_deg", "status"]


def sample_column(run: ToleranceRun, name: str, block: int) -> np.ndarray:
    """One column of the samples file for one block (regenerated from the draws, so the samples of
    any count can be written column by column in bounded memory)."""
    start, stop = run.draws.block_range(block)
    if name == "sample":
        return np.arange(start, stop)
    if name in WEIGHT_COLUMNS:
        return block_weights(run.config, run.weights, run.draws, block)[:, WEIGHT_COLUMNS.index(name)]
    if name == "theta_deg":
        return run.theta_deg[start:stop]
    if name == "status":
        return run.status[start:stop]
    parameter = name.removeprefix("d_")
    perturbation = dict(perturbed_parameters(run.tolerance))[parameter]
    return parameter_offset(perturbation, parameter, nominal_values(run.config), run.draws, block)
