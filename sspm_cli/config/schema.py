"""The config schema: the pydantic models of a design config and its JSON Schema.

Imports pydantic, :mod:`sspm_cli.model` (design and limb rules) and the config modules below it
(:mod:`.overrides`, :mod:`.validation`) only.
"""

from __future__ import annotations

import math
import typing
from collections.abc import Mapping
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, create_model, field_validator, model_validator

from ..model.design import FIXED_H, FIXED_L, horizontal_chord_sq
from ..model.specs import AT_LEAST, QUANTITY, SPEC_QUANTITIES, TIE_BREAKS
from ..model.limbs import LIMB_TYPES, LIMBS, effective_weights, free_from_weights, null_weights_rule, tie_violation
from ..model.objectives import OBJECTIVES
from .overrides import apply_overrides, override_items
from .text import shorten, shown
from .frozen import FrozenModel
from .validation import KeyedError, validate_model
from .arguments import check_search_range

#: Every section: unknown keys refused, no type coercion, and frozen (a validated config is never changed in
#: place: ``cfg.struts = 7`` raises; :meth:`Config.replace` gives a changed, validated copy).
_FIELD = ConfigDict(extra="forbid", strict=True, frozen=True)
FiniteFloat = Field(allow_inf_nan=False)

# Bounds no real machine reaches, so that every result stays finite and memory stays bounded
# (docs/input-rules.md, "Bounds").  The model's matrices mix lengths, masses and inertias: their conditioning
# depends on dimensionless ratios, so those are bounded too.
#: At most this many struts (2p <= 64): a study's memory grows with the square of the strut count.
MAX_STRUTS = 64
#: Lengths (r_a, r_b, H, L at least MIN_LENGTH; |h| at most MAX_LENGTH), m.
MIN_LENGTH, MAX_LENGTH = 1e-6, 1e4
#: Payload mass, kg.
MIN_MASS, MAX_MASS = 1e-6, 1e9
#: Axial leg stiffness, N/m.
MIN_STIFFNESS, MAX_STIFFNESS = 1.0, 1e15
#: Each joint weight that is not 0, N m s/rad.
MIN_WEIGHT, MAX_WEIGHT = 1e-12, 1e12
#: A weight that is not 0 is at least this fraction of the largest (give 0 for none).
MIN_WEIGHT_FRACTION = 1e-9
#: r_a / r_b, H / r_b, L / r_b and |h| / r_b at most this, r_a / r_b, H / r_b and L / r_b at least its inverse.
MAX_LENGTH_RATIO = 1e3
#: Each principal moment over m r_b^2 (a radius of gyration over r_b, squared) within [1/this, this].
MAX_INERTIA_RATIO = 1e12
#: sin(pi/p - alpha - beta) at least this: nearer, K is numerically singular (struts in vertical planes).
MIN_PLANAR_SINE = 1e-6


class Geometry(BaseModel):
    model_config = _FIELD
    r_b: float = Field(ge=MIN_LENGTH, le=MAX_LENGTH, allow_inf_nan=False, description="lower joint circle radius, m")
    r_a: float | None = Field(None, ge=MIN_LENGTH, le=MAX_LENGTH, allow_inf_nan=False, description="upper joint circle radius, m")
    n: float | None = Field(None, gt=0, le=MAX_LENGTH_RATIO, allow_inf_nan=False, description="radius ratio r_a / r_b")
    alpha: float = Field(ge=0, allow_inf_nan=False, description="half central angle of the upper joint pairs, rad")
    beta: float = Field(ge=0, allow_inf_nan=False, description="half central angle of the lower joint pairs, rad")
    h: float = Field(ge=-MAX_LENGTH, le=MAX_LENGTH, allow_inf_nan=False,
                     description="payload COG height above the upper joint plane, m")
    constraint: Literal["fixed_H", "fixed_L"] = Field(description="fixed_H (option a) or fixed_L (option b)")
    L: float | None = Field(None, ge=MIN_LENGTH, le=MAX_LENGTH, allow_inf_nan=False, description="strut length, m (fixed_L)")
    H: float | None = Field(None, ge=MIN_LENGTH, le=MAX_LENGTH, allow_inf_nan=False, description="joint-plane height, m (fixed_H)")

    @property
    def held(self) -> Literal["H", "L"]:
        """The length the constraint holds: ``"H"`` for fixed_H, ``"L"`` for fixed_L."""
        return "H" if self.constraint == FIXED_H else "L"

    @model_validator(mode="after")
    def _alternatives(self):
        if (self.r_a is None) == (self.n is None):
            raise KeyedError("geometry.r_a", "give exactly one of r_a or n (= r_a / r_b)"
                            + (", not both" if self.r_a is not None else ""))
        held = self.held
        other = "L" if held == "H" else "H"
        if getattr(self, held) is None:
            raise KeyedError(f"geometry.{held}", f"constraint {self.constraint} needs {held}")
        if getattr(self, other) is not None:
            raise KeyedError(f"geometry.{other}", f"constraint {self.constraint} holds {held}; remove {other} "
                            f"or set constraint: {'fixed_' + other}")
        return self

    @property
    def radius_a(self) -> float:
        return self.r_a if self.r_a is not None else self.n * self.r_b


class Payload(BaseModel):
    model_config = _FIELD
    mass: float = Field(ge=MIN_MASS, le=MAX_MASS, allow_inf_nan=False, description="payload mass, kg")
    inertia: list[float] = Field(min_length=3, max_length=3, description="Ixx, Iyy, Izz about the COG, kg m^2")

    @field_validator("inertia")
    @classmethod
    def _rigid_body(cls, value):
        if not all(math.isfinite(v) and v > 0 for v in value):
            raise ValueError("each moment of inertia must be a finite number > 0")
        ixx, iyy, izz = value
        if ixx + iyy < izz or iyy + izz < ixx or izz + ixx < iyy:
            raise ValueError("principal moments of a rigid body obey the triangle inequality "
                             "(Ixx + Iyy >= Izz and cyclic)")
        return value


class Damping(BaseModel):
    model_config = _FIELD
    weights: list[float | None] = Field(
        min_length=5, max_length=5, description="w1..w5, N m s/rad: lower U axis 1, lower U axis 2, upper U axis 1, upper U axis 2, "
                    "strut spin (SPS: w5 may be null, the series value)")

    @field_validator("weights")
    @classmethod
    def _finite(cls, value):
        for i, v in enumerate(value):
            if v is not None and not (math.isfinite(v) and (v == 0 or MIN_WEIGHT <= v <= MAX_WEIGHT)):
                raise ValueError(f"w{i + 1} must be 0 or a number from {MIN_WEIGHT:g} to {MAX_WEIGHT:g}, "
                                 f"got {shorten(v, 30)}")
        largest = max((v for v in value if v is not None), default=0.0)
        for i, v in enumerate(value):
            if v and v < MIN_WEIGHT_FRACTION * largest:
                raise ValueError(f"w{i + 1} = {v:g} is less than {MIN_WEIGHT_FRACTION:g} of the largest weight "
                                 f"{largest:g}, too small a ratio to compute with: give 0 for no damping there")
        return value


class Legs(BaseModel):
    model_config = _FIELD
    stiffness: float | None = Field(None, ge=MIN_STIFFNESS, le=MAX_STIFFNESS, allow_inf_nan=False,
                                    description="axial leg stiffness k, N/m")


class Perturbation(BaseModel):
    """One random build or payload tolerance: uniform on +-amount, or normal with a standard deviation."""
    model_config = _FIELD
    uniform: float | None = Field(None, gt=0, allow_inf_nan=False,
                                  description="half-width a: the value is uniform on nominal +- a")
    normal: float | None = Field(None, gt=0, allow_inf_nan=False,
                                 description="standard deviation of a normal perturbation")
    relative: bool = Field(False, description="the amount is a fraction of the nominal value (r_a, r_b, H, L, "
                                              "mass, inertia only)")

    @model_validator(mode="after")
    def _one_distribution(self):
        if (self.uniform is None) == (self.normal is None):
            raise ValueError("give exactly one of uniform: AMOUNT (+- AMOUNT) or normal: SIGMA, for example "
                             "{uniform: 0.002}" + (", not both" if self.uniform is not None else ""))
        return self

    @property
    def distribution(self) -> str:
        return "uniform" if self.uniform is not None else "normal"

    @property
    def amount(self) -> float:
        return self.uniform if self.uniform is not None else self.normal


#: Tolerance keys that are angles or offsets and may be 0 at the nominal, so only absolute amounts make sense.
ABSOLUTE_ONLY_TOLERANCES = ("alpha", "beta", "h")


#: How ``tolerance.weights`` (and ``sspm tolerance --weights``) draws each free joint weight, and the
#: default range of each distribution, N m s/rad.
WEIGHT_DISTRIBUTIONS = {"uniform": (0.0, 1.0), "loguniform": (0.01, 1.0)}


class WeightTolerance(BaseModel):
    """How unknown the joint weights are: each free weight independently uniform or log-uniform on a
    range (the paper's Fig. 9: uniform on [0, 1]); the draws replace ``damping.weights``."""
    model_config = _FIELD
    distribution: Literal[tuple(WEIGHT_DISTRIBUTIONS)] = Field(
        "uniform", description="uniform or loguniform on range")
    range: list[float] | None = Field(None, description="[lo, hi], N m s/rad, 0 <= lo < hi (loguniform: lo > 0); "
                                                        "default [0, 1] (uniform), [0.01, 1] (loguniform)")

    @model_validator(mode="after")
    def _range(self):
        if self.range is None:
            return self
        value = self.range
        if len(value) != 2 or not all(math.isfinite(v) for v in value) or not 0 <= value[0] < value[1]:
            raise KeyedError("tolerance.weights.range", f"give [lo, hi] weights with 0 <= lo < hi, for example "
                            f"[0, 1], got {shorten(value, 40)}")
        if self.distribution == "loguniform" and value[0] <= 0:
            raise KeyedError("tolerance.weights.range", f"a loguniform range needs lo > 0, for example [0.01, 1], "
                            f"got {shorten(value, 40)}")
        return self

    @property
    def bounds(self) -> tuple[float, float]:
        """(lo, hi): the range given, or the distribution's default."""
        low, high = self.range if self.range is not None else WEIGHT_DISTRIBUTIONS[self.distribution]
        return float(low), float(high)


class Tolerance(BaseModel):
    """Random perturbations of a design for ``sspm tolerance`` (absolute amounts in m, rad, kg, kg m^2)
    and how unknown its joint weights are."""
    model_config = _FIELD
    weights: WeightTolerance | None = Field(None, description="the joint weights' distribution (sspm tolerance "
                                                              "and optimize.objective: weights_p90)")
    r_a: Perturbation | None = Field(None, description="upper joint circle radius, m")
    r_b: Perturbation | None = Field(None, description="lower joint circle radius, m")
    alpha: Perturbation | None = Field(None, description="half central angle of the upper joint pairs, rad")
    beta: Perturbation | None = Field(None, description="half central angle of the lower joint pairs, rad")
    h: Perturbation | None = Field(None, description="payload COG height above the upper joint plane, m")
    H: Perturbation | None = Field(None, description="joint-plane height, m (fixed_H designs)")
    L: Perturbation | None = Field(None, description="strut length, m (fixed_L designs)")
    mass: Perturbation | None = Field(None, description="payload mass, kg")
    inertia: Perturbation | None = Field(None, description="each of Ixx, Iyy, Izz independently, kg m^2")

    @model_validator(mode="after")
    def _relative_only_for_positive_quantities(self):
        for key in ABSOLUTE_ONLY_TOLERANCES:
            if getattr(self, key) is not None and getattr(self, key).relative:
                raise KeyedError(f"tolerance.{key}.relative", f"{key} may be 0 at the nominal, so a relative "
                                f"amount means nothing: remove relative and give the amount in "
                                f"{'m' if key == 'h' else 'rad'}")
        return self

    def items(self) -> list[tuple[str, Perturbation]]:
        """The perturbations of design parameters that are given, in the order of the fields."""
        return [(key, getattr(self, key)) for key in type(self).model_fields
                if key != "weights" and getattr(self, key) is not None]


class Limits(BaseModel):
    """What the hardware allows (step (e)): strut stroke, joint deflection, strut size."""
    model_config = _FIELD
    stroke: list[float] | float | None = Field(
        None, description="strut length range [min, max], m, or one number s: L +- s about the neutral length L")
    joint_angle: float | None = Field(None, gt=0, lt=math.pi / 2, allow_inf_nan=False,
                                      description="max deflection of any U/S joint from its neutral direction, "
                                                  "rad, < pi/2 (absent: joints unlimited)")
    strut_diameter: float | None = Field(None, gt=0, allow_inf_nan=False, description="strut diameter, m, for "
                                                                                      "interference")
    characteristic_length: float | None = Field(None, ge=1e-6, le=1e6, allow_inf_nan=False,  # 1e-300: no eigenvalues
                                                description="L_c of the homogenised Jacobian, m, 1e-6 to 1e6 (default r_a)")

    @field_validator("stroke", mode="before")
    @classmethod
    def _stroke(cls, value):
        def number(v):
            try:
                return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            except OverflowError:  # an integer beyond any float
                return False
        if value is None:
            return value
        if isinstance(value, list):
            if len(value) != 2 or not all(number(v) for v in value) or not 0 < value[0] < value[1]:
                raise ValueError(f"give [min, max] strut lengths in m with 0 < min < max, got {shown(value)}")
            return [float(v) for v in value]
        if not number(value) or value <= 0:
            raise ValueError(f"give [min, max] strut lengths in m, or one number s > 0 for L +- s, got {shown(value)}")
        return float(value)

    def stroke_range(self, neutral_length: float) -> tuple[float, float] | None:
        """``(min, max)`` strut lengths, m, for a design whose neutral strut length is ``neutral_length``."""
        if self.stroke is None:
            return None
        if isinstance(self.stroke, list):
            return self.stroke[0], self.stroke[1]
        return neutral_length - self.stroke, neutral_length + self.stroke


def _spec_fields(group: str | None = None) -> dict[str, Any]:
    """The config fields of the required quantities (:data:`~sspm_cli.model.specs.SPEC_QUANTITIES`), in the
    table's order: those inside ``group`` (``"excursions"``), or (``None``) those at the top of ``specs``
    with each group's name, as ``None``, where its first quantity stands."""
    out: dict[str, Any] = {}
    for quantity in SPEC_QUANTITIES:
        head, _, key = quantity.name.rpartition(".")
        if group is None and head:
            out.setdefault(head, None)
        elif head == (group or ""):
            out[key] = (float | None, Field(None, allow_inf_nan=False, description=quantity.description,
                                            **quantity.bounds))
    return out


#: The ``specs.excursions`` section: single-axis reach from neutral, one field per axis.
ExcursionSpecs = create_model(
    "ExcursionSpecs", __config__=_FIELD, __module__=__name__, __doc__="Single-axis reach from neutral a design "
    "must achieve, m (x, y, z) and rad (rx, ry, rz).", **_spec_fields("excursions"))


class SpecsSection(BaseModel):
    """What the ``specs`` section knows beyond its fields: the limits each spec needs, and the specs given."""
    model_config = _FIELD

    #: The limits each spec needs (its quantity is computed over the workspace), by its field.
    NEEDS: typing.ClassVar[dict[str, tuple[str, ...]]] = {
        quantity.name.split(".")[0]: quantity.needs for quantity in SPEC_QUANTITIES if quantity.needs}

    def required(self) -> dict[str, float]:
        """The specs given, by their key path (``excursions.x``, ...) -> required value."""
        out = {}
        for key in type(self).model_fields:
            value = getattr(self, key)
            if isinstance(value, ExcursionSpecs):
                out.update({f"{key}.{axis}": v for axis, v in value.model_dump().items() if v is not None})
            elif value is not None:
                out[key] = float(value)
        return out


#: What a design must achieve (step (e)), each optional: one field per quantity of
#: :data:`~sspm_cli.model.specs.SPEC_QUANTITIES` (the excursions as one section).  Type checkers see the
#: section's methods (its fields are made at run time).
if typing.TYPE_CHECKING:
    Specs = SpecsSection
else:
    Specs = create_model(
        "Specs", __base__=SpecsSection, __module__=__name__,
        __doc__="What a design must achieve (step (e)); each optional.",
        **{name: (ExcursionSpecs, Field(default_factory=ExcursionSpecs, description=ExcursionSpecs.__doc__))
           if spec is None else spec for name, spec in _spec_fields().items()})


#: What step (e) of ``sspm optimize`` can minimise (``optimize.objective``), and what each needs: from the
#: objectives registry, :data:`sspm_cli.model.objectives.OBJECTIVES`.
OPTIMIZE_OBJECTIVES = {name: objective.needs for name, objective in OBJECTIVES.items()}

#: Step (e) quantities ``sspm optimize`` can split an alpha + beta line by, and whether more is better.
OPTIMIZE_TIE_BREAKS = {name: "max" if QUANTITY[name].sense == AT_LEAST else "min" for name in TIE_BREAKS}


class OptimizeBounds(BaseModel):
    """Search ranges of ``sspm optimize``, each ``[lo, hi]`` (the paper's map ranges by default)."""
    model_config = _FIELD
    n: list[float] = Field([0.2, 1.0], description="radius ratio r_a / r_b, 0 < lo < hi")
    h: list[float] | None = Field(None, description="payload COG height above the upper joint plane, m "
                                                    "(default +-|H|/2 of the config's design)")
    alpha: list[float] = Field([0.0, 0.5], description="rad, 0 <= lo < hi (hi is clipped to 0.99 pi/p)")
    beta: list[float] = Field([0.0, 0.5], description="rad, 0 <= lo < hi (hi is clipped to 0.99 pi/p)")

    @field_validator("n", "h", "alpha", "beta")
    @classmethod
    def _range(cls, value, info):  # n and h within the values a config's geometry.n and geometry.h may take
        spans = {"n": (1 / MAX_LENGTH_RATIO, MAX_LENGTH_RATIO, ""), "h": (-MAX_LENGTH, MAX_LENGTH, " m")}
        return None if value is None else check_search_range(value, info.field_name, spans)


class Optimize(BaseModel):
    """The design procedure of ``sspm optimize`` (section 5.2); the defaults are the paper's setting."""
    model_config = _FIELD
    h: Literal["held", "free"] = Field("held", description="which step (c) variant carries on to steps (d), (e): "
                                                          "h held at the config's value, or h free")
    alpha_beta: list[float] = Field([0.0, 0.0], min_length=2, max_length=2, description="alpha, beta during step (c), rad")
    bounds: OptimizeBounds = Field(default_factory=OptimizeBounds, description="search ranges of n, h, alpha, beta")
    threshold: float = Field(10.0, gt=0, lt=90, allow_inf_nan=False, description="acceptable coupling angle, deg: theta <= threshold")
    resolution: int = Field(201, ge=11, le=2001, description="map points per axis (steps c and d)")
    tie_break: Literal[tuple(OPTIMIZE_TIE_BREAKS)] = Field(
        "strut_clearance", description="the step (e) quantity that chooses the split of alpha + beta = s*")
    grid_points: int = Field(31, ge=3, le=201, description="step (e) grid: points per axis of n, h (when free) "
                                                          "and alpha + beta")
    grid_splits: int = Field(9, ge=1, le=101, description="step (e) grid: splits of each alpha + beta line "
                                                         "between alpha and beta")
    full_evaluations: int = Field(4096, ge=1, le=1_000_000, description="step (e) grid: at most this many "
                                                                         "full spec evaluations")
    refine_starts: int = Field(4, ge=0, le=20, description="step (e): starts of the local refinement")
    search: Literal["grid", "differential_evolution"] = Field(
        "grid", description="step (e) global search: the grid in increasing theta order (the best grid design "
                            "meeting every spec), or scipy.optimize.differential_evolution with every spec a "
                            "constraint (stochastic, seeded; full_evaluations designs at most)")
    seed: int = Field(0, ge=0, le=2**32 - 1, description="seed of search: differential_evolution and of the "
                                                          "weight draws of objective: weights_p90")
    objective: Literal[tuple(OPTIMIZE_OBJECTIVES)] = Field(
        "neutral", description="what step (e) minimises: theta at the neutral pose, its largest or mean over "
                               "the workspace samples, or its 90th percentile over tolerance.weights")
    weight_samples: int = Field(1000, ge=10, le=100_000, description="objective weights_p90: draws of the joint "
                                                                      "weights, the same for every design")
    objective_evaluations: int = Field(1024, ge=1, le=1_000_000, description="step (e) grid, workspace objectives: "
                                       "at most this many designs get the objective (workspace_mean: the grid is "
                                       "coarsened to fit)")
    minimizer: Literal["COBYLA", "COBYQA"] = Field("COBYLA", description="scipy.optimize.minimize method of the "
                                                                         "local refinement")
    relax_fraction: float = Field(0.1, gt=0, lt=1, allow_inf_nan=False, description=(
        "the answer's binding specs: each limit relaxed by this fraction of itself (an at-least limit times 1 - f, "
        "an at-most one times 1 + f) and the answer re-optimised locally, to say what the spec costs"))

    @field_validator("alpha_beta")
    @classmethod
    def _angles(cls, value):
        if not all(math.isfinite(v) and v >= 0 for v in value):
            raise ValueError(f"give [alpha, beta] in rad, each a finite number >= 0, got {value!r}")
        return [float(v) for v in value]


class Config(FrozenModel):
    """A validated design config: the machine (limb type, struts, geometry, payload, damping, legs)
    and the settings of the studies (tolerance, limits, specs, optimize).

    Build one with :func:`~sspm_cli.config.load.load_config`; change it with :meth:`replace`, which
    validates again (a config is never changed in place).
    """

    model_config = _FIELD
    name: str | None = Field(None, description="a name for tables and titles")
    limb: Literal[LIMB_TYPES] = Field(description="limb type")
    struts: int = Field(description="strut count 2p, even, >= 6")
    geometry: Geometry = Field(description="where the joints are and which length the design holds")
    payload: Payload = Field(description="the moving mass: its mass and principal moments of inertia")
    damping: Damping = Field(description="the viscous friction of the passive joints")
    legs: Legs = Field(default_factory=Legs, description="the struts' axial stiffness (optional)")
    tolerance: Tolerance = Field(default_factory=Tolerance, description="random perturbations for sspm tolerance")
    limits: Limits = Field(default_factory=Limits, description="what the hardware allows (step (e))")
    specs: Specs = Field(default_factory=Specs, description="what a design must achieve (step (e))")
    optimize: Optimize = Field(default_factory=Optimize, description="the settings of sspm optimize")

    @field_validator("struts")
    @classmethod
    def _struts(cls, value):
        if value > MAX_STRUTS:
            raise ValueError(f"at most {MAX_STRUTS} struts (a limit no real machine reaches, which keeps "
                             f"memory bounded): give an even number from 6 to {MAX_STRUTS}, got {shown(value, 20)}")
        if value < 6 or value % 2:
            raise ValueError(f"struts is 2p with p >= 3: give an even number >= 6, got {shown(value, 20)}")
        return value

    @model_validator(mode="after")
    def _consistent(self):
        p = self.p
        g = self.geometry
        for key in ("alpha", "beta"):
            if getattr(g, key) >= math.pi / p:
                raise KeyedError(f"geometry.{key}", f"must be < pi/p = {math.pi / p:.6g} rad so joint pairs "
                                f"do not overlap, got {getattr(g, key)}")
        chord = math.sqrt(float(horizontal_chord_sq(p, g.radius_a, g.r_b, g.alpha, g.beta)))
        if g.constraint == FIXED_L and g.L <= chord:
            raise KeyedError("geometry.L", f"strut length {g.L} is not longer than the strut's horizontal "
                            f"chord {chord:.6g} m: no real H; use L > {chord:.6g}")
        if chord <= 1e-9 * max(g.r_b, 1.0):
            raise KeyedError("geometry.alpha", "the struts are vertical (r_a = r_b and alpha + beta = pi/p): "
                            "the U-joint axes are undefined; change r_a, alpha or beta")
        if abs(math.sin(math.pi / p - g.alpha - g.beta)) < MIN_PLANAR_SINE:
            raise KeyedError("geometry.alpha", "alpha + beta = pi/p puts every strut in a plane through the "
                            "vertical axis: no yaw stiffness, K is singular; make alpha + beta < pi/p")
        w = list(self.damping.weights)
        for i, v in enumerate(w):
            if v is None and i not in LIMBS[self.limb].series:
                raise KeyedError("damping.weights", f"w{i + 1} is null; {null_weights_rule()}")
        problem = tie_violation(self.limb, w)
        if problem:
            raise KeyedError("damping.weights", problem)
        if not any(self.effective_weights()):
            raise KeyedError("damping.weights", "all weights are zero: nothing dissipates, theta is undefined; "
                            "give at least one weight > 0")
        return self

    @model_validator(mode="after")
    def _proportions(self):
        """Dimensionless ratios within the bounds that keep M, K and B well enough conditioned."""
        g, r_b = self.geometry, self.geometry.r_b
        ratios = [("geometry.r_a" if g.r_a is not None else "geometry.n", "r_a / r_b", g.radius_a / r_b, True)]
        held = g.held
        ratios.append((f"geometry.{held}", f"{held} / r_b", getattr(g, held) / r_b, True))
        ratios.append(("geometry.h", "|h| / r_b", abs(g.h) / r_b, False))
        for key, label, ratio, two_sided in ratios:
            if ratio > MAX_LENGTH_RATIO or (two_sided and ratio < 1 / MAX_LENGTH_RATIO):
                bounds = (f"from {1 / MAX_LENGTH_RATIO:g} to {MAX_LENGTH_RATIO:g}" if two_sided else
                          f"at most {MAX_LENGTH_RATIO:g}")
                raise KeyedError(key, f"{label} = {ratio:.3g}: give a design whose {label} is {bounds}")
        scale = self.payload.mass * r_b**2
        for axis, moment in zip(("Ixx", "Iyy", "Izz"), self.payload.inertia):
            ratio = moment / scale
            if not 1 / MAX_INERTIA_RATIO <= ratio <= MAX_INERTIA_RATIO:
                raise KeyedError("payload.inertia", f"{axis} / (mass r_b^2) = {ratio:.3g}: the payload's radius of "
                                f"gyration must lie within {math.sqrt(MAX_INERTIA_RATIO):g}x of r_b either way "
                                f"(the ratio from {1 / MAX_INERTIA_RATIO:g} to {MAX_INERTIA_RATIO:g}); check the "
                                f"units of mass, inertia and r_b")
        return self

    @model_validator(mode="after")
    def _tolerance_on_the_held_length(self):
        g = self.geometry
        held = g.held
        other = "L" if held == "H" else "H"
        if getattr(self.tolerance, other) is not None:
            raise KeyedError(f"tolerance.{other}", f"this design is {g.constraint}: {other} follows from the "
                            f"geometry, so perturb tolerance.{held} instead (or set geometry.constraint: "
                            f"fixed_{other})")
        return self

    @model_validator(mode="after")
    def _optimize_fits_the_machine(self):
        top = math.pi / self.p
        alpha, beta = self.optimize.alpha_beta
        for key, value in (("alpha", alpha), ("beta", beta)):
            if value >= top:
                raise KeyedError("optimize.alpha_beta", f"{key} = {value:g} must be < pi/p = {top:.6g} rad")
        if abs(math.sin(top - alpha - beta)) < MIN_PLANAR_SINE:
            raise KeyedError("optimize.alpha_beta", "alpha + beta = pi/p puts every strut in a plane through the "
                            "vertical axis (singular K); make alpha + beta < pi/p")
        for key in ("alpha", "beta"):
            low = getattr(self.optimize.bounds, key)[0]
            if low >= 0.99 * top:
                raise KeyedError(f"optimize.bounds.{key}", f"lo = {low:g} must be < 0.99 pi/p = {0.99 * top:.6g} rad")
        return self

    @model_validator(mode="after")
    def _objective_has_what_it_needs(self):
        objective = self.optimize.objective
        needs = OPTIMIZE_OBJECTIVES[objective]
        section, key = needs.split(".") if needs else (None, None)
        if needs and getattr(getattr(self, section), key) is None:
            example = ("tolerance.weights: {distribution: uniform, range: [0, 1]} (the paper's Fig. 9)"
                       if key == "weights" else "limits.stroke: 0.3 (L +- 0.3 m)")
            raise KeyedError("optimize.objective", f"{objective} needs {needs}: give it, for example {example}, "
                            f"or choose another objective (neutral needs nothing)")
        return self

    @model_validator(mode="after")
    def _specs_have_their_limits(self):
        stroke = self.limits.stroke_range(self.neutral_strut_length)
        if stroke is not None and not stroke[0] < self.neutral_strut_length < stroke[1]:
            raise KeyedError("limits.stroke", f"[{stroke[0]:.6g}, {stroke[1]:.6g}] m does not contain the neutral "
                            f"strut length L = {self.neutral_strut_length:.6g} m (the neutral pose would be out "
                            f"of stroke); widen it, or give one number s for L +- s")
        if stroke is not None and stroke[0] <= 0:
            raise KeyedError("limits.stroke", f"L - s = {stroke[0]:.6g} m: a strut cannot be that short; give "
                            f"s < L = {self.neutral_strut_length:.6g} m")
        for name in self.specs.required():
            for limit in Specs.NEEDS.get(name.split(".")[0], ()):
                if getattr(self.limits, limit) is None:
                    raise KeyedError(f"specs.{name}", f"needs limits.{limit} (give it in the limits section, "
                                    f"or remove specs.{name})")
        return self

    @property
    def neutral_strut_length(self) -> float:
        """The strut length L at the neutral pose, m (given for fixed_L, from H for fixed_H)."""
        g = self.geometry
        if g.constraint == FIXED_L:
            return g.L
        return math.sqrt(float(horizontal_chord_sq(self.p, g.radius_a, g.r_b, g.alpha, g.beta)) + g.H**2)

    @property
    def p(self) -> int:
        """Half the strut count: the machine's ``p``-fold symmetry."""
        return self.struts // 2

    @property
    def held(self) -> Literal["H", "L"]:
        """The length the design holds: ``"H"`` (fixed_H) or ``"L"`` (fixed_L)."""
        return self.geometry.held

    def replace(self, overrides: Mapping[str, Any] | None = None, /, **sections: Any) -> Config:
        """A new, re-validated config with changes.

        Parameters
        ----------
        overrides : mapping, optional
            Values by key path, as :func:`~sspm_cli.config.load.load_config` takes them:
            ``{"geometry.alpha": 0.1}`` (setting ``n`` drops ``r_a``, setting ``H`` makes the design
            fixed_H, and so on).
        **sections
            Top-level keys: ``name="variant"``, or a section as a mapping whose keys update it,
            ``geometry={"alpha": 0.1, "beta": 0.05}``.

        Raises
        ------
        ConfigError
            When the changed config is not valid (the same one-line messages as a config file).
        """
        raw = self.model_dump(mode="json", exclude_none=True)
        items = dict(override_items(overrides))  # a str is a TypeError naming overrides
        for key, value in sections.items():
            if isinstance(value, Mapping):
                items.update({f"{key}.{inner}": part for inner, part in value.items()})
            else:
                items[key] = value
        return validate_model(Config, apply_overrides(raw, items), self.display_name)

    @property
    def display_name(self) -> str:
        return self.name or "design"

    def effective_weights(self) -> list[float]:
        """w1..w5 after the limb type's ties (SPS: w5 is the series value)."""
        w = [0.0 if v is None else v for v in self.damping.weights]
        return [float(x) for x in effective_weights(self.limb, free_from_weights(self.limb, w))]


def config_schema() -> dict:
    """The JSON Schema of a config, for editors' YAML support."""
    schema = Config.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "sspm design config"
    return schema
