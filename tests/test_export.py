"""Controller matrices: definitions, the strut-length -> modal -> pose round trip, the file formats."""

from __future__ import annotations

import json

import numpy as np
import pytest

from helpers import assert_bad_input, config_design, random_designs
from sspm_cli.studies.controller import MATRICES, controller_matrices
from sspm_cli.model.kinematics import rotation_matrix, strut_lengths
from sspm_cli.model.matrices import mass_matrix
from sspm_cli.model.evaluate import evaluate

K_LEG = 2.0e6


@pytest.fixture(params=[3, 4])
def designs(request, rng):
    return random_designs(rng, 20, p=request.param)


def test_matrix_definitions(designs):
    e = evaluate(designs)
    m = controller_matrices(e, K_LEG)
    struts = 2 * designs.p
    assert m["J"].shape == (20, struts, 6) and m["T_lq"].shape == (20, 6, struts)
    eye = np.broadcast_to(np.eye(6), (20, 6, 6))
    J, U = m["J"], m["U"]
    JtJ = np.swapaxes(J, -1, -2) @ J
    assert np.allclose(np.swapaxes(U, -1, -2) @ JtJ @ U, eye, atol=1e-10)      # eq. 14
    assert np.allclose(m["J_pinv"] @ J, eye, atol=1e-10)
    assert np.allclose(m["U_inv"] @ U, eye, atol=1e-10)
    M = mass_matrix(designs)
    assert np.allclose(np.swapaxes(U, -1, -2) @ M @ U, m["M_d"], rtol=1e-10, atol=1e-12 * m["M_d"].max())
    # Omega^2 = M_d^-1 U^T K U: the modal equations q'' + D q' + Omega^2 q = M_d^-1 f_q
    K = K_LEG * JtJ
    assert np.allclose(np.linalg.inv(m["M_d"]) @ np.swapaxes(U, -1, -2) @ K @ U, m["Omega"] @ m["Omega"],
                       rtol=1e-9, atol=1e-9 * m["Omega"].max() ** 2)
    B = e.B.dense()
    assert np.allclose(m["D"], np.linalg.inv(m["M_d"]) @ np.swapaxes(U, -1, -2) @ B @ U, rtol=1e-9, atol=1e-12)
    assert np.allclose(m["D"], e.D.dense(), rtol=1e-9, atol=1e-12)
    # modal forces -> strut forces: their wrench J^T f has modal force U^T J^T f = f_q
    assert np.allclose(np.swapaxes(U, -1, -2) @ np.swapaxes(J, -1, -2) @ m["T_fq"], eye, atol=1e-9)
    if struts > 6:  # the least-norm strut forces: orthogonal to the null space of J^T
        null = np.linalg.svd(np.swapaxes(J, -1, -2))[2][:, 6:, :]  # (N, 2p - 6, 2p)
        assert np.allclose(null @ m["T_fq"], 0.0, atol=1e-10)
    else:
        assert np.allclose(m["J_pinv"], np.linalg.inv(J), rtol=1e-10, atol=1e-12)


def test_strut_lengths_to_modal_coordinates_round_trip(designs, rng):
    """Strut lengths of a displaced pose (explicit inverse kinematics) -> modal coordinates -> pose:
    exact to first order, so the error falls as the square of the displacement."""
    m = controller_matrices(evaluate(designs), K_LEG)
    direction = rng.normal(size=(20, 6)) * np.array([0.01, 0.01, 0.01, 0.01, 0.01, 0.01])
    errors = []
    for scale in (1.0, 0.1, 0.01):
        x = scale * direction
        lengths = strut_lengths(designs, x[:, :3], rotation_matrix(x[:, 3:]))
        q = np.einsum("nij,nj->ni", m["T_lq"], lengths - designs.L[:, None])
        pose = np.einsum("nij,nj->ni", m["U"], q)
        errors.append(np.linalg.norm(pose - x, axis=1) / np.linalg.norm(x, axis=1))
    errors = np.array(errors)
    assert np.all(errors[0] < 0.05)
    assert np.allclose(errors[1] / errors[0], 0.1, rtol=0.05)   # relative error ~ displacement: O(x^2)
    assert np.allclose(errors[2] / errors[1], 0.1, rtol=0.05)


@pytest.mark.parametrize("fmt", ["json", "csv", "npz"])
def test_export_cli_formats(sspm, tmp_path, fmt):
    out = tmp_path / fmt
    result, report = sspm("export", "case_a", "--format", fmt, "--out", str(out), "--json", check_json=True)
    e = evaluate(config_design("case_a"))
    expected = controller_matrices(e, K_LEG)
    assert sorted(report["files"]) == sorted(str(p) for p in out.iterdir())
    if fmt == "json":
        data = json.loads((out / "controller.json").read_text())
        loaded = {name: np.array(data["matrices"][name]["values"]) for name in MATRICES}
        assert data["matrices"]["T_lq"]["rows"] == ["yaw", "y-rx 1", "y-rx 2", "heave", "x-ry 1", "x-ry 2"]
        assert data["matrices"]["T_lq"]["columns"] == [f"s{i}" for i in range(6)]
    elif fmt == "csv":
        loaded = {}
        for name in MATRICES:
            lines = (out / f"{name}.csv").read_text().splitlines()
            assert lines[0].split(",")[0] == "row"
            loaded[name] = np.array([[float(v) for v in line.split(",")[1:]] for line in lines[1:]])
        meta = json.loads((out / "matrices.json").read_text())
        assert meta["matrices"]["J"]["columns"] == ["x", "y", "z", "rx", "ry", "rz"]
    else:
        with np.load(out / "controller.npz", allow_pickle=False) as npz:
            loaded = {name: npz[name] for name in MATRICES}
            assert list(npz["U_rows"]) == ["x", "y", "z", "rx", "ry", "rz"]
            assert json.loads(str(npz["metadata"]))["leg_stiffness"] == K_LEG
    for name in MATRICES:
        assert np.array_equal(loaded[name], expected[name][0]), name


def test_export_cli_default_folder_and_table(sspm, tmp_path):
    result = sspm("export", "case_a", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "sspm-out" / "case_a" / "export" / "controller.json").exists()
    assert "T_lq" in result.stdout
    assert "[n_i^T, (a_i x n_i)^T]" in result.stdout  # definitions are shown verbatim, not as markup


@pytest.mark.parametrize("args, message", [
    (("case_b",), "legs.stiffness"),
    (("case_a", "--format", "mat"), "--format"),
])
def test_export_cli_bad_input(sspm, tmp_path, args, message):
    assert_bad_input(sspm("export", *args, "--out", str(tmp_path / "out")), message, tmp_path / "out")


def test_the_export_is_typed_and_its_header_is_made_from_it():
    """``controller_export(config)`` holds the design's numbers and matrices; the header adds the conventions."""
    from sspm_cli.config.load import load_config
    from sspm_cli.config.resolve import design_from_config
    from sspm_cli.reports.export import config_controller_matrices, export_header
    from sspm_cli.studies.controller import controller_export

    config = load_config("case_a", [f"legs.stiffness={K_LEG}"])
    result = controller_export(config)
    assert (result.name, result.limb, result.struts, result.leg_stiffness) == ("Case A", "UCU", 6, K_LEG)
    assert set(result.matrices) == set(MATRICES)
    np.testing.assert_array_equal(result.matrices["U"], controller_matrices(evaluate(design_from_config(config)), K_LEG)["U"])
    header, matrices = config_controller_matrices(config)
    assert header == export_header(result) and header["theta_deg"] == result.theta_deg
    assert header["normalization"].startswith("stiffness") and set(matrices) == set(MATRICES)
