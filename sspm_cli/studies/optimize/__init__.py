"""``sspm optimize``: the paper's design procedure (section 5.2, steps (a)-(e)), then a global
search that makes the answer the best design on a stated grid that meets every step (e) spec.

- (a), (b): the limb type, its weights (with the limb type's ties) and the optimisation constraint
  (option a: H held, option b: L held) are the config's.
- (c): theta (eq. 17) over (n, h) with alpha, beta = ``optimize.alpha_beta`` (the paper's 0, 0): a
  map and its refined optimum (:mod:`sspm_cli.studies.maps`), in both of the paper's variants: h free
  (a 2-D map) and h held at the config's value (a 1-D map over n).  ``optimize.h`` says which
  variant carries on.
- (d): theta over (alpha, beta) at the step (c) design.  theta depends on alpha + beta only (the
  alpha + beta theorem, docs/model.md), so the optimum is the line ``alpha + beta = s*``; its split
  is the best by ``optimize.tie_break`` among :data:`~.settings.SPLITS` points of the line.
- (e): the step (e) specifications (:mod:`sspm_cli.model.specs`), met by the design this module returns:

  1. **Grid.** The search coordinates are n, h (when free), ``s = alpha + beta`` and the split
     ``f`` in [0, 1] of ``s`` between alpha and beta along the part of the line inside the bounds
     (theta depends on (n, h, s) only; the specs on all four).  theta and the cheap necessary
     conditions of every spec (its neutral-pose value, or a bound from it: the singularity margin
     is at most sigma_min at neutral, the clearance at most the neutral clearance) are evaluated,
     batched, on every cell of the (n, h, s) grid and every split of it.  The survivors get the full
     step (e) evaluation in increasing-theta order, in growing batches, until a batch holds a design
     that meets every spec: the first one in theta order is then the grid's best feasible design
     (every design of lower theta was evaluated or failed a necessary condition).  At most
     ``optimize.full_evaluations`` full evaluations.
  2. **Refinement.** SciPy ``COBYLA`` (or ``COBYQA``) with every required spec as a constraint
     (``margin >= 0``), from ``optimize.refine_starts`` starts: the best feasible grid designs of
     distinct cells and the least-violating designs of lower theta.  theta has V-shaped minima (the
     ``|D_ij|`` of eq. 17), so the minimiser works on the smooth epigraph ``min t_1 + t_2``,
     ``t_k >= +-G_k``, ``tan(theta) = |G_1| + |G_2|``.
  3. **Answer.** The best design of every one evaluated in the run (steps (c), (d), the grid and
     every point the minimiser visited): every spec met and the least theta, else the least total
     violation; re-split along its own line by the tie-break among the splits that do no worse.

  ``optimize.objective`` (:mod:`sspm_cli.model.objectives`) replaces theta by another measure
  everywhere above (the grid's order, the minimiser's objective, the answer), every spec still a
  constraint.  ``weights_p90`` depends on (n, h, s) only, like theta: the same grid order and claim.
  ``workspace_max`` is at least theta at neutral (the neutral pose is one of its samples): the cells
  are taken in increasing theta, the objective computed only where that bound is below the best
  found, and the stage stops when the best found is at most the next cell's bound (then it is the
  grid's best).  ``workspace_mean`` has no cheap bound: every design of the grid that passes the
  necessary conditions gets it, on the grid at every k-th point of each axis (the least k whose
  designs fit ``optimize.objective_evaluations``).  Both depend on the split, so the refinement
  works on the objective itself (no epigraph) and the answer is the best of its own line's :data:`~.settings.SPLITS` splits and every
  other design evaluated, not a tie-break choice.  At most ``optimize.full_evaluations`` designs are
  fully evaluated (for the workspace objectives also at most ``optimize.objective_evaluations``); a
  stage the budget cut short says so.

The package: :mod:`.settings` (the ``optimize:`` section resolved, the line geometry), :mod:`.space`
(the config resolved once into a :class:`DesignSpace`; a batch evaluated), :mod:`.archive` (every
design evaluated), :mod:`.problem` (the unit box of the search coordinates), :mod:`.grid` and
:mod:`.evolution` (the global searches), :mod:`.refine` (the local minimisers), :mod:`.steps` (steps
(a)-(d)), :mod:`.procedure` (:func:`run_optimize`) and :mod:`.result` (the typed result).  Everything
that evaluates many designs is batched; the words of the report are :mod:`sspm_cli.reports.optimize`'s.

The public interface is this package's names (``__all__``): what a command runs (:func:`run_optimize`
and its typed result) and the pieces another study reuses to run the procedure many times with the
work shared (``sspm tradeoff``), listed above ``__all__``; the modules' other names are this package's own.
"""

from .archive import Archive, evaluate_into
from .grid import FIRST_BATCH, LARGEST_BATCH, ORDER_EXACT, GridPlan, GridSearch, best_record, plan_grid, split_points, \
    take_points
from .problem import Entry, SearchProblem
from .procedure import at_bounds, best_of, design_point, inside_space, meets_alone, objective_record, run_optimize, \
    special_family, verified_best
from .refine import EVALUATIONS_PER_VARIABLE, LocalProblem, Lockstep, Refinement, Stops, constrained_minimum, refine, \
    refinement_starts, run_minimisers, start_record
from .result import DesignPoint, OptimizeResult, StageResult, StepResult
from .settings import ORDER, Settings, line_splits, resolve_settings, start_point
from .space import NAN_MARGIN, NEUTRAL_IN_STROKE, DesignSpace, Evaluated, tie_break_name
from .space import violation as total_violation  # not ``violation``: the name of the least-violation module
from .steps import OptimizeError, best_split, mechanism_drawing, specs_entry, step_c, step_d, step_result, steps_a_b, \
    with_split

#: The former name of :class:`OptimizeResult`.
OptimizeRun = OptimizeResult

# The public interface (``__all__``): what a command runs, :func:`run_optimize` and its typed result;
# then the pieces of the procedure another study reuses to run it many times with the work shared
# (``sspm tradeoff``, :mod:`sspm_cli.studies.tradeoff`), and nothing else of this package:
#
# - the config resolved: :func:`resolve_settings`, :class:`Settings`, :func:`tie_break_name`,
#   :class:`DesignSpace` (:attr:`~DesignSpace.required` replaced to change the specs), :func:`start_point`;
# - steps (a)-(d): :func:`steps_a_b`, :func:`step_c`, :func:`step_d`, :func:`step_result`,
#   :func:`specs_entry`, :func:`mechanism_drawing`;
# - the designs evaluated: :class:`Archive`, :func:`evaluate_into`, :class:`Evaluated`, :func:`total_violation`,
#   :data:`NAN_MARGIN`, :data:`ORDER`;
# - the grid stage as a plan and its batches: :func:`plan_grid` (:class:`GridPlan`: the cells in
#   order), :func:`split_points`, :func:`take_points`, :data:`FIRST_BATCH`, :data:`LARGEST_BATCH`,
#   :data:`ORDER_EXACT`, :class:`GridSearch`, :func:`best_record`;
# - the refinement: :class:`SearchProblem`, :class:`Entry`, :func:`refinement_starts`, :func:`refine`,
#   :class:`Refinement`, and its lockstep parts: :class:`LocalProblem` (one start's view),
#   :class:`Lockstep` (the rounds, with an ``evaluate`` of its own), :class:`Stops`,
#   :func:`run_minimisers` (each start's :func:`constrained_minimum`, its budget
#   :data:`EVALUATIONS_PER_VARIABLE`), :func:`start_record`;
# - the answer: :func:`inside_space`, :func:`verified_best`, :func:`meets_alone`, :func:`line_splits`,
#   :func:`with_split`, :func:`best_split`, :func:`at_bounds`, :func:`special_family`,
#   :func:`objective_record`, :func:`best_of`, :func:`design_point`.
__all__ = ["DesignPoint", "OptimizeError", "OptimizeResult", "OptimizeRun", "StageResult", "StepResult",
           "run_optimize"] + [
          "Archive", "DesignSpace", "EVALUATIONS_PER_VARIABLE", "constrained_minimum", "Entry", "Evaluated", "FIRST_BATCH", "GridPlan", "GridSearch", "LARGEST_BATCH",
          "LocalProblem", "Lockstep", "NAN_MARGIN", "NEUTRAL_IN_STROKE", "ORDER", "ORDER_EXACT", "Refinement",
          "SearchProblem", "Settings", "Stops", "at_bounds", "best_of", "best_record", "best_split", "design_point",
          "evaluate_into", "inside_space", "line_splits", "mechanism_drawing", "meets_alone", "objective_record",
          "plan_grid", "refine", "refinement_starts", "resolve_settings", "run_minimisers", "special_family",
          "specs_entry", "split_points", "start_point", "start_record", "step_c", "step_d", "step_result",
          "steps_a_b", "take_points", "tie_break_name", "total_violation", "verified_best", "with_split"]
