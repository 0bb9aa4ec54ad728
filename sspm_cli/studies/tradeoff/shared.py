"""What the points of a front share (:class:`Shared`): one archive of every design evaluated for any
point, its spec margins at ``required = 1`` for the varied specs (:func:`~.limits.base_space`), seen by
each point with its own margins (:meth:`Shared.view`); and the grid stage walked once for every point
(:func:`shared_grid`): the cells in increasing theta, pruned by the loosest point's necessary
conditions, each point counting only the designs its own conditions let through, so that each point's
grid best, budget and claim are those of ``sspm optimize`` run with its limits alone."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ...model.design import Design
from ..optimize import Archive, best_record, DesignSpace, Evaluated, FIRST_BATCH, GridPlan, GridSearch, \
    LARGEST_BATCH, ORDER, ORDER_EXACT, plan_grid, SearchProblem, Settings, split_points, take_points, \
    total_violation
from .limits import base_margins, margins_at


@dataclass
class Shared:
    """The archive of a front (base margins), the base space it is evaluated in, and each point's
    limits and space."""

    base: Archive
    space: DesignSpace
    limits: list
    spaces: list

    def margins(self, k: int, index=slice(None)) -> dict:
        """Point ``k``'s margins of the archive's designs ``index``."""
        return margins_at({name: m[index] for name, m in self.base.margins.items()}, self.limits[k],
                          self.spaces[k].spec_names)

    def view(self, k: int) -> Archive:
        """The archive as point ``k`` sees it (its margins); designs added to the view join the
        shared archive with :meth:`sync`."""
        b = self.base
        return Archive(points=dict(b.points), theta_deg=b.theta_deg, margins=self.margins(k), tie_value=b.tie_value,
                       origin=list(b.origin), objective=b.objective)

    def sync(self, view: Archive, k: int) -> None:
        """The designs added to point ``k``'s ``view`` since it was made, added to the shared archive."""
        first = self.base.size
        if view.size <= first:
            return
        part = slice(first, view.size)
        margins = base_margins({name: m[part] for name, m in view.margins.items()}, self.limits[k])
        self.base.add(Evaluated({name: view.points[name][part] for name in ORDER}, view.theta_deg[part], margins,
                                view.tie_value[part], view.objective[part]), "")
        self.base.origin[first:] = view.origin[part]

    def ranked(self, k: int, indices: np.ndarray) -> np.ndarray:
        """The designs ``indices`` that meet point ``k``'s specs, least objective first."""
        indices = np.asarray(indices, dtype=int)
        ok = (total_violation(self.margins(k, indices)) == 0) & np.isfinite(self.base.theta_deg[indices]) \
            & np.isfinite(self.base.objective[indices])
        chosen = indices[ok]
        return chosen[np.argsort(self.base.objective[chosen], kind="stable")]


@dataclass
class _PointWalk:
    """One point's part of the shared walk."""

    passing: np.ndarray                        # (cells,) the point's own neutral-pose checks
    evaluated: list = field(default_factory=list)
    checked: int = 0
    best: int | None = None
    done: bool = False
    trimmed: bool = False
    position: int = 0                          # of the shared order, where the point stopped


def _step(shared: Shared, problem: SearchProblem, plan: GridPlan, walks: list, position: int, take: int) -> int:
    """One batch of whole cells for every point still walking; returns the next position."""
    chunk = plan.order[position:position + take]
    position += chunk.size
    points = split_points(plan.cells, chunk, plan.axes["f"], problem.settings)
    design: Design = shared.space.design(points)
    own = {}
    for k, walk in enumerate(walks):
        if walk.done:
            continue
        keep = np.flatnonzero(walk.passing[points["cell"]] & shared.spaces[k].clearance_bound(design))
        room = problem.settings.full_evaluations - len(walk.evaluated)
        walk.trimmed = keep.size > room
        own[k] = keep[:room]
        walk.checked += int(walk.passing[points["cell"]].sum())
    need = np.unique(np.concatenate(list(own.values()))) if own else np.empty(0, dtype=int)
    if need.size:
        added = shared.base.add(shared.space.evaluate(take_points(points, need)), "grid")
        where = dict(zip(need.tolist(), added.tolist()))
    for k, keep in own.items():
        walk = walks[k]
        indices = np.array([where[i] for i in keep.tolist()], dtype=int)
        walk.evaluated.extend(indices.tolist())
        ranked = shared.ranked(k, indices) if indices.size else indices
        if ranked.size:
            walk.best, walk.done = int(ranked[0]), True
        if walk.trimmed or len(walk.evaluated) >= problem.settings.full_evaluations:
            walk.done = True
        walk.position = position
    return position


def _record(shared: Shared, plan: GridPlan, walk: _PointWalk, k: int, seconds: float, settings: Settings) -> GridSearch:
    """Point ``k``'s grid stage, as ``sspm optimize`` reports one."""
    order = plan.order
    mine = walk.passing[order]
    reached = walk.position >= order.size and not walk.trimmed
    view = shared.view(k)
    return GridSearch(axes=plan.axes, coordinates=tuple(settings.coordinates), cells=int(plan.usable.size),
                      designs=int(plan.usable.size * plan.axes["f"].size), usable_cells=int(plan.usable.sum()),
                      cells_passing_neutral=int(mine.sum()), clearance_checked=walk.checked,
                      full_evaluations=len(walk.evaluated), budget=plan.budget,
                      exhausted=walk.best is None and not reached, best=walk.best,
                      best_design=best_record(view, walk.best), evaluated=np.asarray(walk.evaluated, dtype=int),
                      seconds=seconds, objective=shared.space.objective, order=ORDER_EXACT,
                      cells_evaluated=int(mine[:walk.position].sum()), about=shared.space.about())


def shared_grid(shared: Shared, loosest: SearchProblem, say) -> list[GridSearch]:
    """Step (e), 1 for every point at once (module docstring); ``loosest``: the problem of the loosest
    limits, whose necessary conditions let through every design that any point's do."""
    clock = time.perf_counter()
    plan = plan_grid(loosest)
    if plan.how != ORDER_EXACT:
        raise AssertionError("the shared grid takes the cells in the objective's own order")
    cells = shared.space.design(plan.cells)
    walks = [_PointWalk(passing=space.neutral_bounds(cells) & np.isfinite(plan.cell_key)) for space in shared.spaces]
    say(f"step (e): one grid of {plan.usable.size * plan.axes['f'].size:,} designs for {len(walks)} points; "
        f"{plan.order.size:,} of {plan.usable.size:,} cells pass the loosest point's neutral-pose checks")
    position, batch = 0, FIRST_BATCH
    while position < plan.order.size and not all(walk.done for walk in walks):
        position = _step(shared, loosest, plan, walks, position, max(1, batch // plan.axes["f"].size))
        batch = min(2 * batch, LARGEST_BATCH)
    seconds = time.perf_counter() - clock
    return [_record(shared, plan, walk, k, seconds, loosest.settings) for k, walk in enumerate(walks)]
