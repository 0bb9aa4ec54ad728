"""The model at a moved pose against independent computations.

- ``J(pose)`` and ``B(pose)`` (:mod:`sspm_cli.model.pose`) against central differences of the explicit
  inverse kinematics (:mod:`sspm_cli.model.kinematics`: strut lengths, joint angles and the strut
  bodies' orientations, all from the geometry) along the six twist directions at random moved poses,
  for every limb type; spherical joints from the relative rotations (the SPS strut spin eliminated
  from the quadratic form in closed form).
- The generic eigensolver path (:mod:`sspm_cli.model.pose_coupling`) at the neutral pose against the
  symmetric path (:func:`sspm_cli.model.evaluate.evaluate`), including SIMONA's degenerate modes.
- Invariances: the order and signs of the modes, the C_p rotation and the xz mirror of the machine.
"""

from __future__ import annotations

import numpy as np
import pytest

from helpers import config_design, random_designs
from sspm_cli.model.evaluate import evaluate
from sspm_cli.model.kinematics import (decompose_zyx, joint_angles, joint_rotations, neutral_frames,
                                       rotation_matrix, strut_lengths, strut_vectors_at)
from sspm_cli.model.limbs import FREE_WEIGHTS, LIMB_TYPES, effective_weights
from sspm_cli.model.pose import pose_rows
from sspm_cli.model.pose_coupling import pose_coupling, pose_modes, workspace_coupling
from sspm_cli.model.specs import workspace_samples
from sspm_cli.model.workspace import motion_limits
from test_finite_differences import random_design

STEP = 1e-6
TOL = 1e-8
CASES = [(3, 0), (4, 1), (5, 0)]


def limb_design(limb, p, seed):
    design = random_design(p, seed)
    rng = np.random.default_rng(seed + 17 * p)
    free = rng.uniform(0.2, 3.0, (design.size, len(FREE_WEIGHTS[limb])))
    return design.with_values(weights=effective_weights(limb, free), limb=limb)


def random_poses(size, seed, scale=1.0):
    """One moved pose per design (N, 6): translations ~0.1 m, rotations ~0.15 rad."""
    rng = np.random.default_rng(seed + 99)
    return np.concatenate([0.1 * rng.normal(size=(size, 3)), 0.15 * rng.normal(size=(size, 3))], -1) * scale


def twist_path(pose, step=STEP):
    """Poses (2, 6, N) at +-step along each twist e_k from ``pose`` (N, 6): ``c + t v``,
    ``Rot(t omega) R`` (omega in the base frame)."""
    c0, R0 = pose[:, :3], rotation_matrix(pose[:, 3:])
    t = np.array([step, -step])[:, None, None] * np.eye(6)[None]     # (2, 6, 6)
    c = c0 + t[:, :, None, :3]                                         # (2, 6, N, 3)
    R = rotation_matrix(t[:, :, None, 3:]) @ R0                        # (2, 6, N, 3, 3)
    return c, R


def fd_rows(func, design, pose, step=STEP):
    """d func / d twist at ``pose``, the twist axis last: (N, 2p, ..., 6)."""
    out = func(design, *twist_path(pose, step))
    return np.moveaxis((out[0] - out[1]) / (2 * step), 0, -1)


def fd_angular_velocity(rotations, design, pose, step=STEP):
    """Rows (N, 2p, 3, 6) of the base-frame angular velocity of the rotation matrices ``rotations``."""
    c, R = twist_path(pose, step)
    Q = rotations(design, c, R)                                        # (2, 6, N, 2p, 3, 3)
    Q0 = rotations(design, pose[:, :3], rotation_matrix(pose[:, 3:]))  # (N, 2p, 3, 3)
    W = (Q[0] - Q[1]) / (2 * step) @ np.swapaxes(Q0, -1, -2)          # (6, N, 2p, 3, 3): skew(omega)
    omega = np.stack([W[..., 2, 1], W[..., 0, 2], W[..., 1, 0]], axis=-1)
    return np.moveaxis(omega, 0, -1)


def lower_strut(design, c, R):
    """The lower strut body in the base frame: ``E Rot(x, q1) Rot(y, q2) E^T``."""
    _, E = neutral_frames(design)
    Rs_E = joint_rotations(design, c, R)[1]
    return E @ Rs_E @ np.swapaxes(E, -1, -2)


def spinning_strut(design, c, R):
    """The strut of an SPU limb, turning with the upper U: ``E Rs_E Rot(z, q5) E^T``."""
    _, E = neutral_frames(design)
    _, Rs_E, Rrel_E, _, _ = joint_rotations(design, c, R)
    q5 = decompose_zyx(Rrel_E)[0]
    cos, sin, zero, one = np.cos(q5), np.sin(q5), np.zeros_like(q5), np.ones_like(q5)
    Rz = np.stack([np.stack([cos, -sin, zero], -1), np.stack([sin, cos, zero], -1),
                   np.stack([zero, zero, one], -1)], -2)
    return E @ Rs_E @ Rz @ np.swapaxes(E, -1, -2)


def gram(rows, weights=None):
    """sum over struts (axis 1) of rows^T rows: rows (N, 2p, k, 6) -> (N, 6, 6)."""
    out = np.einsum("nski,nskj->nij", rows, rows)
    return out if weights is None else weights[:, None, None] * out


def platform_rows(shape):
    """Rows of omega: [0, I], (..., 3, 6)."""
    return np.broadcast_to(np.concatenate([np.zeros((3, 3)), np.eye(3)], -1), shape + (3, 6))


def independent_B(design, pose):
    """B at the pose from differences of the inverse kinematics, by limb type (module docstring)."""
    w = design.weights
    q = fd_rows(joint_angles, design, pose)                            # (N, 2p, 5, 6)
    if design.limb == "UCU":
        return sum(gram(q[:, :, j:j + 1], w[:, j]) for j in range(5))
    lower = fd_angular_velocity(lower_strut, design, pose)            # (N, 2p, 3, 6)
    omega = platform_rows(lower.shape[:2])
    if design.limb == "UPS":
        return gram(q[:, :, 0:1], w[:, 0]) + gram(q[:, :, 1:2], w[:, 1]) + gram(omega - lower, w[:, 2])
    if design.limb == "SPU":
        strut = fd_angular_velocity(spinning_strut, design, pose)
        return gram(strut, w[:, 0]) + gram(q[:, :, 2:3], w[:, 2]) + gram(q[:, :, 3:4], w[:, 3])
    # SPS: the strut turns with omega_1 + phi' n; minimise w_low |omega_strut|^2 + w_up |omega - omega_strut|^2
    # over phi' per strut: the Schur complement of the 7 x 7 form in (twist, phi')
    strut = strut_vectors_at(design, pose[:, :3], rotation_matrix(pose[:, 3:]))
    n = strut / np.linalg.norm(strut, axis=-1, keepdims=True)           # (N, 2p, 3)
    w_low, w_up = w[:, 0, None, None, None], w[:, 2, None, None, None]
    A = np.concatenate([lower, n[..., None]], -1)                      # omega_strut rows (N, 2p, 3, 7)
    Bm = np.concatenate([omega - lower, -n[..., None]], -1)            # omega_rel rows
    Q = w_low * np.swapaxes(A, -1, -2) @ A + w_up * np.swapaxes(Bm, -1, -2) @ Bm   # (N, 2p, 7, 7)
    schur = Q[..., :6, :6] - Q[..., :6, 6:] @ Q[..., 6:, :6] / Q[..., 6:, 6:]
    return np.sum(schur, axis=1)


def relative(actual, expected):
    return np.max(np.abs(actual - expected)) / max(1.0, np.max(np.abs(expected)))


# --- J(pose) and B(pose) against the inverse kinematics ----------------------------------------


@pytest.mark.parametrize("p, seed", CASES)
def test_leg_jacobian_at_moved_poses(p, seed):
    design = random_design(p, seed)
    pose = random_poses(design.size, seed)
    rows = pose_rows(design, pose)
    assert relative(rows.J, fd_rows(strut_lengths, design, pose)) < TOL
    assert relative(rows.K_unit, np.einsum("nsi,nsj->nij", rows.J, rows.J)) < 1e-14


@pytest.mark.parametrize("p, seed", CASES)
def test_ucu_joint_rates_at_moved_poses(p, seed):
    """Every UCU joint rate row, sign included: q3 on the platform side (r3 = R r1), q4 in the strut."""
    design = random_design(p, seed)
    pose = random_poses(design.size, seed)
    assert relative(pose_rows(design, pose).q, fd_rows(joint_angles, design, pose)) < TOL


@pytest.mark.parametrize("limb", LIMB_TYPES)
@pytest.mark.parametrize("p, seed", CASES)
def test_damping_at_moved_poses(limb, p, seed):
    design = limb_design(limb, p, seed)
    pose = random_poses(design.size, seed + 5)
    model = pose_rows(design, pose).B
    assert relative(model, independent_B(design, pose)) < TOL
    # away from neutral the limb's physics matters: the same weights as UCU give another B
    if limb != "UCU":
        ucu = pose_rows(design.with_values(limb="UCU"), pose).B
        assert relative(ucu, model) > 1e-4


def test_moved_pose_is_not_the_neutral_model():
    """A moved pose changes B beyond its neutral value (the test above is not a neutral-pose check)."""
    design = limb_design("UCU", 3, 0)
    neutral = pose_rows(design, np.zeros((design.size, 6))).B
    assert relative(pose_rows(design, random_poses(design.size, 0)).B, neutral) > 1e-3


# --- the generic path at the neutral pose -------------------------------------------------------


@pytest.mark.parametrize("limb", LIMB_TYPES)
def test_neutral_pose_equals_the_symmetric_path(limb, rng):
    design = random_designs(rng, 40, p=3)
    free = rng.uniform(0.1, 2.0, (design.size, len(FREE_WEIGHTS[limb])))
    design = design.with_values(weights=effective_weights(limb, free), limb=limb)
    e = evaluate(design)
    at = pose_coupling(design, np.zeros(6))
    assert at.theta.shape == (1, design.size)
    assert np.all(at.valid[0] == e.valid)
    np.testing.assert_allclose(at.theta[0], e.theta, rtol=0, atol=1e-9)
    np.testing.assert_allclose(at.delta[0], e.delta, rtol=0, atol=1e-9)
    np.testing.assert_allclose(at.eigenvalues[0], np.sort(e.eigenvalues, axis=-1), rtol=1e-10)
    modes = pose_modes(design, np.zeros(6))
    np.testing.assert_allclose(modes.B[0], e.B.dense(), atol=1e-12)


@pytest.mark.parametrize("name", ["simona", "case_a", "case_b"])
def test_bundled_cases_at_neutral(name):
    """SIMONA's double eigenvalues: the theta-minimising basis inside each cluster gives the
    symmetry-adapted basis's 18.22 deg, also for the machine at a C_p-symmetric pose (heave)."""
    design = config_design(name)
    at = pose_coupling(design, np.array([[0.0] * 6, [0.0, 0.0, 0.02, 0.0, 0.0, 0.0]]))
    assert abs(at.theta[0, 0] - evaluate(design).theta[0]) < 1e-9
    assert abs(at.theta[1, 0] - evaluate(design).theta[0]) > 1e-6  # heave does change theta


# --- invariances -------------------------------------------------------------------------------


def test_modes_are_normalised_and_D_is_their_damping():
    design = limb_design("SPS", 4, 1)
    modes = pose_modes(design, random_poses(design.size, 3))
    U = modes.U[0]
    UKU = np.swapaxes(U, -1, -2) @ modes.K_unit[0] @ U
    UMU = np.swapaxes(U, -1, -2) @ modes.M[0] @ U
    np.testing.assert_allclose(UKU, np.broadcast_to(np.eye(6), UKU.shape), atol=1e-10)
    np.testing.assert_allclose(UMU, np.eye(6) / modes.eigenvalues[0][..., None, :], rtol=0,
                               atol=1e-10 * np.max(1 / modes.eigenvalues))
    D = np.diag(1 / np.diagonal(UMU, axis1=-2, axis2=-1)[0]) @ U[0].T @ modes.B[0, 0] @ U[0]
    np.testing.assert_allclose(D, modes.D[0, 0], atol=1e-10 * np.max(np.abs(D)))


def theta_of(D):
    off = np.sum(np.abs(D)) - np.sum(np.abs(np.diag(D)))
    return np.arctan2(off, np.trace(D))


def test_theta_does_not_depend_on_mode_order_or_signs(rng):
    design = limb_design("UPS", 3, 0)
    modes = pose_modes(design, random_poses(design.size, 7))
    for k in range(design.size):
        U, B, M = modes.U[0, k], modes.B[0, k], modes.M[0, k]
        for _ in range(3):
            order, signs = rng.permutation(6), rng.choice([-1.0, 1.0], 6)
            V = U[:, order] * signs
            D = np.diag(1 / np.diag(V.T @ M @ V)) @ V.T @ B @ V
            assert abs(theta_of(D) - modes.theta[0, k]) < 1e-12


def rotate_pose(pose, angle):
    """The pose seen after turning the whole machine by ``angle`` about z: c -> Q c, r -> Q r."""
    Q = rotation_matrix(np.array([0.0, 0.0, angle]))
    return np.concatenate([pose[..., :3] @ Q.T, pose[..., 3:] @ Q.T], -1)


@pytest.mark.parametrize("limb", LIMB_TYPES)
@pytest.mark.parametrize("p", [3, 4])
def test_cp_rotation_and_mirror_of_the_machine(limb, p, rng):
    """Turning the machine by 2 pi / p maps it onto itself (with Ixx = Iyy, so the payload too), and so
    does the xz mirror (any diagonal inertia): theta at the correspondingly moved pose is unchanged."""
    design = limb_design(limb, p, 1)
    design = design.with_values(Iyy=design.Ixx)
    pose = random_poses(design.size, 11)[None]                         # (1, N, 6)
    theta = pose_coupling(design, pose).theta
    assert np.all(np.isfinite(theta))
    turned = pose_coupling(design, rotate_pose(pose, 2 * np.pi / p)).theta
    np.testing.assert_allclose(turned, theta, rtol=0, atol=1e-10)
    off_symmetry = pose_coupling(design, rotate_pose(pose, np.pi / p / 3)).theta
    assert np.max(np.abs(off_symmetry - theta)) > 1e-6
    mirrored = pose * np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
    free = random_design(p, 1).with_values(weights=design.weights, limb=limb)  # Ixx != Iyy
    np.testing.assert_allclose(pose_coupling(free, mirrored).theta, pose_coupling(free, pose).theta,
                               rtol=0, atol=1e-10)


# --- over the workspace -------------------------------------------------------------------------


def test_workspace_coupling_is_the_largest_over_the_samples():
    design = config_design("case_a", "damping.weights=[0.3, 1.7, 0.9, 2.1, 0.6]")
    limits = motion_limits(design, 0.3, 0.6)
    samples = workspace_samples(design, limits)
    result = workspace_coupling(design, limits, samples)
    theta = np.degrees(pose_coupling(design, samples.pose).theta[:, 0])
    assert result.max_deg[0] == pytest.approx(np.max(theta), abs=1e-12)
    at_argmax = pose_coupling(design, result.argmax_pose).theta[0, 0]
    assert np.degrees(at_argmax) == pytest.approx(result.max_deg[0], abs=1e-9)
    weights = samples.weight[:, 0]
    assert result.mean_deg[0] == pytest.approx(np.sum(weights * theta) / np.sum(weights), rel=1e-12)
    assert np.min(theta) < result.mean_deg[0] < result.max_deg[0]
    assert result.max_deg[0] > np.degrees(evaluate(design).theta[0])   # the neutral sample is one of them


def test_coupling_over_workspace_spec():
    """The step (e) spec is the largest theta over the specs' own samples, and fails above its bound."""
    from sspm_cli.config.load import load_config
    from sspm_cli.config.resolve import config_specs
    from sspm_cli.reports.specs import specs_report

    config = load_config("case_a", ["specs.coupling_over_workspace=50"])
    e = config_specs(config)
    result = workspace_coupling(config_design("case_a"), e.limits, e.samples)
    assert e.values["coupling_over_workspace"][0] == result.max_deg[0]
    entry = specs_report(config, e)["specs"]["coupling_over_workspace"]
    assert entry["ok"] is bool(result.max_deg[0] <= 50) and entry["unit"] == "deg"
    assert entry["mean"] == pytest.approx(result.mean_deg[0]) and entry["pose"] == list(result.argmax_pose[0])
    no_limits = config_specs(load_config("case_a", ["limits.stroke=null", "specs={}"]))
    assert np.isnan(no_limits.values["coupling_over_workspace"][0])


@pytest.mark.parametrize("name", ["simona", "case_b"])
def test_heave_is_the_machine_with_a_longer_H(name):
    """A pure heave z is the neutral pose of the machine with H + z: the generic path there (SIMONA:
    degenerate clusters, basis minimising theta) equals the symmetric path of that machine."""
    design = config_design(name)
    z = np.array([-0.05, 0.03, 0.08])
    pose = np.zeros((3, 6))
    pose[:, 2] = z
    H = design.H + z
    taller = design.with_values(H=H, L=np.sqrt(design.L**2 - design.H**2 + H**2), r_a=np.repeat(design.r_a, 3),
                                **{k: np.repeat(getattr(design, k), 3) for k in
                                   ("r_b", "alpha", "beta", "h", "mass", "Ixx", "Iyy", "Izz")},
                                weights=np.repeat(design.weights, 3, axis=0))
    np.testing.assert_allclose(pose_coupling(design, pose).theta[:, 0], evaluate(taller).theta, rtol=0, atol=1e-9)


def test_coupling_is_computed_only_when_asked():
    """The optimiser's batches skip the costliest quantity unless a spec requires it."""
    from sspm_cli.model.specs import evaluate_specs

    design = config_design("case_a")
    limits = motion_limits(design, 0.3, 0.6)
    assert np.isnan(evaluate_specs(design, limits).values["coupling_over_workspace"][0])
    required = evaluate_specs(design, limits, {"coupling_over_workspace": 30.0})
    assert required.values["coupling_over_workspace"][0] == workspace_coupling(design, limits).max_deg[0]
    assert not required.passed[0]
