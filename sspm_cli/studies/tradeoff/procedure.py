"""``run_tradeoff``: ``sspm optimize`` at every limit of a front, the work shared (the package docstring)."""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from ...config.schema import Config
from ...model.objectives import NEUTRAL, OBJECTIVES
from ..optimize import Archive, at_bounds, best_of, best_split, design_point, DesignSpace, evaluate_into, \
    inside_space, line_splits, mechanism_drawing, meets_alone, objective_record, OptimizeResult, ORDER, \
    Refinement, refinement_starts, resolve_settings, SearchProblem, Settings, special_family, specs_entry, \
    StageResult, start_point, step_c, step_d, step_result, steps_a_b, tie_break_name, verified_best, \
    with_split
from ...config.schema import OPTIMIZE_TIE_BREAKS
from .limits import LimitAxis, TradeoffError, base_space, point_config, point_limits
from .refinement import refine_points
from .result import TradeoffPoint, TradeoffResult
from .shared import Shared, shared_grid

#: Refinement starts of the loosest point from its own grid (its best feasible design); every other
#: point starts from at most :data:`NEIGHBOUR_STARTS` of its looser points' answers.
OWN_STARTS = 1
NEIGHBOUR_STARTS = 1
#: A looser point's objective may exceed a tighter one's by this much (deg) before the front breaks
#: monotonicity (round-off of the answers' check alone).
MONOTONE_TOLERANCE_DEG = 1e-9


def _check(config: Config, settings: Settings) -> None:
    if settings.search != "grid":
        raise TradeoffError(f"{config.display_name}: sspm tradeoff shares the grid stage between points; "
                            f"set optimize.search: grid (not {settings.search})")
    objective = OBJECTIVES[settings.objective]
    if not (objective is NEUTRAL or objective.split_free):
        raise TradeoffError(f"optimize.objective {settings.objective}: sspm tradeoff needs an objective the grid "
                            f"takes in its own order (neutral or weights_p90)")


def _steps(config: Config, space: DesignSpace, settings: Settings, tie_note, archive: Archive, say):
    """Steps (a)-(d), once for every point (they do not depend on the specs): (steps, maps, the step (c)
    design carried on, the step (d) design)."""
    start = start_point(config)
    maps: dict = {}
    steps = {step.key: step for step in steps_a_b(config, space, start)}
    c_steps, variants = step_c(config, space, settings, start, maps, say)
    steps |= {step.key: step for step in c_steps}
    d_step, chosen = step_d(config, space, settings, variants[settings.h], tie_note, start, archive, maps, say)
    steps["d"] = d_step
    return steps, maps, variants[settings.h], archive.point(chosen)


def _looseness(axes: tuple[LimitAxis, ...], limits: list[dict]) -> list[int]:
    """The points from the loosest to the tightest (by the sum of each limit's rank, loosest 0)."""
    ranks = [{v: r for r, v in enumerate(sorted(a.values, reverse=not a.at_least))} for a in axes]
    return sorted(range(len(limits)), key=lambda k: sum(rank[limits[k][a.key]] for rank, a in zip(ranks, axes)))


def _looser(axes, limits: list[dict], j: int, k: int) -> bool:
    return j != k and all(a.looser(limits[j][a.key], limits[k][a.key]) for a in axes)


def _starts(shared: Shared, k: int, settings: Settings, h_held: float, axes, answers: dict,
            grid_bests: list) -> list[int]:
    """Point ``k``'s refinement starts (archive indices), or none when a looser point's answer meets its
    specs (then nothing it could find is better): its nearest looser point's answer (the largest
    objective among them), and its own grid best where that differs from the looser point's (a
    basin the looser limit did not reach first); the loosest point: its own grid best."""
    view = shared.view(k)
    inside = inside_space(view, settings, h_held)
    looser = [j for j in answers if _looser(axes, shared.limits, j, k)]
    if settings.refine_starts == 0 or any(view.feasible()[answers[j]] for j in looser):
        return []
    nearest = sorted(looser, key=lambda j: -view.objective[answers[j]])[:NEIGHBOUR_STARTS]
    warm = list(dict.fromkeys(answers[j] for j in nearest))
    if warm and all(grid_bests[k] == grid_bests[j] for j in nearest):
        return warm  # the same grid best as the looser point's: its answer is the warm start of that basin
    own = Settings(section=settings.section.model_copy(update={"refine_starts": min(OWN_STARTS, settings.refine_starts)}),
                   bounds=settings.bounds)
    starts = refinement_starts(view, own, inside)
    return starts + [index for index in warm if index not in starts]


def _refine(shared: Shared, problems: list[SearchProblem], settings: Settings, h_held: float, axes, say,
            grid_bests: list, pool=None) -> list:
    """The refinements, loosest point first (:func:`_starts`), each warm-started from the answers found
    before it; with ``pool`` (:func:`~.parallel.refine_on`), the loosest point here and then every other
    point that needs a refinement at once, in parallel, each warm-started from the loosest answer."""
    records = [Refinement(starts=[], evaluations=0, seconds=0.0) for _ in problems]
    answers: dict[int, int] = {}
    order = _looseness(axes, shared.limits)

    def best(k: int) -> int:
        view = shared.view(k)
        return view.best(inside_space(view, settings, h_held))

    for position, k in enumerate(order):
        if pool is not None and position == 1:
            waiting = {j: _starts(shared, j, settings, h_held, axes, answers, grid_bests) for j in order[1:]}
            records = pool(shared, problems, {j: s for j, s in waiting.items() if s}, records, say)
            answers |= {j: best(j) for j in order[1:]}
            break
        starts = _starts(shared, k, settings, h_held, axes, answers, grid_bests)
        if starts:
            ((records[k], _),) = refine_points(shared, [problems[k]], [starts], lambda text: None, groups=[k],
                                               warm=frozenset(answers.values()))
        answers[k] = best(k)
    say(f"step (e): {sum(len(r.starts) for r in records)} refinements for "
        f"{sum(1 for r in records if r.starts)} of {len(problems)} points; the others take a looser point's answer")
    return records


def _answers(shared: Shared, settings: Settings, h_held: float) -> list[tuple[int, int]]:
    """Each point's answer (and its best design before the re-split), as ``sspm optimize`` takes it: the
    best design of the run, checked alone, re-split along its own alpha + beta line by the tie-break
    among the splits that do no worse; the lines of every point evaluated in one batch."""
    bests = []
    for k, space in enumerate(shared.spaces):
        view = shared.view(k)
        bests.append(verified_best(view, space, inside_space(view, settings, h_held)))
    designs = {}
    for best in sorted(set(bests)):
        point = shared.base.point(best)
        alpha, beta = line_splits(point["alpha"] + point["beta"], settings.bounds)
        if alpha.size > 1:
            designs[best] = with_split(point, alpha, beta)
    lines: dict[int, np.ndarray] = {}
    if designs:
        added = evaluate_into(shared.base, shared.space, {name: np.concatenate([d[name] for d in designs.values()])
                                                          for name in ORDER}, "final split")
        lines = dict(zip(designs, np.split(added, len(designs))))
    out = []
    for k, (best, space) in enumerate(zip(bests, shared.spaces)):
        if best not in lines:
            out.append((best, best))
            continue
        view = shared.view(k)
        indices = np.append(lines[best], best)
        v = view.violation()[indices]
        allowed = (v <= v[-1] + 1e-12) & np.isfinite(view.theta_deg[indices])
        final = int(indices[best_split(view.tie_value[indices], OPTIMIZE_TIE_BREAKS[space.tie], allowed)])
        out.append((final if final == best or meets_alone(view, space, final) else best, best))
    return out


def _point(shared: Shared, k: int, config: Config, settings: Settings, common: dict, grid, refinement) -> OptimizeResult:
    """Point ``k``'s answer and its record, as ``sspm optimize`` gives them."""
    space, start, h_held = shared.spaces[k], common["start"], common["start"]["h"]
    view = shared.view(k)
    final_index, best = common["answers"][k]
    final = view.point(final_index)
    specs = specs_entry(space, final)
    failing = [name for name, entry in specs.items() if not entry["ok"]]
    d_specs = specs_entry(space, common["d_point"])
    steps = dict(common["steps"]) | {"e": step_result("e", space, common["d_point"], specs=d_specs, failing=[
        name for name, entry in d_specs.items() if not entry["ok"]])}
    bounds_hit, families = at_bounds(final, settings), special_family(space, final)
    inside = inside_space(view, settings, h_held)
    inside = inside[inside < common["procedure_designs"]]  # the designs of steps (c), (d) and the start
    procedure = view.best(inside) if inside.size else None
    refined = view.best(common["refined"][k]) if common["refined"][k].size else None
    search = StageResult(method="grid", coordinates=tuple(settings.coordinates), stage=grid, refinement=refinement,
                         minimizer=settings.minimizer,
                         best={"procedure": best_of(view, procedure), "global": best_of(view, grid.best),
                               "refinement": best_of(view, refined), "final": best_of(view, final_index)},
                         designs_evaluated=view.size, objective=space.objective.name)
    key = tuple(final.values())
    if key not in common["objectives"]:  # the same for every point with this answer
        common["objectives"][key] = objective_record(space, start, final)
    objective = common["objectives"][key]
    steps["e:final"] = step_result("e:final", space, final, specs=specs, failing=failing, at_bounds=bounds_hit,
                                   origin=view.origin[best], special_family=families, objective=objective["name"],
                                   objective_deg=objective["value_deg"])
    return OptimizeResult(config=config, settings=settings, start=start, steps=steps, maps=common["maps"],
                          final=design_point(config, view, final_index), specs_ok=not failing,
                          failing=tuple(failing), search=search, at_bounds=tuple(bounds_hit),
                          special_family=tuple(families), objective=objective,
                          drawings={"before": mechanism_drawing(space, start), "after": mechanism_drawing(space, final)},
                          seconds=common["seconds"])


def monotonicity_breaks(axes: tuple[LimitAxis, ...], points: list[TradeoffPoint]) -> list[dict]:
    """Every pair of points where the looser one (as loose or looser on every axis) has a worse answer:
    infeasible where the tighter one is feasible, or a larger objective."""
    breaks = []
    for tight in points:
        for loose in points:
            if loose is tight or not all(a.looser(loose.limits[a.key], tight.limits[a.key]) for a in axes):
                continue
            worse = (tight.feasible and not loose.feasible) or (
                tight.feasible and loose.feasible and (loose.objective_deg or 0.0) > (tight.objective_deg or 0.0)
                + MONOTONE_TOLERANCE_DEG)
            if worse:
                breaks.append({"looser": dict(loose.limits), "tighter": dict(tight.limits),
                               "looser_deg": loose.objective_deg, "tighter_deg": tight.objective_deg})
    return breaks


def _loosest(axes: tuple[LimitAxis, ...], limits: list[dict]) -> int:
    target = {axis.key: axis.loosest for axis in axes}
    return limits.index(target)


def run_tradeoff(config: Config, axes: tuple[LimitAxis, ...], progress: Callable[[str], None] | None = None,
                 pool: Callable | None = None) -> TradeoffResult:
    """``sspm optimize`` of ``config`` at every point of the limits ``axes`` (one or two specs), the
    steps (a)-(d), the grid stage and the refinements shared (package docstring); ``pool``
    (:func:`~.parallel.refine_on` a Dask client): the points' refinements in parallel."""
    say = progress or (lambda text: None)
    clock, stages = time.perf_counter(), {}
    settings = resolve_settings(config)
    _check(config, settings)
    limits = point_limits(axes)
    configs = [point_config(config, point) for point in limits]
    tie, tie_note = tie_break_name(config, settings)
    spaces = [DesignSpace.from_config(c, tie) for c in configs]
    shared = Shared(Archive(), base_space(DesignSpace.from_config(config, tie), axes), limits, spaces)
    start = start_point(config)
    steps, maps, carried, d_point = _steps(config, shared.space, settings, tie_note, shared.base, say)
    for name, point in (("start", start), ("c", carried)):
        evaluate_into(shared.base, shared.space, {key: [point[key]] for key in ORDER}, name)
    procedure_designs = shared.base.size
    stages["steps_a_d"] = time.perf_counter() - clock
    problems = [SearchProblem(space, settings, start["h"]) for space in spaces]
    grids = shared_grid(shared, problems[_loosest(axes, limits)], say)
    stages["grid"] = time.perf_counter() - clock - sum(stages.values())
    refinements = _refine(shared, problems, settings, start["h"], axes, say, [grid.best for grid in grids], pool)
    stages["refinement"] = time.perf_counter() - clock - sum(stages.values())
    refined = [np.flatnonzero([o.startswith("refinement") for o in shared.base.origin])] * len(limits)
    common = {"start": start, "steps": steps, "maps": maps, "d_point": d_point, "refined": refined,
              "procedure_designs": procedure_designs, "seconds": time.perf_counter() - clock, "objectives": {},
              "answers": _answers(shared, settings, start["h"])}
    runs = [_point(shared, k, configs[k], settings, common, grids[k], refinements[k]) for k in range(len(limits))]
    stages["answers"] = time.perf_counter() - clock - sum(stages.values())
    points = [TradeoffPoint(limits=point, run=run) for point, run in zip(limits, runs)]
    own = config.specs.required()
    return TradeoffResult(config=config, axes=axes, points=tuple(points),
                          own_limits={axis.key: own.get(axis.key) for axis in axes}, threshold_deg=settings.threshold,
                          objective=settings.objective, breaks=tuple(monotonicity_breaks(axes, points)),
                          designs_evaluated=shared.base.size, seconds=time.perf_counter() - clock, stages=stages)
