"""Issues 25 and 26, the gaps left open: a limit of 0 relaxed by its absolute step and re-solved (held to
an independent full run at the relaxed limit), ``feasible_without`` re-solved when nothing is feasible
(held to an independent sampling of the same coordinates on the 10-strut Case B), the tradeoff's
``points/`` folder written in the run's one commit, and the tradeoff using only the optimize
package's public interface."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import numpy as np
import pytest

import sspm_cli as sspm
import sspm_cli.studies.optimize as optimize_package
from sspm_cli.config.load import load_config
from sspm_cli.model.specs import QUANTITIES, QUANTITY, margin_value, relative_margin
from sspm_cli.render.output import RunFolder, WriteError, write_text
from sspm_cli.reports.optimize import binding_words
from sspm_cli.studies.optimize.problem import SearchProblem
from sspm_cli.studies.optimize.settings import ORDER, point_config, resolve_settings, start_point
from sspm_cli.studies.optimize.space import DesignSpace, tie_break_name, violation

#: The cheapest settings that still bind the clearance of Case A at a limit of 0.
CHEAP_A = ["optimize.grid_points=9", "optimize.refine_starts=1", "optimize.resolution=21",
           "specs.strut_clearance=0"]
#: The issue's infeasible case, with a coarse grid and maps.
CHEAP_INFEASIBLE = ["struts=10", "optimize.h=free", "optimize.grid_points=11", "optimize.resolution=21",
                    "optimize.refine_starts=2"]


def _space(config):
    settings = resolve_settings(config)
    return DesignSpace.from_config(config, tie_break_name(config, settings)[0]), settings


def test_every_spec_quantity_has_an_absolute_step_and_the_margins_at_zero_and_below_are_defined():
    for quantity in QUANTITIES:
        assert (quantity.relax_step is not None and quantity.relax_step > 0) is (quantity.sense is not None)
    value = np.array([0.004, -0.002, -0.006, 0.0])
    step = QUANTITY["strut_clearance"].relax_step
    # a limit of 0: the shortfall in units of the step; below 0: over |limit|; above 0 as before
    np.testing.assert_array_equal(relative_margin("strut_clearance", value, 0.0), value / step)
    np.testing.assert_allclose(relative_margin("strut_clearance", value, -0.005), (value + 0.005) / 0.005)
    assert list(relative_margin("strut_clearance", value, -0.005) >= 0) == [True, True, False, True]
    assert relative_margin("strut_clearance", value, 0.05)[0] == 0.004 / 0.05 - 1.0
    assert relative_margin("accuracy", 2.0, 0.0) == -2.0 / QUANTITY["accuracy"].relax_step
    for limit in (0.0, -0.005, 0.05):
        np.testing.assert_allclose(margin_value("strut_clearance", relative_margin("strut_clearance", value, limit),
                                                limit), value, atol=1e-15)


@pytest.fixture(scope="module")
def zero_limit():
    """Case A with strut_clearance >= 0, and an independent full run at the relaxed limit it states."""
    config = load_config("case_a", CHEAP_A)
    run = sspm.optimize(config)
    entry = next(b for b in run.answer.binding if b.spec == "strut_clearance")
    relaxed = load_config("case_a", CHEAP_A + [f"specs.strut_clearance={entry.relaxed_limit!r}"])
    return run, entry, relaxed, sspm.optimize(relaxed)


def test_a_limit_of_zero_is_relaxed_by_its_stated_step_and_re_solved(zero_limit):
    run, entry, relaxed_config, full = zero_limit
    step = QUANTITY["strut_clearance"].relax_step
    assert entry.limit == 0 and entry.relax_step == step and entry.relaxed_limit == -step
    assert entry.theta_deg_relaxed is not None and entry.evaluations > 0
    assert run.steps["e:final"]["specs"]["strut_clearance"]["ok"] and run.answer.feasible
    # the re-solved design meets every relaxed spec evaluated alone, and is no better than a full run by > 1 %
    evaluation = sspm.evaluate(point_config(relaxed_config, entry.design))
    assert bool(evaluation.specs.passed[0])
    assert evaluation.theta_deg == pytest.approx(entry.theta_deg_relaxed, rel=1e-9)
    assert full.specs_ok
    assert entry.theta_deg_relaxed <= run.answer.theta_deg + 1e-12
    assert entry.theta_deg_relaxed >= 0.99 * full.final.theta_deg
    # the answer's text states the step
    assert "relaxed from 0 to -0.005 (a limit of 0: by its absolute step 0.005 m)" in binding_words(entry, run.answer)


@pytest.fixture(scope="module")
def infeasible():
    config = load_config("case_b", CHEAP_INFEASIBLE)
    return config, sspm.optimize(config)


def _sampled(config, count: int = 512):
    """An independent look at the same coordinates: ``count`` scrambled Sobol points of the unit box of
    (n, h, s, f), every spec's margin of each (one batch)."""
    from scipy.stats import qmc

    space, settings = _space(config)
    problem = SearchProblem(space, settings, start_point(config)["h"])
    points = [problem.point(u) for u in qmc.Sobol(problem.dimension, seed=3).random(count)]
    evaluated = space.evaluate({name: [p[name] for p in points] for name in ORDER})
    return space, evaluated


def test_feasible_without_is_re_solved_and_no_worse_than_an_independent_sampling(infeasible):
    config, run = infeasible
    answer = run.answer
    assert not answer.feasible and answer.failing
    space, sampled = _sampled(config)
    usable = np.isfinite(sampled.theta_deg)
    assert [entry.spec for entry in answer.feasible_without] == [f.spec for f in answer.failing]
    for entry in answer.feasible_without:
        others = [name for name in space.spec_names if name != entry.spec]
        least = float(np.min(violation(sampled.margins, others)[usable]))
        alone = space.evaluate({name: [entry.design[name]] for name in ORDER})
        found = float(violation(alone.margins, others)[0])
        # what it says of its design is that design's, evaluated alone
        assert found == pytest.approx(entry.violation_of_others, abs=1e-9)
        assert entry.theta_deg == pytest.approx(float(alone.theta_deg[0]), rel=1e-9)
        # re-solved, never worse than the run's own designs re-ranked without the spec (what it said before)
        assert entry.re_solved > 0 and entry.searched > entry.re_solved
        final = {name: np.array([run.final.margins[name]]) for name in space.spec_names}
        lowest = {name: np.array([answer.least_violation.margins[name]]) for name in space.spec_names}
        assert entry.violation_of_others <= float(violation(final, others)[0]) + 1e-9
        assert entry.violation_of_others <= float(violation(lowest, others)[0]) + 1e-9
        # "not feasible" is never contradicted by the sampling, and a feasible claim is a design alone
        assert entry.feasible is (entry.violation_of_others == 0)
        if least == 0:
            assert entry.feasible, entry.spec
        # the sampling's least violation of the others is not always reached (a local re-solve: on this
        # case without frequency_spread 0.565 against the sampling's 0.180), but never far above the answer's
        assert entry.violation_of_others < 2.0 * max(least, answer.violation), (entry.spec, least)


def test_a_run_folder_puts_its_subfolder_in_place_whole(tmp_path):
    """The tradeoff's points/ go through the run's one commit: a second run replaces the first's
    points/ whole; a points/ folder holding a file no summary listed is refused, nothing changed."""
    def run(count: int) -> None:
        with RunFolder(tmp_path, "summary.json") as out:
            names = [f"points/point-{k:02d}.yaml" for k in range(1, count + 1)]
            for name in names:
                write_text(out.file(name), name)
            write_text(out.file("summary.json"), json.dumps({"files": [str(out.final(n)) for n in names]}))

    run(3)
    assert sorted(p.name for p in (tmp_path / "points").iterdir()) == ["point-01.yaml", "point-02.yaml",
                                                                        "point-03.yaml"]
    run(1)
    assert sorted(p.name for p in (tmp_path / "points").iterdir()) == ["point-01.yaml"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
    (tmp_path / "points" / "mine.txt").write_text("a user's file")
    with pytest.raises(WriteError, match="is a folder"):
        run(2)
    assert sorted(p.name for p in (tmp_path / "points").iterdir()) == ["mine.txt", "point-01.yaml"]


def test_tradeoff_uses_only_the_optimize_packages_public_interface():
    public = set(optimize_package.__all__)
    folder = Path(optimize_package.__file__).parent.parent / "tradeoff"
    imported = set()
    for path in folder.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and "optimize" in node.module:
                assert node.level == 2 and node.module == "optimize", (path.name, node.module)
                imported |= {alias.name for alias in node.names}
    assert imported and imported <= public, imported - public
    assert not [name for name in public if name.startswith("_")]
    for name in public:
        assert getattr(optimize_package, name).__doc__ or not callable(getattr(optimize_package, name)), name
