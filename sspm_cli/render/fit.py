"""Tables that never cut a number: the table as built, a compact form of it, or one line per cell.

Rich fits a table that is too wide by squeezing its columns, which cuts cells with an ellipsis
(``-3.062e-…``). :class:`FitWidth` renders the table at the width it is given and keeps it only when no
cell was cut; otherwise it tries the same table without borders and with single-space gaps, then that
compact table split into stacked parts (each repeating the first column), and below that width it lists
every cell on its own line (``column: value`` under its row's name), wrapped at spaces only, so a
number or a file path always appears whole (a word longer than the line is printed past the edge
rather than broken).
"""

from __future__ import annotations

import copy
import textwrap

from rich import box
from rich.console import Console, ConsoleOptions, RenderResult
from rich.segment import Segment
from rich.table import Table
from rich.text import Text

ELLIPSIS = "…"


def _words(console: Console, table: Table) -> set[str]:
    """Every word of the table's title, cells and caption: what a fitting layout shows unbroken."""
    texts = [table.title, table.caption] + [cell for column in table.columns for cell in column._cells]
    return {word for text in texts if text for word in _plain(console, text).split()}


def _fits(lines, words: set[str]) -> bool:
    text = "\n".join("".join(segment.text for segment in line) for line in lines)
    return ELLIPSIS not in text and all(word in text for word in words)


def _compact(table: Table) -> Table:
    """The same table without vertical borders and with one space between columns."""
    compact = copy.copy(table)
    compact.box = box.SIMPLE_HEAD
    compact.padding = (0, 1)
    compact.collapse_padding = True
    compact.pad_edge = False
    compact.show_edge = False
    return compact


def _stacked(table: Table, per_part: int) -> list[Table | Text]:
    """The compact table split into parts of ``per_part`` columns after the first (the row names),
    and its caption below them."""
    columns = table.columns
    parts: list[Table | Text] = []
    for start in range(1, len(columns), per_part):
        part = _compact(table)
        part.columns = []
        part.title = table.title if start == 1 else None
        part.caption = None  # printed once below the parts, at the full width
        for column in (columns[0], *columns[start:start + per_part]):
            part.columns.append(copy.copy(column))
            part.columns[-1]._index = len(part.columns) - 1
        parts.append(part)
    if table.caption:
        parts.append(Text(_plain_caption(table), justify=table.caption_justify))
    return parts


def _plain_caption(table: Table) -> str:
    caption = table.caption
    return caption.plain if isinstance(caption, Text) else Text.from_markup(str(caption)).plain


def _plain(console: Console, cell) -> str:
    if isinstance(cell, Text):
        return cell.plain
    if isinstance(cell, str):
        return console.render_str(cell).plain
    return str(cell)


class FitWidth:
    """A rich renderable showing ``table`` whole at any width (see the module docstring)."""

    def __init__(self, table: Table):
        self.table = table

    def __rich_console__(self, console: Console, options: ConsoleOptions) -> RenderResult:
        data_columns = len(self.table.columns) - 1
        whole: list[Table | Text] = [self.table]
        compact: list[Table | Text] = [_compact(self.table)]
        layouts = [whole, compact] + [
            _stacked(self.table, per_part) for per_part in range(data_columns - 1, 0, -1) if data_columns > 2]
        words = _words(console, self.table)
        for layout in layouts:
            rendered = [console.render_lines(part, options, pad=False) for part in layout]
            if _fits([line for lines in rendered for line in lines], words):
                for lines in rendered:
                    for line in lines:
                        yield from line
                        yield Segment.line()
                return
        for text in self.vertical_lines(console, options.max_width):
            yield Segment(text)
            yield Segment.line()

    def vertical_lines(self, console: Console, width: int) -> list[str]:
        """One line per cell: the first column names the row, the header names the column."""
        table = self.table
        headers = [_plain(console, column.header) for column in table.columns]
        columns = [[_plain(console, cell) for cell in column._cells] for column in table.columns]
        lines = []

        def add(text: str, indent: str = "") -> None:
            lines.extend(textwrap.wrap(text, width, initial_indent=indent, subsequent_indent=indent + "  ",
                                       break_long_words=False, break_on_hyphens=False) or [indent])

        if table.title:
            add(_plain(console, table.title))
        for row in range(table.row_count):
            label = columns[0][row]
            rest = [(headers[i], columns[i][row]) for i in range(1, len(columns))]
            if len(rest) == 1:  # a two-column table: "name: value"
                add(f"{label}: {rest[0][1]}".rstrip(": ") if rest[0][1] else label, "  ")
                continue
            if label:
                add(label, "  ")
            for header, value in rest:
                if value or header:
                    add(f"{header}: {value}" if header else value, "    " if label else "  ")
        if table.caption:
            add(_plain(console, table.caption))
        return lines


def print_tables(console: Console, tables) -> None:
    """Print each table whole at the console's width (never cropped: see :class:`FitWidth`)."""
    for table in tables:
        console.print(FitWidth(table), crop=False)
