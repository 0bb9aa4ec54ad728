"""The ``sspm`` command line: parse, call, render.  No physics here."""

from __future__ import annotations

import functools
import sys
from enum import Enum
from pathlib import Path
from typing import List, Optional

import typer
from rich.console import Console

from . import __version__
from .config import ConfigError, load_config
from .output import OutputError, dumps, prepare_folder, write_json

app = typer.Typer(
    help="Design optimiser for symmetric spatial parallel mechanisms (Stewart-Gough platforms) with "
         "passive-joint damping: mass, stiffness and damping matrices, the damping coupling angle theta, "
         "and geometries that make the damping nearly proportional.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)

EXIT_BAD_INPUT = 2
EXIT_SPECS_FAILED = 3   # ran, but the design fails its step (e) specifications
EXIT_INTERRUPTED = 130  # Ctrl-C, as shells report SIGINT

stdout = Console()
stderr = Console(stderr=True)        # progress and messages; silenced by --quiet
errors = Console(stderr=True)        # bad-input errors: never silenced

GLOBAL_FLAGS = {"--quiet": "quiet", "-q": "quiet", "--no-color": "no_color"}


class Normalization(str, Enum):
    stiffness = "stiffness"
    mass = "mass"


def _version(value: bool):
    if value:
        typer.echo(f"sspm {__version__}")
        raise typer.Exit()


def _configure_consoles(quiet: bool, no_color: bool) -> None:
    stderr.quiet = stderr.quiet or quiet
    for console in (stdout, stderr, errors):
        console.no_color = console.no_color or no_color


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the version and exit."),
    quiet: bool = typer.Option(False, "--quiet", "-q",
                               help="No progress or messages on stderr (errors still show). "
                                    "Accepted anywhere on the command line."),
    no_color: bool = typer.Option(False, "--no-color",
                                  help="No colour in tables and messages (also off when stdout is not a "
                                       "terminal, or NO_COLOR is set). Accepted anywhere on the command line."),
):
    """sspm: symmetric spatial parallel mechanism design."""
    _configure_consoles(quiet, no_color)


def user_errors(function):
    """Turn a bad-input exception into one line on stderr and exit code 2 (no traceback)."""

    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        try:
            return function(*args, **kwargs)
        except (ConfigError, OutputError) as exc:
            errors.print(f"[bold red]error:[/] {exc}", highlight=False, soft_wrap=True, markup=True)
            raise typer.Exit(EXIT_BAD_INPUT) from None
        except KeyboardInterrupt:
            errors.print(f"interrupted: sspm {function.__name__} did not finish; every file already in place "
                         "is complete (files are renamed into place only once written)", highlight=False)
            raise typer.Exit(EXIT_INTERRUPTED) from None

    return wrapper


ConfigArgument = typer.Argument(
    None, metavar="[CONFIG]",
    help="A config file, or the bare name of a bundled one (case_a, case_b, simona). Default: case_a.")
SetOption = typer.Option(
    [], "--set", metavar="KEY.PATH=VALUE",
    help="Override a config key, e.g. --set geometry.h=-0.2 (repeatable; VALUE is YAML).")
JsonOption = typer.Option(False, "--json", help="Print one JSON object on stdout instead of tables.")
OutOption = typer.Option(None, "--out", help="Folder to write result files into.")


def emit(report: dict, as_json: bool, tables) -> None:
    """Print ``report`` as JSON on stdout, or its rich tables."""
    if as_json:
        sys.stdout.write(dumps(report) + "\n")
        return
    for table in tables(report):
        stdout.print(table)


@app.command()
@user_errors
def evaluate(
    config: Optional[str] = ConfigArgument,
    set_: List[str] = SetOption,
    normalization: Normalization = typer.Option(
        Normalization.stiffness, "--normalization",
        help="Mode normalisation for D: stiffness (the paper's eq. 14, default) or mass (symmetric D)."),
    as_json: bool = JsonOption,
    out: Optional[Path] = OutOption,
):
    """Everything about one design: resolved geometry, theta and delta, each joint part's theta,
    the modes and the modal damping matrix D.

    Example: sspm evaluate case_b --set geometry.alpha=0 --set geometry.beta=0
    """
    from .report import evaluate_config
    from .tables import evaluate_tables

    cfg = load_config(config, set_)
    report = evaluate_config(cfg, normalization.value)
    if out is not None:
        folder = prepare_folder(out)
        path = write_json(folder / "evaluate.json", report)
        report["files"] = [str(path)]
        if not as_json:
            stderr.print(f"wrote {path}")
    emit(report, as_json, evaluate_tables)


@app.command()
@user_errors
def init(
    name: str = typer.Argument(..., help="Name of the new design; the file is NAME.yaml unless NAME ends in .yaml."),
    out: Optional[Path] = typer.Option(None, "--out", help="Folder to write the file into (default: here)."),
):
    """Write a commented starter config (the paper's Case A with every key explained).

    Example: sspm init my_rig && sspm evaluate my_rig.yaml
    """
    from .config import starter_config_text
    from .output import write_text

    filename = name if name.endswith((".yaml", ".yml")) else f"{name}.yaml"
    folder = prepare_folder(out) if out is not None else Path(".")
    path = folder / Path(filename).name
    if path.exists():
        raise OutputError(f"{path}: already exists; sspm init never overwrites a config, choose another NAME")
    write_text(path, starter_config_text(Path(filename).stem))
    stderr.print(f"wrote {path}")


@app.command()
@user_errors
def configs(as_json: bool = JsonOption):
    """List the bundled configs (usable by bare name from any folder).

    Example: sspm configs && sspm evaluate case_b
    """
    from .report import bundled_config_summaries
    from .tables import configs_table

    emit({"configs": bundled_config_summaries()}, as_json, lambda report: [configs_table(report)])


@app.command()
def schema():
    """Print the JSON Schema of a config, for editors' YAML support.

    Example: sspm schema > sspm.schema.json
    """
    from .config import config_schema

    sys.stdout.write(dumps(config_schema()) + "\n")


def main() -> None:
    # --quiet and --no-color are global: accept them after the command name too
    argv = sys.argv[1:]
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
    _configure_consoles(**flags)
    app(args=kept, prog_name="sspm")


if __name__ == "__main__":
    main()
