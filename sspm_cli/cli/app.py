"""The ``sspm`` typer app: the command group, its global flags (``--quiet``, ``--no-color``, ``--version``)
and :func:`main`, which runs one call.  The commands are in :mod:`sspm_cli.cli.commands`, one module each.
"""

from __future__ import annotations

import sys
from typing import List, Optional

import typer
from typer.core import TyperCommand, TyperGroup

from .._version import __version__
from .exit_codes import EXIT_INTERRUPTED
from .commands import COMMANDS
from .consoles import Consoles
from .subcommand import EXIT_BAD_INPUT, GLOBAL_FLAGS, NO_COLOR_HELP, QUIET_HELP

#: The order of ``sspm --help``'s command list: the main job first, the helpers last.
COMMAND_ORDER = ("optimize", "tradeoff", "evaluate", "map", "tolerance", "sweep", "simulate", "export", "init", "configs", "schema")


class _PlainHelp:
    """--help as Unix tools write it: a flag shows no metavar (typer would print ``<bool>``) and a
    required argument is bare in the usage line (``NAME``, not ``{NAME}``)."""

    def get_params(self, ctx):
        params = super().get_params(ctx)
        for param in params:
            if getattr(param, "is_flag", False) and param.metavar is None:
                param.metavar = ""
        return params

    def collect_usage_pieces(self, ctx):
        return [piece[1:-1] if piece.startswith("{") and piece.endswith("}") else piece
                for piece in super().collect_usage_pieces(ctx)]


class SspmCommand(_PlainHelp, TyperCommand):
    """An sspm subcommand (flags shown without a metavar)."""


class SspmGroup(_PlainHelp, TyperGroup):
    """The sspm command group: commands listed in :data:`COMMAND_ORDER`."""

    def list_commands(self, ctx):
        names = super().list_commands(ctx)
        return sorted(names, key=lambda name: COMMAND_ORDER.index(name) if name in COMMAND_ORDER else len(COMMAND_ORDER))


app = typer.Typer(
    cls=SspmGroup,
    help="Design optimiser for symmetric spatial parallel mechanisms (Stewart-Gough platforms) with "
         "passive-joint damping: mass, stiffness and damping matrices, the damping coupling angle theta, "
         "and geometries that make the damping nearly proportional.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _version(value: bool):
    if value:
        typer.echo(f"sspm {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    ctx: typer.Context,
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the version and exit."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help=QUIET_HELP),
    no_color: bool = typer.Option(False, "--no-color", help=NO_COLOR_HELP),
):
    """sspm: symmetric spatial parallel mechanism design."""
    ctx.obj = Consoles.of(ctx).with_flags(quiet, no_color)  # the subcommand's context inherits them


for declared in COMMANDS:
    app.command(declared.name, cls=SspmCommand, short_help=declared.short_help)(declared.function)


def split_global_flags(argv: List[str]) -> tuple[List[str], dict[str, bool]]:
    """``argv`` without the global flags, and those flags: --quiet and --no-color are global, accepted
    after the command name too (up to a ``--``)."""
    flags = {name: False for name in GLOBAL_FLAGS.values()}
    kept = []
    for position, arg in enumerate(argv):
        if arg == "--":
            kept.extend(argv[position:])
            break
        if arg in GLOBAL_FLAGS:
            flags[GLOBAL_FLAGS[arg]] = True
        else:
            kept.append(arg)
    return kept, flags


def main(argv: Optional[List[str]] = None) -> int:
    """Run ``sspm`` on ``argv`` (default: the process's own arguments) and return its exit code.

    Each call builds its own consoles, so calls in one process (the tests) do not share
    ``--quiet`` or ``--no-color``.
    """
    kept, flags = split_global_flags(sys.argv[1:] if argv is None else list(argv))
    consoles = Consoles.build(**flags)
    try:
        # not standalone: a command-line error comes back here as an exception, to be one line
        code = app(args=kept, prog_name="sspm", standalone_mode=False, obj=consoles)
    except typer.TyperException as exc:  # a usage error: unknown option, bad value, missing argument
        context = getattr(exc, "ctx", None)
        command = context.command_path if context is not None else "sspm"
        text = exc.format_message() if hasattr(exc, "format_message") else str(exc)
        consoles.error(f"{text} (see {command} --help)")
        return EXIT_BAD_INPUT
    except (typer.Abort, KeyboardInterrupt):  # Ctrl-C before a command started
        consoles.interrupted("sspm")
        return EXIT_INTERRUPTED
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else int(exc.code is not None)
    return code if isinstance(code, int) else 0
