"""Every design evaluated in a run (:class:`Archive`): add a batch, the best design, the feasible ones
ranked by the objective."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .settings import ORDER
from .space import DesignSpace, Evaluated, violation


@dataclass
class Archive:
    """Every design fully evaluated in a run: points, theta (deg), each spec's margin, the tie-break
    quantity (NaN where it cannot be computed), the objective and where it came from."""

    points: dict = field(default_factory=lambda: {name: np.empty(0) for name in ORDER})
    theta_deg: np.ndarray = field(default_factory=lambda: np.empty(0))
    margins: dict = field(default_factory=dict)
    tie_value: np.ndarray = field(default_factory=lambda: np.empty(0))
    origin: list = field(default_factory=list)
    objective: np.ndarray = field(default_factory=lambda: np.empty(0))  # deg; NaN where not computed

    @property
    def size(self) -> int:
        return int(self.theta_deg.size)

    def add(self, batch: Evaluated, origin: str) -> np.ndarray:
        """Append an evaluated batch, each design marked as coming from ``origin``; returns its indices."""
        first = self.size
        for name in ORDER:
            self.points[name] = np.concatenate([self.points[name], np.asarray(batch.points[name], dtype=float)])
        self.theta_deg = np.concatenate([self.theta_deg, batch.theta_deg])
        for name, m in batch.margins.items():
            self.margins[name] = np.concatenate([self.margins.get(name, np.empty(0)), m])
        self.tie_value = np.concatenate([self.tie_value, batch.tie_value])
        self.objective = np.concatenate([self.objective, batch.objective])
        self.origin += [origin] * int(np.size(batch.theta_deg))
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


def evaluate_into(archive: Archive, space: DesignSpace, points: dict, origin: str, objective=None) -> np.ndarray:
    """Evaluate a batch (:meth:`DesignSpace.evaluate`) and add it to the archive; returns its indices."""
    return archive.add(space.evaluate(points, objective), origin)
