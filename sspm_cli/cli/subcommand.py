"""What every ``sspm`` subcommand shares: its declaration (:func:`command`), the parameters typer sees
for it (the config it is given, the global flags) and the mapping of a failure to one line and an
exit code (:func:`user_errors`).

A command is a function ``name(consoles, config, ...options)``: ``consoles`` (the call's
:class:`~sspm_cli.cli.consoles.Consoles`) and ``config: ConfigInput = CONFIG``
(:class:`~sspm_cli.cli.options.ConfigInput`) are optional; typer sees neither, but the CONFIG
argument with ``--config`` and ``--set`` in the place of ``config``, and ``--quiet`` and
``--no-color`` after the command's own options.
"""

from __future__ import annotations

import functools
import inspect
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Optional

import typer

from .exit_codes import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_WRITE_FAILED
from ..config.load import ConfigError
from ..render.output import OutputError, WriteError
from .consoles import Consoles
from .options import CONFIG, ConfigInput, error_line


QUIET_HELP = "No progress or messages on stderr (errors still show). Accepted anywhere on the command line."
NO_COLOR_HELP = ("No colour in tables and messages (also off when stdout is not a terminal, or NO_COLOR is set). "
                 "Accepted anywhere on the command line.")
#: The global flags, as :func:`sspm_cli.cli.app.main` takes them from anywhere on the command line.
GLOBAL_FLAGS = {"--quiet": "quiet", "-q": "quiet", "--no-color": "no_color"}

#: --quiet and --no-color, shown (and accepted) by every subcommand as well as before it
GLOBAL_PARAMETERS = [
    inspect.Parameter("global_quiet", inspect.Parameter.KEYWORD_ONLY, annotation=bool,
                      default=typer.Option(False, "--quiet", "-q", help=QUIET_HELP)),
    inspect.Parameter("global_no_color", inspect.Parameter.KEYWORD_ONLY, annotation=bool,
                      default=typer.Option(False, "--no-color", help=NO_COLOR_HELP)),
]

#: The call's typer context, which typer passes to the parameter of this type (not an option): the
#: consoles are on it (``ctx.obj``).
CONTEXT_PARAMETER = inspect.Parameter("sspm_context", inspect.Parameter.KEYWORD_ONLY, annotation=typer.Context)


@dataclass(frozen=True)
class Declared:
    """An sspm subcommand as :mod:`sspm_cli.cli.app` registers it."""

    name: Optional[str]  # None: the function's name
    short_help: str      # its line in ``sspm --help``'s command list
    function: Callable


def command(name: Optional[str] = None, *, short_help: str) -> Callable[[Callable], Declared]:
    """Declare an sspm subcommand (:func:`user_errors` applied): one line in the command list."""
    return lambda function: Declared(name, short_help, user_errors(function))


def user_errors(function):
    """Turn a bad-input exception into one line on stderr and exit code 2 (no traceback); also give the
    command the global --quiet and --no-color options, its consoles and its config input."""
    signature = inspect.signature(function)
    takes_consoles = "consoles" in signature.parameters
    config_name = next((parameter.name for parameter in signature.parameters.values() if parameter.default is CONFIG),
                       None)

    @functools.wraps(function)
    def wrapper(*args, sspm_context: typer.Context | None = None, global_quiet: bool = False,
                global_no_color: bool = False, **kwargs):
        consoles = Consoles.of(sspm_context).with_flags(global_quiet, global_no_color)
        try:
            if config_name is not None:
                kwargs[config_name] = ConfigInput.take(kwargs)
            if takes_consoles:
                kwargs["consoles"] = consoles
            return function(*args, **kwargs)
        except BaseException as exc:
            _end(consoles, exc, f"sspm {function.__name__.rstrip('_')}")
            raise

    wrapper.__signature__ = signature.replace(parameters=[*_typer_parameters(signature), *GLOBAL_PARAMETERS,
                                                          CONTEXT_PARAMETER])
    return wrapper


def _typer_parameters(signature: inspect.Signature) -> list[inspect.Parameter]:
    """A command's parameters as typer sees them: without ``consoles``, the config input spelt out."""
    parameters: list[inspect.Parameter] = []
    for parameter in signature.parameters.values():
        if parameter.default is CONFIG:
            parameters.extend(ConfigInput.PARAMETERS)
        elif parameter.name != "consoles":
            parameters.append(parameter)
    return parameters


def _end(consoles: Consoles, error: BaseException, command: str) -> None:
    """End a command that raised ``error``: a user's error, a full disk, a closed stdout or a Ctrl-C
    becomes one line (or none) and its exit code (:class:`typer.Exit`); anything else is left to
    propagate (a bug shows its traceback)."""
    if isinstance(error, WriteError):
        consoles.error(str(error))
        raise typer.Exit(EXIT_WRITE_FAILED) from None
    if isinstance(error, (ConfigError, OutputError)):
        consoles.error(error_line(error))
        raise typer.Exit(EXIT_BAD_INPUT) from None
    if isinstance(error, BrokenPipeError):
        # stdout was closed early (sspm ... | head): the reader has what it wanted; end quietly with 0,
        # and point stdout at /dev/null so that the interpreter's final flush does not fail again
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        raise typer.Exit(0) from None
    if isinstance(error, (KeyboardInterrupt, Exception)) and _raised_by_an_interrupt(error):
        # Ctrl-C, or a clean-up that failed because of it
        consoles.interrupted(command)
        raise typer.Exit(EXIT_INTERRUPTED) from None


def _raised_by_an_interrupt(error: BaseException) -> bool:
    """Whether ``error`` is a Ctrl-C or was raised while one was unwinding: clean-up code that fails because the
    interrupt cut its work short (zipfile, closing an archive whose member write was interrupted,
    raises "Can't close the ZIP file while there is an open writing handle").  The chain followed is
    the one a traceback shows: an exception raised ``from None`` has dealt with what it replaced (the
    sweep's own Ctrl-C message and exit)."""
    seen: set[int] = set()
    cause: BaseException | None = error
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            return True
        seen.add(id(cause))
        cause = cause.__cause__ or (None if cause.__suppress_context__ else cause.__context__)
    return False
