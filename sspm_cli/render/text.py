"""User strings (config names, paths, keys, values) shown literally: in rich output, in plain
terminal lines and in figures.

A config's ``name`` or a file name may hold anything: ``[/]`` (rich markup), ``$...$`` (matplotlib
mathtext), an ESC that would drive the terminal.  Every such string passes through one of these
before it is shown, so it appears as typed, with control characters made visible (``\\x1b``).
"""

from __future__ import annotations

import re

# C0 and C1 control characters (tab and newline included: a name is one line) and the bidirectional
# overrides, which reorder what the terminal shows
_INVISIBLE = re.compile("[\x00-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")


def visible(text) -> str:
    """``str(text)`` with control characters written as Python escapes (``\\x1b``, ``\\n``)."""
    return _INVISIBLE.sub(lambda match: match.group().encode("unicode_escape").decode("ascii"), str(text))


def literal(text) -> str:
    """``text`` for rich markup: control characters visible and markup escaped, so that rich prints it
    exactly as given (print with ``emoji=False`` so that ``:name:`` stays as typed)."""
    from rich.markup import escape  # here, so that plain-data modules may use visible() without rich

    return escape(visible(text))


def figure_text(text) -> str:
    """``text`` for a matplotlib label: control characters visible and ``$`` escaped (no mathtext)."""
    return visible(text).replace("$", r"\$")
