"""Resolved designs: the geometric and inertial parameters of a batch of SSPMs.

A :class:`Design` holds arrays of shape ``(N,)`` (``weights`` is ``(N, 5)``); a single
machine is a batch of one.  ``p`` (half the strut count) is shared by the batch.

The two optimisation constraints of the paper (section 5.1) are resolved here:
option a holds ``H``; option b holds the strut length ``L`` with
``L^2 = r_a^2 + r_b^2 - 2 r_a r_b cos(pi/p - alpha - beta) + H^2`` (docs/model.md, "Frame and parameters").
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

FIXED_H = "fixed_H"
FIXED_L = "fixed_L"
CONSTRAINTS = (FIXED_H, FIXED_L)

#: Names of the per-design scalar arrays, in a stable order.
SCALAR_FIELDS = ("r_a", "r_b", "alpha", "beta", "h", "H", "L", "mass", "Ixx", "Iyy", "Izz")


def horizontal_chord_sq(p, r_a, r_b, alpha, beta):
    """Squared horizontal projection of a strut: r_a^2 + r_b^2 - 2 r_a r_b cos(pi/p - alpha - beta)."""
    gap = np.pi / p - np.asarray(alpha) - np.asarray(beta)
    return np.asarray(r_a) ** 2 + np.asarray(r_b) ** 2 - 2.0 * np.asarray(r_a) * np.asarray(r_b) * np.cos(gap)


@dataclass(frozen=True)
class Design:
    """A batch of resolved designs (both ``H`` and ``L`` known; NaN where the geometry does not exist)."""

    p: int
    r_a: np.ndarray
    r_b: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    h: np.ndarray
    H: np.ndarray
    L: np.ndarray
    mass: np.ndarray
    Ixx: np.ndarray
    Iyy: np.ndarray
    Izz: np.ndarray
    weights: np.ndarray  # (N, 5) effective weights w1..w5
    #: The limb type (:data:`sspm_cli.model.limbs.LIMB_TYPES`).  The neutral-pose model needs only the
    #: weights; at a moved pose a spherical joint is not a U joint plus a spin (:mod:`sspm_cli.model.pose`).
    limb: str = "UCU"

    @property
    def size(self) -> int:
        return int(self.r_a.shape[0])

    @property
    def n(self) -> np.ndarray:
        """Radius ratio n = r_a / r_b (eq. 20)."""
        return self.r_a / self.r_b

    @property
    def struts(self) -> int:
        return 2 * self.p

    @property
    def exists(self) -> np.ndarray:
        """True where the geometry exists: real H > 0 and a non-vertical strut (U-joint axes defined)."""
        chord_sq = horizontal_chord_sq(self.p, self.r_a, self.r_b, self.alpha, self.beta)
        with np.errstate(invalid="ignore"):
            return np.isfinite(self.H) & (self.H > 0) & (chord_sq > 1e-18 * self.L**2)

    def take(self, index) -> "Design":
        """The sub-batch at ``index`` (an integer array, slice or boolean mask)."""
        values = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in ("p", "limb")}
        return Design(p=self.p, limb=self.limb, **{k: np.atleast_1d(v[index]) if k != "weights" else np.atleast_2d(v[index])
                                   for k, v in values.items()})

    def with_values(self, **changes) -> "Design":
        """A copy with some fields replaced (no re-resolution of H or L)."""
        return replace(self, **changes)


def make_design(
    p: int,
    r_a,
    r_b,
    alpha,
    beta,
    h,
    mass,
    Ixx,
    Iyy,
    Izz,
    weights,
    constraint: str,
    H=None,
    L=None,
    limb: str = "UCU",
) -> Design:
    """Broadcast the parameters to one batch and resolve the held length (option a or b).

    With ``constraint == "fixed_H"`` ``H`` is given and ``L`` follows; with ``"fixed_L"`` ``L`` is
    given and ``H = sqrt(L^2 - chord^2)``, NaN where ``L`` is shorter than the chord.
    """
    if constraint not in CONSTRAINTS:
        raise ValueError(f"constraint must be one of {CONSTRAINTS}, got {constraint!r}")
    held = H if constraint == FIXED_H else L
    if held is None:
        raise ValueError(f"{constraint} needs {'H' if constraint == FIXED_H else 'L'}")
    weights = np.asarray(weights, dtype=float)
    arrays = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in
                                   (r_a, r_b, alpha, beta, h, mass, Ixx, Iyy, Izz, held)),
                                 weights[..., 0])
    shape = arrays[0].shape
    r_a, r_b, alpha, beta, h, mass, Ixx, Iyy, Izz, held = (np.ravel(a).astype(float) for a in arrays[:10])
    weights = np.broadcast_to(weights, shape + (5,)).reshape(-1, 5).astype(float)
    chord_sq = horizontal_chord_sq(p, r_a, r_b, alpha, beta)
    if constraint == FIXED_H:
        H = held
        L = np.sqrt(chord_sq + H**2)
    else:
        L = held
        with np.errstate(invalid="ignore"):
            H = np.sqrt(L**2 - chord_sq)  # NaN where L < chord: the geometry does not exist
    return Design(p=int(p), r_a=r_a, r_b=r_b, alpha=alpha, beta=beta, h=h, H=H, L=L,
                  mass=mass, Ixx=Ixx, Iyy=Iyy, Izz=Izz, weights=weights, limb=limb)
