"""Passive-joint rates as rows of the platform twist (paper Appendix A, MODEL.md "Passive joints").

For a strut with upper joint ``a`` (relative to the COG), unit vector ``n`` (lower to upper) and
length ``L``, the upper joint velocity is ``v_a = c_dot + w x a`` (A2) and the strut's angular
velocity ``w_s = n x v_a / L`` (A4, no spin about the strut).  The joint rates are

- lower U:  ``r1 . w_s``, ``r2 . w_s`` with ``r1 = unit(n x z)``, ``r2 = unit(-r1 x n)`` (A6, A7);
- upper U:  ``r3 . (w - w_s)``, ``r4 . (w - w_s)`` with ``r3 = unit(n x r)``, ``r4 = unit(-r3 x n)``,
  ``r`` the upper mounting-plane normal (A9, A10);
- strut spin in the cylindrical joint: ``n . w`` (A11).

Each rate is a row ``g`` with ``rate = g . [c_dot, w]``.
"""

from __future__ import annotations

import numpy as np

#: The five joint parts in the order of the weights w1..w5 (eq. 23).
PARTS = ("cd1", "cd2", "cu1", "cu2", "cr")
PART_NAMES = {
    "cd1": "lower U, axis 1",
    "cd2": "lower U, axis 2",
    "cu1": "upper U, axis 1",
    "cu2": "upper U, axis 2",
    "cr": "strut spin",
}

Z_AXIS = np.array([0.0, 0.0, 1.0])


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def u_joint_axes(n, normal=Z_AXIS):
    """The two axes of a U joint on a strut ``n`` whose first axis is normal to ``n`` and ``normal``.

    ``axis1 = unit(n x normal)``, ``axis2 = unit(-axis1 x n)`` (eqs. A6 and A9).  Undefined (NaN)
    for a strut parallel to ``normal``.
    """
    axis1 = _unit(np.cross(n, normal))
    axis2 = _unit(np.cross(n, axis1))
    return axis1, axis2


def _strut_rate_row(axis, a, n, length):
    """Row of ``axis . w_s``: ``[(axis x n) / L, ((n.a) axis - (axis.a) n) / L]``."""
    na = np.sum(n * a, axis=-1, keepdims=True)
    ra = np.sum(axis * a, axis=-1, keepdims=True)
    inv_length = 1.0 / length[..., None]
    return np.concatenate([np.cross(axis, n) * inv_length, (na * axis - ra * n) * inv_length], axis=-1)


def joint_rate_rows(a, n, length, upper_normal=Z_AXIS):
    """Rows ``g`` (..., 5, 6) of the five joint rates cd1, cd2, cu1, cu2, cr of each strut.

    ``a``, ``n``: (..., 3); ``length``: (...).  ``upper_normal`` is the upper mounting-plane normal
    (``z`` at the neutral pose, where the upper U axes coincide with the lower ones).
    """
    r1, r2 = u_joint_axes(n, Z_AXIS)
    r3, r4 = u_joint_axes(n, upper_normal)
    lower1 = _strut_rate_row(r1, a, n, length)
    lower2 = _strut_rate_row(r2, a, n, length)
    rel3 = _strut_rate_row(r3, a, n, length)
    rel4 = _strut_rate_row(r4, a, n, length)
    # upper U: r . (w - w_s)
    upper1 = np.concatenate([-rel3[..., :3], r3 - rel3[..., 3:]], axis=-1)
    upper2 = np.concatenate([-rel4[..., :3], r4 - rel4[..., 3:]], axis=-1)
    spin = np.concatenate([np.zeros_like(n), n], axis=-1)
    return np.stack([lower1, lower2, upper1, upper2, spin], axis=-2)
