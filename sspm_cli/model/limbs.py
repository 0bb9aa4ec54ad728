"""Limb types and the ties they put on the five joint weights (docs/model.md "Limb types").

- UCU: w1..w5 independent.
- UPS: the upper S joint is isotropic and carries the platform's spin about the strut: w3 = w4 = w5.
- SPU: the strut spins with the platform, so the lower S joint carries the spin: w1 = w2 = w5.
- SPS: w1 = w2 = w_low, w3 = w4 = w_up; the strut's free spin settles where dissipation is least,
  giving the series value w5 = w_low w_up / (w_low + w_up) (0 when either is 0).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

#: The relative motions a joint's viscous damping can act on, as the pose model
#: (:func:`sspm_cli.model.pose.dissipation_rows`) builds their rows: ``q1`` .. ``q5`` the UCU joint rates;
#: ``upper_sphere`` all of ``omega - omega_1`` (an upper S joint); ``lower_sphere`` the strut's ``w_s + s n``
#: (a lower S joint, the strut turning with the upper U); ``strut_normal`` ``w_s``, ``platform_normal``
#: ``(I - n n^T) omega - w_s`` and ``platform_spin`` ``n . omega`` (both joints S, the strut's spin free).
JOINT_MOTIONS = ("q1", "q2", "q3", "q4", "q5", "upper_sphere", "lower_sphere", "strut_normal", "platform_normal",
                 "platform_spin")


@dataclass(frozen=True)
class Limb:
    """One limb type: what the config, the weight draws and the pose model need of it.

    ``free_weights`` names the independent weights; ``tied_index`` builds w1..w5 from them (an index into
    ``free_weights``, or ``None`` for the series value of the first two, the SPS strut spin);
    ``dissipation`` the ``(weight index into w1..w5, joint motion of JOINT_MOTIONS)`` pairs that the pose
    model damps (at the neutral pose every limb type gives eq. 23)."""

    name: str
    free_weights: tuple[str, ...]
    tied_index: tuple[int | None, ...]
    dissipation: tuple[tuple[int, str], ...]

    @property
    def ties(self) -> list[tuple[int, ...]]:
        """The groups of weights (indices into w1..w5) that the limb type holds equal."""
        groups = [tuple(i for i, index in enumerate(self.tied_index) if index == k)
                  for k in range(len(self.free_weights))]
        return [group for group in groups if len(group) > 1]

    @property
    def series(self) -> tuple[int, ...]:
        """The weights (indices into w1..w5) that are the series value of the first two free ones."""
        return tuple(i for i, index in enumerate(self.tied_index) if index is None)


LIMBS = {limb.name: limb for limb in (
    Limb("UCU", ("w1", "w2", "w3", "w4", "w5"), (0, 1, 2, 3, 4),
         tuple((j, f"q{j + 1}") for j in range(5))),
    Limb("UPS", ("w1", "w2", "w_up"), (0, 1, 2, 2, 2), ((0, "q1"), (1, "q2"), (2, "upper_sphere"))),
    Limb("SPU", ("w_low", "w3", "w4"), (0, 0, 1, 2, 0), ((0, "lower_sphere"), (2, "q3"), (3, "q4"))),
    Limb("SPS", ("w_low", "w_up"), (0, 0, 1, 1, None),
         ((0, "strut_normal"), (2, "platform_normal"), (4, "platform_spin"))),
)}
#: The limb types (the config's ``limb`` values), in the table's order.
LIMB_TYPES = tuple(LIMBS)
#: The independent weights of each limb type.
FREE_WEIGHTS = {name: limb.free_weights for name, limb in LIMBS.items()}


def series_weight(w_low, w_up):
    """w_low w_up / (w_low + w_up), 0 where either is 0 (SPS strut spin)."""
    w_low = np.asarray(w_low, dtype=float)
    w_up = np.asarray(w_up, dtype=float)
    total = w_low + w_up
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0, w_low * w_up / np.where(total > 0, total, 1.0), 0.0)


def effective_weights(limb: str, free) -> np.ndarray:
    """w1..w5 (..., 5) from the limb type's independent weights (..., len(FREE_WEIGHTS[limb]))."""
    free = np.asarray(free, dtype=float)
    columns = []
    for index in LIMBS[limb].tied_index:
        columns.append(series_weight(free[..., 0], free[..., 1]) if index is None else free[..., index])
    return np.stack(columns, axis=-1)


def free_from_weights(limb: str, weights) -> np.ndarray:
    """The independent weights read off a full w1..w5 vector (the first entry of each tied group)."""
    weights = np.asarray(weights, dtype=float)
    picks = []
    for k in range(len(FREE_WEIGHTS[limb])):
        picks.append(weights[..., LIMBS[limb].tied_index.index(k)])
    return np.stack(picks, axis=-1)


def tie_violation(limb: str, weights: Sequence[float | None]) -> str | None:
    """Why ``weights`` (5 numbers, w5 may be None for SPS) contradict ``limb``'s ties, or None."""
    for group in LIMBS[limb].ties:
        values = [weights[i] for i in group]
        if any(v != values[0] for v in values):
            names = " = ".join(f"w{i + 1}" for i in group)
            return f"{limb} ties {names}, got {', '.join(f'w{i + 1}={weights[i]}' for i in group)}"
    for i in LIMBS[limb].series:
        low, up = LIMBS[limb].tied_index.index(0), LIMBS[limb].tied_index.index(1)
        given = weights[i]
        if given is not None:
            expected = float(series_weight(weights[low], weights[up]))
            if not np.isclose(given, expected, rtol=1e-9, atol=1e-12):
                return (f"{limb} sets w{i + 1} to the series value w{low + 1}*w{up + 1}/(w{low + 1}+w{up + 1}) = "
                        f"{expected:g}, got w{i + 1}={given}; give that value or null")
    return None


def null_weights_rule() -> str:
    """Which weights a config may leave null (the series ones), in words: "only SPS may leave w5 null"."""
    allowed = [f"{name} may leave {', '.join(f'w{i + 1}' for i in limb.series)} null"
               for name, limb in LIMBS.items() if limb.series]
    return "only " + "; only ".join(allowed)
