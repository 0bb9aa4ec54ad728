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
"""

from .procedure import run_optimize
from .result import DesignPoint, OptimizeResult, StageResult, StepResult
from .settings import Settings
from .space import NEUTRAL_IN_STROKE, DesignSpace
from .steps import OptimizeError

#: The former name of :class:`OptimizeResult`.
OptimizeRun = OptimizeResult

__all__ = ["DesignPoint", "DesignSpace", "NEUTRAL_IN_STROKE", "OptimizeError", "OptimizeResult", "OptimizeRun",
           "Settings", "StageResult", "StepResult", "run_optimize"]
