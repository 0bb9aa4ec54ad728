"""What ``sspm optimize`` computed, as frozen dataclasses (:class:`OptimizeResult` and its parts), each
with ``to_dict()``: the plain data of the ``--json`` report, which :mod:`sspm_cli.reports.optimize`
completes with its words (step titles, the guarantee, the tie-break's choice)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

from ...config.schema import Config
from .answer import Answer
from .evolution import EvolutionSearch
from .grid import GridSearch
from .refine import Refinement
from .settings import ORDER, Settings

#: The steps of a run, in order (``c`` in both of the paper's variants, ``e:final`` the answer).
STEP_KEYS = ("a", "b", "c:h-free", "c:h-held", "d", "e", "e:final")


@dataclass(frozen=True)
class DesignPoint:
    """One design of the run: its parameters, theta (deg, eq. 17), the objective (deg), every required
    spec's relative margin (>= 0 when met, None where it cannot be computed) and its config."""

    n: float
    h: float
    alpha: float
    beta: float
    theta_deg: float | None
    objective_deg: float | None
    margins: Mapping[str, float | None]
    config: Config

    @property
    def point(self) -> dict:
        """(n, h, alpha, beta) as a dict."""
        return {name: getattr(self, name) for name in ORDER}

    def to_dict(self) -> dict:
        return {"point": self.point, "theta_deg": self.theta_deg, "objective_deg": self.objective_deg,
                "margins": dict(self.margins)}


@dataclass(frozen=True)
class StepResult:
    """One step of the procedure: its key (``"a"`` ... ``"e:final"``), the design it arrives at (its
    parameters, theta, delta and each part's theta) and what the step found (``details``)."""

    key: str
    params: Mapping[str, float]
    theta_deg: float
    delta: float
    theta_parts_deg: Mapping[str, float]
    details: Mapping = field(default_factory=dict)

    def __getitem__(self, name: str):
        """A detail of the step by name (``step["specs"]``)."""
        return self.details[name]

    def __contains__(self, name: object) -> bool:
        return name in self.details

    def to_dict(self) -> dict:
        return {"step": self.key, "params": dict(self.params), "theta_deg": self.theta_deg, "delta": self.delta,
                "theta_parts_deg": dict(self.theta_parts_deg)} | dict(self.details)


@dataclass(frozen=True)
class StageResult:
    """Step (e)'s global search and refinement: the method, the search coordinates, the global stage
    (grid or differential evolution), the refinement, the best design of each part of the run,
    how many designs the run evaluated, and the objective's name."""

    method: str
    coordinates: tuple
    stage: GridSearch | EvolutionSearch
    refinement: Refinement
    minimizer: str
    best: Mapping[str, dict | None]      # "procedure", "global", "refinement", "final"
    designs_evaluated: int
    objective: str

    @property
    def stage_key(self) -> str:
        return "grid" if isinstance(self.stage, GridSearch) else "evolution"

    def to_dict(self) -> dict:
        r = self.refinement
        return {"method": self.method, "coordinates": list(self.coordinates), self.stage_key: self.stage.to_dict(),
                "refinement": {"minimizer": self.minimizer, "starts": r.starts, "evaluations": r.evaluations,
                               "seconds": r.seconds},
                "best": dict(self.best), "designs_evaluated": self.designs_evaluated, "objective": self.objective}


@dataclass(frozen=True)
class OptimizeResult:
    """Everything ``sspm optimize`` computed: the config and its resolved settings, the start point,
    every step by key (:data:`STEP_KEYS`), the maps of steps (c) and (d), the answer (:attr:`final`),
    the search, and the objective at the start and at the answer."""

    config: Config
    settings: Settings
    start: Mapping[str, float]
    steps: Mapping[str, StepResult]
    maps: Mapping
    final: DesignPoint
    specs_ok: bool
    failing: tuple
    search: StageResult
    at_bounds: tuple
    special_family: tuple
    objective: Mapping                   # name, label, about, value_deg, measures
    drawings: Mapping                    # "before", "after": joint points and dimensions of the two designs
    seconds: float
    answer: Answer | None = None         # what the answer means (:mod:`.answer`)
    regions: Mapping = field(default_factory=dict)   # map key -> where its neutral-pose checks fail (:mod:`.regions`)

    def to_dict(self) -> dict:
        """The run's plain data: each entry is in ``sspm optimize --json``'s object with the same value
        (which adds the words and the evaluation reports)."""
        return {"objective": self.objective["name"], "objective_label": self.objective["label"],
                "objective_about": self.objective["about"], "objective_value_deg": self.objective["value_deg"],
                "measures": self.objective["measures"], "steps": [step.to_dict() for step in self.steps.values()],
                "search": self.search.to_dict(), "at_bounds": list(self.at_bounds),
                "special_family": list(self.special_family), "specs_ok": self.specs_ok, "seconds": self.seconds} | (
                    {} if self.answer is None else {"answer": self.answer.to_dict()})
