"""Plain helpers shared by the tests: designs from the bundled configs, random designs, and the
check of a rejected command."""

from __future__ import annotations

import numpy as np

from sspm_cli.config.load import load_config
from sspm_cli.config.resolve import design_from_config
from sspm_cli.model.design import make_design


#: ``sspm optimize`` at the smallest budget the config allows (coarse step (c)/(d) maps, a 5-point step
#: (e) grid, no refinement): for tests of what the command does with its input and output, not of
#: its answer.
QUICK_OPTIMIZE = ["--set", "optimize.resolution=11", "--set", "optimize.grid_points=5", "--set",
                  "optimize.grid_splits=1", "--set", "optimize.full_evaluations=16", "--set",
                  "optimize.refine_starts=0"]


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


def assert_bad_input(result, message, folder=None):
    """A rejected command: exit code 2, ``message`` on stderr, no traceback, nothing on stdout and
    (when given) no ``folder`` created."""
    assert result.returncode == 2, result.stderr
    assert message in result.stderr
    assert "Traceback" not in result.stderr and result.stdout == ""
    if folder is not None:
        assert not folder.exists()
