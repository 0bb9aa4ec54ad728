"""``optimize.objective``: sspm optimize minimising the coupling over the workspace or over unknown joint
weights instead of theta at neutral, held to independent computations.

The config is Case A with unequal weights and two specs only, where the four objectives have
different minimisers (on the bundled Case A every spec binds and all four end at one design).  The
brute force is a dense grid over (n, alpha, beta) through the config path; its objectives come from
the model directly: theta at every workspace sample (``workspace_samples`` and ``pose_coupling``) and
theta for every weight draw (``evaluate`` of the design repeated once per draw, the draws of
``sspm tolerance``), none of the optimiser's code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sspm_cli.config.load import ConfigError, load_config
from sspm_cli.config.resolve import config_limits, config_specs, design_from_config
from sspm_cli.model.evaluate import evaluate
from sspm_cli.model.pose_coupling import pose_coupling
from sspm_cli.model.specs import evaluate_specs, workspace_samples
from sspm_cli.reports.optimize import guarantee, optimised_config
from sspm_cli.studies.optimize import run_optimize
from sspm_cli.studies.tolerance import Draws, block_weights, config_weight_sampling, run_tolerance

DRAWS = 200
BASE = ["damping.weights=[3, 1, 1, 1, 0.2]", "specs={workspace_volume: 0.25, condition_number: 5}",
        "tolerance.weights={distribution: uniform, range: [0, 1]}", f"optimize.weight_samples={DRAWS}",
        "optimize.resolution=21", "optimize.grid_points=9", "optimize.grid_splits=3", "optimize.refine_starts=1"]
OBJECTIVES = ("workspace_max", "workspace_mean", "weights_p90")
#: workspace_max on a finer grid with a budget whose first pass is a coarser grid, so that its grid
#: stage stops on its lower bound before the last cell (the claim the grid test checks).
MORE = {"workspace_max": ["optimize.grid_points=13", "optimize.objective_evaluations=200"]}
#: Brute-force points per axis of n, alpha, beta.
POINTS = 9


def _config(objective=None, *more):
    return load_config("case_a", BASE + list(more) + ([f"optimize.objective={objective}"] if objective else []))


def workspace_measures(config, design):
    """(largest, volume-weighted mean) theta (deg) over the workspace samples, from theta at every
    sample pose."""
    limits = config_limits(config, design)
    samples = workspace_samples(design, limits)
    theta = np.degrees(pose_coupling(design, samples.pose).theta)          # (Q, N)
    assert np.all(samples.pose[0] == 0)  # the neutral pose is a sample: theta there bounds the largest
    return theta.max(axis=0), np.sum(samples.weight * theta, axis=0) / np.sum(samples.weight, axis=0)


def weights_p90(config, design):
    """The 90th percentile of theta (deg) over the first ``DRAWS`` weight samples of sspm tolerance
    (seed 0), each design evaluated once per draw."""
    weights = block_weights(config, config_weight_sampling(config.tolerance.weights), Draws(DRAWS, 0), 0)
    size = design.size
    repeated = design.take(np.repeat(np.arange(size), DRAWS)).with_values(weights=np.tile(weights, (size, 1)))
    theta = np.degrees(evaluate(repeated, parts=False).theta).reshape(size, DRAWS)
    return np.percentile(theta, 90, axis=1)


def meets_every_spec(config, design):
    """(N,) whether each design meets every spec, by the config path (config_specs without the coupling
    over the workspace, which these specs do not need)."""
    assert "coupling_over_workspace" not in config.specs.required()
    return evaluate_specs(design, config_limits(config, design), config.specs.required(),
                          strut_diameter=config.limits.strut_diameter,
                          characteristic_length=config.limits.characteristic_length, coupling=False).passed


def measures(config, design, names=("neutral", "workspace", "weights_p90")) -> dict:
    """The objectives of a batch of designs, independently (``workspace``: both workspace objectives)."""
    out = {}
    if "neutral" in names:
        out["neutral"] = np.degrees(evaluate(design, parts=False).theta)
    if "workspace" in names:
        out["workspace_max"], out["workspace_mean"] = workspace_measures(config, design)
    if "weights_p90" in names:
        out["weights_p90"] = weights_p90(config, design)
    return out


@pytest.fixture(scope="module")
def brute():
    """Every objective on the dense grid's designs that meet every spec."""
    config = _config()
    top = 0.99 * math.pi / config.p
    axes = [np.linspace(0.2, 1.0, POINTS), np.linspace(0, min(0.5, top), POINTS), np.linspace(0, min(0.5, top), POINTS)]
    n, alpha, beta = (x.ravel() for x in np.meshgrid(*axes, indexing="ij"))
    design = design_from_config(config, n=n, alpha=alpha, beta=beta)
    return measures(config, design.take(np.flatnonzero(meets_every_spec(config, design))))


@pytest.fixture(scope="module")
def runs():
    return {name: run_optimize(_config(name, *MORE.get(name, []))) for name in OBJECTIVES}


def _answer(run):
    """The optimised config as sspm evaluate loads it, and its design."""
    _, final = optimised_config(run, run.config.model_dump(exclude_none=True), "case_a", "optimised.yaml")
    return final, design_from_config(final)


@pytest.mark.parametrize("name", OBJECTIVES)
def test_the_answer_beats_a_brute_force_by_its_objective_and_meets_every_spec(runs, brute, name):
    run = runs[name]
    final, design = _answer(run)
    assert run.specs_ok and config_specs(final).passed[0]
    value = run.objective["value_deg"]
    assert value <= np.nanmin(brute[name]) * 1.01, (value, np.nanmin(brute[name]))
    # the brute force's answers by the other objectives are worse by this one: the test can tell them apart
    by_theta = brute[name][np.nanargmin(brute["neutral"])]
    assert by_theta > value * 1.03, (by_theta, value)


def test_theta_at_neutral_bounds_the_workspace_max(brute):
    """The lower bound the grid stage of workspace_max stops on, on every brute-force design."""
    assert np.all(brute["workspace_max"] >= brute["neutral"] - 1e-9)
    assert np.all(brute["workspace_max"] >= brute["workspace_mean"])


@pytest.mark.parametrize("name", OBJECTIVES)
def test_the_reported_objective_is_the_answers_own(runs, name):
    run = runs[name]
    final, design = _answer(run)
    independent = {key: float(value[0]) for key, value in measures(final, design).items()}
    assert run.objective["name"] == name
    for key, measure in run.objective["measures"].items():
        assert measure["final_deg"] == pytest.approx(independent[key], rel=1e-9, abs=1e-12), key
    assert run.objective["value_deg"] == run.objective["measures"][name]["final_deg"]
    assert run.search.best["final"]["objective_deg"] == pytest.approx(independent[name], rel=1e-9)


def test_weights_p90_is_sspm_tolerances_percentile(runs):
    """The same draws as ``sspm tolerance --samples N --seed S`` on the answer's config."""
    run = runs["weights_p90"]
    final, _ = _answer(run)
    tolerance = run_tolerance(final, config_weight_sampling(final.tolerance.weights), final.tolerance, Draws(DRAWS, 0))
    assert run.objective["value_deg"] == pytest.approx(tolerance.summary().stats["p90"], rel=1e-9)


def _grid(config, stride=1):
    """The step (e) grid as the README states it: ``grid_points`` values of n and of s = alpha + beta
    over the bounds (every ``stride``-th of them), ``grid_splits`` points of each line inside the
    alpha, beta bounds."""
    o = config.optimize
    top = 0.99 * math.pi / config.p
    a_hi, b_hi = min(o.bounds.alpha[1], top), min(o.bounds.beta[1], top)
    n, s, f = np.meshgrid(np.linspace(*o.bounds.n, o.grid_points)[::stride],
                          np.linspace(0, a_hi + b_hi, o.grid_points)[::stride],
                          np.linspace(0, 1, o.grid_splits), indexing="ij")
    first, last = np.maximum(0, s - b_hi), np.minimum(a_hi, s)
    alpha = first + f * (last - first)
    return design_from_config(config, n=n.ravel(), alpha=alpha.ravel(), beta=(s - alpha).ravel())


@pytest.mark.parametrize("name", OBJECTIVES)
def test_the_grid_stage_finds_the_grids_best_by_its_objective(runs, name):
    """The grid stage's claim: its best is the best grid design meeting every spec by the objective
    (workspace_max stopped on its lower bound, weights_p90 in its own order, workspace_mean every design)."""
    run = runs[name]
    grid = run.search.to_dict()["grid"]
    design = _grid(run.config)
    values = measures(run.config, design.take(np.flatnonzero(meets_every_spec(run.config, design))),
                      [name.split("_")[0] if name.startswith("workspace") else name])[name]
    assert not grid["budget_exhausted"]
    assert grid["best"]["objective_deg"] == pytest.approx(np.nanmin(values), rel=1e-9)
    if name == "workspace_max":  # it stopped on the bound: cells were left out, and objectives skipped
        assert grid["bound_closed"] and grid["stride"] > 1
        assert grid["cells_evaluated"] < grid["cells_passing_neutral"]
        assert grid["objective_evaluations"] < grid["full_evaluations"]
    assert grid["order"] == {"workspace_max": "bound", "workspace_mean": "all", "weights_p90": "exact"}[name]
    # the guarantee states the objective, what it is computed over and how the grid was searched
    sentence = guarantee(run)
    assert {"workspace_max": "until the best found was at most the next bound", "workspace_mean": "no cheap bound",
            "weights_p90": f"{DRAWS} draws of tolerance.weights"}[name] in sentence
    assert run.search.objective == name


def test_a_budget_that_runs_out_is_stated():
    """workspace_max with too few full evaluations to close the bound: the sentence says the answer is
    not the grid's best."""
    run = run_optimize(_config("workspace_max", "optimize.full_evaluations=6", "optimize.refine_starts=0"))
    assert run.search.to_dict()["grid"]["budget_exhausted"]
    assert "not necessarily the grid's best" in guarantee(run)
    assert "optimize.full_evaluations budget of 6 ran out" in guarantee(run)


def test_workspace_mean_coarsens_the_grid_to_its_budget_and_says_so():
    """With objective_evaluations too small for the grid, workspace_mean takes every k-th grid point of
    each axis, and its best is the best of that coarser grid."""
    run = run_optimize(_config("workspace_mean", "optimize.objective_evaluations=60", "optimize.refine_starts=0"))
    grid = run.search.to_dict()["grid"]
    stride = grid["stride"]
    assert stride > 1 and not grid["budget_exhausted"] and grid["objective_evaluations"] <= 60
    assert f"every {stride}" in guarantee(run) and "optimize.objective_evaluations" in guarantee(run)
    assert grid["axes"]["n"]["points"] == len(range(0, run.config.optimize.grid_points, stride))
    design = _grid(run.config, stride)
    values = measures(run.config, design.take(np.flatnonzero(meets_every_spec(run.config, design))),
                      ["workspace"])["workspace_mean"]
    assert grid["best"]["objective_deg"] == pytest.approx(np.nanmin(values), rel=1e-9)


@pytest.mark.parametrize("overrides, words", [
    (["optimize.objective=weights_p90"], ["optimize.objective", "needs tolerance.weights", "range: [0, 1]"]),
    (["optimize.objective=workspace_mean", "limits={}", "specs={}"], ["optimize.objective", "needs limits.stroke"]),
    (["optimize.objective=theta"], ["optimize.objective", "'workspace_max'"]),
    (["tolerance.weights={distribution: loguniform, range: [0, 1]}"], ["tolerance.weights.range", "lo > 0"]),
    (["tolerance.weights={range: [1, 1]}"], ["tolerance.weights.range", "lo < hi"]),
    (["optimize.weight_samples=5"], ["optimize.weight_samples", "10"]),
])
def test_config_errors_name_the_key_and_the_fix(sspm, tmp_path, overrides, words):
    with pytest.raises(ConfigError) as error:
        load_config("case_a", overrides)
    for word in words:
        assert word in str(error.value), str(error.value)
    result = sspm("optimize", "case_a", *[arg for o in overrides for arg in ("--set", o)], cwd=tmp_path)
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert words[0] in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "sspm-out").exists()
