"""Cross-check with an independent multibody engine (exudyn): optional, ``pip install .[engine]``.

The UCU mechanism is built from rigid bodies and exact joints: per strut a lower body (cylinder)
joined to the ground by a universal joint (axes ``r1`` on the base, ``r2`` on the strut), an upper
body (piston) joined to the lower one by a cylindrical joint about the strut axis ``n`` and to the
platform by a universal joint (axes ``r3 = r1`` on the platform, ``r4 = r2``); a rotational damper on
each of the five passive joint axes (weights ``w1..w5``); an axial spring of stiffness ``k`` and
zero damping between the two joint centres; legs of zero mass.  exudyn linearises the equations of
motion at the neutral pose (``ComputeLinearizedSystem``: mass matrix, and the Jacobians of the
forces with respect to coordinates and velocities, plus the constraint Jacobian).  The legs have no
mass and the mechanism no internal mobility, so every leg coordinate is fixed by the platform
twist through the constraints: projecting onto that null space (``q = N t``, ``N`` from the
constraint Jacobian) is the static condensation of the massless legs and gives the 6 x 6 ``M``,
``K`` and ``B_t`` in platform twist coordinates (Tait-Bryan angle rates equal the angular velocity
at the neutral pose).  exudyn's own complex eigenvalue solver (its null-space projection, its state
matrix) gives the damped eigenvalues.  docs/model.md ("Reproduction"): ``B_t`` and ``K`` agree to about 1e-15, the damped
eigenvalues to about 1e-8.

At a moved pose (:func:`build_ucu_at_pose`) the mechanism is assembled at that configuration with each
joint axis where the inverse kinematics puts it, and the linearisation reproduces the model at a moved
pose (docs/model.md): ``M(pose)``, ``K(pose)`` and ``B(pose)`` to about 1e-10.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from helpers import config_design
from sspm_cli.model.dynamics import damped_modes, dense_matrices
from sspm_cli.model.geometry import joint_points, strut_vectors
from sspm_cli.model.joints import u_joint_axes
from sspm_cli.model.evaluate import evaluate

exudyn = pytest.importorskip("exudyn")
from exudyn.utilities import RigidBodyInertia  # noqa: E402

pytestmark = pytest.mark.engine

K_LEG = 2.0e6


def build_ucu(design, leg_stiffness):
    """The exudyn model of member 0 of ``design``; returns the system and the platform node."""
    a, b = joint_points(design)
    a, b = a[0], b[0]
    n, length = strut_vectors(a, b)
    r1, r2 = u_joint_axes(n)
    w1, w2, w3, w4, w5 = design.weights[0]
    mbs = exudyn.SystemContainer().AddSystem()
    ground = mbs.CreateGround()
    rxyz = exudyn.NodeType.RotationRxyz  # six coordinates per body, no Euler-parameter constraint
    platform = mbs.CreateRigidBody(
        referencePosition=[0.0, 0.0, 0.0], nodeType=rxyz,
        inertia=RigidBodyInertia(mass=design.mass[0],
                                 inertiaTensor=np.diag([design.Ixx[0], design.Iyy[0], design.Izz[0]])))
    massless = RigidBodyInertia(mass=0.0, inertiaTensor=np.zeros((3, 3)))
    for i in range(a.shape[0]):
        frame = np.stack([r1[i], r2[i], n[i]], axis=-1)  # joint x, y, z axes: r1, r2 = n x r1, n
        lower = mbs.CreateRigidBody(referencePosition=b[i], referenceRotationMatrix=frame, inertia=massless,
                                    nodeType=rxyz)
        upper = mbs.CreateRigidBody(referencePosition=a[i], referenceRotationMatrix=frame, inertia=massless,
                                    nodeType=rxyz)
        # universal joints: translations and the rotation about n locked; cylindrical: slide and spin about n
        mbs.CreateGenericJoint(itemNumbers=[ground, lower], position=b[i], rotationMatrixAxes=frame,
                               constrainedAxes=[1, 1, 1, 0, 0, 1])
        mbs.CreateGenericJoint(itemNumbers=[lower, upper], position=a[i], rotationMatrixAxes=frame,
                               constrainedAxes=[1, 1, 0, 1, 1, 0])
        mbs.CreateGenericJoint(itemNumbers=[platform, upper], position=a[i], rotationMatrixAxes=frame,
                               constrainedAxes=[1, 1, 1, 0, 0, 1])
        for bodies, position, axis, weight in (
                ([ground, lower], b[i], r1[i], w1), ([ground, lower], b[i], r2[i], w2),
                ([platform, upper], a[i], r1[i], w3), ([platform, upper], a[i], r2[i], w4),
                ([lower, upper], a[i], n[i], w5)):
            mbs.CreateTorsionalSpringDamper(itemNumbers=bodies, position=position, axis=axis, stiffness=0.0,
                                            damping=weight, unlimitedRotations=False)
        mbs.CreateSpringDamper(itemNumbers=[ground, platform], localPosition0=b[i], localPosition1=a[i],
                               stiffness=leg_stiffness, damping=0.0, referenceLength=length[i])
    mbs.Assemble()
    return mbs, mbs.GetObject(platform)["nodeNumber"]


def platform_matrices(mbs, platform_node, settings=None):
    """``M``, ``K``, ``B`` (6, 6) in platform twist coordinates: the linearised system projected onto
    the constraint null space parametrised by the platform coordinates."""
    extra = {} if settings is None else {"simulationSettings": settings}
    M, K, D, C = mbs.ComputeLinearizedSystem(returnConstraintJacobian=True, **extra)
    C = np.asarray(C).T                      # (constraints, coordinates)
    platform = np.arange(6) + mbs.GetNodeODE2Index(platform_node)
    legs = np.setdiff1d(np.arange(M.shape[0]), platform)
    # the leg coordinates are fixed by the platform's (no internal mobility): full column rank
    assert np.linalg.matrix_rank(C[:, legs]) == legs.size
    slaved = -np.linalg.lstsq(C[:, legs], C[:, platform], rcond=None)[0]
    N = np.zeros((M.shape[0], 6))
    N[platform] = np.eye(6)
    N[legs] = slaved
    assert np.max(np.abs(C @ N)) < 1e-12 * np.max(np.abs(C))
    return N.T @ M @ N, N.T @ K @ N, N.T @ D @ N


DESIGNS = {
    "case_a, unequal weights": ("case_a", "damping.weights=[0.3, 1.7, 0.9, 2.1, 0.6]"),
    "case_b, unequal weights": ("case_b", "legs.stiffness=2e6", "damping.weights=[2.5, 0.4, 1.2, 0.1, 3.0]"),
    "8 struts, no strut spin damping": ("case_a", "struts=8", "geometry.alpha=0.3", "geometry.beta=0.2",
                                        "damping.weights=[1.0, 0.2, 0.5, 1.5, 0.0]"),
}


@pytest.mark.parametrize("name", list(DESIGNS))
def test_engine_reproduces_B_K_and_the_damped_eigenvalues(name):
    design = config_design(*DESIGNS[name])
    mbs, platform_node = build_ucu(design, K_LEG)
    M_engine, K_engine, B_engine = platform_matrices(mbs, platform_node)
    e = evaluate(design)
    M, B, K = (X[0] for X in dense_matrices(e, K_LEG))

    def relative(X, Y):
        return np.max(np.abs(X - Y)) / np.max(np.abs(Y))

    assert relative(M_engine, M) < 1e-15   # massless legs: the platform's mass matrix
    assert relative(K_engine, K) < 1e-14   # docs/model.md: about 1e-15
    assert relative(B_engine, B) < 1e-14

    roots, _ = mbs.ComputeODE2Eigenvalues(computeComplexEigenvalues=True, useAbsoluteValues=False)
    roots = np.asarray(roots)
    modes = damped_modes(e, K_LEG).exact
    ours = np.concatenate([modes.eigenvalues[0], modes.partners[0]])
    assert roots.size == ours.size == 12
    distance = np.abs(ours[:, None] - roots[None, :])
    rows, columns = linear_sum_assignment(distance)
    error = distance[rows, columns] / np.abs(ours[rows])
    assert np.max(error) < 1e-8            # docs/model.md: about 1e-8
    # the damping part is resolved too: the decay rates agree to a small fraction of themselves
    assert np.allclose(roots[columns].real, ours[rows].real, rtol=1e-6, atol=0)


def build_ucu_at_pose(design, leg_stiffness, pose):
    """The exudyn model of member 0 of ``design`` assembled at a moved pose ``(c, R)`` (its reference
    configuration), each joint axis where the inverse kinematics puts it: ``r1`` in the base, ``r2`` on
    the lower strut body, ``r3 = R r1`` on the platform, ``r4`` on the upper strut body, the spin about
    ``n``.  Every body frame is aligned with the base at the reference (the legs are massless, and the
    platform's inertia is given there as ``R I R^T``), so the platform's Rxyz angle rates are its
    angular velocity.  The springs' reference length is the pose's strut length (no preload, hence no
    geometric stiffness, as in the model)."""
    from sspm_cli.model.kinematics import decompose_zyx, joint_rotations, neutral_frames, rotation_matrix

    c, R = np.asarray(pose[:3], dtype=float), rotation_matrix(np.asarray(pose[3:], dtype=float))
    a, b = joint_points(design)
    a, b = a[0], b[0]
    upper = c + a @ R.T
    _, E = neutral_frames(design)
    _, Rs_E, Rrel_E, _, _ = joint_rotations(design, c, R)
    E, Rs_E, Rrel_E = E[0], Rs_E[0], Rrel_E[0]
    q5 = decompose_zyx(Rrel_E)[0]
    Rz5 = np.array([[[np.cos(q), -np.sin(q), 0.0], [np.sin(q), np.cos(q), 0.0], [0.0, 0.0, 1.0]] for q in q5])
    lower_frame, upper_frame = E @ Rs_E, E @ Rs_E @ Rz5       # the strut bodies' E frames at the pose
    w1, w2, w3, w4, w5 = design.weights[0]
    mbs = exudyn.SystemContainer().AddSystem()
    ground = mbs.CreateGround()
    rxyz = exudyn.NodeType.RotationRxyz
    inertia = R @ np.diag([design.Ixx[0], design.Iyy[0], design.Izz[0]]) @ R.T
    platform = mbs.CreateRigidBody(referencePosition=list(c), nodeType=rxyz,
                                   inertia=RigidBodyInertia(mass=design.mass[0], inertiaTensor=inertia))
    massless = RigidBodyInertia(mass=0.0, inertiaTensor=np.zeros((3, 3)))

    def frame(x, y):
        x, y = x / np.linalg.norm(x), y / np.linalg.norm(y)
        return np.stack([x, y, np.cross(x, y)], axis=-1)

    for i in range(a.shape[0]):
        n = (upper[i] - b[i]) / np.linalg.norm(upper[i] - b[i])
        r1, r2 = E[i][:, 0], lower_frame[i][:, 1]
        r3, r4 = R @ E[i][:, 0], upper_frame[i][:, 1]
        lower = mbs.CreateRigidBody(referencePosition=list(b[i]), inertia=massless, nodeType=rxyz)
        strut = mbs.CreateRigidBody(referencePosition=list(upper[i]), inertia=massless, nodeType=rxyz)
        mbs.CreateGenericJoint(itemNumbers=[ground, lower], position=b[i], rotationMatrixAxes=frame(r1, r2),
                               constrainedAxes=[1, 1, 1, 0, 0, 1])
        mbs.CreateGenericJoint(itemNumbers=[lower, strut], position=upper[i], rotationMatrixAxes=lower_frame[i],
                               constrainedAxes=[1, 1, 0, 1, 1, 0])   # slide and spin about n (its z axis)
        mbs.CreateGenericJoint(itemNumbers=[platform, strut], position=upper[i], rotationMatrixAxes=frame(r3, r4),
                               constrainedAxes=[1, 1, 1, 0, 0, 1])
        for bodies, position, axis, weight in (
                ([ground, lower], b[i], r1, w1), ([ground, lower], b[i], r2, w2),
                ([platform, strut], upper[i], r3, w3), ([platform, strut], upper[i], r4, w4),
                ([lower, strut], upper[i], n, w5)):
            mbs.CreateTorsionalSpringDamper(itemNumbers=bodies, position=position, axis=axis, stiffness=0.0,
                                            damping=weight, unlimitedRotations=False)
        mbs.CreateSpringDamper(itemNumbers=[ground, platform], localPosition0=b[i], localPosition1=upper[i] - c,
                               stiffness=leg_stiffness, damping=0.0,
                               referenceLength=float(np.linalg.norm(upper[i] - b[i])))
    mbs.Assemble()
    return mbs, mbs.GetObject(platform)["nodeNumber"]


@pytest.mark.parametrize("name", list(DESIGNS))
def test_engine_reproduces_M_K_B_at_a_moved_pose(name):
    """At a moved pose the engine's linearisation (exact joints at that configuration) gives the model's
    M(pose) = diag(m, R I R^T), K(pose) = k J^T J and B(pose) (axes fixed in their bodies)."""
    from sspm_cli.model.pose import pose_rows

    design = config_design(*DESIGNS[name])
    pose = np.array([0.06, -0.04, 0.05, 0.08, -0.12, 0.15])
    mbs, platform_node = build_ucu_at_pose(design, K_LEG, pose)
    # away from the axis-aligned neutral configuration exudyn's velocity Jacobian is a one-sided
    # difference: its error is about its relative step (5e-8 at the default 1e-7), so take 1e-10
    settings = exudyn.SimulationSettings()
    settings.timeIntegration.newton.numericalDifferentiation.relativeEpsilon = 1e-10
    settings.staticSolver.newton.numericalDifferentiation.relativeEpsilon = 1e-10
    M_engine, K_engine, B_engine = platform_matrices(mbs, platform_node, settings)
    rows = pose_rows(design, pose[None, None, :])
    M, K, B = rows.M[0, 0], K_LEG * rows.K_unit[0, 0], rows.B[0, 0]

    def relative(X, Y):
        return np.max(np.abs(X - Y)) / np.max(np.abs(Y))

    assert relative(M_engine, M) < 1e-14
    assert relative(K_engine, K) < 1e-12
    assert relative(B_engine, B) < 1e-9
    neutral = pose_rows(design, np.zeros((1, 1, 6))).B[0, 0]
    assert relative(neutral, B) > 1e-3   # the pose matters: this is not the neutral-pose check again
