"""The answer block of ``sspm optimize`` (``run.answer``, the report's ``answer``), each number held to an
independent computation: every binding spec's relaxed theta against a full optimize run with that
limit relaxed, the robustness numbers against ``sspm tolerance`` on the same draws and a pose-by-pose
workspace evaluation, and the least-violation stage of the infeasible 10-strut Case B against a
brute force (differential evolution) over the same coordinates."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import sspm_cli as sspm
from helpers import optimize_call
from sspm_cli.cli.commands.optimize import exit_status
from sspm_cli.config.load import load_config
from sspm_cli.model.pose_coupling import pose_coupling
from sspm_cli.model.samples import workspace_samples
from sspm_cli.reports.optimize import answer_verdict
from sspm_cli.studies.optimize.problem import SearchProblem
from sspm_cli.studies.optimize.robustness import DEFAULT_WEIGHT_FACTOR, robust_draws, robustness, weight_theta_deg
from sspm_cli.studies.optimize.settings import ORDER, point_config, resolve_settings, start_point
from sspm_cli.studies.optimize.space import DesignSpace, tie_break_name, violation

SMALL = ["optimize.grid_points=11", "optimize.refine_starts=2", "optimize.resolution=51"]
#: The issue's infeasible case (the maps coarser: they do not enter step (e)).
INFEASIBLE = ["struts=10", "optimize.h=free", "optimize.resolution=51"]


def _space(config):
    settings = resolve_settings(config)
    return DesignSpace.from_config(config, tie_break_name(config, settings)[0]), settings


@pytest.fixture(scope="module")
def case_a_call(sspm_module, tmp_path_factory):
    """One ``sspm optimize case_a --check --json`` of the small search: (its config, the run it
    computed, the completed call), read by the tests of the answer and of the command alike."""
    return optimize_call(sspm_module, "case_a", SMALL, tmp_path_factory.mktemp("case_a") / "a", "--check")


@pytest.fixture(scope="module")
def case_a(case_a_call):
    config, run, _ = case_a_call
    return config, run


@pytest.fixture(scope="module")
def relaxed_runs(case_a):
    """An independent full optimize run per binding spec, with that one limit relaxed in the config."""
    config, run = case_a
    runs = {}
    for entry in run.answer.binding:
        relaxed = load_config("case_a", SMALL + [f"specs.{entry.spec}={entry.relaxed_limit!r}"])
        runs[entry.spec] = (relaxed, sspm.optimize(relaxed))
    return runs


def test_case_a_is_feasible_not_decoupled_and_says_what_binds(case_a):
    config, run = case_a
    answer = run.answer
    assert answer.feasible and answer.violation == 0
    assert answer.theta_deg == run.final.theta_deg and answer.threshold_deg == config.optimize.threshold
    assert answer.decoupled is (run.final.theta_deg <= config.optimize.threshold) is False
    # binding: exactly the specs met with a margin under 1e-3 at the answer
    margins = run.steps["e:final"]["specs"]
    assert {b.spec for b in answer.binding} == {name for name, e in margins.items() if e["ok"] and e["margin"] < 1e-3}
    assert answer.binding and answer.limited_by == tuple(b.spec for b in answer.binding)


def test_each_relaxed_theta_is_feasible_and_no_better_than_a_full_run_with_that_limit(case_a, relaxed_runs):
    config, run = case_a
    for entry in run.answer.binding:
        relaxed_config, full = relaxed_runs[entry.spec]
        assert entry.relaxed_limit == pytest.approx(entry.limit * (1 - config.optimize.relax_fraction))
        assert full.specs_ok
        # the re-solved design meets every relaxed spec, evaluated alone as sspm evaluate does
        evaluation = sspm.evaluate(point_config(relaxed_config, entry.design))
        assert bool(evaluation.specs.passed[0]), entry.spec
        assert evaluation.theta_deg == pytest.approx(entry.theta_deg_relaxed, rel=1e-9)
        # a warm-started local re-solve: never worse than the answer, no better than the full run by > 1 %
        assert entry.theta_deg_relaxed <= run.answer.theta_deg + 1e-12
        assert entry.theta_deg_relaxed >= 0.99 * full.final.theta_deg, (entry.spec, full.final.theta_deg)


def test_robustness_equals_sspm_tolerance_on_the_same_draws():
    config = load_config("case_a", SMALL + ["tolerance.weights={distribution: uniform, range: [0, 1]}",
                                            "optimize.weight_samples=400", "optimize.seed=3"])
    space, _ = _space(config)
    start = start_point(config)
    final = start | {"n": 0.64, "alpha": 0.095, "beta": 0.06}
    result = robustness(config, space, start, final)
    assert result.weights_source == "tolerance.weights" and result.weight_samples == 400
    for point, numbers in ((final, result.answer), (start, result.start)):
        tolerance = sspm.tolerance(point_config(config, point), samples=400, seed=3)
        theta = tolerance.theta_deg[tolerance.valid]
        assert theta.size == 400
        assert numbers.weights_median_deg == pytest.approx(float(np.percentile(theta, 50)), rel=1e-12)
        assert numbers.weights_p90_deg == pytest.approx(float(np.percentile(theta, 90)), rel=1e-12)


def test_robustness_workspace_equals_a_pose_by_pose_evaluation(case_a):
    config, run = case_a
    space, _ = _space(config)
    point = run.final.point
    design = space.design({name: [point[name]] for name in ORDER})
    samples = workspace_samples(design, space.limits(design))
    theta = np.array([np.degrees(pose_coupling(design, samples.pose[q:q + 1]).theta[0, 0])
                      for q in range(samples.pose.shape[0])])
    weight = samples.weight[:, 0]
    robust = run.answer.robustness.answer
    assert robust.workspace_max_deg == pytest.approx(theta.max(), rel=1e-9)
    assert robust.workspace_mean_deg == pytest.approx(np.sum(weight * theta) / np.sum(weight), rel=1e-9)


def test_default_weight_draws_stay_within_a_factor_two_and_keep_the_ties():
    config = load_config("case_b", ["limb=SPS", "damping.weights=[1, 1, 0.3, 0.3, null]"])
    space, _ = _space(config)
    draws = robust_draws(config, space)
    assert draws.source == "default" and draws.count == config.optimize.weight_samples
    nominal = np.asarray(config.effective_weights())
    ratio = draws.weights[:, :4] / nominal[:4]
    assert ratio.min() >= 1 / DEFAULT_WEIGHT_FACTOR and ratio.max() <= DEFAULT_WEIGHT_FACTOR
    assert ratio.min() < 0.6 and ratio.max() > 1.8  # the whole factor-2 range is used
    # SPS: w1 = w2, w3 = w4 and w5 the series value of w1 and w3, in every draw
    w = draws.weights
    assert np.array_equal(w[:, 0], w[:, 1]) and np.array_equal(w[:, 2], w[:, 3])
    assert np.allclose(w[:, 4], w[:, 0] * w[:, 2] / (w[:, 0] + w[:, 2]), rtol=1e-12)
    # theta of each draw equals sspm evaluate of the config with those weights
    point = start_point(config)
    theta = weight_theta_deg(space, point, w[:12])
    direct = [sspm.evaluate(config.replace(damping={"weights": [float(v) for v in row[:4]] + [None]})).theta_deg
              for row in w[:12]]
    assert theta == pytest.approx(direct, rel=1e-9)
    assert robustness(config, space, point, point).answer.weights_median_deg == pytest.approx(
        float(np.median(weight_theta_deg(space, point, w))), rel=1e-12)


@pytest.fixture(scope="module")
def infeasible():
    config = load_config("case_b", INFEASIBLE)
    return config, sspm.optimize(config)


def _brute_force_least_violation(config) -> float:
    """Differential evolution (SciPy, 512 designs) over the search coordinates (n, h, s, f), minimising
    the total violation of designs evaluated one batch per generation: independent of the grid."""
    from scipy.optimize import differential_evolution

    space, settings = _space(config)
    problem = SearchProblem(space, settings, start_point(config)["h"])

    def total(u):
        columns = np.atleast_2d(np.asarray(u).T)
        points = [problem.point(column) for column in columns]
        evaluated = space.evaluate({name: [p[name] for p in points] for name in ORDER})
        value = violation(evaluated.margins)
        return np.where(np.isfinite(evaluated.theta_deg), value, np.inf)

    result = differential_evolution(total, [(0.0, 1.0)] * problem.dimension, maxiter=7, popsize=16, seed=1,
                                    polish=False, vectorized=True, updating="deferred", tol=0.0)
    return float(result.fun)


def test_infeasible_case_least_violation_within_five_percent_of_brute_force(infeasible):
    config, run = infeasible
    answer = run.answer
    assert not answer.feasible and not run.specs_ok and answer.failing
    lowest = answer.least_violation
    # its violation is that of its design evaluated alone
    space, _ = _space(config)
    alone = space.evaluate({name: [lowest.point[name]] for name in ORDER})
    assert lowest.violation == pytest.approx(float(violation(alone.margins)[0]), rel=1e-9, abs=1e-12)
    assert lowest.violation <= answer.violation
    assert lowest.violation <= 1.05 * _brute_force_least_violation(config)
    # each failing spec's shortfall is minus its margin at the answer
    for shortfall in answer.failing:
        assert shortfall.shortfall == pytest.approx(-run.final.margins[shortfall.spec], rel=1e-9)
    for entry in answer.feasible_without:
        others = [name for name in space.spec_names if name != entry.spec]
        design = space.evaluate({name: [entry.design[name]] for name in ORDER})
        assert float(violation(design.margins, others)[0]) == pytest.approx(entry.violation_of_others, abs=1e-9)
        assert entry.feasible is (entry.violation_of_others == 0)


def test_check_exits_3_when_not_decoupled_and_the_answer_comes_first(case_a_call):
    _, run, result = case_a_call
    assert result.returncode == 3, result.stderr
    report = json.loads(result.stdout)
    assert next(iter(report)) == "answer" and report["specs_ok"]
    assert report["answer"]["theta_deg"] == run.answer.theta_deg  # the run the other tests read
    assert report["answer"]["verdict"].startswith("not decoupled: theta 2")
    assert "limited by" in report["answer"]["verdict"]
    assert all("at most" in entry["words"] for entry in report["answer"]["binding"])
    # the rule itself, either way, and the verdict of a decoupled answer
    assert exit_status(report, check=False) == 0
    assert exit_status(report | {"answer": report["answer"] | {"decoupled": True}}, check=True) == 0
    assert exit_status(report | {"specs_ok": False, "answer": report["answer"] | {"decoupled": True}}, check=False) == 3


def test_the_verdict_says_it_either_way(case_a):
    config, run = case_a
    answer = run.answer
    theta = f"{answer.theta_deg:.4g}"
    names = [b.spec for b in answer.binding]
    limited = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
    assert answer_verdict(answer) == f"not decoupled: theta {theta} deg > 10 deg; limited by {limited}"
    loose = dataclasses.replace(answer, threshold_deg=30.0, decoupled=True, binding=())
    assert answer_verdict(loose) == (f"decoupled: theta {theta} deg <= 30 deg; every spec met, none binds "
                                     f"(the least theta of the search space)")
