"""sspm optimize's step (e) search held to an independent brute force: a dense grid over the free
parameters (n, h when free, alpha, beta) of each bundled case, every design evaluated through the
config path (``design_from_config`` and ``config_specs``, as ``sspm evaluate`` does), none of the
optimiser's own code.  The answer must be no worse than the brute force's best design that meets
every spec (+1 %), and must meet every spec when its optimised config is loaded and evaluated."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sspm_cli.config.load import load_config
from sspm_cli.config.resolve import design_from_config
from sspm_cli.model.evaluate import evaluate
from sspm_cli.model.families import FAMILY_TOLERANCE, family_residuals
from sspm_cli.model.specs import evaluate_specs
from sspm_cli.reports.optimize import guarantee, optimised_config
from sspm_cli.config.resolve import config_specs
from sspm_cli.studies.optimize import run_optimize

#: Brute-force points per axis: h held (n, alpha, beta), h free (n, h, alpha, beta).
HELD_POINTS = 21
FREE_POINTS = 11
#: Full spec evaluations per batch of the brute force.
BATCH = 512


def _bounds(config):
    """optimize.bounds as the README states them: n and alpha, beta as given (hi clipped to
    0.99 pi/p), h +-|H|/2 of the config's design unless given."""
    b = config.optimize.bounds
    top = 0.99 * math.pi / config.p
    H = float(design_from_config(config).H[0])
    return {"n": tuple(b.n), "h": tuple(b.h) if b.h is not None else (-abs(H) / 2, abs(H) / 2),
            "alpha": (b.alpha[0], min(b.alpha[1], top)), "beta": (b.beta[0], min(b.beta[1], top))}


def brute_force(config, variant, below_deg):
    """(best feasible theta, designs evaluated with full specs) over the dense grid, among the
    designs with theta < ``below_deg`` (only those could beat an answer of ``below_deg``)."""
    bounds = _bounds(config)
    names = ("n", "h", "alpha", "beta") if variant == "free" else ("n", "alpha", "beta")
    count = FREE_POINTS if variant == "free" else HELD_POINTS
    axes = [np.linspace(*bounds[name], count) for name in names]
    grid = dict(zip(names, (a.ravel() for a in np.meshgrid(*axes, indexing="ij"))))
    design = design_from_config(config, **grid)
    theta = np.degrees(evaluate(design, parts=False).theta)
    with np.errstate(invalid="ignore"):
        candidates = np.flatnonzero(theta < below_deg)
    # the neutral-pose quantities are exact values, not bounds: a design failing one fails
    neutral = evaluate_specs(design.take(candidates), None, config.specs.required(),
                             characteristic_length=config.limits.characteristic_length)
    ok = np.ones(candidates.size, dtype=bool)
    for name in ("condition_number", "frequency_spread", "accuracy"):
        if name in neutral.required:
            ok &= neutral.ok(name)
    candidates = candidates[ok]
    best = math.inf
    for start in range(0, candidates.size, BATCH):
        chunk = candidates[start:start + BATCH]
        passed = config_specs(config, design.take(chunk)).passed
        if passed.any():
            best = min(best, float(np.min(theta[chunk][passed])))
    return best, int(candidates.size)


#: Beyond the bundled cases: another limb type with unequal weights (w1 + w2 != w3 + w4), where the
#: old iterations missed the best feasible theta by a factor of almost 2.
OTHER = {"case_b_sps": ("case_b", ["limb=SPS", "damping.weights=[1, 1, 2, 2, null]"])}


@pytest.fixture(scope="module")
def runs():
    """One optimize run per case and h variant, with the default settings (a user's run)."""
    out = {}
    cases = {name: (name, []) for name in ("case_a", "case_b", "simona")} | OTHER
    for key, (name, overrides) in cases.items():
        for variant in ("held", "free"):
            if key in OTHER and variant == "held":
                continue
            config = load_config(name, overrides + [f"optimize.h={variant}"])
            out[key, variant] = (config, run_optimize(config))
    return out


CASES = [(name, variant) for name in ("case_a", "case_b", "simona") for variant in ("held", "free")] + \
    [("case_b_sps", "free")]


@pytest.mark.parametrize("name, variant", CASES)
def test_the_answer_beats_a_brute_force_and_meets_every_spec(runs, name, variant):
    config, run = runs[name, variant]
    assert run.specs_ok
    # the optimised config, loaded as sspm evaluate loads it, meets every spec at the same theta
    _, final = optimised_config(run, config.model_dump(exclude_none=True), name, "optimised.yaml")
    evaluation = config_specs(final)
    assert evaluation.passed[0], {k: v[0] for k, v in evaluation.values.items()}
    theta = float(np.degrees(evaluate(design_from_config(final), parts=False).theta[0]))
    assert theta == run.steps["e:final"].theta_deg == run.final.theta_deg
    # no design of the brute force's grid meets every spec at a theta more than 1 % below the answer
    best, evaluated = brute_force(config, variant, theta / 1.01)
    assert theta <= best * 1.01 + 1e-12, (theta, best, evaluated)
    if variant == "held":
        assert final.geometry.h == config.geometry.h


def test_simona_h_free_reaches_zero_coupling_with_every_spec_met(runs):
    """The regression of issue 11: the h-free run ended at 13.78 deg though designs of ~0 deg meet
    every spec inside its bounds."""
    config, run = runs["simona", "free"]
    final = run.steps["e:final"]
    assert run.specs_ok and all(entry["ok"] for entry in final["specs"].values())
    assert final.theta_deg < 0.01


def test_the_answer_is_never_worse_than_a_design_of_the_run(runs):
    """h free contains h held: the h-free answer is no worse than the h-held one (SIMONA was 13.78
    vs 8.60 deg before), and no design of steps (c), (d) or the grid that meets every spec beats it."""
    for name in ("case_a", "case_b", "simona"):
        held, free = runs[name, "held"][1], runs[name, "free"][1]
        assert free.final.theta_deg <= held.final.theta_deg * (1 + 1e-9) + 1e-12
        for run in (held, free):
            answer = run.search.best["final"]["theta_deg"]
            for stage in ("procedure", "global", "refinement"):
                best = run.search.best[stage]
                if best is not None and best["violation"] == 0:
                    assert answer <= best["theta_deg"] * (1 + 1e-9) + 1e-12


def test_refinements_that_stop_early_lose_nothing(runs):
    """Case B held: a start meets every spec at theta ~ 0 and every refinement stops there; Case A
    held: its four starts meet at one optimum and three of them stop.  Either way the answer is the
    best design any refinement visited, and the brute-force test above holds it to the grid."""
    for name, reason in (("case_b", "met every spec at zero"), ("case_a", "joined refinement")):
        run = runs[name, "held"][1]
        starts = run.search.refinement.starts
        assert any(reason in (start["stopped"] or "") for start in starts), starts
        visited = [start["best_visited_objective_deg"] for start in starts if start["best_visited_objective_deg"]
                   is not None]
        assert run.search.best["final"]["objective_deg"] <= min(visited) * (1 + 1e-9) + 1e-15
    assert runs["case_b", "held"][1].search.best["final"]["theta_deg"] <= 1e-12


def test_bounds_and_special_families_are_reported(runs):
    """SIMONA h free ends at n = 1, h = -H/2 = -1.1 (both on a bound) with equal weights: family A,
    whose residual is checked here from K and B built for that design from scratch."""
    config, run = runs["simona", "free"]
    final = run.steps["e:final"]
    point = run.final.point
    assert "n = 1 (upper bound)" in run.at_bounds and "h = -1.1 (lower bound)" in run.at_bounds
    assert point["n"] == 1.0 and point["h"] == -1.1
    families = [f["family"] for f in final["special_family"]]
    assert "A" in families
    design = design_from_config(config, n=np.array([point["n"], 0.9]), h=np.array([point["h"], -0.5]),
                                alpha=point["alpha"], beta=point["beta"])
    result = evaluate(design, parts=False)
    # an independent look at family A: the (y, rx) coupling entries of K and B vanish at the answer
    assert abs(result.K_unit.c[0]) < 1e-12 * result.K_unit.t[0] * design.L[0]
    assert abs(result.B.c[0]) < 1e-12 * result.B.t[0] * design.L[0]
    residual = family_residuals(result.K_unit, result.B, design.L)
    assert residual["A"][0] < FAMILY_TOLERANCE < residual["A"][1]
    # a design of the held variant away from both families reports none
    held = runs["case_a", "held"][1]
    assert held.steps["e:final"]["special_family"] == [] and held.at_bounds == ()


def test_differential_evolution_is_a_seeded_second_global_method():
    """search: differential_evolution keeps to its budget, meets every spec on Case B, reports what it
    searched, and gives the same answer again (seeded)."""
    config = load_config("case_b", ["optimize.search=differential_evolution", "optimize.full_evaluations=300",
                                    "optimize.resolution=31", "optimize.refine_starts=1"])
    run = run_optimize(config)
    evolution = run.search.to_dict()["evolution"]
    assert run.search.method == "differential_evolution" and "grid" not in run.search.to_dict()
    assert 0 < evolution["evaluations"] <= 300 and evolution["seed"] == 0
    assert "differential evolution" in guarantee(run) and "no grid guarantee" in guarantee(run)
    assert run.specs_ok
    if evolution["best"] is not None:
        assert run.final.theta_deg <= evolution["best"]["theta_deg"] * (1 + 1e-9) + 1e-12
    assert run_optimize(config).final == run.final
