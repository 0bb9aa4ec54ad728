"""Numbers as tables and figures print them: shares in percent and coupling angles.

Plain text only (no rich, no matplotlib), so the tables, the figures and the file writers that build
figure labels share one spelling of each number.
"""

from __future__ import annotations

import math

#: |theta| below this (deg) is round-off of an exact zero (theta vanishes there): printed as ≈ 0.
ROUND_OFF_DEG = 1e-9


def share(fraction: float) -> str:
    """A fraction in percent to 4 significant digits, with more where rounding would print 0 or 100
    for a share that is not exactly that (0.99998 is 99.998 %, not 100 %)."""
    for digits in range(4, 12):
        text = f"{100 * fraction:.{digits}g}"
        if (float(text) != 100 or fraction == 1) and (float(text) != 0 or fraction == 0):
            return text
    return text


def percent(fraction) -> str:
    """``share`` with its unit, ``-`` for a missing or non-finite value."""
    if fraction is None or not math.isfinite(fraction):
        return "-"
    return f"{share(fraction)} %"


def is_round_off(value: float) -> bool:
    """True where a nonzero theta (deg) is round-off of an exact zero (below :data:`ROUND_OFF_DEG`)."""
    return value != 0 and abs(value) < ROUND_OFF_DEG


def degrees(value: float) -> str:
    """A coupling angle for a figure: 4 significant digits and a degree sign, ``≈ 0°`` for
    round-off of an exact zero (2.2e-15 would suggest digits that are not there)."""
    if value is None or not math.isfinite(value):
        return "masked"
    if value == 0:
        return "0°"
    if is_round_off(value):
        return "≈ 0°"
    return f"{value:.4g}°" if abs(value) >= 1e-3 else f"{value:.2e}°"


def theta_label(value: float) -> str:
    """``θ = 45.35°``, ``θ ≈ 0°`` or ``θ masked``: the value of a marked point."""
    text = degrees(value)
    if text == "masked":
        return "θ masked (no design)"
    return f"θ {text}" if text.startswith("≈") else f"θ = {text}"
