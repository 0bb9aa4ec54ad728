"""``run_optimize``: steps (a)-(e) of section 5.2 on one config (the package docstring), and the answer:
the best design evaluated in the run, checked alone, split by the tie-break (or the best of its own
line by a split-dependent objective)."""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from ...config.schema import Config
from ...model.evaluate import evaluate
from ...model.families import FAMILIES, FAMILY_TOLERANCE, family_residuals
from ...model.objectives import OBJECTIVES
from ...plain_data import finite_or_none
from . import evolution, grid
from . import progress
from .evolution import EvolutionSearch
from .grid import GridSearch
from .answer import make_answer
from .archive import Archive, evaluate_into
from .problem import SearchProblem
from .refine import refine, refinement_starts
from .regions import failing_regions
from .result import DesignPoint, OptimizeResult, StageResult
from .settings import ORDER, Settings, line_splits, point_config, resolve_settings, start_point
from .space import DesignSpace, tie_break_name
from .steps import mechanism_drawing, resplit, specs_entry, step_c, step_d, step_result, steps_a_b, with_split

#: Feasible designs, least objective first, checked alone before one is the answer.
VERIFY_CANDIDATES = 8
#: The global search of each ``optimize.search``: ``run(problem, archive, progress)``.
SEARCHES: dict[str, Callable[[SearchProblem, Archive, Callable[[str], None]], GridSearch | EvolutionSearch]] = {
    "grid": grid.run, "differential_evolution": evolution.run}


def at_bounds(point: dict, settings: Settings) -> list[str]:
    """The free parameters of ``point`` that lie on a bound of ``optimize.bounds``, in words."""
    out = []
    for name in settings.free:
        low, high = settings.bounds[name]
        tolerance = 1e-9 * (high - low)
        for value, side in ((low, "lower"), (high, "upper")):
            if abs(point[name] - value) <= tolerance:
                out.append(f"{name} = {value:.6g} ({side} bound)")
    return out


def meets_alone(archive: Archive, space: DesignSpace, index: int) -> bool:
    """Whether the design meets every spec when evaluated alone, as its optimised config will be."""
    return all(entry["ok"] for entry in specs_entry(space, archive.point(index)).values())


def verified_best(archive: Archive, space: DesignSpace, among: np.ndarray) -> int:
    """:meth:`Archive.best` among ``among``, checked alone: a design evaluated in a batch can differ from
    its evaluation alone in the last digit (sums over workspace samples), so a margin of +1e-17 in the
    batch may be -1e-17 in the optimised config; the next feasible design is taken then."""
    for index in archive.ranked(among)[:VERIFY_CANDIDATES]:
        if meets_alone(archive, space, int(index)):
            return int(index)
    return archive.best(among)


def special_family(space: DesignSpace, point: dict) -> list[dict]:
    """The exact-zero families (:mod:`sspm_cli.model.families`) the design at ``point`` belongs to, with
    their residuals and what they mean."""
    design = space.design({name: [point[name]] for name in ORDER})
    result = evaluate(design, parts=False)
    residuals = family_residuals(result.K_unit, result.B, design.L)
    return [{"family": name, "residual": float(residuals[name][0]), "note": FAMILIES[name]}
            for name in FAMILIES if residuals[name][0] < FAMILY_TOLERANCE]


def inside_space(archive: Archive, settings: Settings, h_held: float) -> np.ndarray:
    """Archive indices of the designs inside the search space (bounds, and h held where it is)."""
    ok = np.ones(archive.size, dtype=bool)
    for name in ("n", "alpha", "beta") + (("h",) if settings.h == "free" else ()):
        low, high = settings.bounds[name]
        slack = 1e-12 * (high - low)
        ok &= (archive.points[name] >= low - slack) & (archive.points[name] <= high + slack)
    if settings.h != "free":
        ok &= archive.points["h"] == h_held
    return np.flatnonzero(ok)


def objective_record(space: DesignSpace, start: dict, final: dict) -> dict:
    """The objective minimised and its value at the answer, and every objective this config can
    compute at the start and at the answer (each design alone)."""
    measures = {}
    for name in space.measurable():
        values = [float(space.measure(name, space.design({key: [point[key]] for key in ORDER}))[0])
                  for point in (start, final)]
        measures[name] = {"label": OBJECTIVES[name].label, "start_deg": finite_or_none(values[0]),
                          "final_deg": finite_or_none(values[1])}
    name = space.objective.name
    return {"name": name, "label": space.objective.label, "about": space.about(),
            "value_deg": measures[name]["final_deg"], "measures": measures}


def _answer(archive: Archive, space: DesignSpace, settings: Settings, h_held: float) -> tuple[int, int]:
    """The answer's archive index and the best design's before its re-split: the best design of the
    run, checked alone; re-split by the tie-break where the objective does not depend on the split,
    else the best of every split of its own alpha + beta line."""
    best = verified_best(archive, space, inside_space(archive, settings, h_held))
    if space.objective.split_free:
        final_index = resplit(archive, space, best, settings, "final split")
        if final_index != best and not meets_alone(archive, space, final_index):
            final_index = best
        return final_index, best
    point = archive.point(best)
    evaluate_into(archive, space, with_split(point, *line_splits(point["alpha"] + point["beta"], settings.bounds)),
                  "final split")
    best = verified_best(archive, space, inside_space(archive, settings, h_held))
    return best, best


def best_of(archive: Archive, index: int | None) -> dict | None:
    """The record of the archive's design ``index`` in a stage's ``best`` (None: no design)."""
    return None if index is None else {"point": archive.point(index),
                                       "theta_deg": finite_or_none(archive.theta_deg[index]),
                                       "objective_deg": finite_or_none(archive.objective[index]),
                                       "violation": float(archive.violation()[index]), "origin": archive.origin[index]}


def design_point(config: Config, archive: Archive, index: int) -> DesignPoint:
    """The archive's design ``index`` as the run's typed :class:`DesignPoint`, with its config."""
    point = archive.point(index)
    return DesignPoint(**point, theta_deg=finite_or_none(archive.theta_deg[index]),
                       objective_deg=finite_or_none(archive.objective[index]),
                       margins={name: finite_or_none(m[index]) for name, m in archive.margins.items()},
                       config=point_config(config, point))


def _procedure(config: Config, space: DesignSpace, settings: Settings, tie_note, archive: Archive, say):
    """Steps (a)-(d) and the step (e) specs of the step (d) design: (steps, maps, the step (c) design
    carried on)."""
    start = start_point(config)
    maps: dict = {}
    steps = steps_a_b(config, space, start)
    c_steps, variants = step_c(config, space, settings, start, maps, say)
    carried = variants[settings.h]
    d_step, chosen = step_d(config, space, settings, carried, tie_note, start, archive, maps, say)
    d_point = archive.point(chosen)
    d_specs = specs_entry(space, d_point)
    d_failing = [name for name, entry in d_specs.items() if not entry["ok"]]
    steps += c_steps + [d_step, step_result("e", space, d_point, specs=d_specs, failing=d_failing)]
    progress.search_e(say, d_failing)
    return steps, maps, carried


def run_optimize(config: Config, progress: Callable[[str], None] | None = None) -> OptimizeResult:
    """Steps (a)-(e) of section 5.2 on ``config``, step (e) as the global search and refinement of the
    package docstring."""
    say = progress or (lambda text: None)
    clock = time.perf_counter()
    settings = resolve_settings(config)
    tie, tie_note = tie_break_name(config, settings)
    space = DesignSpace.from_config(config, tie)
    start = start_point(config)
    h_held = start["h"]
    archive = Archive()
    steps, maps, carried = _procedure(config, space, settings, tie_note, archive, say)
    # the procedure's own designs are candidates too (those inside the search space)
    evaluate_into(archive, space, {name: [start[name]] for name in ORDER}, "start")
    evaluate_into(archive, space, {name: [carried[name]] for name in ORDER}, "c")
    procedure = archive.best(inside_space(archive, settings, h_held))
    problem = SearchProblem(space, settings, h_held)
    stage = SEARCHES[settings.search](problem, archive, say)
    refinement = refine(problem, archive, refinement_starts(archive, settings, inside_space(archive, settings, h_held)), say)
    refined = (archive.best(np.flatnonzero([o.startswith("refinement") for o in archive.origin]))
               if refinement.starts else None)
    final_index, best = _answer(archive, space, settings, h_held)
    final = archive.point(final_index)
    specs = specs_entry(space, final)
    failing = [name for name, entry in specs.items() if not entry["ok"]]
    bounds_hit, families = at_bounds(final, settings), special_family(space, final)
    search = StageResult(method=settings.search, coordinates=tuple(settings.coordinates), stage=stage,
                         refinement=refinement, minimizer=settings.minimizer,
                         best={"procedure": best_of(archive, procedure), "global": best_of(archive, stage.best),
                               "refinement": best_of(archive, refined), "final": best_of(archive, final_index)},
                         designs_evaluated=archive.size, objective=space.objective.name)
    objective = objective_record(space, start, final)
    answer = make_answer(config, problem, archive, start, final_index, specs, say)
    alpha0, beta0 = settings.alpha_beta
    regions = failing_regions(space, maps, {"n": carried["n"], "h": carried["h"], "alpha": alpha0, "beta": beta0},
                              {"n": carried["n"], "h": carried["h"], "alpha": 0.0, "beta": 0.0})
    steps.append(step_result("e:final", space, final, specs=specs, failing=failing, at_bounds=bounds_hit,
                             origin=archive.origin[best], special_family=families, objective=objective["name"],
                             objective_deg=objective["value_deg"]))
    return OptimizeResult(config=config, settings=settings, start=start, steps={step.key: step for step in steps},
                          maps=maps, final=design_point(config, archive, final_index), specs_ok=not failing,
                          failing=tuple(failing), search=search, at_bounds=tuple(bounds_hit),
                          special_family=tuple(families), objective=objective,
                          drawings={"before": mechanism_drawing(space, start), "after": mechanism_drawing(space, final)},
                          seconds=time.perf_counter() - clock, answer=answer, regions=regions)
