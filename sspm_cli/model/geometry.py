"""Joint points and strut vectors of a symmetric 2p-strut mechanism at its neutral pose (docs/model.md, "Frame and parameters").

Frame: z up, origin at the payload COG.  Upper joint pairs are centred at azimuth 2 pi k / p with the
joints at +-alpha; lower pairs at (2k+1) pi / p with joints at +-beta.  Strut 2k runs from the upper
joint at 2 pi k/p + alpha to the lower joint at 2 pi k/p + pi/p - beta; strut 2k+1 is its mirror
image in the xz-plane.  Upper joints lie at z = -h, lower joints at z = -h - H (eq. 18 with the
erratum a_1y = +r_a sin(alpha)).
"""

from __future__ import annotations

import numpy as np

from .design import Design


def joint_azimuths(p: int, alpha, beta):
    """Azimuths (N, 2p) of the upper and lower joints of every strut, strut order 0, 1, ..., 2p-1."""
    alpha = np.asarray(alpha, dtype=float)[..., None]
    beta = np.asarray(beta, dtype=float)[..., None]
    centre = 2.0 * np.pi * np.arange(p) / p
    sign = np.array([1.0, -1.0])
    # strut 2k: (+alpha, +(pi/p - beta)); strut 2k+1: the mirror image (-alpha, -(pi/p - beta))
    upper = (centre[:, None] + sign[None, :] * alpha[..., None]).reshape(alpha.shape[:-1] + (2 * p,))
    lower = (centre[:, None] + sign[None, :] * (np.pi / p - beta[..., None])).reshape(beta.shape[:-1] + (2 * p,))
    return upper, lower


def joint_points(design: Design):
    """Upper joint points ``a`` and lower joint points ``b``, each (N, 2p, 3), relative to the COG
    (docs/model.md, "Frame and parameters"; eq. 18 for strut 0).  Computed once per design object and
    kept on it, read-only: one step (e) evaluation asks for them 16 times (a :class:`Design` is frozen
    and its arrays are never changed in place; :meth:`Design.take` and :meth:`Design.with_values` make
    new objects)."""
    cached = design.__dict__.get("_joint_points")
    if cached is not None:
        return cached
    upper, lower = joint_azimuths(design.p, design.alpha, design.beta)
    r_a = design.r_a[:, None]
    r_b = design.r_b[:, None]
    z_up = np.broadcast_to(-design.h[:, None], upper.shape)
    z_low = np.broadcast_to((-design.h - design.H)[:, None], lower.shape)
    a = np.stack([r_a * np.cos(upper), r_a * np.sin(upper), z_up], axis=-1)
    b = np.stack([r_b * np.cos(lower), r_b * np.sin(lower), z_low], axis=-1)
    a.setflags(write=False)
    b.setflags(write=False)
    object.__setattr__(design, "_joint_points", (a, b))
    return a, b


def generating_strut(design: Design):
    """Upper joint ``a_1`` (N, 3), unit strut vector ``n_1`` (N, 3) and length ``L`` (N,) of strut 0.

    Every other strut is a C_p rotation or the mirror image of this one, which is what lets the
    matrices be built from it alone (:meth:`sspm_cli.model.matrices.SymmetricTaskMatrix.from_row`).
    ``n`` points from the lower to the upper joint, so ``J`` maps the twist to strut extension rates.
    """
    p = design.p
    a_x = design.r_a * np.cos(design.alpha)
    a_y = design.r_a * np.sin(design.alpha)
    a = np.stack([a_x, a_y, -design.h], axis=-1)
    lower = np.pi / p - design.beta
    d = np.stack([a_x - design.r_b * np.cos(lower), a_y - design.r_b * np.sin(lower), design.H], axis=-1)
    return a, d / design.L[:, None], design.L


def strut_vectors(a, b):
    """Unit strut vectors (lower to upper joint) and lengths for joint points of any leading shape."""
    d = a - b
    length = np.linalg.norm(d, axis=-1)
    return d / length[..., None], length
