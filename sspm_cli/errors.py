"""The errors that config loading and the studies raise, shared by every layer (standard library only).

:class:`ConfigError` is a problem already phrased as the one line the user sees; :class:`InputError`
is a bad argument of a study, naming the parameter so that the CLI can spell it as its option.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass


class ConfigError(ValueError):
    """A config problem, already phrased as the one line the user sees."""


@dataclass(frozen=True)
class InputRef:
    """Another input that the reason of an :class:`InputError` points at (its fix is to give that input,
    or to leave it out), named by its parameter; ``python`` is how a Python caller is told about it."""

    name: str
    python: str


class InputError(ConfigError):
    """A bad argument of a study (not a config key).

    ``parameter`` names the argument (``params``, ``ranges``, ``resolution``, ``samples``, ...; ``None``
    for a message about the config as a whole), ``value`` is what was given, as text (``""`` when the
    message shows none), and ``reason`` says what is wrong and how to fix it: text, or pieces of text and
    :class:`InputRef`.  ``str()`` is ``"parameter value: reason"`` in the words of the Python API;
    :meth:`message` spells the parameters another way (the command line gives its option names, which
    only ``sspm_cli.cli`` knows)."""

    def __init__(self, parameter: str | None, reason: str | Iterable[str | InputRef], value: str = ""):
        self.parameter = parameter
        self.value = value
        self.reason = (reason,) if isinstance(reason, str) else tuple(reason)
        super().__init__(self.message())

    def message(self, spelling: Mapping[str, str] | None = None) -> str:
        """The one-line message, each parameter written as ``spelling[name]`` where given (else its
        Python name)."""
        names = spelling or {}
        reason = "".join(piece if isinstance(piece, str) else names.get(piece.name, piece.python)
                         for piece in self.reason)
        if self.parameter is None:
            return reason
        head = names.get(self.parameter, self.parameter)
        return f"{head} {self.value}: {reason}" if self.value else f"{head}: {reason}"
