"""Every number ``sspm evaluate`` prints, checked against an independent computation (issue 27: a
``theta_parts_deg`` left in radians and a damping ratio ``D_ii / omega_i`` survived the whole suite).

The independent pieces: theta of one joint part from its own dense matrix ``C_j`` and the report's
``U`` and ``M`` (``D = diag(U^T M U)^-1 U^T C U``, eq. 15 and 17, in numpy here); the damping ratios
from the eigenvalues of the first-order state matrix built here from the report's ``M``, ``k K_unit``
and ``B`` (and ``D_ii / (2 omega_i)`` from the report's own ``D`` and frequencies)."""

import re

import numpy as np
import pytest

from sspm_cli.config.load import load_config
from sspm_cli.model.joints import PARTS
from sspm_cli.studies.evaluate import evaluate_config

CONFIGS = ["case_a", "case_b", "simona"]


def _theta_deg(D: np.ndarray) -> float:
    off = np.abs(D - np.diag(np.diag(D))).sum()
    return float(np.degrees(np.arctan2(off, np.trace(D))))


@pytest.fixture(scope="module", params=CONFIGS)
def printed(request, sspm_module):
    """The ``--json`` report and the text of ``sspm evaluate`` for one bundled config (k given)."""
    name = request.param
    args = ["evaluate", name, "--set", "legs.stiffness=2e6"]
    _, report = sspm_module(*args, "--json", check_json=True)
    text = sspm_module(*args).stdout
    return name, report, text


def test_theta_parts_are_degrees_of_each_part_alone(printed):
    name, report, _ = printed
    config = load_config(name).replace(**{"legs.stiffness": 2e6})
    parts = evaluate_config(config).evaluation.parts.dense()[0]           # (5, 6, 6): C_j
    U, M, B = (np.asarray(report[key]) for key in ("U", "M", "B"))
    modal_mass = np.diag(U.T @ M @ U)
    weights = np.asarray(report["weights"])
    assert np.allclose(np.einsum("j,jab->ab", weights, parts), B, rtol=1e-12, atol=1e-12)   # B = sum w_j C_j
    for j, part in enumerate(PARTS):
        D_part = (U.T @ parts[j] @ U) / modal_mass[:, None]
        assert report["theta_parts_deg"][part] == pytest.approx(_theta_deg(D_part), rel=1e-9, abs=1e-9), part
    assert report["theta_deg"] == pytest.approx(_theta_deg((U.T @ B @ U) / modal_mass[:, None]), rel=1e-9)


def test_damping_ratio_from_the_reports_own_D_and_frequencies(printed):
    _, report, _ = printed
    D = np.asarray(report["D"])
    for i, mode in enumerate(report["modes"]):
        omega = 2 * np.pi * mode["frequency_hz"]
        assert omega == pytest.approx(np.sqrt(report["leg_stiffness"] * mode["lambda"]), rel=1e-12)
        assert mode["damping_ratio"] == pytest.approx(D[i, i] / (2 * omega), rel=1e-12)


def test_damping_ratio_against_the_state_matrix_eigenvalues(printed):
    """For light damping the exact ratio ``-Re s / |s|`` of ``M x'' + B x' + k K_unit x = 0`` tends to
    the proportional ``D_ii / (2 omega_i)`` (to first order in the damping): a factor 2 is far outside."""
    _, report, _ = printed
    M, K, B = (np.asarray(report[key]) for key in ("M", "K_unit", "B"))
    K = report["leg_stiffness"] * K
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((6, 6)), np.eye(6)], [-Minv @ K, -Minv @ B]])
    s = np.linalg.eigvals(A)
    s = s[s.imag > 0]
    exact = sorted(zip(np.abs(s), -s.real / np.abs(s)))
    proportional = sorted((2 * np.pi * m["frequency_hz"], m["damping_ratio"]) for m in report["modes"])
    for (w_exact, z_exact), (w_prop, z_prop) in zip(exact, proportional):
        assert w_exact == pytest.approx(w_prop, rel=1e-4)
        assert z_prop == pytest.approx(z_exact, rel=2e-2, abs=1e-9)
    # the dynamics module's exact damped modes say the same
    for row, mode in zip(report["damped_modes"], report["modes"]):
        assert row["label"] == mode["label"]
        assert mode["damping_ratio"] == pytest.approx(row["damping_ratio"], rel=2e-2, abs=1e-9)
        assert row["proportional_damping_ratio"] == pytest.approx(mode["damping_ratio"], rel=1e-12)


def test_the_tables_print_the_same_numbers(printed):
    """The text tables show the report's theta parts (degrees) and damping ratios (4 significant figures)."""
    _, report, text = printed
    for part in PARTS:
        row = next(line for line in text.splitlines() if f"theta, {part} alone" in line)
        shown = float(re.search(r"(\S+) deg", row).group(1))
        assert shown == pytest.approx(report["theta_parts_deg"][part], abs=5.1e-5), row
    table = text[text.index("Undamped modes"):text.index("Modal damping matrix")]
    for mode in report["modes"]:
        row = next(line for line in table.splitlines() if line.startswith(f"│ {mode['label']} "))
        shown = float(row.strip("│ ").split("│")[-1])
        assert shown == pytest.approx(mode["damping_ratio"], rel=1e-3), row


def test_pose_report_damping_ratios(sspm):
    """``sspm evaluate --pose`` computes its mode rows itself: the same two independent checks."""
    _, report = sspm("evaluate", "case_a", "--pose", "x=0.05,rz=0.02", "--json", check_json=True)
    M, K, B, D = (np.asarray(report[key]) for key in ("M", "K_unit", "B", "D"))
    s = np.linalg.eigvals(np.block([[np.zeros((6, 6)), np.eye(6)],
                                    [-np.linalg.solve(M, report["leg_stiffness"] * K), -np.linalg.solve(M, B)]]))
    s = s[s.imag > 0]
    exact = sorted(zip(np.abs(s), -s.real / np.abs(s)))
    rows = report["modes"]
    for i, mode in enumerate(rows):
        assert mode["damping_ratio"] == pytest.approx(D[i, i] / (4 * np.pi * mode["frequency_hz"]), rel=1e-12)
    proportional = sorted((2 * np.pi * m["frequency_hz"], m["damping_ratio"]) for m in rows)
    for (w_exact, z_exact), (w_prop, z_prop) in zip(exact, proportional):
        assert w_exact == pytest.approx(w_prop, rel=1e-4) and z_prop == pytest.approx(z_exact, rel=2e-2, abs=1e-9)
