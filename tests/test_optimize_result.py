"""The typed result of ``sspm optimize`` (:class:`sspm_cli.studies.optimize.OptimizeResult`) and the
objectives registry: ``run.to_dict()`` is in ``sspm optimize --json`` with the same values, the steps
are found by key, the answer's ``Config`` evaluates to the reported theta, and the config's allowed
objectives and their needs come from the registry."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import sspm_cli as sspm
from helpers import optimize_call
from sspm_cli.config.load import ConfigError, load_config
from sspm_cli.config.schema import OPTIMIZE_OBJECTIVES, Optimize
from sspm_cli.model.objectives import OBJECTIVES, ObjectiveInputs
from sspm_cli.render.output import dumps
from sspm_cli.studies.optimize import OptimizeResult, OptimizeRun, run_optimize
from sspm_cli.studies.optimize.result import STEP_KEYS

SMALL = ["optimize.grid_points=11", "optimize.refine_starts=2", "optimize.resolution=51"]


def _without_times(value):
    """``value`` with every time (a key naming seconds) left out: two runs differ only there."""
    if isinstance(value, dict):
        return {key: _without_times(item) for key, item in value.items() if "second" not in key}
    if isinstance(value, list):
        return [_without_times(item) for item in value]
    return value


def _assert_within(part, whole, where="run"):
    """Every key of ``part`` is in ``whole`` with the same value (lists item by item); ``whole`` may
    hold more keys (the report's words)."""
    if isinstance(part, dict):
        assert isinstance(whole, dict), where
        for key, item in part.items():
            assert key in whole, f"{where}.{key} missing"
            _assert_within(item, whole[key], f"{where}.{key}")
    elif isinstance(part, list):
        assert isinstance(whole, list) and len(part) == len(whole), where
        for k, (a, b) in enumerate(zip(part, whole)):
            _assert_within(a, b, f"{where}[{k}]")
    else:
        assert part == whole, (where, part, whole)


@pytest.fixture(scope="module")
def case_b_call(sspm_module, tmp_path_factory):
    """One ``sspm optimize case_b --json`` of the small search: (its config, the run it computed, the
    completed call).  That the API computes the same run is test_a_run_is_the_same_again's (a run of
    its own through ``run_optimize``)."""
    return optimize_call(sspm_module, "case_b", SMALL, tmp_path_factory.mktemp("case_b") / "run")


@pytest.fixture(scope="module")
def case_b(case_b_call):
    config, run, _ = case_b_call
    return config, run


def test_to_dict_is_in_the_json_report_with_the_same_values(case_b_call):
    config, run, result = case_b_call
    assert result.returncode == 0, result.stderr
    report = _without_times(json.loads(result.stdout))
    data = _without_times(json.loads(dumps(run.to_dict())))
    assert {"steps", "search", "specs_ok", "objective", "measures"} <= set(data)
    _assert_within(data, report)
    # what the report adds to a step is words: its title, and the guarantee of the answer
    assert set(report["steps"][-1]) - set(data["steps"][-1]) == {"title", "guarantee"}
    assert set(report["search"]) - set(data["search"]) == {"guarantee"}


def test_the_steps_are_found_by_key_and_the_answer_is_a_config(case_b):
    config, run = case_b
    assert isinstance(run, OptimizeResult) and OptimizeRun is OptimizeResult
    assert tuple(run.steps) == STEP_KEYS
    final = run.steps["e:final"]
    assert final.theta_deg == run.final.theta_deg and final["specs"] and run.specs_ok
    assert run.steps["d"]["tie_break"]["quantity"] == run.settings.tie_break
    # the answer's config evaluates to the reported theta and keeps the rest of the input config
    evaluation = sspm.evaluate(run.final.config)
    assert evaluation.theta_deg == pytest.approx(run.final.theta_deg, rel=1e-12, abs=1e-15)
    assert run.final.config.payload == config.payload and run.final.config.specs == config.specs
    assert run.final.point == {"n": run.final.n, "h": run.final.h, "alpha": run.final.alpha, "beta": run.final.beta}
    assert all(margin is not None and margin >= 0 for margin in run.final.margins.values())
    assert set(run.final.margins) == set(final["specs"])
    assert run.to_dict()["search"]["best"]["final"]["point"] == run.final.point


def test_the_configs_objectives_come_from_the_registry():
    assert OPTIMIZE_OBJECTIVES == {name: objective.needs for name, objective in OBJECTIVES.items()}
    allowed = Optimize.model_fields["objective"].annotation.__args__
    assert set(allowed) == set(OBJECTIVES)
    for name, objective in OBJECTIVES.items():
        if objective.needs is None:
            continue
        section, key = objective.needs.split(".")
        with pytest.raises(ConfigError, match=f"{name} needs {objective.needs}"):
            load_config("case_a", [f"optimize.objective={name}", f"{section}.{key}=null"])


def test_each_objective_measures_a_batch_with_nan_where_undefined():
    """Every registry measure takes a batch and returns one value (deg) per design: theta at neutral
    for ``neutral``, NaN for a design with no geometry."""
    from sspm_cli.config.resolve import config_limits, design_from_config
    from sspm_cli.model.epigraph import usable_theta_deg

    config = load_config("case_a", ["tolerance.weights={distribution: uniform, range: [0, 1]}"])
    design = design_from_config(config, n=np.array([0.9, 0.95, 50.0]))
    weights = np.random.default_rng(0).uniform(size=(50, 5))
    inputs = ObjectiveInputs(limits=config_limits(config, design), weights=weights)
    theta, _ = usable_theta_deg(design)
    for name, objective in OBJECTIVES.items():
        values = objective.measure(design, inputs)
        assert values.shape == (3,) and math.isnan(values[2]) and np.all(np.isfinite(values[:2])), name
        if objective.bounded_by_neutral or objective.epigraph:
            assert np.all(values[:2] >= theta[:2] - 1e-9), name
    np.testing.assert_array_equal(OBJECTIVES["neutral"].measure(design, inputs)[:2], theta[:2])


def test_a_run_is_the_same_again(case_b):
    config, run = case_b
    again = run_optimize(config)
    assert again.final == run.final
    assert _without_times(json.loads(dumps(again.to_dict()))) == _without_times(json.loads(dumps(run.to_dict())))
