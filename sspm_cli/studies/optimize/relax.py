"""Local re-solves of the answer with its requirements changed (:func:`resolve_all`): one spec's limit
relaxed (what a binding spec costs) or one spec dropped (whether a failing spec alone stands between
the problem and a feasible design).  Each is the refinement of step (e) (:func:`~.refine.refine`, every
other spec still a constraint) warm-started from given designs, so its optimum is an upper bound of
the changed problem's: "at most" in the report's words."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import cast

import numpy as np

from ...model.specs import AT_LEAST, QUANTITY, margin_value, relative_margin
from ...plain_data import finite_or_none
from .archive import Archive
from .problem import Entry, SearchProblem
from .refine import EVALUATIONS_PER_VARIABLE, LocalProblem, _minimizer_options, Lockstep, run_minimisers, Stops, _settles, \
    constrained_minimum
from .space import NAN_MARGIN, NEUTRAL_IN_STROKE

#: A spec is binding at the answer when it is met with a relative margin below this.
BINDING_MARGIN = 1e-3
#: Evaluations per variable of a re-solve: it starts at the answer of a nearby problem, so it gets
#: about half the refinement's (:data:`~.refine.EVALUATIONS_PER_VARIABLE`).
RESOLVE_EVALUATIONS_PER_VARIABLE = 12


def relax_step(name: str, limit: float) -> float | None:
    """The absolute step a limit of 0 is relaxed by (the spec registry's
    :attr:`~sspm_cli.model.specs.Quantity.relax_step`), None for any other limit (a relative step)."""
    return QUANTITY[name].relax_step if limit == 0 and name != NEUTRAL_IN_STROKE else None


def relaxed_limit(name: str, limit: float, fraction: float) -> float | None:
    """``limit`` relaxed by ``fraction`` of its size (an at-least limit lowered, an at-most one raised);
    a limit of 0 by the quantity's absolute :func:`relax_step`; None for the neutral strut length
    inside an absolute stroke (the config's own validity)."""
    if name == NEUTRAL_IN_STROKE:
        return None
    at_least = QUANTITY[name].sense == AT_LEAST
    if limit == 0:
        step = relax_step(name, limit)
        return None if step is None else (-step if at_least else step)
    if limit < 0:
        return limit * (1.0 + fraction) if at_least else limit * (1.0 - fraction)
    return limit * (1.0 - fraction) if at_least else limit * (1.0 + fraction)


def violation_minimum(local: LocalProblem, start: dict, method: str, rho: float,
                      per_variable: int = EVALUATIONS_PER_VARIABLE) -> dict:
    """The total violation minimised from ``start`` over the unit box, with no constraint, in at most
    ``per_variable`` evaluations per variable."""
    from scipy.optimize import Bounds, minimize  # here: keeps `sspm --help` fast

    u0 = local.problem.u(start)
    d = u0.size

    def total(u) -> float:
        return float(np.sum(np.maximum(0.0, -local.values(u)[1])))

    with np.errstate(invalid="ignore", divide="ignore"):
        result = minimize(total, u0, method=method, bounds=Bounds(np.zeros(d), np.ones(d)),
                          options=_minimizer_options(method, per_variable * d, rho))
    return local.problem.point(np.clip(result.x, 0.0, 1.0))


@dataclass(frozen=True)
class Resolve:
    """A warm-started local re-solve: the specs it met (name -> limit), its best design meeting them
    (None if none was found), that design's theta and objective (deg), its designs evaluated."""

    required: dict
    point: dict | None
    theta_deg: float | None
    objective_deg: float | None
    evaluations: int
    seconds: float
    violation: float = 0.0          # the least total violation of ``required`` among its designs
    least: dict | None = None       # the design of that least violation, its theta and objective (deg)
    least_theta_deg: float | None = None
    least_objective_deg: float | None = None

    @property
    def feasible(self) -> bool:
        return self.point is not None


def changed_margin(name: str, margin, limit: float, changed: float):
    """The margin against ``changed`` of a value whose margin against ``limit`` is ``margin``
    (:func:`~sspm_cli.model.specs.relative_margin`)."""
    if changed == limit:
        return margin
    return relative_margin(name, margin_value(name, margin, limit), changed)


class _Variant(SearchProblem):
    """The search problem with the specs ``required`` (a re-solve's), its designs evaluated by the
    run's problem ``base`` and read as :func:`changed_margin` says; its points carry its ``key``."""

    def __init__(self, base: SearchProblem, required: dict, key: int):
        super().__init__(dataclasses.replace(base.space, required=required), base.settings, base.h_held)
        self.base, self.key = base, key

    def point(self, u) -> dict:
        return super().point(u) | {"variant": self.key}

    def entries(self, points: list[dict]) -> list[Entry]:
        return [self.adapt(entry) for entry in self.base.entries(points)]

    def adapt(self, entry: Entry) -> Entry:
        """The run's evaluation ``entry`` read against this problem's specs."""
        base = self.base.space.required
        margins = {name: changed_margin(name, entry.margins[name], base[name], limit)
                   for name, limit in self.space.required.items()}
        vector = np.array([margins[name][0] for name in self.space.spec_names])
        return dataclasses.replace(entry, margins=margins, margin_vector=np.where(np.isnan(vector), NAN_MARGIN, vector))


class _Batch:
    """The rounds' problem: every re-solve's designs of a round evaluated in one batch."""

    def __init__(self, base: SearchProblem, variants: list[_Variant]):
        self.base, self.variants = base, variants

    def entries(self, points: list[dict]) -> list[Entry]:
        raw = self.base.entries(points)
        return [self.variants[point["variant"]].adapt(entry) for point, entry in zip(points, raw)]


class _Apart(Stops):
    """Re-solves never join (they start together, with different specs): each stops alone once it
    meets its own specs at objective zero."""

    def after(self, starts: list[int], u: list, entries: list) -> None:
        for k, entry in zip(starts, entries):
            if _settles(entry):
                self.reason.setdefault(k, "met every spec at zero")


class _Met(Stops):
    """Violation re-solves never join: each stops alone once it meets its own specs."""

    def after(self, starts: list[int], u: list, entries: list) -> None:
        for k, entry in zip(starts, entries):
            if bool(np.all(entry.margin_vector >= 0.0)) and np.isfinite(entry.theta_deg):
                self.reason.setdefault(k, "met every spec")


def _result(variant: _Variant, local: LocalProblem, start: Entry, found: dict | None, seconds: float) -> Resolve:
    archive = Archive()
    visited = [start] + list(local.cache.values()) + ([] if found is None else variant.entries([found]))
    variant.archive(archive, visited, "re-solve")
    feasible = archive.ranked(np.arange(archive.size))
    best = int(feasible[0]) if feasible.size else None
    usable = np.flatnonzero(np.isfinite(archive.theta_deg))
    least = int(usable[np.argmin(archive.violation()[usable])]) if usable.size else 0
    return Resolve(required=variant.space.required, point=None if best is None else archive.point(best),
                   theta_deg=None if best is None else finite_or_none(archive.theta_deg[best]),
                   objective_deg=None if best is None else finite_or_none(archive.objective[best]),
                   evaluations=archive.size, seconds=seconds, violation=float(archive.violation()[least]),
                   least=archive.point(least), least_theta_deg=finite_or_none(archive.theta_deg[least]),
                   least_objective_deg=finite_or_none(archive.objective[least]))


def resolve_all(base: SearchProblem, changes: list[tuple[dict, dict]], least_violation: bool = False,
                budgets: list[int] | None = None) -> list[Resolve]:
    """Each ``(required, start)`` of ``changes``: the objective minimised with the specs ``required``
    (every one a constraint) from the design ``start``, all in lockstep (module docstring); with
    ``least_violation``, the total violation of ``required`` minimised instead (no constraint), each
    stopping once it meets its specs.  ``budgets``: each change's evaluations per variable (default
    :data:`RESOLVE_EVALUATIONS_PER_VARIABLE`)."""
    if not changes:
        return []
    clock = time.perf_counter()
    variants = [_Variant(base, required, k) for k, (required, _) in enumerate(changes)]
    starts = Archive()
    entries = base.entries([dict(start) for _, start in changes])
    base.archive(starts, entries, "start")
    stops = _Met() if least_violation else _Apart()
    # the rounds evaluate through _Batch: SearchProblem's ``entries`` is all they use of it
    rounds = Lockstep(cast(SearchProblem, _Batch(base, variants)), len(variants), stops) \
        if base.settings.minimizer == "COBYLA" and len(variants) > 1 else None
    locals_ = [LocalProblem(variant, rounds, k, stops) for k, variant in enumerate(variants)]
    rho = 0.5 / max(base.settings.grid_points - 1, 1)
    budget = budgets or [RESOLVE_EVALUATIONS_PER_VARIABLE] * len(changes)
    minimum = violation_minimum if least_violation else constrained_minimum

    def solve(local: LocalProblem, start: dict, method: str, rho: float) -> dict:
        return minimum(local, start, method, rho, per_variable=budget[local.start])

    found, _ = run_minimisers(locals_, starts, list(range(len(variants))), base.settings.minimizer, rho, rounds,
                               solve)
    seconds = time.perf_counter() - clock
    return [_result(variant, local, variant.adapt(entry), result, seconds)
            for variant, local, entry, result in zip(variants, locals_, entries, found)]
