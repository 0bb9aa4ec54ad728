"""The two families of designs whose coupling angle is exactly zero for every payload inertia
(docs/model.md, "Special families with exact zeros").

Each 2x2 coupled block of ``K`` and ``B`` (eqs. 11, 23) is ``[[t, c], [c, r]]``; its *coupling
centre* on the z axis is at ``e = c / t`` below the COG and its gyration about it is
``r / t - e^2``.

- **Family A**: both centres at the COG (``c_K = c_B = 0``): the modes are pure translations and
  pure rotations and ``B`` does not couple them.  With ``w1 + w2 = w3 + w4`` this is ``n = 1`` and
  ``h = -H / 2``.
- **Family B**: the centres and the gyrations of ``K`` and ``B`` coincide: ``B`` is proportional to
  ``K`` where they couple, so any modes diagonalise it (every ``h``; with ``w1 + w2 = w3 + w4`` at
  ``n = 1`` on one line ``alpha + beta = s*``).

Both are judged on the numbers, as dimensionless residuals; a design is a member when its residual
is below :data:`FAMILY_TOLERANCE` (theta grows linearly with the residual, about 30-50 deg per unit).
"""

from __future__ import annotations

import numpy as np

from .matrices import SymmetricTaskMatrix

#: A residual below this is a member of the family (round-off is 1e-17 to 1e-15).
FAMILY_TOLERANCE = 1e-9

FAMILIES = {
    "A": "both coupling centres of K and B at the payload COG: the modes are pure translations and "
         "rotations and B does not couple them (with w1 + w2 = w3 + w4: n = 1, h = -H/2)",
    "B": "B proportional to K in the coupled blocks (their coupling centres and gyrations coincide): "
         "theta = 0 for every h (with w1 + w2 = w3 + w4: n = 1 on one line alpha + beta = s*)",
}


def family_residuals(K_unit: SymmetricTaskMatrix, B: SymmetricTaskMatrix, L) -> dict:
    """``{"A": (N,), "B": (N,)}``: ``max(|c_K / t_K|, |c_B / t_B|) / L`` and
    ``max(|e_B - e_K| / L, |r_B / t_B - r_K / t_K| / L^2)`` with ``e = c / t``."""
    with np.errstate(invalid="ignore", divide="ignore"):
        e_K, e_B = K_unit.c / K_unit.t, B.c / B.t
        a = np.maximum(np.abs(e_K), np.abs(e_B)) / L
        b = np.maximum(np.abs(e_B - e_K) / L, np.abs(B.r / B.t - K_unit.r / K_unit.t) / L**2)
    return {"A": a, "B": b}


def special_families(K_unit: SymmetricTaskMatrix, B: SymmetricTaskMatrix, L) -> list[list[str]]:
    """For each design of a batch, the families it belongs to (``[]`` for most designs)."""
    residuals = family_residuals(K_unit, B, L)
    member = {name: residuals[name] < FAMILY_TOLERANCE for name in FAMILIES}
    return [[name for name in FAMILIES if member[name][i]] for i in range(np.size(L))]
