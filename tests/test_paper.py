"""The paper's reproducible numbers, as docs/model.md ("Reproduction") states them for this model (UCU, w = 1, option b)."""

import numpy as np
import pytest

from helpers import config_design
from sspm_cli.config.resolve import design_from_config
from sspm_cli.config.load import load_config
from sspm_cli.model.evaluate import evaluate


def theta_deg(name, *overrides):
    return float(np.degrees(evaluate(config_design(name, *overrides)).theta[0]))


@pytest.mark.parametrize("name, overrides, expected", [
    ("case_a", ("geometry.alpha=0", "geometry.beta=0"), 26.38),           # paper 26.47
    ("case_a", ("geometry.alpha=0", "geometry.beta=0", "geometry.n=0.95"), 1.406),  # paper 1.40
    ("case_b", ("geometry.alpha=0", "geometry.beta=0"), 7.290),           # paper 7.29
    ("case_a", (), 45.35),                                                # Table II alpha, beta
    ("case_a", ("geometry.n=0.95",), 33.08),
    ("case_b", (), 2.61),                                                 # Table III alpha, beta
    ("simona", (), 18.22),                                                # symmetry-adapted basis
])
def test_reproduces_model_md(name, overrides, expected):
    assert theta_deg(name, *overrides) == pytest.approx(expected, abs=0.01)


def test_case_b_minimum_on_the_line():
    """docs/model.md: Case B's minimum over alpha + beta is 0.222 deg at alpha + beta = 0.210."""
    s = np.linspace(0.15, 0.27, 12001)
    config = load_config("case_b")
    theta = np.degrees(evaluate(design_from_config(config, alpha=s, beta=0.0)).theta)
    best = np.argmin(theta)
    assert theta[best] == pytest.approx(0.222, abs=0.001)
    assert s[best] == pytest.approx(0.210, abs=0.001)
