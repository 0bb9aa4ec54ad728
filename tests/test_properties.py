"""Property-based tests over random valid and invalid configs (hypothesis), in-process for speed."""

import json
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from sspm_cli.cli import app
from helpers import QUICK_OPTIMIZE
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
    "optimize": ["optimize", "{path}", *QUICK_OPTIMIZE, "--json", "--out", "{out}"],
}


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(config=valid_configs(), command=st.sampled_from(sorted(COMMAND_ARGS)))
# found by hypothesis: a config whose every step (c) design is masked (refused, nothing written)
@example(config={"name": "random", "limb": "UCU", "struts": 6,
                 "geometry": {"r_b": 3.0, "n": 1.0, "alpha": 0.25, "beta": 0.0, "h": 0.0, "constraint": "fixed_L",
                              "L": 2.5787640837580326},
                 "payload": {"mass": 1.0, "inertia": [1.0, 1.0, 1.0]}, "damping": {"weights": [1.0, 1.0, 1.0, 1.0, 1.0]}},
         command="optimize")
def test_no_command_crashes_on_valid_configs(tmp_path, config, command):
    config["legs"] = {"stiffness": 1e6}
    # hypothesis runs every example in the same tmp_path: a folder of each example's own
    example = Path(tempfile.mkdtemp(dir=tmp_path))
    path, out = example / "random.yaml", example / "out"
    path.write_text(yaml.safe_dump(config))
    args = [a.replace("{path}", str(path)).replace("{out}", str(out)) for a in COMMAND_ARGS[command]]
    result = runner.invoke(app, args)
    if command == "optimize" and result.exit_code == 2 and "every design of the step (c) map is masked" in result.output:
        # a config whose strut length is too short for every n of the default step (c) range at
        # alpha = beta = 0: refused with one error line and no file (the config itself is valid)
        errors = [line for line in result.output.splitlines() if line.startswith("error:")]
        assert len(errors) == 1 and "Traceback" not in result.output and not (out.exists() and any(out.iterdir()))
        return
    assert result.exit_code == 0, (result.exit_code, result.output[-2000:], repr(result.exception))
    report = json.loads(result.stdout)
    files = report["files"]
    files = files if isinstance(files, list) else list(files.values())
    assert files and all(Path(str(f)).exists() for f in files)


# ---------------------------------------------------------------------------------------------
# extreme values anywhere (issue 12): through the real entry point, bounded in time and memory

EXTREME_FLOATS = st.one_of(
    st.sampled_from([1e308, -1e308, 5e-324, 1e-300, 1e-15, 0.0, -0.0, 1e30, 1e200, 1e15, 1e9, 1e-9]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-10**400, max_value=10**400))
EXTREME_VALUES = st.one_of(EXTREME_FLOATS, st.text(max_size=30), st.lists(EXTREME_FLOATS, max_size=6),
                           st.none(), st.booleans())
#: Where an extreme value goes: a key path, or (section, key, index) for a list entry.
TARGETS = [("payload", "mass"), ("payload", "inertia", 0), ("payload", "inertia", 2), ("geometry", "r_b"),
           ("geometry", "n"), ("geometry", "h"), ("geometry", "alpha"), ("geometry", "beta"), ("geometry", "H"),
           ("geometry", "L"), ("damping", "weights", 0), ("damping", "weights", 4), ("legs", "stiffness"),
           ("struts",), ("name",)]


def _place(config, target, value):
    if len(target) == 1:
        config[target[0]] = value
    elif len(target) == 2:
        config.setdefault(target[0], {})[target[1]] = value
    else:
        config[target[0]][target[1]][target[2]] = value


def _assert_no_crash(result):
    """Exit 0 or 3 with a finite theta in [0, 90) deg, or exit 2 with one line; never a traceback or
    a raw numpy warning."""
    assert "Traceback" not in result.stderr and "Warning" not in result.stderr, result.stderr[-2000:]
    if result.returncode == 2:
        assert len(result.stderr.strip().splitlines()) == 1 and len(result.stderr) < 600, result.stderr
        return
    assert result.returncode in (0, 3), (result.returncode, result.stderr[-2000:])
    theta = json.loads(result.stdout)["theta_deg"]
    assert theta is not None and 0.0 <= theta < 90.0


@pytest.mark.filterwarnings("error::RuntimeWarning")  # a raw numpy warning is a failure (results stay finite)
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(config=valid_configs(), target=st.sampled_from(TARGETS), value=EXTREME_VALUES)
def test_extreme_values_never_crash(bounded_sspm, tmp_path, config, target, value):
    config["legs"] = {"stiffness": 1e6}
    if target[-1] == "n":
        config["geometry"].pop("r_a", None)
    if target[-1] in ("H", "L"):
        config["geometry"].pop("L" if target[-1] == "H" else "H", None)
        config["geometry"]["constraint"] = f"fixed_{target[-1]}"
    _place(config, target, value)
    path = tmp_path / "extreme.yaml"
    path.write_text(yaml.safe_dump(config))
    _assert_no_crash(bounded_sspm("evaluate", path, "--json", seconds=30))


@pytest.mark.filterwarnings("error::RuntimeWarning")
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(config=valid_configs(), command=st.sampled_from(sorted(COMMAND_ARGS)), target=st.sampled_from(TARGETS),
       value=st.sampled_from([1e308, 1e-300, 1e30, 10**400, 1e15, 63, 1e-9]))
def test_extreme_values_never_crash_any_command(bounded_sspm, tmp_path, config, command, target, value):
    config["legs"] = {"stiffness": 1e6}
    if target[-1] in ("H", "L", "n"):
        return  # the geometry alternatives are covered by test_extreme_values_never_crash
    _place(config, target, value)
    path = tmp_path / "extreme.yaml"
    path.write_text(yaml.safe_dump(config))
    args = [a.replace("{path}", str(path)).replace("{out}", str(tmp_path / "out")) for a in COMMAND_ARGS[command]]
    result = bounded_sspm(*args, seconds=120)
    assert "Traceback" not in result.stderr and "Warning" not in result.stderr, result.stderr[-2000:]
    assert result.returncode in (0, 2, 3), (result.returncode, result.stderr[-2000:])
    if result.returncode == 2:
        assert len(result.stderr.strip().splitlines()) == 1, result.stderr


# ---------------------------------------------------------------------------------------------
# the Python API with hostile arguments (issue 27): only the documented errors, naming the argument

#: Any Python value a caller might pass by mistake: scalars of every kind, huge integers, text with
#: control characters, nested containers, objects, generators.
_ATOMS = st.one_of(st.none(), st.booleans(), st.integers(), st.integers(min_value=10**300, max_value=10**5000),
                   st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=30), st.binary(max_size=10),
                   st.just(object()), st.builds(lambda: (x for x in ())), st.just(Path("configs/case_a.yaml")))
_VALUES = st.recursive(_ATOMS, lambda inner: st.one_of(st.lists(inner, max_size=4), st.tuples(inner, inner),
                                                       st.dictionaries(st.one_of(st.text(max_size=5), st.integers()),
                                                                       inner, max_size=3)), max_leaves=10)
_KEYS = st.sampled_from(["geometry.h", "struts", "payload.inertia", "payload.inertia.1", "name", "limb",
                         "damping.weights", "limits.stroke", "geometry", "specs", "nothing.here"])


@settings(max_examples=60, deadline=None)
@given(key=_KEYS, value=_VALUES)
def test_api_overrides_raise_only_documented_errors(key, value):
    from sspm_cli.config.load import ConfigError, load_config

    try:
        load_config("case_a", {key: value})
    except (ConfigError, TypeError) as exc:
        message = str(exc)
        assert "\n" not in message and len(message) < 500, message
        assert key.split(".")[0] in message or "overrides" in message, message


@settings(max_examples=40, deadline=None)
@given(argument=st.sampled_from(["params", "ranges", "resolution", "parts", "progress"]), value=_VALUES)
def test_api_coupling_map_arguments_raise_only_documented_errors(argument, value):
    import sspm_cli as sspm

    config = sspm.load_config("case_a")
    arguments = {"resolution": 5} | {argument: value}
    try:
        sspm.coupling_map(config, **arguments)
    except (sspm.ConfigError, TypeError, ValueError) as exc:
        assert argument in str(exc) or "ranges" in str(exc), (argument, str(exc))
