"""Step (e), 1 with ``search: differential_evolution``: SciPy's differential evolution over the
normalised search coordinates (:class:`~.problem.SearchProblem`), the objective minimised and every
spec margin a constraint, each generation evaluated as one batch (``vectorized``); every design joins
the archive.  :func:`run` returns what was searched and found (:class:`EvolutionSearch`), data only."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .archive import Archive, evaluate_into
from . import progress
from .grid import best_record
from .problem import INVALID_OBJECTIVE_DEG, SearchProblem
from .settings import ORDER
from .space import NAN_MARGIN

#: SciPy's ``popsize``: designs per generation per search coordinate.
POPULATION_PER_COORDINATE = 15


@dataclass(frozen=True)
class EvolutionSearch:
    """What ``search: differential_evolution`` searched and found (plain data in :meth:`to_dict`)."""

    population: int
    generations: int
    evaluations: int
    budget: int
    seed: int
    message: str
    best: int | None           # archive index of the best feasible design it evaluated
    best_design: dict | None   # its point, theta and objective
    seconds: float

    def to_dict(self) -> dict:
        return {"population": self.population, "generations": self.generations, "evaluations": self.evaluations,
                "budget": self.budget, "seed": self.seed, "message": self.message,
                "best": self.best_design, "seconds": self.seconds}


class _Batches:
    """SciPy's solution vectors (d, M) evaluated once each, into the archive: it asks for the
    constraints and the objective apart."""

    def __init__(self, problem: SearchProblem, archive: Archive):
        self.problem, self.archive = problem, archive
        self.known: dict = {}  # solution vector (bytes) -> archive index

    def indices(self, u) -> np.ndarray:
        d = self.problem.dimension
        columns = np.asarray(u, dtype=float).reshape(d, -1).T  # SciPy first probes with one solution (d,)
        keys = [np.ascontiguousarray(column).tobytes() for column in columns]
        new = [k for k, key in enumerate(keys) if key not in self.known]
        if new:
            points = [self.problem.point(columns[k]) for k in new]
            added = evaluate_into(self.archive, self.problem.space, {name: [p[name] for p in points] for name in ORDER},
                                  "evolution")
            self.known.update(zip((keys[k] for k in new), added.tolist()))
        return np.array([self.known[key] for key in keys], dtype=int)

    def objective(self, u):
        value = self.archive.objective[self.indices(u)]
        return np.where(np.isfinite(value), value, INVALID_OBJECTIVE_DEG)

    def margins(self, u):
        index = self.indices(u)
        names = self.problem.space.spec_names
        m = np.stack([self.archive.margins[name][index] for name in names]) if names else np.zeros((1, index.size))
        m = np.where(np.isnan(m), NAN_MARGIN, m)
        return m if np.ndim(u) > 1 else m[:, 0]


def run(problem: SearchProblem, archive: Archive, say) -> EvolutionSearch:
    """Differential evolution with at most ``optimize.full_evaluations`` designs (module docstring)."""
    from scipy.optimize import NonlinearConstraint, differential_evolution  # here: keeps `sspm --help` fast

    clock = time.perf_counter()
    settings = problem.settings
    d = problem.dimension
    population = POPULATION_PER_COORDINATE * d
    generations = max(1, settings.full_evaluations // population - 1)
    progress.evolution_e(say, settings.coordinates, population, generations, settings.seed)
    batches = _Batches(problem, archive)
    with np.errstate(invalid="ignore", divide="ignore"):
        result = differential_evolution(batches.objective, [(0.0, 1.0)] * d, maxiter=generations,
                                        popsize=POPULATION_PER_COORDINATE, seed=settings.seed, polish=False,
                                        vectorized=True, updating="deferred", tol=0.0, atol=0.0,
                                        constraints=[NonlinearConstraint(batches.margins, 0.0, np.inf)])
    evaluated = np.flatnonzero([origin == "evolution" for origin in archive.origin])
    ranked = archive.ranked(evaluated)
    best = int(ranked[0]) if ranked.size else None
    return EvolutionSearch(population=population, generations=int(result.nit), evaluations=int(evaluated.size),
                           budget=settings.full_evaluations, seed=settings.seed, message=str(result.message),
                           best=best, best_design=best_record(archive, best), seconds=time.perf_counter() - clock)
