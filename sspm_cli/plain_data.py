"""Plain data every layer builds (reports, run records, JSON files): numbers that JSON can hold.

Standard library only, so that the model, the studies, the reports and the writers can all use it.
"""

from __future__ import annotations

import math


def finite_or_none(value) -> float | None:
    """``float(value)``, or None for None, NaN and infinity (JSON has no NaN: a missing number is null)."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None
