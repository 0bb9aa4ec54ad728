"""Property-based tests over random valid and invalid configs (hypothesis), in-process for speed."""

import json
from pathlib import Path

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from sspm_cli.cli.commands import app
from sspm_cli.model.design import horizontal_chord_sq

runner = CliRunner()
SETTINGS = settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@st.composite
def valid_configs(draw):
    p = draw(st.sampled_from([3, 4, 5]))
    limit = np.pi / p
    r_b = draw(st.floats(0.3, 3.0))
    n = draw(st.floats(0.2, 1.5))
    alpha = draw(st.floats(0.0, 0.45 * limit))
    beta = draw(st.floats(0.0, 0.45 * limit))
    geometry = {"r_b": r_b, "n": n, "alpha": alpha, "beta": beta, "h": draw(st.floats(-1.0, 1.0))}
    if draw(st.booleans()):
        geometry |= {"constraint": "fixed_H", "H": draw(st.floats(0.3, 3.0))}
    else:
        chord = float(np.sqrt(horizontal_chord_sq(p, n * r_b, r_b, alpha, beta)))
        geometry |= {"constraint": "fixed_L", "L": chord + draw(st.floats(0.2, 3.0))}
    ixx = draw(st.floats(1.0, 1e4))
    iyy = draw(st.floats(1.0, 1e4))
    fraction = draw(st.floats(0.001, 0.999))
    izz = abs(ixx - iyy) + fraction * (ixx + iyy - abs(ixx - iyy))
    limb = draw(st.sampled_from(["UCU", "UPS", "SPU", "SPS"]))
    w = [draw(st.floats(0.05, 10.0)) for _ in range(5)]
    if limb == "UPS":
        w[3] = w[4] = w[2]
    elif limb == "SPU":
        w[1] = w[4] = w[0]
    elif limb == "SPS":
        w[1], w[3], w[4] = w[0], w[2], None
    return {"name": "random", "limb": limb, "struts": 2 * p, "geometry": geometry,
            "payload": {"mass": draw(st.floats(1.0, 1e5)), "inertia": [ixx, iyy, izz]},
            "damping": {"weights": w}}


def _run(tmp_path, config, *args):
    path = tmp_path / "random.yaml"
    path.write_text(yaml.safe_dump(config))
    return runner.invoke(app, ["evaluate", str(path), *args])


@SETTINGS
@given(config=valid_configs())
def test_valid_configs_evaluate(tmp_path, config):
    result = _run(tmp_path, config, "--json")
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert 0.0 <= report["theta_deg"] < 90.0
    for name in ("K_unit", "B"):
        matrix = np.asarray(report[name])
        np.testing.assert_allclose(matrix, matrix.T, atol=0)
        eig = np.linalg.eigvalsh(matrix)
        assert eig.min() >= -1e-10 * abs(eig).max()


CORRUPTIONS = [
    lambda c: c["payload"].__setitem__("mass", -1.0),
    lambda c: c["payload"].__setitem__("inertia", [1.0, 1.0, 3.0]),
    lambda c: c.__setitem__("struts", c["struts"] + 1),
    lambda c: c.__setitem__("struts", 4),
    lambda c: c["geometry"].__setitem__("r_a", 1.0),
    lambda c: c["geometry"].pop("h"),
    lambda c: c["geometry"].__setitem__("alhpa", 0.1),
    lambda c: c["geometry"].__setitem__("h", float("nan")),
    lambda c: c["geometry"].__setitem__("beta", "wide"),
    lambda c: c["damping"].__setitem__("weights", [0, 0, 0, 0, 0]),
    lambda c: c.__setitem__("limb", "XYZ"),
    lambda c: c["geometry"].__setitem__("alpha", 2.0),
]


@SETTINGS
@given(config=valid_configs(), corruption=st.sampled_from(CORRUPTIONS))
def test_invalid_configs_are_bad_input(tmp_path, config, corruption):
    corruption(config)
    result = _run(tmp_path, config)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output


COMMAND_ARGS = {
    "map": ["map", "--config", "{path}", "--params", "n,h", "--resolution", "7", "--json", "--out", "{out}"],
    "tolerance": ["tolerance", "{path}", "--samples", "30", "--json", "--out", "{out}"],
    "simulate": ["simulate", "{path}", "--duration", "0.05", "--json", "--out", "{out}"],
    "export": ["export", "{path}", "--json", "--out", "{out}"],
    "optimize": ["optimize", "{path}", "--set", "optimize.resolution=15", "--json", "--out", "{out}"],
}


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(config=valid_configs(), command=st.sampled_from(sorted(COMMAND_ARGS)))
def test_no_command_crashes_on_valid_configs(tmp_path, config, command):
    config["legs"] = {"stiffness": 1e6}
    path = tmp_path / "random.yaml"
    path.write_text(yaml.safe_dump(config))
    args = [a.replace("{path}", str(path)).replace("{out}", str(tmp_path / "out")) for a in COMMAND_ARGS[command]]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, (result.exit_code, result.output[-2000:], repr(result.exception))
    report = json.loads(result.stdout)
    files = report["files"]
    files = files if isinstance(files, list) else list(files.values())
    assert files and all(Path(str(f)).exists() for f in files)
