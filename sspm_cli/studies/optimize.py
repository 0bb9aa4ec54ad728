"""``sspm optimize``: the paper's iterative design procedure (section 5.2, steps (a)-(e)), end to end.

- (a), (b): the limb type, its weights (with the limb type's ties) and the optimisation constraint
  (option a: H held, option b: L held) are the config's.
- (c): theta (eq. 17) over (n, h) with alpha, beta = ``optimize.alpha_beta`` (the paper's 0, 0): a
  map and its refined optimum (:mod:`sspm_cli.studies.maps`), in both of the paper's variants: h free
  (a 2-D map) and h held at the config's value (a 1-D map over n; the payload fixes its COG).
  ``optimize.h`` says which variant carries on.
- (d): theta over (alpha, beta) at the step (c) design.  theta depends on alpha + beta only
  (docs/model.md, "The alpha + beta theorem"), so the map's optimum is the line ``alpha + beta = s*`` (:func:`refine_alpha_beta`); the
  split along it is the one that is best by ``optimize.tie_break``, a step (e) quantity evaluated
  (batched) at :data:`SPLITS` points of the line.
- (e): the step (e) specifications (:mod:`sspm_cli.model.specs`).  If one fails, the procedure returns to
  (b)-(d) as one constrained problem: minimise theta over the free parameters (n, [h], alpha, beta)
  within ``optimize.bounds`` subject to ``margin >= 0`` of every spec that has failed so far
  (constraints accumulate), with SciPy's derivative-free ``COBYLA`` (or ``COBYQA``; its quadratic
  models cope worse with the kinks of the specs, which are minima over struts and poses).  theta has
  V-shaped minima (the ``|D_ij|`` of eq. 17), so the minimiser works on the smooth epigraph form
  ``min t_1 + t_2`` with ``t_k >= +-G_k``, ``tan(theta) = |G_1| + |G_2|`` (as the map's polish).
  Each iteration starts from the best point of everything evaluated so far: a batched screen over
  (n, alpha + beta), the start design, the step (d) design and earlier iterations' results (the
  feasible one with the least theta, else the least violation).  An iteration's design is the best
  design evaluated so far (every spec met and the least theta; else the least total violation),
  re-split along its own alpha + beta line by the tie-break.  It stops when every spec is met, at
  ``optimize.max_iterations``, or when an iteration adds no constraint and no longer reduces the
  violation.

Everything that evaluates many designs is batched; no rendering library here.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..config.schema import OPTIMIZE_TIE_BREAKS, Config
from ..config.load import ConfigError
from ..config.resolve import design_from_config
from .maps import acceptable_region, alpha_beta_segment, config_point, coupling_map, design_values, refine_map
from ..model.design import FIXED_H, Design
from ..model.joints import PARTS
from ..model.limbs import FREE_WEIGHTS
from ..model.evaluate import evaluate
from ..reports.specs import config_limits
from ..model.specs import QUANTITY, SpecEvaluation, evaluate_specs

#: Points of the optimal line alpha + beta = s* at which the tie-break quantity is evaluated.
SPLITS = 41
#: Points per axis of the screen over (n, alpha + beta) that starts the constrained iterations.
SCREEN_POINTS = 9
#: A spec margin that cannot be computed (no geometry, neutral pose outside the stroke) counts as this.
NAN_MARGIN = -10.0
#: The constrained minimiser asks for this much margin, so that its answer meets a spec, not nearly.
MARGIN_TARGET = 1e-6
#: Function evaluations of one constrained minimisation, per variable.
EVALUATIONS_PER_VARIABLE = 60
#: An iteration that adds no constraint and reduces the total violation by less than this stops the run.
STALL_TOLERANCE = 1e-4
#: The pseudo-spec of an absolute stroke ``[min, max]``: the neutral strut length must lie inside it.
NEUTRAL_IN_STROKE = "neutral_in_stroke"

ORDER = ("n", "h", "alpha", "beta")


# ---------------------------------------------------------------------------------------------
# settings and points

@dataclass(frozen=True)
class Settings:
    """The ``optimize:`` section with every default resolved for this config."""

    h: str
    alpha_beta: tuple[float, float]
    bounds: dict
    threshold: float
    resolution: int
    tie_break: str
    max_iterations: int
    minimizer: str

    @property
    def free(self) -> tuple[str, ...]:
        """The free parameters of the constrained iterations."""
        return ("n", "h", "alpha", "beta") if self.h == "free" else ("n", "alpha", "beta")


def resolve_settings(config: Config) -> Settings:
    """Defaults: h bounds +-|H|/2 of the config's design (as ``sspm map``), alpha and beta bounds
    clipped to 0.99 pi/p."""
    o = config.optimize
    point = config_point(config)
    top = 0.99 * math.pi / config.p
    half = abs(point["H"]) / 2
    bounds = {"n": tuple(o.bounds.n), "h": tuple(o.bounds.h) if o.bounds.h is not None else (-half, half),
              "alpha": (o.bounds.alpha[0], min(o.bounds.alpha[1], top)),
              "beta": (o.bounds.beta[0], min(o.bounds.beta[1], top))}
    return Settings(h=o.h, alpha_beta=tuple(o.alpha_beta), bounds=bounds, threshold=o.threshold,
                    resolution=o.resolution, tie_break=o.tie_break, max_iterations=o.max_iterations,
                    minimizer=o.minimizer)


def start_point(config: Config) -> dict:
    """(n, h, alpha, beta) of the config's own design."""
    point = config_point(config)
    return {name: point[name] for name in ORDER}


def point_config(config: Config, point: dict) -> Config:
    """``config`` with its geometry at ``point`` (n, h, alpha, beta; ``r_a = n r_b``, r_b held)."""
    g = config.geometry
    geometry = g.model_copy(update={"r_a": float(point["n"] * g.r_b), "n": None, "h": float(point["h"]),
                                    "alpha": float(point["alpha"]), "beta": float(point["beta"])})
    return config.model_copy(update={"geometry": geometry})


def batch_design(config: Config, points: dict) -> Design:
    """The designs of ``config`` at ``points`` ({name: (M,) array} of (n, h, alpha, beta) names)."""
    names = tuple(points)
    return design_from_config(config, **design_values(names, [np.asarray(points[k], dtype=float) for k in names]))


# ---------------------------------------------------------------------------------------------
# specs of a batch

def required_specs(config: Config) -> dict:
    """The specs to meet: the config's, and for an absolute stroke ``[min, max]`` also
    :data:`NEUTRAL_IN_STROKE` (else the optimised config would not load)."""
    required = config.specs.required()
    if isinstance(config.limits.stroke, list):
        required[NEUTRAL_IN_STROKE] = 0.0
    return required


def spec_evaluation(config: Config, design: Design, names) -> SpecEvaluation:
    """:func:`evaluate_specs` of a batch with the config's limits, only as far as ``names`` need: the
    workspace is skipped when every name is a neutral-pose quantity (much faster)."""
    names = [name for name in names if name != NEUTRAL_IN_STROKE]
    needs = set().union(*(QUANTITY[name].needs for name in names)) if names else set()
    limits = config_limits(config, design) if needs else None
    required = {name: value for name, value in config.specs.required().items() if name in names}
    return evaluate_specs(design, limits, required,
                          strut_diameter=config.limits.strut_diameter if "strut_diameter" in needs else None,
                          characteristic_length=config.limits.characteristic_length)


def spec_margins(config: Config, design: Design, names, also=()) -> tuple[dict, SpecEvaluation]:
    """Relative margin (>= 0 when met) of each spec in ``names`` for a batch, NaN where it cannot be
    computed; and the evaluation (its ``values`` hold every quantity computed: enough for ``names``
    and the quantities ``also``)."""
    evaluation = spec_evaluation(config, design, list(names) + list(also))
    margins = evaluation.margins()
    if NEUTRAL_IN_STROKE in names:
        low, high = config.limits.stroke
        with np.errstate(invalid="ignore"):
            margins[NEUTRAL_IN_STROKE] = np.minimum(design.L - low, high - design.L) / (high - low)
    return {name: margins[name] for name in names}, evaluation


def violation(margins: dict, names=None) -> np.ndarray:
    """Total violation: the sum of ``max(0, -margin)`` over ``names`` (default all), a margin that
    cannot be computed counting as :data:`NAN_MARGIN`."""
    names = list(margins) if names is None else list(names)
    total = np.zeros(np.shape(next(iter(margins.values())))) if margins else np.zeros(1)
    for name in names:
        m = np.where(np.isnan(margins[name]), NAN_MARGIN, margins[name])
        total = total + np.maximum(0.0, -m)
    return total


# ---------------------------------------------------------------------------------------------
# the pool of evaluated designs

@dataclass
class Pool:
    """Every design fully evaluated so far: points, theta (deg), each spec's margin, and the
    tie-break quantity (NaN where it cannot be computed)."""

    points: dict = field(default_factory=lambda: {name: np.empty(0) for name in ORDER})
    theta_deg: np.ndarray = field(default_factory=lambda: np.empty(0))
    margins: dict = field(default_factory=dict)
    tie_value: np.ndarray = field(default_factory=lambda: np.empty(0))
    origin: list = field(default_factory=list)

    @property
    def size(self) -> int:
        return int(self.theta_deg.size)

    def add(self, points: dict, theta_deg, margins: dict, tie_value, origin: str) -> np.ndarray:
        """Append a batch; returns its indices in the pool."""
        first = self.size
        for name in ORDER:
            self.points[name] = np.concatenate([self.points[name], np.asarray(points[name], dtype=float)])
        self.theta_deg = np.concatenate([self.theta_deg, theta_deg])
        for name, m in margins.items():
            self.margins[name] = np.concatenate([self.margins.get(name, np.empty(0)), m])
        self.tie_value = np.concatenate([self.tie_value, tie_value])
        self.origin += [origin] * int(np.size(theta_deg))
        return np.arange(first, self.size)

    def point(self, index: int) -> dict:
        return {name: float(self.points[name][index]) for name in ORDER}

    def best(self, names=None, among=None) -> int:
        """The feasible design (every spec in ``names`` met) with the least theta; if none, the one
        with the least total violation over ``names``, ties broken by theta."""
        among = np.arange(self.size) if among is None else np.asarray(among)
        v = violation(self.margins, names)[among] if self.margins else np.zeros(among.size)
        theta = np.where(np.isfinite(self.theta_deg[among]), self.theta_deg[among], np.inf)
        feasible = v == 0
        if feasible.any():
            return int(among[feasible][np.argmin(theta[feasible])])
        order = np.lexsort((theta, v))
        return int(among[order[0]])


# ---------------------------------------------------------------------------------------------
# the procedure

@dataclass
class OptimizeRun:
    """Everything ``sspm optimize`` computed (plain data and map results)."""

    config: Config
    settings: Settings
    start: dict
    steps: list
    maps: dict
    final: dict
    iterations: int
    specs_ok: bool
    failing: list
    stop_reason: str
    iteration_log: list
    seconds: float


def design_summary(config: Config, point: dict) -> dict:
    """Parameters, theta, delta and each part's theta of one design (a batch of one)."""
    design = design_from_config(point_config(config, point))
    result = evaluate(design)
    d = result.design
    params = {"n": float(d.n[0]), "r_a": float(d.r_a[0]), "r_b": float(d.r_b[0]), "alpha": float(d.alpha[0]),
              "beta": float(d.beta[0]), "h": float(d.h[0]), "H": float(d.H[0]), "L": float(d.L[0])}
    return {"params": params, "theta_deg": float(np.degrees(result.theta[0])), "delta": float(result.delta[0]),
            "theta_parts_deg": {part: float(np.degrees(result.theta_parts[0, k])) for k, part in enumerate(PARTS)}}


def _specs_entry(config: Config, point: dict) -> dict:
    """Every required spec of one design: value, required, margin, ok."""
    required = required_specs(config)
    design = batch_design(config, {name: [point[name]] for name in ORDER})
    margins, evaluation = spec_margins(config, design, list(required))
    out = {}
    for name, need in required.items():
        value = float(design.L[0]) if name == NEUTRAL_IN_STROKE else float(evaluation.values[name][0])
        margin = float(margins[name][0])
        out[name] = {"value": value if math.isfinite(value) else None, "required": need,
                     "margin": margin if math.isfinite(margin) else None,
                     "ok": bool(math.isfinite(margin) and margin >= 0)}
    return out


def _step(step: str, title: str, config: Config, point: dict, **extra) -> dict:
    return {"step": step, "title": title} | design_summary(config, point) | extra


def tie_break_name(config: Config, settings: Settings) -> tuple[str, str | None]:
    """The tie-break quantity that can be computed for this config, and a note when it is not the
    configured one (a workspace quantity needs ``limits.stroke``, the clearance also the diameter)."""
    name = settings.tie_break
    missing = [key for key in QUANTITY[name].needs if getattr(config.limits, key) is None]
    if missing:
        return "condition_number", (f"tie_break {name} needs limits.{' and limits.'.join(missing)}; "
                                    f"condition_number used instead")
    return name, None


def best_split(values, sense: str, allowed=None) -> int:
    """Index of the best value (largest for "max", least for "min") among ``allowed``; NaN never
    wins; ties go to the split nearest the middle of the line."""
    values = np.asarray(values, dtype=float)
    score = values if sense == "max" else -values
    ok = np.isfinite(score) & (np.ones(values.size, dtype=bool) if allowed is None else allowed)
    if not ok.any():
        return values.size // 2
    top = np.max(score[ok])
    ties = np.flatnonzero(ok & (score == top))
    middle = (values.size - 1) / 2
    return int(ties[np.argmin(np.abs(ties - middle))])


def line_splits(s: float, bounds: dict, count: int = SPLITS) -> tuple[np.ndarray, np.ndarray]:
    """``count`` points (alpha, beta) of the line ``alpha + beta = s`` inside the alpha, beta bounds,
    from its smallest alpha to its largest."""
    (a_lo, a_hi), (b_lo, b_hi) = bounds["alpha"], bounds["beta"]
    first, last = max(a_lo, s - b_hi), min(a_hi, s - b_lo)
    alpha = np.linspace(first, last, count) if last > first else np.array([first])  # a corner: one point
    return alpha, s - alpha


def _with_split(point: dict, alpha, beta) -> dict:
    return {"n": np.full(np.size(alpha), point["n"]), "h": np.full(np.size(alpha), point["h"]),
            "alpha": np.asarray(alpha, dtype=float), "beta": np.asarray(beta, dtype=float)}


def _evaluate_into(pool: Pool, config: Config, points: dict, tie: str, origin: str) -> np.ndarray:
    """Evaluate theta, every required spec and the tie-break quantity of a batch; add it to the pool."""
    design = batch_design(config, points)
    theta = np.degrees(evaluate(design, parts=False).theta)
    names = list(required_specs(config))
    margins, evaluation = spec_margins(config, design, names, also=[tie])
    return pool.add(points, theta, margins, evaluation.values[tie], origin)


class _Problem:
    """theta's epigraph and the spec margins over the free parameters in normalised coordinates
    ``u in [0, 1]^d`` (``x = low + u span``), one design per call (each point evaluated once)."""

    def __init__(self, config: Config, free, bounds: dict, fixed: dict, names):
        self.config, self.free, self.fixed, self.names = config, tuple(free), dict(fixed), list(names)
        self.low = np.array([bounds[name][0] for name in self.free])
        self.span = np.array([bounds[name][1] for name in self.free]) - self.low
        self._cache: dict = {}
        self.evaluations = 0

    def point(self, u) -> dict:
        x = self.low + np.clip(np.asarray(u, dtype=float), 0.0, 1.0) * self.span
        return self.fixed | {name: float(v) for name, v in zip(self.free, x)}

    def u(self, point: dict) -> np.ndarray:
        x = np.array([point[name] for name in self.free])
        return np.clip((x - self.low) / self.span, 0.0, 1.0)

    def values(self, u):
        """(G (2,), margins (k,)) at ``u``: ``tan(theta) = |G_1| + |G_2|`` (eq. 17 split into its two
        coupled blocks, each a smooth function), NaN where the design is invalid."""
        key = tuple(np.asarray(u, dtype=float))
        if key not in self._cache:
            self.evaluations += 1
            point = self.point(u)
            design = batch_design(self.config, {name: [point[name]] for name in ORDER})
            result = evaluate(design, parts=False)
            coupling, total = result.D.coupling[0], result.D.diagonal[0].sum()
            G = np.array([coupling[0] + coupling[1], coupling[2] + coupling[3]]) / total
            G = np.where(result.valid[0], G, np.nan)
            margins, _ = spec_margins(self.config, design, self.names)
            m = np.array([float(margins[name][0]) for name in self.names])
            # every point is kept: COBYQA asks for the constraints at the same point many times
            self._cache[key] = (G, np.where(np.isnan(m), NAN_MARGIN, m))
        return self._cache[key]


def constrained_minimum(problem: _Problem, start: dict, method: str) -> dict:
    """Minimise theta subject to ``margin >= MARGIN_TARGET`` of ``problem.names`` from ``start``
    (SciPy ``COBYLA`` or ``COBYQA`` on the epigraph ``min t_1 + t_2``, ``t_k >= +-G_k``)."""
    from scipy.optimize import Bounds, NonlinearConstraint, minimize  # here: keeps `sspm --help` fast

    d = len(problem.free)
    u0 = problem.u(start)
    G0, _ = problem.values(u0)
    t0 = np.where(np.isfinite(G0), np.abs(G0), 1.0)

    def constraints(z):
        G, m = problem.values(z[:d])
        t = z[d:]
        G = np.where(np.isfinite(G), G, 1e3)  # an invalid design: the epigraph cannot hold
        return np.concatenate([t - G, t + G, m - MARGIN_TARGET])

    budget = EVALUATIONS_PER_VARIABLE * (d + 2)
    options = ({"maxfev": budget, "initial_tr_radius": 0.05, "final_tr_radius": 1e-7} if method == "COBYQA"
               else {"maxiter": budget, "rhobeg": 0.05, "tol": 1e-7})
    with np.errstate(invalid="ignore", divide="ignore"):
        result = minimize(lambda z: z[d] + z[d + 1], np.concatenate([u0, t0]), method=method,
                          bounds=Bounds(np.concatenate([np.zeros(d), np.zeros(2)]),
                                        np.concatenate([np.ones(d), np.full(2, np.inf)])),
                          constraints=[NonlinearConstraint(constraints, 0.0, np.inf)], options=options)
    return problem.point(np.clip(result.x[:d], 0.0, 1.0))


def screen_points(settings: Settings, point: dict, count: int = SCREEN_POINTS) -> dict:
    """A grid over (n, alpha + beta) within the bounds, h at ``point``'s, alpha = beta = s / 2 where
    the bounds allow (else the nearest split)."""
    n = np.linspace(*settings.bounds["n"], count)
    (a_lo, a_hi), (b_lo, b_hi) = settings.bounds["alpha"], settings.bounds["beta"]
    s = np.linspace(a_lo + b_lo, a_hi + b_hi, count)
    N, S = np.meshgrid(n, s, indexing="ij")
    alpha, beta = alpha_beta_segment(S.ravel(), (settings.bounds["alpha"], settings.bounds["beta"]), (0.0, 0.0))
    return {"n": N.ravel(), "h": np.full(N.size, point["h"]), "alpha": alpha, "beta": beta}


def _resplit(pool: Pool, config: Config, index: int, settings: Settings, tie: str, origin: str) -> int:
    """The best split of design ``index``'s own alpha + beta line by the tie-break, among the splits
    whose total violation is no larger than its own (theta is the same along the line)."""
    point = pool.point(index)
    alpha, beta = line_splits(point["alpha"] + point["beta"], settings.bounds)
    if alpha.size == 1:
        return index
    indices = np.append(_evaluate_into(pool, config, _with_split(point, alpha, beta), tie, origin), index)
    v = violation(pool.margins)[indices]
    allowed = v <= v[-1] + 1e-12
    return int(indices[best_split(pool.tie_value[indices], OPTIMIZE_TIE_BREAKS[tie], allowed)])


class OptimizeError(ConfigError):
    """A run that cannot proceed, phrased as the one line the user sees."""


def _steps_a_b(config: Config, start: dict) -> list[dict]:
    """(a) limb type and weights, (b) the optimisation constraint: both from the config."""
    held = "H" if config.geometry.constraint == FIXED_H else "L"
    return [_step("a", "limb type and joint weights", config, start, limb=config.limb,
                  weights=[None if w is None else float(w) for w in config.damping.weights],
                  effective_weights=config.effective_weights(), free_weights=list(FREE_WEIGHTS[config.limb])),
            _step("b", f"optimisation constraint: option {'a' if held == 'H' else 'b'} ({held} held)", config,
                  start, constraint=config.geometry.constraint, held=held,
                  held_value=float(getattr(config.geometry, held)), mass=config.payload.mass,
                  inertia=list(config.payload.inertia))]


def _step_c(config: Config, settings: Settings, start: dict, maps: dict, say) -> tuple[list[dict], dict]:
    """(c) theta over (n, h) at alpha, beta = alpha_beta, h free (2-D map) and h held (1-D map over n),
    each refined; returns the two step records and the two designs by variant."""
    alpha0, beta0 = settings.alpha_beta
    flat_point = start | {"alpha": alpha0, "beta": beta0}
    flat = point_config(config, flat_point)
    ranges = {name: settings.bounds[name] for name in ("n", "h")}
    say(f"step (c): theta over (n, h) at alpha = {alpha0:g}, beta = {beta0:g} rad, "
        f"{settings.resolution} x {settings.resolution} designs")
    maps["n_h"] = coupling_map(flat, ("n", "h"), ranges, settings.resolution)
    maps["n"] = coupling_map(flat, ("n",), {"n": ranges["n"]}, settings.resolution)
    bests = {"free": refine_map(maps["n_h"]), "held": refine_map(maps["n"])}
    if bests["free"] is None or bests["held"] is None:
        raise OptimizeError(f"{config.display_name}: every design of the step (c) map is masked (no valid "
                            f"geometry); widen optimize.bounds.n or optimize.bounds.h")
    theta_at_start = design_summary(flat, flat_point)["theta_deg"]
    variants = {"free": flat_point | {"n": bests["free"]["n"], "h": bests["free"]["h"]},
                "held": flat_point | {"n": bests["held"]["n"]}}
    steps = []
    for name, result in (("free", maps["n_h"]), ("held", maps["n"])):
        best = bests[name]
        steps.append(_step(
            f"c:h-{name}", f"theta over (n, h) at alpha = {alpha0:g}, beta = {beta0:g} rad, h {name}"
            + (f" at {start['h']:.6g} m" if name == "held" else ""), config, variants[name],
            free=list(result.params), carried=name == settings.h, grid_best=best["grid"],
            refined_theta_deg=best["theta_deg"], theta_at_start_deg=theta_at_start,
            ranges={k: list(ranges[k]) for k in result.params}, resolution=list(result.resolution),
            threshold_deg=settings.threshold, **acceptable_region(result, settings.threshold)))
    return steps, variants


def _step_d(config: Config, settings: Settings, carried: dict, tie: str, tie_note, pool: Pool, maps: dict,
            say) -> tuple[dict, int]:
    """(d) theta over (alpha, beta) at the step (c) design: the line alpha + beta = s*, split by the
    tie-break at :data:`SPLITS` points; returns the step record and the chosen design's pool index."""
    say(f"step (d): theta over (alpha, beta) at n = {carried['n']:.6g}, h = {carried['h']:.6g} m")
    ranges = {name: settings.bounds[name] for name in ("alpha", "beta")}
    maps["alpha_beta"] = result = coupling_map(point_config(config, carried), ("alpha", "beta"), ranges,
                                               settings.resolution)
    best = refine_map(result)
    if best is None or best["line"] is None:
        raise OptimizeError(f"{config.display_name}: every design of the step (d) map is masked; narrow "
                            f"optimize.bounds.alpha and optimize.bounds.beta")
    s_star = best["alpha_plus_beta"]
    alpha, beta = line_splits(s_star, settings.bounds)
    say(f"step (d): alpha + beta = {s_star:.6g} rad; splitting it by {tie} at {alpha.size} point"
        + ("s" if alpha.size > 1 else ""))
    indices = _evaluate_into(pool, config, _with_split(carried, alpha, beta), tie, "d:split")
    chosen = int(indices[best_split(pool.tie_value[indices], OPTIMIZE_TIE_BREAKS[tie])])
    point = pool.point(chosen)
    tie_break = {"quantity": tie, "sense": OPTIMIZE_TIE_BREAKS[tie], "note": tie_note,
                 "splits": [{"alpha": float(a), "beta": float(b), "value": _finite(v)}
                            for a, b, v in zip(alpha, beta, pool.tie_value[indices])],
                 "chosen": {"alpha": point["alpha"], "beta": point["beta"], "value": _finite(pool.tie_value[chosen])}}
    step = _step("d", "theta over (alpha, beta): the optimal line alpha + beta = s*, split by the tie-break",
                 config, point, line=best["line"], alpha_plus_beta=s_star, line_theta_deg=best["theta_deg"],
                 tie_break=tie_break, ranges={k: list(v) for k, v in ranges.items()},
                 resolution=list(result.resolution), threshold_deg=settings.threshold,
                 **acceptable_region(result, settings.threshold))
    return step, chosen


def run_optimize(config: Config, progress: Callable[[str], None] | None = None) -> OptimizeRun:
    """Steps (a)-(e) of section 5.2 on ``config`` (module docstring)."""
    say = progress or (lambda text: None)
    clock = time.perf_counter()
    settings = resolve_settings(config)
    start = start_point(config)
    tie, tie_note = tie_break_name(config, settings)
    maps, pool = {}, Pool()
    steps = _steps_a_b(config, start)
    c_steps, variants = _step_c(config, settings, start, maps, say)
    steps += c_steps
    carried = variants[settings.h]
    d_step, chosen = _step_d(config, settings, carried, tie, tie_note, pool, maps, say)
    steps.append(d_step)

    # (e) the specifications; while one fails, back to (b)-(d) with the failing ones as constraints
    point = pool.point(chosen)
    specs = _specs_entry(config, point)
    failing = [name for name, entry in specs.items() if not entry["ok"]]
    total = float(violation(pool.margins)[chosen]) if pool.margins else 0.0
    log = [{"iteration": 1, "constraints": [], "design": point, "theta_deg": float(pool.theta_deg[chosen]),
            "failing": failing, "violation": total}]
    steps.append(_step("e", "step (e) specifications at the step (d) design", config, point, specs=specs,
                       failing=failing, iteration=1))
    stop = "all specifications met" if specs else "no specifications given"
    final_index, iteration, best_violation, constraints = chosen, 1, total, []
    if failing:
        say(f"step (e): fails {', '.join(failing)}; constrained iterations with {settings.minimizer}")
        _evaluate_into(pool, config, {name: [start[name]] for name in ORDER}, tie, "start")
        _evaluate_into(pool, config, screen_points(settings, carried), tie, "screen")
        stop = f"iteration limit ({settings.max_iterations}) reached"
    while failing and iteration < settings.max_iterations:
        iteration += 1
        added = [name for name in failing if name not in constraints]
        constraints += added
        t0 = time.perf_counter()
        problem = _Problem(config, settings.free, settings.bounds, {} if settings.h == "free" else
                           {"h": carried["h"]}, constraints)
        begin_index = pool.best(constraints)
        begin = pool.point(begin_index)
        say(f"iteration {iteration}: minimise theta subject to {', '.join(constraints)} "
            f"(from theta = {pool.theta_deg[begin_index]:.4g} deg)")
        found = constrained_minimum(problem, begin, settings.minimizer)
        found_index = _evaluate_into(pool, config, {name: [found[name]] for name in ORDER}, tie,
                                     f"iteration {iteration}")[0]
        final_index = _resplit(pool, config, pool.best(), settings, tie, f"iteration {iteration}: split")
        point = pool.point(final_index)
        specs = _specs_entry(config, point)
        failing = [name for name, entry in specs.items() if not entry["ok"]]
        total = float(violation(pool.margins)[final_index])
        log.append({"iteration": iteration, "constraints": list(constraints), "added": added, "start": begin,
                    "minimizer_result": found, "minimizer_theta_deg": float(pool.theta_deg[found_index]),
                    "minimizer_violation": float(violation(pool.margins)[found_index]),
                    "evaluations": problem.evaluations, "design": point,
                    "theta_deg": float(pool.theta_deg[final_index]), "failing": failing, "violation": total,
                    "seconds": time.perf_counter() - t0})
        steps.append(_step(f"e:iteration-{iteration}", f"theta minimised subject to {', '.join(constraints)}",
                           config, point, free=list(settings.free), constraints=list(constraints), specs=specs,
                           failing=failing, iteration=iteration, minimizer=settings.minimizer,
                           evaluations=problem.evaluations))
        if not failing:
            stop = "all specifications met"
            break
        if set(failing) <= set(constraints) and best_violation - total < STALL_TOLERANCE:
            stop = f"no progress in iteration {iteration} (no new constraint, violation not reduced)"
            break
        best_violation = min(best_violation, total)
    return OptimizeRun(config=config, settings=settings, start=start, steps=steps, maps=maps,
                       final=pool.point(final_index), iterations=iteration, specs_ok=not failing, failing=failing,
                       stop_reason=stop, iteration_log=log, seconds=time.perf_counter() - clock)


def _finite(value):
    value = float(value)
    return value if math.isfinite(value) else None

