"""Shared test helpers: designs from the bundled configs and the real ``sspm`` entry point."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from sspm_cli.config.resolve import design_from_config
from sspm_cli.config.load import load_config
from sspm_cli.model.design import make_design


def run_sspm(*args, cwd=None, check_json=False, expect=0):
    """Run the installed ``sspm`` console script (falling back to ``python -m sspm_cli.cli``).

    With ``check_json`` the exit code must be ``expect`` and stdout one JSON object: returns both."""
    exe = shutil.which("sspm")
    command = [exe, *args] if exe else [sys.executable, "-m", "sspm_cli.cli", *args]
    env = dict(os.environ, COLUMNS="200")
    result = subprocess.run(command, capture_output=True, text=True, cwd=cwd, env=env, timeout=300)
    if check_json:
        assert result.returncode == expect, result.stderr
        return result, json.loads(result.stdout)
    return result


def config_design(name, *overrides):
    return design_from_config(load_config(name, list(overrides)))


def random_designs(rng, size, p=3, constraint="fixed_H"):
    """Random valid designs (positive weights, rigid-body inertia, real geometry)."""
    Ixx = rng.uniform(20, 60, size)
    Iyy = rng.uniform(20, 60, size)
    Izz = rng.uniform(0.6, 1.6, size) * (Ixx + Iyy) / 2
    return make_design(p=p, r_a=rng.uniform(0.3, 1.5, size), r_b=rng.uniform(0.6, 1.6, size),
                       alpha=rng.uniform(0, 0.9, size) * np.pi / p, beta=rng.uniform(0, 0.9, size) * np.pi / p,
                       h=rng.uniform(-0.6, 0.6, size), mass=rng.uniform(50, 800, size), Ixx=Ixx, Iyy=Iyy,
                       Izz=Izz, weights=rng.uniform(0.05, 1.0, (size, 5)), constraint=constraint,
                       H=rng.uniform(0.8, 2.5, size))


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)


def assert_bad_input(result, message, folder=None):
    """A rejected command: exit code 2, ``message`` on stderr, no traceback, nothing on stdout and
    (when given) no ``folder`` created."""
    assert result.returncode == 2, result.stderr
    assert message in result.stderr
    assert "Traceback" not in result.stderr and result.stdout == ""
    if folder is not None:
        assert not folder.exists()
