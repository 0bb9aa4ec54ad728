"""The ``sspm`` command line: the typer app and its option parsing. Every ``--flag`` lives here.

The only layer that imports typer.  :func:`main` is the ``sspm`` entry point; it imports the app
itself, so that a Ctrl-C while the libraries load ends quietly too.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .commands import app

__all__ = ["app", "main"]

#: Exit code of an interrupted run (as shells report SIGINT).
EXIT_INTERRUPTED = 130


def main(argv: list[str] | None = None) -> int:
    """Run ``sspm`` on ``argv`` (default: the process's arguments); returns the exit code."""
    try:
        from .commands import main as run
    except KeyboardInterrupt:
        sys.stderr.write("interrupted: sspm did not start; nothing was written\n")
        return EXIT_INTERRUPTED
    return run(argv)


def __getattr__(name: str) -> Any:
    if name == "app":
        from .commands import app

        return app
    raise AttributeError(f"module 'sspm_cli.cli' has no attribute {name!r}")
