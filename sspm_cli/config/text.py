"""User text in messages and files: cut to a bounded length, control characters made visible.

Rendering (rich markup, figures) builds on these in :mod:`sspm_cli.render.text`.
"""

from __future__ import annotations

import re

# C0 and C1 control characters (tab and newline included: a name is one line) and the bidirectional
# overrides, which reorder what the terminal shows
_INVISIBLE = re.compile("[\x00-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")


def shorten(text, limit: int = 200) -> str:
    """``text`` (any value, as ``str``) cut to ``limit`` characters with a count of what is left
    out: a message never echoes more than that of the input (an integer too long for Python to write
    out is described by its size)."""
    try:
        text = str(text)
    except ValueError:
        return "an integer of more than 4300 digits"
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text):,} characters)"


def visible(text) -> str:
    """``str(text)`` with control characters written as Python escapes (``\\x1b``, ``\\n``)."""
    return _INVISIBLE.sub(lambda match: match.group().encode("unicode_escape").decode("ascii"), str(text))


def shown(value, limit: int = 200) -> str:
    """``repr(value)`` for a message, cut to ``limit`` characters (:func:`shorten`); an integer too long
    for Python to write out (over 4300 digits) is described by its size instead."""
    try:
        return shorten(repr(value), limit)
    except ValueError:
        return "an integer of more than 4300 digits"
