"""The least-violation stage (:func:`least_violation`): when no design of the run meets every spec, the
best compromise is searched for by a global stage of its own, not picked among the designs seen.

The same grid as step (e), 1 (n, [h], s = alpha + beta and the splits f of each line) minimising the
total normalised violation (:func:`~.space.violation`, the archive's): each cell's violation has a
cheap lower bound, the violation of its neutral-pose necessary conditions
(:meth:`~.space.DesignSpace.neutral_margins`; the neutral strut clearance bounds the clearance of each
split), so the cells are fully evaluated in increasing bound, in growing batches, a design skipped
where its bound is no lower than the least violation found, until the least violation found is at most
the next cell's bound (it is then the grid's least) or :data:`VIOLATION_EVALUATIONS` designs were
evaluated.  Then the refinement of step (e), 2, in lockstep, minimising the violation itself (SciPy
COBYLA or COBYQA, no constraints, :data:`VIOLATION_PER_VARIABLE` evaluations per variable) from the
least-violating designs of distinct cells and the run's own answer; in the same lockstep, each hunt
of ``feasible_without`` (:func:`least_violation`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ...model.epigraph import usable_theta_deg
from ...plain_data import finite_or_none
from .archive import Archive, evaluate_into
from .grid import FIRST_BATCH, LARGEST_BATCH, _cell_points, split_points, take_points
from .problem import SearchProblem
from .refine import Refinement, _cell_key
from .relax import resolve_all
from .settings import ORDER, grid_axes
from .space import violation

#: At most this many designs get the full step (e) evaluation in the least-violation grid walk.
VIOLATION_EVALUATIONS = 256
#: Refinements of the violation: the least-violating grid designs of distinct cells, and the run's answer.
VIOLATION_STARTS = 2
#: Evaluations per variable of each refinement of the violation (it starts at the grid's least; on
#: the 10-strut Case B 25 found no less than 12, 0.5840 against 0.5841, at twice the cost; 10 keeps the
#: answer block within its budget, benchmarks/bench_answer.py), and of each
#: hunt of a failing spec's ``feasible_without`` (it starts at the least violation found of the others).
VIOLATION_PER_VARIABLE = 10
HUNT_PER_VARIABLE = 6


@dataclass(frozen=True)
class LeastViolation:
    """What the least-violation stage found: its best design (point, theta, objective, total violation,
    every spec's margin), how much of the grid it took (cells, cells taken, designs fully evaluated, the
    budget, whether the bound closed, the bound of the next cell) and its refinement."""

    point: dict
    theta_deg: float | None
    objective_deg: float | None
    violation: float
    margins: dict
    cells: int
    cells_taken: int
    evaluated: int
    budget: int
    closed: bool
    next_bound: float | None
    refinement: Refinement
    designs_evaluated: int
    seconds: float

    def to_dict(self) -> dict:
        r = self.refinement
        return {"point": self.point, "theta_deg": self.theta_deg, "objective_deg": self.objective_deg,
                "violation": self.violation, "margins": self.margins,
                "grid": {"cells": self.cells, "cells_taken": self.cells_taken, "full_evaluations": self.evaluated,
                         "budget": self.budget, "bound_closed": self.closed, "next_bound": self.next_bound},
                "refinement": {"starts": len(r.starts), "evaluations": r.evaluations},
                "designs_evaluated": self.designs_evaluated, "seconds": self.seconds}


def _least(archive: Archive, among=None) -> int:
    """The design of least total violation among ``among`` (theta defined), ties by the objective."""
    among = np.arange(archive.size) if among is None else np.asarray(among, dtype=int)
    ok = among[np.isfinite(archive.theta_deg[among])]
    among = ok if ok.size else among
    value = np.where(np.isfinite(archive.objective[among]), archive.objective[among], np.inf)
    return int(among[np.lexsort((value, archive.violation()[among]))[0]])


@dataclass
class _Walk:
    position: int = 0
    evaluated: int = 0
    best: float = np.inf
    trimmed: bool = False
    closed: bool = False


def _walk(problem: SearchProblem, archive: Archive, budget: int) -> tuple[_Walk, np.ndarray, np.ndarray, int]:
    """The grid's cells in increasing violation bound (module docstring): (the walk, the bound of every
    cell, the cells in order, the cell count)."""
    space, settings = problem.space, problem.settings
    axes = grid_axes(settings, problem.h_held)
    cells = _cell_points(axes, settings)
    design = space.design(cells)
    usable = np.isfinite(usable_theta_deg(design)[0])
    margins = space.neutral_margins(design)
    bound = np.where(usable, violation(margins) if margins else 0.0, np.inf)
    order = np.flatnonzero(usable)[np.argsort(bound[usable], kind="stable")]
    walk, batch = _Walk(), FIRST_BATCH
    while walk.position < order.size and walk.evaluated < budget:
        if bound[order[walk.position]] >= walk.best:
            walk.closed = True
            break
        chunk = order[walk.position:walk.position + max(1, batch // axes["f"].size)]
        walk.position += chunk.size
        batch = min(2 * batch, LARGEST_BATCH)
        points = split_points(cells, chunk, axes["f"], settings)
        lower = bound[points["cell"]]
        clearance = space.clearance_margin(space.design(points))
        if clearance is not None:
            lower = lower + np.maximum(0.0, np.nan_to_num(-clearance, nan=0.0))
        keep = np.flatnonzero(lower < walk.best)
        walk.trimmed = keep.size > budget - walk.evaluated
        keep = keep[:budget - walk.evaluated]
        if keep.size:
            indices = evaluate_into(archive, space, take_points(points, keep), "least-violation grid")
            walk.evaluated += keep.size
            walk.best = min(walk.best, float(archive.violation()[_least(archive, indices)]))
    walk.closed |= walk.position >= order.size and not walk.trimmed
    return walk, bound, order, int(usable.size)


def _starts(archive: Archive, count: int) -> list[int]:
    """The least-violating designs of distinct (n, h, s) cells, at most ``count``."""
    ok = np.flatnonzero(np.isfinite(archive.theta_deg))
    ranked = ok[np.argsort(archive.violation()[ok], kind="stable")]
    starts, seen = [], set()
    for index in ranked:
        key = _cell_key(archive, int(index))
        if key not in seen:
            seen.add(key)
            starts.append(int(index))
        if len(starts) >= count:
            break
    return starts


def ranked_without(archives: list[Archive], others: list[str]) -> tuple:
    """The designs of ``archives`` ranked with only the specs ``others``: (whether one meets them all,
    the one of least objective among those, else the one violating them least, that violation, its
    theta and objective)."""
    best: tuple | None = None
    for archive in archives:
        if not archive.size:
            continue
        v = violation(archive.margins, others) if others else np.zeros(archive.size)
        v = np.where(np.isfinite(archive.theta_deg), v, np.inf)
        value = np.where(np.isfinite(archive.objective) & (v == 0), archive.objective, np.inf)
        index = int(np.argmin(value)) if np.isfinite(value).any() else int(np.lexsort((archive.objective, v))[0])
        key = (0 if np.isfinite(value[index]) else 1, float(value[index]), float(v[index]))
        if best is None or key < best[0]:
            best = (key, archive.point(index), finite_or_none(archive.theta_deg[index]),
                    finite_or_none(archive.objective[index]))
    assert best is not None  # the run's archive holds its answer
    (missing, _, least), point, theta, objective = best
    return missing == 0, point, least, theta, objective


def least_violation(problem: SearchProblem, answer: dict, say, seen: tuple[Archive, ...] = (),
                    hunts: dict | None = None) -> tuple[LeastViolation, Archive, dict]:
    """The least-violation stage (module docstring), the run's ``answer`` one more start; returns the
    result, its archive and the hunts: for each ``{name: required}`` of ``hunts`` whose specs no
    design of ``seen`` or of the stage's grid meets, the total violation of those specs minimised from
    the design violating them least, in the same lockstep as the stage's refinement
    (:func:`~.relax.resolve_all`; name -> :class:`~.relax.Resolve`)."""
    clock = time.perf_counter()
    archive = Archive()
    say(f"answer: no design meets every spec; the grid again, minimising the total violation "
        f"(at most {VIOLATION_EVALUATIONS:,} full evaluations)")
    walk, bound, order, cells = _walk(problem, archive, VIOLATION_EVALUATIONS)
    hunts = hunts or {}
    own = int(evaluate_into(archive, problem.space, {name: [answer[name]] for name in ORDER}, "answer")[0])
    starts = _starts(archive, VIOLATION_STARTS)
    starts = starts if own in starts else starts[:max(0, len(starts) - 1)] + [own]
    ranked = {name: ranked_without([*seen, archive], list(required)) for name, required in hunts.items()}
    hunt = [name for name in hunts if not ranked[name][0]]
    changes = [(problem.space.required, archive.point(index)) for index in starts]
    changes += [(hunts[name], ranked[name][1]) for name in hunt]
    found = resolve_all(problem, changes, least_violation=True,
                        budgets=[VIOLATION_PER_VARIABLE] * len(starts) + [HUNT_PER_VARIABLE] * len(hunt))
    mine = found[:len(starts)]
    evaluate_into(archive, problem.space, {name: [r.least[name] for r in mine if r.least is not None] for name in ORDER},
                  "refinement")
    refinement = Refinement(starts=[{"start": archive.point(index), "result": r.least, "evaluations": r.evaluations}
                                    for index, r in zip(starts, mine)],
                            evaluations=sum(r.evaluations for r in mine), seconds=mine[0].seconds if mine else 0.0)
    best = _least(archive)
    return LeastViolation(
        point=archive.point(best), theta_deg=finite_or_none(archive.theta_deg[best]),
        objective_deg=finite_or_none(archive.objective[best]), violation=float(archive.violation()[best]),
        margins={name: finite_or_none(m[best]) for name, m in archive.margins.items()}, cells=cells,
        cells_taken=walk.position, evaluated=walk.evaluated, budget=VIOLATION_EVALUATIONS, closed=walk.closed,
        next_bound=finite_or_none(bound[order[walk.position]]) if walk.position < order.size else None,
        refinement=refinement, designs_evaluated=archive.size, seconds=time.perf_counter() - clock), archive, \
        dict(zip(hunt, found[len(starts):]))
