"""Passive-joint rates as rows of the platform twist (paper Appendix A, docs/model.md "Passive joints").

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

from ..labels import PART_NAMES, PARTS  # noqa: F401  (the model's names for the parts)

Z_AXIS = np.array([0.0, 0.0, 1.0])


def _xyz(v):
    """The three components of vectors (..., 3) as separate arrays (or floats for a constant vector).

    The rows below are written component by component: the same arithmetic, in the same order, as
    ``np.cross`` / ``np.sum(..., axis=-1)`` / ``np.linalg.norm`` on (..., 3) arrays, but without the
    small-axis reductions and temporary stacks that dominate the cost of a large batch.
    """
    v = np.asarray(v, dtype=float)
    return v[..., 0], v[..., 1], v[..., 2]


def cross_components(u, v):
    """``u x v`` from and to three components each (the arithmetic of ``np.cross``)."""
    (u0, u1, u2), (v0, v1, v2) = u, v
    return u1 * v2 - u2 * v1, u2 * v0 - u0 * v2, u0 * v1 - u1 * v0


def _dot(u, v):
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _unit(v):
    norm = np.sqrt(_dot(v, v))
    return v[0] / norm, v[1] / norm, v[2] / norm


def _u_joint_axes(n, normal):
    axis1 = _unit(cross_components(n, normal))
    axis2 = _unit(cross_components(n, axis1))
    return axis1, axis2


def u_joint_axes(n, normal=Z_AXIS):
    """The two axes of a U joint on a strut ``n`` whose first axis is normal to ``n`` and ``normal``.

    ``axis1 = unit(n x normal)``, ``axis2 = unit(-axis1 x n)`` (eqs. A6 and A9).  Undefined (NaN)
    for a strut parallel to ``normal``.
    """
    axis1, axis2 = _u_joint_axes(_xyz(n), _xyz(normal))
    return np.stack(np.broadcast_arrays(*axis1), axis=-1), np.stack(np.broadcast_arrays(*axis2), axis=-1)


def _strut_rate_row(axis, a, n, inv_length, out):
    """Row of ``axis . w_s``: ``[(axis x n) / L, ((n.a) axis - (axis.a) n) / L]``, written into the
    six arrays ``out``."""
    na = _dot(n, a)
    ra = _dot(axis, a)
    for k, c in enumerate(cross_components(axis, n)):
        np.multiply(c, inv_length, out=out[k])
    for k in range(3):
        np.multiply(na * axis[k] - ra * n[k], inv_length, out=out[3 + k])


def _upper_rate_row(axis, strut_row, out):
    """Row of ``axis . (w - w_s)`` from the row of ``axis . w_s``, written into ``out``."""
    for k in range(3):
        np.negative(strut_row[k], out=out[k])
        np.subtract(axis[k], strut_row[3 + k], out=out[3 + k])


def joint_rate_rows(a, n, length, upper_normal=Z_AXIS):
    """Rows ``g`` (..., 5, 6) of the five joint rates cd1, cd2, cu1, cu2, cr of each strut.

    ``a``, ``n``: (..., 3); ``length``: (...).  ``upper_normal`` is the upper mounting-plane normal
    (``z`` at the neutral pose, where the upper U axes coincide with the lower ones).
    """
    a, n = _xyz(a), _xyz(n)
    inv_length = 1.0 / np.asarray(length, dtype=float)
    shape = np.broadcast_shapes(*(np.shape(c) for c in a + n), np.shape(inv_length))
    # Component-major memory (each of the 30 entries contiguous over the batch), filled in place:
    # the consumer (:meth:`~sspm_cli.model.matrices.SymmetricTaskMatrix.from_row`) reads one component at a time.
    out = np.empty((6, 5) + shape)  # out[j, i]: component j of the row of joint i
    r1, r2 = _u_joint_axes(n, _xyz(Z_AXIS))
    _strut_rate_row(r1, a, n, inv_length, out[:, 0])
    _strut_rate_row(r2, a, n, inv_length, out[:, 1])
    if np.array_equal(upper_normal, Z_AXIS):
        # neutral pose: the upper U axes are the lower ones, the same numbers from the same arithmetic
        r3, r4, rel3, rel4 = r1, r2, out[:, 0], out[:, 1]
    else:
        r3, r4 = _u_joint_axes(n, _xyz(upper_normal))
        rel3, rel4 = np.empty((6,) + shape), np.empty((6,) + shape)
        _strut_rate_row(r3, a, n, inv_length, rel3)
        _strut_rate_row(r4, a, n, inv_length, rel4)
    _upper_rate_row(r3, rel3, out[:, 2])
    _upper_rate_row(r4, rel4, out[:, 3])
    out[:3, 4] = 0.0  # strut spin n . w
    for k in range(3):
        out[3 + k, 4] = n[k]
    return np.moveaxis(out, (0, 1), (-1, -2))
