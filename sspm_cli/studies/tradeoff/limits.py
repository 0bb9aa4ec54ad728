"""The limits a front varies (:class:`LimitAxis`: a spec and its values), the config of each point, and
the margins of every point computed from one evaluation.

A spec's relative margin is ``value / required - 1`` (at least) or ``1 - value / required`` (at
most), so one evaluation with ``required = 1`` (the *base* margins, from which the value is exact)
gives the margins at every limit: :func:`margins_at` and :func:`base_margins` go there and back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from itertools import product

import numpy as np

from ...config.schema import Config
from ...errors import ConfigError, InputError, InputRef
from ...model.specs import AT_LEAST, QUANTITY
from ..optimize import DesignSpace

#: At most this many points on a front (each is an optimisation; two --spec multiply).
MAX_POINTS = 400


class TradeoffError(ConfigError):
    """A front that cannot be computed for this config, phrased as the one line the user sees."""


@dataclass(frozen=True)
class LimitAxis:
    """One spec whose limit the front varies, and its values (in the order given)."""

    key: str
    values: tuple

    @property
    def at_least(self) -> bool:
        return QUANTITY[self.key].sense == AT_LEAST

    def looser(self, a: float, b: float) -> bool:
        """Whether the limit ``a`` is looser than (or as loose as) ``b``: smaller for an at-least spec."""
        return a <= b if self.at_least else a >= b

    @property
    def loosest(self) -> float:
        return min(self.values) if self.at_least else max(self.values)


def spec_keys() -> list[str]:
    """The specs that have a limit (the names of ``sspm sweep --specs``)."""
    return [name for name, quantity in QUANTITY.items() if quantity.sense is not None]


def limit_axis(config: Config, key: str, values) -> LimitAxis:
    """``key`` and ``values`` checked against the config: a spec with a limit whose needs the config
    gives, finite values > 0 that the config accepts."""
    if key not in QUANTITY or QUANTITY[key].sense is None:
        raise InputError("spec", f"not a spec with a limit; one of {', '.join(spec_keys())}", key)
    missing = [need for need in QUANTITY[key].needs if getattr(config.limits, need) is None]
    if missing:
        raise InputError("spec", (f"needs limits.{' and limits.'.join(missing)} in the config; add it with ",
                                  InputRef("overrides", "config.replace"), f" limits.{missing[0]}=..."), key)
    numbers = [float(f"{float(v):.12g}") for v in values]  # 0.2, not linspace's 0.19999999999999998
    if not numbers or any(not math.isfinite(v) or v <= 0 for v in numbers):
        raise InputError("values", f"give finite limits > 0 for {key} (the margins are relative)",
                         ", ".join(f"{v:g}" for v in numbers))
    if len(set(numbers)) != len(numbers):
        raise InputError("values", f"each limit of {key} once", ", ".join(f"{v:g}" for v in numbers))
    for value in (min(numbers), max(numbers)):
        try:
            config.replace({f"specs.{key}": value})
        except ConfigError as exc:
            raise InputError("values", f"the config refuses specs.{key} = {value:g} ({exc})", f"{value:g}") from None
    return LimitAxis(key, tuple(numbers))


def grid_values(low: float, high: float, count: int) -> tuple:
    """``count`` evenly spaced limits from ``low`` to ``high`` (``KEY=LO:HI:N``)."""
    return tuple(float(v) for v in np.linspace(low, high, count)) if count > 1 else (float(low),)


def point_limits(axes: tuple[LimitAxis, ...]) -> list[dict]:
    """Every point's limits ({key: value}): the values of one axis, or every pair of two."""
    limits = [dict(zip((a.key for a in axes), combo)) for combo in product(*(a.values for a in axes))]
    if len(limits) > MAX_POINTS:
        raise InputError("values", f"{len(limits)} points is more than {MAX_POINTS}; give fewer limits")
    return limits


def point_config(config: Config, limits: dict) -> Config:
    """``config`` with the limits of one point (every other spec as it is)."""
    return config.replace({f"specs.{key}": value for key, value in limits.items()})


def base_space(space: DesignSpace, axes: tuple[LimitAxis, ...]) -> DesignSpace:
    """``space`` with each varied spec required at 1 (its margins give the value exactly)."""
    return replace(space, required=dict(space.required) | {axis.key: 1.0 for axis in axes})


def margins_at(base: dict, limits: dict, names) -> dict:
    """The margins at ``limits`` of the specs ``names`` from the base margins (:func:`base_space`)."""
    out = {}
    for name in names:
        m = base[name]
        if name in limits:
            sense_at_least = QUANTITY[name].sense == AT_LEAST
            value = m + 1.0 if sense_at_least else 1.0 - m
            m = value / limits[name] - 1.0 if sense_at_least else 1.0 - value / limits[name]
        out[name] = m
    return out


def base_margins(margins: dict, limits: dict) -> dict:
    """The inverse of :func:`margins_at`: the base margins from the margins at ``limits``."""
    out = dict(margins)
    for name, limit in limits.items():
        if name in margins:
            at_least = QUANTITY[name].sense == AT_LEAST
            value = (margins[name] + 1.0) * limit if at_least else (1.0 - margins[name]) * limit
            out[name] = value - 1.0 if at_least else 1.0 - value
    return out
