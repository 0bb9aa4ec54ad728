"""sspm optimize: the procedure (a)-(e) end to end, checked against direct evaluations of the designs
it reports (theta by hand-built designs, specs of configs loaded from scratch), the written config
reloaded by ``sspm evaluate``, and the exit codes."""

from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pytest

from helpers import QUICK_OPTIMIZE, assert_bad_input
from sspm_cli.config.load import bundled_configs, load_config, parse_yaml
from sspm_cli.studies.optimize.problem import Entry
from sspm_cli.studies.optimize.refine import MERGE_DISTANCE, SETTLED_DEG, Stops, _Stopped
from sspm_cli.studies.optimize.settings import line_splits
from sspm_cli.studies.optimize.space import NAN_MARGIN, violation
from sspm_cli.studies.optimize.steps import best_split
from sspm_cli.reports.optimize import optimised_config_text
from sspm_cli.config.resolve import config_specs

#: The maps' resolution written out (the default, 201: a coarser map is no faster, its refinements start
#: further from the optimum), so that the test sees an --set value travel into the optimised config.
MAP_RESOLUTION = ["--set", "optimize.resolution=201"]
NO_SPECS = ["--set", "specs={}"]
#: A smaller step (e) search (an 11-point grid, two refinements) for tests of how the search treats
#: specs, not of how good its answer is (tests/test_optimize_search.py).
SMALL_SEARCH = ["--set", "optimize.grid_points=11", "--set", "optimize.refine_starts=2"]


def optimize(sspm, tmp_path, *args, expect=0):
    out = tmp_path / "run"
    result = sspm("optimize", *args, "--out", str(out), "--json")
    assert result.returncode == expect, result.stderr
    return json.loads(result.stdout), out, result


@pytest.fixture(scope="module")
def case_b_run(sspm_module, tmp_path_factory):
    """One ``sspm optimize case_b`` (every bundled spec, a small step (e) search) shared by the tests
    that read its report and files: (report, output folder, completed call)."""
    return optimize(sspm_module, tmp_path_factory.mktemp("case_b"), "case_b", *SMALL_SEARCH)


def steps_by_name(report):
    return {step["step"]: step for step in report["steps"]}


def evaluate_written(sspm, path):
    result = sspm("evaluate", str(path), "--json")
    assert result.returncode in (0, 3), result.stderr
    return json.loads(result.stdout)


def test_case_a_h_held_beats_the_paper_and_the_written_config_reproduces_it(sspm, direct_theta_deg, tmp_path):
    """Without specs the procedure stops at step (d); the h-held optimum of step (c) is below the
    paper's 1.40 deg (n = 0.95), it is a minimum of theta along n (a dense grid does no better, its
    neighbours are higher), and ``sspm evaluate`` of the written YAML gives the reported theta exactly."""
    report, out, _ = optimize(sspm, tmp_path, "case_a", *MAP_RESOLUTION, *NO_SPECS)
    step = steps_by_name(report)["c:h-held"]
    config = load_config("case_a", ["geometry.alpha=0", "geometry.beta=0"])
    n = step["params"]["n"]
    assert step["params"]["h"] == -0.16 and step["params"]["alpha"] == 0 and step["params"]["beta"] == 0
    assert step["theta_deg"] < 1.40 and 0.95 < n < 1.0
    assert direct_theta_deg(config, n=0.95) == pytest.approx(1.406, abs=5e-4)  # the paper's point
    assert abs(direct_theta_deg(config, n=n) - step["theta_deg"]) < 1e-12
    grid = direct_theta_deg(config, n=np.linspace(0.9, 1.0, 20001))
    assert step["theta_deg"] <= np.nanmin(grid) + 1e-12
    assert np.all(direct_theta_deg(config, n=np.array([n - 1e-5, n + 1e-5])) > step["theta_deg"])
    # the map's start point is the paper's white point (26.38 deg in this model, docs/model.md "Reproduction")
    assert step["theta_at_start_deg"] == pytest.approx(26.38, abs=5e-3)

    written = out / "optimised.yaml"
    assert str(written) in report["files"]
    reloaded = evaluate_written(sspm, written)
    assert reloaded["theta_deg"] == report["final"]["theta_deg"] == report["steps"][-1]["theta_deg"]
    assert reloaded["name"] == "Case A (optimised)"
    # the written config is the input with only the geometry changed
    data = parse_yaml(written.read_text(), "written")
    original = parse_yaml(bundled_configs()["case_a"].read_text(), "bundled")
    assert {k: v for k, v in data.items() if k not in ("name", "geometry", "specs", "optimize")} == \
           {k: v for k, v in original.items() if k not in ("name", "geometry", "specs")}
    assert data["specs"] == {} and data["optimize"] == {"resolution": 201}  # the --set values travel with it
    assert data["geometry"]["r_b"] == 1.2 and data["geometry"]["L"] == 1.83 and "n" not in data["geometry"]
    assert report["specs_ok"] and report["search"]["grid"]["best"] is not None


def test_h_free_variant_is_reported_and_not_worse(sspm, direct_theta_deg, tmp_path):
    report, _, _ = optimize(sspm, tmp_path, "case_a", *NO_SPECS, "--set", "optimize.h=free")
    steps = steps_by_name(report)
    free, held = steps["c:h-free"], steps["c:h-held"]
    assert free["carried"] and not held["carried"]
    assert free["theta_deg"] <= held["theta_deg"]
    config = load_config("case_a", ["geometry.alpha=0", "geometry.beta=0"])
    assert abs(direct_theta_deg(config, n=free["params"]["n"], h=free["params"]["h"])
               - free["theta_deg"]) < 1e-12
    # step (d) starts from the h-free design
    assert steps["d"]["params"]["n"] == free["params"]["n"] and steps["d"]["params"]["h"] == free["params"]["h"]
    # the acceptable region: a fraction of the (n, h) map with its extent
    assert 0 < free["acceptable_fraction"] < 1 and free["acceptable_extent"]["n"][1] == 1.0


def test_alpha_beta_step_reports_a_line_and_splits_it_by_the_tie_break(case_b_run, direct_theta_deg):
    """Case B: theta is constant along the reported line (direct evaluation at its ends), the chosen
    split lies on it, and it has the largest strut clearance of the splits (specs of configs loaded
    from scratch)."""
    report, _, _ = case_b_run
    d = steps_by_name(report)["d"]
    line, tie = d["line"], d["tie_break"]
    s = d["alpha_plus_beta"]
    assert 0.1 < s < 0.6 and line["alpha_plus_beta"] == s
    assert tie["quantity"] == "strut_clearance" and tie["sense"] == "max"
    chosen = d["params"]
    assert chosen["alpha"] + chosen["beta"] == pytest.approx(s, abs=1e-15)
    config = load_config("case_b")
    n = chosen["n"]
    ends = [direct_theta_deg(config, n=n, alpha=end["alpha"], beta=end["beta"]) for end in (line["from"], line["to"])]
    assert ends == pytest.approx([d["line_theta_deg"]] * 2, rel=1e-9)
    assert d["theta_deg"] == pytest.approx(d["line_theta_deg"], rel=1e-9)
    # every split of the line, evaluated independently: the chosen one has the largest clearance
    alpha = np.array([split["alpha"] for split in tie["splits"]])
    assert alpha[0] == pytest.approx(line["from"]["alpha"]) and alpha[-1] == pytest.approx(line["to"]["alpha"])
    clearance = []
    for split in tie["splits"][::4] + [tie["chosen"]]:
        cfg = load_config("case_b", [f"geometry.n={n!r}", f"geometry.alpha={split['alpha']!r}",
                                     f"geometry.beta={split['beta']!r}"])
        clearance.append(float(config_specs(cfg).values["strut_clearance"][0]))
    assert clearance[-1] == pytest.approx(tie["chosen"]["value"], abs=1e-12)
    assert clearance[-1] >= max(clearance[:-1]) - 1e-12
    assert tie["chosen"]["value"] == max(split["value"] for split in tie["splits"])


@pytest.mark.parametrize("minimizer", ["COBYLA", "COBYQA"])
def test_a_failing_spec_is_met_by_the_answer(sspm, tmp_path, minimizer):
    """Case A's step (d) design has condition number 2.02: asking for at most 2.0 makes step (e)
    fail there, and the answer meets it (checked by loading the written config)."""
    report, out, _ = optimize(sspm, tmp_path, "case_a", "--set", "specs={condition_number: 2.0}",
                              "--set", f"optimize.minimizer={minimizer}", *SMALL_SEARCH)
    assert report["settings"]["minimizer"] == minimizer
    steps = steps_by_name(report)
    assert steps["e"]["failing"] == ["condition_number"] and steps["e"]["specs"]["condition_number"]["value"] > 2.0
    assert report["specs_ok"] and report["failing"] == [] and steps["e:final"]["failing"] == []
    reloaded = evaluate_written(sspm, out / "optimised.yaml")
    assert reloaded["specs"]["condition_number"]["value"] <= 2.0
    assert reloaded["theta_deg"] == report["final"]["theta_deg"]
    # the constraint costs some decoupling, but far less than the start design has
    assert steps["d"]["theta_deg"] < reloaded["theta_deg"] < report["start"]["theta_deg"]


def test_a_spec_that_cannot_be_met_says_so_and_exits_3(sspm, tmp_path):
    report, out, result = optimize(sspm, tmp_path, "case_a", "--set", "specs={workspace_volume: 1000}",
                                   "--set", "optimize.full_evaluations=100", *SMALL_SEARCH, expect=3)
    assert not report["specs_ok"]
    assert [f["spec"] for f in report["failing"]] == ["workspace_volume"]
    failing = report["failing"][0]
    assert failing["required"] == 1000 and failing["margin"] == pytest.approx(failing["value"] / 1000 - 1)
    # the constrained iterations pushed the volume well beyond the start's, as far as they could
    assert report["start"]["specs"]["workspace_volume"]["value"] < failing["value"] < 1000
    assert "workspace_volume" in report["verdict"] and "no design met" in report["verdict"]
    assert "no design met" in result.stderr
    grid = report["search"]["grid"]
    assert grid["full_evaluations"] == 100 and grid["budget_exhausted"] and grid["best"] is None
    assert "no grid design met every spec" in report["search"]["guarantee"]
    # the best design found is still written, and is what the report says
    reloaded = evaluate_written(sspm, out / "optimised.yaml")
    assert reloaded["specs"]["workspace_volume"]["value"] == pytest.approx(failing["value"], rel=1e-12)


@pytest.mark.parametrize("name", ["case_b", "simona"])
def test_bundled_cases_run_end_to_end(sspm, tmp_path, name, case_b_run):
    report, out, result = case_b_run if name == "case_b" else optimize(sspm, tmp_path, name, *SMALL_SEARCH)
    assert {"start", "final", "steps", "search", "at_bounds", "specs_ok", "files"} <= set(report)
    assert [s["step"] for s in report["steps"]] == ["a", "b", "c:h-free", "c:h-held", "d", "e", "e:final"]
    assert report["specs_ok"] and report["final"]["specs_summary"]["passed"]
    assert report["theta_final_deg"] < report["theta_start_deg"]
    reloaded = evaluate_written(sspm, out / "optimised.yaml")
    assert reloaded["theta_deg"] == report["final"]["theta_deg"] == report["steps"][-1]["theta_deg"]
    assert reloaded["design"] == report["final"]["design"]
    for suffix in ("optimised.yaml", "map-n-h.png", "map-alpha-beta.png", "mechanism.png", "optimize.json"):
        assert (out / suffix).stat().st_size > 0 and str(out / suffix) in report["files"]
    for png in ("map-n-h.png", "map-alpha-beta.png", "mechanism.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads((out / "optimize.json").read_text())["final"]["theta_deg"] == report["final"]["theta_deg"]
    assert "step (c)" in result.stderr and "step (d)" in result.stderr  # progress on stderr
    # the start is the config itself (the evaluate JSON of it)
    assert report["start"]["theta_deg"] == evaluate_written(sspm, bundled_configs()[name])["theta_deg"]


def test_tables_and_default_folder(sspm, tmp_path):
    result = sspm("optimize", "case_b", *QUICK_OPTIMIZE, *NO_SPECS, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    for text in ("Step (a)", "Step (b)", "Step (c), h free", "Step (c), h held", "Step (d)", "before and after",
                 "optimal line"):
        assert text in result.stdout
    assert (tmp_path / "sspm-out" / "case_b" / "optimize" / "optimised.yaml").exists()  # its own folder


def test_never_overwrites_the_input_config(sspm, tmp_path):
    config = tmp_path / "optimised.yaml"
    shutil.copy(bundled_configs()["case_b"], config)
    before = config.read_bytes()
    result = sspm("optimize", str(config), *QUICK_OPTIMIZE, *NO_SPECS, "--out", str(tmp_path), "--json")
    assert result.returncode == 0, result.stderr
    assert config.read_bytes() == before
    assert (tmp_path / "optimised_optimised.yaml").exists()
    assert str(tmp_path / "optimised_optimised.yaml") in json.loads(result.stdout)["files"]


@pytest.mark.parametrize("setting, message", [
    ("optimize.tie_break=clearance", "optimize.tie_break: must be"),
    ("optimize.h=fixed", "optimize.h: must be 'held' or 'free'"),
    ("optimize.bounds.n=[1, 0.5]", "optimize.bounds.n: give [lo, hi] with finite lo < hi"),
    ("optimize.bounds.n=[0, 1]", "optimize.bounds.n: n = r_a / r_b must be > 0"),
    ("optimize.bounds.alpha=[1.2, 1.3]", "optimize.bounds.alpha: lo = 1.2 must be < 0.99 pi/p"),
    ("optimize.alpha_beta=[0.5, 0.5471975511965976]", "optimize.alpha_beta: alpha + beta = pi/p"),
    ("optimize.alpha_beta=[0.1]", "optimize.alpha_beta"),
    ("optimize.grid_points=2", "optimize.grid_points: must be greater than or equal to 3"),
    ("optimize.refine_starts=-1", "optimize.refine_starts: must be greater than or equal to 0"),
    ("optimize.resolution=5", "optimize.resolution: must be greater than or equal to 11"),
    ("optimize.minimizer=SLSQP", "optimize.minimizer: must be 'COBYLA' or 'COBYQA'"),
    ("optimize.threshold=95", "optimize.threshold: must be less than 90"),
    ("optimize.treshold=5", "optimize.treshold: unknown key; did you mean 'threshold'?"),
])
def test_bad_optimize_input(sspm, tmp_path, setting, message):
    out = tmp_path / "never"
    result = sspm("optimize", "case_a", "--set", setting, "--out", str(out))
    assert_bad_input(result, message, out)
    assert len(result.stderr.strip().splitlines()) == 1


def test_best_split_sense_nan_and_ties():
    assert best_split([1.0, 3.0, 2.0], "max") == 1
    assert best_split([1.0, 3.0, 2.0], "min") == 0
    assert best_split([np.nan, 1.0, np.nan], "min") == 1
    assert best_split([5.0, 5.0, 5.0, 5.0, 5.0], "max") == 2          # ties: the middle of the line
    assert best_split([1.0, 9.0, 2.0], "max", np.array([True, False, True])) == 2


def test_line_splits_stay_in_the_box():
    bounds = {"alpha": (0.0, 0.5), "beta": (0.1, 0.5)}
    alpha, beta = line_splits(0.7, bounds, 11)
    assert alpha[0] == pytest.approx(0.2) and alpha[-1] == pytest.approx(0.5)
    np.testing.assert_allclose(alpha + beta, 0.7, atol=1e-15)
    assert np.all((beta >= 0.1 - 1e-15) & (beta <= 0.5 + 1e-15))
    corner, _ = line_splits(0.1, bounds, 11)  # the line touches the box in one corner
    assert corner.tolist() == [0.0]


def _entry(theta_deg, margins):
    """An entry of the search problem as the stop rules read it: its margins and objective."""
    return Entry(G=np.full(2, np.nan), margin_vector=np.asarray(margins, dtype=float), point={}, theta_deg=theta_deg,
                 margins={}, tie_value=0.0, objective=theta_deg)


def test_refinements_stop_when_they_meet_or_reach_zero():
    stops = Stops()
    u = [np.array([0.2, 0.5, 0.5]), np.array([0.7, 0.1, 0.3]), np.array([0.2, 0.5, 0.5 + 0.5 * MERGE_DISTANCE])]
    stops.after([0, 1, 2], u, [_entry(3.0, [0.1]), _entry(2.0, [0.2]), _entry(3.0, [0.1])])
    stops.check(0)
    stops.check(1)
    with pytest.raises(_Stopped, match="joined refinement 1"):
        stops.check(2)
    # just beyond the distance, or where the earlier start has stopped, nothing joins
    stops.after([0, 3], [u[0], u[0] + 2 * MERGE_DISTANCE], [_entry(3.0, [0.1])] * 2)
    stops.after([2, 4], [u[2], u[2]], [_entry(3.0, [0.1])] * 2)
    stops.check(3)
    stops.check(4)
    # zero theta that fails a spec settles nothing; zero theta meeting every spec stops every start
    stops.after([1], [u[1]], [_entry(0.0, [0.3, -1e-9])])
    stops.check(1)
    stops.after([1], [u[1]], [_entry(0.5 * SETTLED_DEG, [0.3, 0.0])])
    for start in range(6):
        with pytest.raises(_Stopped, match="refinement 2 met every spec at zero"):
            stops.check(start)


def test_violation_sums_shortfalls_and_counts_nan():
    margins = {"a": np.array([0.1, -0.2, np.nan]), "b": np.array([-0.05, 0.0, 0.3])}
    np.testing.assert_allclose(violation(margins), [0.05, 0.2, -NAN_MARGIN])
    np.testing.assert_allclose(violation(margins, ["b"]), [0.05, 0.0, 0.0])


def test_config_text_reads_back_bit_for_bit(rng):
    values = rng.uniform(-3, 3, 200) * 10.0 ** rng.integers(-12, 12, 200)
    data = {"name": "x", "geometry": {f"v{k}": float(v) for k, v in enumerate(values)}, "list": [float(v) for v in values[:5]]}
    back = parse_yaml(optimised_config_text(data, ["header"]), "test")
    assert back == data and all(math.copysign(1, a) == math.copysign(1, b) for a, b in zip(
        back["geometry"].values(), data["geometry"].values()))
