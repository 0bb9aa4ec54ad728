"""The bad-input catalogue, for every command, through the real entry point: exit code 2, one line on
stderr naming the problem, no traceback, nothing written."""

import pytest

from sspm_cli.config.load import bundled_configs

CASE_A = bundled_configs()["case_a"].read_text()

#: How each command is called on a config (the config takes the place of {config}).
COMMANDS = {
    "evaluate": ["evaluate", "{config}"],
    "map": ["map", "--config", "{config}", "--params", "n,h", "--resolution", "11"],
    "tolerance": ["tolerance", "{config}", "--samples", "50"],
    "simulate": ["simulate", "{config}", "--duration", "0.1"],
    "export": ["export", "{config}"],
    "optimize": ["optimize", "{config}", "--set", "optimize.resolution=21"],
}


def _call(command, config):
    return [arg.replace("{config}", config) for arg in COMMANDS[command]]


def _assert_bad_input(result, *words, folder=None):
    assert result.returncode == 2, (result.returncode, result.stdout[-500:], result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    for word in words:
        assert word in lines[0], lines[0]
    if folder is not None:
        assert not (folder / "sspm-out").exists()


BAD_CONFIGS = {
    "yaml syntax": ("limb: [UCU\n", ["line"]),
    "misspelt key": (CASE_A.replace("  beta:", "  betta:"), ["geometry.betta", "did you mean 'beta'"]),
    "missing key": (CASE_A.replace("limb: UCU", "# limb"), ["limb", "missing"]),
    "wrong type": (CASE_A.replace("struts: 6", "struts: six"), ["struts", "integer"]),
    "nan": (CASE_A.replace("mass: 295.54", "mass: .nan"), ["payload.mass", "finite"]),
    "odd struts": (CASE_A.replace("struts: 6", "struts: 9"), ["struts", "even"]),
    "p < 3": (CASE_A.replace("struts: 6", "struts: 4"), ["struts", ">= 6"]),
    "no real H": (CASE_A.replace("L: 1.83", "L: 0.3"), ["geometry.L", "chord"]),
    "inertia": (CASE_A.replace("[36.7075, 40.0476, 67.1330]", "[10, 10, 30]"), ["payload.inertia", "triangle"]),
    "ties": (CASE_A.replace("limb: UCU", "limb: UPS").replace("[1, 1, 1, 1, 1]", "[1, 1, 1, 2, 1]"),
             ["damping.weights", "w3 = w4 = w5"]),
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("problem", sorted(BAD_CONFIGS))
def test_bad_config_for_every_command(sspm, tmp_path, command, problem):
    text, words = BAD_CONFIGS[problem]
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    before = path.read_text()
    result = sspm(*_call(command, str(path)), cwd=tmp_path)
    _assert_bad_input(result, "bad.yaml", *words, folder=tmp_path)
    assert path.read_text() == before


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_missing_config_for_every_command(sspm, tmp_path, command):
    result = sspm(*_call(command, "nowhere.yaml"), cwd=tmp_path)
    _assert_bad_input(result, "nowhere.yaml", "bundled", folder=tmp_path)


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_config_that_is_a_folder(sspm, tmp_path, command):
    (tmp_path / "folder.yaml").mkdir()
    result = sspm(*_call(command, "folder.yaml"), cwd=tmp_path)
    _assert_bad_input(result, "folder", folder=tmp_path)


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_out_that_cannot_be_written(sspm, tmp_path, command):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    result = sspm(*_call(command, "case_a"), "--out", str(blocker / "results"), cwd=tmp_path)
    _assert_bad_input(result, "--out", folder=tmp_path)
    assert blocker.read_text() == "x"


COMMAND_OPTIONS = [
    (["map", "--params", "n,h", "--resolution", "0"], ["--resolution"]),
    (["map", "--params", "n,h", "--resolution", "20x0"], ["--resolution"]),
    (["map", "--params", "n,h", "--resolution", "100000"], ["--resolution", "points"]),
    (["map", "--params", "n,h", "--range", "n=1:0.5"], ["n"]),
    (["map", "--params", "n,h", "--range", "n=abc"], ["--range"]),
    (["map", "--params", "n,n"], ["--params"]),
    (["map", "--params", "n,q"], ["q"]),            # x is a pose coordinate now; q is nothing
    (["map", "--params", "x,y", "--parts"], ["--parts"]),
    (["evaluate", "--pose", "x=1e3"], ["--pose", "max stroke"]),
    (["map", "--params", "H,h"], ["H", "--set"]),
    (["tolerance", "--samples", "0"], ["--samples"]),
    (["tolerance", "--samples", "-5"], ["--samples"]),
    (["tolerance", "--samples", "1e12"], ["--samples"]),
    (["tolerance", "--weight-range", "1:0"], ["--weight-range"]),
    (["tolerance", "--weights", "loguniform", "--weight-range", "0:1"], ["--weight-range"]),
    (["simulate", "case_a", "--mode", "7"], ["--mode"]),
    (["simulate", "case_a", "--duration", "0"], ["--duration"]),
    (["simulate", "case_a", "--duration", "-1"], ["--duration"]),
    (["simulate", "case_a", "--set", "legs.stiffness=null"], ["legs.stiffness"]),
    (["export", "case_b"], ["legs.stiffness"]),
    (["init", "case_a", "--out", "/proc/no_such_place"], ["--out"]),
]


@pytest.mark.parametrize("args, words", COMMAND_OPTIONS, ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_bad_options(sspm, tmp_path, args, words):
    result = sspm(*args, cwd=tmp_path)
    _assert_bad_input(result, *words, folder=tmp_path)
