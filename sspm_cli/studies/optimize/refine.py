"""Step (e), 2: the local refinement.  SciPy ``COBYLA`` (or ``COBYQA``) with every required spec as a
constraint (``margin >= 0``) from several starts; theta on its smooth epigraph ``min t_1 + t_2``,
``t_k >= +-G_k`` (:mod:`sspm_cli.model.epigraph`), any other objective as it is.  COBYLA's starts run
in lockstep threads (:class:`Lockstep`), one batch of designs per round; every point visited joins the
archive."""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass

import numpy as np

from ...model.epigraph import epigraph_constraints
from ...model.objectives import NEUTRAL
from ...plain_data import finite_or_none
from .archive import Archive, evaluate_into
from . import progress
from .problem import INVALID_OBJECTIVE_DEG, Entry, SearchProblem
from .settings import ORDER, Settings

#: The constrained minimiser asks for this much margin, so that its answer meets a spec, not nearly.
MARGIN_TARGET = 1e-6
#: Function evaluations of one constrained minimisation, per variable.
EVALUATIONS_PER_VARIABLE = 25
#: The constrained minimiser's final step (trust-region radius) in normalised coordinates.
REFINE_TOLERANCE = 1e-8
#: A feasible theta this small (deg) is zero up to round-off: the refinement is skipped.
ROUND_OFF_DEG = 1e-9

#: Two refinements whose points of one round are this close (the largest difference of a normalised
#: coordinate) have reached the same place: the later start stops and the earlier one finishes there.
MERGE_DISTANCE = 1e-4


class _Stopped(Exception):
    """Raised in a minimiser's callback to end that refinement early (:class:`Stops`)."""


#: A refinement's objective at most this (deg) is zero: theta's own round-off is about 1e-14 deg, and
#: the answers of the exact-zero families (docs/optimizer.md) are reached to this before any refinement stops.
SETTLED_DEG = 1e-12


def _settles(entry: Entry) -> bool:
    """True where an :class:`~.problem.Entry` meets every spec at objective zero
    (:data:`SETTLED_DEG`): nothing can do better (theta >= 0), so every refinement may stop."""
    return bool(np.all(entry.margin_vector >= 0.0) and entry.objective <= SETTLED_DEG)


class Stops:
    """When refinements end before their minimiser does: every one once a design meets every spec at
    objective zero (:func:`_settles`), and a start whose point of a round lies within
    :data:`MERGE_DISTANCE` of an earlier running start's.  The answer keeps every point visited, so
    stopping never loses a design; it saves the minimiser's steps and the evaluations (SciPy's COBYLA
    is pure Python: each step costs about as much as a round's evaluation)."""

    def __init__(self) -> None:
        self.reason: dict[int, str] = {}
        self.settled: str | None = None

    def check(self, start: int) -> None:
        """Raise :class:`_Stopped` where refinement ``start`` is to end."""
        if self.settled is not None or start in self.reason:
            raise _Stopped(self.settled or self.reason[start])

    def after(self, starts: list[int], u: list, entries: list) -> None:
        """Decide after a round: ``entries`` at the points ``u`` (normalised) of ``starts``."""
        settled = [k for k, entry in zip(starts, entries) if _settles(entry)]
        if settled and self.settled is None:
            self.settled = f"refinement {settled[0] + 1} met every spec at zero"
        for i, k in enumerate(starts):
            for j, uj in zip(starts[:i], u[:i]):
                if j not in self.reason and np.max(np.abs(np.asarray(u[i]) - np.asarray(uj))) <= MERGE_DISTANCE:
                    self.reason[k] = f"joined refinement {j + 1}"
                    break


class Lockstep:
    """The refinements from several starts in lockstep, one batch per round.

    Each start's minimiser runs in its own thread and, for a point it has not seen, waits in its
    callback until every start still running has asked for one (or finished); the round's points
    are then evaluated together (a batch of k designs costs little more than one).  A round holds
    the next new point of every running start, so its make-up, every number and every stop
    (:class:`Stops`, decided here, under the lock) do not depend on thread timing.
    """

    def __init__(self, problem: SearchProblem, running: int, stops: Stops, evaluate=None):
        self.problem, self.running, self.stops = problem, running, stops
        #: ``evaluate(starts, points) -> entries``: how a round is evaluated (default: the problem's
        #: :meth:`~.problem.SearchProblem.entries`; ``sspm tradeoff`` evaluates once for several limits)
        self.evaluate = evaluate or (lambda starts, points: problem.entries(points))
        self.condition = threading.Condition()
        self.pending: dict = {}
        self.done: dict = {}
        self.error: BaseException | None = None

    def ask(self, start: int, point: dict, u) -> tuple:
        with self.condition:
            self.stops.check(start)
            self.pending[start] = (point, u)
            self._maybe_evaluate()
            while start not in self.done and self.error is None:
                self.condition.wait()
            if self.error is not None:
                raise RuntimeError("another refinement failed") from self.error
            return self.done.pop(start)

    def finish(self) -> None:
        with self.condition:
            self.running -= 1
            self._maybe_evaluate()

    def _maybe_evaluate(self) -> None:
        if not self.pending or len(self.pending) < self.running:
            return
        starts = sorted(self.pending)
        try:
            entries = self.evaluate(starts, [self.pending[k][0] for k in starts])
        except BaseException as error:  # wake every waiting start: the run cannot go on
            self.error = error
            self.condition.notify_all()
            raise
        self.stops.after(starts, [self.pending[k][1] for k in starts], entries)
        self.pending.clear()
        self.done.update(zip(starts, entries))
        self.condition.notify_all()


class LocalProblem:
    """One refinement's view of the :class:`SearchProblem`: every point it asks for is evaluated once
    and kept (COBYQA asks for the constraints at the same point many times); with ``rounds``, new
    points are evaluated in the lockstep batches of :class:`Lockstep` as start ``start``."""

    def __init__(self, problem: SearchProblem, rounds: Lockstep | None = None, start: int = 0,
                 stops: Stops | None = None):
        self.problem, self.rounds, self.start = problem, rounds, start
        self.stops = stops if stops is not None else Stops()
        self.cache: dict = {}

    def values(self, u):
        """(G (2,), margins (k,)) at ``u``."""
        entry = self.entry(u)
        return entry.G, entry.margin_vector

    def objective(self, u) -> float:
        """The objective (deg) at ``u``, :data:`INVALID_OBJECTIVE_DEG` where it is undefined."""
        value = self.entry(u).objective
        return value if math.isfinite(value) else INVALID_OBJECTIVE_DEG

    def entry(self, u) -> Entry:
        key = tuple(np.asarray(u, dtype=float))
        if key not in self.cache:
            point = self.problem.point(u)
            if self.rounds is not None:
                self.cache[key] = self.rounds.ask(self.start, point, key)
            else:
                self.stops.check(self.start)
                self.cache[key] = self.problem.entries([point])[0]
                self.stops.after([self.start], [key], [self.cache[key]])
        return self.cache[key]


def _minimizer_options(method: str, budget: int, rho: float) -> dict:
    """SciPy options of ``method`` (COBYLA or COBYQA): at most ``budget`` evaluations, an initial step
    ``rho`` and a final one :data:`REFINE_TOLERANCE`, in each one's own words."""
    if method == "COBYQA":
        return {"maxfev": budget, "initial_tr_radius": rho, "final_tr_radius": REFINE_TOLERANCE}
    return {"maxiter": budget, "rhobeg": rho, "tol": REFINE_TOLERANCE}


def _direct_minimum(local: LocalProblem, u0: np.ndarray, method: str, rho: float,
                    per_variable: int = EVALUATIONS_PER_VARIABLE) -> np.ndarray:
    """The objective minimised as it is (its minimum over samples or draws has no smooth form)."""
    from scipy.optimize import Bounds, NonlinearConstraint, minimize  # here: keeps `sspm --help` fast

    d = u0.size

    def margins(u):
        return local.values(u)[1] - MARGIN_TARGET

    options = _minimizer_options(method, per_variable * d, rho)
    with np.errstate(invalid="ignore", divide="ignore"):
        result = minimize(local.objective, u0, method=method, bounds=Bounds(np.zeros(d), np.ones(d)),
                          constraints=[NonlinearConstraint(margins, 0.0, np.inf)] if local.problem.space.spec_names
                          else [], options=options)
    return result.x


def _epigraph_minimum(local: LocalProblem, u0: np.ndarray, method: str, rho: float,
                      per_variable: int = EVALUATIONS_PER_VARIABLE) -> np.ndarray:
    """theta minimised on its epigraph ``min t_1 + t_2``, ``t_k >= +-G_k`` (eq. 17's two blocks)."""
    from scipy.optimize import Bounds, NonlinearConstraint, minimize  # here: keeps `sspm --help` fast

    d = u0.size
    G0, _ = local.values(u0)
    t0 = np.where(np.isfinite(G0), np.abs(G0), 1.0)

    def constraints(z):
        G, m = local.values(z[:d])
        G = np.where(np.isfinite(G), G, 1e3)  # an invalid design: the epigraph cannot hold
        return np.concatenate([epigraph_constraints(G, z[d:]), m - MARGIN_TARGET])

    options = _minimizer_options(method, per_variable * (d + 2), rho)
    with np.errstate(invalid="ignore", divide="ignore"):
        result = minimize(lambda z: z[d] + z[d + 1], np.concatenate([u0, t0]), method=method,
                          bounds=Bounds(np.zeros(d + 2), np.concatenate([np.ones(d), np.full(2, np.inf)])),
                          constraints=[NonlinearConstraint(constraints, 0.0, np.inf)], options=options)
    return result.x[:d]


def constrained_minimum(local: LocalProblem, start: dict, method: str, rho: float,
                        per_variable: int = EVALUATIONS_PER_VARIABLE) -> dict:
    """Minimise the objective subject to ``margin >= MARGIN_TARGET`` of every required spec from
    ``start`` (SciPy ``COBYLA`` or ``COBYQA``), with an initial step ``rho`` in normalised coordinates
    and at most ``per_variable`` evaluations per variable: theta on its epigraph, any other objective
    as it is."""
    u0 = local.problem.u(start)
    minimum = _epigraph_minimum if local.problem.space.objective.epigraph else _direct_minimum
    return local.problem.point(np.clip(minimum(local, u0, method, rho, per_variable), 0.0, 1.0))


def _cell_key(archive: Archive, index: int) -> tuple:
    p = archive.point(index)
    return (round(p["n"], 12), round(p["h"], 12), round(p["alpha"] + p["beta"], 12))


def refinement_starts(archive: Archive, settings: Settings, candidates: np.ndarray) -> list[int]:
    """Up to ``refine_starts`` archive indices among ``candidates``: the best feasible designs of
    distinct (n, h, s) cells (half of them, at least one), then the least-violating designs of lower
    objective than the best feasible one (or of any objective when none is feasible)."""
    count = settings.refine_starts
    if count == 0 or candidates.size == 0:
        return []
    feasible = archive.ranked(candidates)
    if feasible.size and archive.objective[feasible[0]] <= ROUND_OFF_DEG:
        return []  # theta >= 0: nothing left to refine
    bound = archive.objective[feasible[0]] if feasible.size else np.inf
    with np.errstate(invalid="ignore"):
        infeasible = candidates[~archive.feasible()[candidates] & (archive.objective[candidates] < bound)]
    infeasible = infeasible[np.lexsort((archive.objective[infeasible], archive.violation()[infeasible]))]
    starts: list[int] = []
    seen: set[tuple] = set()

    def pick(indices, limit):
        for index in indices:
            if len(starts) >= limit:
                return
            key = _cell_key(archive, int(index))
            if key not in seen:
                seen.add(key)
                starts.append(int(index))

    pick(feasible, max(1, count // 2) if infeasible.size else count)
    pick(infeasible, count)
    pick(feasible, count)
    return starts


@dataclass(frozen=True)
class Refinement:
    """What the refinement did: one record per start (its start and result designs, their theta,
    objective and violation, the evaluations, why it stopped early if it did)."""

    starts: list               # {"start", "start_theta_deg", ..., "result", "result_theta_deg", ...}
    evaluations: int
    seconds: float


def run_minimisers(locals_: list[LocalProblem], archive: Archive, starts: list[int], method: str, rho: float,
                    rounds: Lockstep | None, solve=None) -> tuple[list, list]:
    """Each start's minimiser (``solve(local, start, method, rho)``, default :func:`constrained_minimum`),
    in lockstep threads with ``rounds``, else one after another: (the results, why each stopped early
    (or None))."""
    solve = solve or constrained_minimum
    found: list = [None] * len(starts)
    stopped: list = [None] * len(starts)
    failures: list = []

    def run(k: int) -> None:
        try:
            found[k] = solve(locals_[k], archive.point(starts[k]), method, rho)
        except _Stopped as stop:
            stopped[k] = str(stop)
        except BaseException as error:
            failures.append(error)
        finally:
            if rounds is not None:
                rounds.finish()

    if rounds is not None:
        threads = [threading.Thread(target=run, args=(k,), daemon=True) for k in range(len(starts))]
        for thread in threads:
            thread.start()
        for thread in threads:
            while thread.is_alive():  # a timed join keeps Ctrl-C working in the main thread
                thread.join(0.1)
    else:
        for k in range(len(starts)):
            run(k)
    if failures:
        raise failures[0]
    return found, stopped


def start_record(archive: Archive, space, index: int, local: LocalProblem, result, stopped, k: int) -> dict:
    """Refinement ``k``'s record; its visited points and its result join the archive."""
    begin = archive.point(index)
    visited = local.problem.archive(archive, list(local.cache.values()), f"refinement {k}")
    if result is not None:
        found_index = evaluate_into(archive, space, {name: [result[name]] for name in ORDER}, f"refinement {k}")[0]
    else:  # stopped early: its best point so far
        found_index = archive.best(visited) if visited.size else index
        result = archive.point(found_index)
    best_visited = archive.ranked(visited)
    return {"start": begin, "start_theta_deg": finite_or_none(archive.theta_deg[index]),
            "start_objective_deg": finite_or_none(archive.objective[index]),
            "start_violation": float(archive.violation()[index]), "result": result,
            "result_theta_deg": finite_or_none(archive.theta_deg[found_index]),
            "result_objective_deg": finite_or_none(archive.objective[found_index]),
            "result_violation": float(archive.violation()[found_index]),
            "best_visited_theta_deg": finite_or_none(archive.theta_deg[archive.best(visited)]) if visited.size
            and archive.feasible()[visited].any() else None,
            "best_visited_objective_deg": finite_or_none(archive.objective[best_visited[0]]) if best_visited.size
            else None,
            "evaluations": int(visited.size), "stopped": stopped}


def refine(problem: SearchProblem, archive: Archive, starts: list[int], say, solve=None) -> Refinement:
    """Step (e), 2: the constrained minimiser from each start (or ``solve``, as :func:`run_minimisers`
    takes it); every visited point joins the archive."""
    clock = time.perf_counter()
    settings, space = problem.settings, problem.space
    rho = 0.5 / max(settings.grid_points - 1, 1)
    # SciPy runs one COBYQA at a time (a global lock), so only COBYLA's starts can share batches
    lockstep = settings.minimizer == "COBYLA" and len(starts) > 1
    what = "theta" if space.objective is NEUTRAL else space.objective.short
    progress.refinement_e(say, [archive.objective[index] for index in starts], settings.minimizer, lockstep, what)
    stops = Stops()
    rounds = Lockstep(problem, len(starts), stops) if lockstep else None
    locals_ = [LocalProblem(problem, rounds, k, stops) for k in range(len(starts))]
    found, stopped = run_minimisers(locals_, archive, starts, settings.minimizer, rho, rounds, solve)
    records = [start_record(archive, space, index, local, found[k - 1], stopped[k - 1], k)
               for k, (index, local) in enumerate(zip(starts, locals_), 1)]
    return Refinement(starts=records, evaluations=sum(record["evaluations"] for record in records),
                      seconds=time.perf_counter() - clock)
