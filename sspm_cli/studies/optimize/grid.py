"""Step (e), 1 with ``search: grid`` (the package docstring): theta and the cheap necessary conditions
of every spec on every cell of the (n, h, s) grid, then the full evaluation of the cells in the
order of :func:`grid_order`, in growing batches, until the stage's claim holds or the budget runs out.
:func:`run` returns what was searched and found (:class:`GridSearch`), data only."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ...model.design import Design
from ...model.epigraph import usable_theta_deg
from ...model.objectives import NEUTRAL, Objective
from ...plain_data import finite_or_none
from .archive import Archive, evaluate_into
from . import progress
from .problem import SearchProblem
from .settings import ORDER, Settings, grid_axes, split_line
from .space import DesignSpace, objective_values

#: Full evaluations of the first batch of the grid stage; each next batch is twice as large, up to
#: :data:`LARGEST_BATCH` (large batches are cheaper per design, small ones stop sooner).
FIRST_BATCH = 64
LARGEST_BATCH = 1024
#: How the grid stage orders and stops (:func:`grid_order`): by the objective itself (the first
#: feasible cell is the grid's best), by a lower bound of it (stopped when the best found reaches the
#: next bound), or every cell (no cheap bound).
ORDER_EXACT, ORDER_BOUND, ORDER_ALL = "exact", "bound", "all"
#: The lower bound of workspace_max, theta at neutral, and the neutral sample of the workspace agree to
#: about 1e-9 rad (two eigensolvers, docs/model.md): the bound is taken this much lower (deg).
BOUND_SLACK_DEG = 1e-6
#: ORDER_BOUND first evaluates every design of a coarser grid that fits this share of the budget: the
#: bound (theta at neutral) can be far below the objective, and a good best found early prunes more
#: and keeps the answer good when the budget runs out before the bound closes.
FIRST_PASS_SHARE = 0.25


def best_record(archive: Archive, index: int | None) -> dict | None:
    """The point, theta and objective of the archive's design ``index`` (None: no design)."""
    return None if index is None else {"point": archive.point(index),
                                       "theta_deg": finite_or_none(archive.theta_deg[index]),
                                       "objective_deg": finite_or_none(archive.objective[index])}


@dataclass(frozen=True)
class GridSearch:
    """What the grid stage searched and found (plain data in :meth:`to_dict`)."""

    axes: dict                 # coordinate -> (points,) grid values (f: the split fractions)
    coordinates: tuple         # the search coordinates, in order
    cells: int                 # (n, h, s) cells
    designs: int               # cells x splits (distinct designs of the grid)
    usable_cells: int          # cells with a valid design (geometry exists, K regular)
    cells_passing_neutral: int
    clearance_checked: int     # designs whose neutral clearance was computed
    full_evaluations: int
    budget: int
    exhausted: bool            # the budget ran out before the stage's claim held
    best: int | None           # archive index of the grid's best feasible design
    best_design: dict | None   # its point, theta and objective (:func:`best_record`)
    evaluated: np.ndarray      # archive indices of the grid's full evaluations
    seconds: float
    objective: Objective = NEUTRAL
    order: str = ORDER_EXACT
    objective_evaluations: int = 0   # grid designs whose objective was computed
    cells_evaluated: int = 0         # cells taken in order (the rest were not reached)
    next_bound: float | None = None  # the lower bound of the first cell not taken (ORDER_BOUND)
    about: str = ""                  # what the objective is computed over, in words
    budget_key: str = "optimize.full_evaluations"   # the budget that ran out (or that limits the grid)
    objective_budget: int | None = None              # optimize.objective_evaluations (workspace objectives)
    stride: int = 1                  # ORDER_ALL, ORDER_BOUND's first pass: every stride-th grid point of each axis
    first_pass_cells: int = 0        # ORDER_BOUND: cells of the first pass (the coarser grid)
    closed: bool = False             # ORDER_BOUND: stopped on the bound before the last cell

    @property
    def budget_value(self) -> int:
        """The value of the budget :attr:`budget_key` names."""
        return self.budget if self.budget_key == "optimize.full_evaluations" or self.objective_budget is None \
            else self.objective_budget

    def to_dict(self) -> dict:
        axes = {}
        for name in self.coordinates:
            values = self.axes[name]
            axes[name] = {"points": int(values.size), "range": [float(values[0]), float(values[-1])],
                          "step": float(values[1] - values[0]) if values.size > 1 else None}
        return {"axes": axes, "designs": self.designs, "cells": self.cells, "usable_cells": self.usable_cells,
                "cells_passing_neutral": self.cells_passing_neutral, "clearance_checked": self.clearance_checked,
                "full_evaluations": self.full_evaluations, "budget": self.budget,
                "budget_exhausted": self.exhausted, "best": self.best_design, "seconds": self.seconds,
                "order": self.order, "objective_evaluations": self.objective_evaluations,
                "cells_evaluated": self.cells_evaluated, "next_bound_deg": self.next_bound,
                "budget_key": self.budget_key, "objective_budget": self.objective_budget,
                "stride": self.stride, "first_pass_cells": self.first_pass_cells,
                "bound_closed": self.closed}


def _cell_points(axes: dict, settings: Settings) -> dict:
    N, H, S = np.meshgrid(axes["n"], axes["h"], axes["s"], indexing="ij")
    alpha, beta = split_line(S.ravel(), 0.5, settings.bounds)
    return {"n": N.ravel(), "h": H.ravel(), "alpha": alpha, "beta": beta, "s": S.ravel()}


def split_points(cells: dict, index: np.ndarray, fractions: np.ndarray, settings: Settings) -> dict:
    """Every split of the cells ``index``; a line that touches the bounds in one point has one split."""
    s = cells["s"][index]
    (a_lo, a_hi), (b_lo, b_hi) = settings.bounds["alpha"], settings.bounds["beta"]
    single = np.minimum(a_hi, s - b_lo) <= np.maximum(a_lo, s - b_hi)
    keep = ~single[:, None] | (np.arange(fractions.size) == 0)[None, :]
    rows, columns = np.nonzero(keep)
    alpha, beta = split_line(s[rows], fractions[columns], settings.bounds)
    return {"n": cells["n"][index][rows], "h": cells["h"][index][rows], "alpha": alpha, "beta": beta,
            "cell": index[rows]}


def take_points(points: dict, index) -> dict:
    """The designs ``index`` of a batch ``points`` (n, h, alpha, beta)."""
    return {name: np.asarray(points[name])[index] for name in ORDER}


def grid_order(space: DesignSpace, design: Design, theta: np.ndarray, passing: np.ndarray) -> tuple[str, np.ndarray]:
    """How the grid stage takes the cells of ``design`` (one design per cell, theta (deg) each) and
    each cell's key, computed for the ``passing`` cells: the objective itself where it depends on
    (n, h, alpha + beta) only (theta; weights_p90), a lower bound of it where theta at neutral is one
    (workspace_max: the neutral pose is one of its samples), else theta as the order (workspace_mean)."""
    objective = space.objective
    if objective is NEUTRAL:
        return ORDER_EXACT, theta
    if objective.split_free:
        key = np.full(design.size, np.nan)
        index = np.flatnonzero(passing)
        if index.size:
            key[index] = objective_values(space, theta[index], space.measure(objective.name, design.take(index)))
        return ORDER_EXACT, key
    return (ORDER_BOUND if objective.bounded_by_neutral else ORDER_ALL), theta


def coarsened(space: DesignSpace, settings: Settings, axes: dict, cells: dict, order: np.ndarray,
              budget: int) -> tuple[int, np.ndarray, dict]:
    """The least stride k such that the designs of the cells ``order`` at every k-th grid point of
    each axis that pass the neutral clearance check fit ``budget``: (k, (cells,) whether a cell is on
    that coarser grid, its axes)."""
    points = split_points(cells, order, axes["f"], settings)
    survivors = np.bincount(points["cell"][space.clearance_bound(space.design(points))],
                            minlength=cells["n"].size)
    shape = (axes["n"].size, axes["h"].size, axes["s"].size)
    index = np.unravel_index(np.arange(cells["n"].size), shape)
    for stride in range(1, max(shape) + 1):
        keep = np.logical_and.reduce([i % stride == 0 for i in index])
        if survivors[keep].sum() <= budget:
            break
    return stride, keep, {name: values[::stride] if name != "f" else values for name, values in axes.items()}


@dataclass
class GridPlan:
    """The grid's cells, which pass the neutral-pose checks, and the order they are taken in."""

    axes: dict
    cells: dict
    usable: np.ndarray         # (cells,) a valid design
    how: str                   # ORDER_EXACT, ORDER_BOUND or ORDER_ALL
    cell_key: np.ndarray       # (cells,) what the cells are ordered by
    order: np.ndarray          # the passing cells, in order
    budget: int
    objective_budget: int | None
    stride: int = 1
    head: int = 0              # ORDER_BOUND: the first-pass cells at the start of ``order``


def plan_grid(problem: SearchProblem) -> GridPlan:
    """Step (e), 1's cells in order; the workspace objectives (about 100 times theta's cost) with a
    budget of their own, the grid coarsened to fit it where there is no bound to stop on."""
    space, settings = problem.space, problem.settings
    axes = grid_axes(settings, problem.h_held)
    cells = _cell_points(axes, settings)
    design = space.design(cells)
    theta, _ = usable_theta_deg(design)
    usable = np.isfinite(theta)
    passing = usable & space.neutral_bounds(design)
    how, cell_key = grid_order(space, design, theta, passing)
    passing &= np.isfinite(cell_key)
    order = np.flatnonzero(passing)[np.argsort(cell_key[passing], kind="stable")]
    objective_budget = settings.objective_evaluations if space.objective.workspace else None
    plan = GridPlan(axes, cells, usable, how, cell_key, order, settings.full_evaluations, objective_budget)
    fits = plan.budget if objective_budget is None else min(plan.budget, objective_budget)
    if how == ORDER_ALL:  # no bound to stop on: every design of a grid that fits the budget
        plan.stride, on_grid, plan.axes = coarsened(space, settings, axes, cells, order, fits)
        plan.order, plan.usable = order[on_grid[order]], usable[on_grid]
    elif how == ORDER_BOUND:  # a coarser grid first, whole, then the rest in increasing bound
        plan.stride, on_grid, _ = coarsened(space, settings, axes, cells, order, int(FIRST_PASS_SHARE * fits))
        plan.head = int(np.count_nonzero(on_grid[order]))
        plan.order = np.concatenate([order[on_grid[order]], order[~on_grid[order]]])
    return plan


@dataclass
class _Walk:
    """The state of the walk through the cells of a :class:`GridPlan`."""

    plan: GridPlan
    evaluated: list = field(default_factory=list)
    checked: int = 0
    best: int | None = None
    position: int = 0
    batch: int = FIRST_BATCH
    trimmed: bool = False
    closed: bool = False
    objective_evaluations: int = 0

    def bound_closed(self, archive: Archive) -> bool:
        """Whether no design of the cells from ``position`` on can beat the best found."""
        plan = self.plan
        return (plan.how == ORDER_BOUND and self.best is not None and plan.head <= self.position < plan.order.size
                and archive.objective[self.best] <= plan.cell_key[plan.order[self.position]] - BOUND_SLACK_DEG)

    def room(self) -> bool:
        budget = self.plan.objective_budget
        return len(self.evaluated) < self.plan.budget and (budget is None or self.objective_evaluations < budget)

    def step(self, problem: SearchProblem, archive: Archive) -> bool:
        """Evaluate the next batch of whole cells (every split of a theta judged together); True when
        the first design meeting every spec in an exact order was found."""
        plan, space = self.plan, problem.space
        take = max(1, self.batch // plan.axes["f"].size)
        end = plan.head if self.position < plan.head else plan.order.size
        chunk = plan.order[self.position:min(self.position + take, end)]
        self.position += chunk.size
        points = split_points(plan.cells, chunk, plan.axes["f"], problem.settings)
        self.checked += points["n"].size
        survivors = np.flatnonzero(space.clearance_bound(space.design(points)))
        # only a design whose bound is below the best found can beat it
        want = (np.ones(survivors.size, dtype=bool)
                if plan.how != ORDER_BOUND or self.best is None or self.position <= plan.head
                else plan.cell_key[points["cell"][survivors]] - BOUND_SLACK_DEG < archive.objective[self.best])
        keep = min(survivors.size, plan.budget - len(self.evaluated))
        if plan.objective_budget is not None:
            left = plan.objective_budget - self.objective_evaluations
            keep = min(keep, int(np.searchsorted(np.cumsum(want), left, "right")))
        self.trimmed = survivors.size > keep
        survivors, want = survivors[:keep], want[:keep]
        self.batch = min(2 * self.batch, LARGEST_BATCH)
        if not survivors.size:
            return False
        indices = evaluate_into(archive, space, take_points(points, survivors), "grid", want)
        self.objective_evaluations += int(want.sum())
        self.evaluated.extend(indices.tolist())
        ranked = archive.ranked(np.asarray(self.evaluated) if plan.how != ORDER_EXACT else indices)
        if ranked.size:
            self.best = int(ranked[0])
            return plan.how == ORDER_EXACT
        return False


def _walk(problem: SearchProblem, archive: Archive, plan: GridPlan) -> _Walk:
    walk = _Walk(plan)
    while walk.position < plan.order.size and walk.room():
        if walk.bound_closed(archive):
            walk.closed = True
            break
        if walk.step(problem, archive):
            break
    if not walk.closed and not walk.trimmed and walk.bound_closed(archive):
        walk.closed = True  # the budget and the bound ran out together, every design taken evaluated
    return walk


def run(problem: SearchProblem, archive: Archive, say) -> GridSearch:
    """Step (e), 1 (package docstring): the grid's best feasible design, if the budget reaches it
    (``optimize.full_evaluations``, and ``optimize.objective_evaluations`` for the workspace objectives)."""
    clock = time.perf_counter()
    space, settings = problem.space, problem.settings
    plan = plan_grid(problem)
    axes, order, how = plan.axes, plan.order, plan.how
    designs = int(plan.usable.size * axes["f"].size)
    what = "theta" if space.objective is NEUTRAL else space.objective.short if how == ORDER_EXACT else "theta at neutral"
    progress.grid_e(say, designs, [axes[k].size for k in settings.coordinates], settings.coordinates, order.size,
                    plan.usable.size, what)
    walk = _walk(problem, archive, plan)
    reached = walk.position >= order.size and not walk.trimmed
    exhausted = (walk.best is None and not reached) if how == ORDER_EXACT else not (reached or walk.closed)
    next_bound = (float(np.min(plan.cell_key[order[walk.position:]]))
                  if how == ORDER_BOUND and walk.position < order.size else None)
    objective_budget = plan.objective_budget
    budget_key = ("optimize.objective_evaluations" if objective_budget is not None and (
        walk.objective_evaluations >= objective_budget if exhausted else objective_budget < plan.budget)
        else "optimize.full_evaluations")
    return GridSearch(axes=axes, coordinates=tuple(settings.coordinates), cells=int(plan.usable.size),
                      designs=designs, usable_cells=int(plan.usable.sum()), cells_passing_neutral=int(order.size),
                      clearance_checked=walk.checked, full_evaluations=len(walk.evaluated), budget=plan.budget,
                      exhausted=exhausted, objective_budget=objective_budget, best=walk.best,
                      best_design=best_record(archive, walk.best), evaluated=np.asarray(walk.evaluated, dtype=int),
                      seconds=time.perf_counter() - clock, objective=space.objective, order=how,
                      objective_evaluations=walk.objective_evaluations, cells_evaluated=walk.position,
                      next_bound=next_bound, about=space.about(), budget_key=budget_key, stride=plan.stride,
                      first_pass_cells=plan.head, closed=walk.closed)
