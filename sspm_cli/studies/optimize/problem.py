"""The search problem of step (e) (:class:`SearchProblem`): the unit box ``u in [0, 1]^d`` of the search
coordinates (n, [h], s = alpha + beta, the split f of s) mapped to designs and back, and a batch of
designs evaluated into what the searches use: theta's two smooth epigraph pieces
(:func:`sspm_cli.model.epigraph.coupling_pieces`), every spec margin and the objective."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...model.epigraph import coupling_pieces, usable_theta_deg
from .archive import Archive
from .settings import ORDER, Settings, line_fraction, split_line
from .space import NAN_MARGIN, DesignSpace, Evaluated, objective_values

#: What the minimisers see where the objective is undefined (every theta is below 90 deg).
INVALID_OBJECTIVE_DEG = 180.0


@dataclass(frozen=True)
class Entry:
    """One design evaluated for a minimiser: ``G`` (2,) with ``tan(theta) = |G_1| + |G_2|`` (NaN where
    the design is invalid), the margin vector (k,) of the required specs (a margin that cannot be
    computed counting as :data:`NAN_MARGIN`), its point, theta (deg), the margins by name ((1,) each),
    the tie-break quantity and the objective (deg)."""

    G: np.ndarray
    margin_vector: np.ndarray
    point: dict
    theta_deg: float
    margins: dict
    tie_value: float
    objective: float


class SearchProblem:
    """The search coordinates of step (e) in normalised form ``u in [0, 1]^d`` over a
    :class:`DesignSpace`: :meth:`point` and :meth:`u` map between them and designs, :meth:`entries`
    evaluates a batch of designs."""

    def __init__(self, space: DesignSpace, settings: Settings, h_held: float):
        self.space, self.settings, self.h_held = space, settings, h_held
        self.coordinates = settings.coordinates
        bounds = dict(settings.bounds, s=settings.s_bounds, f=(0.0, 1.0))
        self.low = np.array([bounds[name][0] for name in self.coordinates])
        self.span = np.array([bounds[name][1] for name in self.coordinates]) - self.low

    @property
    def dimension(self) -> int:
        return len(self.coordinates)

    def point(self, u) -> dict:
        """The design parameters (n, h, alpha, beta) at ``u`` (clipped to the box)."""
        x = dict(zip(self.coordinates, self.low + np.clip(np.asarray(u, dtype=float), 0.0, 1.0) * self.span))
        alpha, beta = split_line(x["s"], x["f"], self.settings.bounds)
        return {"n": float(x["n"]), "h": float(x.get("h", self.h_held)), "alpha": float(alpha), "beta": float(beta)}

    def u(self, point: dict) -> np.ndarray:
        """The normalised coordinates of the design ``point`` (clipped to the box)."""
        x = {"n": point["n"], "h": point["h"], "s": point["alpha"] + point["beta"],
             "f": float(line_fraction(point["alpha"], point["beta"], self.settings.bounds))}
        return np.clip((np.array([x[name] for name in self.coordinates]) - self.low) / self.span, 0.0, 1.0)

    def entries(self, points: list[dict]) -> list[Entry]:
        """Each design at ``points`` (n, h, alpha, beta) evaluated, in one batch."""
        space = self.space
        design = space.design({name: [point[name] for point in points] for name in ORDER})
        theta, result = usable_theta_deg(design)
        G = np.where(np.isfinite(theta)[:, None], coupling_pieces(result), np.nan)
        margins, tie_value, value = space.margins(design)
        value = objective_values(space, theta, value)
        m = np.stack([margins[name] for name in space.spec_names], axis=-1) if space.spec_names \
            else np.zeros((len(points), 0))
        m = np.where(np.isnan(m), NAN_MARGIN, m)
        return [Entry(G[k], m[k], point, float(theta[k]), {name: margins[name][k:k + 1] for name in space.spec_names},
                      float(tie_value[k]), float(value[k])) for k, point in enumerate(points)]

    def archive(self, archive: Archive, entries: list[Entry], origin: str) -> np.ndarray:
        """``entries`` added to ``archive`` as coming from ``origin``; returns their indices."""
        if not entries:
            return np.empty(0, dtype=int)
        points = {name: np.array([e.point[name] for e in entries]) for name in ORDER}
        margins = {name: np.concatenate([e.margins[name] for e in entries]) for name in self.space.spec_names}
        return archive.add(Evaluated(points, np.array([e.theta_deg for e in entries]), margins,
                                     np.array([e.tie_value for e in entries]),
                                     np.array([e.objective for e in entries])), origin)
