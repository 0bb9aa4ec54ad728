"""``sspm optimize``: the paper's design procedure (section 5.2, steps (a)-(e)), then a global
search that makes the answer the best design on a stated grid that meets every step (e) spec.

- (a), (b): the limb type, its weights (with the limb type's ties) and the optimisation constraint
  (option a: H held, option b: L held) are the config's.
- (c): theta (eq. 17) over (n, h) with alpha, beta = ``optimize.alpha_beta`` (the paper's 0, 0): a
  map and its refined optimum (:mod:`sspm_cli.studies.maps`), in both of the paper's variants: h free
  (a 2-D map) and h held at the config's value (a 1-D map over n).  ``optimize.h`` says which
  variant carries on.
- (d): theta over (alpha, beta) at the step (c) design.  theta depends on alpha + beta only (the
  alpha + beta theorem, docs/model.md), so the optimum is the line ``alpha + beta = s*``; its split
  is the best by ``optimize.tie_break`` among :data:`SPLITS` points of the line.
- (e): the step (e) specifications (:mod:`sspm_cli.model.specs`), met by the design this module returns:

  1. **Grid.** The search coordinates are n, h (when free), ``s = alpha + beta`` and the split
     ``f`` in [0, 1] of ``s`` between alpha and beta along the part of the line inside the bounds
     (theta depends on (n, h, s) only; the specs on all four).  theta and the cheap necessary
     conditions of every spec (its neutral-pose value, or a bound from it: the singularity margin
     is at most sigma_min at neutral, the clearance at most the neutral clearance) are evaluated,
     batched, on every cell of the (n, h, s) grid and every split of it.  The survivors get the full
     step (e) evaluation in increasing-theta order, in growing batches, until a batch holds a design
     that meets every spec: the first one in theta order is then the grid's best feasible design
     (every design of lower theta was evaluated or failed a necessary condition).  At most
     ``optimize.full_evaluations`` full evaluations.
  2. **Refinement.** SciPy ``COBYLA`` (or ``COBYQA``) with every required spec as a constraint
     (``margin >= 0``), from ``optimize.refine_starts`` starts: the best feasible grid designs of
     distinct cells and the least-violating designs of lower theta.  theta has V-shaped minima (the
     ``|D_ij|`` of eq. 17), so the minimiser works on the smooth epigraph ``min t_1 + t_2``,
     ``t_k >= +-G_k``, ``tan(theta) = |G_1| + |G_2|``.
  3. **Answer.** The best design of every one evaluated in the run (steps (c), (d), the grid and
     every point the minimiser visited): every spec met and the least theta, else the least total
     violation; re-split along its own line by the tie-break among the splits that do no worse.

  ``optimize.objective`` (:mod:`sspm_cli.studies.objective`) replaces theta by another measure
  everywhere above (the grid's order, the minimiser's objective, the answer), every spec still a
  constraint.  ``weights_p90`` depends on (n, h, s) only, like theta: the same grid order and claim.
  ``workspace_max`` is at least theta at neutral (the neutral pose is one of its samples): the cells
  are taken in increasing theta, the objective computed only where that bound is below the best
  found, and the stage stops when the best found is at most the next cell's bound (then it is the
  grid's best).  ``workspace_mean`` has no cheap bound: every design of the grid that passes the
  necessary conditions gets it, on the grid at every k-th point of each axis (the least k whose
  designs fit ``optimize.objective_evaluations``).  Both depend on the split, so the refinement works on the objective
  itself (no epigraph) and the answer is the best of its own line's :data:`SPLITS` splits and every
  other design evaluated, not a tie-break choice.  At most ``optimize.full_evaluations`` designs are
  fully evaluated (for the workspace objectives also at most ``optimize.objective_evaluations``); a
  stage the budget cut short says so.

The config is resolved once into a :class:`DesignSpace` (the fixed part of every design and the
limits and specs); the search then works on arrays.  Everything that evaluates many designs is
batched; no rendering library here.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..config.load import ConfigError
from ..config.schema import OPTIMIZE_TIE_BREAKS, Config
from ..model.design import Design, make_design
from ..model.evaluate import Evaluation, evaluate
from ..model.families import FAMILIES, FAMILY_TOLERANCE, family_residuals
from ..model.geometry import joint_points
from ..model.joints import PARTS
from ..model.limbs import FREE_WEIGHTS
from ..model.specs import AT_LEAST, QUANTITY, WorkspaceSamples, evaluate_specs, strut_distances
from ..model.workspace import MotionLimits
from ..plain_data import finite_or_none
from .maps import acceptable_region, config_point, coupling_map, refine_map
from .objective import (OBJECTIVES, Objective, WeightDraws, weight_draws, weights_p90_deg, workspace_objective_deg,
                        workspace_sample_count)

#: Points of the optimal line alpha + beta = s* at which the tie-break quantity is evaluated.
SPLITS = 41
#: A spec margin that cannot be computed (no geometry, neutral pose outside the stroke) counts as this.
NAN_MARGIN = -10.0
#: The constrained minimiser asks for this much margin, so that its answer meets a spec, not nearly.
MARGIN_TARGET = 1e-6
#: Function evaluations of one constrained minimisation, per variable.
EVALUATIONS_PER_VARIABLE = 25
#: The constrained minimiser's final step (trust-region radius) in normalised coordinates.
REFINE_TOLERANCE = 1e-8
#: A necessary condition prunes a grid design only when it fails by more than this (round-off).
PRUNE_TOLERANCE = 1e-9
#: Full evaluations of the first batch of the grid stage; each next batch is twice as large, up to
#: :data:`LARGEST_BATCH` (large batches are cheaper per design, small ones stop sooner).
FIRST_BATCH = 64
LARGEST_BATCH = 1024
#: Designs x strut pairs evaluated together by the full specs (their workspace samples times strut
#: pairs set the memory, about 2 MB per design at 6 struts): 6 struts (15 pairs) 34 designs, 64 struts one.
SPEC_PAIR_BUDGET = 512


def spec_chunk(struts: int) -> int:
    """Designs per chunk of a full spec evaluation (:data:`SPEC_PAIR_BUDGET`)."""
    return max(1, SPEC_PAIR_BUDGET // (struts * (struts - 1) // 2))

#: What the minimisers see where the objective is undefined (every theta is below 90 deg).
INVALID_OBJECTIVE_DEG = 180.0
#: A feasible theta this small (deg) is zero up to round-off: the refinement is skipped.
ROUND_OFF_DEG = 1e-9
#: K has a smallest eigenvalue below this fraction of its largest: a singular design, not searched.
SINGULAR_RCOND = 1e-14
#: The pseudo-spec of an absolute stroke ``[min, max]``: the neutral strut length must lie inside it.
NEUTRAL_IN_STROKE = "neutral_in_stroke"

ORDER = ("n", "h", "alpha", "beta")


# ---------------------------------------------------------------------------------------------
# settings

@dataclass(frozen=True)
class Settings:
    """The ``optimize:`` section with every default resolved for this config."""

    h: str
    alpha_beta: tuple[float, float]
    bounds: dict
    threshold: float
    resolution: int
    tie_break: str
    minimizer: str
    grid_points: int
    grid_splits: int
    full_evaluations: int
    refine_starts: int
    search: str
    seed: int
    objective: str = "neutral"
    objective_evaluations: int = 1024

    @property
    def free(self) -> tuple[str, ...]:
        """The free design parameters of step (e)."""
        return ("n", "h", "alpha", "beta") if self.h == "free" else ("n", "alpha", "beta")

    @property
    def coordinates(self) -> tuple[str, ...]:
        """The search coordinates of step (e): ``s = alpha + beta`` and its split ``f``."""
        return ("n", "h", "s", "f") if self.h == "free" else ("n", "s", "f")

    @property
    def s_bounds(self) -> tuple[float, float]:
        return (self.bounds["alpha"][0] + self.bounds["beta"][0], self.bounds["alpha"][1] + self.bounds["beta"][1])


def resolve_settings(config: Config) -> Settings:
    """Defaults: h bounds +-|H|/2 of the config's design (as ``sspm map``), alpha and beta bounds
    clipped to 0.99 pi/p."""
    o = config.optimize
    point = config_point(config)
    top = 0.99 * math.pi / config.p
    half = abs(point["H"]) / 2
    bounds = {"n": tuple(o.bounds.n), "h": tuple(o.bounds.h) if o.bounds.h is not None else (-half, half),
              "alpha": (o.bounds.alpha[0], min(o.bounds.alpha[1], top)),
              "beta": (o.bounds.beta[0], min(o.bounds.beta[1], top))}
    alpha0, beta0 = o.alpha_beta
    return Settings(h=o.h, alpha_beta=(alpha0, beta0), bounds=bounds, threshold=o.threshold,
                    resolution=o.resolution, tie_break=o.tie_break, minimizer=o.minimizer,
                    grid_points=o.grid_points, grid_splits=o.grid_splits, full_evaluations=o.full_evaluations,
                    refine_starts=o.refine_starts, search=o.search, seed=o.seed, objective=o.objective,
                    objective_evaluations=o.objective_evaluations)


def start_point(config: Config) -> dict:
    """(n, h, alpha, beta) of the config's own design."""
    point = config_point(config)
    return {name: point[name] for name in ORDER}


def point_config(config: Config, point: dict) -> Config:
    """``config`` with its geometry at ``point`` (n, h, alpha, beta; ``r_a = n r_b``, r_b held)."""
    g = config.geometry
    geometry = g.model_copy(update={"r_a": float(point["n"] * g.r_b), "n": None, "h": float(point["h"]),
                                    "alpha": float(point["alpha"]), "beta": float(point["beta"])})
    return config.model_copy(update={"geometry": geometry})


def line_splits(s: float, bounds: dict, count: int = SPLITS) -> tuple[np.ndarray, np.ndarray]:
    """``count`` points (alpha, beta) of the line ``alpha + beta = s`` inside the alpha, beta bounds,
    from its smallest alpha to its largest."""
    (a_lo, a_hi), (b_lo, b_hi) = bounds["alpha"], bounds["beta"]
    first, last = max(a_lo, s - b_hi), min(a_hi, s - b_lo)
    alpha = np.linspace(first, last, count) if last > first else np.array([first])  # a corner: one point
    return alpha, s - alpha


def split_line(s, f, bounds: dict) -> tuple[np.ndarray, np.ndarray]:
    """(alpha, beta) at the fraction ``f`` in [0, 1] of the part of ``alpha + beta = s`` inside the
    bounds (0: its smallest alpha); the inverse of :func:`line_fraction`."""
    (a_lo, a_hi), (b_lo, b_hi) = bounds["alpha"], bounds["beta"]
    s = np.asarray(s, dtype=float)
    first, last = np.maximum(a_lo, s - b_hi), np.minimum(a_hi, s - b_lo)
    alpha = first + np.asarray(f, dtype=float) * np.maximum(last - first, 0.0)
    return alpha, np.clip(s - alpha, b_lo, b_hi)


def line_fraction(alpha, beta, bounds: dict) -> np.ndarray:
    """The split fraction ``f`` of (alpha, beta) along its line ``alpha + beta = s`` (0 on a corner)."""
    (a_lo, a_hi), (b_lo, b_hi) = bounds["alpha"], bounds["beta"]
    s = np.asarray(alpha, dtype=float) + np.asarray(beta, dtype=float)
    first, last = np.maximum(a_lo, s - b_hi), np.minimum(a_hi, s - b_lo)
    span = last - first
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(span > 0, np.clip((np.asarray(alpha) - first) / np.where(span > 0, span, 1.0), 0, 1), 0.0)


# ---------------------------------------------------------------------------------------------
# the config resolved once

def required_specs(config: Config) -> dict:
    """The specs to meet: the config's, and for an absolute stroke ``[min, max]`` also
    :data:`NEUTRAL_IN_STROKE` (else the optimised config would not load)."""
    required = config.specs.required()
    if isinstance(config.limits.stroke, list):
        required[NEUTRAL_IN_STROKE] = 0.0
    return required


def tie_break_name(config: Config, settings: Settings) -> tuple[str, str | None]:
    """The tie-break quantity that can be computed for this config, and a note when it is not the
    configured one (a workspace quantity needs ``limits.stroke``, the clearance also the diameter)."""
    name = settings.tie_break
    missing = [key for key in QUANTITY[name].needs if getattr(config.limits, key) is None]
    if missing:
        return "condition_number", (f"tie_break {name} needs limits.{' and limits.'.join(missing)}; "
                                    f"condition_number used instead")
    return name, None


@dataclass(frozen=True)
class DesignSpace:
    """Everything the search needs of a config, resolved once: the fixed part of every design
    (``make_design`` keywords other than n, h, alpha, beta), the motion limits, the required specs
    and the tie-break quantity.  Designs are then built from arrays of (n, h, alpha, beta)."""

    p: int
    fixed: dict
    stroke: object                 # limits.stroke: L +- value, or [min, max], or None
    joint_angle: float | None
    strut_diameter: float | None
    characteristic_length: float | None
    required: dict                 # spec name -> required value (with NEUTRAL_IN_STROKE)
    tie: str
    objective: Objective = OBJECTIVES["neutral"]
    draws: WeightDraws | None = None   # the joint-weight draws of weights_p90 (tolerance.weights)

    @classmethod
    def from_config(cls, config: Config, tie: str) -> "DesignSpace":
        g = config.geometry
        ixx, iyy, izz = config.payload.inertia
        held = config.held
        fixed = {"r_b": float(g.r_b), "mass": config.payload.mass, "Ixx": ixx, "Iyy": iyy, "Izz": izz,
                 "weights": np.asarray(config.effective_weights(), dtype=float), "constraint": g.constraint,
                 "limb": config.limb, held: float(getattr(g, held))}
        lim = config.limits
        return cls(p=config.p, fixed=fixed, stroke=lim.stroke, joint_angle=lim.joint_angle,
                   strut_diameter=lim.strut_diameter, characteristic_length=lim.characteristic_length,
                   required=required_specs(config), tie=tie, objective=OBJECTIVES[config.optimize.objective],
                   draws=weight_draws(config))

    @property
    def spec_names(self) -> list[str]:
        return list(self.required)

    def design(self, points: dict) -> Design:
        """The designs at ``points`` ({n, h, alpha, beta: (M,) arrays}); ``r_a = n r_b`` exactly as a
        config with ``r_a = n r_b`` gives it (so the optimised config reproduces every number)."""
        n, h, alpha, beta = (np.atleast_1d(np.asarray(points[name], dtype=float)) for name in ORDER)
        return make_design(self.p, r_a=n * self.fixed["r_b"], alpha=alpha, beta=beta, h=h, **self.fixed)

    def limits(self, design: Design) -> MotionLimits | None:
        """The motion limits of a batch (``None`` without a stroke); a design whose relative stroke
        would reach a length <= 0 gets NaN limits (it fails every workspace spec)."""
        if self.stroke is None:
            return None
        if isinstance(self.stroke, list):
            low = np.full(design.size, float(self.stroke[0]))
            high = np.full(design.size, float(self.stroke[1]))
        else:
            low, high = design.L - self.stroke, design.L + self.stroke
        with np.errstate(invalid="ignore"):
            bad = ~(low > 0)
        return MotionLimits(stroke_min=np.where(bad, np.nan, low), stroke_max=np.where(bad, np.nan, high),
                            joint_angle=self.joint_angle)

    def _needs(self, names) -> set:
        names = [name for name in names if name != NEUTRAL_IN_STROKE]
        return set().union(*(QUANTITY[name].needs for name in names)) if names else set()

    def evaluate_specs(self, design: Design, names):
        """:func:`evaluate_specs` of a batch, only as far as the quantities ``names`` need: the
        workspace is skipped when every name is a neutral-pose quantity (much faster)."""
        needs = self._needs(names)
        required = {name: value for name, value in self.required.items() if name != NEUTRAL_IN_STROKE}
        return evaluate_specs(design, self.limits(design) if needs else None, required,
                              strut_diameter=self.strut_diameter if "strut_diameter" in needs else None,
                              characteristic_length=self.characteristic_length)

    def margins(self, design: Design, objective=None) -> tuple[dict, np.ndarray, np.ndarray]:
        """Relative margin (>= 0 when met, NaN where it cannot be computed) of every required spec of
        a batch, the tie-break quantity and the objective (deg) where ``objective`` ((N,) bool, default
        everywhere) asks for it, else NaN; evaluated in chunks of :func:`spec_chunk` designs so that
        the memory stays bounded whatever the batch and the strut count (each design alone).  The
        workspace objectives use the spec evaluation's own workspace samples."""
        want = np.ones(design.size, dtype=bool) if objective is None else np.asarray(objective, dtype=bool)
        chunk = spec_chunk(design.struts)
        if design.size <= chunk:
            return self._margins(design, want)
        parts = [self._margins(design.take(slice(start, start + chunk)), want[start:start + chunk])
                 for start in range(0, design.size, chunk)]
        margins = {name: np.concatenate([part[0][name] for part in parts]) for name in parts[0][0]}
        return margins, np.concatenate([part[1] for part in parts]), np.concatenate([part[2] for part in parts])

    def _margins(self, design: Design, want: np.ndarray) -> tuple[dict, np.ndarray, np.ndarray]:
        workspace = ["coupling_over_workspace"] if self.objective.workspace else []
        evaluation = self.evaluate_specs(design, self.spec_names + [self.tie] + workspace)
        margins = evaluation.margins()
        if NEUTRAL_IN_STROKE in self.required:
            margins[NEUTRAL_IN_STROKE] = self._in_stroke(design)
        return margins, evaluation.values[self.tie], self._objective(design, evaluation, want)

    def _objective(self, design: Design, evaluation, want: np.ndarray) -> np.ndarray:
        """The objective (deg) of the designs ``want`` of a batch, NaN elsewhere; ``neutral``: NaN
        (theta comes from the neutral evaluation, :func:`evaluate_into`)."""
        out = np.full(design.size, np.nan)
        name = self.objective.name
        if name == "neutral" or not want.any():
            return out
        if self.objective.workspace and "coupling_over_workspace" in self.required:
            # the spec already took theta at every sample of every design of the batch
            values = (evaluation.values["coupling_over_workspace"] if name == "workspace_max"
                      else evaluation.causes["coupling_over_workspace"]["mean_deg"])
            return np.where(want, values, np.nan)
        index = np.flatnonzero(want)
        part = design if index.size == design.size else design.take(index)
        samples = evaluation.samples
        if samples is not None and index.size != design.size:
            samples = WorkspaceSamples(pose=samples.pose[:, index], weight=samples.weight[:, index])
        out[index] = self.measure(name, part, samples)
        return out

    def measure(self, name: str, design: Design, samples: WorkspaceSamples | None = None) -> np.ndarray:
        """The objective ``name`` (deg) of a batch (:mod:`sspm_cli.studies.objective`); a workspace
        objective over ``samples`` (computed when None)."""
        if name == "neutral":
            return usable_theta_deg(design)[0]
        if OBJECTIVES[name].workspace:
            limits = self.limits(design)
            assert limits is not None  # a workspace objective needs limits.stroke (the config check)
            return workspace_objective_deg(name, design, limits, samples)
        assert self.draws is not None  # weights_p90 needs tolerance.weights (the config check)
        return weights_p90_deg(design, self.draws)

    def measurable(self) -> list[str]:
        """The objectives this config can compute (a workspace needs limits.stroke, weights_p90 the
        weight draws)."""
        return [name for name, objective in OBJECTIVES.items()
                if not (objective.workspace and self.stroke is None)
                and not (name == "weights_p90" and self.draws is None)]

    def about(self) -> str:
        """What the objective is computed over, in words."""
        if self.objective.workspace:
            return f"{workspace_sample_count(self.p)} per design"
        if self.draws is not None and self.objective.name == "weights_p90":
            return self.draws.describe()
        return ""

    def _in_stroke(self, design: Design) -> np.ndarray:
        assert isinstance(self.stroke, list)  # only called for an absolute stroke [min, max]
        low, high = float(self.stroke[0]), float(self.stroke[1])
        with np.errstate(invalid="ignore"):
            return np.minimum(design.L - low, high - design.L) / (high - low)

    def spec_value(self, name: str, design: Design, evaluation) -> np.ndarray:
        return design.L if name == NEUTRAL_IN_STROKE else evaluation.values[name]

    def neutral_bounds(self, design: Design) -> np.ndarray:
        """(M,) True where no necessary condition of split-independent specs fails: the neutral-pose
        specs themselves, sigma_min at neutral against the singularity margin (the margin is a
        minimum over poses that include neutral), the neutral pose inside the stroke.  These depend
        on (n, h, alpha + beta) only (K and J^T J do, by the alpha + beta theorem)."""
        neutral = evaluate_specs(design, None, characteristic_length=self.characteristic_length)
        ok = np.ones(design.size, dtype=bool)
        for name, required in self.required.items():
            if name == NEUTRAL_IN_STROKE:
                margin = self._in_stroke(design)
            elif name == "singularity_margin":
                with np.errstate(divide="ignore"):
                    margin = 1.0 / neutral.values["accuracy"] / required - 1.0
            elif not QUANTITY[name].needs:
                value = neutral.values[name]
                margin = value / required - 1.0 if QUANTITY[name].sense == AT_LEAST else 1.0 - value / required
            else:
                continue
            with np.errstate(invalid="ignore"):
                ok &= margin >= -PRUNE_TOLERANCE
        if self._needs(self.spec_names):
            limits = self.limits(design)
            assert limits is not None  # a spec needs limits only when a stroke is given
            with np.errstate(invalid="ignore"):
                ok &= design.exists & (limits.stroke_min < design.L) & (design.L < limits.stroke_max)
        return ok

    def clearance_bound(self, design: Design) -> np.ndarray:
        """(M,) True where the neutral strut clearance (an upper bound of the clearance over the
        workspace) does not rule out the clearance spec."""
        if "strut_clearance" not in self.required or self.strut_diameter is None:
            return np.ones(design.size, dtype=bool)
        distance = strut_distances(design, np.zeros(3), np.eye(3)).min(axis=-1)
        with np.errstate(invalid="ignore"):
            margin = (distance - self.strut_diameter) / self.required["strut_clearance"] - 1.0
            return margin >= -PRUNE_TOLERANCE


def usable_theta_deg(design: Design) -> tuple[np.ndarray, Evaluation]:
    """theta (deg) of a batch, NaN where the design is invalid or K is singular, and the evaluation."""
    result = evaluate(design, parts=False)
    lam = result.eigenvalues
    with np.errstate(invalid="ignore"):
        ok = result.valid & (lam.min(axis=-1) > SINGULAR_RCOND * lam.max(axis=-1))
    return np.where(ok, np.degrees(result.theta), np.nan), result


def violation(margins: dict, names=None) -> np.ndarray:
    """Total violation: the sum of ``max(0, -margin)`` over ``names`` (default all), a margin that
    cannot be computed counting as :data:`NAN_MARGIN`."""
    names = list(margins) if names is None else list(names)
    total = np.zeros(np.shape(next(iter(margins.values())))) if margins else np.zeros(1)
    for name in names:
        m = np.where(np.isnan(margins[name]), NAN_MARGIN, margins[name])
        total = total + np.maximum(0.0, -m)
    return total


# ---------------------------------------------------------------------------------------------
# the pool of evaluated designs

@dataclass
class Pool:
    """Every design fully evaluated so far: points, theta (deg), each spec's margin, and the
    tie-break quantity (NaN where it cannot be computed)."""

    points: dict = field(default_factory=lambda: {name: np.empty(0) for name in ORDER})
    theta_deg: np.ndarray = field(default_factory=lambda: np.empty(0))
    margins: dict = field(default_factory=dict)
    tie_value: np.ndarray = field(default_factory=lambda: np.empty(0))
    origin: list = field(default_factory=list)
    objective: np.ndarray = field(default_factory=lambda: np.empty(0))  # deg; NaN where not computed

    @property
    def size(self) -> int:
        return int(self.theta_deg.size)

    def add(self, points: dict, theta_deg, margins: dict, tie_value, origin: str, objective=None) -> np.ndarray:
        """Append a batch (``objective`` default: theta, the neutral objective); returns its indices."""
        first = self.size
        for name in ORDER:
            self.points[name] = np.concatenate([self.points[name], np.asarray(points[name], dtype=float)])
        self.theta_deg = np.concatenate([self.theta_deg, theta_deg])
        for name, m in margins.items():
            self.margins[name] = np.concatenate([self.margins.get(name, np.empty(0)), m])
        self.tie_value = np.concatenate([self.tie_value, tie_value])
        self.objective = np.concatenate([self.objective, theta_deg if objective is None else objective])
        self.origin += [origin] * int(np.size(theta_deg))
        return np.arange(first, self.size)

    def point(self, index: int) -> dict:
        return {name: float(self.points[name][index]) for name in ORDER}

    def violation(self) -> np.ndarray:
        return violation(self.margins) if self.margins else np.zeros(self.size)

    def feasible(self) -> np.ndarray:
        return (self.violation() == 0) & np.isfinite(self.theta_deg)

    def best(self, among=None) -> int:
        """The feasible design (every spec met, theta defined) with the least objective; if none, the
        one with the least total violation, ties broken by the objective."""
        among = np.arange(self.size) if among is None else np.asarray(among)
        v = self.violation()[among]
        value = np.where(np.isfinite(self.objective[among]), self.objective[among], np.inf)
        feasible = (v == 0) & np.isfinite(self.theta_deg[among]) & np.isfinite(value)
        if feasible.any():
            return int(among[feasible][np.argmin(value[feasible])])
        return int(among[np.lexsort((value, v))[0]])

    def ranked(self, among) -> np.ndarray:
        """The feasible designs of ``among`` whose objective is known, least objective first."""
        among = np.asarray(among, dtype=int)
        among = among[self.feasible()[among] & np.isfinite(self.objective[among])]
        return among[np.argsort(self.objective[among], kind="stable")]


def evaluate_into(pool: Pool, space: DesignSpace, points: dict, origin: str, objective=None) -> np.ndarray:
    """Evaluate theta, every required spec, the tie-break quantity and the objective (where
    ``objective``, (N,) bool, asks; default everywhere) of a batch; add it to the pool."""
    points = {name: np.atleast_1d(np.asarray(points[name], dtype=float)) for name in ORDER}
    design = space.design(points)
    theta, _ = usable_theta_deg(design)
    margins, tie_value, value = space.margins(design, objective)
    return pool.add(points, theta, margins, tie_value, origin, objective_values(space, theta, value))


def objective_values(space: DesignSpace, theta_deg: np.ndarray, value: np.ndarray) -> np.ndarray:
    """The objective of a batch from its theta and :meth:`DesignSpace.margins`'s values: theta itself
    for ``neutral``; NaN wherever theta is (an invalid design or a singular K)."""
    return theta_deg if space.objective.name == "neutral" else np.where(np.isfinite(theta_deg), value, np.nan)


# ---------------------------------------------------------------------------------------------
# step (e), 1: the grid

#: How the grid stage orders and stops (:func:`grid_order`): by the objective itself (the first
#: feasible cell is the grid's best), by a lower bound of it (stopped when the best found reaches the
#: next bound), or every cell (no cheap bound).
ORDER_EXACT, ORDER_BOUND, ORDER_ALL = "exact", "bound", "all"
#: The lower bound of workspace_max, theta at neutral, and the neutral sample of the workspace agree to
#: about 1e-9 rad (two eigensolvers, docs/model.md): the bound is taken this much lower (deg).
BOUND_SLACK_DEG = 1e-6
#: ORDER_BOUND first evaluates every design of a coarser grid that fits this share of the budget: the
#: bound (theta at neutral) can be far below the objective, and a good best found early prunes more
#: and keeps the answer good when the budget runs out before the bound closes.
FIRST_PASS_SHARE = 0.25


@dataclass(frozen=True)
class GridSearch:
    """What the grid stage searched and found (plain data in :meth:`record`)."""

    axes: dict                 # coordinate -> (points,) grid values (f: the split fractions)
    cells: int                 # (n, h, s) cells
    designs: int               # cells x splits (distinct designs of the grid)
    usable_cells: int          # cells with a valid design (geometry exists, K regular)
    cells_passing_neutral: int
    clearance_checked: int     # designs whose neutral clearance was computed
    full_evaluations: int
    budget: int
    exhausted: bool            # the budget ran out before the stage's claim held
    best: int | None           # pool index of the grid's best feasible design
    evaluated: np.ndarray      # pool indices of the grid's full evaluations
    seconds: float
    objective: Objective = OBJECTIVES["neutral"]
    order: str = ORDER_EXACT
    objective_evaluations: int = 0   # grid designs whose objective was computed
    cells_evaluated: int = 0         # cells taken in order (the rest were not reached)
    next_bound: float | None = None  # the lower bound of the first cell not taken (ORDER_BOUND)
    about: str = ""                  # what the objective is computed over, in words
    budget_key: str = "optimize.full_evaluations"   # the budget that ran out (or that limits the grid)
    objective_budget: int | None = None              # optimize.objective_evaluations (workspace objectives)
    stride: int = 1                  # ORDER_ALL, ORDER_BOUND's first pass: every stride-th grid point of each axis
    first_pass_cells: int = 0        # ORDER_BOUND: cells of the first pass (the coarser grid)
    closed: bool = False             # ORDER_BOUND: stopped on the bound before the last cell

    def record(self, pool: Pool, settings: Settings) -> dict:
        axes = {}
        for name in settings.coordinates:
            values = self.axes[name]
            axes[name] = {"points": int(values.size), "range": [float(values[0]), float(values[-1])],
                          "step": float(values[1] - values[0]) if values.size > 1 else None}
        return {"axes": axes, "designs": self.designs, "cells": self.cells, "usable_cells": self.usable_cells,
                "cells_passing_neutral": self.cells_passing_neutral, "clearance_checked": self.clearance_checked,
                "full_evaluations": self.full_evaluations, "budget": self.budget,
                "budget_exhausted": self.exhausted, "best": _best_record(pool, self.best), "seconds": self.seconds,
                "order": self.order, "objective_evaluations": self.objective_evaluations,
                "cells_evaluated": self.cells_evaluated, "next_bound_deg": self.next_bound,
                "budget_key": self.budget_key, "objective_budget": self.objective_budget,
                "stride": self.stride, "first_pass_cells": self.first_pass_cells,
                "bound_closed": self.closed}

    def claim(self, specs: bool) -> str:
        """What the grid stage guarantees, in words."""
        steps = ", ".join(f"{'alpha + beta' if name == 's' else name} {values[1] - values[0]:.3g}"
                          + (" m" if name == "h" else " rad" if name == "s" else "")
                          for name, values in self.axes.items() if name != "f" and values.size > 1)
        resolution = f"grid steps {steps}, {self.axes['f'].size} splits per alpha + beta line"
        if self.objective.name == "neutral":
            if not specs:
                return f"least theta of the {self.designs:,} grid designs ({resolution})"
            if self.best is not None:
                return f"best of the {self.designs:,} grid designs meeting every spec ({resolution})"
            if self.exhausted:
                return (f"no grid design met every spec among the {self.full_evaluations:,} of lowest theta "
                        f"evaluated (optimize.full_evaluations; {self.cells_passing_neutral:,} cells passed the "
                        f"neutral-pose checks, {resolution})")
            return f"no design of the {self.designs:,}-design grid meets every spec ({resolution})"
        label = f"{self.objective.short} ({self.objective.label}, {self.about})"
        meeting = " meeting every spec" if specs else ""
        how = {ORDER_EXACT: f"the cells in increasing {self.objective.short}, the first design meeting every spec "
                            f"the best",
               ORDER_BOUND: f"the objective evaluated for {self.objective_evaluations:,} designs, {self._first_pass}then "
                            f"in increasing theta at neutral, a lower bound of it (the neutral pose is a sample), "
                            + ("until the best found was at most the next bound" if self.closed else
                               "wherever it was below the best found, to the last cell"),
               ORDER_ALL: f"every one of the {self.full_evaluations:,} grid designs that pass the neutral-pose and "
                          f"clearance checks evaluated (no cheap bound)"
                          + (f"; the grid taken at every {_ordinal(self.stride)} point of each axis to fit the "
                             f"{self.budget_key} budget of {self._budget_value:,}" if self.stride > 1 else "")}[self.order]
        if self.exhausted:
            stop = (f"the {self.budget_key} budget of {self._budget_value:,} ran out after {self.cells_evaluated:,} "
                    f"of {self.cells_passing_neutral:,} cells, {self._first_pass}then in increasing theta at neutral")
            if self.best is None:
                return f"no grid design{meeting} was found: {stop} ({resolution})"
            return (f"best by the {label} of the {self.full_evaluations:,} grid designs evaluated, not necessarily "
                    f"the grid's best: {stop}" + (f", the next bound {self.next_bound:.4g} deg below the best found"
                                                  if self.next_bound is not None else "") + f" ({resolution})")
        if self.best is None:
            return f"no design of the {self.designs:,}-design grid meets every spec ({resolution})"
        return f"best of the {self.designs:,} grid designs{meeting} by the {label}: {how} ({resolution})"


    @property
    def _budget_value(self) -> int:
        return self.budget if self.budget_key == "optimize.full_evaluations" or self.objective_budget is None \
            else self.objective_budget

    @property
    def _first_pass(self) -> str:
        if not self.first_pass_cells:
            return ""
        where = f"at every {_ordinal(self.stride)} point of each axis" if self.stride > 1 else "at every point"
        return f"first every design of the grid {where} ({self.first_pass_cells:,} cells), "


def _ordinal(k: int) -> str:
    return f"{k}{'th' if 10 <= k % 100 <= 20 else {1: 'st', 2: 'nd', 3: 'rd'}.get(k % 10, 'th')}"


def _best_record(pool: Pool, index: int | None) -> dict | None:
    return None if index is None else {"point": pool.point(index), "theta_deg": finite_or_none(pool.theta_deg[index]),
                                       "objective_deg": finite_or_none(pool.objective[index])}


def grid_axes(settings: Settings, h_held: float) -> dict:
    """The grid of each search coordinate: ``grid_points`` per axis of n, h (held: one value) and s,
    ``grid_splits`` fractions f of each line (0 and 1: its ends)."""
    count = settings.grid_points
    splits = settings.grid_splits
    (n_lo, n_hi), (h_lo, h_hi) = settings.bounds["n"], settings.bounds["h"]
    return {"n": np.linspace(n_lo, n_hi, count),
            "h": np.linspace(h_lo, h_hi, count) if settings.h == "free" else np.array([h_held]),
            "s": np.linspace(*settings.s_bounds, count),
            "f": np.linspace(0.0, 1.0, splits) if splits > 1 else np.array([0.5])}


def _cell_points(axes: dict, settings: Settings) -> dict:
    N, H, S = np.meshgrid(axes["n"], axes["h"], axes["s"], indexing="ij")
    alpha, beta = split_line(S.ravel(), 0.5, settings.bounds)
    return {"n": N.ravel(), "h": H.ravel(), "alpha": alpha, "beta": beta, "s": S.ravel()}


def _split_points(cells: dict, index: np.ndarray, fractions: np.ndarray, settings: Settings) -> dict:
    """Every split of the cells ``index``; a line that touches the bounds in one point has one split."""
    s = cells["s"][index]
    (a_lo, a_hi), (b_lo, b_hi) = settings.bounds["alpha"], settings.bounds["beta"]
    single = np.minimum(a_hi, s - b_lo) <= np.maximum(a_lo, s - b_hi)
    keep = ~single[:, None] | (np.arange(fractions.size) == 0)[None, :]
    rows, columns = np.nonzero(keep)
    alpha, beta = split_line(s[rows], fractions[columns], settings.bounds)
    return {"n": cells["n"][index][rows], "h": cells["h"][index][rows], "alpha": alpha, "beta": beta,
            "cell": index[rows]}


def _take_points(points: dict, index) -> dict:
    return {name: np.asarray(points[name])[index] for name in ORDER}


def grid_order(space: DesignSpace, design: Design, theta: np.ndarray, passing: np.ndarray) -> tuple[str, np.ndarray]:
    """How the grid stage takes the cells of ``design`` (one design per cell, theta (deg) each) and
    each cell's key, computed for the ``passing`` cells: the objective itself where it depends on
    (n, h, alpha + beta) only (theta; weights_p90), a lower bound of it (workspace_max: theta at
    neutral, one of its samples), else theta as the order (workspace_mean)."""
    name = space.objective.name
    if name == "neutral":
        return ORDER_EXACT, theta
    if space.objective.split_free:
        key = np.full(design.size, np.nan)
        index = np.flatnonzero(passing)
        if index.size:
            key[index] = objective_values(space, theta[index], space.measure(name, design.take(index)))
        return ORDER_EXACT, key
    return (ORDER_BOUND if name == "workspace_max" else ORDER_ALL), theta


def coarsened(space: DesignSpace, settings: Settings, axes: dict, cells: dict, order: np.ndarray,
              budget: int) -> tuple[int, np.ndarray, dict]:
    """The least stride k such that the designs of the cells ``order`` at every k-th grid point of
    each axis that pass the neutral clearance check fit ``budget``: (k, (cells,) whether a cell is on
    that coarser grid, its axes)."""
    points = _split_points(cells, order, axes["f"], settings)
    survivors = np.bincount(points["cell"][space.clearance_bound(space.design(points))],
                            minlength=cells["n"].size)
    shape = (axes["n"].size, axes["h"].size, axes["s"].size)
    index = np.unravel_index(np.arange(cells["n"].size), shape)
    for stride in range(1, max(shape) + 1):
        keep = np.logical_and.reduce([i % stride == 0 for i in index])
        if survivors[keep].sum() <= budget:
            break
    return stride, keep, {name: values[::stride] if name != "f" else values for name, values in axes.items()}


def grid_search(space: DesignSpace, settings: Settings, h_held: float, pool: Pool, say) -> GridSearch:
    """Step (e), 1 (module docstring): the grid's best feasible design, if the budget reaches it."""
    clock = time.perf_counter()
    axes = grid_axes(settings, h_held)
    cells = _cell_points(axes, settings)
    design = space.design(cells)
    theta, _ = usable_theta_deg(design)
    usable = np.isfinite(theta)
    passing = usable & space.neutral_bounds(design)
    how, cell_key = grid_order(space, design, theta, passing)
    passing &= np.isfinite(cell_key)
    order = np.flatnonzero(passing)[np.argsort(cell_key[passing], kind="stable")]
    budget = settings.full_evaluations
    # the workspace objectives cost about 100 times theta: a budget of their own
    objective_budget = settings.objective_evaluations if space.objective.workspace else None
    fits = budget if objective_budget is None else min(budget, objective_budget)
    stride, head = 1, 0
    if how == ORDER_ALL:  # no bound to stop on: every design of a grid that fits the budget
        stride, on_grid, axes = coarsened(space, settings, axes, cells, order, fits)
        order, usable = order[on_grid[order]], usable[on_grid]
    elif how == ORDER_BOUND:  # a coarser grid first, whole, then the rest in increasing bound
        stride, on_grid, _ = coarsened(space, settings, axes, cells, order, int(FIRST_PASS_SHARE * fits))
        head = int(np.count_nonzero(on_grid[order]))
        order = np.concatenate([order[on_grid[order]], order[~on_grid[order]]])
    designs = int(usable.size * axes["f"].size)
    what = "theta" if space.objective.name == "neutral" else (
        space.objective.short if how == ORDER_EXACT else "theta at neutral")
    say(f"step (e): grid of {designs:,} designs ({' x '.join(str(axes[k].size) for k in settings.coordinates)}"
        f" over {', '.join(settings.coordinates)}); {order.size:,} of {usable.size:,} cells pass the neutral-pose "
        f"checks; full specs in increasing {what} order")
    evaluated: list[int] = []
    checked, best, position, batch, trimmed, closed = 0, None, 0, FIRST_BATCH, False, False
    objective_evaluations = 0
    def bound_closed() -> bool:
        """Whether no design of the cells from ``position`` on can beat the best found."""
        return (how == ORDER_BOUND and best is not None and head <= position < order.size
                and pool.objective[best] <= cell_key[order[position]] - BOUND_SLACK_DEG)

    def room() -> bool:
        return len(evaluated) < budget and (objective_budget is None or objective_evaluations < objective_budget)

    while position < order.size and room():
        if bound_closed():
            closed = True
            break
        # whole cells, so that every split of a theta is judged together
        take = max(1, batch // axes["f"].size)
        chunk = order[position:min(position + take, head if position < head else order.size)]
        position += chunk.size
        points = _split_points(cells, chunk, axes["f"], settings)
        checked += points["n"].size
        survivors = np.flatnonzero(space.clearance_bound(space.design(points)))
        # only a design whose bound is below the best found can beat it
        want = (np.ones(survivors.size, dtype=bool) if how != ORDER_BOUND or best is None or position <= head
                else cell_key[points["cell"][survivors]] - BOUND_SLACK_DEG < pool.objective[best])
        keep = min(survivors.size, budget - len(evaluated))
        if objective_budget is not None:
            keep = min(keep, int(np.searchsorted(np.cumsum(want), objective_budget - objective_evaluations, "right")))
        trimmed = survivors.size > keep
        survivors, want = survivors[:keep], want[:keep]
        if survivors.size:
            indices = evaluate_into(pool, space, _take_points(points, survivors), "grid", want)
            objective_evaluations += int(want.sum())
            evaluated.extend(indices.tolist())
            ranked = pool.ranked(np.asarray(evaluated) if how != ORDER_EXACT else indices)
            if ranked.size:
                best = int(ranked[0])
                if how == ORDER_EXACT:
                    break
        batch = min(2 * batch, LARGEST_BATCH)
    if not closed and not trimmed and bound_closed():
        closed = True  # the budget and the bound ran out together, every design taken evaluated
    reached = position >= order.size and not trimmed
    exhausted = (best is None and not reached) if how == ORDER_EXACT else not (reached or closed)
    next_bound = float(np.min(cell_key[order[position:]])) if how == ORDER_BOUND and position < order.size else None
    budget_key = ("optimize.objective_evaluations" if objective_budget is not None and (
        objective_evaluations >= objective_budget if exhausted else objective_budget < budget)
        else "optimize.full_evaluations")
    return GridSearch(axes=axes, cells=int(usable.size), designs=designs, usable_cells=int(usable.sum()),
                      cells_passing_neutral=int(order.size), clearance_checked=checked,
                      full_evaluations=len(evaluated), budget=budget, exhausted=exhausted,
                      objective_budget=objective_budget,
                      best=best, evaluated=np.asarray(evaluated, dtype=int), seconds=time.perf_counter() - clock,
                      objective=space.objective, order=how, objective_evaluations=objective_evaluations,
                      cells_evaluated=position, next_bound=next_bound, about=space.about(), budget_key=budget_key,
                      stride=stride, first_pass_cells=head, closed=closed)


@dataclass(frozen=True)
class EvolutionSearch:
    """What ``search: differential_evolution`` searched and found (plain data in :meth:`record`)."""

    population: int
    generations: int
    evaluations: int
    budget: int
    seed: int
    message: str
    best: int | None           # pool index of the best feasible design it evaluated
    seconds: float

    def record(self, pool: Pool, settings: Settings) -> dict:
        return {"population": self.population, "generations": self.generations, "evaluations": self.evaluations,
                "budget": self.budget, "seed": self.seed, "message": self.message,
                "best": _best_record(pool, self.best), "seconds": self.seconds}

    def claim(self, specs: bool) -> str:
        found = "meeting every spec" if specs else ""
        what = (f"best design {found} found" if self.best is not None else "no design meeting every spec found")
        return (f"{what.replace('  ', ' ')} by differential evolution (SciPy, seed {self.seed}, {self.evaluations:,} "
                f"designs in {self.generations} generations of {self.population}, every spec a constraint; a "
                f"stochastic search: no grid guarantee)")


def evolution_search(space: DesignSpace, settings: Settings, h_held: float, pool: Pool, say) -> EvolutionSearch:
    """Step (e), 1 with ``search: differential_evolution``: SciPy's differential evolution over the
    normalised search coordinates, the objective minimised and every spec margin a constraint, each
    generation evaluated as one batch (``vectorized``); every design joins the pool."""
    from scipy.optimize import NonlinearConstraint, differential_evolution  # here: keeps `sspm --help` fast

    clock = time.perf_counter()
    problem = _Problem(space, settings, h_held)
    d = len(problem.coordinates)
    multiplier = 15
    population = multiplier * d
    generations = max(1, settings.full_evaluations // population - 1)
    say(f"step (e): differential evolution over {', '.join(settings.coordinates)}: {population} designs per "
        f"generation, at most {generations} generations (seed {settings.seed})")
    known: dict = {}  # solution vector (bytes) -> pool index: SciPy asks for constraints and theta apart

    def indices(u):
        columns = np.asarray(u, dtype=float).reshape(d, -1).T  # SciPy first probes with one solution (d,)
        keys = [np.ascontiguousarray(column).tobytes() for column in columns]
        new = [k for k, key in enumerate(keys) if key not in known]
        if new:
            points = [problem.point(columns[k]) for k in new]
            added = evaluate_into(pool, space, {name: [p[name] for p in points] for name in ORDER}, "evolution")
            known.update(zip((keys[k] for k in new), added.tolist()))
        return np.array([known[key] for key in keys], dtype=int)

    def objective(u):
        value = pool.objective[indices(u)]
        return np.where(np.isfinite(value), value, INVALID_OBJECTIVE_DEG)

    def margins(u):
        index = indices(u)
        m = (np.stack([pool.margins[name][index] for name in space.spec_names]) if space.spec_names
             else np.zeros((1, index.size)))
        m = np.where(np.isnan(m), NAN_MARGIN, m)
        return m if np.ndim(u) > 1 else m[:, 0]

    with np.errstate(invalid="ignore", divide="ignore"):
        result = differential_evolution(objective, [(0.0, 1.0)] * d, maxiter=generations, popsize=multiplier,
                                        seed=settings.seed, polish=False, vectorized=True, updating="deferred",
                                        tol=0.0, atol=0.0, constraints=[NonlinearConstraint(margins, 0.0, np.inf)])
    evaluated = np.flatnonzero([origin == "evolution" for origin in pool.origin])
    ranked = pool.ranked(evaluated)
    best = int(ranked[0]) if ranked.size else None
    return EvolutionSearch(population=population, generations=int(result.nit), evaluations=int(evaluated.size),
                           budget=settings.full_evaluations, seed=settings.seed, message=str(result.message),
                           best=best, seconds=time.perf_counter() - clock)


# ---------------------------------------------------------------------------------------------
# step (e), 2: local refinement

def epigraph_entries(space: DesignSpace, points: list[dict]) -> list[tuple]:
    """For each point (n, h, alpha, beta), in one batch: ``(G (2,), margins (k,), point, theta_deg,
    margins by name (1,), tie value, objective)``, ``tan(theta) = |G_1| + |G_2|`` (eq. 17 split into its
    two coupled blocks, each a smooth function), NaN where the design is invalid, a margin that cannot be
    computed counting as :data:`NAN_MARGIN`."""
    design = space.design({name: [point[name] for point in points] for name in ORDER})
    theta, result = usable_theta_deg(design)
    coupling, total = result.D.coupling, result.D.diagonal.sum(axis=-1)
    G = np.stack([coupling[:, 0] + coupling[:, 1], coupling[:, 2] + coupling[:, 3]], axis=-1) / total[:, None]
    G = np.where(np.isfinite(theta)[:, None], G, np.nan)
    margins, tie_value, value = space.margins(design)
    value = objective_values(space, theta, value)
    m = np.stack([margins[name] for name in space.spec_names], axis=-1) if space.spec_names \
        else np.zeros((len(points), 0))
    m = np.where(np.isnan(m), NAN_MARGIN, m)
    return [(G[k], m[k], point, float(theta[k]), {name: margins[name][k:k + 1] for name in space.spec_names},
             float(tie_value[k]), float(value[k])) for k, point in enumerate(points)]


#: Two refinements whose points of one round are this close (the largest difference of a normalised
#: coordinate) have reached the same place: the later start stops and the earlier one finishes there.
MERGE_DISTANCE = 1e-4


class _Stopped(Exception):
    """Raised in a minimiser's callback to end that refinement early (:class:`_Stops`)."""


#: A refinement's objective at most this (deg) is zero: theta's own round-off is about 1e-14 deg, and
#: the answers of the exact-zero families (README) are reached to this before any refinement stops.
SETTLED_DEG = 1e-12


def _settles(entry: tuple) -> bool:
    """True where an entry of :func:`epigraph_entries` meets every spec at objective zero
    (:data:`SETTLED_DEG`): nothing can do better (theta >= 0), so every refinement may stop."""
    return bool(np.all(entry[1] >= 0.0) and entry[6] <= SETTLED_DEG)


class _Stops:
    """When refinements end before their minimiser does: every one once a design meets every spec at
    objective zero (:func:`_settles`), and a start whose point of a round lies within
    :data:`MERGE_DISTANCE` of an earlier running start's.  The answer keeps every point visited, so
    stopping never loses a design; it saves the minimiser's steps and the evaluations (SciPy's COBYLA
    is pure Python: each step costs about as much as a round's evaluation)."""

    def __init__(self) -> None:
        self.reason: dict[int, str] = {}
        self.settled: str | None = None

    def check(self, start: int) -> None:
        """Raise :class:`_Stopped` where refinement ``start`` is to end."""
        if self.settled is not None or start in self.reason:
            raise _Stopped(self.settled or self.reason[start])

    def after(self, starts: list[int], u: list, entries: list) -> None:
        """Decide after a round: ``entries`` at the points ``u`` (normalised) of ``starts``."""
        settled = [k for k, entry in zip(starts, entries) if _settles(entry)]
        if settled and self.settled is None:
            self.settled = f"refinement {settled[0] + 1} met every spec at zero"
        for i, k in enumerate(starts):
            for j, uj in zip(starts[:i], u[:i]):
                if j not in self.reason and np.max(np.abs(np.asarray(u[i]) - np.asarray(uj))) <= MERGE_DISTANCE:
                    self.reason[k] = f"joined refinement {j + 1}"
                    break


class _Rounds:
    """The refinements from several starts in lockstep, one batch per round.

    Each start's minimiser runs in its own thread and, for a point it has not seen, waits in its
    callback until every start still running has asked for one (or finished); the round's points
    are then evaluated together (a batch of k designs costs little more than one).  A round holds
    the next new point of every running start, so its make-up, every number and every stop
    (:class:`_Stops`, decided here, under the lock) do not depend on thread timing.
    """

    def __init__(self, space: DesignSpace, running: int, stops: _Stops):
        self.space, self.running, self.stops = space, running, stops
        self.condition = threading.Condition()
        self.pending: dict = {}
        self.done: dict = {}
        self.error: BaseException | None = None

    def ask(self, start: int, point: dict, u) -> tuple:
        with self.condition:
            self.stops.check(start)
            self.pending[start] = (point, u)
            self._maybe_evaluate()
            while start not in self.done and self.error is None:
                self.condition.wait()
            if self.error is not None:
                raise RuntimeError("another refinement failed") from self.error
            return self.done.pop(start)

    def finish(self) -> None:
        with self.condition:
            self.running -= 1
            self._maybe_evaluate()

    def _maybe_evaluate(self) -> None:
        if not self.pending or len(self.pending) < self.running:
            return
        starts = sorted(self.pending)
        try:
            entries = epigraph_entries(self.space, [self.pending[k][0] for k in starts])
        except BaseException as error:  # wake every waiting start: the run cannot go on
            self.error = error
            self.condition.notify_all()
            raise
        self.stops.after(starts, [self.pending[k][1] for k in starts], entries)
        self.pending.clear()
        self.done.update(zip(starts, entries))
        self.condition.notify_all()


class _Problem:
    """theta's epigraph and every spec margin over the search coordinates in normalised form
    ``u in [0, 1]^d`` (n, [h], s, f); every point is kept for the pool.  With ``rounds``, new points
    are evaluated in the lockstep batches of :class:`_Rounds` as start ``start``."""

    def __init__(self, space: DesignSpace, settings: Settings, h_held: float, rounds: _Rounds | None = None,
                 start: int = 0, stops: _Stops | None = None):
        self.space, self.settings, self.h_held = space, settings, h_held
        self.rounds, self.start = rounds, start
        self.stops = stops if stops is not None else _Stops()
        self.coordinates = settings.coordinates
        bounds = dict(settings.bounds, s=settings.s_bounds, f=(0.0, 1.0))
        self.low = np.array([bounds[name][0] for name in self.coordinates])
        self.span = np.array([bounds[name][1] for name in self.coordinates]) - self.low
        self.cache: dict = {}

    def point(self, u) -> dict:
        x = dict(zip(self.coordinates, self.low + np.clip(np.asarray(u, dtype=float), 0.0, 1.0) * self.span))
        alpha, beta = split_line(x["s"], x["f"], self.settings.bounds)
        return {"n": float(x["n"]), "h": float(x.get("h", self.h_held)), "alpha": float(alpha), "beta": float(beta)}

    def u(self, point: dict) -> np.ndarray:
        x = {"n": point["n"], "h": point["h"], "s": point["alpha"] + point["beta"],
             "f": float(line_fraction(point["alpha"], point["beta"], self.settings.bounds))}
        return np.clip((np.array([x[name] for name in self.coordinates]) - self.low) / self.span, 0.0, 1.0)

    def values(self, u):
        """(G (2,), margins (k,)) at ``u`` (:func:`epigraph_entries`)."""
        return self.entry(u)[:2]

    def objective(self, u) -> float:
        """The objective (deg) at ``u``, :data:`INVALID_OBJECTIVE_DEG` where it is undefined."""
        value = self.entry(u)[6]
        return value if math.isfinite(value) else INVALID_OBJECTIVE_DEG

    def entry(self, u) -> tuple:
        key = tuple(np.asarray(u, dtype=float))
        if key not in self.cache:
            point = self.point(u)
            # every point is kept: COBYQA asks for the constraints at the same point many times
            if self.rounds is not None:
                self.cache[key] = self.rounds.ask(self.start, point, key)
            else:
                self.stops.check(self.start)
                self.cache[key] = epigraph_entries(self.space, [point])[0]
                self.stops.after([self.start], [key], [self.cache[key]])
        return self.cache[key]

    def into(self, pool: Pool, origin: str) -> np.ndarray:
        """Every point evaluated so far, added to the pool."""
        if not self.cache:
            return np.empty(0, dtype=int)
        entries = list(self.cache.values())
        points = {name: np.array([e[2][name] for e in entries]) for name in ORDER}
        margins = {name: np.concatenate([e[4][name] for e in entries]) for name in self.space.spec_names}
        return pool.add(points, np.array([e[3] for e in entries]), margins, np.array([e[5] for e in entries]),
                        origin, np.array([e[6] for e in entries]))


def _minimizer_options(method: str, budget: int, rho: float) -> dict:
    """SciPy options of ``method`` (COBYLA or COBYQA): at most ``budget`` evaluations, an initial step
    ``rho`` and a final one :data:`REFINE_TOLERANCE`, in each one's own words."""
    if method == "COBYQA":
        return {"maxfev": budget, "initial_tr_radius": rho, "final_tr_radius": REFINE_TOLERANCE}
    return {"maxiter": budget, "rhobeg": rho, "tol": REFINE_TOLERANCE}


def constrained_minimum(problem: _Problem, start: dict, method: str, rho: float) -> dict:
    """Minimise the objective subject to ``margin >= MARGIN_TARGET`` of every required spec from
    ``start`` (SciPy ``COBYLA`` or ``COBYQA``), with an initial step ``rho`` in normalised coordinates:
    theta on its epigraph ``min t_1 + t_2``, ``t_k >= +-G_k``; any other objective as it is (its
    minimum over samples or draws has no such smooth form)."""
    from scipy.optimize import Bounds, NonlinearConstraint, minimize  # here: keeps `sspm --help` fast

    d = len(problem.coordinates)
    u0 = problem.u(start)
    if problem.space.objective.name != "neutral":
        def margins(u):
            return problem.values(u)[1] - MARGIN_TARGET

        options = _minimizer_options(method, EVALUATIONS_PER_VARIABLE * d, rho)
        with np.errstate(invalid="ignore", divide="ignore"):
            result = minimize(problem.objective, u0, method=method, bounds=Bounds(np.zeros(d), np.ones(d)),
                              constraints=[NonlinearConstraint(margins, 0.0, np.inf)] if problem.space.spec_names
                              else [], options=options)
        return problem.point(np.clip(result.x, 0.0, 1.0))
    G0, _ = problem.values(u0)
    t0 = np.where(np.isfinite(G0), np.abs(G0), 1.0)

    def constraints(z):
        G, m = problem.values(z[:d])
        t = z[d:]
        G = np.where(np.isfinite(G), G, 1e3)  # an invalid design: the epigraph cannot hold
        return np.concatenate([t - G, t + G, m - MARGIN_TARGET])

    options = _minimizer_options(method, EVALUATIONS_PER_VARIABLE * (d + 2), rho)
    with np.errstate(invalid="ignore", divide="ignore"):
        result = minimize(lambda z: z[d] + z[d + 1], np.concatenate([u0, t0]), method=method,
                          bounds=Bounds(np.zeros(d + 2), np.concatenate([np.ones(d), np.full(2, np.inf)])),
                          constraints=[NonlinearConstraint(constraints, 0.0, np.inf)], options=options)
    return problem.point(np.clip(result.x[:d], 0.0, 1.0))


def _cell_key(pool: Pool, index: int, settings: Settings) -> tuple:
    p = pool.point(index)
    return (round(p["n"], 12), round(p["h"], 12), round(p["alpha"] + p["beta"], 12))


def refinement_starts(pool: Pool, settings: Settings, candidates: np.ndarray) -> list[int]:
    """Up to ``refine_starts`` pool indices among ``candidates``: the best feasible designs of
    distinct (n, h, s) cells (half of them, at least one), then the least-violating designs of lower
    objective than the best feasible one (or of any objective when none is feasible)."""
    count = settings.refine_starts
    if count == 0 or candidates.size == 0:
        return []
    feasible = pool.ranked(candidates)
    if feasible.size and pool.objective[feasible[0]] <= ROUND_OFF_DEG:
        return []  # theta >= 0: nothing left to refine
    bound = pool.objective[feasible[0]] if feasible.size else np.inf
    with np.errstate(invalid="ignore"):
        infeasible = candidates[~pool.feasible()[candidates] & (pool.objective[candidates] < bound)]
    infeasible = infeasible[np.lexsort((pool.objective[infeasible], pool.violation()[infeasible]))]
    starts: list[int] = []
    seen: set[tuple] = set()

    def pick(indices, limit):
        for index in indices:
            if len(starts) >= limit:
                return
            key = _cell_key(pool, int(index), settings)
            if key not in seen:
                seen.add(key)
                starts.append(int(index))

    pick(feasible, max(1, count // 2) if infeasible.size else count)
    pick(infeasible, count)
    pick(feasible, count)
    return starts


@dataclass(frozen=True)
class Refinement:
    starts: list               # {"point", "theta_deg", "violation", "result", "result_theta_deg", ...}
    evaluations: int
    seconds: float


def refine(space: DesignSpace, settings: Settings, h_held: float, pool: Pool, starts: list[int], say) -> Refinement:
    """Step (e), 2: the constrained minimiser from each start; every visited point joins the pool."""
    clock = time.perf_counter()
    rho = 0.5 / max(settings.grid_points - 1, 1)
    records, evaluations = [], 0
    # SciPy runs one COBYQA at a time (a global lock), so only COBYLA's starts can share batches
    lockstep = settings.minimizer == "COBYLA" and len(starts) > 1
    what = "theta" if space.objective.name == "neutral" else space.objective.short
    say(f"step (e): {len(starts)} refinement{'s' if len(starts) != 1 else ''} with {settings.minimizer}"
        + (", in lockstep," if lockstep else "") + f" from {what} = "
        + ", ".join(f"{pool.objective[index]:.4g}" for index in starts) + " deg")
    stops = _Stops()
    rounds = _Rounds(space, len(starts), stops) if lockstep else None
    problems = [_Problem(space, settings, h_held, rounds, k, stops) for k in range(len(starts))]
    found: list = [None] * len(starts)
    stopped: list = [None] * len(starts)
    failures: list = []

    def run(k: int) -> None:
        try:
            found[k] = constrained_minimum(problems[k], pool.point(starts[k]), settings.minimizer, rho)
        except _Stopped as stop:
            stopped[k] = str(stop)
        except BaseException as error:
            failures.append(error)
        finally:
            if rounds is not None:
                rounds.finish()

    if lockstep:
        threads = [threading.Thread(target=run, args=(k,), daemon=True) for k in range(len(starts))]
        for thread in threads:
            thread.start()
        for thread in threads:
            while thread.is_alive():  # a timed join keeps Ctrl-C working in the main thread
                thread.join(0.1)
    else:
        for k in range(len(starts)):
            run(k)
    if failures:
        raise failures[0]
    for k, (index, problem) in enumerate(zip(starts, problems), 1):
        begin = pool.point(index)
        visited = problem.into(pool, f"refinement {k}")
        evaluations += visited.size
        if found[k - 1] is not None:
            result = found[k - 1]
            found_index = evaluate_into(pool, space, {name: [result[name]] for name in ORDER}, f"refinement {k}")[0]
        else:  # stopped early: its best point so far
            found_index = pool.best(visited) if visited.size else index
            result = pool.point(found_index)
        best_visited = pool.ranked(visited)
        records.append({"start": begin, "start_theta_deg": finite_or_none(pool.theta_deg[index]),
                        "start_objective_deg": finite_or_none(pool.objective[index]),
                        "start_violation": float(pool.violation()[index]), "result": result,
                        "result_theta_deg": finite_or_none(pool.theta_deg[found_index]),
                        "result_objective_deg": finite_or_none(pool.objective[found_index]),
                        "result_violation": float(pool.violation()[found_index]),
                        "best_visited_theta_deg": finite_or_none(pool.theta_deg[pool.best(visited)]) if visited.size
                        and pool.feasible()[visited].any() else None,
                        "best_visited_objective_deg": finite_or_none(pool.objective[best_visited[0]]) if best_visited.size
                        else None,
                        "evaluations": int(visited.size), "stopped": stopped[k - 1]})
    return Refinement(starts=records, evaluations=evaluations, seconds=time.perf_counter() - clock)


# ---------------------------------------------------------------------------------------------
# steps (a)-(d) and the records of the procedure

@dataclass
class OptimizeRun:
    """Everything ``sspm optimize`` computed (plain data and map results)."""

    config: Config
    settings: Settings
    start: dict
    steps: list
    maps: dict
    final: dict
    specs_ok: bool
    failing: list
    search: dict
    at_bounds: list
    special_family: list
    drawings: dict             # "before", "after": joint points and dimensions of the two designs
    seconds: float
    objective: dict = field(default_factory=dict)  # objective_record


def design_summary(space: DesignSpace, point: dict) -> dict:
    """Parameters, theta, delta and each part's theta of one design (a batch of one)."""
    d = space.design({name: [point[name]] for name in ORDER})
    result = evaluate(d)
    assert result.theta_parts is not None
    params = {"n": float(d.n[0]), "r_a": float(d.r_a[0]), "r_b": float(d.r_b[0]), "alpha": float(d.alpha[0]),
              "beta": float(d.beta[0]), "h": float(d.h[0]), "H": float(d.H[0]), "L": float(d.L[0])}
    return {"params": params, "theta_deg": float(np.degrees(result.theta[0])), "delta": float(result.delta[0]),
            "theta_parts_deg": {part: float(np.degrees(result.theta_parts[0, k])) for k, part in enumerate(PARTS)}}


def mechanism_drawing(space: DesignSpace, point: dict) -> dict:
    """Joint points ``a``, ``b`` (2p, 3) and the dimensions of one design, for its drawing."""
    design = space.design({name: [point[name]] for name in ORDER})
    a, b = joint_points(design)
    return {"a": a[0], "b": b[0]} | {key: float(getattr(design, key)[0])
                                    for key in ("r_a", "r_b", "h", "H", "L", "alpha", "beta")}


def specs_entry(space: DesignSpace, point: dict) -> dict:
    """Every required spec of one design: value, required, margin, ok."""
    design = space.design({name: [point[name]] for name in ORDER})
    evaluation = space.evaluate_specs(design, space.spec_names)
    margins, _, _ = space.margins(design, np.zeros(1, dtype=bool))
    out = {}
    for name, need in space.required.items():
        value = float(space.spec_value(name, design, evaluation)[0])
        margin = float(margins[name][0])
        out[name] = {"value": finite_or_none(value), "required": need, "margin": finite_or_none(margin),
                     "ok": bool(math.isfinite(margin) and margin >= 0)}
    return out


def _step(step: str, title: str, space: DesignSpace, point: dict, **extra) -> dict:
    return {"step": step, "title": title} | design_summary(space, point) | extra


def best_split(values, sense: str, allowed=None) -> int:
    """Index of the best value (largest for "max", least for "min") among ``allowed``; NaN never
    wins; ties go to the split nearest the middle of the line."""
    values = np.asarray(values, dtype=float)
    score = values if sense == "max" else -values
    ok = np.isfinite(score) & (np.ones(values.size, dtype=bool) if allowed is None else allowed)
    if not ok.any():
        return values.size // 2
    top = np.max(score[ok])
    ties = np.flatnonzero(ok & (score == top))
    middle = (values.size - 1) / 2
    return int(ties[np.argmin(np.abs(ties - middle))])


def _with_split(point: dict, alpha, beta) -> dict:
    return {"n": np.full(np.size(alpha), point["n"]), "h": np.full(np.size(alpha), point["h"]),
            "alpha": np.asarray(alpha, dtype=float), "beta": np.asarray(beta, dtype=float)}


def _resplit(pool: Pool, space: DesignSpace, index: int, settings: Settings, origin: str) -> int:
    """The best split of design ``index``'s own alpha + beta line by the tie-break, among the splits
    whose total violation is no larger than its own (theta is the same along the line)."""
    point = pool.point(index)
    alpha, beta = line_splits(point["alpha"] + point["beta"], settings.bounds)
    if alpha.size == 1:
        return index
    indices = np.append(evaluate_into(pool, space, _with_split(point, alpha, beta), origin), index)
    v = pool.violation()[indices]
    allowed = (v <= v[-1] + 1e-12) & np.isfinite(pool.theta_deg[indices])
    return int(indices[best_split(pool.tie_value[indices], OPTIMIZE_TIE_BREAKS[space.tie], allowed)])


class OptimizeError(ConfigError):
    """A run that cannot proceed, phrased as the one line the user sees."""


def _steps_a_b(config: Config, space: DesignSpace, start: dict) -> list[dict]:
    """(a) limb type and weights, (b) the optimisation constraint: both from the config."""
    held = config.held
    return [_step("a", "limb type and joint weights", space, start, limb=config.limb,
                  weights=[None if w is None else float(w) for w in config.damping.weights],
                  effective_weights=config.effective_weights(), free_weights=list(FREE_WEIGHTS[config.limb])),
            _step("b", f"optimisation constraint: option {'a' if held == 'H' else 'b'} ({held} held)", space,
                  start, constraint=config.geometry.constraint, held=held,
                  held_value=float(getattr(config.geometry, held)), mass=config.payload.mass,
                  inertia=list(config.payload.inertia))]


def _step_c(config: Config, space: DesignSpace, settings: Settings, start: dict, maps: dict,
            say) -> tuple[list[dict], dict]:
    """(c) theta over (n, h) at alpha, beta = alpha_beta, h free (2-D map) and h held (1-D map over n),
    each refined; returns the two step records and the two designs by variant."""
    alpha0, beta0 = settings.alpha_beta
    flat_point = start | {"alpha": alpha0, "beta": beta0}
    flat = point_config(config, flat_point)
    ranges = {name: settings.bounds[name] for name in ("n", "h")}
    say(f"step (c): theta over (n, h) at alpha = {alpha0:g}, beta = {beta0:g} rad, "
        f"{settings.resolution} x {settings.resolution} designs")
    maps["n_h"] = coupling_map(flat, ("n", "h"), ranges, settings.resolution)
    maps["n"] = coupling_map(flat, ("n",), {"n": ranges["n"]}, settings.resolution)
    bests = {"free": refine_map(maps["n_h"]), "held": refine_map(maps["n"])}
    if bests["free"] is None or bests["held"] is None:
        raise OptimizeError(f"{config.display_name}: every design of the step (c) map is masked (no valid "
                            f"geometry); widen optimize.bounds.n or optimize.bounds.h")
    theta_at_start = design_summary(space, flat_point)["theta_deg"]
    variants = {"free": flat_point | {"n": bests["free"]["n"], "h": bests["free"]["h"]},
                "held": flat_point | {"n": bests["held"]["n"]}}
    steps = []
    for name, result in (("free", maps["n_h"]), ("held", maps["n"])):
        best = bests[name]
        assert best is not None
        scanned = f"along {result.params[0]}" if len(result.params) == 1 else f"over ({', '.join(result.params)})"
        steps.append(_step(
            f"c:h-{name}", f"theta {scanned} at alpha = {alpha0:g}, beta = {beta0:g} rad, h {name}"
            + (f" at {start['h']:.6g} m" if name == "held" else ""), space, variants[name],
            free=list(result.params), carried=name == settings.h, grid_best=best["grid"],
            refined_theta_deg=best["theta_deg"], theta_at_start_deg=theta_at_start,
            ranges={k: list(ranges[k]) for k in result.params}, resolution=list(result.resolution),
            threshold_deg=settings.threshold, **acceptable_region(result, settings.threshold)))
    return steps, variants


def _step_d(config: Config, space: DesignSpace, settings: Settings, carried: dict, tie_note, start: dict,
            pool: Pool, maps: dict, say) -> tuple[dict, int]:
    """(d) theta over (alpha, beta) at the step (c) design: the line alpha + beta = s*, split by the
    tie-break at :data:`SPLITS` points; returns the step record and the chosen design's pool index.
    A line that meets the bounds in one corner has nothing to split: the record says so."""
    tie = space.tie
    say(f"step (d): theta over (alpha, beta) at n = {carried['n']:.6g}, h = {carried['h']:.6g} m")
    ranges = {name: settings.bounds[name] for name in ("alpha", "beta")}
    maps["alpha_beta"] = result = coupling_map(point_config(config, carried), ("alpha", "beta"), ranges,
                                               settings.resolution)
    best = refine_map(result)
    if best is None or best["line"] is None:
        raise OptimizeError(f"{config.display_name}: every design of the step (d) map is masked; narrow "
                            f"optimize.bounds.alpha and optimize.bounds.beta")
    s_star = best["alpha_plus_beta"]
    alpha, beta = line_splits(s_star, settings.bounds)
    corner = alpha.size == 1
    say(f"step (d): alpha + beta = {s_star:.6g} rad; " + (
        f"the line meets the bounds only at alpha = {alpha[0]:.4g}, beta = {beta[0]:.4g} rad" if corner else
        f"splitting it by {tie} at {alpha.size} points"))
    indices = evaluate_into(pool, space, _with_split(carried, alpha, beta), "d:split")
    chosen = int(indices[best_split(pool.tie_value[indices], OPTIMIZE_TIE_BREAKS[tie])])
    point = pool.point(chosen)
    if not corner:
        choice = f"best {tie.replace('_', ' ')}"
    elif alpha[0] == 0 and beta[0] == 0:
        choice = ("the corner alpha = beta = 0, the line's only point inside the bounds (the two struts of "
                  "each pair share their joints there)")
    else:
        choice = "the line's only point inside the bounds"
    tie_break = {"quantity": tie, "sense": OPTIMIZE_TIE_BREAKS[tie], "note": tie_note, "applied": not corner,
                 "choice": choice,
                 "splits": [{"alpha": float(a), "beta": float(b), "value": finite_or_none(v)}
                            for a, b, v in zip(alpha, beta, pool.tie_value[indices])],
                 "chosen": {"alpha": point["alpha"], "beta": point["beta"], "value": finite_or_none(pool.tie_value[chosen])}}
    step = _step("d", "theta over (alpha, beta): the optimal line alpha + beta = s*, split by the tie-break",
                 space, point, line=best["line"], alpha_plus_beta=s_star, line_theta_deg=best["theta_deg"],
                 tie_break=tie_break, ranges={k: list(v) for k, v in ranges.items()},
                 resolution=list(result.resolution), threshold_deg=settings.threshold,
                 theta_at_start_deg=design_summary(space, carried | {"alpha": start["alpha"],
                                                                     "beta": start["beta"]})["theta_deg"],
                 **acceptable_region(result, settings.threshold))
    return step, chosen


def at_bounds(point: dict, settings: Settings) -> list[str]:
    """The free parameters of ``point`` that lie on a bound of ``optimize.bounds``, in words."""
    out = []
    for name in settings.free:
        low, high = settings.bounds[name]
        tolerance = 1e-9 * (high - low)
        for value, side in ((low, "lower"), (high, "upper")):
            if abs(point[name] - value) <= tolerance:
                out.append(f"{name} = {value:.6g} ({side} bound)")
    return out


#: Feasible designs, least objective first, checked alone before one is the answer.
VERIFY_CANDIDATES = 8


def _meets_alone(pool: Pool, space: DesignSpace, index: int) -> bool:
    """Whether the design meets every spec when evaluated alone, as its optimised config will be."""
    return all(entry["ok"] for entry in specs_entry(space, pool.point(index)).values())


def verified_best(pool: Pool, space: DesignSpace, among: np.ndarray) -> int:
    """:meth:`Pool.best` among ``among``, checked alone: a design evaluated in a batch can differ from
    its evaluation alone in the last digit (sums over workspace samples), so a margin of +1e-17 in the
    batch may be -1e-17 in the optimised config; the next feasible design is taken then."""
    for index in pool.ranked(among)[:VERIFY_CANDIDATES]:
        if _meets_alone(pool, space, int(index)):
            return int(index)
    return pool.best(among)


def special_family(space: DesignSpace, point: dict) -> list[dict]:
    """The exact-zero families (:mod:`sspm_cli.model.families`) the design at ``point`` belongs to, with
    their residuals and what they mean."""
    design = space.design({name: [point[name]] for name in ORDER})
    result = evaluate(design, parts=False)
    residuals = family_residuals(result.K_unit, result.B, design.L)
    return [{"family": name, "residual": float(residuals[name][0]), "note": FAMILIES[name]}
            for name in FAMILIES if residuals[name][0] < FAMILY_TOLERANCE]


def _inside(pool: Pool, settings: Settings, h_held: float) -> np.ndarray:
    """Pool indices of the designs inside the search space (bounds, and h held where it is)."""
    ok = np.ones(pool.size, dtype=bool)
    for name in ("n", "alpha", "beta") + (("h",) if settings.h == "free" else ()):
        low, high = settings.bounds[name]
        slack = 1e-12 * (high - low)
        ok &= (pool.points[name] >= low - slack) & (pool.points[name] <= high + slack)
    if settings.h != "free":
        ok &= pool.points["h"] == h_held
    return np.flatnonzero(ok)


def guarantee(stage, settings: Settings, refinement: Refinement, evaluated: int, specs: bool,
              objective: Objective = OBJECTIVES["neutral"]) -> str:
    """One sentence of what the answer is guaranteed to be: the global stage's own claim, the
    refinement, and that the answer is the best design of the run by the objective."""
    neutral = objective.name == "neutral"
    if refinement.starts:
        refined = (f", then refined locally with {settings.minimizer} from {len(refinement.starts)} start"
                   f"{'s' if len(refinement.starts) != 1 else ''} (every spec a constraint)")
    elif stage.best is not None and settings.refine_starts:
        refined = f"; {'theta' if neutral else objective.short} is zero up to round-off, so no refinement"
    else:
        refined = ""
    by = "" if neutral else f" by the {objective.short}"
    return f"{stage.claim(specs)}{refined}; never worse{by} than any of the {evaluated:,} designs evaluated in the run"


def objective_record(space: DesignSpace, start: dict, final: dict) -> dict:
    """The objective minimised and its value at the answer, and every objective this config can
    compute at the start and at the answer (each design alone)."""
    measures = {}
    for name in space.measurable():
        values = [float(space.measure(name, space.design({key: [point[key]] for key in ORDER}))[0])
                  for point in (start, final)]
        measures[name] = {"label": OBJECTIVES[name].label, "start_deg": finite_or_none(values[0]),
                          "final_deg": finite_or_none(values[1])}
    name = space.objective.name
    return {"name": name, "label": space.objective.label, "about": space.about(),
            "value_deg": measures[name]["final_deg"], "measures": measures}


def run_optimize(config: Config, progress: Callable[[str], None] | None = None) -> OptimizeRun:
    """Steps (a)-(e) of section 5.2 on ``config``, step (e) as the grid search and refinement of the
    module docstring."""
    say = progress or (lambda text: None)
    clock = time.perf_counter()
    settings = resolve_settings(config)
    tie, tie_note = tie_break_name(config, settings)
    space = DesignSpace.from_config(config, tie)
    start = start_point(config)
    h_held = start["h"]
    maps: dict = {}
    pool = Pool()
    steps = _steps_a_b(config, space, start)
    c_steps, variants = _step_c(config, space, settings, start, maps, say)
    steps += c_steps
    carried = variants[settings.h]
    d_step, chosen = _step_d(config, space, settings, carried, tie_note, start, pool, maps, say)
    steps.append(d_step)
    d_point = pool.point(chosen)
    d_specs = specs_entry(space, d_point)
    d_failing = [name for name, entry in d_specs.items() if not entry["ok"]]
    steps.append(_step("e", "step (e) specifications at the step (d) design", space, d_point, specs=d_specs,
                       failing=d_failing))
    say("step (e): " + (f"the step (d) design fails {', '.join(d_failing)}" if d_failing else
                        "the step (d) design meets every spec") + "; global search over the bounds")
    # the procedure's own designs are candidates too (those inside the search space)
    evaluate_into(pool, space, {name: [start[name]] for name in ORDER}, "start")
    evaluate_into(pool, space, {name: [variants[settings.h][name]] for name in ORDER}, "c")
    procedure = pool.best(_inside(pool, settings, h_held))

    stage = (grid_search if settings.search == "grid" else evolution_search)(space, settings, h_held, pool, say)
    inside = _inside(pool, settings, h_held)
    refinement = refine(space, settings, h_held, pool, refinement_starts(pool, settings, inside), say)
    inside = _inside(pool, settings, h_held)
    best = verified_best(pool, space, inside)
    refined = pool.best(np.flatnonzero([o.startswith("refinement") for o in pool.origin]))  \
        if refinement.starts else None
    if space.objective.split_free:
        final_index = _resplit(pool, space, best, settings, "final split")
        if final_index != best and not _meets_alone(pool, space, final_index):
            final_index = best
    else:
        # the objective changes along the answer's own alpha + beta line: every split of it is a candidate
        point = pool.point(best)
        evaluate_into(pool, space, _with_split(point, *line_splits(point["alpha"] + point["beta"], settings.bounds)),
                      "final split")
        final_index = best = verified_best(pool, space, _inside(pool, settings, h_held))
    final = pool.point(final_index)
    specs = specs_entry(space, final)
    failing = [name for name, entry in specs.items() if not entry["ok"]]
    bounds_hit = at_bounds(final, settings)
    families = special_family(space, final)

    def best_of(index):
        return None if index is None else {"point": pool.point(index), "theta_deg": finite_or_none(pool.theta_deg[index]),
                                           "objective_deg": finite_or_none(pool.objective[index]),
                                           "violation": float(pool.violation()[index]), "origin": pool.origin[index]}

    search = {"method": settings.search, "coordinates": list(settings.coordinates),
              ("grid" if settings.search == "grid" else "evolution"): stage.record(pool, settings),
              "refinement": {"minimizer": settings.minimizer, "starts": refinement.starts,
                             "evaluations": refinement.evaluations, "seconds": refinement.seconds},
              "best": {"procedure": best_of(procedure), "global": best_of(stage.best), "refinement": best_of(refined),
                       "final": best_of(final_index)},
              "designs_evaluated": pool.size,
              "objective": space.objective.name,
              "guarantee": guarantee(stage, settings, refinement, pool.size, bool(space.required), space.objective)}
    objective = objective_record(space, start, final)
    title = ("the answer: the best design evaluated in the run, split by the tie-break" if space.objective.split_free
             else f"the answer: the best design evaluated in the run by the {space.objective.label}")
    steps.append(_step("e:final", title, space, final, specs=specs, failing=failing, at_bounds=bounds_hit,
                       guarantee=search["guarantee"], origin=pool.origin[best], special_family=families,
                       objective=objective["name"], objective_deg=objective["value_deg"]))
    say(f"step (e): {search['guarantee']}")
    return OptimizeRun(config=config, settings=settings, start=start, steps=steps, maps=maps, final=final,
                       specs_ok=not failing, failing=failing, search=search, at_bounds=bounds_hit,
                       special_family=families, objective=objective,
                       drawings={"before": mechanism_drawing(space, start), "after": mechanism_drawing(space, final)},
                       seconds=time.perf_counter() - clock)

