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
formulas in the platform frame, where ``M`` is diagonal.  Inside, vectors are tuples of their three
components and rows tuples of six, each an array ``(2p,) + broadcast(S, (N,))`` (the strut axis
first): elementwise arithmetic on whole batches, no small trailing axes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .design import Design
from .geometry import joint_points
from .kinematics import neutral_frames
from .limbs import LIMBS
from .workspace import pose_from_vector

# --- vectors as component tuples -----------------------------------------------------------------


def _cross(u, v):
    return u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]


def _dot(u, v):
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _scaled(u, factor):
    return tuple(x * factor for x in u)


def _row_scaled(row, factor):
    return tuple(x * factor for x in row)


def _row_difference(row, other):
    return tuple(x - y for x, y in zip(row, other))


def _rotation_row(vector):
    """The row of ``vector . omega``: ``[0, vector]``."""
    zero = np.zeros_like(vector[0])
    return (zero, zero, zero) + tuple(vector)


def _components(array, batch_ndim: int):
    """Components of (N, 2p, 3) design vectors as arrays (2p,) + (1,) * (batch_ndim - 1) + (N,)."""
    moved = np.moveaxis(np.asarray(array, dtype=float), 1, 0)            # (2p, N, 3)
    shape = moved.shape[:1] + (1,) * (batch_ndim - 1) + moved.shape[1:2]
    return tuple(moved[..., k].reshape(shape) for k in range(3))


@dataclass(frozen=True)
class StrutState:
    """The struts at a pose, every vector in one frame (base or platform) and as component tuples:
    ``n`` unit strut vectors (lower to upper joint), ``arm`` the upper joints relative to the COG
    (``R a``), ``length``, and the U-joint axes ``r1`` (base-fixed) and ``r3`` (platform-fixed)."""

    n: tuple
    arm: tuple
    length: np.ndarray
    r1: tuple
    r3: tuple


def strut_state(design: Design, pose, frame: str = "base") -> StrutState:
    """The struts of ``design`` at ``pose`` (..., 6), vectors in the ``"base"`` or ``"platform"`` frame;
    components shaped ``(2p,) + broadcast(S, (N,))``."""
    pose = np.asarray(pose, dtype=float)
    c, R = pose_from_vector(pose)
    ndim = max(pose.ndim - 1, 1)
    c = tuple(c[..., k][None] for k in range(3))
    R = [[R[..., i, j][None] for j in range(3)] for i in range(3)]
    a, b = joint_points(design)
    _, E = neutral_frames(design)
    a, b, e1 = (_components(x, ndim) for x in (a, b, E[..., 0]))  # e1 = unit(n0 x z), fixed in the base
    if frame == "base":
        arm = tuple(R[i][0] * a[0] + R[i][1] * a[1] + R[i][2] * a[2] for i in range(3))
        strut = tuple(c[i] + arm[i] - b[i] for i in range(3))
        r1, r3 = e1, tuple(R[i][0] * e1[0] + R[i][1] * e1[1] + R[i][2] * e1[2] for i in range(3))
    elif frame == "platform":
        arm = a
        strut = tuple(R[0][i] * (c[0] - b[0]) + R[1][i] * (c[1] - b[1]) + R[2][i] * (c[2] - b[2]) + a[i]
                      for i in range(3))                                 # R^T (c + R a - b)
        r1, r3 = tuple(R[0][i] * e1[0] + R[1][i] * e1[1] + R[2][i] * e1[2] for i in range(3)), e1
    else:
        raise ValueError("frame must be 'base' or 'platform'")
    length = np.sqrt(_dot(strut, strut))
    shape = length.shape
    full = lambda v: tuple(np.broadcast_to(x, shape) for x in v)  # noqa: E731
    return StrutState(n=_scaled(strut, 1.0 / length), arm=full(arm), length=length, r1=full(r1), r3=full(r3))


def leg_rows(state: StrutState):
    """Leg Jacobian row ``[n, (R a) x n]`` (six components): strut extension rates from the twist."""
    return tuple(state.n) + _cross(state.arm, state.n)


def strut_rate_row(state: StrutState, u):
    """The row of ``u . w_s``, ``w_s = n x v_a / L`` (eq. A4 at the pose, ``v_a = v + omega x R a``):
    ``[u x n, (R a) x (u x n)] / L``."""
    m = _scaled(_cross(u, state.n), 1.0 / state.length)
    return m + _cross(state.arm, m)


@dataclass(frozen=True)
class JointRates:
    """The passive-joint kinematics of every strut at a pose, as rows of the twist (six components).

    ``q``: the rows of ``q1' .. q5'`` of the UCU joint coordinates (module docstring); ``r1``, ``r2``
    the lower U axes and ``n`` the strut direction (vectors), ``spin`` the spin row ``s`` of a strut
    that turns with the upper U (SPU); ``state`` the struts.
    """

    q: tuple
    r1: tuple
    r2: tuple
    n: tuple
    spin: tuple
    state: StrutState

    def w_s(self) -> tuple:
        """The three rows of ``w_s``, the strut's angular velocity normal to itself (eq. A4)."""
        zero, one = np.zeros_like(self.state.length), np.ones_like(self.state.length)
        return tuple(strut_rate_row(self.state, e) for e in ((one, zero, zero), (zero, one, zero), (zero, zero, one)))


def joint_rates(state: StrutState) -> JointRates:
    """The joint-rate rows of :class:`JointRates` from the struts at a pose (module docstring)."""
    n, r1, r3 = state.n, state.r1, state.r3
    r2 = _cross(n, r1)
    r2 = _scaled(r2, 1.0 / np.sqrt(_dot(r2, r2)))
    r1n = _dot(r1, n)
    q1 = _row_scaled(strut_rate_row(state, r1), 1.0 / (1.0 - r1n * r1n))
    q2 = strut_rate_row(state, r2)
    n_r3 = _cross(n, r3)
    sine = np.sqrt(_dot(n_r3, n_r3))
    r4 = _scaled(n_r3, 1.0 / sine)
    s = _cross(r4, n)
    q4 = _row_difference(_rotation_row(r4), strut_rate_row(state, r4))      # r4 . (omega - w_s)
    q3 = _row_scaled(_row_difference(_rotation_row(s), strut_rate_row(state, s)), 1.0 / sine)
    spin = _row_difference(_rotation_row(n), _row_scaled(q3, _dot(n, r3)))  # n . w_s = 0
    q5 = _row_difference(spin, _row_scaled(q1, r1n))
    return JointRates(q=(q1, q2, q3, q4, q5), r1=r1, r2=r2, n=n, spin=spin, state=state)


def _unit_axes(q):
    zero, one = np.zeros_like(q[0][0]), np.ones_like(q[0][0])
    return (one, zero, zero), (zero, one, zero), (zero, zero, one)


def _upper_sphere(rates: JointRates):
    """All of ``omega - omega_1``, ``omega_1 = q1' r1 + q2' r2`` (an upper S joint)."""
    q = rates.q
    return [_row_difference(_rotation_row(e), tuple(r1k * x + r2k * y for x, y in zip(q[0], q[1])))
            for e, r1k, r2k in zip(_unit_axes(q), rates.r1, rates.r2)]


def _lower_sphere(rates: JointRates):
    """The strut's angular velocity ``w_s + s n`` (a lower S joint; the strut turns with the upper U)."""
    return [tuple(x + nk * y for x, y in zip(w, rates.spin)) for w, nk in zip(rates.w_s(), rates.n)]


def _platform_normal(rates: JointRates):
    """``(I - n n^T) omega - w_s``: the platform against the strut, the strut's free spin eliminated."""
    n = rates.n
    return [_row_difference(_rotation_row(tuple(e[j] - n[k] * n[j] for j in range(3))), w)
            for k, (e, w) in enumerate(zip(_unit_axes(rates.q), rates.w_s()))]


#: The rows of each joint motion of :data:`sspm_cli.model.limbs.JOINT_MOTIONS` (module docstring).
MOTION_ROWS = {
    **{f"q{j + 1}": (lambda rates, j=j: [rates.q[j]]) for j in range(5)},
    "upper_sphere": _upper_sphere,
    "lower_sphere": _lower_sphere,
    "strut_normal": lambda rates: list(rates.w_s()),
    "platform_normal": _platform_normal,
    "platform_spin": lambda rates: [_rotation_row(rates.n)],
}


def dissipation_rows(rates: JointRates, limb: str):
    """The damping of one limb type as ``(weight index, rows)`` pairs: ``B = sum w_index g g^T`` over
    the rows ``g`` and the struts (module docstring; weight indices into w1..w5), from the limb type's
    :attr:`~sspm_cli.model.limbs.Limb.dissipation`."""
    if limb not in LIMBS:
        raise ValueError(f"unknown limb type {limb!r}")
    return [(index, MOTION_ROWS[motion](rates)) for index, motion in LIMBS[limb].dissipation]


def gram_entries(groups, weights=None):
    """``sum over rows and struts of w g_i g_j`` for ``i <= j`` as a dict ``(i, j) -> array`` over the
    batch: ``groups`` a list of ``(weight index, rows)`` (weights (N, 5)) or, without ``weights``, of
    rows alone with unit weight."""
    total = {}
    for group in groups:
        index, rows = group if weights is not None else (None, [group])
        w = None if weights is None else weights[:, index]
        for row in rows:
            weighted = row if w is None else tuple(x * w for x in row)
            for i in range(6):
                for j in range(i, 6):
                    product = weighted[i] * row[j]
                    total[i, j] = product if (i, j) not in total else total[i, j] + product
    return {key: np.sum(value, axis=0) for key, value in total.items()}   # the strut axis is first


def dense(entries):
    """The symmetric (..., 6, 6) matrix of :func:`gram_entries`."""
    shape = entries[0, 0].shape
    out = np.empty(shape + (6, 6))
    for (i, j), value in entries.items():
        out[..., i, j] = out[..., j, i] = value
    return out


def rows_array(rows):
    """A row (six components, strut axis first) as an array (..., 2p, 6)."""
    return np.moveaxis(np.stack(np.broadcast_arrays(*rows), axis=-1), 0, -2)


@dataclass(frozen=True)
class PoseRows:
    """Everything linear in the twist at a pose, in the base frame: ``J`` (..., 2p, 6) the leg
    Jacobian, ``q`` (..., 2p, 5, 6) the UCU joint-rate rows, and ``M``, ``K_unit = J^T J`` and ``B``
    (the design's limb type), each (..., 6, 6)."""

    J: np.ndarray
    q: np.ndarray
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
    shape = state.length.shape[1:]
    M = np.zeros(shape + (6, 6))
    M[..., :3, :3] = design.mass[:, None, None] * np.eye(3)
    M[..., 3:, 3:] = (R * inertia[:, None, :]) @ np.swapaxes(R, -1, -2)
    return PoseRows(J=rows_array(J), q=np.stack([rows_array(row) for row in rates.q], axis=-2), M=M,
                    K_unit=dense(gram_entries([J])),
                    B=dense(gram_entries(dissipation_rows(rates, design.limb), design.weights)))
