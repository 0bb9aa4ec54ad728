"""The config resolved once for the search (:class:`DesignSpace`): the fixed part of every design, the
motion limits, the required specs, the tie-break quantity and the objective; and the evaluation of a
batch of designs at (n, h, alpha, beta) into theta, every spec margin, the tie value and the
objective (:class:`Evaluated`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...config.schema import Config
from ...model.design import Design, make_design
from ...model.epigraph import usable_theta_deg
from ...model.objectives import NEUTRAL, OBJECTIVES, Objective, ObjectiveInputs, workspace_sample_count
from ...model.specs import AT_LEAST, QUANTITY, WorkspaceSamples, evaluate_specs, strut_distances
from ...model.workspace import MotionLimits
from ..objective import WeightDraws, weight_draws
from .settings import ORDER, Settings

#: A spec margin that cannot be computed (no geometry, neutral pose outside the stroke) counts as this.
NAN_MARGIN = -10.0
#: A necessary condition prunes a grid design only when it fails by more than this (round-off).
PRUNE_TOLERANCE = 1e-9
#: Designs x strut pairs evaluated together by the full specs (their workspace samples times strut
#: pairs set the memory, about 2 MB per design at 6 struts): 6 struts (15 pairs) 34 designs, 64 struts one.
SPEC_PAIR_BUDGET = 512


def spec_chunk(struts: int) -> int:
    """Designs per chunk of a full spec evaluation (:data:`SPEC_PAIR_BUDGET`)."""
    return max(1, SPEC_PAIR_BUDGET // (struts * (struts - 1) // 2))

#: The pseudo-spec of an absolute stroke ``[min, max]``: the neutral strut length must lie inside it.
NEUTRAL_IN_STROKE = "neutral_in_stroke"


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
class Evaluated:
    """A batch of designs evaluated for the search: their points ({n, h, alpha, beta: (M,)}), theta
    (deg, NaN where undefined), every required spec's relative margin (NaN where it cannot be
    computed), the tie-break quantity and the objective (deg; NaN where not computed)."""

    points: dict
    theta_deg: np.ndarray
    margins: dict
    tie_value: np.ndarray
    objective: np.ndarray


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
    objective: Objective = NEUTRAL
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

    def evaluate(self, points: dict, objective=None) -> Evaluated:
        """theta, every required spec, the tie-break quantity and the objective (where ``objective``,
        (M,) bool, asks; default everywhere) of the designs at ``points``."""
        points = {name: np.atleast_1d(np.asarray(points[name], dtype=float)) for name in ORDER}
        design = self.design(points)
        theta, _ = usable_theta_deg(design)
        margins, tie_value, value = self.margins(design, objective)
        return Evaluated(points, theta, margins, tie_value, objective_values(self, theta, value))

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
        (theta comes from the neutral evaluation, :meth:`evaluate`)."""
        out = np.full(design.size, np.nan)
        if self.objective is NEUTRAL or not want.any():
            return out
        if self.objective.from_specs is not None and "coupling_over_workspace" in self.required:
            # the spec already took theta at every sample of every design of the batch
            return np.where(want, self.objective.from_specs(evaluation), np.nan)
        index = np.flatnonzero(want)
        part = design if index.size == design.size else design.take(index)
        samples = evaluation.samples
        if samples is not None and index.size != design.size:
            samples = WorkspaceSamples(pose=samples.pose[:, index], weight=samples.weight[:, index])
        out[index] = self.measure(self.objective.name, part, samples)
        return out

    def measure(self, name: str, design: Design, samples: WorkspaceSamples | None = None) -> np.ndarray:
        """The objective ``name`` (deg) of a batch (:data:`sspm_cli.model.objectives.OBJECTIVES`); a
        workspace objective over ``samples`` (computed when None)."""
        objective = OBJECTIVES[name]
        inputs = ObjectiveInputs(limits=self.limits(design) if objective.workspace else None, samples=samples,
                                 weights=None if self.draws is None else self.draws.weights)
        return objective.measure(design, inputs)

    def measurable(self) -> list[str]:
        """The objectives this config can compute: those whose needs (``limits.stroke``,
        ``tolerance.weights``) it gives."""
        given = {"limits.stroke": self.stroke is not None, "tolerance.weights": self.draws is not None}
        return [name for name, objective in OBJECTIVES.items() if objective.needs is None or given[objective.needs]]

    def about(self) -> str:
        """What the objective is computed over, in words."""
        if self.objective.workspace:
            return f"{workspace_sample_count(self.p)} per design"
        if self.draws is not None and self.objective.needs == "tolerance.weights":
            return self.draws.describe()
        return ""

    def _in_stroke(self, design: Design) -> np.ndarray:
        assert isinstance(self.stroke, list)  # only called for an absolute stroke [min, max]
        low, high = float(self.stroke[0]), float(self.stroke[1])
        with np.errstate(invalid="ignore"):
            return np.minimum(design.L - low, high - design.L) / (high - low)

    def spec_value(self, name: str, design: Design, evaluation) -> np.ndarray:
        return design.L if name == NEUTRAL_IN_STROKE else evaluation.values[name]

    def neutral_margins(self, design: Design) -> dict:
        """name -> (M,) an upper bound of each split-independent spec's margin, from the neutral pose
        alone: the neutral-pose specs themselves, sigma_min at neutral against the singularity margin
        (the margin is a minimum over poses that include neutral), the neutral pose inside the stroke.
        These depend on (n, h, alpha + beta) only (K and J^T J do, by the alpha + beta theorem)."""
        neutral = evaluate_specs(design, None, characteristic_length=self.characteristic_length)
        out = {}
        with np.errstate(divide="ignore", invalid="ignore"):
            for name, required in self.required.items():
                if name == NEUTRAL_IN_STROKE:
                    out[name] = self._in_stroke(design)
                elif name == "singularity_margin":
                    out[name] = 1.0 / neutral.values["accuracy"] / required - 1.0
                elif not QUANTITY[name].needs:
                    value = neutral.values[name]
                    out[name] = value / required - 1.0 if QUANTITY[name].sense == AT_LEAST else 1.0 - value / required
        return out

    def neutral_bounds(self, design: Design) -> np.ndarray:
        """(M,) True where no necessary condition of split-independent specs fails
        (:meth:`neutral_margins`) and, where a spec needs the workspace, the neutral pose is inside it."""
        ok = np.ones(design.size, dtype=bool)
        for margin in self.neutral_margins(design).values():
            with np.errstate(invalid="ignore"):
                ok &= margin >= -PRUNE_TOLERANCE
        if self._needs(self.spec_names):
            limits = self.limits(design)
            assert limits is not None  # a spec needs limits only when a stroke is given
            with np.errstate(invalid="ignore"):
                ok &= design.exists & (limits.stroke_min < design.L) & (design.L < limits.stroke_max)
        return ok

    def clearance_margin(self, design: Design) -> np.ndarray | None:
        """(M,) the neutral strut clearance's margin against the clearance spec, an upper bound of its
        margin over the workspace (None when the spec is not required)."""
        if "strut_clearance" not in self.required or self.strut_diameter is None:
            return None
        distance = strut_distances(design, np.zeros(3), np.eye(3)).min(axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            return (distance - self.strut_diameter) / self.required["strut_clearance"] - 1.0

    def clearance_bound(self, design: Design) -> np.ndarray:
        """(M,) True where the neutral strut clearance (an upper bound of the clearance over the
        workspace) does not rule out the clearance spec."""
        margin = self.clearance_margin(design)
        if margin is None:
            return np.ones(design.size, dtype=bool)
        with np.errstate(invalid="ignore"):
            return margin >= -PRUNE_TOLERANCE



def violation(margins: dict, names=None) -> np.ndarray:
    """Total violation: the sum of ``max(0, -margin)`` over ``names`` (default all), a margin that
    cannot be computed counting as :data:`NAN_MARGIN`."""
    names = list(margins) if names is None else list(names)
    total = np.zeros(np.shape(next(iter(margins.values())))) if margins else np.zeros(1)
    for name in names:
        m = np.where(np.isnan(margins[name]), NAN_MARGIN, margins[name])
        total = total + np.maximum(0.0, -m)
    return total



def objective_values(space: DesignSpace, theta_deg: np.ndarray, value: np.ndarray) -> np.ndarray:
    """The objective of a batch from its theta and :meth:`DesignSpace.margins`'s values: theta itself
    for ``neutral``; NaN wherever theta is (an invalid design or a singular K)."""
    return theta_deg if space.objective is NEUTRAL else np.where(np.isfinite(theta_deg), value, np.nan)

