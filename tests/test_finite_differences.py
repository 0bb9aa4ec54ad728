"""Independent checks of the model: finite differences of an explicit inverse kinematics.

:mod:`sspm_cli.model.kinematics` computes strut lengths and the passive joint angles at an arbitrary pose
from the geometry alone.  Central differences of it along the six twist directions at the neutral
pose must reproduce the leg Jacobian, ``J^T J``, the five damping parts and, for every limb type,
the damping matrix ``B`` of :func:`sspm_cli.model.evaluate.evaluate`.  The spherical joints are also modelled
directly (rotation vectors of the relative orientations, the SPS strut spin minimised numerically),
so the weight ties of :mod:`sspm_cli.model.limbs` are checked against the physics, not restated.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize_scalar
from scipy.spatial.transform import Rotation

from sspm_cli.model.design import make_design
from sspm_cli.model.geometry import joint_points, strut_vectors
from sspm_cli.model.joints import joint_rate_rows
from sspm_cli.model.kinematics import (axis_rotations, decompose_zyx, joint_angles, joint_deflections, joint_rotations,
                                       neutral_frames, rotation_matrix, strut_lengths)
from sspm_cli.model.limbs import FREE_WEIGHTS, LIMB_TYPES, effective_weights
from sspm_cli.model.matrices import damping_parts, stiffness_unit, strut_jacobian
from sspm_cli.model.evaluate import evaluate

STEP = 1e-6
#: Central differences with a 1e-6 step: truncation ~ h^2 ~ 1e-12, round-off ~ eps / h ~ 1e-10.
TOL = 1e-8

CASES = [(p, seed) for p in (3, 4, 5) for seed in (0, 1)]


def random_design(p, seed, size=4, weights=None):
    """A batch of random, well-conditioned designs (fixed_H) with random joint weights."""
    rng = np.random.default_rng(1000 * p + seed)
    gap_max = np.pi / p
    alpha = rng.uniform(-0.25, 0.4, size) * gap_max
    beta = rng.uniform(-0.25, 0.4, size) * gap_max  # gap pi/p - alpha - beta in [0.2, 1.5] pi/p
    if weights is None:
        weights = rng.uniform(0.2, 3.0, (size, 5))
    return make_design(p, r_a=rng.uniform(0.4, 1.6, size), r_b=rng.uniform(0.6, 2.2, size),
                       alpha=alpha, beta=beta, h=rng.uniform(-0.6, 0.6, size),
                       mass=rng.uniform(100, 2000, size), Ixx=rng.uniform(50, 500, size),
                       Iyy=rng.uniform(50, 500, size), Izz=rng.uniform(50, 500, size),
                       weights=weights, constraint="fixed_H", H=rng.uniform(0.5, 2.5, size))


def twist_poses(step=STEP):
    """Poses (2, 6, 1, ...) at +-step along each unit twist e_k; the 1 broadcasts over designs."""
    t = np.array([step, -step])[:, None, None] * np.eye(6)[None]  # (2, 6, 6)
    return t[..., None, :3], rotation_matrix(t[..., 3:])[..., None, :, :]


def fd_rows(func, design, step=STEP):
    """Central-difference rows: d func / d twist, the twist axis last: (N, 2p, ..., 6)."""
    c, R = twist_poses(step)
    out = func(design, c, R)  # (2, 6, N, 2p, ...)
    return np.moveaxis((out[0] - out[1]) / (2 * step), 0, -1)


def fd_along(func, design, twist, step=STEP):
    """Central difference of ``func`` along one twist (6,) per design (N, 6)."""
    twist = np.asarray(twist, dtype=float)
    t = np.array([step, -step]).reshape((2,) + (1,) * (twist.ndim - 1) + (1,)) * twist
    out = func(design, t[..., :3], rotation_matrix(t[..., 3:]))
    return (out[0] - out[1]) / (2 * step)


def gram(rows):
    """Sum over struts (axis 1) of g g^T for rows (N, 2p, ..., 6): (N, ..., 6, 6)."""
    return np.einsum("ns...i,ns...j->n...ij", rows, rows)


def rotvec(M):
    """Rotation vectors (..., 3) of rotation matrices (..., 3, 3) (scipy)."""
    shape = M.shape[:-2]
    return Rotation.from_matrix(M.reshape(-1, 3, 3)).as_rotvec().reshape(shape + (3,))


def scale(x):
    return max(1.0, float(np.max(np.abs(x))))


def assert_close(actual, expected, tol=TOL):
    err = np.max(np.abs(actual - expected)) / scale(expected)
    assert err < tol, f"relative error {err:.3g} >= {tol:g}"


# --- the kinematics itself ----------------------------------------------------------------------


def test_rotation_matrix_is_the_exponential_map():
    rng = np.random.default_rng(7)
    v = np.concatenate([rng.normal(size=(20, 3)), 1e-9 * rng.normal(size=(5, 3)), np.zeros((1, 3))])
    assert_close(rotation_matrix(v), Rotation.from_rotvec(v).as_matrix(), 1e-14)
    R = rotation_matrix(v)
    assert_close(np.swapaxes(R, -1, -2) @ R, np.broadcast_to(np.eye(3), R.shape), 1e-14)


@pytest.mark.parametrize("p, seed", CASES)
def test_neutral_pose(p, seed):
    design = random_design(p, seed)
    lengths = strut_lengths(design, np.zeros(3), np.eye(3))
    assert lengths.shape == (design.size, 2 * p)
    np.testing.assert_allclose(lengths, np.broadcast_to(design.L[:, None], lengths.shape), rtol=1e-14)
    angles = joint_angles(design, np.zeros(3), np.eye(3))
    assert angles.shape == (design.size, 2 * p, 5)
    np.testing.assert_array_less(np.abs(angles), 1e-14)
    np.testing.assert_array_less(np.abs(joint_deflections(design, np.zeros(3), np.eye(3))), 1e-7)


@pytest.mark.parametrize("p, seed", CASES)
def test_joint_angles_rebuild_the_pose(p, seed):
    """At a finite random pose the angles reproduce the strut direction and the platform rotation."""
    design = random_design(p, seed)
    rng = np.random.default_rng(seed + 50)
    M = 3
    c = 0.1 * rng.normal(size=(M, 1, 3))
    R = rotation_matrix(0.15 * rng.normal(size=(M, 1, 3)))
    q = joint_angles(design, c, R)
    assert q.shape == (M, design.size, 2 * p, 5)
    n0, E = neutral_frames(design)
    Rx1, _, _ = axis_rotations(q[..., 0])
    _, Ry2, _ = axis_rotations(q[..., 1])
    Rx3, _, _ = axis_rotations(q[..., 2])
    _, Ry4, _ = axis_rotations(q[..., 3])
    _, _, Rz5 = axis_rotations(q[..., 4])
    Et = np.swapaxes(E, -1, -2)
    # n = Rot(e1, q1) Rot(e2, q2) n0 (base frame), against the strut vector c + R a - b
    a, b = joint_points(design)
    n_pose = c[..., None, :] + np.einsum("...ij,...j->...i", R[..., None, :, :], a) - b
    n_pose /= np.linalg.norm(n_pose, axis=-1, keepdims=True)
    n_rebuilt = np.einsum("...ij,...j->...i", E @ Rx1 @ Ry2 @ Et, n0)
    assert_close(n_rebuilt, n_pose, 1e-13)
    # R = R_s E Rot(z, q5) Rot(y, q4) Rot(x, q3) E^T (q3 on the platform side)
    R_rebuilt = E @ Rx1 @ Ry2 @ Rz5 @ Ry4 @ Rx3 @ Et
    assert_close(R_rebuilt, np.broadcast_to(R[..., None, :, :], R_rebuilt.shape), 1e-13)
    # lower deflection: cos = n . n0 = cos q1 cos q2
    defl = joint_deflections(design, c, R)
    assert_close(np.cos(defl[..., 0]), np.cos(q[..., 0]) * np.cos(q[..., 1]), 1e-13)
    # upper deflection: angle between n and R n0
    Rn0 = np.einsum("...ij,...j->...i", R[..., None, :, :], n0)
    assert_close(np.cos(defl[..., 1]), np.sum(n_pose * Rn0, axis=-1), 1e-13)


def test_pose_broadcasting():
    design = random_design(4, 0, size=3)
    c = np.array([0.01, -0.02, 0.03])
    R = rotation_matrix(np.array([0.02, 0.01, -0.03]))
    one = strut_lengths(design, c, R)
    per_design = strut_lengths(design, np.tile(c, (3, 1)), np.tile(R, (3, 1, 1)))
    assert one.shape == per_design.shape == (3, 8)
    np.testing.assert_array_equal(one, per_design)
    many = strut_lengths(design, np.stack([c, 2 * c])[:, None], np.stack([R, R @ R])[:, None])
    assert many.shape == (2, 3, 8)
    np.testing.assert_array_equal(many[0], one)


# --- leg Jacobian and stiffness -------------------------------------------------------------------


@pytest.mark.parametrize("p, seed", CASES)
def test_strut_length_differences_give_the_leg_jacobian(p, seed):
    design = random_design(p, seed)
    rows = fd_rows(strut_lengths, design)  # (N, 2p, 6)
    assert_close(rows, strut_jacobian(design))
    assert_close(gram(rows), stiffness_unit(design).dense())


# --- damping parts and joint-rate rows ------------------------------------------------------------


@pytest.mark.parametrize("p, seed", CASES)
def test_joint_angle_differences_give_the_damping_parts(p, seed):
    design = random_design(p, seed)
    rows = fd_rows(joint_angles, design)  # (N, 2p, 5, 6)
    assert_close(gram(rows), damping_parts(design).dense())


@pytest.mark.parametrize("p, seed", CASES)
def test_joint_angle_differences_match_joint_rate_rows(p, seed):
    design = random_design(p, seed)
    rows = fd_rows(joint_angles, design)  # (N, 2p, 5, 6)
    a, b = joint_points(design)
    n, length = strut_vectors(a, b)
    model = joint_rate_rows(a, n, length)  # (N, 2p, 5, 6)
    err = np.minimum(np.max(np.abs(rows - model), axis=-1), np.max(np.abs(rows + model), axis=-1))
    assert np.max(err) / scale(model) < TOL


# --- limb types ---------------------------------------------------------------------------------


def limb_design(limb, p, seed):
    rng = np.random.default_rng(77 + 13 * p + seed)
    design = random_design(p, seed)
    free = rng.uniform(0.2, 3.0, (design.size, len(FREE_WEIGHTS[limb])))
    w = effective_weights(limb, free)
    return design.with_values(weights=w), free


@pytest.mark.parametrize("limb", LIMB_TYPES)
@pytest.mark.parametrize("p, seed", CASES)
def test_limb_damping_from_differences(limb, p, seed):
    design, _ = limb_design(limb, p, seed)
    parts = gram(fd_rows(joint_angles, design))  # (N, 5, 6, 6)
    B = np.einsum("nj,njab->nab", design.weights, parts)
    assert_close(B, evaluate(design).B.dense())


def relative_rotvec(design, c, R):
    """Rotation vector of the platform relative to the lower strut body (E frame), (..., 2p, 3)."""
    return rotvec(joint_rotations(design, c, R)[2])


def spinning_strut_rotvec(design, c, R):
    """Rotation vector (E frame) of a strut that spins with the platform (SPU): R_s Rot(e3, q5)."""
    _, Rs_E, Rrel_E, _, _ = joint_rotations(design, c, R)
    q5 = decompose_zyx(Rrel_E)[0]  # the spin of R_rel = Rot(z, q5) Rot(y, q4) Rot(x, q3)
    return rotvec(Rs_E @ axis_rotations(q5)[2])


@pytest.mark.parametrize("p, seed", CASES)
def test_ups_upper_spherical_joint(p, seed):
    """UPS: the upper S joint dissipates w_up |omega_rel|^2, omega_rel from the relative rotation."""
    design, free = limb_design("UPS", p, seed)
    w1, w2, w_up = free.T
    q_rows = fd_rows(joint_angles, design)
    s_rows = fd_rows(relative_rotvec, design)  # (N, 2p, 3, 6)
    B = (w1[:, None, None] * gram(q_rows[:, :, 0]) + w2[:, None, None] * gram(q_rows[:, :, 1])
         + w_up[:, None, None] * np.sum(gram(s_rows), axis=1))
    assert_close(B, evaluate(design).B.dense())


@pytest.mark.parametrize("p, seed", CASES)
def test_spu_lower_spherical_joint(p, seed):
    """SPU: the upper U blocks the relative spin, so the strut turns with R_s Rot(e3, q5); the lower S
    joint dissipates w_low |omega_strut|^2."""
    design, free = limb_design("SPU", p, seed)
    w_low, w3, w4 = free.T
    q_rows = fd_rows(joint_angles, design)
    s_rows = fd_rows(spinning_strut_rotvec, design)  # (N, 2p, 3, 6)
    B = (w_low[:, None, None] * np.sum(gram(s_rows), axis=1)
         + w3[:, None, None] * gram(q_rows[:, :, 2]) + w4[:, None, None] * gram(q_rows[:, :, 3]))
    assert_close(B, evaluate(design).B.dense())
    # the strut's angular velocity is w_s + (n.w) n: its spin component is n.w
    n0, _ = neutral_frames(design)
    spin = s_rows[..., 2, :]  # e3 component of the strut's angular velocity: n.w
    assert_close(spin, np.concatenate([np.zeros_like(n0), n0], axis=-1))


@pytest.mark.parametrize("w_pair", [(1.0, 1.0), (0.3, 2.5), (4.0, 0.7), (1.5, 0.0)])
@pytest.mark.parametrize("p, seed", CASES[::2])
def test_sps_series_spin(p, seed, w_pair):
    """SPS: the strut spins freely; its spin rate minimises the two S joints' dissipation.

    For a random twist, the dissipation of every strut is w_low |omega_strut|^2 + w_up |omega_rel|^2
    with the strut orientation R_s Rot(e3, phi), phi = t phi_dot, by finite differences; minimised
    over phi_dot per strut (minimize_scalar), the sum over struts must equal x^T B x of the model.
    """
    w_low, w_up = w_pair
    design = random_design(p, seed)
    design = design.with_values(weights=effective_weights("SPS", np.tile([w_low, w_up], (design.size, 1))))
    rng = np.random.default_rng(seed + 3)
    x = rng.normal(size=(design.size, 6))
    t = np.array([STEP, -STEP])[:, None, None] * x  # (2, N, 6)
    _, Rs_E, Rrel_E, _, _ = joint_rotations(design, t[..., :3], rotation_matrix(t[..., 3:]))
    signs = np.array([STEP, -STEP])

    def dissipation(k, s, phi_dot):
        rz = axis_rotations(signs * phi_dot)[2]  # (2, 3, 3)
        strut = rotvec(Rs_E[:, k, s] @ rz)
        upper = rotvec(np.swapaxes(rz, -1, -2) @ Rrel_E[:, k, s])
        omega_strut = (strut[0] - strut[1]) / (2 * STEP)
        omega_rel = (upper[0] - upper[1]) / (2 * STEP)
        return w_low * omega_strut @ omega_strut + w_up * omega_rel @ omega_rel

    B = evaluate(design).B.dense()
    for k in range(design.size):
        total = 0.0
        for s in range(2 * p):
            res = minimize_scalar(lambda phi_dot: dissipation(k, s, phi_dot), bracket=(-1.0, 1.0),
                                  options={"xtol": 1e-12})
            total += res.fun
        expected = x[k] @ B[k] @ x[k]
        assert abs(total - expected) < TOL * max(1.0, abs(expected)), (total, expected)


def test_joint_points_kept_on_a_design_are_its_own_and_read_only(rng):
    """joint_points is computed once per design object: a sub-batch or a changed copy gets its own
    (from the eq. 18 pattern, checked here against the azimuths directly), and the kept arrays cannot be
    written through."""
    from helpers import random_designs
    from sspm_cli.model.geometry import joint_azimuths, joint_points

    design = random_designs(rng, 5)
    a, b = joint_points(design)
    assert joint_points(design)[0] is a and not a.flags.writeable and not b.flags.writeable
    sub = design.take(np.array([3, 1]))
    np.testing.assert_array_equal(joint_points(sub)[0], a[[3, 1]])
    moved = design.with_values(alpha=design.alpha + 0.01)
    upper, _ = joint_azimuths(design.p, moved.alpha, moved.beta)
    np.testing.assert_allclose(joint_points(moved)[0][..., 0], moved.r_a[:, None] * np.cos(upper), rtol=0, atol=1e-15)
    assert not np.allclose(joint_points(moved)[0], a)
