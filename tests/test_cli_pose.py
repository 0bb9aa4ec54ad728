"""``sspm evaluate --pose`` and pose maps, in-process (typer's CliRunner)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from conftest import config_design
from sspm_cli.cli.commands import app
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
