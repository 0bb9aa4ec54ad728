"""Step (e), 2 for every point of a front at once: each point's constrained minimisers (SciPy COBYLA,
every spec of that point a constraint) run in one lockstep, one batch per round holding the next
design of every running start of every point; the batch is evaluated once (base margins) and each
start sees its own point's margins.  Every design visited joins the shared archive."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from ..optimize import EVALUATIONS_PER_VARIABLE, Entry, LocalProblem, Lockstep, NAN_MARGIN, Refinement, \
    constrained_minimum, run_minimisers, SearchProblem, start_record, Stops
from .limits import margins_at
from .shared import Shared


#: Evaluations per variable of a refinement that starts at a looser point's answer (a nearby problem's
#: optimum, as the answer's re-solves of a relaxed limit do: about half the refinement's own).
WARM_EVALUATIONS_PER_VARIABLE = 12


class _GroupStops(Stops):
    """:class:`~sspm_cli.studies.optimize.refine.Stops` kept apart for each point: starts of
    different points never join (their constraints differ), and a point's start settling at zero
    ends only that point's refinements."""

    def __init__(self, groups: list[int]):
        super().__init__()
        self.groups = groups
        self.by_group: dict[int, Stops] = {}

    def _of(self, group: int) -> Stops:
        return self.by_group.setdefault(group, Stops())

    def check(self, start: int) -> None:
        self._of(self.groups[start]).check(start)

    def after(self, starts: list[int], u: list, entries: list) -> None:
        for group in sorted({self.groups[s] for s in starts}):
            mine = [i for i, s in enumerate(starts) if self.groups[s] == group]
            self._of(group).after([starts[i] for i in mine], [u[i] for i in mine], [entries[i] for i in mine])


def entry_at(entry: Entry, limits: dict, names: list[str]) -> Entry:
    """A base-margin :class:`Entry` with the margins at ``limits``."""
    margins = margins_at(entry.margins, limits, names)
    vector = np.array([margins[name][0] for name in names], dtype=float)
    return replace(entry, margins=margins, margin_vector=np.where(np.isnan(vector), NAN_MARGIN, vector))


def refine_points(shared: Shared, problems: list[SearchProblem], starts: list[list[int]], say,
                  first: list[int] | None = None, groups: list[int] | None = None,
                  warm: frozenset = frozenset()) -> list[tuple[Refinement, np.ndarray]]:
    """Each point's minimisers from its ``starts`` (shared archive indices), all in one lockstep with
    COBYLA (COBYQA: one after another, SciPy runs one at a time); returns each point's record and the
    shared archive indices its refinements added (``first``: each point's first refinement number;
    ``groups``: the point number of each problem, default their order).  A start in ``warm`` (a looser
    point's answer) gets :data:`WARM_EVALUATIONS_PER_VARIABLE`, any other the refinement's own budget."""
    clock = time.perf_counter()
    settings = problems[0].settings
    numbers = list(range(len(problems))) if groups is None else groups
    position = [p for p, mine in enumerate(starts) for _ in mine]
    groups = [numbers[p] for p in position]
    flat = [index for mine in starts for index in mine]
    if not flat:
        return [(Refinement(starts=[], evaluations=0, seconds=0.0), np.empty(0, dtype=int)) for _ in problems]
    base = SearchProblem(shared.space, settings, problems[0].h_held)

    def evaluate(round_starts: list[int], points: list[dict]) -> list[Entry]:
        return [entry_at(entry, shared.limits[groups[s]], shared.spaces[groups[s]].spec_names)
                for s, entry in zip(round_starts, base.entries(points))]

    stops = _GroupStops(groups)
    lockstep = settings.minimizer == "COBYLA"
    rounds = Lockstep(base, len(flat), stops, evaluate) if lockstep else None
    say(f"step (e): {len(flat)} refinements of {len(problems)} points with {settings.minimizer}"
        + (" in one lockstep" if lockstep else ""))
    locals_ = [LocalProblem(problems[position[j]], rounds, j, stops) for j in range(len(flat))]
    budgets = [WARM_EVALUATIONS_PER_VARIABLE if index in warm else EVALUATIONS_PER_VARIABLE for index in flat]

    def solve(local: LocalProblem, start: dict, method: str, rho: float) -> dict:
        return constrained_minimum(local, start, method, rho, per_variable=budgets[local.start])

    found, stopped = run_minimisers(locals_, shared.base, flat, settings.minimizer,
                                    0.5 / max(settings.grid_points - 1, 1), rounds, solve)
    seconds = time.perf_counter() - clock
    out, j = [], 0
    for p, (k, mine) in enumerate(zip(numbers, starts)):
        view, begin = shared.view(k), shared.base.size
        records = []
        for i, index in enumerate(mine, 1 if first is None else first[p]):
            records.append(start_record(view, shared.spaces[k], index, locals_[j], found[j], stopped[j], i))
            j += 1
        shared.sync(view, k)
        out.append((Refinement(starts=records, evaluations=sum(r["evaluations"] for r in records), seconds=seconds),
                    np.arange(begin, shared.base.size)))
    return out

