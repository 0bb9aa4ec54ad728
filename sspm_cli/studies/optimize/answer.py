"""The answer of ``sspm optimize`` as a designer reads it (:class:`Answer`, ``run.answer``): is the
answer decoupled (theta <= ``optimize.threshold``), does it meet every spec, what each binding spec
costs (the answer re-optimised with that one limit relaxed by ``optimize.relax_fraction``), how robust
theta is (over the workspace and random joint weights, beside the start design), and, when no design
meets every spec, the failing specs, the least-violation design of a global stage of its own
(:mod:`.violation`) and whether dropping each failing spec alone makes the problem feasible.  Data
only: the words are :mod:`sspm_cli.reports.optimize`'s."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ...config.schema import Config
from ...plain_data import finite_or_none
from .archive import Archive
from .problem import SearchProblem
from .relax import BINDING_MARGIN, Resolve, relaxed_limit, resolve_all
from .robustness import Robustness, robustness
from .space import violation
from .violation import LeastViolation, least_violation


@dataclass(frozen=True)
class BindingSpec:
    """A spec met at its limit by the answer, and the answer re-optimised with that limit relaxed
    (``relaxed_limit`` None: no relative step, nothing re-solved).  The re-solve is local, from the
    answer: its theta is an upper bound of the relaxed problem's optimum."""

    spec: str
    limit: float
    margin: float
    relaxed_limit: float | None
    theta_deg_relaxed: float | None
    objective_deg_relaxed: float | None
    design: dict | None
    evaluations: int

    def to_dict(self) -> dict:
        return {"spec": self.spec, "limit": self.limit, "margin": self.margin, "relaxed_limit": self.relaxed_limit,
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
    """Whether dropping ``spec`` alone makes the problem feasible, as far as the run's designs show:
    ``feasible`` when one of them meets every other spec (then ``design``, its theta and objective,
    upper bounds, are the least objective's of those), else the design violating the others least
    (``violation_of_others``); and how many designs were searched."""

    spec: str
    feasible: bool
    theta_deg: float | None
    objective_deg: float | None
    design: dict | None
    violation_of_others: float
    searched: int

    def to_dict(self) -> dict:
        return {"spec": self.spec, "feasible": self.feasible, "theta_deg": self.theta_deg,
                "objective_deg": self.objective_deg, "design": self.design,
                "violation_of_others": self.violation_of_others, "searched": self.searched}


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
                               relaxed_limit=relaxed[name],
                               theta_deg_relaxed=None if result is None else result.theta_deg,
                               objective_deg_relaxed=None if result is None else result.objective_deg,
                               design=None if result is None else result.point,
                               evaluations=0 if result is None else result.evaluations))
    return tuple(out)


def _shortfalls(specs: dict) -> tuple[Shortfall, ...]:
    return tuple(Shortfall(spec=name, value=entry["value"], limit=float(entry["required"]),
                           shortfall=None if entry["margin"] is None else max(0.0, -float(entry["margin"])))
                 for name, entry in specs.items() if not entry["ok"])


def _feasible_without(archives: list[Archive], required: dict, failing) -> tuple[FeasibleWithout, ...]:
    """For each failing spec, whether dropping it alone makes the problem feasible, as far as the run's
    designs (the search's and the least-violation stage's) show: the least objective among those
    meeting every other spec, else the least violation of the others."""
    out = []
    searched = sum(archive.size for archive in archives)
    for shortfall in failing:
        others = [name for name in required if name != shortfall.spec]
        best: tuple | None = None
        for archive in archives:
            if not archive.size:
                continue
            v = violation(archive.margins, others) if others else np.zeros(archive.size)
            value = np.where(np.isfinite(archive.objective) & (v == 0), archive.objective, np.inf)
            index = int(np.argmin(value)) if np.isfinite(value).any() else int(np.lexsort((archive.objective, v))[0])
            key = (0 if np.isfinite(value[index]) else 1, float(value[index]), float(v[index]))
            if best is None or key < best[0]:
                best = (key, archive, index)
        assert best is not None  # the run's archive holds its answer
        (missing, _, least), archive, index = best
        out.append(FeasibleWithout(spec=shortfall.spec, feasible=missing == 0,
                                   theta_deg=finite_or_none(archive.theta_deg[index]),
                                   objective_deg=finite_or_none(archive.objective[index]), design=archive.point(index),
                                   violation_of_others=least, searched=searched))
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
    binding = _binding(problem, final, specs, fraction) if feasible else ()
    failing = () if feasible else _shortfalls(specs)
    lowest: LeastViolation | None = None
    without: tuple[FeasibleWithout, ...] = ()
    if not feasible:
        lowest, extra = least_violation(problem, final, say)
        without = _feasible_without([archive, extra], problem.space.required, failing)
    return Answer(theta_deg=theta, threshold_deg=float(settings.threshold),
                  decoupled=theta is not None and theta <= settings.threshold, feasible=feasible,
                  objective=problem.space.objective.name, objective_deg=finite_or_none(archive.objective[final_index]),
                  specs_given=bool(specs), binding=binding, relax_fraction=fraction,
                  robustness=robustness(config, problem.space, start, final),
                  violation=float(archive.violation()[final_index]), failing=failing, least_violation=lowest,
                  feasible_without=without, seconds=time.perf_counter() - clock)

