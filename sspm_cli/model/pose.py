"""The model at a moved pose ``(c, R)``: ``M``, ``J``, the passive-joint rate rows and ``B``.

docs/model.md, "The model at a moved pose".  A pose moves the payload COG to ``c`` and turns the
platform by ``R = expm(skew(r))`` (the rotation vector ``r = (rx, ry, rz)``); the upper joints are at
``c + R a_i``, the lower ones at ``b_i``.  The twist is ``[v_COG, omega]``, ``omega`` in the base frame.

- ``M(pose) = diag(m I_3, R I_COG R^T)``; ``K(pose) = k J^T J`` with the leg Jacobian rows
  ``[n_i, (R a_i) x n_i]`` (eq. 1 at the pose, no geometric stiffness of the strut forces).
- ``B(pose)``: the dissipation of viscous passive joints, each joint axis fixed in the body that carries
  it and equal to the paper's at the neutral pose (eqs. A6, A9): lower U axis 1 ``r1 = unit(n0 x z)``
  in the base, its axis 2 ``r2 = unit(n x r1)`` in the strut; upper U axis 1 ``r3 = R r1`` in the
  platform, its axis 2 ``r4 = unit(n x r3)`` in the strut; the spin about the strut ``n`` between the
  two strut bodies.  With ``w_s = n x v_a / L`` (the strut's angular velocity normal to itself,
  ``v_a = v + omega x R a``) the joint rates are

  - ``q1' = r1 . w_s / (1 - (r1 . n)^2)``, ``q2' = r2 . w_s``: the lower strut body turns with
    ``omega_1 = q1' r1 + q2' r2``, which has a spin ``(r1 . n) q1'`` about the strut away from neutral;
  - ``omega - omega_1 = q5' n + q4' r4 + q3' r3`` (the cylindrical spin and the upper U), solved with
    ``r4 . n = r4 . r3 = 0``: ``q4' = r4 . (omega - w_s)``,
    ``q3' = (r4 x n) . (omega - w_s) / |n x r3|``, ``q5' = n . (omega - omega_1) - (n . r3) q3'``.

  A spherical joint dissipates ``w |omega_rel|^2`` (all three components of the relative angular
  velocity), which away from neutral is not the sum of squares of a U-joint-plus-spin decomposition
  (its axes are no longer orthogonal): UPS ``w1 q1'^2 + w2 q2'^2 + w_up |omega - omega_1|^2``; SPU
  (the strut turns with ``w_s + s n``, ``s = n . (omega - w_s) - (n . r3) q3'`` fixed by the upper U)
  ``w_low |w_s + s n|^2 + w3 q3'^2 + w4 q4'^2``; SPS (the strut's free spin settles where the
  dissipation is least, as at neutral) ``w_low |w_s|^2 + w_up |(I - n n^T) omega - w_s|^2 +
  w5 (n . omega)^2`` with the series ``w5``.  At the neutral pose every limb type gives eq. (23).

This is not the paper's Appendix A evaluated at a moved pose, which projects onto axes rebuilt from
the current strut direction (``l_n x T r``) rather than axes fixed in the joints' bodies.

Shapes: ``pose`` (..., 6) pose vectors ``[x, y, z, rx, ry, rz]`` whose leading shape ``S``
broadcasts against the design axis ``(N,)``; results are ``broadcast(S, (N,)) + ...``.  Every row
formula is built from cross and dot products, so it holds in any frame: :func:`pose_rows` gives the
rows in the base frame; the coupling path (:mod:`sspm_cli.model.pose_coupling`) evaluates the same
formulas in the platform frame, where ``M`` is diagonal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .design import Design
from .geometry import joint_points
from .kinematics import neutral_frames
from .workspace import pose_from_vector


def _dot(u, v):
    return np.sum(u * v, axis=-1)


def _rotate(R, v):
    """``R v`` for R (..., 3, 3) and v (..., 3)."""
    return np.sum(R * v[..., None, :], axis=-1)


def _rotate_back(R, v):
    """``R^T v``."""
    return np.sum(R * v[..., :, None], axis=-2)


def _outer_rows(vector, row):
    """Rows (..., 3, 6) of ``vector (row . x)``."""
    return vector[..., :, None] * row[..., None, :]


def _rotation_rows(vector):
    """Rows (..., 6) of ``vector . omega``: ``[0, vector]``."""
    return np.concatenate([np.zeros_like(vector), vector], axis=-1)


@dataclass(frozen=True)
class StrutState:
    """The struts at a pose, every vector in one frame (base or platform): ``n`` unit strut vectors
    (lower to upper joint), ``arm`` the upper joints relative to the COG (``R a``), ``length``, and the
    U-joint axes ``r1`` (base-fixed) and ``r3`` (platform-fixed); vectors (..., 2p, 3)."""

    n: np.ndarray
    arm: np.ndarray
    length: np.ndarray
    r1: np.ndarray
    r3: np.ndarray


def strut_state(design: Design, pose, frame: str = "base") -> StrutState:
    """The struts of ``design`` at ``pose`` (..., 6), vectors in the ``"base"`` or ``"platform"`` frame."""
    c, R = pose_from_vector(pose)
    c, R = c[..., None, :], R[..., None, :, :]
    a, b = joint_points(design)
    _, E = neutral_frames(design)
    r1 = E[..., 0]                                       # unit(n0 x z), fixed in the base
    if frame == "base":
        arm = _rotate(R, a)
        strut = c + arm - b
        r1, r3 = np.broadcast_to(r1, strut.shape), _rotate(R, r1)
    elif frame == "platform":
        arm = np.broadcast_to(a, np.broadcast_shapes(a.shape, c.shape))
        strut = _rotate_back(R, c - b) + a               # R^T (c + R a - b)
        r1, r3 = _rotate_back(R, r1), np.broadcast_to(E[..., 0], strut.shape)
    else:
        raise ValueError("frame must be 'base' or 'platform'")
    length = np.sqrt(_dot(strut, strut))
    n = strut / length[..., None]
    return StrutState(n=n, arm=np.broadcast_to(arm, n.shape), length=length, r1=np.broadcast_to(r1, n.shape),
                      r3=np.broadcast_to(r3, n.shape))


def leg_rows(state: StrutState):
    """Leg Jacobian rows ``[n, (R a) x n]`` (..., 2p, 6): strut extension rates from the twist."""
    return np.concatenate([state.n, np.cross(state.arm, state.n)], axis=-1)


def strut_rotation_rows(state: StrutState):
    """Rows (..., 2p, 3, 6) of ``w_s = n x v_a / L = [skew(n), (n . R a) I - (R a) n^T] [v, omega] / L``
    (eq. A4 at the pose): the strut's angular velocity normal to itself."""
    n, arm, inv = state.n, state.arm, 1.0 / state.length[..., None, None]
    zero = np.zeros_like(n[..., 0])
    skew_n = np.stack([np.stack([zero, -n[..., 2], n[..., 1]], -1), np.stack([n[..., 2], zero, -n[..., 0]], -1),
                       np.stack([-n[..., 1], n[..., 0], zero], -1)], -2)
    moment = _dot(n, arm)[..., None, None] * np.eye(3) - arm[..., :, None] * n[..., None, :]
    return np.concatenate([skew_n, moment], axis=-1) * inv


@dataclass(frozen=True)
class JointRates:
    """The passive-joint kinematics of every strut at a pose, as rows of the twist (..., 2p, [3,] 6).

    ``q`` (..., 2p, 5, 6): the rates ``q1' .. q5'`` of the UCU joint coordinates (module docstring);
    ``w_s`` (..., 2p, 3, 6) the strut's angular velocity normal to itself; ``lower`` (..., 2p, 3, 6) the
    angular velocity ``q1' r1 + q2' r2`` of the lower strut body; ``spin`` (..., 2p, 6) the spin
    ``s`` of a strut that turns with the upper U (SPU); ``n`` (..., 2p, 3) the strut directions.
    """

    q: np.ndarray
    w_s: np.ndarray
    lower: np.ndarray
    spin: np.ndarray
    n: np.ndarray


def joint_rates(state: StrutState) -> JointRates:
    """The joint-rate rows of :class:`JointRates` from the struts at a pose (module docstring)."""
    n, r1, r3 = state.n, state.r1, state.r3
    w_s = strut_rotation_rows(state)
    r2 = np.cross(n, r1)
    r2 = r2 / np.sqrt(_dot(r2, r2))[..., None]
    r1n = _dot(r1, n)
    q1 = np.einsum("...i,...ij->...j", r1, w_s) / (1.0 - r1n * r1n)[..., None]
    q2 = np.einsum("...i,...ij->...j", r2, w_s)
    lower = _outer_rows(r1, q1) + _outer_rows(r2, q2)
    n_r3 = np.cross(n, r3)
    sine = np.sqrt(_dot(n_r3, n_r3))
    r4 = n_r3 / sine[..., None]
    relative = -w_s                                        # omega - w_s
    relative[..., 3:] += np.eye(3)
    q4 = np.einsum("...i,...ij->...j", r4, relative)
    q3 = np.einsum("...i,...ij->...j", np.cross(r4, n), relative) / sine[..., None]
    spin = np.einsum("...i,...ij->...j", n, relative) - _dot(n, r3)[..., None] * q3
    q5 = spin - r1n[..., None] * q1                        # n . (omega - omega_1) - (n . r3) q3'
    return JointRates(q=np.stack([q1, q2, q3, q4, q5], axis=-2), w_s=w_s, lower=lower, spin=spin, n=n)


def dissipation_rows(rates: JointRates, limb: str):
    """The damping of one limb type as ``(weight index, rows)`` pairs: ``B = sum w_index rows^T rows``
    summed over struts, rows (..., 2p, k, 6) (module docstring; weight indices into w1..w5)."""
    q = rates.q
    if limb == "UCU":
        return [(j, q[..., j:j + 1, :]) for j in range(5)]
    omega = _rotation_rows(np.broadcast_to(np.eye(3), rates.w_s.shape[:-1] + (3,)))    # (..., 3, 6): omega
    if limb == "UPS":
        return [(0, q[..., 0:1, :]), (1, q[..., 1:2, :]), (2, omega - rates.lower)]
    if limb == "SPU":
        strut = rates.w_s + _outer_rows(rates.n, rates.spin)
        return [(0, strut), (2, q[..., 2:3, :]), (3, q[..., 3:4, :])]
    if limb == "SPS":
        normal = np.eye(3) - rates.n[..., :, None] * rates.n[..., None, :]
        return [(0, rates.w_s), (2, _rotation_rows(normal) - rates.w_s), (4, _rotation_rows(rates.n)[..., None, :])]
    raise ValueError(f"unknown limb type {limb!r}")


def weighted_gram(rows, weights):
    """``sum over struts and rows of w g g^T`` (..., 6, 6) for rows (..., 2p, k, 6) and weights (N,)
    (one per design, the design axis being the last batch axis)."""
    flat = rows.reshape(rows.shape[:-3] + (-1, 6))
    return np.swapaxes(flat, -1, -2) @ (flat * np.asarray(weights, dtype=float)[:, None, None])


def damping_at(design: Design, rates: JointRates, scale=None):
    """``B(pose)`` (..., 6, 6) of the design's limb type from the joint rates (module docstring);
    with ``scale`` (N, 6) the rows are scaled first, giving ``diag(scale) B diag(scale)``."""
    total = 0.0
    for index, rows in dissipation_rows(rates, design.limb):
        if scale is not None:
            rows = rows * scale[:, None, None, :]
        total = total + weighted_gram(rows, design.weights[:, index])
    return total


@dataclass(frozen=True)
class PoseRows:
    """Everything linear in the twist at a pose, in the base frame: ``J`` (..., 2p, 6) the leg
    Jacobian, ``rates`` the joint rates, ``M``, ``K_unit = J^T J`` and ``B``, each (..., 6, 6)."""

    J: np.ndarray
    rates: JointRates
    M: np.ndarray
    K_unit: np.ndarray
    B: np.ndarray


def pose_rows(design: Design, pose) -> PoseRows:
    """``J(pose)``, the joint-rate rows, ``M(pose)``, ``K(pose) / k`` and ``B(pose)`` in the base frame."""
    state = strut_state(design, pose, "base")
    J = leg_rows(state)
    rates = joint_rates(state)
    _, R = pose_from_vector(pose)
    inertia = np.stack([design.Ixx, design.Iyy, design.Izz], axis=-1)
    shape = J.shape[:-2]
    M = np.zeros(shape + (6, 6))
    M[..., :3, :3] = design.mass[:, None, None] * np.eye(3)
    M[..., 3:, 3:] = (R * inertia[:, None, :]) @ np.swapaxes(R, -1, -2)
    return PoseRows(J=J, rates=rates, M=M, K_unit=np.swapaxes(J, -1, -2) @ J, B=damping_at(design, rates))
