"""``sspm tradeoff``: each point of a front is no worse than a separate ``sspm optimize`` run with that
limit (+1 %), its YAML meets its specs when evaluated on its own, the fronts are monotone, an
infeasible point says so with its least violation; the margins at a limit against a direct evaluation.

The fronts and the separate runs are module fixtures on Case A with smaller maps and grid and two
refinement starts (the same settings for both; a front refines each point from one start of its own
whatever the setting, and at these four limits the separate runs' third and fourth starts join the
first): two fronts, four separate runs; the Dask front is held to the in-process front of the fixture."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import sspm_cli as sspm
from sspm_cli.cli.app import app
from sspm_cli.model.specs import AT_LEAST, QUANTITY
from sspm_cli.reports.optimize import load_optimised
from sspm_cli.reports.tradeoff import point_yaml
from sspm_cli.studies.optimize.settings import resolve_settings
from sspm_cli.studies.optimize.space import DesignSpace, tie_break_name
from sspm_cli.studies.tradeoff import limit_axis
from sspm_cli.studies.tradeoff.limits import base_space, margins_at

SMALL = {"optimize.resolution": 21, "optimize.grid_points": 11, "optimize.refine_starts": 2}
FRONTS = {"workspace_volume": [0.25, 0.35, 3.0], "strut_clearance": [0.03, 0.08]}
SEPARATE = [("workspace_volume", 0.25), ("workspace_volume", 0.35), ("strut_clearance", 0.03),
            ("strut_clearance", 0.08)]


@pytest.fixture(scope="module")
def config():
    return sspm.load_config("case_a", SMALL)


@pytest.fixture(scope="module")
def fronts(config):
    return {key: sspm.tradeoff(config, spec=key, values=values) for key, values in FRONTS.items()}


@pytest.fixture(scope="module")
def separate(config):
    return {(key, value): sspm.optimize(config.replace({f"specs.{key}": value})) for key, value in SEPARATE}


def _point(front, key, value):
    return next(p for p in front.points if p.limits[key] == value)


def test_margins_at_a_limit_equal_a_direct_evaluation(config):
    """The margins at a limit made from the base margins (required 1) equal those of the config with
    that limit, and ``value / required - 1`` of the spec's own value."""
    settings = resolve_settings(config)
    tie, _ = tie_break_name(config, settings)
    axes = (limit_axis(config, "workspace_volume", [0.3]), limit_axis(config, "accuracy", [2.0]))
    base = base_space(DesignSpace.from_config(config, tie), axes)
    limits = {"workspace_volume": 0.3, "accuracy": 2.0}
    direct = DesignSpace.from_config(config.replace({f"specs.{k}": v for k, v in limits.items()}), tie)
    points = {"n": [0.5, 0.65, 0.8], "h": [-0.16] * 3, "alpha": [0.1, 0.2, 0.05], "beta": [0.05, 0.1, 0.2]}
    design = base.design(points)
    mapped = margins_at(base.margins(design)[0], limits, direct.spec_names)
    expected, _, _ = direct.margins(design)
    values = base.evaluate_specs(design, list(limits)).values
    for name in direct.spec_names:
        np.testing.assert_allclose(mapped[name], expected[name], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(mapped["workspace_volume"], values["workspace_volume"] / 0.3 - 1, rtol=1e-12)
    np.testing.assert_allclose(mapped["accuracy"], 1 - values["accuracy"] / 2.0, rtol=1e-12)


@pytest.mark.parametrize("key, value", SEPARATE)
def test_point_no_worse_than_a_separate_optimize_run(fronts, separate, key, value):
    point, run = _point(fronts[key], key, value), separate[(key, value)]
    assert run.specs_ok and point.feasible
    assert point.theta_deg <= 1.01 * run.final.theta_deg


@pytest.mark.parametrize("key, value", SEPARATE + [("workspace_volume", 3.0)])
def test_point_yaml_evaluated_alone_meets_its_specs(fronts, config, key, value):
    """The point's YAML, read back and evaluated by ``sspm evaluate``'s study, has the point's theta and
    meets every spec at the point's limits (or fails exactly the specs the point says)."""
    point = _point(fronts[key], key, value)
    raw = sspm.load_config("case_a", SMALL).model_dump(mode="json", exclude_none=True)
    loaded = load_optimised(point_yaml(point, raw, "case_a", 1), "point.yaml")
    assert loaded.specs.required()[key] == value
    evaluation = sspm.evaluate(loaded)
    assert evaluation.theta_deg == pytest.approx(point.theta_deg, rel=1e-9)
    failing = [name for name in loaded.specs.required() if not bool(evaluation.specs.ok(name)[0])]
    assert failing == point.failing


@pytest.mark.parametrize("key", list(FRONTS))
def test_front_is_monotone(fronts, key):
    """A looser limit never gives a worse optimum: along the limits from loosest to tightest, feasible
    points come first and their theta never falls."""
    front = fronts[key]
    at_least = QUANTITY[key].sense == AT_LEAST
    ordered = sorted(front.points, key=lambda p: p.limits[key], reverse=not at_least)
    feasible = [p.feasible for p in ordered]
    assert feasible == sorted(feasible, reverse=True)
    theta = [p.objective_deg for p in ordered if p.feasible]
    assert all(b >= a - 1e-9 for a, b in zip(theta, theta[1:]))
    assert front.monotone and not front.breaks


def test_infeasible_point_reports_its_least_violation(fronts):
    """workspace_volume >= 3 m^3 is out of reach: the point says so, failing that spec alone, and its
    violation is the spec's own shortfall at its design, evaluated alone."""
    point = _point(fronts["workspace_volume"], "workspace_volume", 3.0)
    assert not point.feasible and point.failing == ["workspace_volume"]
    volume = sspm.evaluate(point.design.config.replace({"specs.workspace_volume": 3.0})).specs.values["workspace_volume"][0]
    assert point.violation == pytest.approx(1 - volume / 3.0, rel=1e-9)
    assert point.to_dict()["feasible"] is False


#: The command line test's settings: the files and words of the command, not how good its answer is
#: (the fixtures above hold that): no refinement, the grid's answers.
CLI_SMALL = ["--set", "optimize.resolution=21", "--set", "optimize.grid_points=11", "--set", "optimize.refine_starts=0"]


def test_cli_writes_the_front(tmp_path):
    """``sspm tradeoff --json`` on a two-point front: the files, one YAML a point, the report's words."""
    out = tmp_path / "front"
    result = CliRunner().invoke(app, ["tradeoff", "case_a", "--spec", "strut_clearance=0.03,0.06", *CLI_SMALL,
                                      "--json", "--out", str(out)])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert [p["limits"]["strut_clearance"] for p in report["points"]] == [0.03, 0.06]
    assert report["monotonicity"].startswith("monotone")
    assert all("never worse" in p["guarantee"] for p in report["points"])
    assert sorted(path.name for path in (out / "points").glob("point-*.yaml")) == ["point-01.yaml", "point-02.yaml"]
    assert (out / "tradeoff.csv").read_text().count("\n") == 3 and (out / "tradeoff.png").stat().st_size > 0
    # a second run into the same folder replaces the first one's files (one commit, points included)
    again = CliRunner().invoke(app, ["tradeoff", "case_a", "--spec", "strut_clearance=0.03", *CLI_SMALL, "--json",
                                     "--out", str(out)])
    assert again.exit_code == 0, again.output
    assert sorted(path.name for path in (out / "points").glob("point-*.yaml")) == ["point-01.yaml"]


@pytest.mark.parametrize("spec, words", [("foo=1:2:3", "not a spec with a limit"),
                                         ("strut_clearance=0", "> 0"), ("workspace_volume", "expected KEY=")])
def test_cli_bad_spec_is_one_line(spec, words):
    result = CliRunner().invoke(app, ["tradeoff", "case_a", "--spec", spec])
    assert result.exit_code == 2
    assert words in result.output and "Traceback" not in result.output


def test_points_refined_on_dask_match_the_in_process_front(config, fronts):
    """The refinements as Dask tasks (a local cluster in this process) give the in-process front's
    answers (the fixture's, at the same limits) to 1 %, monotone."""
    from sspm_cli.studies.sweep_dask import dask_client

    with dask_client(workers=1, processes=False) as client:
        there = sspm.tradeoff(config, spec="workspace_volume", values=[0.25, 0.35], client=client)
    assert there.monotone and [b.limits["workspace_volume"] for b in there.points] == [0.25, 0.35]
    for b in there.points:
        a = _point(fronts["workspace_volume"], "workspace_volume", b.limits["workspace_volume"])
        assert a.feasible and b.feasible
        assert b.theta_deg == pytest.approx(a.theta_deg, rel=0.01)
