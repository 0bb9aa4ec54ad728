"""Overrides: ``key.path=value`` changes applied to raw config data before it is validated."""

from __future__ import annotations

import copy
from collections.abc import Iterable, Mapping
from typing import Any

from ..errors import ConfigError
from .arguments import check_override_mapping
from .reading import parse_yaml
from .text import shorten

_ALTERNATIVES = {("geometry", "r_a"): [("geometry", "n")], ("geometry", "n"): [("geometry", "r_a")],
                 ("geometry", "H"): [("geometry", "L")], ("geometry", "L"): [("geometry", "H")]}


class OverrideError(ConfigError):
    """A bad override: ``key`` is the key path (or the text given), ``reason`` what is wrong.

    ``str()`` is ``"key: reason"``; the CLI puts its ``--set`` in front."""

    def __init__(self, key: str, reason: str):
        super().__init__(f"{key}: {reason}")
        self.key = key
        self.reason = reason



def parse_override(item: str) -> tuple[str, Any]:
    """``"key.path=value"`` (the value in YAML) -> ``("key.path", value)``."""
    if "=" not in item:
        raise OverrideError(shorten(item), "expected key.path=value, for example geometry.h=-0.2")
    key, _, text = item.partition("=")
    if not any(key.strip().split(".")):
        raise OverrideError(shorten(item), "empty key; for example geometry.h=-0.2")
    key = shorten(key, 80)
    try:
        return key.strip(), parse_yaml(text, key)
    except ConfigError as exc:
        raise OverrideError(key, str(exc).removeprefix(f"{key}:").strip()) from None


def override_items(overrides: Mapping[str, Any] | Iterable[str] | None) -> list[tuple[str, Any]]:
    """Overrides as ``(key path, value)`` pairs: from a mapping of key paths to values, or from
    ``"key.path=value"`` strings with YAML values."""
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return list(check_override_mapping(overrides).items())
    if isinstance(overrides, str) or not isinstance(overrides, Iterable):
        raise TypeError("overrides: give a mapping {key.path: value} or a list of 'key.path=value' strings, "
                        f"got {type(overrides).__name__}")
    items = list(overrides)
    for item in items:
        if not isinstance(item, str):
            raise TypeError(f"overrides: each entry of a list is a 'key.path=value' string, got "
                            f"{type(item).__name__}")
    return [parse_override(item) for item in items]


def _list_index(items: list, part: str, key: str, name: str) -> int:
    """``part`` as an index into the list ``items`` (0-based: ``payload.inertia.0`` is Ixx)."""
    if not (part.isascii() and part.isdigit() and int(part) < len(items)):
        raise OverrideError(key, f"{name} is a list of {len(items)}; give an index 0 to {len(items) - 1}, "
                                 f"got {part!r}")
    return int(part)


def apply_overrides(raw: dict, overrides: Mapping[str, Any] | Iterable[str] | None) -> dict:
    """A copy of raw config data with ``overrides`` set (key paths such as ``geometry.h``); a list
    entry is ``key.path.INDEX`` (0-based, e.g. ``payload.inertia.0`` for Ixx, ``damping.weights.4``
    for w5).

    Setting one of ``r_a``/``n`` removes the other; setting ``H`` (``L``) removes ``L`` (``H``) and,
    unless ``geometry.constraint`` is also set, makes the constraint ``fixed_H`` (``fixed_L``).
    """
    raw = copy.deepcopy(raw) if raw is not None else {}
    keys_set = []
    for key, value in override_items(overrides):
        path = tuple(part for part in key.strip().split(".") if part)
        if not path:
            raise OverrideError(key, "empty key; for example geometry.h=-0.2")
        node = raw
        for depth, part in enumerate(path[:-1]):
            if isinstance(node, list):
                child = node[_list_index(node, part, key, path[depth - 1])]
            else:
                child = node.get(part)
                if child is None:
                    child = {}
                    node[part] = child
            if not isinstance(child, (dict, list)):
                raise OverrideError(key, f"{part} is not a section")
            node = child
        if isinstance(node, list):
            node[_list_index(node, path[-1], key, path[-2])] = copy.deepcopy(value)
        else:
            node[path[-1]] = copy.deepcopy(value)
        for other in _ALTERNATIVES.get(path, []):
            raw.get(other[0], {}).pop(other[1], None)
        keys_set.append(path)
    geometry = raw.get("geometry")
    if isinstance(geometry, dict) and ("geometry", "constraint") not in keys_set:
        for held in ("H", "L"):
            if ("geometry", held) in keys_set:
                geometry["constraint"] = f"fixed_{held}"
    return raw
