"""User strings (config names, paths, keys, values) shown literally: in rich output, in plain
terminal lines and in figures.

A config's ``name`` or a file name may hold anything: ``[/]`` (rich markup), ``$...$`` (matplotlib
mathtext), an ESC that would drive the terminal.  Every such string passes through one of these
before it is shown, so it appears as typed, with control characters made visible (``\\x1b``).
"""

from __future__ import annotations

from rich.markup import escape

from ..config.text import visible

__all__ = ["figure_text", "literal", "visible"]


def literal(text) -> str:
    """``text`` for rich markup: control characters visible and markup escaped, so that rich prints it
    exactly as given (print with ``emoji=False`` so that ``:name:`` stays as typed)."""
    return escape(visible(text))


def figure_text(text) -> str:
    """``text`` for a matplotlib label: control characters visible and ``$`` escaped (no mathtext)."""
    return visible(text).replace("$", r"\$")
