"""Command-line option values: text in, typed study arguments out, and the one-line messages that name
the options.

The studies raise :class:`~sspm_cli.config.load.InputError` naming a parameter (``ranges``,
``samples``, ...); :data:`OPTION_FLAGS` spells each as the option that gives it, so every ``--flag``
word of a message is written here, in the CLI.
"""

from __future__ import annotations

import math

from ..config.load import ConfigError, InputError, OverrideError
from ..config.text import shorten

#: The option that gives each study parameter (and each input a message points at).
OPTION_FLAGS = {
    "params": "--params", "ranges": "--range", "resolution": "--resolution", "parts": "--parts",
    "samples": "--samples", "seed": "--seed", "weights": "--weights", "weight_range": "--weight-range",
    "threshold": "--threshold", "config": "--config", "compare": "--compare", "mode": "--mode",
    "duration": "--duration", "pose": "--pose", "overrides": "--set", "compare_overrides": "--compare-set",
}


def error_line(exc: Exception) -> str:
    """The one line a bad input shows on the command line: a study's parameters spelled as options, an
    override behind ``--set``."""
    if isinstance(exc, InputError):
        return exc.message(OPTION_FLAGS)
    if isinstance(exc, OverrideError):
        return f"--set {exc}"
    return str(exc)


def parse_range(text: str) -> tuple[str, float, float]:
    """``--range P=lo:hi`` -> (P, lo, hi)."""
    name, sep, span = text.partition("=")
    low, sep2, high = span.partition(":")
    try:
        if not (sep and sep2):
            raise ValueError
        return name.strip(), float(low), float(high)
    except ValueError:
        raise ConfigError(f"--range {shorten(text, 80)}: expected P=lo:hi, for example --range n=0.2:1 "
                          f"or --range h=-0.8:0.8") from None


def parse_resolution(text: str) -> int | tuple[int, ...]:
    """``--resolution 201`` (every axis) or ``301x101`` (one count per axis, each >= 2)."""
    try:
        counts = tuple(int(part) for part in text.lower().split("x"))
    except ValueError:
        raise ConfigError(f"--resolution {text}: expected N or N1xN2, for example 201 or 401x201") from None
    if len(counts) > 2 or any(count < 2 for count in counts):
        raise ConfigError(f"--resolution {text}: give N or N1xN2 with every N >= 2")
    return counts[0] if len(counts) == 1 else counts


def parse_samples(text: str, limit: int) -> int:
    """``--samples`` from ``1000``, ``1_000_000`` or ``1e6``, between 1 and ``limit``."""
    try:
        value = float(text.replace("_", "")) if any(c in text.lower() for c in ".e") else int(text.replace("_", ""))
    except ValueError:
        raise ConfigError(f"--samples {text}: expected a whole number, for example 1000 or 1e6") from None
    if not (math.isfinite(value) and value == int(value)):
        raise ConfigError(f"--samples {text}: expected a whole number, for example 1000 or 1e6")
    if not 1 <= value <= limit:
        raise ConfigError(f"--samples {text}: give 1 to {limit:,} samples".replace(",", "_"))
    return int(value)


def parse_weight_range(text: str | None) -> tuple[float, float] | None:
    """``--weight-range lo:hi`` -> (lo, hi); None when not given (the distribution's default)."""
    if text is None:
        return None
    parts = text.split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        return float(parts[0]), float(parts[1])
    except ValueError:
        raise ConfigError(f"--weight-range {text}: expected lo:hi, two numbers, for example 0:1") from None


def parse_pose(text: str) -> tuple[float, ...]:
    """``--pose x=0.1,rz=0.2`` -> the six pose coordinates (x, y, z, rx, ry, rz), omitted ones 0."""
    from ..labels import AXES

    values = dict.fromkeys(AXES, 0.0)
    seen = set()
    for item in text.split(","):
        key, sep, value = (part.strip() for part in item.partition("="))
        if not sep or key not in AXES:
            raise ConfigError(f"--pose {text}: expected KEY=VALUE pairs with keys {', '.join(AXES)} "
                              "(m, rad), for example --pose x=0.1,rz=0.2")
        if key in seen:
            raise ConfigError(f"--pose {text}: {key} given twice; give each coordinate once")
        seen.add(key)
        try:
            number = float(value)
        except ValueError:
            number = float("nan")
        if not math.isfinite(number):
            raise ConfigError(f"--pose {text}: {key}={value} is not a finite number")
        values[key] = number
    return tuple(values.values())
