"""``sspm evaluate --pose`` and pose maps, in-process (typer's CliRunner)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from helpers import config_design
from sspm_cli.cli import app
from sspm_cli.model.pose_coupling import pose_coupling

runner = CliRunner()


def run(*args):
    return runner.invoke(app, list(args), catch_exceptions=False)


def test_evaluate_at_a_pose_reports_the_model_there():
    result = run("evaluate", "case_a", "--pose", "x=0.1,rz=0.1", "--json")
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["pose"] == {"x": 0.1, "y": 0.0, "z": 0.0, "rx": 0.0, "ry": 0.0, "rz": 0.1}
    expected = pose_coupling(config_design("case_a"), np.array([0.1, 0, 0, 0, 0, 0.1])).theta[0, 0]
    assert report["theta_deg"] == pytest.approx(np.degrees(expected), abs=1e-12)
    neutral = json.loads(run("evaluate", "case_a", "--json").stdout)
    assert abs(report["theta_deg"] - neutral["theta_deg"]) > 1.0
    assert report["specs"] == neutral["specs"]  # the specs belong to the design, not to the pose


@pytest.mark.parametrize("pose, message", [
    ("x=0.9", "strut 2 passes its max stroke"),
    ("q=1", "expected KEY=VALUE pairs with keys x, y, z, rx, ry, rz"),
    ("x=0.1,x=0.2", "x given twice"),
    ("rz=nan", "rz=nan is not a finite number"),
])
def test_evaluate_rejects_bad_poses(pose, message):
    result = runner.invoke(app, ["evaluate", "case_a", "--pose", pose])
    assert result.exit_code == 2
    assert message in result.stderr and "Traceback" not in result.stderr


def test_evaluate_warns_without_limits():
    result = runner.invoke(app, ["evaluate", "case_a", "--set", "limits.stroke=null", "--set", "specs={}",
                                 "--pose", "rz=0.3", "--json"])
    assert result.exit_code == 0
    assert "not checked against the stroke or joint limits" in " ".join(result.stderr.split())
    assert json.loads(result.stdout)["pose"]["rz"] == 0.3


def test_pose_map_masks_outside_the_limits(tmp_path):
    """Each valid cell is theta at that pose (one design, the model at a moved pose); cells outside the
    limits are masked, and the grid's own largest value is what the report calls largest."""
    from sspm_cli.config.load import load_config
    from sspm_cli.model.workspace import within_limits, pose_from_vector
    from sspm_cli.reports.map import map_report
    from sspm_cli.studies.maps import coupling_map
    from sspm_cli.config.resolve import config_limits

    config = load_config("case_a", [])
    result = coupling_map(config, ("x", "rz"), {"x": (-0.8, 0.8), "rz": (-1.2, 1.2)}, (21, 17))
    design = config_design("case_a")
    x, rz = np.meshgrid(*result.axes, indexing="ij")
    pose = np.zeros(x.shape + (6,))
    pose[..., 0], pose[..., 5] = x, rz
    inside = within_limits(design, config_limits(config, design), *pose_from_vector(pose.reshape(-1, 6)))
    assert np.array_equal(np.isfinite(result.theta_deg).ravel(), inside)
    assert 0 < result.masked < result.points
    expected = np.degrees(pose_coupling(design, pose.reshape(-1, 6)).theta[:, 0])
    np.testing.assert_allclose(result.theta_deg.ravel()[inside], expected[inside], atol=1e-12)
    report = map_report(result, 10.0)
    assert report["largest"]["theta_deg"] == np.nanmax(result.theta_deg)
    assert report["theta_at_config_deg"] == pytest.approx(45.34757247, abs=1e-6)


def test_map_command_with_a_pose_and_a_design_parameter(tmp_path):
    result = run("map", "case_a", "--params", "rz,h", "--resolution", "11", "--out", str(tmp_path / "m"), "--json")
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["params"] == ["rz", "h"] and report["units"] == {"rz": "rad", "h": "m"}
    assert report["best"] is None and report["largest"]["theta_deg"] > report["theta_at_config_deg"]
    assert (tmp_path / "m" / "map.png").exists() and (tmp_path / "m" / "map-grid.csv").exists()
    bad = runner.invoke(app, ["map", "case_a", "--params", "x,y", "--parts", "--out", str(tmp_path / "p")])
    assert bad.exit_code == 2 and "--parts" in bad.stderr and not (tmp_path / "p").exists()
