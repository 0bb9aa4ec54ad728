"""Damped modes, MPC, the commutator and the free response, against independent computations."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import scipy.linalg
import pytest
from scipy.integrate import solve_ivp

from sspm_cli.model.dynamics import (DampedModes, damped_modes, dense_matrices, free_response, modal_free_response,
                                     mode_phase_collinearity, normalized_commutator, quadratic_modes, state_matrix)
from sspm_cli.model.design import make_design
from sspm_cli.model.matrices import SymmetricTaskMatrix, mass_matrix
from sspm_cli.model.modal import modal_damping
from sspm_cli.model.evaluate import evaluate

from helpers import assert_bad_input, config_design, random_designs

K_LEG = 2.0e6


def _rayleigh_evaluation(design, a, b):
    """The evaluation of ``design`` with B replaced by ``a M + b K`` (needs Ixx = Iyy to be a symmetric
    task matrix) and D recomputed from it."""
    e = evaluate(design)
    K = e.K_unit
    B = SymmetricTaskMatrix(t=a * design.mass + b * K_LEG * K.t, tz=a * design.mass + b * K_LEG * K.tz,
                            r=a * design.Ixx + b * K_LEG * K.r, rz=a * design.Izz + b * K_LEG * K.rz,
                            c=b * K_LEG * K.c)
    return dataclasses.replace(e, B=B, D=modal_damping(e.basis, B))


def _symmetric_inertia_designs(rng, size):
    d = random_designs(rng, size)
    return d.with_values(Iyy=d.Ixx.copy())


# ---------------------------------------------------------------------------------------------
# classical (Rayleigh) damping: exact = proportional, MPC = 1, commutator = 0

def test_rayleigh_damping_exact_modes_equal_the_decoupled_roots(rng):
    design = _symmetric_inertia_designs(rng, 40)
    a, b = rng.uniform(0.01, 2.0, 40), rng.uniform(1e-6, 1e-4, 40)
    e = _rayleigh_evaluation(design, a, b)
    analysis = damped_modes(e, K_LEG)
    # independent: each undamped mode i obeys s^2 + (a + b w_i^2) s + w_i^2 = 0
    omega2 = K_LEG * e.eigenvalues
    c = a[:, None] + b[:, None] * omega2
    roots = np.stack([(-c + np.sqrt((c**2 - 4 * omega2).astype(complex))) / 2,
                      (-c - np.sqrt((c**2 - 4 * omega2).astype(complex))) / 2], axis=-1)
    found = np.stack([analysis.exact.eigenvalues, analysis.exact.partners], axis=-1)
    scale = np.sqrt(omega2)[..., None]
    assert np.allclose(np.sort_complex(found.reshape(-1, 2)).reshape(found.shape) / scale,
                       np.sort_complex(roots.reshape(-1, 2)).reshape(roots.shape) / scale, rtol=0, atol=1e-12)
    assert np.max(analysis.eigenvalue_error) < 1e-12
    assert np.allclose(analysis.exact.mpc, 1.0, rtol=0, atol=1e-12)
    assert np.max(analysis.commutator) < 1e-14
    response = modal_free_response(e, K_LEG, 1, np.linspace(0, 0.5, 400))
    assert np.max(response.cross_talk) < 1e-10


def test_invalid_members_of_a_batch_get_nan(rng):
    design = random_designs(rng, 4)
    design = make_design(p=3, r_a=design.r_a, r_b=design.r_b, alpha=design.alpha, beta=design.beta, h=design.h,
                         mass=design.mass, Ixx=design.Ixx, Iyy=design.Iyy, Izz=design.Izz, weights=design.weights,
                         constraint="fixed_L", L=np.array([3.0, 0.01, 3.0, 3.0]))  # member 1: L < chord
    e = evaluate(design)
    assert list(e.valid) == [True, False, True, True]
    analysis = damped_modes(e, K_LEG)
    assert np.all(np.isnan(analysis.exact.eigenvalues[1])) and np.isnan(analysis.commutator[1])
    assert np.all(np.isfinite(analysis.exact.eigenvalues[[0, 2, 3]]))
    alone = damped_modes(evaluate(design.take(np.array([2]))), K_LEG)
    assert np.allclose(alone.exact.eigenvalues[0], analysis.exact.eigenvalues[2], rtol=1e-13)


def test_generic_damping_is_not_classical(rng):
    e = evaluate(random_designs(rng, 40))
    analysis = damped_modes(e, K_LEG)
    assert np.min(analysis.commutator) > 1e-3
    assert np.min(1.0 - analysis.exact.mpc[:, [1, 2, 4, 5]]) > 0  # the coupled pairs are complex modes
    assert np.min(modal_free_response(e, K_LEG, 1, np.linspace(0, 0.2, 300)).cross_talk) > 1e-9


def test_commutator_definition_and_invariances(rng):
    M, B, K = dense_matrices(evaluate(random_designs(rng, 5)), K_LEG)
    explicit = [np.linalg.norm(B[i] @ np.linalg.inv(M[i]) @ K[i] - K[i] @ np.linalg.inv(M[i]) @ B[i])
                / (np.linalg.norm(B[i]) * np.linalg.norm(np.linalg.inv(M[i])) * np.linalg.norm(K[i])) for i in range(5)]
    value = normalized_commutator(M, B, K)
    assert np.allclose(value, explicit, rtol=1e-12)
    assert np.allclose(normalized_commutator(M, 7.0 * B, 1e-3 * K), value, rtol=1e-12)  # degree 0 in B and K


# ---------------------------------------------------------------------------------------------
# the exact modes solve the quadratic eigenproblem, and are all of the state matrix's eigenvalues

def _residuals(M, B, K, s, phi):
    """``|(s^2 M + s B + K) phi| / ((|s|^2 |M| + |s| |B| + |K|) |phi|)`` per mode."""
    Q = s[..., None, None] ** 2 * M[:, None] + s[..., None, None] * B[:, None] + K[:, None]
    lhs = np.einsum("nmij,njm->nmi", Q, phi)
    norm = lambda X: np.linalg.norm(X, ord=2, axis=(-2, -1))  # noqa: E731
    scale = (np.abs(s) ** 2 * norm(M)[:, None] + np.abs(s) * norm(B)[:, None] + norm(K)[:, None])
    return np.linalg.norm(lhs, axis=-1) / (scale * np.linalg.norm(phi, axis=-2))


@pytest.mark.parametrize("weight_scale", [1.0, 300.0, 3000.0])
def test_damped_modes_solve_the_quadratic_eigenproblem(rng, weight_scale):
    design = random_designs(rng, 30)
    design = design.with_values(weights=design.weights * weight_scale)
    e = evaluate(design)
    k = 2e3  # with large weights, some modes become overdamped
    analysis = damped_modes(e, k)
    M, B, K = dense_matrices(e, k)
    exact = analysis.exact
    assert np.max(_residuals(M, B, K, exact.eigenvalues, exact.shapes)) < 1e-12
    # the 12 roots are exactly the state matrix's eigenvalues, found by an unstructured 12 x 12 solve
    ours = np.sort_complex(np.concatenate([exact.eigenvalues, exact.partners], axis=-1))
    theirs = np.sort_complex(np.linalg.eigvals(state_matrix(M, B, K)))
    assert np.allclose(ours, theirs, rtol=0, atol=1e-9 * np.abs(theirs).max())
    # frequency and damping ratio from the pair: (s - s1)(s - s2) = s^2 + 2 zeta omega s + omega^2
    s1, s2 = exact.eigenvalues, exact.partners
    omega = 2 * np.pi * exact.frequency_hz
    assert np.allclose(s1 * s2, omega**2, rtol=1e-10)
    assert np.allclose(-(s1 + s2), 2 * exact.damping_ratio * omega, rtol=1e-9, atol=1e-12 * omega)
    assert np.all(exact.eigenvalues.imag >= 0)
    if weight_scale == 3000.0:
        assert np.any(exact.damping_ratio > 1)  # the test reaches overdamped modes


def test_light_damping_keeps_each_mode_on_its_undamped_mode(rng):
    e = evaluate(random_designs(rng, 50))
    analysis = damped_modes(e, K_LEG)
    omega = np.sqrt(K_LEG * e.eigenvalues)
    assert np.allclose(analysis.exact.natural_frequency, omega, rtol=1e-3)
    # the displacement part projects mostly on its own undamped mode (mass-normalised coordinates)
    U = e.basis.mass_normalised_U()
    M = mass_matrix(e.design)
    q = np.swapaxes(U, -1, -2) @ M @ analysis.exact.shapes
    share = np.abs(np.diagonal(q, axis1=-2, axis2=-1)) ** 2 / np.sum(np.abs(q) ** 2, axis=-2)
    assert np.min(share) > 0.99


def test_blockwise_modes_agree_with_an_unstructured_solve(rng):
    """With distinct eigenvalues (Ixx != Iyy) the generic 12 x 12 path gives the same modes."""
    e = evaluate(random_designs(rng, 20))
    M, B, K = dense_matrices(e, K_LEG)
    blockwise = damped_modes(e, K_LEG).exact
    generic = quadratic_modes(M, B, K, e.basis.U)
    assert np.allclose(generic.eigenvalues, blockwise.eigenvalues, rtol=1e-10)
    assert np.allclose(generic.mpc, blockwise.mpc, rtol=0, atol=1e-8)


def test_degenerate_pairs_are_resolved_deterministically():
    """SIMONA (Ixx = Iyy): rotating the machine about z changes nothing physical, and the MPC values of
    the degenerate pairs stay the same (an unstructured eigensolver would mix the pairs)."""
    design = config_design("simona", "legs.stiffness=2e6")
    first = damped_modes(evaluate(design), K_LEG)
    turned = design.with_values(alpha=design.alpha + 0.01, beta=design.beta - 0.01)  # alpha + beta held
    second = damped_modes(evaluate(turned), K_LEG)
    assert np.allclose(first.exact.mpc, second.exact.mpc, rtol=0, atol=1e-10)
    assert np.allclose(first.exact.mpc[:, [1, 2]], first.exact.mpc[:, [4, 5]], rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------------------------
# MPC

def _mpc_pappa(phi, M):
    """MPC from the eigenvalues of the real/imaginary covariance (Pappa, Elliott & Schenk 1993), in
    mass-weighted coordinates ``L^T phi`` with ``M = L L^T``."""
    L = np.linalg.cholesky(M)
    v = L.T @ phi
    re, im = v.real, v.imag
    S = np.array([[re @ re, re @ im], [re @ im, im @ im]])
    l1, l2 = np.linalg.eigvalsh(S)[::-1]
    return ((l1 - l2) / (l1 + l2)) ** 2


def test_mpc_formula_against_pappa_and_known_answers(rng):
    for _ in range(20):
        n = 6
        A = rng.normal(size=(n, n))
        M = A @ A.T + n * np.eye(n)
        phi = rng.normal(size=n) + 1j * rng.normal(size=n)
        value = mode_phase_collinearity(phi[:, None], M)[0]
        assert value == pytest.approx(_mpc_pappa(phi, M), abs=1e-12)
        # invariant under the arbitrary complex scaling of a mode
        assert mode_phase_collinearity((3.0 * np.exp(0.7j) * phi)[:, None], M)[0] == pytest.approx(value, abs=1e-12)
        real = rng.normal(size=n) * np.exp(1.1j)
        assert mode_phase_collinearity(real[:, None], M)[0] == pytest.approx(1.0, abs=1e-12)
    circular = np.array([1.0, 1.0j])
    assert mode_phase_collinearity(circular[:, None], np.eye(2))[0] == pytest.approx(0.0, abs=1e-15)


# ---------------------------------------------------------------------------------------------
# free response

def test_eigen_expansion_response_equals_the_matrix_exponential(rng):
    """One eigendecomposition per design against scipy's expm(A t) at a few times, for lightly
    damped designs and one with heavy damping (overdamped modes), and the critical fallback."""
    e = evaluate(random_designs(rng, 3))
    M, B, K = dense_matrices(e, K_LEG)
    B = B.copy()
    B[2] *= 2e4  # overdamped modes: real eigenvalues
    x0, v0 = rng.normal(size=(3, 6)) * 1e-3, rng.normal(size=(3, 6)) * 1e-2
    times = np.array([0.0, 0.013, 0.25, 1.7, 9.0])
    x, v = free_response(M, B, K, x0, v0, times)
    for i in range(3):
        A = state_matrix(M[i], B[i], K[i])
        for j, t in enumerate(times):
            z = scipy.linalg.expm(A * t) @ np.concatenate([x0[i], v0[i]])
            scale = np.abs(np.concatenate([x0[i], v0[i]])).max()
            assert np.max(np.abs(x[i, j] - z[:6])) < 1e-9 * scale
            assert np.max(np.abs(v[i, j] - z[6:])) < 1e-9 * scale * np.sqrt(K_LEG)


def test_a_defective_state_matrix_falls_back_to_the_matrix_exponential():
    # one critically damped oscillator per axis: A has a double eigenvalue with one eigenvector
    M = np.eye(6)[None]
    K = 4.0 * np.eye(6)[None]
    B = 4.0 * np.eye(6)[None]  # b^2 = 4 m k: critical
    x0, v0 = np.ones((1, 6)), np.zeros((1, 6))
    times = np.linspace(0.0, 3.0, 7)
    x, _ = free_response(M, B, K, x0, v0, times)
    exact = (1 + 2 * times) * np.exp(-2 * times)  # x(t) = (1 + w t) exp(-w t), w = 2
    assert np.allclose(x[0, :, 0], exact, rtol=1e-10, atol=1e-14)


def test_matrix_exponential_response_solves_the_ode(rng):
    e = evaluate(random_designs(rng, 2))
    M, B, K = dense_matrices(e, K_LEG)
    x0, v0 = rng.normal(size=(2, 6)) * 1e-3, rng.normal(size=(2, 6)) * 1e-2
    times = np.linspace(0.0, 0.3, 301)
    x, v = free_response(M, B, K, x0, v0, times)
    for i in range(2):
        A = state_matrix(M[i], B[i], K[i])
        solution = solve_ivp(lambda t, z: A @ z, (0.0, times[-1]), np.concatenate([x0[i], v0[i]]),
                             t_eval=times, method="DOP853", rtol=1e-12, atol=1e-16)
        z = solution.y.T
        assert np.max(np.abs(x[i] - z[:, :6])) < 1e-8 * np.max(np.abs(z[:, :6]))
        assert np.max(np.abs(v[i] - z[:, 6:])) < 1e-8 * np.max(np.abs(z[:, 6:]))
    # the mechanical energy never grows (B is positive semi-definite)
    energy = 0.5 * (np.einsum("nti,nij,ntj->nt", v, M, v) + np.einsum("nti,nij,ntj->nt", x, K, x))
    assert np.all(np.diff(energy, axis=1) <= 1e-12 * energy[:, :1])
    assert np.all(energy[:, -1] < energy[:, 0])


def test_modal_response_initial_condition_and_block_structure(rng):
    e = evaluate(random_designs(rng, 3))
    times = np.linspace(0.0, 0.2, 500)
    for mode in range(6):
        r = modal_free_response(e, K_LEG, mode, times)
        assert np.allclose(r.q[:, 0, :], np.eye(6)[mode], atol=1e-12)
        assert np.allclose(r.cross_talk, np.delete(r.peaks, mode, axis=1).max(axis=1))
        if mode in (0, 3):  # yaw and heave are alone in their symmetry blocks
            assert np.all(r.cross_talk == 0.0)
        else:
            assert np.all(r.cross_talk > 0)


def test_modal_response_does_not_depend_on_the_evaluation_normalisation(rng):
    design = random_designs(rng, 2)
    times = np.linspace(0.0, 0.1, 200)
    a = modal_free_response(evaluate(design, "stiffness"), K_LEG, 2, times)
    b = modal_free_response(evaluate(design, "mass"), K_LEG, 2, times)
    assert np.allclose(a.q, b.q, atol=1e-13)


def test_damped_modes_dataclass_definitions():
    modes = DampedModes(eigenvalues=np.array([[-1.0 + 4.0j, -0.5 + 0j]]), partners=np.array([[-1.0 - 4.0j, -8.0 + 0j]]),
                        shapes=np.ones((1, 2, 2), dtype=complex), mpc=np.ones((1, 2)))
    assert modes.natural_frequency[0, 0] == pytest.approx(np.sqrt(17.0))
    assert modes.damping_ratio[0, 0] == pytest.approx(1.0 / np.sqrt(17.0))
    assert modes.natural_frequency[0, 1] == pytest.approx(2.0)
    assert modes.damping_ratio[0, 1] == pytest.approx(8.5 / 4.0)


# ---------------------------------------------------------------------------------------------
# CLI

def _evaluate_json(sspm, *args):
    """``sspm evaluate --json`` (exit code 0 also when the design fails a step (e) specification)."""
    result = sspm("evaluate", *args, "--json")
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def test_evaluate_json_has_damped_modes_and_commutator(sspm):
    report = _evaluate_json(sspm, "case_a")
    assert len(report["damped_modes"]) == 6
    keys = {"eigenvalue_re", "eigenvalue_im", "frequency_hz", "damping_ratio", "mpc"}
    for row, undamped in zip(report["damped_modes"], report["modes"]):
        assert keys <= set(row)
        s = complex(row["eigenvalue_re"], row["eigenvalue_im"])
        assert row["frequency_hz"] == pytest.approx(abs(s) / (2 * np.pi), rel=1e-12)
        assert row["damping_ratio"] == pytest.approx(-s.real / abs(s), rel=1e-9)
        assert row["frequency_hz"] == pytest.approx(undamped["frequency_hz"], rel=1e-4)
    assert 0 < report["commutator"] < 2
    # without legs.stiffness: no damped modes, the commutator (independent of k) still there
    report_b = _evaluate_json(sspm, "case_b")
    assert report_b["damped_modes"] is None
    report_b_k = _evaluate_json(sspm, "case_b", "--set", "legs.stiffness=1e7")
    assert report_b["commutator"] == pytest.approx(report_b_k["commutator"], rel=1e-12)
    assert "Damped modes" in sspm("evaluate", "case_a").stdout
    assert "Damped modes" not in sspm("evaluate", "case_b").stdout


def test_simulate_cli_compare_writes_files_and_shows_smaller_cross_talk(sspm, tmp_path):
    out = tmp_path / "sim"
    result, report = sspm("simulate", "case_b", "--set", "legs.stiffness=2e6", "--compare", "case_b",
                              "--compare-set", "legs.stiffness=2e6", "--compare-set", "geometry.alpha=0.105",
                              "--compare-set", "geometry.beta=0.105", "--out", str(out), "--json", check_json=True)
    assert {p.name for p in out.iterdir()} == {"simulate.png", "response.csv", "simulate.json"}
    assert (out / "simulate.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads((out / "simulate.json").read_text())["cross_talk"] == report["cross_talk"]
    first, optimised = report["designs"]
    assert optimised["theta_deg"] < first["theta_deg"]
    assert optimised["cross_talk"] < 1e-2 * first["cross_talk"]
    data = np.genfromtxt(out / "response.csv", delimiter=",", skip_header=1)
    assert data.shape == (report["samples"], 1 + 12)
    assert np.abs(data[:, 1 + 2]).max() == pytest.approx(first["cross_talk"], rel=1e-9)


def test_simulate_cli_default_folder(sspm, tmp_path):
    result = sspm("simulate", "case_a", "--mode", "yaw", "--duration", "0.2", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "sspm-out" / "case_a" / "simulate" / "simulate.png").exists()
    assert "cross-talk" in result.stdout


@pytest.mark.parametrize("args, message", [
    (("case_b",), "legs.stiffness"),
    (("case_a", "--mode", "7"), "--mode"),
    (("case_a", "--mode", "roll"), "--mode"),
    (("case_a", "--duration", "-1"), "--duration"),
    (("case_a", "--duration", "1e6"), "--duration"),
    (("case_a", "--compare-set", "geometry.h=0"), "--compare"),
    (("case_a", "--compare", "case_b"), "legs.stiffness"),
])
def test_simulate_cli_bad_input(sspm, tmp_path, args, message):
    assert_bad_input(sspm("simulate", *args, "--out", str(tmp_path / "out")), message, tmp_path / "out")


def test_simulate_compare_of_the_same_name_is_labelled_and_the_hint_names_compare_set():
    import io

    from rich.console import Console

    from sspm_cli.cli.options import error_line
    from sspm_cli.config.load import ConfigError, load_config
    from sspm_cli.render.fit import print_tables
    from sspm_cli.render.tables import simulate_table
    from sspm_cli.studies.simulate import simulate_configs

    configs = [load_config("case_a", []), load_config("case_a", ["geometry.alpha=0"])]
    report = simulate_configs(configs, 1, None)[0]
    buffer = io.StringIO()
    print_tables(Console(file=buffer, width=120, color_system=None), [simulate_table(report)])
    assert "Case A (compare)" in buffer.getvalue()
    # the study names the input to give; the command line spells it as the option of that design
    with pytest.raises(ConfigError, match="pass the override legs.stiffness=") as caught:
        simulate_configs([configs[0], load_config("case_b", [])], 1, None)
    assert "pass --compare-set legs.stiffness=" in error_line(caught.value)
    with pytest.raises(ConfigError, match="pass the override legs.stiffness=") as caught:
        simulate_configs([load_config("case_b", [])], 1, None)
    assert "pass --set legs.stiffness=" in error_line(caught.value)


def test_simulate_allows_several_decay_times():
    from sspm_cli.config.load import load_config
    from sspm_cli.studies.simulate import simulate_configs

    # 80 s: beyond the old 40001-sample cap, the decay time of a 2.5e-4 damping ratio at 7.9 Hz
    report, times, responses = simulate_configs([load_config("case_a", [])], 1, 80.0)
    assert report["duration_s"] == pytest.approx(80.0) and report["samples"] > 40001
    q = responses[0].q[0, :, 1]
    assert abs(q[-200:]).max() < abs(q[:200]).max()  # it decays


def test_near_singular_designs_get_a_warning_and_the_bundled_ones_do_not():
    from sspm_cli.config.load import load_config
    from sspm_cli.reports.evaluate import NEAR_SINGULAR_SPREAD, evaluate_report, near_singular_warning

    near = evaluate_report(load_config("case_a", ["geometry.r_a=1.2", "geometry.alpha=0", "geometry.beta=1.0471"]))
    text = near_singular_warning(near)
    lambdas = np.array([m["lambda"] for m in near["modes"]])
    assert np.sqrt(lambdas.max() / lambdas.min()) > NEAR_SINGULAR_SPREAD  # the criterion, from the modes
    assert text is not None and "close to a singular design" in text and "overdamped" in text
    assert any(row["damping_ratio"] > 1 for row in near["damped_modes"])
    for name in ("case_a", "case_b", "simona"):
        assert near_singular_warning(evaluate_report(load_config(name, ["legs.stiffness=2e6"]))) is None
