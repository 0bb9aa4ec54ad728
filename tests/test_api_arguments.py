"""The Python API checks its arguments as hard as the CLI (issue 27): a wrong argument is a TypeError,
ValueError or ConfigError whose message names it, never an AttributeError, an unpacking error or a
RecursionError from inside a study; configs are frozen and change only through validation."""

import math
import pathlib

import pytest

import sspm_cli as sspm
from sspm_cli.config.load import ConfigError, bundled_configs

CFG = sspm.load_config("case_a")
CASE_A_PATH = bundled_configs()["case_a"]


def _deep(levels: int):
    value: list = []
    for _ in range(levels):
        value = [value]
    return value


def _generator():
    yield 1


#: (call, the exception class, words of its message): every public function, each kind of bad argument.
BAD_CALLS = {
    "load_config(5)": (lambda: sspm.load_config(5), TypeError, ["name", "int"]),
    "load_config(b'x')": (lambda: sspm.load_config(b"case_a"), TypeError, ["name"]),
    "overrides {5: 1}": (lambda: sspm.load_config("case_a", {5: 1}), TypeError, ["overrides", "key paths"]),
    "overrides str": (lambda: sspm.load_config("case_a", "geometry.h=1"), TypeError, ["overrides"]),
    "overrides [5]": (lambda: sspm.load_config("case_a", [5]), TypeError, ["overrides", "key.path=value"]),
    "overrides 5": (lambda: sspm.load_config("case_a", 5), TypeError, ["overrides"]),
    "override 4301 digits": (lambda: sspm.load_config("case_a", {"struts": 10**4301}), ConfigError,
                             ["struts", "more than 4300 digits"]),
    "override float 4301 digits": (lambda: sspm.load_config("case_a", {"payload.mass": 10**4301}), ConfigError,
                                   ["payload.mass", "more than 4300 digits"]),
    "override generator": (lambda: sspm.load_config("case_a", {"geometry.h": _generator()}), TypeError,
                           ["overrides['geometry.h']", "generator"]),
    "override object": (lambda: sspm.load_config("case_a", {"geometry.h": object()}), TypeError,
                        ["overrides['geometry.h']"]),
    "override 100,000 deep": (lambda: sspm.load_config("case_a", {"name": _deep(100_000)}), ConfigError,
                              ["overrides['name']", "nested"]),
    "override nan": (lambda: sspm.load_config("case_a", {"geometry.h": math.nan}), ConfigError,
                     ["geometry.h", "finite"]),
    "replace('geometry.h=1')": (lambda: CFG.replace("geometry.h=1"), TypeError, ["overrides", "mapping"]),
    "replace(5)": (lambda: CFG.replace(5), TypeError, ["overrides"]),
    "replace({5: 1})": (lambda: CFG.replace({5: 1}), TypeError, ["overrides"]),
    "replace 4301 digits": (lambda: CFG.replace({"payload.mass": 10**4301}), ConfigError, ["payload.mass"]),
    "replace(geometry=generator)": (lambda: CFG.replace(geometry={"h": _generator()}), TypeError, ["geometry.h"]),
    "evaluate(normalization=5)": (lambda: sspm.evaluate(CFG, normalization=5), ValueError, ["normalization"]),
    "map resolution 2.5": (lambda: sspm.coupling_map(CFG, resolution=2.5), TypeError, ["resolution"]),
    "map resolution None": (lambda: sspm.coupling_map(CFG, resolution=None), TypeError, ["resolution"]),
    "map resolution nan": (lambda: sspm.coupling_map(CFG, resolution=math.nan), TypeError, ["resolution"]),
    "map resolution 1": (lambda: sspm.coupling_map(CFG, resolution=1), ValueError, ["resolution"]),
    "map params None": (lambda: sspm.coupling_map(CFG, params=None), TypeError, ["params"]),
    "map params 'n,h'": (lambda: sspm.coupling_map(CFG, params="n,h"), TypeError, ["params"]),
    "map params (5,)": (lambda: sspm.coupling_map(CFG, params=(5,)), TypeError, ["params"]),
    "map ranges (0.5,)": (lambda: sspm.coupling_map(CFG, ranges={"n": (0.5,)}), ValueError, ["ranges['n']"]),
    "map ranges '0:1'": (lambda: sspm.coupling_map(CFG, ranges={"n": "0:1"}), TypeError, ["ranges['n']"]),
    "map ranges nan": (lambda: sspm.coupling_map(CFG, ranges={"n": (math.nan, 1)}), ValueError, ["ranges['n']"]),
    "map ranges list": (lambda: sspm.coupling_map(CFG, ranges=[("n", (0.2, 1))]), TypeError, ["ranges"]),
    "map parts 'yes'": (lambda: sspm.coupling_map(CFG, parts="yes"), TypeError, ["parts"]),
    "map progress 5": (lambda: sspm.coupling_map(CFG, progress=5), TypeError, ["progress"]),
    "optimize progress 5": (lambda: sspm.optimize(CFG, progress=5), TypeError, ["progress"]),
    "tolerance weight_range (1,)": (lambda: sspm.tolerance(CFG, weight_range=(1,)), ValueError, ["weight_range"]),
    "tolerance weight_range (0, 1, 2)": (lambda: sspm.tolerance(CFG, weight_range=(0, 1, 2)), ValueError,
                                         ["weight_range"]),
    "tolerance weight_range '0:1'": (lambda: sspm.tolerance(CFG, weight_range="0:1"), TypeError, ["weight_range"]),
    "tolerance weights 5": (lambda: sspm.tolerance(CFG, weights=5), TypeError, ["weights"]),
    "tolerance samples 2.5": (lambda: sspm.tolerance(CFG, samples=2.5), ValueError, ["samples"]),
    "tolerance progress 5": (lambda: sspm.tolerance(CFG, progress=5), TypeError, ["progress"]),
}
# a string, None or a dict in the place of the config, for every function that takes one
for _name, _function in {"evaluate": sspm.evaluate, "coupling_map": sspm.coupling_map, "optimize": sspm.optimize,
                         "tolerance": sspm.tolerance}.items():
    for _given in ("case_a", None, {}, CASE_A_PATH):
        BAD_CALLS[f"{_name}({_given!r:.20})"] = (lambda f=_function, g=_given: f(g), TypeError, ["config", "Config"])


@pytest.mark.parametrize("case", sorted(BAD_CALLS))
def test_bad_arguments_name_themselves(case):
    call, kind, words = BAD_CALLS[case]
    with pytest.raises((TypeError, ValueError, ConfigError)) as caught:
        call()
    assert isinstance(caught.value, kind), (type(caught.value), caught.value)
    assert not isinstance(caught.value, (AttributeError, RecursionError))
    message = str(caught.value)
    assert "\n" not in message and len(message) < 400, message
    for word in words:
        assert word in message, message


def test_a_path_object_is_a_config_path():
    assert sspm.load_config(pathlib.Path(CASE_A_PATH)) == sspm.load_config(str(CASE_A_PATH))
    assert sspm.load_config(pathlib.Path(CASE_A_PATH), {"geometry.h": -0.2}).geometry.h == -0.2


def test_override_values_are_plain_data():
    """Tuples become lists, numpy scalars numbers; the result is the same config as the YAML text gives."""
    import numpy as np

    by_values = sspm.load_config("case_a", {"payload.inertia": (30.0, 40.0, np.float64(60.0)), "struts": np.int64(8)})
    by_text = sspm.load_config("case_a", ["payload.inertia=[30.0, 40.0, 60.0]", "struts=8"])
    assert by_values == by_text


def test_configs_are_frozen():
    with pytest.raises(TypeError, match="replace"):
        CFG.struts = 7
    with pytest.raises(ValueError, match="frozen"):
        CFG.geometry.h = 3.0
    assert CFG.struts == 6 and CFG.geometry.h == -0.16


def test_model_copy_with_changes_is_validated():
    """``model_copy(update=...)`` was a back door (h = NaN gave theta NaN): now it validates like replace."""
    with pytest.raises(ConfigError, match="geometry: h: must be a finite number"):
        CFG.model_copy(update={"geometry": CFG.geometry.model_copy(update={"h": math.nan})})
    changed = CFG.model_copy(update={"geometry": CFG.geometry.model_copy(update={"h": -0.2})})
    assert changed == CFG.replace({"geometry.h": -0.2})
    assert CFG.model_copy() == CFG


@pytest.mark.parametrize("resolution", [10 ** 5000, (10 ** 5000, 5)], ids=["one", "per-axis"])
def test_a_resolution_of_thousands_of_digits_is_refused_naming_it(resolution):
    """Python refuses to write out an integer of over 4300 digits: the message of a grid too large must
    not try (found by the hypothesis test of coupling_map's arguments)."""
    import sspm_cli as sspm

    with pytest.raises(sspm.ConfigError) as error:
        sspm.coupling_map(sspm.load_config("case_a"), resolution=resolution)
    assert "resolution" in str(error.value) and "about 1e5000" in str(error.value)
