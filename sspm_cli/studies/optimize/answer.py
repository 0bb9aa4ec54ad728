"""The answer of ``sspm optimize`` as a designer reads it (:class:`Answer`, ``run.answer``): is the
answer decoupled (theta <= ``optimize.threshold``), does it meet every spec, what each binding spec
costs (the answer re-optimised with that one limit relaxed by ``optimize.relax_fraction``), how robust
theta is (over the workspace and random joint weights, beside the start design), and, when no design
meets every spec, the failing specs, the least-violation design of a global stage of its own
(:mod:`.violation`) and whether dropping each failing spec alone makes the problem feasible.  Data
only: the words are :mod:`sspm_cli.reports.optimize`'s."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass


from ...config.schema import Config
from ...plain_data import finite_or_none
from .archive import Archive
from .problem import SearchProblem
from .relax import BINDING_MARGIN, Resolve, relax_step, relaxed_limit, resolve_all
from .robustness import Robustness, robustness
from .violation import LeastViolation, least_violation, ranked_without


#: Private, for benchmarks/bench_answer.py only: ``off`` skips the answer's re-solves and its
#: least-violation stage (the rest of the answer block is cheap), so a whole run can be timed without them.
BENCH_SWITCH = "_SSPM_BENCH_ANSWER"


@dataclass(frozen=True)
class BindingSpec:
    """A spec met at its limit by the answer, and the answer re-optimised with that limit relaxed:
    by ``optimize.relax_fraction`` of the limit, or for a limit of 0 by the quantity's absolute
    ``relax_step`` (``relaxed_limit`` None: the neutral strut length inside an absolute stroke, nothing
    re-solved).  The re-solve is local, from the answer: its theta is an upper bound of the relaxed
    problem's optimum."""

    spec: str
    limit: float
    margin: float
    relaxed_limit: float | None
    theta_deg_relaxed: float | None
    objective_deg_relaxed: float | None
    design: dict | None
    evaluations: int
    relax_step: float | None = None

    def to_dict(self) -> dict:
        return {"spec": self.spec, "limit": self.limit, "margin": self.margin, "relaxed_limit": self.relaxed_limit,
                "relax_step": self.relax_step,
                "theta_deg_relaxed": self.theta_deg_relaxed, "objective_deg_relaxed": self.objective_deg_relaxed,
                "design": self.design, "evaluations": self.evaluations, "upper_bound": True}


@dataclass(frozen=True)
class Shortfall:
    """A spec the answer fails: its value, limit and shortfall (the violation it adds: minus its
    relative margin; None where it cannot be computed)."""

    spec: str
    value: float | None
    limit: float
    shortfall: float | None

    def to_dict(self) -> dict:
        return {"spec": self.spec, "value": self.value, "limit": self.limit, "shortfall": self.shortfall}


@dataclass(frozen=True)
class FeasibleWithout:
    """Whether dropping ``spec`` alone makes the problem feasible: the run's designs (the search's and
    the least-violation stage's) re-ranked without it, then re-solved, warm-started (:func:`_feasible_without`).
    ``feasible`` when a design meeting every other spec was found: then ``design``, its theta and
    objective are the best such design after a local re-solve (upper bounds of the optimum without
    ``spec``); else the design violating the others least (``violation_of_others``, after a local
    minimisation of that violation).  ``searched``: the designs looked at, ``re_solved`` of them by the
    re-solves."""

    spec: str
    feasible: bool
    theta_deg: float | None
    objective_deg: float | None
    design: dict | None
    violation_of_others: float
    searched: int
    re_solved: int = 0

    def to_dict(self) -> dict:
        return {"spec": self.spec, "feasible": self.feasible, "theta_deg": self.theta_deg,
                "objective_deg": self.objective_deg, "design": self.design,
                "violation_of_others": self.violation_of_others, "searched": self.searched,
                "re_solved": self.re_solved}


@dataclass(frozen=True)
class Answer:
    """What the run's answer means (module docstring)."""

    theta_deg: float | None
    threshold_deg: float
    decoupled: bool
    feasible: bool
    objective: str
    objective_deg: float | None
    specs_given: bool
    binding: tuple[BindingSpec, ...]
    relax_fraction: float
    robustness: Robustness
    violation: float
    failing: tuple[Shortfall, ...] = ()
    least_violation: LeastViolation | None = None
    feasible_without: tuple[FeasibleWithout, ...] = ()
    seconds: float = 0.0

    @property
    def limited_by(self) -> tuple[str, ...]:
        """The specs that hold the answer back: the binding ones, else the failing ones."""
        return tuple(b.spec for b in self.binding) if self.feasible else tuple(f.spec for f in self.failing)

    def to_dict(self) -> dict:
        return {"theta_deg": self.theta_deg, "threshold_deg": self.threshold_deg, "decoupled": self.decoupled,
                "feasible": self.feasible, "objective": self.objective, "objective_deg": self.objective_deg,
                "binding": [b.to_dict() for b in self.binding], "relax_fraction": self.relax_fraction,
                "robustness": self.robustness.to_dict(), "violation": self.violation,
                "failing": [f.to_dict() for f in self.failing],
                "least_violation": None if self.least_violation is None else self.least_violation.to_dict(),
                "feasible_without": [f.to_dict() for f in self.feasible_without], "seconds": self.seconds}


def _binding(problem: SearchProblem, final: dict, specs: dict, fraction: float) -> tuple[BindingSpec, ...]:
    """Every spec met with a margin below :data:`BINDING_MARGIN`, each relaxed alone and re-solved
    from the answer (all in one lockstep)."""
    required = problem.space.required
    names = [name for name, entry in specs.items()
             if entry["ok"] and entry["margin"] is not None and entry["margin"] < BINDING_MARGIN]
    relaxed = {name: relaxed_limit(name, float(specs[name]["required"]), fraction) for name in names}
    solved = [name for name in names if relaxed[name] is not None]
    found: dict[str, Resolve] = dict(zip(solved, resolve_all(
        problem, [(required | {name: relaxed[name]}, final) for name in solved])))
    out = []
    for name in names:
        result = found.get(name)
        out.append(BindingSpec(spec=name, limit=float(specs[name]["required"]), margin=float(specs[name]["margin"]),
                               relaxed_limit=relaxed[name], relax_step=relax_step(name, float(specs[name]["required"])),
                               theta_deg_relaxed=None if result is None else result.theta_deg,
                               objective_deg_relaxed=None if result is None else result.objective_deg,
                               design=None if result is None else result.point,
                               evaluations=0 if result is None else result.evaluations))
    return tuple(out)


def _shortfalls(specs: dict) -> tuple[Shortfall, ...]:
    return tuple(Shortfall(spec=name, value=entry["value"], limit=float(entry["required"]),
                           shortfall=None if entry["margin"] is None else max(0.0, -float(entry["margin"])))
                 for name, entry in specs.items() if not entry["ok"])


def _feasible_without(problem: SearchProblem, archives: list[Archive], others: dict, hunted: dict,
                      ranked: dict) -> tuple[FeasibleWithout, ...]:
    """For each failing spec (``others``: its name -> the other specs' limits), whether dropping it
    alone makes the problem feasible.  The grid's full
    spec evaluation does not depend on which specs are constraints, so the run's designs are re-ranked
    without it (``ranked``: :func:`~.violation.ranked_without`); where none meets the others, their
    total violation was minimised from the least violating one (``hunted``, in the least-violation
    stage's lockstep, each stopping once it meets them); where a design meets them, the objective is
    minimised from the best such design with the others as constraints (warm started, one lockstep):
    the theta reached is an upper bound of the optimum without that spec."""
    starts = {spec: found[1] for spec, found in ranked.items() if found[0]}
    starts |= {spec: found.point for spec, found in hunted.items() if found.point is not None}
    solved = dict(zip(starts, resolve_all(problem, [(others[spec], point) for spec, point in starts.items()])))
    searched = sum(archive.size for archive in archives)
    out = []
    for spec in others:
        extra = sum(r.evaluations for r in (hunted.get(spec), solved.get(spec)) if r is not None)
        result, hunt = solved.get(spec), hunted.get(spec)
        if result is not None and result.point is not None:
            point, least, theta, objective = result.point, 0.0, result.theta_deg, result.objective_deg
        elif hunt is not None and hunt.violation < ranked[spec][2]:
            point, least, theta, objective = hunt.least, hunt.violation, hunt.least_theta_deg, hunt.least_objective_deg
        else:
            _, point, least, theta, objective = ranked[spec]
        out.append(FeasibleWithout(spec=spec, feasible=spec in starts, theta_deg=theta, objective_deg=objective,
                                   design=point, violation_of_others=least, searched=searched + extra,
                                   re_solved=extra))
    return tuple(out)


def make_answer(config: Config, problem: SearchProblem, archive: Archive, start: dict, final_index: int,
                specs: dict, say) -> Answer:
    """The :class:`Answer` of a run whose answer is the archive's design ``final_index`` (its specs
    ``specs``, as :func:`~.steps.specs_entry` gives them)."""
    clock = time.perf_counter()
    settings = problem.settings
    final = archive.point(final_index)
    theta = finite_or_none(archive.theta_deg[final_index])
    feasible = all(entry["ok"] for entry in specs.values())
    fraction = settings.relax_fraction
    # private: benchmarks/bench_answer.py times whole runs without the answer's searches
    searches = os.environ.get(BENCH_SWITCH) != "off"
    binding = _binding(problem, final, specs, fraction) if feasible and searches else ()
    failing = () if feasible else _shortfalls(specs)
    lowest: LeastViolation | None = None
    without: tuple[FeasibleWithout, ...] = ()
    if not feasible and searches:
        others = {f.spec: {name: limit for name, limit in problem.space.required.items() if name != f.spec}
                  for f in failing}
        lowest, extra, hunted = least_violation(problem, final, say, (archive,), others)
        ranked = {spec: ranked_without([archive, extra], list(rest)) for spec, rest in others.items()}
        without = _feasible_without(problem, [archive, extra], others, hunted, ranked)
    return Answer(theta_deg=theta, threshold_deg=float(settings.threshold),
                  decoupled=theta is not None and theta <= settings.threshold, feasible=feasible,
                  objective=problem.space.objective.name, objective_deg=finite_or_none(archive.objective[final_index]),
                  specs_given=bool(specs), binding=binding, relax_fraction=fraction,
                  robustness=robustness(config, problem.space, start, final),
                  violation=float(archive.violation()[final_index]), failing=failing, least_violation=lowest,
                  feasible_without=without, seconds=time.perf_counter() - clock)

