"""`sspm evaluate` through the real entry point: output, bundled lookup and every kind of bad input."""

import json
import textwrap

import numpy as np
import pytest

from sspm_cli.config.load import bundled_configs

CASE_A = (bundled_configs()["case_a"]).read_text()


def test_json_report_has_the_documented_keys(sspm, tmp_path):
    result = sspm("evaluate", "case_a", "--json", "--set", "geometry.alpha=0",
                      "--set", "geometry.beta=0", cwd=tmp_path)
    # alpha = beta = 0 makes neighbouring struts share a joint: the clearance spec fails (reported, exit 0)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert "strut_clearance" in report["specs_summary"]["failed"]
    for key in ("name", "limb", "struts", "design", "payload", "weights", "theta_deg", "delta",
                "theta_parts_deg", "M", "K_unit", "B", "U", "D", "modes"):
        assert key in report
    assert set(report["design"]) >= {"r_a", "r_b", "n", "alpha", "beta", "h", "H", "L"}
    assert set(report["theta_parts_deg"]) == {"cd1", "cd2", "cu1", "cu2", "cr"}
    assert report["theta_deg"] == pytest.approx(26.38, abs=0.01)
    assert [m["label"] for m in report["modes"]] == ["yaw", "y-rx 1", "y-rx 2", "heave", "x-ry 1", "x-ry 2"]
    for name in ("M", "K_unit", "B", "U", "D"):
        assert np.asarray(report[name]).shape == (6, 6)
    # frequencies from k and the eigenvalues: f = sqrt(k lambda) / 2 pi
    k = report["leg_stiffness"]
    for mode in report["modes"]:
        assert mode["frequency_hz"] == pytest.approx(np.sqrt(k * mode["lambda"]) / (2 * np.pi), rel=1e-12)
    # eq. (17) from the printed D itself
    D = np.asarray(report["D"])
    off = np.abs(D).sum() - np.abs(np.diag(D)).sum()
    assert np.degrees(np.arctan(off / np.trace(D))) == pytest.approx(report["theta_deg"], rel=1e-12)
    assert "Traceback" not in result.stderr


def test_table_output_and_default_config(sspm, tmp_path):
    result = sspm("evaluate", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "Case A" in result.stdout and "45.3476 deg" in result.stdout
    assert list(tmp_path.iterdir()) == []  # evaluate writes nothing unless --out says so


def test_config_by_path_and_out_folder(sspm, tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text(CASE_A.replace("name: Case A", "name: Mine"))
    before = path.read_text()
    out = tmp_path / "results"
    result, report = sspm("evaluate", str(path), "--json", "--out", str(out), check_json=True)
    assert report["name"] == "Mine"
    assert json.loads((out / "evaluate.json").read_text())["theta_deg"] == report["theta_deg"]
    assert report["files"] == [str(out / "evaluate.json")]
    assert path.read_text() == before


def test_mass_normalisation_is_labelled(sspm, tmp_path):
    _, report = sspm("evaluate", "simona", "--json", "--normalization", "mass", check_json=True)
    assert report["normalization"] == "mass"
    D = np.asarray(report["D"])
    np.testing.assert_allclose(D, D.T, atol=1e-12 * np.abs(D).max())


def _write(tmp_path, text):
    path = tmp_path / "bad.yaml"
    path.write_text(textwrap.dedent(text))
    return str(path)


BAD_OVERRIDES = [
    (["--set", "geometry.r_aa=0.5"], "geometry.r_aa", "r_a"),
    (["--set", "geometry.alpha=abc"], "geometry.alpha", "number"),
    (["--set", "geometry.h=.nan"], "geometry.h", "finite"),
    (["--set", "geometry.h=.inf"], "geometry.h", "finite"),
    (["--set", "payload.mass=-3"], "payload.mass", "greater than or equal to 0.000001"),
    (["--set", "payload.mass=0"], "payload.mass", "greater than or equal to 0.000001"),
    (["--set", "payload.inertia=[1, 1, 5]"], "payload.inertia", "triangle"),
    (["--set", "payload.inertia=[1, -1, 1]"], "payload.inertia", "> 0"),
    (["--set", "struts=7"], "struts", "even"),
    (["--set", "struts=4"], "struts", ">= 6"),
    (["--set", "geometry.L=0.5"], "geometry.L", "chord"),
    (["--set", "geometry.alpha=1.2"], "geometry.alpha", "pi/p"),
    (["--set", "geometry.beta=-0.1"], "geometry.beta", "greater than or equal to 0"),
    (["--set", "limb=UPS", "--set", "damping.weights=[1, 1, 1, 2, 1]"], "damping.weights", "w3 = w4 = w5"),
    (["--set", "limb=SPU", "--set", "damping.weights=[1, 2, 1, 1, 1]"], "damping.weights", "w1 = w2 = w5"),
    (["--set", "limb=SPS"], "damping.weights", "series value"),
    (["--set", "damping.weights=[0, 0, 0, 0, 0]"], "damping.weights", "all weights are zero"),
    (["--set", "damping.weights=[1, 1, 1]"], "damping.weights", "5 items"),
    (["--set", "limb=UXU"], "limb", "UCU"),
    (["--set", "legs.stiffness=-1"], "legs.stiffness", "greater than or equal to 1"),
    (["--set", "geometry.constraint=fixed_X"], "geometry.constraint", "fixed_H"),
    (["--set", "geometry"], "--set geometry", "key.path=value"),
]


@pytest.mark.parametrize("args, key, hint", BAD_OVERRIDES)
def test_bad_overrides(sspm, args, key, hint):
    result = sspm("evaluate", "case_a", *args)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert key in lines[0] and hint in lines[0]
    assert "Traceback" not in result.stderr
    assert result.stdout == ""


BAD_FILES = [
    ("name: x\nlimb: [UCU\n", "line", "syntax"),
    (CASE_A.replace("  h: -0.16", "  hh: -0.16"), "geometry.hh", "did you mean 'h'"),
    (CASE_A.replace("  h: -0.16              # payload COG height above the upper joint plane, m\n", ""),
     "geometry.h", "missing"),
    (CASE_A.replace("  r_a: 0.56", "  n: 0.5\n  r_a: 0.56"), "geometry.r_a", "not both"),
    (CASE_A.replace("  r_a: 0.56", "  # r_a"), "geometry.r_a", "exactly one"),
    (CASE_A.replace("  L: 1.83", "  H: 1.5"), "geometry.L", "needs L"),
    (CASE_A.replace("mass: 295.54", "mass: heavy"), "payload.mass", "number"),
    (CASE_A.replace("struts: 6", "struts: 6.5"), "struts", "integer"),
    ("- just\n- a list\n", "bad.yaml", "mapping"),
]


@pytest.mark.parametrize("text, key, hint", BAD_FILES)
def test_bad_files(sspm, tmp_path, text, key, hint):
    path = _write(tmp_path, text)
    result = sspm("evaluate", path)
    assert result.returncode == 2, result.stdout
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert key in lines[0] and hint in lines[0], lines[0]
    assert "bad.yaml" in lines[0]


def test_missing_config_names_the_bundled_ones(sspm, tmp_path):
    result = sspm("evaluate", "no_such_config", cwd=tmp_path)
    assert result.returncode == 2
    assert "no_such_config" in result.stderr and "case_a" in result.stderr


def test_bundled_config_found_by_bare_name_from_any_folder(sspm, tmp_path):
    for name in ("case_b", "case_b.yaml"):
        _, report = sspm("evaluate", name, "--json", cwd=tmp_path, check_json=True)
        assert report["name"] == "Case B"


def test_set_switches_alternatives(sspm, tmp_path):
    _, report = sspm("evaluate", "case_a", "--json", "--set", "geometry.n=0.95",
                         "--set", "geometry.H=1.5", "--set", "specs={}", check_json=True)
    assert report["design"]["n"] == pytest.approx(0.95)
    assert report["design"]["r_a"] == pytest.approx(0.95 * 1.2)
    assert report["constraint"] == "fixed_H" and report["design"]["H"] == 1.5


def test_unwritable_out_is_bad_input(sspm, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    result = sspm("evaluate", "case_a", "--out", str(blocker / "sub"))
    assert result.returncode == 2 and "--out" in result.stderr and "Traceback" not in result.stderr


def test_failing_specification_is_reported_and_check_makes_it_exit_3(sspm):
    for check, code in (([], 0), (["--check"], 3)):
        result = sspm("evaluate", "case_a", "--json", "--set", "specs.condition_number=2", *check)
        assert result.returncode == code, result.stderr
        report = json.loads(result.stdout)
        assert report["specs"]["condition_number"]["ok"] is False
        assert report["specs"]["condition_number"]["value"] > 2
        assert "fails its specifications: condition_number" in result.stderr
    passing = sspm("evaluate", "case_a", "--check")
    assert passing.returncode == 0 and "fails" not in passing.stderr


def test_the_report_is_made_from_the_typed_evaluation():
    """``sspm.evaluate`` builds a ConfigEvaluation from the model; the ``--json`` object is made from it."""
    import numpy as np

    import sspm_cli as sspm
    from sspm_cli.model.specs import SpecEvaluation
    from sspm_cli.reports.evaluate import evaluate_report, evaluation_report

    config = sspm.load_config("case_a", ["legs.stiffness=2e6", "specs.condition_number=20"])
    result = sspm.evaluate(config)
    assert isinstance(result, sspm.ConfigEvaluation) and isinstance(result.specs, SpecEvaluation)
    report = evaluation_report(result)
    again = evaluate_report(config)
    assert report.keys() == again.keys()
    assert (report["theta_deg"], report["delta"], report["modes"]) == (result.theta_deg, result.delta, result.modes)
    assert report["theta_deg"] == again["theta_deg"] and report["specs"] == again["specs"]
    np.testing.assert_array_equal(report["D"], result.D)
    assert report["specs"]["condition_number"]["ok"] == bool(result.specs.passed[0])
    assert report["damped_modes"] == result.dynamics["damped_modes"] is not None
