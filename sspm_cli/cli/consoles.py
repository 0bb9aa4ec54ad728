"""The consoles of one ``sspm`` call and what a command prints on them: progress lines and notes on
stderr, errors that are never silenced, tables or one JSON object on stdout.

:func:`sspm_cli.cli.app.main` builds a :class:`Consoles` for each call and puts it on the click
context (``ctx.obj``, :meth:`Consoles.of`); every command receives it as its ``consoles`` parameter, so ``--quiet`` and
``--no-color`` never outlive the call (rich consoles write to whatever ``sys.stdout`` and
``sys.stderr`` are when they print).
"""

from __future__ import annotations

import contextlib
import sys
import textwrap
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass

import typer
from rich.console import Console

from ..render.output import RunFolder, dumps
from ..render.text import literal, visible


def wrapped(text: str, width: int) -> str:
    """``text`` wrapped at spaces to lines of at most ``width`` characters (at least 40; a word longer
    than a line, such as a path, is kept whole), each line of it on its own, continuations indented by
    two spaces."""
    width = max(int(width), 40)
    return "\n".join("\n".join(textwrap.wrap(line, width, subsequent_indent="  ", break_long_words=False,
                                             break_on_hyphens=False)) or line for line in text.split("\n"))


@dataclass(frozen=True)
class Consoles:
    """The consoles of one ``sspm`` call, and the global flags they were built with."""

    stdout: Console
    stderr: Console  # progress and messages; silenced by --quiet
    errors: Console  # bad-input errors: never silenced
    quiet: bool = False
    no_color: bool = False

    @classmethod
    def of(cls, context: typer.Context | None) -> "Consoles":
        """The consoles of the ``sspm`` call in progress (on its typer context, from its parent's where
        it has none of its own), or new ones outside a call (a command function called directly)."""
        found = context.find_object(Consoles) if context is not None else None
        return found if found is not None else cls.build()

    @classmethod
    def build(cls, quiet: bool = False, no_color: bool = False) -> "Consoles":
        # emoji off: ":b:" in a user's value is text, not a picture; no_color None: rich looks at NO_COLOR
        plain = no_color or None
        return cls(Console(no_color=plain, emoji=False), Console(stderr=True, quiet=quiet, no_color=plain, emoji=False),
                   Console(stderr=True, no_color=plain, emoji=False), quiet=quiet, no_color=no_color)

    def with_flags(self, quiet: bool, no_color: bool) -> "Consoles":
        """These consoles, or new ones when a flag given later (after the command name) adds to them."""
        quiet, no_color = quiet or self.quiet, no_color or self.no_color
        if (quiet, no_color) == (self.quiet, self.no_color):
            return self
        return Consoles.build(quiet=quiet, no_color=no_color)

    def say(self, text: str) -> None:
        """A progress line or message on stderr (silenced by --quiet), shown literally (names and paths in
        it are not markup).  On a terminal it is wrapped at spaces to the terminal's width (``COLUMNS``,
        else the terminal's size), the lines after the first indented by two spaces; anywhere else (a
        log file, a pipe) it stays one line per message."""
        text = visible(text)
        if self.stderr.is_terminal:
            text = wrapped(text, self.stderr.width)
        self.stderr.print(text, highlight=False, markup=False, emoji=False, soft_wrap=True)

    def say_run(self, run: RunFolder, text: str) -> None:
        """The notes of a committed run (a file written beside the input config), then ``text``."""
        for note in run.notes:
            self.say(note)
        self.say(text)

    def say_wrote(self, run: RunFolder, paths: Iterable) -> None:
        self.say_run(run, f"wrote {', '.join(str(path) for path in paths)}")

    def error(self, message: str) -> None:
        """One line on stderr, never silenced; the message is shown literally (it quotes the user's
        values, such as [min, max] or a name, which are not markup)."""
        self.errors.print(f"[bold red]error:[/] {literal(message)}", highlight=False, soft_wrap=True, markup=True,
                          emoji=False)

    def interrupted(self, command: str) -> None:
        self.errors.print(f"interrupted: {command} did not finish; its output folder is as it was (a run's "
                          "files are moved into place together, at the end)", highlight=False, markup=False,
                          soft_wrap=True)

    def emit(self, report: dict, as_json: bool, tables: Callable[[dict], list]) -> None:
        """Print ``report`` as JSON on stdout, or its rich tables."""
        if as_json:
            sys.stdout.write(dumps(report) + "\n")
            return
        from ..render.fit import print_tables

        try:
            print_tables(self.stdout, tables(report))
        except SystemExit:
            if self.stdout.quiet:  # rich's answer to a closed stdout: quiet, then exit 1; ours is a quiet 0
                raise BrokenPipeError from None
            raise

    @contextlib.contextmanager
    def progress_bar(self, *columns) -> Iterator[Callable[[int, int | None], None]]:
        """A live bar of rich ``columns`` on stderr, gone when the work ends: yields
        ``update(done, total)``."""
        from rich.progress import Progress

        with Progress(*columns, console=self.stderr, transient=True) as bar:
            task = bar.add_task("", total=None)
            yield lambda done, total: bar.update(task, completed=done, total=total)
