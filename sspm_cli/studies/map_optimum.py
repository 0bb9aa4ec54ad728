"""The refined optimum of a coupling map as a typed result (:attr:`sspm_cli.studies.maps.MapResult.refined`)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class RefinedOptimum:
    """The refined optimum of a map (:func:`~sspm_cli.studies.maps.refine_map`): ``point`` the mapped
    parameters' values there and ``theta_deg``; ``grid_point`` and ``grid_theta_deg`` the best grid point,
    where the refinement started (``start_theta_deg``, theta there).  On an (alpha, beta) map the optimum
    is the line alpha + beta = ``alpha_plus_beta`` (docs/model.md, the alpha + beta theorem): ``point`` is
    the line's point nearest the config's own (alpha, beta) and ``line`` the line's two ends inside the
    box."""

    point: dict[str, float]
    theta_deg: float
    start_theta_deg: float
    grid_point: dict[str, float]
    grid_theta_deg: float
    alpha_plus_beta: float | None = None
    line: AlphaBetaLine | None = None

    @classmethod
    def of(cls, best: dict, params) -> RefinedOptimum:
        """From :func:`~sspm_cli.studies.maps.refine_map`'s answer for a map of ``params``."""
        grid = dict(best["grid"])
        grid_theta = grid.pop("theta_deg")
        line = best.get("line")
        return cls(point={name: best[name] for name in params}, theta_deg=best["theta_deg"],
                   start_theta_deg=best["start_theta_deg"], grid_point=grid, grid_theta_deg=grid_theta,
                   alpha_plus_beta=best.get("alpha_plus_beta"),
                   line=None if line is None else AlphaBetaLine(line["alpha_plus_beta"], line["from"], line["to"]))


@dataclass(frozen=True)
class AlphaBetaLine:
    """The optimal line ``alpha + beta = alpha_plus_beta`` of an (alpha, beta) map, from ``start`` to ``end``
    (each ``{"alpha": ..., "beta": ...}``) inside the map's box."""

    alpha_plus_beta: float
    start: dict[str, float]
    end: dict[str, float]
