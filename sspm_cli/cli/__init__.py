"""The ``sspm`` command line: the typer app and its option parsing. Every ``--flag`` lives here.

The only layer that imports typer.
"""

from .commands import app, main

__all__ = ["app", "main"]
