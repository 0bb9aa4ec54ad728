"""What ``sspm tradeoff`` computed, as frozen dataclasses with ``to_dict()``: each point of the front
(:class:`TradeoffPoint`, its limits and the whole ``sspm optimize`` answer at them) and the front
(:class:`TradeoffResult`, with its monotonicity check)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

from ...config.schema import Config
from ..optimize import DesignPoint, OptimizeResult
from .limits import LimitAxis

#: A spec met with a relative margin below this binds (as ``sspm optimize`` reports ``binding``).
BINDING_MARGIN = 1e-3


@dataclass(frozen=True)
class TradeoffPoint:
    """One point of the front: its limits and the optimum of ``sspm optimize`` with those limits."""

    limits: Mapping[str, float]
    run: OptimizeResult

    @property
    def design(self) -> DesignPoint:
        return self.run.final

    @property
    def theta_deg(self) -> float | None:
        return self.run.final.theta_deg

    @property
    def objective_deg(self) -> float | None:
        return self.run.final.objective_deg

    @property
    def feasible(self) -> bool:
        return self.run.specs_ok

    @property
    def decoupled(self) -> bool:
        """theta at or below ``optimize.threshold`` (the acceptable coupling)."""
        return self.theta_deg is not None and self.theta_deg <= self.run.settings.threshold

    @property
    def specs(self) -> dict:
        return dict(self.run.steps["e:final"]["specs"])

    @property
    def violation(self) -> float:
        """The total relative shortfall of the answer's specs (0 when feasible)."""
        return float(sum(max(0.0, -(entry["margin"] if entry["margin"] is not None else 10.0))
                         for entry in self.specs.values()))

    @property
    def binding(self) -> list[str]:
        """The specs met with less than :data:`BINDING_MARGIN` to spare."""
        return [name for name, entry in self.specs.items()
                if entry["ok"] and entry["margin"] is not None and entry["margin"] < BINDING_MARGIN]

    @property
    def failing(self) -> list[str]:
        return list(self.run.failing)

    def to_dict(self) -> dict:
        return {"limits": dict(self.limits), "theta_deg": self.theta_deg, "objective_deg": self.objective_deg,
                "decoupled": self.decoupled, "feasible": self.feasible, "violation": self.violation,
                "binding": self.binding, "failing": self.failing, "design": self.design.to_dict(),
                "specs": self.specs, "search": self.run.search.to_dict()}


@dataclass(frozen=True)
class TradeoffResult:
    """The front: the varied specs (``axes``), every point (in the order of :func:`~.limits.point_limits`),
    the config's own limits of the varied specs (None where it has none), the monotonicity check
    (``breaks``: pairs of points where a looser limit gave a worse optimum), and the cost."""

    config: Config
    axes: tuple[LimitAxis, ...]
    points: tuple[TradeoffPoint, ...]
    own_limits: Mapping[str, float | None]
    threshold_deg: float
    objective: str
    breaks: tuple
    designs_evaluated: int
    seconds: float
    stages: Mapping[str, float]              # seconds of steps (c)-(d), the grid, the refinements, the answers

    @property
    def monotone(self) -> bool:
        return not self.breaks

    def to_dict(self) -> dict:
        return {"name": self.config.display_name, "specs": [axis.key for axis in self.axes],
                "values": {axis.key: list(axis.values) for axis in self.axes}, "own_limits": dict(self.own_limits),
                "objective": self.objective, "threshold_deg": self.threshold_deg, "monotone": self.monotone,
                "breaks": [dict(b) for b in self.breaks], "points": [point.to_dict() for point in self.points],
                "designs_evaluated": self.designs_evaluated, "seconds": self.seconds, "stages": dict(self.stages)}
