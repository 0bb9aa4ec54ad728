"""Plain-data report and the optimised config of ``sspm optimize`` (no rendering library here): the
typed :class:`~sspm_cli.studies.optimize.OptimizeResult`'s ``to_dict()`` with the words people read
(each step's title, the tie-break's choice, what the global search guarantees).

The optimised design is written as a copy of the input config's data (after ``--set``) with only
``geometry`` replaced, floats in full precision (``repr``), so ``sspm evaluate`` of the file gives
bit-identical numbers; the ``final`` report is computed from that very text, parsed back.
"""

from __future__ import annotations

import copy

import yaml

from ..config.schema import Config
from ..config.load import parse_yaml, validate_config
from ..config.text import visible
from ..model.design import FIXED_H
from ..model.objectives import NEUTRAL, OBJECTIVES
from ..model.objectives import workspace_sample_count
from ..model.specs import QUANTITY
from ..studies.optimize import NEUTRAL_IN_STROKE, OptimizeResult, StepResult
from ..studies.optimize.answer import Answer, BindingSpec, FeasibleWithout
from ..studies.optimize.robustness import DEFAULT_WEIGHT_FACTOR, Robustness
from ..studies.optimize.violation import LeastViolation
from ..studies.optimize.evolution import EvolutionSearch
from ..studies.optimize.grid import ORDER_ALL, ORDER_BOUND, ORDER_EXACT, GridSearch
from .evaluate import evaluate_report

NEUTRAL_IN_STROKE_LABEL = "neutral strut length within limits.stroke"


def optimised_config_data(raw: dict, config: Config, point: dict) -> dict:
    """The input config's data with its geometry at ``point`` (r_b kept, r_a = n r_b, the held length
    kept) and the name ``<name> (optimised)``; every other section as given."""
    g = config.geometry
    held = "H" if g.constraint == FIXED_H else "L"
    data = copy.deepcopy(raw)
    data["name"] = f"{config.display_name} (optimised)"
    data["geometry"] = {"r_b": float(g.r_b), "r_a": float(point["n"] * g.r_b), "alpha": float(point["alpha"]),
                        "beta": float(point["beta"]), "h": float(point["h"]), "constraint": g.constraint,
                        held: float(getattr(g, held))}
    return data


class _Dumper(yaml.SafeDumper):
    """Sections as blocks, lists of numbers on one line (``inertia: [36.7, 40.0, 67.1]``)."""


_Dumper.add_representer(list, lambda dumper, value: dumper.represent_sequence(
    "tag:yaml.org,2002:seq", value, flow_style=True))


def optimised_config_text(data: dict, header: list[str]) -> str:
    """YAML text of ``data`` (PyYAML writes floats as ``repr``, which reads back exactly) under ``#``
    header lines."""
    body = yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=False, allow_unicode=True, width=100)
    return "".join(f"# {line}\n" for line in header) + body


def load_optimised(text: str, source: str) -> Config:
    """The optimised config from its YAML text, validated as ``sspm evaluate`` would load it."""
    return validate_config(parse_yaml(text, source), source)


def optimised_config(run: OptimizeResult, raw: dict, source: str, yaml_path) -> tuple[str, Config]:
    """The optimised design as a config: its YAML text (``raw``, the input's data after ``--set``, at
    the run's final point, under a header naming ``source`` and how to check the file at
    ``yaml_path``) and that text loaded back."""
    data = optimised_config_data(raw, run.config, run.final.point)
    # YAML comments: a name or path with a line break or control character must not end the comment
    header = [f"{visible(data['name'])}: written by sspm optimize from {visible(source)} (section 5.2, steps a-e).",
              f"Check it with: sspm evaluate {visible(yaml_path)}"]
    text = optimised_config_text(data, header)
    return text, load_optimised(text, str(yaml_path))


def spec_shortfalls(specs: dict) -> list[dict]:
    """The failing specs of a step's ``specs`` entry: name, value, required, relative margin."""
    return [{"spec": name, "label": NEUTRAL_IN_STROKE_LABEL if name == NEUTRAL_IN_STROKE else name,
             "value": entry["value"], "required": entry["required"], "margin": entry["margin"]}
            for name, entry in specs.items() if not entry["ok"]]


def optimize_report(run: OptimizeResult, start_report: dict, final_config: Config) -> dict:
    """The ``sspm optimize --json`` object (``files`` added by the caller)."""
    s = run.settings
    final_report = evaluate_report(final_config)
    last_specs = run.steps["e:final"]["specs"]
    binding = [name for name, entry in last_specs.items()
               if entry["ok"] and entry["margin"] is not None and entry["margin"] < 1e-3]
    verdict = ("all specifications met" if run.specs_ok and last_specs else
               "no specifications given" if not last_specs else
               "no design met every specification: " + "; ".join(
                   f"{f['label']} {_format(f['value'])} vs required {_format(f['required'])} "
                   f"(margin {100 * f['margin']:.3g} %)" if f["margin"] is not None else
                   f"{f['label']} cannot be computed" for f in spec_shortfalls(last_specs)))
    tie_break = run.steps["d"]["tie_break"]
    return ({} if run.answer is None else {"answer": answer_record(run)}) | {
        "name": run.config.display_name,
        "limb": run.config.limb,
        "struts": run.config.struts,
        "constraint": run.config.geometry.constraint,
        "settings": {"h": s.h, "alpha_beta": list(s.alpha_beta), "bounds": {k: list(v) for k, v in s.bounds.items()},
                     "threshold_deg": s.threshold, "resolution": s.resolution, "tie_break": s.tie_break,
                     "tie_break_used": tie_break["quantity"], "minimizer": s.minimizer,
                     "grid_points": s.grid_points, "grid_splits": s.grid_splits,
                     "full_evaluations": s.full_evaluations, "refine_starts": s.refine_starts,
                     "free": list(s.free), "objective": s.objective,
                     "weight_samples": run.config.optimize.weight_samples,
                     "objective_evaluations": s.objective_evaluations},
        "start": start_report,
        "final": final_report,
        "theta_start_deg": start_report["theta_deg"],
        "theta_final_deg": final_report["theta_deg"],
        "objective": run.objective["name"],
        "objective_label": run.objective["label"],
        "objective_about": run.objective["about"],
        "objective_value_deg": run.objective["value_deg"],
        "measures": run.objective["measures"],
        "steps": [step_record(step, run) for step in run.steps.values()],
        "search": run.search.to_dict() | {"guarantee": guarantee(run)},
        "at_bounds": run.at_bounds,
        "special_family": run.special_family,
        "specs_ok": run.specs_ok,
        "failing": spec_shortfalls(last_specs),
        "binding": binding,
        "verdict": verdict,
        "seconds": run.seconds,
    }


def _format(value) -> str:
    return "-" if value is None else f"{value:.4g}"


# ---------------------------------------------------------------------------------------------
# the words of the report

def step_title(step: StepResult, run: OptimizeResult) -> str:
    """What step ``step`` did, in words."""
    key = step.key
    if key == "a":
        return "limb type and joint weights"
    if key == "b":
        held = step["held"]
        return f"optimisation constraint: option {'a' if held == 'H' else 'b'} ({held} held)"
    if key.startswith("c:"):
        alpha0, beta0 = run.settings.alpha_beta
        params = step["free"]
        scanned = f"along {params[0]}" if len(params) == 1 else f"over ({', '.join(params)})"
        variant = key.split("-", 1)[1]
        return (f"theta {scanned} at alpha = {alpha0:g}, beta = {beta0:g} rad, h {variant}"
                + (f" at {run.start['h']:.6g} m" if variant == "held" else ""))
    if key == "d":
        return "theta over (alpha, beta): the optimal line alpha + beta = s*, split by the tie-break"
    if key == "e":
        return "step (e) specifications at the step (d) design"
    objective = OBJECTIVES[run.objective["name"]]
    return ("the answer: the best design evaluated in the run, split by the tie-break" if objective.split_free
            else f"the answer: the best design evaluated in the run by the {objective.label}")


def tie_break_choice(tie_break: dict) -> str:
    """How step (d) chose its split, in words."""
    if tie_break["applied"]:
        return f"best {tie_break['quantity'].replace('_', ' ')}"
    corner = tie_break["splits"][0]
    if corner["alpha"] == 0 and corner["beta"] == 0:
        return ("the corner alpha = beta = 0, the line's only point inside the bounds (the two struts of "
                "each pair share their joints there)")
    return "the line's only point inside the bounds"


def _inserted(data: dict, after: str, key: str, value) -> dict:
    """``data`` with ``key: value`` placed right after the key ``after``."""
    out = {}
    for name, item in data.items():
        out[name] = item
        if name == after:
            out[key] = value
    return out


def step_record(step: StepResult, run: OptimizeResult) -> dict:
    """A step of the ``--json`` report: its data with its title (and the tie-break's choice, the
    guarantee) in words."""
    data = step.to_dict()
    record = {"step": data.pop("step"), "title": step_title(step, run)} | data
    if step.key == "d":
        record["tie_break"] = _inserted(record["tie_break"], "applied", "choice", tie_break_choice(step["tie_break"]))
    if step.key == "e:final":
        record = _inserted(record, "at_bounds", "guarantee", guarantee(run))
    return record


def _ordinal(k: int) -> str:
    return f"{k}{'th' if 10 <= k % 100 <= 20 else {1: 'st', 2: 'nd', 3: 'rd'}.get(k % 10, 'th')}"


def _grid_resolution(grid: GridSearch) -> str:
    steps = ", ".join(f"{'alpha + beta' if name == 's' else name} {values[1] - values[0]:.3g}"
                      + (" m" if name == "h" else " rad" if name == "s" else "")
                      for name, values in grid.axes.items() if name != "f" and values.size > 1)
    return f"grid steps {steps}, {grid.axes['f'].size} splits per alpha + beta line"


def _first_pass(grid: GridSearch) -> str:
    if not grid.first_pass_cells:
        return ""
    where = f"at every {_ordinal(grid.stride)} point of each axis" if grid.stride > 1 else "at every point"
    return f"first every design of the grid {where} ({grid.first_pass_cells:,} cells), "


def _neutral_grid_claim(grid: GridSearch, specs: bool, resolution: str) -> str:
    if not specs:
        return f"least theta of the {grid.designs:,} grid designs ({resolution})"
    if grid.best is not None:
        return f"best of the {grid.designs:,} grid designs meeting every spec ({resolution})"
    if grid.exhausted:
        return (f"no grid design met every spec among the {grid.full_evaluations:,} of lowest theta "
                f"evaluated (optimize.full_evaluations; {grid.cells_passing_neutral:,} cells passed the "
                f"neutral-pose checks, {resolution})")
    return f"no design of the {grid.designs:,}-design grid meets every spec ({resolution})"


def _grid_order_words(grid: GridSearch) -> str:
    """How the grid stage took its cells, in words."""
    short = grid.objective.short
    if grid.order == ORDER_EXACT:
        return f"the cells in increasing {short}, the first design meeting every spec the best"
    if grid.order == ORDER_BOUND:
        return (f"the objective evaluated for {grid.objective_evaluations:,} designs, {_first_pass(grid)}then "
                f"in increasing theta at neutral, a lower bound of it (the neutral pose is a sample), "
                + ("until the best found was at most the next bound" if grid.closed else
                   "wherever it was below the best found, to the last cell"))
    assert grid.order == ORDER_ALL
    return (f"every one of the {grid.full_evaluations:,} grid designs that pass the neutral-pose and "
            f"clearance checks evaluated (no cheap bound)"
            + (f"; the grid taken at every {_ordinal(grid.stride)} point of each axis to fit the "
               f"{grid.budget_key} budget of {grid.budget_value:,}" if grid.stride > 1 else ""))


def grid_claim(grid: GridSearch, specs: bool) -> str:
    """What the grid stage guarantees, in words (``specs``: the config requires some)."""
    resolution = _grid_resolution(grid)
    if grid.objective is NEUTRAL:
        return _neutral_grid_claim(grid, specs, resolution)
    label = f"{grid.objective.short} ({grid.objective.label}, {grid.about})"
    meeting = " meeting every spec" if specs else ""
    if grid.exhausted:
        stop = (f"the {grid.budget_key} budget of {grid.budget_value:,} ran out after {grid.cells_evaluated:,} "
                f"of {grid.cells_passing_neutral:,} cells, {_first_pass(grid)}then in increasing theta at neutral")
        if grid.best is None:
            return f"no grid design{meeting} was found: {stop} ({resolution})"
        return (f"best by the {label} of the {grid.full_evaluations:,} grid designs evaluated, not necessarily "
                f"the grid's best: {stop}" + (f", the next bound {grid.next_bound:.4g} deg below the best found"
                                              if grid.next_bound is not None else "") + f" ({resolution})")
    if grid.best is None:
        return f"no design of the {grid.designs:,}-design grid meets every spec ({resolution})"
    return f"best of the {grid.designs:,} grid designs{meeting} by the {label}: {_grid_order_words(grid)} ({resolution})"


def evolution_claim(evolution: EvolutionSearch, specs: bool) -> str:
    """What differential evolution found, in words (no grid guarantee)."""
    found = "meeting every spec" if specs else ""
    what = (f"best design {found} found" if evolution.best is not None else "no design meeting every spec found")
    return (f"{what.replace('  ', ' ')} by differential evolution (SciPy, seed {evolution.seed}, "
            f"{evolution.evaluations:,} designs in {evolution.generations} generations of {evolution.population}, "
            f"every spec a constraint; a stochastic search: no grid guarantee)")


def guarantee(run: OptimizeResult) -> str:
    """One sentence of what the answer is guaranteed to be: the global stage's own claim, the
    refinement, and that the answer is the best design of the run by the objective."""
    search, settings = run.search, run.settings
    specs = bool(run.steps["e:final"]["specs"])
    stage = search.stage
    claim = grid_claim(stage, specs) if isinstance(stage, GridSearch) else evolution_claim(stage, specs)
    objective = OBJECTIVES[search.objective]
    neutral = objective is NEUTRAL
    starts = search.refinement.starts
    if starts:
        refined = (f", then refined locally with {settings.minimizer} from {len(starts)} start"
                   f"{'s' if len(starts) != 1 else ''} (every spec a constraint)")
    elif stage.best is not None and settings.refine_starts:
        refined = f"; {'theta' if neutral else objective.short} is zero up to round-off, so no refinement"
    else:
        refined = ""
    by = "" if neutral else f" by the {objective.short}"
    return f"{claim}{refined}; never worse{by} than any of the {search.designs_evaluated:,} designs evaluated in the run"



# ---------------------------------------------------------------------------------------------
# the answer block: what the answer means, in words

def _names(names) -> str:
    names = list(names)
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def _deg(value) -> str:
    return "-" if value is None else f"{value:.4g} deg"


def answer_verdict(answer: Answer) -> str:
    """One line that says whether the answer is decoupled and feasible, and what limits it."""
    theta, threshold = answer.theta_deg, answer.threshold_deg
    head = (f"decoupled: theta {_deg(theta)} <= {threshold:g} deg" if answer.decoupled else
            f"not decoupled: theta {_deg(theta)} > {threshold:g} deg")
    if not answer.specs_given:
        return f"{head}; no specs given"
    if not answer.feasible:
        lowest = answer.least_violation
        least = "" if lowest is None else f" (least total violation found {lowest.violation:.3g})"
        return f"{head}; no design meets every spec: fails {_names(answer.limited_by)}{least}"
    if answer.binding:
        return f"{head}; limited by {_names(answer.limited_by)}"
    return f"{head}; every spec met, none binds (the least theta of the search space)"


def binding_words(entry: BindingSpec, answer: Answer) -> str:
    """What relaxing one binding spec buys, in words ("at most": a local re-solve from the answer)."""
    if entry.relaxed_limit is None:
        return f"{entry.spec} at its limit {entry.limit:g}: the stroke itself, not relaxed"
    what = "theta" if answer.objective == "neutral" else answer.objective
    value = entry.theta_deg_relaxed if answer.objective == "neutral" else entry.objective_deg_relaxed
    now = answer.theta_deg if answer.objective == "neutral" else answer.objective_deg
    gain = "" if value is None or now is None else f" ({value - now:+.3g} deg)"
    step = (f"a limit of 0: by its absolute step {entry.relax_step:g}{_unit(entry.spec)}"
            if entry.relax_step is not None else f"{100 * answer.relax_fraction:g} %")
    return (f"{entry.spec} relaxed from {entry.limit:.4g} to {entry.relaxed_limit:.4g} "
            f"({step}): {what} at most {_deg(value)}{gain}")


def _unit(spec: str) -> str:
    unit = QUANTITY[spec].unit if spec in QUANTITY else ""
    return f" {unit}" if unit else ""


def weights_about(robustness: Robustness) -> str:
    """Which joint-weight draws the robustness numbers are over, in words."""
    if robustness.weights_source == "tolerance.weights":
        return (f"{robustness.weight_samples:,} draws of tolerance.weights, {robustness.sampling}, seed "
                f"{robustness.seed} (the draws of sspm tolerance with that many samples and that seed)")
    return (f"no tolerance.weights in the config: {robustness.weight_samples:,} draws, each independent joint "
            f"weight log-uniform within a factor {DEFAULT_WEIGHT_FACTOR:g} of its nominal value (the limb "
            f"type's ties kept), seed {robustness.seed}")


def workspace_about(run: OptimizeResult) -> str:
    """What the workspace numbers are over, in words."""
    if run.answer is None or not run.answer.robustness.workspace:
        return "limits.stroke not given: no workspace numbers (give limits.stroke to get them)"
    return f"theta over the workspace samples of limits.stroke ({workspace_sample_count(run.config.p)} per design)"


def without_words(entry: FeasibleWithout) -> str:
    if entry.feasible:
        return f"without {entry.spec}: feasible, theta at most {_deg(entry.theta_deg)}"
    return (f"without {entry.spec}: no design of the {entry.searched:,} evaluated ({entry.re_solved:,} by a local "
            f"minimisation of the others' violation) meets the others (least violation of the others "
            f"{entry.violation_of_others:.3g})")


def least_violation_words(lowest: LeastViolation) -> str:
    how = ("every grid design of lower bound evaluated: the grid's least" if lowest.closed else
           f"the {lowest.budget:,}-design budget ran out first, not necessarily the grid's least")
    return (f"total violation {lowest.violation:.4g} at theta {_deg(lowest.theta_deg)}: the step (e) grid in "
            f"increasing violation bound ({lowest.evaluated:,} designs fully evaluated, {lowest.cells_taken:,} of "
            f"{lowest.cells:,} cells; {how}), then {len(lowest.refinement.starts)} refinements of the violation")


def answer_record(run: OptimizeResult) -> dict:
    """The report's ``answer``: the typed answer's data with its words."""
    answer = run.answer
    assert answer is not None
    data = answer.to_dict()
    data = {"verdict": answer_verdict(answer)} | data
    for record, entry in zip(data["binding"], answer.binding):
        record["words"] = binding_words(entry, answer)
    data["no_spec_binds"] = ("no spec binds: the answer is the unconstrained optimum of the search space"
                             if answer.feasible and answer.specs_given and not answer.binding else None)
    data["robustness"] |= {"weights_about": weights_about(answer.robustness), "workspace_about": workspace_about(run)}
    for record, entry in zip(data["feasible_without"], answer.feasible_without):
        record["words"] = without_words(entry)
    if answer.least_violation is not None:
        data["least_violation"]["words"] = least_violation_words(answer.least_violation)
    return data
