"""Checks of the Python API's arguments: a wrong type is a ``TypeError``, a wrong value a
``ValueError`` or :class:`~sspm_cli.errors.ConfigError`, each naming the argument (never an internal
AttributeError or unpacking error from deep inside a study).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import ConfigError
from .reading import MAX_DEPTH, MAX_EXPANDED_NODES
from .text import shown


def _kind(value: Any) -> str:
    return type(value).__name__


def check_config_name(name: Any) -> str | None:
    """The ``name`` of :func:`~sspm_cli.config.load.load_config` as text: a str, a path (``pathlib.Path``,
    any ``os.PathLike``) or None."""
    if name is None or isinstance(name, str):
        return name
    if isinstance(name, os.PathLike):
        path = os.fspath(name)
        if isinstance(path, bytes):
            raise TypeError("name: a str or pathlib.Path, got a bytes path")
        return path
    raise TypeError(f"name: a config file (str or pathlib.Path) or a bundled config's name, got {_kind(name)} "
                    f"{shown(name, 80)}")


def check_callable(value: Any, argument: str) -> Any:
    if value is not None and not callable(value):
        raise TypeError(f"{argument}: a function to call with the progress, or None, got {_kind(value)}")
    return value


def check_bool(value: Any, argument: str) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{argument}: True or False, got {_kind(value)} {shown(value, 80)}")
    return bool(value)


def check_pair(value: Any, argument: str) -> tuple[float, float]:
    """Two finite real numbers ``(low, high)``; a string such as ``'0:1'`` is refused with the form to use."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or not hasattr(value, "__getitem__"):
        raise TypeError(f"{argument}: a pair (low, high) of numbers, got {_kind(value)} {shown(value, 80)}")
    if len(value) != 2:
        raise ValueError(f"{argument}: a pair (low, high) of two numbers, got {len(value)}: {shown(value, 80)}")
    pair = []
    for item in value:
        if isinstance(item, (bool, np.bool_)) or not isinstance(item, (int, float, np.integer, np.floating)):
            raise TypeError(f"{argument}: a pair (low, high) of numbers, got {_kind(item)} {shown(item, 80)}")
        try:
            number = float(item)
        except OverflowError:
            number = math.inf
        if not math.isfinite(number):
            raise ValueError(f"{argument}: finite numbers (low, high), got {shown(value, 80)}")
        pair.append(number)
    return pair[0], pair[1]


def check_search_range(value: list, name: str, spans: Mapping[str, tuple[float, float, str]]) -> list[float]:
    """A search range ``[lo, hi]`` of ``optimize.bounds`` (its field ``name``): finite with lo < hi, n > 0,
    alpha and beta >= 0, and within ``spans[name]`` (low, high, unit) where given."""
    if len(value) != 2 or not all(math.isfinite(v) for v in value) or not value[0] < value[1]:
        raise ValueError(f"give [lo, hi] with finite lo < hi, got {value!r}")
    if name == "n" and value[0] <= 0:
        raise ValueError(f"n = r_a / r_b must be > 0: give lo > 0, got {value!r}")
    if name in ("alpha", "beta") and value[0] < 0:
        raise ValueError(f"{name} >= 0: give lo >= 0, got {value!r}")
    low, high, unit = spans.get(name, (-math.inf, math.inf, ""))
    if not low <= value[0] < value[1] <= high:
        raise ValueError(f"{'n = r_a / r_b' if name == 'n' else name} must lie from {low:g} to {high:g}{unit}, as a "
                         f"config's geometry.{name}, got {shown(value, 60)}")
    return [float(v) for v in value]


def check_ranges(ranges: Any) -> dict[str, tuple[float, float]] | None:
    """``{name: (low, high)}`` or None."""
    if ranges is None:
        return None
    if not isinstance(ranges, Mapping):
        raise TypeError(f"ranges: a mapping {{name: (low, high)}}, got {_kind(ranges)}")
    checked = {}
    for name, pair in ranges.items():
        if not isinstance(name, str):
            raise TypeError(f"ranges: keys are parameter names such as 'n', got {_kind(name)} {shown(name, 40)}")
        checked[name] = check_pair(pair, f"ranges[{name!r}]")
    return checked


def check_resolution(resolution: Any) -> int | tuple[int, ...]:
    """Points per axis: one integer, or a tuple of integers (the study checks each is >= 2)."""
    def integer(value):
        return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))

    if integer(resolution):
        return int(resolution)
    if isinstance(resolution, (tuple, list)) and resolution and all(integer(v) for v in resolution):
        return tuple(int(v) for v in resolution)
    raise TypeError(f"resolution: an integer >= 2 (points per axis) or a tuple of them, got {_kind(resolution)} "
                    f"{shown(resolution, 80)}")


def check_params(params: Any) -> tuple[str, ...]:
    if isinstance(params, str):
        if "," in params or not params:
            raise TypeError(f"params: a sequence of parameter names such as ('n', 'h'), got str {shown(params, 80)}")
        return (params,)
    if not isinstance(params, (tuple, list)) or not all(isinstance(p, str) for p in params):
        raise TypeError(f"params: a sequence of parameter names such as ('n', 'h'), got {_kind(params)} "
                        f"{shown(params, 80)}")
    return tuple(params)


def plain_override_value(value: Any, key: str) -> Any:
    """An override's value as plain YAML-like data (None, bool, int, float, str, lists and mappings of them):
    a generator, an object or nesting deeper than :data:`~.reading.MAX_DEPTH` is refused naming ``key``.
    Tuples become lists.  Walked without recursion (100,000-deep nesting is a message, not a RecursionError)."""
    count = 0
    root: list = [None]
    stack = [(value, root, 0, 1)]
    while stack:
        item, parent, slot, depth = stack.pop()
        count += 1
        if count > MAX_EXPANDED_NODES:
            raise ConfigError(f"overrides[{key!r}]: more than {MAX_EXPANDED_NODES:,} values; a config needs far fewer")
        if depth > MAX_DEPTH:
            raise ConfigError(f"overrides[{key!r}]: nested more than {MAX_DEPTH} deep; a config is at most a few "
                              f"levels deep")
        if item is None or isinstance(item, (bool, str, float, int)):
            parent[slot] = item
        elif isinstance(item, (np.integer, np.floating, np.bool_)):
            parent[slot] = item.item()
        elif isinstance(item, (list, tuple)):
            parent[slot] = [None] * len(item)
            stack.extend((child, parent[slot], i, depth + 1) for i, child in enumerate(item))
        elif isinstance(item, Mapping):
            parent[slot] = {}
            for name, child in item.items():
                if not isinstance(name, str):
                    raise TypeError(f"overrides[{key!r}]: mapping keys are text, got {_kind(name)}")
                parent[slot][name] = None
                stack.append((child, parent[slot], name, depth + 1))
        else:
            raise TypeError(f"overrides[{key!r}]: a plain value (number, text, list or mapping of them), got "
                            f"{_kind(item)}")
    return root[0]


def check_override_mapping(overrides: Mapping) -> dict[str, Any]:
    """``{key path: value}`` with text keys and plain values (:func:`plain_override_value`)."""
    checked = {}
    for key, value in overrides.items():
        if not isinstance(key, str):
            raise TypeError(f"overrides: keys are key paths such as 'geometry.h', got {_kind(key)} {shown(key, 40)}")
        checked[key] = plain_override_value(value, key)
    return checked
