"""The ``sspm`` command line: parse, call, render.  No physics here."""

from __future__ import annotations

import functools
import inspect
import math
import os
import sys
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import List, Optional

import typer
from rich.console import Console
from typer.core import TyperCommand, TyperGroup

from .. import __version__
from . import EXIT_INTERRUPTED
from ..config.load import ConfigError, ConfigFile, load_config, open_config
from ..render.output import OutputError, RunFolder, WriteError, dumps, prepare_folder, write_json
from ..config.text import shorten
from ..render.text import literal, visible
from .options import error_line, parse_pose

#: The order of ``sspm --help``'s command list: the main job first, the helpers last.
COMMAND_ORDER = ("optimize", "evaluate", "map", "tolerance", "simulate", "export", "init", "configs", "schema")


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

EXIT_BAD_INPUT = 2
EXIT_SPECS_FAILED = 3   # ran, but the design fails its step (e) specifications
EXIT_WRITE_FAILED = 4   # the results could not be written (disk full, permissions); nothing was changed

QUIET_HELP = "No progress or messages on stderr (errors still show). Accepted anywhere on the command line."
NO_COLOR_HELP = ("No colour in tables and messages (also off when stdout is not a terminal, or NO_COLOR is set). "
                 "Accepted anywhere on the command line.")
GLOBAL_FLAGS = {"--quiet": "quiet", "-q": "quiet", "--no-color": "no_color"}


@dataclass(frozen=True)
class Consoles:
    """The consoles of one ``sspm`` call, built afresh by each call so that ``--quiet`` and
    ``--no-color`` never outlive it (rich consoles write to whatever ``sys.stdout`` and ``sys.stderr``
    are when they print)."""

    stdout: Console
    stderr: Console  # progress and messages; silenced by --quiet
    errors: Console  # bad-input errors: never silenced

    @classmethod
    def build(cls, quiet: bool = False, no_color: bool = False) -> "Consoles":
        # emoji off: ":b:" in a user's value is text, not a picture
        colour = {"no_color": True, "emoji": False} if no_color else {"emoji": False}
        return cls(Console(**colour), Console(stderr=True, quiet=quiet, **colour), Console(stderr=True, **colour))


#: The consoles of the call in progress (main builds them; the root callback adds its flags).
consoles = Consoles.build()
#: The global flags main took off the command line for the call in progress.
_main_flags = {name: False for name in GLOBAL_FLAGS.values()}


class Normalization(str, Enum):
    stiffness = "stiffness"
    mass = "mass"


def _version(value: bool):
    if value:
        typer.echo(f"sspm {__version__}")
        raise typer.Exit()


def _configure_consoles(quiet: bool, no_color: bool) -> None:
    global consoles
    consoles = Consoles.build(quiet=quiet or _main_flags["quiet"], no_color=no_color or _main_flags["no_color"])


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the version and exit."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help=QUIET_HELP),
    no_color: bool = typer.Option(False, "--no-color", help=NO_COLOR_HELP),
):
    """sspm: symmetric spatial parallel mechanism design."""
    _configure_consoles(quiet, no_color)


#: --quiet and --no-color, shown (and accepted) by every subcommand as well as before it
GLOBAL_PARAMETERS = [
    inspect.Parameter("global_quiet", inspect.Parameter.KEYWORD_ONLY, annotation=bool,
                      default=typer.Option(False, "--quiet", "-q", help=QUIET_HELP)),
    inspect.Parameter("global_no_color", inspect.Parameter.KEYWORD_ONLY, annotation=bool,
                      default=typer.Option(False, "--no-color", help=NO_COLOR_HELP)),
]


def command(name: Optional[str] = None, *, short_help: str):
    """``@app.command`` for an sspm subcommand: one line in the command list, flags without metavar."""
    return app.command(name, cls=SspmCommand, short_help=short_help)


def user_errors(function):
    """Turn a bad-input exception into one line on stderr and exit code 2 (no traceback); also give the
    command the global --quiet and --no-color options."""

    @functools.wraps(function)
    def wrapper(*args, global_quiet: bool = False, global_no_color: bool = False, **kwargs):
        if global_quiet or global_no_color:
            _configure_consoles(global_quiet, global_no_color)
        try:
            return function(*args, **kwargs)
        except WriteError as exc:
            print_error(str(exc))
            raise typer.Exit(EXIT_WRITE_FAILED) from None
        except (ConfigError, OutputError) as exc:
            print_error(error_line(exc))
            raise typer.Exit(EXIT_BAD_INPUT) from None
        except BrokenPipeError:
            # stdout was closed early (sspm ... | head): the reader has what it wanted; end quietly with 0,
            # and point stdout at /dev/null so that the interpreter's final flush does not fail again
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            raise typer.Exit(0) from None
        except (KeyboardInterrupt, Exception) as exc:  # Ctrl-C, or a clean-up that failed because of it
            if not _raised_by_an_interrupt(exc):
                raise
            interrupted(f"sspm {function.__name__.rstrip('_')}")
            raise typer.Exit(EXIT_INTERRUPTED) from None

    signature = inspect.signature(function)
    wrapper.__signature__ = signature.replace(parameters=[*signature.parameters.values(), *GLOBAL_PARAMETERS])
    return wrapper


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


def complete_config(incomplete: str) -> list[str]:
    """Shell completion of a config: the bundled names, then YAML files, that start with ``incomplete``."""
    from ..config.load import bundled_configs

    folder, _, stem = incomplete.rpartition("/")
    try:
        files = sorted(str(Path(folder) / path.name) if folder else path.name
                       for path in Path(folder or ".").iterdir()
                       if path.name.startswith(stem) and (path.is_dir() or path.suffix in (".yaml", ".yml")))
    except OSError:
        files = []
    return [name for name in bundled_configs() if name.startswith(incomplete)] + files


def print_error(message: str) -> None:
    """One line on stderr, never silenced; the message is shown literally (it quotes the user's
    values, such as [min, max] or a name, which are not markup)."""
    consoles.errors.print(f"[bold red]error:[/] {literal(message)}", highlight=False, soft_wrap=True, markup=True,
                          emoji=False)


def interrupted(command: str) -> None:
    consoles.errors.print(f"interrupted: {command} did not finish; its output folder is as it was (a run's "
                          "files are moved into place together, at the end)", highlight=False, markup=False, soft_wrap=True)


ConfigArgument = typer.Argument(
    None, metavar="CONFIG", autocompletion=complete_config, show_default=False,
    help="A config file, or the bare name of a bundled one (case_a, case_b, simona). Default: case_a.")
SetOption = typer.Option(
    [], "--set", metavar="KEY.PATH=VALUE",
    help="Override a config key, e.g. --set geometry.h=-0.2 (repeatable; VALUE is YAML).")
JsonOption = typer.Option(False, "--json", help="Print one JSON object on stdout instead of tables.")
def _out_path(text: str) -> Path:
    """``--out``: an empty folder name is refused (it is not the current folder; that is ``.``)."""
    if not text.strip():
        raise typer.BadParameter("the folder name is empty; give a folder (--out . for the current one)")
    return Path(text)


OutOption = typer.Option(None, "--out", metavar="DIR", parser=_out_path, help="Folder to write result files into.")
ConfigOption = typer.Option(
    None, "--config", metavar="CONFIG", autocompletion=complete_config,
    help="The design (same as the CONFIG argument; give one of them). Default: case_a.")


def out_option(default: str):
    """``--out`` of a command that writes into ``sspm-out/<config name>/<default>`` unless told."""
    return typer.Option(None, "--out", metavar="DIR", parser=_out_path,
                        help=f"Folder for the files. Default: sspm-out/<config name>/{default} here.")


def chosen_config(argument: Optional[str], option: Optional[str]) -> Optional[str]:
    """The config given as the CONFIG argument or as --config (both only when they name the same)."""
    if argument is not None and option is not None and argument != option:
        raise ConfigError(f"two configs given ({argument} and --config {option}): give one")
    return argument if argument is not None else option


def run_folder(out: Optional[Path], config: ConfigFile, subfolder: str, summary: Optional[str],
               others: tuple = (), owned: tuple = ()) -> RunFolder:
    """Where a command's run goes (:class:`~sspm_cli.render.output.RunFolder`): ``--out``, else
    ``sspm-out/<config file stem>/<subfolder>`` in the working directory; the input configs
    (``config`` and ``others``) are never written over."""
    folder = out if out is not None else Path("sspm-out") / config.stem / subfolder
    return RunFolder(folder, summary, protected=[config.path] + [other.path for other in others], owned=owned)


def say_run(run: RunFolder, text: str) -> None:
    """The notes of a committed run (a file written beside the input config), then ``text``."""
    for note in run.notes:
        say(note)
    say(text)


def say_wrote(run: RunFolder, paths) -> None:
    say_run(run, f"wrote {', '.join(str(path) for path in paths)}")


def prefetch(*modules: str) -> None:
    """Import ``modules`` in a background thread: a command that needs them only after its numpy work
    (SciPy's optimiser, matplotlib) overlaps their import with that work on a second core."""
    import importlib
    import threading

    def load():
        for name in modules:
            try:
                importlib.import_module(name)
            except Exception:  # noqa: BLE001  the command's own import reports any problem
                return

    threading.Thread(target=load, name="sspm-prefetch", daemon=True).start()


def say(text: str) -> None:
    """A progress line or message on stderr (silenced by --quiet), never hard-wrapped (a terminal
    wraps it for the eye, and a log file keeps one line per message), shown literally (names and
    paths in it are not markup)."""
    consoles.stderr.print(visible(text), highlight=False, markup=False, emoji=False, soft_wrap=True)


def emit(report: dict, as_json: bool, tables) -> None:
    """Print ``report`` as JSON on stdout, or its rich tables."""
    if as_json:
        sys.stdout.write(dumps(report) + "\n")
        return
    from ..render.fit import print_tables

    try:
        print_tables(consoles.stdout, tables(report))
    except SystemExit:
        if consoles.stdout.quiet:  # rich's answer to a closed stdout: quiet, then exit 1; ours is a quiet 0
            raise BrokenPipeError from None
        raise


def report_failed_specs(report: dict, check: bool) -> None:
    """Name the step (e) specifications the reported design fails on stderr; with ``check`` exit with
    :data:`EXIT_SPECS_FAILED` then (without, the command evaluated what it was asked to: exit 0)."""
    summary = report.get("specs_summary") or {}
    if summary.get("failed"):
        say(f"{'error' if check else 'note'}: the design fails its specifications: {', '.join(summary['failed'])}"
            + (f" (exit code {EXIT_SPECS_FAILED}, --check)" if check else " (--check makes this exit code 3)"))
        if check:
            raise typer.Exit(EXIT_SPECS_FAILED)


@command(short_help='Everything about one design: theta, modes, D, damped modes, the step (e) specifications.')
@user_errors
def evaluate(
    config_argument: Optional[str] = ConfigArgument,
    config_option: Optional[str] = ConfigOption,
    set_: List[str] = SetOption,
    normalization: Normalization = typer.Option(
        Normalization.stiffness, "--normalization",
        help="Mode normalisation for D: stiffness (the paper's eq. 14) or mass (symmetric D)."),
    check: bool = typer.Option(
        False, "--check", help="Exit with code 3 when the design fails a step (e) specification (for scripts)."),
    pose: Optional[str] = typer.Option(
        None, "--pose", metavar="x=X,rz=RZ",
        help="Evaluate at a moved pose: keys x, y, z (m, COG displacement) and rx, ry, rz (rad, rotation "
             "vector), omitted ones 0, e.g. --pose x=0.1,rz=0.2. Outside the stroke/joint limits is an error."),
    as_json: bool = JsonOption,
    out: Optional[Path] = OutOption,
):
    """Everything about one design: resolved geometry, theta and delta, each joint part's theta,
    the modes and the modal damping matrix D, and the step (e) specifications. A failing
    specification is reported (and named on stderr); the exit code is 0 unless --check is given.
    With --pose, theta, delta, the matrices and the modes at that pose (the model at a moved pose:
    README).

    Example: sspm evaluate case_b --set geometry.alpha=0 --set geometry.beta=0
    """
    from ..reports.evaluate import evaluate_report, near_singular_warning
    from ..render.tables import evaluate_tables
    from ..studies.pose import pose_text

    config_file = open_config(chosen_config(config_argument, config_option))
    cfg = load_config(config_file, set_)
    moved = None if pose is None else parse_pose(pose)
    report = evaluate_report(cfg, normalization.value, moved)
    if moved is not None and report.get("pose_warning"):
        say(f"warning: --pose {pose_text(moved)}: {report['pose_warning']}")
    warning = near_singular_warning(report)
    if warning:
        say(warning)
    if out is not None:
        with run_folder(out, config_file, "", "evaluate.json") as run:
            path = run.final("evaluate.json")
            report["files"] = [str(path)]
            write_json(run.file("evaluate.json"), report)
        if not as_json:
            say_run(run, f"wrote {path}")
    emit(report, as_json, evaluate_tables)
    report_failed_specs(report, check)


@command(short_help='Write a commented starter config.')
@user_errors
def init(
    name: str = typer.Argument(..., metavar="NAME", show_default=False,
                               help="Name of the new design; the file is NAME.yaml unless NAME ends in .yaml "
                                    "(a NAME with folders, rigs/second, writes into them)."),
    out: Optional[Path] = typer.Option(None, "--out", metavar="DIR",
                                       help="Folder to write the file into (default: here)."),
):
    """Write a commented starter config (the paper's Case A with every key explained).

    Example: sspm init my_rig && sspm evaluate my_rig.yaml
    """
    from ..config.load import starter_config_text
    from ..render.output import write_text

    base = "" if name.endswith(("/", os.sep)) else Path(name).name
    stem = base.removesuffix(".yaml") if base.endswith(".yaml") else base.removesuffix(".yml")
    if not stem.strip() or stem in (".", ".."):
        raise ConfigError(f"NAME {name!r}: give the new design a file name, e.g. sspm init my_rig")
    filename = name if name.endswith((".yaml", ".yml")) else f"{name}.yaml"
    path = (out if out is not None else Path(".")) / filename
    try:
        prepare_folder(path.parent)
        if path.exists():
            raise OutputError(f"{path}: already exists; sspm init never overwrites a config, choose another NAME")
        write_text(path, starter_config_text(Path(filename).stem))
    except OutputError:
        raise
    except OSError as exc:  # a read-only folder, a name too long for the file system
        raise OutputError(f"{shorten(path)}: cannot write the config: {exc.strerror or exc}; choose another NAME "
                          f"or --out folder") from None
    say(f"wrote {path}")


@command(short_help='List the bundled configs.')
@user_errors
def configs(as_json: bool = JsonOption):
    """List the bundled configs (usable by bare name from any folder).

    Example: sspm configs && sspm evaluate case_b
    """
    from ..reports.evaluate import bundled_config_summaries
    from ..render.tables import configs_table

    emit({"configs": bundled_config_summaries()}, as_json, lambda report: [configs_table(report)])


@command(short_help='Print the JSON Schema of a config.')
@user_errors
def schema():
    """Print the JSON Schema of a config, for editors' YAML support.

    Example: sspm schema > sspm.schema.json
    """
    from ..config.schema import config_schema

    sys.stdout.write(dumps(config_schema()) + "\n")


class WeightDistribution(str, Enum):
    uniform = "uniform"
    loguniform = "loguniform"


@command(short_help='How robust the decoupling is to unknown joint damping and build tolerances (Fig. 9).')
@user_errors
def tolerance(
    config_argument: Optional[str] = ConfigArgument,
    config_option: Optional[str] = ConfigOption,
    set_: List[str] = SetOption,
    samples: str = typer.Option(
        "1000", "--samples", metavar="N",
        help="Number of random samples, 1 to 20_000_000 (1000, 1_000_000 or 1e6 all work)."),
    seed: int = typer.Option(0, "--seed", metavar="S", help="Random seed; the same seed gives the same samples."),
    weights: Optional[WeightDistribution] = typer.Option(
        None, "--weights",
        help="How each free joint weight is drawn: uniform or loguniform on --weight-range. Without --weights "
             "and --weight-range: the config's tolerance.weights, else uniform on 0:1."),
    weight_range: Optional[str] = typer.Option(
        None, "--weight-range", metavar="LO:HI",
        help="Range of the random weights. Default 0:1 (uniform), 0.01:1 (loguniform, needs LO > 0). theta does "
             "not change when every weight is scaled alike, so only the ratio HI/LO matters."),
    threshold: float = typer.Option(
        15.0, "--threshold", metavar="DEG",
        help="theta at or below this counts as nearly proportional damping (the paper's 15 deg)."),
    compare: Optional[str] = typer.Option(
        None, "--compare", metavar="OTHER_CONFIG",
        help="A second design run on the same draws (same weights and perturbations); --set applies to the "
             "first design only, and the tolerance section of the first config is used for both."),
    as_json: bool = JsonOption,
    out: Optional[Path] = out_option("tolerance/"),
):
    """How robust a design's decoupling is (the paper's Fig. 9): theta for random combinations of the
    joint weights (the limb type's free ones), and with a tolerance: section in the config also for random
    build and payload perturbations. Writes the samples (CSV up to 100_000, NPZ above), a PNG and the report.

    Example: sspm tolerance case_b --samples 1e5 --compare case_a
    """
    from ..render.tables import tolerance_tables
    from ..reports.tolerance import run_summaries, tolerance_report
    from ..studies.tolerance import (MAX_SAMPLES, Draws, check_seed, check_threshold, check_tolerance_applies,
                                     chosen_weight_sampling, run_tolerance_designs)
    from ..render.tolerance_files import TOLERANCE_SUMMARY, write_tolerance_files
    from .options import parse_samples, parse_weight_range

    config = chosen_config(config_argument, config_option)
    draws = Draws(parse_samples(samples, MAX_SAMPLES), check_seed(seed))
    threshold = check_threshold(threshold)
    given_range = parse_weight_range(weight_range)
    config_file = open_config(config)
    cfg = load_config(config_file, set_)
    sampling = chosen_weight_sampling(cfg, weights.value if weights is not None else None, given_range)
    sources = [config_file.stem]
    configs, others = [cfg], ()
    if compare is not None:
        others = (open_config(compare),)
        other = load_config(others[0])
        check_tolerance_applies(cfg.tolerance, other, compare)
        if other.tolerance.items() and other.tolerance != cfg.tolerance:
            say(f"note: the tolerance section of {compare} is not used; both designs get the "
                f"perturbations of {config or 'the first config'}")
        configs.append(other)
        sources.append(others[0].stem)

    runs = run_tolerance_designs(configs, sources, sampling, draws, progress=say)
    report = tolerance_report(runs, threshold)
    for summary in run_summaries(report):
        if not summary["evaluated"]:
            say(f"warning: no sample of {summary['name']} is a buildable machine, so there are no "
                f"statistics; reduce the tolerances")
    with run_folder(out, config_file, "tolerance", TOLERANCE_SUMMARY, others) as folder:
        files = write_tolerance_files(folder, runs, report)
    say_wrote(folder, files)
    emit(report, as_json, tolerance_tables)


@command(short_help='The free response in modal coordinates: what theta does to cross-talk.')
@user_errors
def simulate(
    config_argument: Optional[str] = ConfigArgument,
    config_option: Optional[str] = ConfigOption,
    set_: List[str] = SetOption,
    mode: str = typer.Option(
        "2", "--mode", metavar="K",
        help="The excited mode: 1..6 in the paper's order (1 yaw, 2 y-rx 1, 3 y-rx 2, 4 heave, 5 x-ry 1, "
             "6 x-ry 2) or its label."),
    duration: Optional[float] = typer.Option(
        None, "--duration", metavar="T", help="Simulated time in s. Default: 20 periods of the excited mode."),
    compare: Optional[str] = typer.Option(
        None, "--compare", metavar="OTHER",
        help="A second design, simulated side by side on the same time grid (--set applies to CONFIG only)."),
    compare_set: List[str] = typer.Option(
        [], "--compare-set", metavar="KEY.PATH=VALUE", help="Override a key of OTHER (repeatable)."),
    as_json: bool = JsonOption,
    out: Optional[Path] = out_option("simulate/"),
):
    """Free response of M x'' + B x' + K x = 0 from a unit displacement in one modal coordinate
    (exact, from one eigendecomposition of the state matrix): all six modal coordinates against time and the cross-talk ratio.
    Needs legs.stiffness. Writes simulate.png, response.csv and simulate.json.

    Example: sspm simulate case_a --mode 2 --compare case_a --compare-set geometry.alpha=0
    """
    from ..studies.simulate import parse_mode, simulate_configs
    from ..render.simulate_files import SIMULATE_SUMMARY, write_simulate_files
    from ..render.tables import simulate_table

    config = chosen_config(config_argument, config_option)
    column = parse_mode(mode)
    config_file = open_config(config)
    configs, others = [load_config(config_file, set_)], ()
    if compare is not None:
        others = (open_config(compare),)
        configs.append(load_config(others[0], compare_set))
    elif compare_set:
        raise ConfigError("--compare-set needs --compare OTHER")
    report, times, responses = simulate_configs(configs, column, duration)
    with run_folder(out, config_file, "simulate", SIMULATE_SUMMARY, others) as folder:
        files = write_simulate_files(folder, report, times, responses, column)
    say_wrote(folder, files)
    emit(report, as_json, lambda r: [simulate_table(r)])


class ExportFormat(str, Enum):
    json = "json"
    csv = "csv"
    npz = "npz"


@command(short_help='The matrices a modal-space controller needs.')
@user_errors
def export(
    config_argument: Optional[str] = ConfigArgument,
    config_option: Optional[str] = ConfigOption,
    set_: List[str] = SetOption,
    format_: ExportFormat = typer.Option(ExportFormat.json, "--format", help="The file format: json, csv or npz."),
    as_json: bool = JsonOption,
    out: Optional[Path] = out_option("export/"),
):
    """The matrices a modal-space controller needs (README "Dynamics"): J and its (pseudo-)inverse,
    U and its inverse, Omega, M_d, D, and the transforms from strut length errors to modal coordinates
    and from modal forces to strut forces. Needs legs.stiffness.

    Example: sspm export case_a --format csv --out controller/
    """
    from ..render.controller_files import EXPORT_FILES, EXPORT_SUMMARY, write_controller_files
    from ..reports.export import config_controller_matrices, export_report
    from ..render.tables import export_table

    config_file = open_config(chosen_config(config_argument, config_option))
    header, matrices = config_controller_matrices(load_config(config_file, set_))
    with run_folder(out, config_file, "export", EXPORT_SUMMARY[format_.value], owned=EXPORT_FILES) as folder:
        paths = write_controller_files(folder, format_.value, header, matrices)
    report = export_report(header, format_.value, matrices, paths)
    say_wrote(folder, report["files"])
    emit(report, as_json, lambda r: [export_table(r)])


from ..studies.map_space import PARAMETERS as MAP_PARAMETERS  # noqa: E402  (names and default ranges for --help)

_MAP_PARAMETER_HELP = "; ".join(f"{p.name} {p.default}" + (f" {p.plain_unit}" if p.unit else "")
                                for p in MAP_PARAMETERS.values())


@command("map", short_help='theta over two design parameters (Figs. 3-7): refined optimum, acceptable region.')
@user_errors
def map_(
    config_argument: Optional[str] = ConfigArgument,
    config_option: Optional[str] = ConfigOption,
    set_: List[str] = SetOption,
    params: str = typer.Option(
        ..., "--params", metavar="P1,P2",
        help=f"The two parameters to map, from: {', '.join(MAP_PARAMETERS)}. H only on fixed_H designs, L only "
             f"on fixed_L ones. Default ranges: {_MAP_PARAMETER_HELP}."),
    range_: List[str] = typer.Option(
        [], "--range", metavar="P=LO:HI", help="Override a parameter's range, e.g. --range h=-0.5:0.5 (repeatable)."),
    resolution: str = typer.Option(
        "201", "--resolution", metavar="N|N1xN2", help="Grid points per axis: N for both, or N1xN2."),
    threshold: float = typer.Option(
        10.0, "--threshold", metavar="DEG", help="The acceptable coupling angle: theta <= DEG (the paper's 10 deg)."),
    parts: bool = typer.Option(
        False, "--parts", help="Also theta of each of the five joint parts alone (Figs. 3, 4): a six-panel figure."),
    surface: bool = typer.Option(False, "--surface", help="Also the 3-D surface view (the paper's \"3D map\")."),
    as_json: bool = JsonOption,
    out: Optional[Path] = out_option("map-<P1>-<P2>/"),
):
    """theta over a grid of two design parameters (the paper's Figs. 3-7), every other parameter the
    config's: a heatmap with the acceptable region (theta <= --threshold), the config's design (white)
    and the refined optimum (red), the grid as CSV/NPZ, and a summary. On an (alpha, beta) map theta
    depends on alpha + beta only: the optimum reported is the line alpha + beta = s*. Pose coordinates
    (x, y, z, rx, ry, rz: any two, or one with a design parameter) map theta over the workspace on the
    model at a moved pose, masked outside the stroke/joint limits; the summary gives the largest theta.

    Example: sspm map --params n,h --set geometry.alpha=0 --set geometry.beta=0 --parts --surface
    """
    from ..reports.map import map_report
    from ..studies.map_space import check_params, check_parts, check_points, check_resolution, resolve_ranges
    from ..studies.maps import coupling_map
    from ..render.map_files import MAP_SUMMARY, write_map_files
    from ..render.tables import map_tables
    from .options import parse_range, parse_resolution

    config_file = open_config(chosen_config(config_argument, config_option))
    cfg = load_config(config_file, set_)
    given = [name.strip() for name in params.split(",")]
    if len(given) > 2:
        raise ConfigError(f"--params: give two parameter names separated by a comma, e.g. --params n,h "
                          f"(got {len(given)})")
    names = check_params(cfg, given)
    if len(names) != 2:
        raise ConfigError(f"--params {params}: give two parameter names separated by a comma, e.g. --params n,h")
    ranges = {}
    for text in range_:
        name, low, high = parse_range(text)
        if name in ranges:
            raise ConfigError(f"--range {name}: given twice; give each parameter's range once")
        ranges[name] = (low, high)
    resolve_ranges(cfg, names, ranges)
    shape = check_points(check_resolution(parse_resolution(resolution), 2), parts)
    check_parts(names, parts)
    if not 0 < threshold < 90:
        raise ConfigError(f"--threshold {threshold:g}: give an angle in degrees between 0 and 90")
    folder = run_folder(out, config_file, f"map-{names[0]}-{names[1]}", MAP_SUMMARY)

    prefetch("scipy.optimize", "sspm_cli.render.map_plot")  # needed after the grid: refinement, figures
    total = shape[0] * shape[1]
    announce = total > 1_000_000 and not consoles.stderr.quiet
    if announce and not consoles.stderr.is_terminal:  # no live bar into a file or pipe: one line instead
        say(f"map: evaluating {total:,} designs ...")
    if announce and consoles.stderr.is_terminal:
        from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

        with Progress(TextColumn("map"), BarColumn(), TextColumn("{task.completed:,}/{task.total:,} designs"),
                      TimeRemainingColumn(), console=consoles.stderr, transient=True) as bar:
            task = bar.add_task("map", total=total)
            result = coupling_map(cfg, names, ranges, shape, parts=parts,
                                  progress=lambda done, _: bar.update(task, completed=done))
    else:
        result = coupling_map(cfg, names, ranges, shape, parts=parts)
    if result.masked == result.points:
        say("warning: every grid point is masked (no machine exists there); change --range")
    report = map_report(result, threshold)
    with folder:
        details = write_map_files(folder, result, report, parts, surface)
    say_run(folder, f"wrote {len(details)} files into {folder.folder}")
    emit(report, as_json, map_tables)


@command(short_help="The paper's design procedure (a)-(e): from a given machine and payload to a better one.")
@user_errors
def optimize(
    config_argument: Optional[str] = ConfigArgument,
    config_option: Optional[str] = ConfigOption,
    set_: List[str] = SetOption,
    as_json: bool = JsonOption,
    out: Optional[Path] = out_option(""),
):
    """The paper's design procedure (section 5.2), steps (a)-(e): (c) theta over (n, h) at alpha = beta = 0,
    h free and h held, refined; (d) the optimal line alpha + beta = s*, split by a step (e) criterion;
    (e) the specifications, and while one fails, theta minimised with the failing ones as constraints.
    Settings in the config's optimize: section (README). Writes the optimised design as a config that
    sspm evaluate loads, the two maps, a drawing of the start and final designs and a JSON summary.
    Exit code 3 when no design meets every specification.

    Example: sspm optimize case_a --set optimize.h=free --out my_run/
    """
    from ..config.load import apply_overrides
    from ..studies.optimize import run_optimize
    from ..render.optimize_files import OPTIMIZE_SUMMARY, optimised_config_path, write_optimize_files
    from ..reports.optimize import optimised_config, optimize_report
    from ..reports.evaluate import evaluate_report
    from ..render.optimize_tables import optimize_tables

    config_file = open_config(chosen_config(config_argument, config_option))
    cfg = load_config(config_file, set_)
    raw = apply_overrides(config_file.raw, set_)  # the data the optimised config is a copy of
    folder = run_folder(out, config_file, "optimize", OPTIMIZE_SUMMARY)
    say(f"optimize {cfg.display_name}: steps (a)-(e) of section 5.2")
    run = run_optimize(cfg, progress=say)

    text, final = optimised_config(run, raw, config_file.source, optimised_config_path(folder))
    report = optimize_report(run, evaluate_report(cfg), final)
    say(f"step (e): {report['search']['guarantee']}")  # the guarantee is the report's words
    with folder:
        details = write_optimize_files(folder, run, report, text)
    say(f"theta {report['theta_start_deg']:.4g} deg -> {report['theta_final_deg']:.4g} deg; "
        f"{report['verdict']}; {run.seconds:.1f} s")
    say_run(folder, f"wrote {len(details)} files into {folder.folder}")
    emit(report, as_json, optimize_tables)
    if not run.specs_ok:
        raise typer.Exit(EXIT_SPECS_FAILED)


def _sweep_count(text: str, option: str) -> int:
    """A whole number from ``1000``, ``1_000`` or ``1e3``."""
    try:
        value = float(text.replace("_", ""))
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value == int(value)):
        raise ConfigError(f"{option} {text}: expected a whole number, for example 1000 or 1e4")
    return int(value)


def _sweep_key(text: str, sobol: bool):
    """``--param KEY=LO:HI:N`` (a grid) or ``KEY=LO:HI`` (with --samples) -> a SweepKey."""
    from ..studies.sweep import SweepKey

    key, sep, span = text.partition("=")
    parts = span.split(":")
    example = "--param geometry.n=0.3:1" if sobol else "--param geometry.n=0.3:1:31"
    form = "KEY=LO:HI (with --samples)" if sobol else "KEY=LO:HI:N"
    try:
        if not sep or not key.strip() or len(parts) != (2 if sobol else 3):
            raise ValueError
        low, high = float(parts[0]), float(parts[1])
        count = None if sobol else _sweep_count(parts[2], f"--param {key.strip()}=...:")
    except ValueError:
        raise ConfigError(f"--param {text}: expected {form}, for example {example}") from None
    return SweepKey(key.strip(), low, high, count)


@command(short_help="theta and the step (e) specs over many design keys at once, on Dask: a Parquet dataset and Pareto fronts.")
@user_errors
def sweep(
    config_argument: Optional[str] = ConfigArgument,
    config_option: Optional[str] = ConfigOption,
    set_: List[str] = SetOption,
    param: List[str] = typer.Option(
        [], "--param", metavar="KEY=LO:HI[:N]",
        help="A numeric config key and its range (repeatable): KEY=LO:HI:N for a grid of N points, KEY=LO:HI "
             "with --samples. Any numeric key: geometry.n, geometry.h, geometry.alpha, payload.mass, "
             "payload.inertia.0 (Ixx), damping.weights.1 (w2: list entries count from 0), struts, limits.stroke, ..."),
    samples: Optional[str] = typer.Option(
        None, "--samples", metavar="N", help="A scrambled Sobol design of N points instead of a grid (a power of 2 "
                                             "keeps Sobol's balance)."),
    seed: int = typer.Option(0, "--seed", metavar="S", help="Seed of the Sobol design."),
    specs: bool = typer.Option(False, "--specs", help="Also every step (e) quantity and its margin; feasible then "
                                                      "means meeting every spec of the config."),
    pareto: Optional[str] = typer.Option(
        None, "--pareto", metavar="OBJ,OBJ[,...]",
        help="Objectives of the Pareto front among the feasible designs, e.g. theta,workspace_volume. theta and "
             "delta are minimised, a spec's quantity maximised (at least) or minimised (at most); OBJ:min or "
             "OBJ:max to choose (swept keys, manipulability)."),
    scheduler: Optional[str] = typer.Option(
        None, "--scheduler", metavar="ADDRESS",
        help="Run on an existing Dask cluster (e.g. tcp://host:8786 of `dask scheduler`); default: a local "
             "cluster on this machine."),
    workers: Optional[int] = typer.Option(
        None, "--workers", metavar="N", help="Workers of the local cluster (default: the machine's cores); 0: in "
                                             "this process, without a cluster."),
    chunk_size: Optional[str] = typer.Option(
        None, "--chunk-size", metavar="N",
        help="Designs per chunk (default 4096, with --specs 64; memory per worker grows with it: about 4 MB a "
             "design with --specs)."),
    yes: bool = typer.Option(False, "--yes", help="Run a sweep of more than 1_000_000 designs."),
    as_json: bool = JsonOption,
    out: Optional[Path] = out_option("sweep/"),
):
    """Sweep many config keys at once: every design a full config (validated; invalid ones are rows with
    feasible = false and the reason), evaluated in chunks on Dask (a local cluster, or --scheduler).
    Writes a Parquet dataset (one row per design), the Pareto designs as CSV and PNG, and sweep.json.
    Re-running the same command into the same --out resumes: finished chunks are kept and skipped.

    Example: sspm sweep case_a --param geometry.n=0.3:1:31 --param geometry.h=-0.6:0.2:21 --specs --pareto theta,workspace_volume
    """
    from ..studies.sweep import CONFIRM_DESIGNS, SweepError, objective, plan_sweep
    from ..studies.sweep_dask import dask_client, require_sweep_extra
    from ..render.sweep_files import SweepFolder, sweep_into
    from ..render.tables import sweep_tables

    require_sweep_extra()
    config_file = open_config(chosen_config(config_argument, config_option))
    if not param:
        raise ConfigError("--param: give at least one key to sweep, for example --param geometry.n=0.3:1:31")
    count = None if samples is None else _sweep_count(samples, "--samples")
    keys = [_sweep_key(text, count is not None) for text in param]
    cfg = load_config(config_file, set_)
    size = None if chunk_size is None else _sweep_count(chunk_size, "--chunk-size")
    plan = plan_sweep(cfg, keys, samples=count, seed=seed, chunk_size=size, specs=specs)
    objectives = []
    for text in (pareto.split(",") if pareto else []):
        name, _, sense = text.strip().partition(":")
        objectives.append(objective(plan, name, sense or None))
    if pareto is not None and len(objectives) < 2:
        raise SweepError(f"--pareto {pareto}: give two or more objectives separated by commas, e.g. theta,delta")
    if plan.designs > CONFIRM_DESIGNS and not yes:
        raise SweepError(f"{plan.designs:,} designs is more than {CONFIRM_DESIGNS:,}".replace(",", "_")
                         + f" ({plan.chunks:,} chunks): add --yes to run it")
    if workers is not None and scheduler is not None:
        raise ConfigError(f"--workers {workers}: sizes the local cluster; with --scheduler the cluster's own "
                          f"workers run the chunks, so leave --workers out")
    if workers is not None and workers < 0:
        raise ConfigError(f"--workers {workers}: give N >= 1 local workers, or 0 to run in this process")
    # checked, not yet created: nothing is written before the cluster is reached
    store = SweepFolder.check(out if out is not None else Path("sspm-out") / config_file.stem / "sweep", plan)
    folder = store.folder
    # a cluster only when there is work to share: one chunk or none runs here (the same numbers)
    local = workers == 0 or (scheduler is None and len(store.pending()) <= 1)

    def execute(client, progress):
        return sweep_into(folder, plan, objectives, client=client, progress=progress, name=cfg.display_name)

    def with_progress(client):
        say(f"sweep {cfg.display_name}: {plan.designs:,} designs in {plan.chunks:,} chunks into {folder}")
        if consoles.stderr.quiet or not consoles.stderr.is_terminal:
            return execute(client, None)
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

        with Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(), TextColumn("chunks"),
                      TimeRemainingColumn(), console=consoles.stderr, transient=True) as bar:
            task = bar.add_task("sweep", total=None)
            return execute(client, lambda done, total: bar.update(task, completed=done, total=total))

    try:
        if local:
            report, _ = with_progress(None)
        else:
            with dask_client(scheduler, workers) as client:
                report, _ = with_progress(client)
    except KeyboardInterrupt:
        done = plan.chunks - len(SweepFolder(folder, plan).pending())
        consoles.errors.print(f"interrupted: {done:,} of {plan.chunks:,} chunks are stored in {folder}; run the same "
                     f"command again to resume", highlight=False, soft_wrap=True)
        raise typer.Exit(EXIT_INTERRUPTED) from None
    say(f"{report['chunks_run']:,} chunks run, {report['chunks_skipped']:,} already done; "
        f"{report['feasible']:,} of {report['designs']:,} designs feasible; wrote {len(report['files'])} files into "
        f"{folder}")
    emit(report, as_json, sweep_tables)


def main(argv: Optional[List[str]] = None) -> int:
    """Run ``sspm`` on ``argv`` (default: the process's own arguments) and return its exit code.

    Each call builds its own consoles, so calls in one process (the tests) do not share
    ``--quiet`` or ``--no-color``.
    """
    global _main_flags
    argv = sys.argv[1:] if argv is None else list(argv)
    # --quiet and --no-color are global: accept them after the command name too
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
    _main_flags = flags
    _configure_consoles(False, False)
    try:
        # not standalone: a command-line error comes back here as an exception, to be one line
        code = app(args=kept, prog_name="sspm", standalone_mode=False)
    except typer.TyperException as exc:  # a usage error: unknown option, bad value, missing argument
        context = getattr(exc, "ctx", None)
        command = context.command_path if context is not None else "sspm"
        text = exc.format_message() if hasattr(exc, "format_message") else str(exc)
        print_error(f"{text} (see {command} --help)")
        return EXIT_BAD_INPUT
    except (typer.Abort, KeyboardInterrupt):  # Ctrl-C before a command started
        interrupted("sspm")
        return EXIT_INTERRUPTED
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else int(exc.code is not None)
    finally:
        _main_flags = {name: False for name in GLOBAL_FLAGS.values()}
    return code if isinstance(code, int) else 0
