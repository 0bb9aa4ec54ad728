"""Issue 27's last polish: ``sspm optimize --help`` says what it does and where it writes, optimize's
search bounds are refused naming the config key given (never an option the user did not give), and
progress lines on a terminal are wrapped to its width (one line each in a log file)."""

from __future__ import annotations

import io
import re

import pytest
from rich.console import Console
from typer.testing import CliRunner

from sspm_cli.cli.app import app
from sspm_cli.cli.consoles import Consoles, wrapped
from sspm_cli.config.load import ConfigError, load_config

LONG = ("step (e): best of the 8,649 grid designs meeting every spec (grid steps n 0.0267, alpha + beta 0.0333 "
        "rad, 9 splits per alpha + beta line), then refined locally with COBYLA from 4 starts (every spec a "
        "constraint); never worse than any of the 421 designs evaluated in the run")


def test_optimize_help_says_every_spec_is_a_constraint_and_where_the_files_go():
    result = CliRunner().invoke(app, ["optimize", "--help"], env={"COLUMNS": "300", "TERMINAL_WIDTH": "300"})
    assert result.exit_code == 0, result.output
    text = " ".join(result.output.replace("│", " ").split())  # the options' box, wrapped or not
    assert "failing ones" not in text and "with every required spec as a constraint" in text
    assert "Default: sspm-out/<config name>/optimize/ here." in text


@pytest.mark.parametrize("override, message", [
    ("optimize.bounds.n=[1e-300,1e300]", "optimize.bounds.n: n = r_a / r_b must lie from 0.001 to 1000, as a "
                                         "config's geometry.n, got [1e-300, 1e+300]"),
    ("optimize.bounds.n=[0.2,2000]", "optimize.bounds.n: n = r_a / r_b must lie from 0.001 to 1000"),
    ("optimize.bounds.n=[1e-300,1]", "optimize.bounds.n: n = r_a / r_b must lie from 0.001 to 1000"),
    ("optimize.bounds.h=[-1e5,1]", "optimize.bounds.h: h must lie from -10000 to 10000 m, as a config's geometry.h"),
])
def test_optimize_bounds_beyond_a_configs_values_are_refused_by_their_key(override, message):
    """The key the user gave, when the config is read (API and CLI alike): not ``--range n=...`` from
    the step (c) map half-way through the run, nor numpy's overflow warnings."""
    with pytest.raises(ConfigError) as caught:
        load_config("case_a", [override])
    assert message in str(caught.value)
    result = CliRunner().invoke(app, ["optimize", "--set", override, "-q"], env={"COLUMNS": "300"})
    assert result.exit_code == 2
    assert message in " ".join(result.output.split()) and "--range" not in result.output
    assert "Traceback" not in result.output and "Warning" not in result.output


def test_optimize_bounds_at_the_limits_of_a_configs_values_are_accepted():
    bounds = load_config("case_a", ["optimize.bounds.n=[0.001, 1000]", "optimize.bounds.h=[-10000, 10000]"]).optimize.bounds
    assert bounds.n == [0.001, 1000.0] and bounds.h == [-10000.0, 10000.0]


def consoles_on(stderr: Console) -> Consoles:
    return Consoles(Console(file=io.StringIO()), stderr, Console(file=io.StringIO()))


@pytest.mark.parametrize("width", [40, 60, 80, 200])
def test_progress_lines_on_a_terminal_are_wrapped_to_its_width(width):
    """A 274-character step (e) line on a terminal of ``width`` columns: lines of at most ``width``,
    split at spaces (the words in order, none cut), continuations indented by two spaces."""
    buffer = io.StringIO()
    consoles_on(Console(file=buffer, force_terminal=True, width=width, no_color=True)).say(LONG)
    lines = buffer.getvalue().rstrip("\n").split("\n")
    assert all(len(line) <= width for line in lines), lines
    assert len(lines) > 1
    assert all(line.startswith("  ") and not line.startswith("   ") for line in lines[1:])
    assert " ".join(line.strip() for line in lines) == LONG


def test_progress_lines_follow_columns_and_stay_one_line_off_a_terminal(monkeypatch):
    monkeypatch.setenv("COLUMNS", "72")
    buffer = io.StringIO()
    consoles_on(Console(file=buffer, force_terminal=True, no_color=True)).say(LONG)
    assert max(len(line) for line in buffer.getvalue().splitlines()) <= 72 < len(LONG)
    buffer = io.StringIO()
    consoles_on(Console(file=buffer, force_terminal=False, width=40)).say(LONG)  # a log file, a pipe
    assert buffer.getvalue() == LONG + "\n"


def test_wrapping_keeps_a_long_word_whole_and_the_message_lines_apart():
    path = "/a/" + "x" * 90 + "/controller.json"
    text = wrapped(f"wrote {path}, {path}\nsecond line", 50)
    assert re.findall(r"/a/x+/controller\.json", text) == [path, path]
    assert text.endswith("\nsecond line") and all(len(line) <= 50 or path in line for line in text.splitlines())
