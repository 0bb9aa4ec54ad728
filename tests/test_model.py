"""The model against independent computations: explicit strut sums, the paper's closed form, a
generic eigensolver, invariances and the structure of the matrices."""

import numpy as np
import pytest
import scipy.linalg

from helpers import config_design, random_designs
from sspm_cli.model.closed_form import closed_form
from sspm_cli.model.design import make_design
from sspm_cli.model.geometry import joint_points, strut_vectors
from sspm_cli.model.joints import joint_rate_rows
from sspm_cli.model.matrices import leg_jacobian, mass_matrix
from sspm_cli.model.evaluate import evaluate, theta_for_weights


def explicit_sums(design, order=None):
    """J^T J and the five parts summed over every strut in turn (no symmetry used)."""
    a, b = joint_points(design)
    if order is not None:
        a, b = a[:, order], b[:, order]
    n, length = strut_vectors(a, b)
    J = leg_jacobian(a, n)
    rows = joint_rate_rows(a, n, length)  # (N, 2p, 5, 6)
    K = np.zeros((design.size, 6, 6))
    C = np.zeros((design.size, 5, 6, 6))
    for s in range(a.shape[1]):
        K += J[:, s, :, None] * J[:, s, None, :]
        C += rows[:, s, :, :, None] * rows[:, s, :, None, :]
    return K, C


def generic_theta(K, M, B):
    """theta from scipy's generic symmetric-definite eigensolver, stiffness-normalised modes."""
    lam, V = scipy.linalg.eigh(K, M)  # V^T M V = I
    U = V / np.sqrt(lam)
    D = np.linalg.solve(U.T @ M @ U, U.T @ B @ U)
    off = np.abs(D).sum() - np.abs(np.diag(D)).sum()
    return np.degrees(np.arctan(off / np.trace(D)))


@pytest.mark.parametrize("p", [3, 4, 5, 8])
def test_symmetry_reduced_sums_equal_explicit_sums(rng, p):
    design = random_designs(rng, 20, p=p)
    e = evaluate(design)
    K, C = explicit_sums(design)
    scale_K = np.abs(K).max(axis=(-2, -1), keepdims=True)
    scale_C = np.abs(C).max(axis=(-2, -1), keepdims=True)
    assert np.all(np.abs(e.K_unit.dense() - K) <= 1e-12 * scale_K)
    assert np.all(np.abs(e.parts.dense() - C) <= 1e-12 * scale_C)


@pytest.mark.parametrize("p", [3, 4, 5])
def test_closed_form_equals_numerical_sum(rng, p):
    design = random_designs(rng, 200, p=p)
    e = evaluate(design)
    cf = closed_form(design)

    def rel(x, y):
        return np.max(np.abs(x - y) / np.maximum(np.abs(y), 1e-300 + np.abs(y).max()))

    assert rel(e.B.t, cf.B_tx) < 1e-9
    assert rel(e.B.tz, cf.B_tz) < 1e-9
    assert rel(e.B.r, cf.B_txx) < 1e-9
    assert rel(e.B.rz, cf.B_tzz) < 1e-9
    # the paper's frame is z-down (a reflection of ours), which flips the sign of the coupling entry
    assert rel(e.B.c, -cf.rho_tz) < 1e-9
    assert rel(e.eigenvalues, cf.eigenvalues) < 1e-9
    assert rel(e.D.diagonal, cf.diagonal) < 1e-9
    assert rel(np.abs(e.D.coupling), np.abs(cf.coupling)) < 1e-9
    np.testing.assert_allclose(e.theta, cf.theta, rtol=1e-9)
    # modal matrices agree column by column up to sign, once the paper's z-down frame (a reflection:
    # translations z -> -z, rotations as pseudo-vectors rx, ry -> -rx, -ry) is mapped onto ours
    frame = np.array([1.0, 1.0, -1.0, -1.0, -1.0, 1.0])[:, None]
    U, V = e.basis.U, frame * cf.U
    sign = np.sign(np.sum(U * V, axis=-2, keepdims=True))
    assert rel(U, V * sign) < 1e-9


def test_modes_diagonalise_mass_and_stiffness(rng):
    design = random_designs(rng, 50)
    e = evaluate(design)
    U, K, M = e.basis.U, e.K_unit.dense(), mass_matrix(design)
    UKU = np.einsum("nai,nab,nbj->nij", U, K, U)
    UMU = np.einsum("nai,nab,nbj->nij", U, M, U)
    np.testing.assert_allclose(UKU, np.broadcast_to(np.eye(6), UKU.shape), atol=1e-12)   # eq. (14)
    Md = np.einsum("ni,ij->nij", 1 / e.eigenvalues, np.eye(6))
    assert np.all(np.abs(UMU - Md) <= 1e-12 * np.abs(Md).max(axis=(-2, -1), keepdims=True))
    # K u = lambda M u, column by column
    KU = np.einsum("nab,nbj->naj", K, U)
    assert np.all(np.abs(KU - np.einsum("nab,nbj,nj->naj", M, U, e.eigenvalues))
                  <= 1e-12 * np.abs(KU).max(axis=(-2, -1), keepdims=True))


def test_dense_D_matches_definition(rng):
    design = random_designs(rng, 30)
    e = evaluate(design)
    U, B = e.basis.U, e.B.dense()
    Md = np.einsum("nai,nab,nbj->nij", U, mass_matrix(design), U)
    D = np.linalg.solve(Md, np.einsum("nai,nab,nbj->nij", U, B, U))  # eq. (15)
    np.testing.assert_allclose(e.D.dense(), D, rtol=1e-9, atol=1e-12 * np.abs(D).max())


def test_generic_eigensolver_agrees_where_unambiguous(rng):
    design = random_designs(rng, 10)
    e = evaluate(design)
    M = mass_matrix(design)
    for i in range(design.size):
        expected = generic_theta(e.K_unit.dense()[i], M[i], e.B.dense()[i])
        assert np.degrees(e.theta[i]) == pytest.approx(expected, rel=1e-9)


def test_degenerate_simona_equals_slightly_perturbed_simona():
    """Ixx = Iyy: the symmetry-adapted basis gives the limit of the unambiguous neighbouring design."""
    simona = config_design("simona")
    theta = np.degrees(evaluate(simona).theta[0])
    nudged = config_design("simona", "payload.inertia=[2300.0023, 2300, 3800]")
    e = evaluate(nudged)
    generic = generic_theta(e.K_unit.dense()[0], mass_matrix(nudged)[0], e.B.dense()[0])
    assert theta == pytest.approx(generic, abs=1e-4)
    assert theta == pytest.approx(np.degrees(e.theta[0]), abs=1e-4)


def test_weight_scaling_leaves_theta_unchanged(rng):
    design = random_designs(rng, 40)
    scaled = design.with_values(weights=design.weights * rng.uniform(0.01, 100, (design.size, 1)))
    np.testing.assert_allclose(evaluate(scaled).theta, evaluate(design).theta, rtol=1e-12)


def test_theta_depends_on_alpha_plus_beta_only(rng):
    design = random_designs(rng, 40)
    s = design.alpha + design.beta
    split = rng.uniform(0, 1, design.size)
    moved = make_design(p=3, r_a=design.r_a, r_b=design.r_b, alpha=split * s, beta=(1 - split) * s,
                        h=design.h, mass=design.mass, Ixx=design.Ixx, Iyy=design.Iyy, Izz=design.Izz,
                        weights=design.weights, constraint="fixed_H", H=design.H)
    swapped = make_design(p=3, r_a=design.r_a, r_b=design.r_b, alpha=design.beta, beta=design.alpha,
                          h=design.h, mass=design.mass, Ixx=design.Ixx, Iyy=design.Iyy, Izz=design.Izz,
                          weights=design.weights, constraint="fixed_H", H=design.H)
    for other in (moved, swapped):
        e0, e1 = evaluate(design), evaluate(other)
        np.testing.assert_allclose(e1.theta, e0.theta, rtol=1e-11)
        np.testing.assert_allclose(e1.B.dense(), e0.B.dense(), rtol=1e-11, atol=1e-13)


@pytest.mark.parametrize("limb", ["UCU", "UPS", "SPU", "SPS"])
def test_theta_for_weight_rows_equals_one_evaluation_per_row(rng, limb):
    """theta_for_weights (the parts' modal damping combined per weight row) against evaluate of every
    design with every weight row as its own weights."""
    design = random_designs(rng, 6).with_values(limb=limb)
    weights = rng.uniform(0, 1, (7, 5))
    combined = theta_for_weights(evaluate(design), weights)
    direct = np.array([[evaluate(design.take([i]).with_values(weights=w[None]), parts=False).theta[0]
                        for w in weights] for i in range(design.size)])
    np.testing.assert_allclose(combined, direct, rtol=1e-12, atol=1e-15)


def test_relabelling_struts_changes_nothing(rng):
    design = random_designs(rng, 10, p=4)
    order = rng.permutation(design.struts)
    K0, C0 = explicit_sums(design)
    K1, C1 = explicit_sums(design, order)
    np.testing.assert_allclose(K1, K0, atol=1e-12)
    np.testing.assert_allclose(C1, C0, atol=1e-12)


def test_proportional_damping_gives_zero_theta(rng):
    """B = a M + b K is classical damping: D is diagonal (here with Ixx != Iyy, densely)."""
    design = random_designs(rng, 20)
    e = evaluate(design)
    U, K, M = e.basis.U, e.K_unit.dense(), mass_matrix(design)
    a, b = rng.uniform(0.1, 2, (2, design.size, 1, 1))
    B = a * M + b * K * 1e3
    D = np.einsum("ni,nai,nab,nbj->nij", e.eigenvalues, U, B, U)
    off = np.abs(D).sum(axis=(-2, -1)) - np.abs(np.diagonal(D, axis1=-2, axis2=-1)).sum(axis=-1)
    assert np.all(off <= 1e-12 * np.abs(D).sum(axis=(-2, -1)))


def test_proportional_damping_through_the_pipeline(rng):
    """With Ixx = Iyy, a M + b K has the symmetric form and the model's own D path gives theta = 0."""
    from sspm_cli.model.matrices import SymmetricTaskMatrix
    from sspm_cli.model.modal import coupling_angle, modal_damping
    design = random_designs(rng, 20)
    design = design.with_values(Iyy=design.Ixx)
    e = evaluate(design)
    K = e.K_unit
    a, b = rng.uniform(0.1, 2, (2, design.size))
    B = SymmetricTaskMatrix(t=a * design.mass + b * K.t, tz=a * design.mass + b * K.tz,
                            r=a * design.Ixx + b * K.r, rz=a * design.Izz + b * K.rz, c=b * K.c)
    assert np.all(np.degrees(coupling_angle(modal_damping(e.basis, B))) < 1e-9)


def test_matrices_are_symmetric_positive_semidefinite(rng):
    design = random_designs(rng, 50)
    e = evaluate(design)
    for matrix in (e.K_unit.dense(), e.B.dense(), e.parts.dense()):
        np.testing.assert_array_equal(matrix, np.swapaxes(matrix, -1, -2))
        eig = np.linalg.eigvalsh(matrix)
        assert np.all(eig >= -1e-12 * np.abs(eig).max(axis=-1, keepdims=True))


def test_delta_and_theta_are_related(rng):
    """With a positive diagonal, tan(theta) = delta / (1 - delta) (docs/model.md, "Modal analysis and the index")."""
    e = evaluate(random_designs(rng, 50))
    np.testing.assert_allclose(np.tan(e.theta), e.delta / (1 - e.delta), rtol=1e-12)


def test_mass_normalisation_gives_symmetric_D_with_the_same_diagonal(rng):
    design = random_designs(rng, 20)
    stiff, mass = evaluate(design), evaluate(design, normalization="mass")
    D = mass.D.dense()
    np.testing.assert_allclose(D, np.swapaxes(D, -1, -2), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(mass.D.diagonal, stiff.D.diagonal, rtol=1e-12)
    assert not np.allclose(mass.theta, stiff.theta)


def test_impossible_geometry_is_masked_not_faked():
    design = config_design("case_a")
    too_short = make_design(p=3, r_a=design.r_a, r_b=design.r_b, alpha=0, beta=0, h=design.h,
                            mass=design.mass, Ixx=design.Ixx, Iyy=design.Iyy, Izz=design.Izz,
                            weights=design.weights, constraint="fixed_L", L=[0.1, 1.83])
    e = evaluate(too_short)
    assert not e.valid[0] and np.isnan(e.theta[0])
    assert e.valid[1] and np.isfinite(e.theta[1])
    vertical = make_design(p=3, r_a=1.0, r_b=1.0, alpha=np.pi / 6, beta=np.pi / 6, h=0.0, mass=100,
                           Ixx=10, Iyy=10, Izz=15, weights=[1] * 5, constraint="fixed_H", H=1.0)
    assert not evaluate(vertical).valid[0]


def test_the_limb_table_gives_the_config_values_the_ties_and_the_pose_rows():
    """One Limb record per type: the config's allowed values, the ties and the pose model's rows come from it."""
    import typing

    from sspm_cli.config.schema import Config
    from sspm_cli.model.limbs import JOINT_MOTIONS, LIMB_TYPES, LIMBS
    from sspm_cli.model.pose import MOTION_ROWS

    assert typing.get_args(Config.model_fields["limb"].annotation) == LIMB_TYPES == ("UCU", "UPS", "SPU", "SPS")
    assert tuple(MOTION_ROWS) == JOINT_MOTIONS
    assert {name: limb.ties for name, limb in LIMBS.items()} == {
        "UCU": [], "UPS": [(2, 3, 4)], "SPU": [(0, 1, 4)], "SPS": [(0, 1), (2, 3)]}
    assert [name for name, limb in LIMBS.items() if limb.series] == ["SPS"] and LIMBS["SPS"].series == (4,)
    for limb in LIMBS.values():
        assert all(motion in JOINT_MOTIONS and 0 <= index < 5 for index, motion in limb.dissipation)
        assert len(limb.tied_index) == 5 and {i for i in limb.tied_index if i is not None} == set(
            range(len(limb.free_weights)))
