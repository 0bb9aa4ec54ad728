"""What a coupling map can vary, and the checks of a map request: the parameters (design and pose),
their default ranges, the mask reasons of a grid point, and the validation of parameters, ranges,
resolution and size, each a :class:`MapInputError` naming the argument.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config.resolve import design_from_config
from ..config.schema import MAX_INERTIA_RATIO, MAX_LENGTH, MAX_LENGTH_RATIO, MAX_MASS, Config
from ..config.text import shown
from ..errors import InputError, InputRef
from ..labels import AXES, UNITS
from .pose import default_pose_range

#: Grid points a map holds in memory at most (with ``parts``: and its five part maps).
MAX_POINTS = 25_000_000
MAX_POINTS_PARTS = 5_000_000


class MapInputError(InputError):
    """A bad map request (parameters, ranges, resolution): :class:`~sspm_cli.config.load.InputError`."""


#: ``parts=True``, as a map's messages point at it.
PARTS_INPUT = InputRef("parts", "parts=True")


@dataclass(frozen=True)
class Parameter:
    """A design parameter that a map can vary."""

    name: str
    symbol: str       # for axis labels (matplotlib mathtext)
    description: str
    default: str      # the default range, as stated in --help

    @property
    def plain_unit(self) -> str:
        """The unit as plain text (:data:`sspm_cli.labels.UNITS`; "" when dimensionless)."""
        return UNITS[self.name]

    @property
    def unit(self) -> str:
        """The unit in matplotlib mathtext (``kg m$^2$``)."""
        return self.plain_unit.replace("^2", "$^2$")

    @property
    def axis_label(self) -> str:
        return f"{self.symbol} ({self.unit})" if self.unit else self.symbol


PARAMETERS: dict[str, Parameter] = {p.name: p for p in (
    Parameter("n", r"$n = r_a / r_b$", "radius ratio (r_b held, r_a = n r_b)", "[0.2, 1]"),
    Parameter("h", r"$h$", "payload COG height above the upper joint plane", "[-|H|/2, +|H|/2]"),
    Parameter("alpha", r"$\alpha$", "half central angle of the upper joint pairs",
              "[0, 0.5] (below pi/p)"),
    Parameter("beta", r"$\beta$", "half central angle of the lower joint pairs",
              "[0, 0.5] (below pi/p)"),
    Parameter("r_a", r"$r_a$", "upper joint circle radius", "[0.2, 1] x r_b"),
    Parameter("r_b", r"$r_b$", "lower joint circle radius", "[0.5, 1.5] x config"),
    Parameter("H", r"$H$", "joint-plane height (fixed_H designs)", "[0.5, 1.5] x config"),
    Parameter("L", r"$L$", "strut length (fixed_L designs)", "[0.5, 1.5] x config"),
    Parameter("mass", r"$m$", "payload mass", "[0.5, 2] x config"),
    Parameter("Ixx", r"$I_{xx}$", "payload moment of inertia about x", "[0.5, 2] x config"),
    Parameter("Iyy", r"$I_{yy}$", "payload moment of inertia about y", "[0.5, 2] x config"),
    Parameter("Izz", r"$I_{zz}$", "payload moment of inertia about z", "[0.5, 2] x config"),
)}

#: Pose coordinates a map can vary (theta on the model at a moved pose, :mod:`sspm_cli.studies.pose`):
#: any two, or one with one design parameter.
POSE_PARAMETERS: dict[str, Parameter] = {p.name: p for p in (
    *(Parameter(axis, f"${axis}$", f"COG displacement along {axis} (pose)",
                "+-1.1 x the excursion (limits), else +-0.2") for axis in AXES[:3]),
    *(Parameter(f"r{axis}", f"$r_{axis}$", f"rotation vector, {axis} component (pose)",
                "+-1.1 x the excursion (limits), else +-0.3") for axis in AXES[:3]),
)}
PARAMETERS |= POSE_PARAMETERS

#: Why a grid point has no value, in order of precedence.
MASK_DESCRIPTIONS = {
    "no_geometry": "strut shorter than its horizontal chord (no real H)",
    "vertical_strut": "vertical strut: U-joint axes undefined",
    "singular_K": "singular stiffness K",
    "not_rigid_body": "inertia violates the triangle inequality",
    "outside_limits": "pose outside the stroke or joint-angle limits",
    "undefined": "theta undefined",
}
#: Mask codes: 0 is a valid point, code k is ``MASK_REASONS[k - 1]``.
MASK_REASONS = tuple(MASK_DESCRIPTIONS)


# ---------------------------------------------------------------------------------------------
# parameters and ranges

def config_point(config: Config) -> dict[str, float]:
    """Every mappable parameter's value in the config's own (resolved) design."""
    design = design_from_config(config)
    values = {name: float(getattr(design, name)[0]) for name in
              ("h", "alpha", "beta", "r_a", "r_b", "H", "L", "mass", "Ixx", "Iyy", "Izz")}
    values["n"] = values["r_a"] / values["r_b"]
    return values | dict.fromkeys(POSE_PARAMETERS, 0.0)  # the config's design at its neutral pose


def check_params(config: Config, params) -> tuple[str, ...]:
    """Validate the mapped parameter names (one or two, distinct, allowed for this config)."""
    params = tuple(params)
    if not 1 <= len(params) <= 2:
        raise MapInputError("params", f"give one or two parameter names, e.g. ('n', 'h') (got {len(params)})")
    for name in params:
        if name not in PARAMETERS:
            raise MapInputError("params", f"unknown parameter {name!r}; choose from {', '.join(PARAMETERS)}")
    if len(set(params)) != len(params):
        raise MapInputError("params", f"{params[0]} twice; give two different parameters")
    held = config.held
    for name in params:
        if name in ("H", "L") and name != held:
            value = config_point(config)[name]
            raise MapInputError("params", (
                f"{config.display_name} is a {config.geometry.constraint} design (it holds {held}, {name} "
                f"follows from it); to map {name}, make it the held length with ",
                InputRef("overrides", "the override"), f" geometry.{name}={value:.6g}"), value=name)
    return params


#: How far a default range reaches past the config's own value when it has to be widened to hold it,
#: as a fraction of the value's distance from the range's middle.
CONTAIN_MARGIN = 0.1


def default_range(config: Config, name: str) -> tuple[float, float]:
    """The default range of a parameter for this config (the paper's, where it has one), widened
    where needed so that it always holds the config's own value (the white point is on its map)."""
    if name in POSE_PARAMETERS:
        return default_pose_range(config, name)
    point = config_point(config)
    angle_top = min(0.5, 0.99 * math.pi / config.p)
    if name == "n":
        low, high = 0.2, 1.0
    elif name == "r_a":
        low, high = 0.2 * point["r_b"], 1.0 * point["r_b"]
    elif name == "h":
        half = max(abs(point["H"]) / 2, (1 + CONTAIN_MARGIN) * abs(point["h"]))  # symmetric about h = 0
        return -half, half
    elif name in ("alpha", "beta"):
        low, high = 0.0, angle_top
    elif name in ("r_b", "H", "L"):
        low, high = 0.5 * point[name], 1.5 * point[name]
    else:
        low, high = 0.5 * point[name], 2.0 * point[name]
    value = point[name]
    middle = (low + high) / 2
    if value > high:
        high = value + CONTAIN_MARGIN * (value - middle)
        if name in ("alpha", "beta"):  # stay below pi/p, where the joint pairs would overlap
            high = min(high, max(value, 0.99 * math.pi / config.p))
    elif value < low:
        low = max(value - CONTAIN_MARGIN * (middle - value), value / 2)  # n, r_a stay > 0
    return low, high


def check_range(config: Config, name: str, low: float, high: float) -> tuple[float, float]:
    """Validate one range; the error (parameter ``ranges``) shows the range and says what is allowed."""
    given = f"{name}={low:g}:{high:g}"
    if not (math.isfinite(low) and math.isfinite(high)) or not low < high:
        raise MapInputError("ranges", "give finite numbers lo:hi with lo < hi", value=given)
    if name in ("alpha", "beta"):
        top = math.pi / config.p
        if low < 0 or high >= top:
            raise MapInputError("ranges", f"{name} must lie in [0, pi/p) = [0, {top:.6g}) so that joint pairs do "
                                "not overlap", value=given)
    elif name != "h" and name not in POSE_PARAMETERS and low <= 0:
        raise MapInputError("ranges", f"{name} must be > 0", value=given)
    # as in a config (docs/input-rules.md, "Bounds"): a moment of inertia at most MAX_INERTIA_RATIO mass r_b^2
    inertia = MAX_INERTIA_RATIO * config.payload.mass * config.geometry.r_b**2
    bound = {"n": MAX_LENGTH_RATIO, "mass": MAX_MASS, "Ixx": inertia, "Iyy": inertia, "Izz": inertia}.get(
        name, MAX_LENGTH if PARAMETERS[name].unit == "m" else math.inf)
    if max(abs(low), abs(high)) > bound:
        raise MapInputError("ranges", f"{name} must lie within +-{bound:g} {PARAMETERS[name].plain_unit}".rstrip()
                            + ", the bound of a config's values", value=given)
    return float(low), float(high)


def resolve_ranges(config: Config, params, ranges=None) -> tuple[tuple[float, float], ...]:
    """The range of each mapped parameter: ``ranges[name]`` where given, else the default."""
    ranges = dict(ranges or {})
    for name in ranges:
        if name not in params:
            raise MapInputError("ranges", f"{name} is not a mapped parameter ({', '.join(params)})", value=name)
    return tuple(check_range(config, name, *ranges[name]) if name in ranges else default_range(config, name)
                 for name in params)


def check_resolution(resolution: int | tuple[int, ...], dims: int = 2) -> tuple[int, ...]:
    """Points along each of ``dims`` axes: one count for every axis, or one count per axis (each >= 2)."""
    counts = (resolution,) * dims if isinstance(resolution, (int, np.integer)) else tuple(resolution)
    if len(counts) != dims or any(isinstance(c, bool) or not isinstance(c, (int, np.integer)) or c < 2
                                  for c in counts):
        raise MapInputError("resolution", f"give one whole number or {dims} of them, each >= 2 (got {shown(resolution, 80)})")
    return tuple(int(c) for c in counts)


def check_parts(params, parts: bool) -> None:
    """``parts`` (each joint part alone) is a neutral-pose map: not with pose coordinates."""
    if parts and set(params) & set(POSE_PARAMETERS):
        raise MapInputError("parts", ("each joint part alone is a neutral-pose map; map pose coordinates without ",
                                      PARTS_INPUT))


def _count(n: int, spec: str = "") -> str:
    """A count as text; one of thousands of digits as its power of ten (Python refuses to write it out)."""
    return format(n, spec) if n < 10 ** 100 else f"about 1e{int(math.log10(n))}"


def check_points(shape, parts: bool = False) -> tuple[int, ...]:
    """``shape``, if a grid of that many points (with ``parts``: and its five part maps) fits in memory."""
    total = math.prod(shape)
    limit = MAX_POINTS_PARTS if parts else MAX_POINTS
    if total > limit:
        raise MapInputError("resolution", (f"{_count(total, ',')} points is more than the {limit:,} this command "
                                           f"holds in memory", *((" with ", PARTS_INPUT) if parts else ()),
                                           "; lower the resolution"), value="x".join(_count(c) for c in shape))
    return tuple(shape)
