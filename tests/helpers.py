"""Plain helpers shared by the tests: designs from the bundled configs, random designs, and the
check of a rejected command."""

from __future__ import annotations

import contextlib

import numpy as np
import pytest

from sspm_cli.config.load import load_config
from sspm_cli.config.resolve import design_from_config
from sspm_cli.model.design import make_design


#: ``sspm optimize`` at the smallest budget the config allows (coarse step (c)/(d) maps, a 5-point step
#: (e) grid, no refinement): for tests of what the command does with its input and output, not of
#: its answer.
QUICK_OPTIMIZE = ["--set", "optimize.resolution=11", "--set", "optimize.grid_points=5", "--set",
                  "optimize.grid_splits=1", "--set", "optimize.full_evaluations=16", "--set",
                  "optimize.refine_starts=0"]


@contextlib.contextmanager
def recorded_optimize_runs():
    """The typed result of every ``sspm_cli.api.optimize`` call in the block, in order (a list): what an
    ``sspm optimize`` run in this process computed, for a module fixture whose tests read both the
    command's output and the run's result (one run where the tests would otherwise make two)."""
    from sspm_cli import api

    runs = []
    original = api.optimize

    def record(*args, **kwargs):
        runs.append(original(*args, **kwargs))
        return runs[-1]

    with pytest.MonkeyPatch.context() as monkeypatch:
        monkeypatch.setattr(api, "optimize", record)
        yield runs


def optimize_call(sspm, name, overrides, folder, *args):
    """``sspm optimize NAME --set ... --json --out FOLDER ARGS`` in this process with its typed result
    recorded (:func:`recorded_optimize_runs`): (the config, the run the command computed, the completed call)."""
    sets = [part for item in overrides for part in ("--set", item)]
    with recorded_optimize_runs() as runs:
        result = sspm("optimize", name, *sets, "--json", "--out", str(folder), *args)
    (run,) = runs
    return load_config(name, list(overrides)), run, result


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
