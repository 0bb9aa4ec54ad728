"""Steps (a)-(d) of section 5.2 and the records every step shares: a design's summary, its specs, its
drawing, and the tie-break split of an alpha + beta line.  (c): theta over (n, h) at alpha, beta =
``optimize.alpha_beta``, a map and its refined optimum in both of the paper's variants (h free: a 2-D
map; h held: a 1-D map over n); (d): theta over (alpha, beta) at the step (c) design, the optimal line
``alpha + beta = s*`` split by ``optimize.tie_break``."""

from __future__ import annotations

import math

import numpy as np

from ...config.load import ConfigError
from ...config.schema import OPTIMIZE_TIE_BREAKS, Config
from ...model.evaluate import evaluate
from ...model.geometry import joint_points
from ...model.joints import PARTS
from ...model.limbs import FREE_WEIGHTS
from ...plain_data import finite_or_none
from ..maps import acceptable_region, coupling_map, refine_map
from .archive import Archive, evaluate_into
from . import progress
from .result import StepResult
from .settings import ORDER, Settings, line_splits, point_config
from .space import DesignSpace


class OptimizeError(ConfigError):
    """A run that cannot proceed, phrased as the one line the user sees."""


def _one(space: DesignSpace, point: dict):
    return space.design({name: [point[name]] for name in ORDER})


def design_summary(space: DesignSpace, point: dict) -> dict:
    """Parameters, theta, delta and each part's theta of one design (a batch of one)."""
    d = _one(space, point)
    result = evaluate(d)
    assert result.theta_parts is not None
    params = {"n": float(d.n[0]), "r_a": float(d.r_a[0]), "r_b": float(d.r_b[0]), "alpha": float(d.alpha[0]),
              "beta": float(d.beta[0]), "h": float(d.h[0]), "H": float(d.H[0]), "L": float(d.L[0])}
    return {"params": params, "theta_deg": float(np.degrees(result.theta[0])), "delta": float(result.delta[0]),
            "theta_parts_deg": {part: float(np.degrees(result.theta_parts[0, k])) for k, part in enumerate(PARTS)}}


def mechanism_drawing(space: DesignSpace, point: dict) -> dict:
    """Joint points ``a``, ``b`` (2p, 3) and the dimensions of one design, for its drawing."""
    design = _one(space, point)
    a, b = joint_points(design)
    return {"a": a[0], "b": b[0]} | {key: float(getattr(design, key)[0])
                                    for key in ("r_a", "r_b", "h", "H", "L", "alpha", "beta")}


def specs_entry(space: DesignSpace, point: dict) -> dict:
    """Every required spec of one design: value, required, margin, ok."""
    design = _one(space, point)
    evaluation = space.evaluate_specs(design, space.spec_names)
    margins, _, _ = space.margins(design, np.zeros(1, dtype=bool))
    out = {}
    for name, need in space.required.items():
        value = float(space.spec_value(name, design, evaluation)[0])
        margin = float(margins[name][0])
        out[name] = {"value": finite_or_none(value), "required": need, "margin": finite_or_none(margin),
                     "ok": bool(math.isfinite(margin) and margin >= 0)}
    return out


def step_result(key: str, space: DesignSpace, point: dict, **details) -> StepResult:
    """The record of step ``key`` arriving at the design ``point``, with what it found."""
    return StepResult(key=key, **design_summary(space, point), details=details)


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


def with_split(point: dict, alpha, beta) -> dict:
    """The designs of ``point``'s n and h at each (alpha, beta)."""
    return {"n": np.full(np.size(alpha), point["n"]), "h": np.full(np.size(alpha), point["h"]),
            "alpha": np.asarray(alpha, dtype=float), "beta": np.asarray(beta, dtype=float)}


def resplit(archive: Archive, space: DesignSpace, index: int, settings: Settings, origin: str) -> int:
    """The best split of design ``index``'s own alpha + beta line by the tie-break, among the splits
    whose total violation is no larger than its own (theta is the same along the line)."""
    point = archive.point(index)
    alpha, beta = line_splits(point["alpha"] + point["beta"], settings.bounds)
    if alpha.size == 1:
        return index
    indices = np.append(evaluate_into(archive, space, with_split(point, alpha, beta), origin), index)
    v = archive.violation()[indices]
    allowed = (v <= v[-1] + 1e-12) & np.isfinite(archive.theta_deg[indices])
    return int(indices[best_split(archive.tie_value[indices], OPTIMIZE_TIE_BREAKS[space.tie], allowed)])


def steps_a_b(config: Config, space: DesignSpace, start: dict) -> list[StepResult]:
    """(a) limb type and weights, (b) the optimisation constraint: both from the config."""
    held = config.held
    return [step_result("a", space, start, limb=config.limb,
                        weights=[None if w is None else float(w) for w in config.damping.weights],
                        effective_weights=config.effective_weights(), free_weights=list(FREE_WEIGHTS[config.limb])),
            step_result("b", space, start, constraint=config.geometry.constraint, held=held,
                        held_value=float(getattr(config.geometry, held)), mass=config.payload.mass,
                        inertia=list(config.payload.inertia))]


def step_c(config: Config, space: DesignSpace, settings: Settings, start: dict, maps: dict,
           say) -> tuple[list[StepResult], dict]:
    """(c) theta over (n, h) at alpha, beta = alpha_beta, h free (2-D map) and h held (1-D map over n),
    each refined; returns the two step records and the two designs by variant."""
    alpha0, beta0 = settings.alpha_beta
    flat_point = start | {"alpha": alpha0, "beta": beta0}
    flat = point_config(config, flat_point)
    ranges = {name: settings.bounds[name] for name in ("n", "h")}
    progress.maps_c(say, settings.alpha_beta, settings.resolution)
    maps["n_h"] = coupling_map(flat, ("n", "h"), ranges, settings.resolution)
    maps["n"] = coupling_map(flat, ("n",), {"n": ranges["n"]}, settings.resolution)
    bests = {"free": refine_map(maps["n_h"]), "held": refine_map(maps["n"])}
    if bests["free"] is None or bests["held"] is None:
        raise OptimizeError(f"{config.display_name}: every design of the step (c) map is masked (no valid "
                            f"geometry); widen optimize.bounds.n or optimize.bounds.h")
    theta_at_start = design_summary(space, flat_point)["theta_deg"]
    variants = {"free": flat_point | {"n": bests["free"]["n"], "h": bests["free"]["h"]},
                "held": flat_point | {"n": bests["held"]["n"]}}
    steps = []
    for name, result in (("free", maps["n_h"]), ("held", maps["n"])):
        best = bests[name]
        assert best is not None
        steps.append(step_result(
            f"c:h-{name}", space, variants[name], free=list(result.params), carried=name == settings.h,
            grid_best=best["grid"], refined_theta_deg=best["theta_deg"], theta_at_start_deg=theta_at_start,
            ranges={k: list(ranges[k]) for k in result.params}, resolution=list(result.resolution),
            threshold_deg=settings.threshold, **acceptable_region(result, settings.threshold)))
    return steps, variants


def _tie_break(space: DesignSpace, tie_note, archive: Archive, splits: tuple, indices: np.ndarray,
               chosen: int) -> dict:
    """The tie-break record of step (d): the quantity, its sense, every split (alpha, beta) and its value,
    and the chosen one."""
    point = archive.point(chosen)
    tie = space.tie
    return {"quantity": tie, "sense": OPTIMIZE_TIE_BREAKS[tie], "note": tie_note, "applied": indices.size > 1,
            "splits": [{"alpha": float(a), "beta": float(b), "value": finite_or_none(v)}
                       for a, b, v in zip(*splits, archive.tie_value[indices])],
            "chosen": {"alpha": point["alpha"], "beta": point["beta"], "value": finite_or_none(archive.tie_value[chosen])}}


def step_d(config: Config, space: DesignSpace, settings: Settings, carried: dict, tie_note, start: dict,
           archive: Archive, maps: dict, say) -> tuple[StepResult, int]:
    """(d) theta over (alpha, beta) at the step (c) design: the line alpha + beta = s*, split by the
    tie-break at :data:`~.settings.SPLITS` points; returns the step record and the chosen design's
    archive index.  A line that meets the bounds in one corner has nothing to split: the record says so."""
    progress.map_d(say, carried)
    ranges = {name: settings.bounds[name] for name in ("alpha", "beta")}
    maps["alpha_beta"] = result = coupling_map(point_config(config, carried), ("alpha", "beta"), ranges,
                                               settings.resolution)
    best = refine_map(result)
    if best is None or best["line"] is None:
        raise OptimizeError(f"{config.display_name}: every design of the step (d) map is masked; narrow "
                            f"optimize.bounds.alpha and optimize.bounds.beta")
    s_star = best["alpha_plus_beta"]
    alpha, beta = line_splits(s_star, settings.bounds)
    progress.line_d(say, s_star, alpha, beta, space.tie)
    indices = evaluate_into(archive, space, with_split(carried, alpha, beta), "d:split")
    chosen = int(indices[best_split(archive.tie_value[indices], OPTIMIZE_TIE_BREAKS[space.tie])])
    step = step_result("d", space, archive.point(chosen), line=best["line"], alpha_plus_beta=s_star,
                       line_theta_deg=best["theta_deg"], tie_break=_tie_break(space, tie_note, archive, (alpha, beta), indices, chosen),
                       ranges={k: list(v) for k, v in ranges.items()}, resolution=list(result.resolution),
                       threshold_deg=settings.threshold,
                       theta_at_start_deg=design_summary(space, carried | {"alpha": start["alpha"],
                                                                           "beta": start["beta"]})["theta_deg"],
                       **acceptable_region(result, settings.threshold))
    return step, chosen
