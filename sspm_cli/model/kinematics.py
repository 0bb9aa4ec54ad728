"""Explicit inverse kinematics of a symmetric 2p-strut mechanism at an arbitrary platform pose.

Everything here is built from the geometry alone (joint points and rotations), not from the
Jacobians or joint-rate rows of :mod:`sspm_cli.model.matrices` and :mod:`sspm_cli.model.joints`, so that
differentiating it (e.g. by finite differences) is an independent check of those.

Conventions (docs/model.md, "Frame and parameters"): z up, origin at the payload COG at the neutral pose; a pose is a
translation ``c`` (3,) of the COG and a rotation ``R`` (3, 3) of the platform about the COG, so the
upper joints move to ``c + R a_i`` (paper eq. A1, ``l_i = c + T a_i - b_i`` with ``T = R``).
A twist ``[c_dot, w]`` is reproduced by the path ``c = t c_dot``, ``R = rotation_matrix(t w)``:
``w`` is the platform's angular velocity in the base frame.

Shapes.  A :class:`~sspm_cli.model.design.Design` is a batch of ``N`` machines with ``2p`` struts each.
Poses carry a *pose shape* ``S`` that broadcasts against the design axis ``(N,)``: ``c`` is
``S + (3,)`` and ``R`` is ``S + (3, 3)``.  Results are ``broadcast(S, (N,)) + (2p,) + ...``.
Examples: ``c`` (3,) and ``R`` (3, 3) is one pose for every design -> (N, 2p); ``c`` (N, 3) is one
pose per design -> (N, 2p); ``c`` (M, 1, 3) is M poses for every design -> (M, N, 2p).

Joint-angle conventions (per strut).  At the neutral pose the strut has unit vector ``n0`` (lower to
upper joint) and the frame ``E = [e1 e2 e3]`` with ``e1 = unit(n0 x z)``, ``e2 = unit(n0 x e1)``,
``e3 = n0`` (the lower U axes of eq. A6 and the strut axis; the upper U axes of eq. A9 coincide
with ``e1``, ``e2`` at the neutral pose because the upper plane normal is ``z``).

- Lower U (q1, q2): the strut direction is ``n = Rot(e1, q1) Rot(e2, q2) n0``, i.e. in the E frame
  ``n = [sin q2, -sin q1 cos q2, cos q1 cos q2]``, so ``q2 = asin(n.e1)``,
  ``q1 = atan2(-n.e2, n.e3)``; the lower strut body has orientation
  ``R_s = Rot(e1, q1) Rot(e2, q2)`` (no spin about the strut: the lower U blocks it, eq. A4).
- The platform relative to the strut body, in the E frame, ``R_rel = E^T R_s^T R E``, is
  decomposed as ``Rot(e3, q5) Rot(e2, q4) Rot(e1, q3)``: the spin ``q5`` of the cylindrical joint
  (eq. A11), then the upper U, the mirror of the lower one: ``q4`` about its axis fixed in the strut
  (``e2`` turned by the strut, ``r4``), then ``q3`` about its axis fixed in the platform (``R e1``,
  ``r3``, in the platform's mounting plane).  At the neutral pose this is the paper's Appendix A
  (eqs. A9, A10); away from it the axes stay fixed in the bodies that carry them (docs/model.md,
  "The model at a moved pose").
"""

from __future__ import annotations

import numpy as np

from .design import Design
from .geometry import joint_points

Z_AXIS = np.array([0.0, 0.0, 1.0])

#: Names of the five passive joint angles in the order of the last axis of :func:`joint_angles`.
ANGLES = ("q1", "q2", "q3", "q4", "q5")


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _skew(v):
    """Skew-symmetric matrices (..., 3, 3) with ``skew(v) x = v x x``."""
    v = np.asarray(v, dtype=float)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    zero = np.zeros_like(x)
    return np.stack([np.stack([zero, -z, y], axis=-1),
                     np.stack([z, zero, -x], axis=-1),
                     np.stack([-y, x, zero], axis=-1)], axis=-2)


def rotation_matrix(rotation_vector):
    """Rotation matrices (..., 3, 3) of rotation vectors (..., 3): the exponential map (Rodrigues).

    ``R = I + sin(theta)/theta K + (1 - cos(theta))/theta^2 K^2`` with ``K = skew(v)``,
    ``theta = |v|``; the coefficients are written with ``sinc`` so they stay accurate at small angles.
    This is ``T`` of eq. (A1) for a platform rotated by ``v`` about the COG.
    """
    v = np.asarray(rotation_vector, dtype=float)
    theta = np.linalg.norm(v, axis=-1)[..., None, None]
    K = _skew(v)
    s = np.sinc(theta / np.pi)                     # sin(theta) / theta
    c = 0.5 * np.sinc(theta / (2.0 * np.pi)) ** 2  # (1 - cos(theta)) / theta^2
    return np.eye(3) + s * K + c * (K @ K)


def _rx(q):
    c, s = np.cos(q), np.sin(q)
    one, zero = np.ones_like(q), np.zeros_like(q)
    return np.stack([np.stack([one, zero, zero], -1), np.stack([zero, c, -s], -1),
                     np.stack([zero, s, c], -1)], -2)


def _ry(q):
    c, s = np.cos(q), np.sin(q)
    one, zero = np.ones_like(q), np.zeros_like(q)
    return np.stack([np.stack([c, zero, s], -1), np.stack([zero, one, zero], -1),
                     np.stack([-s, zero, c], -1)], -2)


def _rz(q):
    c, s = np.cos(q), np.sin(q)
    one, zero = np.ones_like(q), np.zeros_like(q)
    return np.stack([np.stack([c, -s, zero], -1), np.stack([s, c, zero], -1),
                     np.stack([zero, zero, one], -1)], -2)


def axis_rotations(q):
    """``(Rot(x, q), Rot(y, q), Rot(z, q))``, each (..., 3, 3), for angles ``q`` (...)."""
    q = np.asarray(q, dtype=float)
    return _rx(q), _ry(q), _rz(q)


def pose_points(a, c, R):
    """Upper joints moved by the pose: ``c + R a`` (the first two terms of eq. A1).

    ``a`` (..., 3), ``c`` (..., 3), ``R`` (..., 3, 3), all broadcast together.
    """
    a = np.asarray(a, dtype=float)
    return np.asarray(c, dtype=float) + np.einsum("...ij,...j->...i", np.asarray(R, dtype=float), a)


def _pose_axes(c, R):
    """Insert the strut axis into a pose: ``c`` -> S + (1, 3), ``R`` -> S + (1, 3, 3)."""
    return np.asarray(c, dtype=float)[..., None, :], np.asarray(R, dtype=float)[..., None, :, :]


def strut_vectors_at(design: Design, c, R):
    """Strut vectors ``l_i = c + R a_i - b_i`` (eq. A1) at the pose: S x N + (2p, 3)."""
    a, b = joint_points(design)
    c_s, R_s = _pose_axes(c, R)
    return pose_points(a, c_s, R_s) - b


def strut_lengths(design: Design, c, R):
    """Strut lengths ``|l_i| = |c + R a_i - b_i|`` (eq. A1) at the pose: broadcast(S, (N,)) + (2p,).

    At the neutral pose (``c = 0``, ``R = I``) every length is ``design.L``.
    """
    return np.linalg.norm(strut_vectors_at(design, c, R), axis=-1)


def neutral_frames(design: Design):
    """Neutral unit strut vectors ``n0`` (N, 2p, 3) and frames ``E = [e1 e2 e3]`` (N, 2p, 3, 3).

    ``e1 = unit(n0 x z)`` and ``e2 = unit(n0 x e1)`` (the lower U axes, eq. A6), ``e3 = n0``;
    the columns of ``E`` are ``e1, e2, e3``.  Undefined for a vertical strut.
    """
    a, b = joint_points(design)
    n0 = _unit(a - b)
    e1 = _unit(np.cross(n0, Z_AXIS))
    e2 = _unit(np.cross(n0, e1))
    return n0, np.stack([e1, e2, n0], axis=-1)


def joint_rotations(design: Design, c, R):
    """The strut and joint orientations at the pose, all in each strut's neutral E frame.

    Returns ``(n_E, Rs_E, Rrel_E, q1, q2)``:

    - ``n_E`` S x N + (2p, 3): the unit strut vector ``n = unit(c + R a - b)`` (eq. A1) in the E frame;
    - ``Rs_E`` (..., 2p, 3, 3): the lower strut body ``E^T R_s E = Rot(x, q1) Rot(y, q2)``;
    - ``Rrel_E`` (..., 2p, 3, 3): the platform relative to the strut body, ``E^T R_s^T R E``;
    - ``q1``, ``q2`` (..., 2p): the lower U angles, ``q2 = asin(n.e1)``, ``q1 = atan2(-n.e2, n.e3)``.
    """
    _, E = neutral_frames(design)
    n = _unit(strut_vectors_at(design, c, R))
    n_E = np.einsum("...ji,...j->...i", E, n)  # E^T n
    q2 = np.arcsin(np.clip(n_E[..., 0], -1.0, 1.0))
    q1 = np.arctan2(-n_E[..., 1], n_E[..., 2])
    Rs_E = _rx(q1) @ _ry(q2)
    _, R_s = _pose_axes(c, R)
    R_E = np.swapaxes(E, -1, -2) @ R_s @ E      # the platform rotation in the E frame
    Rrel_E = np.swapaxes(Rs_E, -1, -2) @ R_E
    return n_E, Rs_E, Rrel_E, q1, q2


def decompose_zyx(M):
    """Angles ``(a_z, a_y, a_x)`` (...) with ``M = Rot(z, a_z) Rot(y, a_y) Rot(x, a_x)``.

    With ``Rot(y, b) Rot(x, c) = [[cb, sb sc, sb cc], [0, cc, -sc], [-sb, cb sc, cb cc]]`` and the
    leading ``Rot(z, .)`` leaving the last row unchanged and turning the first column
    ``[cb, 0, -sb]`` into ``[cos(a_z) cb, sin(a_z) cb, -sb]``:
    ``a_y = asin(-M[2, 0])``, ``a_x = atan2(M[2, 1], M[2, 2])``, ``a_z = atan2(M[1, 0], M[0, 0])``.
    """
    a_y = np.arcsin(np.clip(-M[..., 2, 0], -1.0, 1.0))
    a_x = np.arctan2(M[..., 2, 1], M[..., 2, 2])
    a_z = np.arctan2(M[..., 1, 0], M[..., 0, 0])
    return a_z, a_y, a_x


def joint_angles(design: Design, c, R):
    """The five passive joint angles of every strut at the pose: broadcast(S, (N,)) + (2p, 5).

    Order ``q1, q2`` (lower U about ``e1``, ``e2``; eqs. A6, A7), ``q3, q4`` (upper U; eqs. A9, A10),
    ``q5`` (cylindrical spin about the strut; eq. A11).  ``n = Rot(e1, q1) Rot(e2, q2) n0`` with
    ``n = unit(c + R a - b)`` (eq. A1), and ``E^T R_s^T R E = Rot(e3, q5) Rot(e2, q4) Rot(e1, q3)``
    (see the module docstring: ``q3`` on the platform side).  All zero at the neutral pose.  Their
    rates at the neutral pose are ``e1.w_s``, ``e2.w_s``, ``e1.(w - w_s)``, ``e2.(w - w_s)``, ``n.w``
    with ``w_s = n x v_a / L``.
    """
    _, _, Rrel_E, q1, q2 = joint_rotations(design, c, R)
    q5, q4, q3 = decompose_zyx(Rrel_E)
    return np.stack([q1, q2, q3, q4, q5], axis=-1)


def _angle_between(u, v):
    """The angle between vectors ``u`` and ``v`` (...), accurate near 0 and pi."""
    return np.arctan2(np.linalg.norm(np.cross(u, v), axis=-1), np.sum(u * v, axis=-1))


def joint_deflections(design: Design, c, R):
    """Joint deflection angles (..., 2p, 2) at the pose: what a hardware joint-angle limit restricts.

    ``[..., 0]``: the lower joint, the angle between the strut direction ``n = unit(c + R a - b)``
    (eq. A1) and its neutral direction ``n0`` (fixed in the base).
    ``[..., 1]``: the upper joint, the angle between ``n`` and the platform-fixed neutral strut
    direction ``R n0``.  Both are 0 at the neutral pose and lie in ``[0, pi]``.
    """
    n0, _ = neutral_frames(design)
    n = _unit(strut_vectors_at(design, c, R))
    _, R_s = _pose_axes(c, R)
    Rn0 = np.einsum("...ij,...j->...i", R_s, n0)
    return np.stack([_angle_between(n, n0), _angle_between(n, Rn0)], axis=-1)
