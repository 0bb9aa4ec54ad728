"""The ``optimize:`` section resolved for one config (:class:`Settings`), and the geometry of the
search coordinates: the line ``alpha + beta = s`` inside the alpha, beta bounds and the split ``f``
along it, and the grid of each coordinate."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...config.schema import Config, Optimize
from ...model.epigraph import grid_axes as linspace_axes
from ..maps import config_point

#: Points of the optimal line alpha + beta = s* at which the tie-break quantity is evaluated.
SPLITS = 41

#: The design parameters of a search point, in the order of the design arrays.
ORDER = ("n", "h", "alpha", "beta")


@dataclass(frozen=True)
class Settings:
    """The ``optimize:`` section of a config with the bounds resolved for it.  The section's fields
    are read through (``settings.grid_points`` is ``config.optimize.grid_points``): they are declared
    once, in the schema (:class:`~sspm_cli.config.schema.Optimize`)."""

    section: Optimize
    bounds: dict

    def __getattr__(self, name: str) -> Any:
        # only reached for what the dataclass itself lacks; "section" before it is set (unpickling)
        if name == "section":
            raise AttributeError(name)
        return getattr(self.section, name)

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
    return Settings(section=o, bounds=bounds)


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


def grid_axes(settings: Settings, h_held: float) -> dict:
    """The grid of each search coordinate: ``grid_points`` per axis of n, h (held: one value) and s,
    ``grid_splits`` fractions f of each line (0 and 1: its ends)."""
    count, splits = settings.grid_points, settings.grid_splits
    n, h, s = linspace_axes((settings.bounds["n"], settings.bounds["h"], settings.s_bounds), (count,) * 3)
    return {"n": n, "h": h if settings.h == "free" else np.array([h_held]), "s": s,
            "f": linspace_axes([(0.0, 1.0)], [splits])[0] if splits > 1 else np.array([0.5])}
