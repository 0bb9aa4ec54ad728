"""Limb types and the ties they put on the five joint weights (docs/model.md "Limb types").

- UCU: w1..w5 independent.
- UPS: the upper S joint is isotropic and carries the platform's spin about the strut: w3 = w4 = w5.
- SPU: the strut spins with the platform, so the lower S joint carries the spin: w1 = w2 = w5.
- SPS: w1 = w2 = w_low, w3 = w4 = w_up; the strut's free spin settles where dissipation is least,
  giving the series value w5 = w_low w_up / (w_low + w_up) (0 when either is 0).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

LIMB_TYPES = ("UCU", "UPS", "SPU", "SPS")

#: The independent weights of each limb type, and how w1..w5 are built from them (indices).
FREE_WEIGHTS = {
    "UCU": ("w1", "w2", "w3", "w4", "w5"),
    "UPS": ("w1", "w2", "w_up"),
    "SPU": ("w_low", "w3", "w4"),
    "SPS": ("w_low", "w_up"),
}

_TIED_INDEX = {
    "UCU": (0, 1, 2, 3, 4),
    "UPS": (0, 1, 2, 2, 2),
    "SPU": (0, 0, 1, 2, 0),
    "SPS": (0, 0, 1, 1, None),  # w5 is the series value
}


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
    for index in _TIED_INDEX[limb]:
        columns.append(series_weight(free[..., 0], free[..., 1]) if index is None else free[..., index])
    return np.stack(columns, axis=-1)


def free_from_weights(limb: str, weights) -> np.ndarray:
    """The independent weights read off a full w1..w5 vector (the first entry of each tied group)."""
    weights = np.asarray(weights, dtype=float)
    picks = []
    for k in range(len(FREE_WEIGHTS[limb])):
        picks.append(weights[..., _TIED_INDEX[limb].index(k)])
    return np.stack(picks, axis=-1)


def tie_violation(limb: str, weights: Sequence[float | None]) -> str | None:
    """Why ``weights`` (5 numbers, w5 may be None for SPS) contradict ``limb``'s ties, or None."""
    ties: dict[str, list[tuple[int, ...]]] = {"UPS": [(2, 3, 4)], "SPU": [(0, 1, 4)], "SPS": [(0, 1), (2, 3)]}
    groups = ties.get(limb, [])
    for group in groups:
        values = [weights[i] for i in group]
        if any(v != values[0] for v in values):
            names = " = ".join(f"w{i + 1}" for i in group)
            return f"{limb} ties {names}, got {', '.join(f'w{i + 1}={weights[i]}' for i in group)}"
    if limb == "SPS" and weights[4] is not None:
        expected = float(series_weight(weights[0], weights[2]))
        if not np.isclose(weights[4], expected, rtol=1e-9, atol=1e-12):
            return (f"SPS sets w5 to the series value w1*w3/(w1+w3) = {expected:g}, got w5={weights[4]}; "
                    "give that value or null")
    return None
