"""What a new user hit (issue 27's polish list): names that tell designs and joints apart, and output
folders named after the design."""

import json

import pytest

from sspm_cli.config.load import ConfigFile, bundled_configs
from sspm_cli.render.tables import part_name

CASE_A = bundled_configs()["case_a"].read_text()


@pytest.mark.parametrize("limb, lower, upper", [("UCU", "U", "U"), ("UPS", "U", "S"), ("SPU", "S", "U"),
                                                ("SPS", "S", "S")])
def test_joint_parts_are_named_after_their_joint(limb, lower, upper):
    assert part_name("cd1", limb) == f"lower {lower}, axis 1" and part_name("cd2", limb) == f"lower {lower}, axis 2"
    assert part_name("cu1", limb) == f"upper {upper}, axis 1" and part_name("cu2", limb) == f"upper {upper}, axis 2"
    assert part_name("cr", limb) == "strut spin"


def test_ups_table_says_upper_s(sspm):
    result = sspm("evaluate", "--set", "limb=UPS", "--set", "damping.weights=[1, 1, 1, 1, 1]")
    assert result.returncode in (0, 3), result.stderr
    assert "upper S, axis 1" in result.stdout and "upper U" not in result.stdout


def test_an_optimised_design_gets_a_folder_of_its_own(sspm, tmp_path):
    """``sspm tolerance sspm-out/rig8/optimize/optimised.yaml`` wrote into sspm-out/optimised/, which
    every optimised design shared: the run's name now goes first."""
    for run in ("rig8", "rig9"):
        folder = tmp_path / "sspm-out" / run / "optimize"
        folder.mkdir(parents=True)
        (folder / "optimised.yaml").write_text(CASE_A)
        assert ConfigFile(folder / "optimised.yaml", "x", None).folder_name == f"{run}_optimised"
        result = sspm("tolerance", folder / "optimised.yaml", "--samples", "20", cwd=tmp_path)
        assert result.returncode in (0, 3), result.stderr
        assert (tmp_path / "sspm-out" / f"{run}_optimised" / "tolerance" / "tolerance.json").exists()
    assert not (tmp_path / "sspm-out" / "optimised").exists()
    assert ConfigFile(tmp_path / "rig.yaml", "x", None).folder_name == "rig"


def test_a_compared_design_of_the_same_name_is_named_by_its_changes(sspm, tmp_path):
    _, report = sspm("simulate", "case_a", "--compare", "case_a", "--compare-set", "geometry.alpha=0",
                     "--duration", "0.05", "--out", tmp_path, "--json", check_json=True, cwd=tmp_path)
    names = [design["name"] for design in report["designs"]]
    assert names == ["Case A", "Case A (geometry.alpha=0)"]
    saved = json.loads((tmp_path / "simulate.json").read_text())
    assert [design["name"] for design in saved["designs"]] == names
