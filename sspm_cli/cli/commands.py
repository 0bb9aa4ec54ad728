"""The ``sspm`` command line: parse, call, render.  No physics here."""

from __future__ import annotations

import functools
import math
import sys
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import List, Optional

import typer
from rich.console import Console
from rich.markup import escape

from .. import __version__
from ..config.load import ConfigError, OverrideError, load_config
from ..render.output import OutputError, dumps, prepare_folder, write_json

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
        colour = {"no_color": True} if no_color else {}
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
            message = f"--set {exc}" if isinstance(exc, OverrideError) else str(exc)
            # escaped: messages quote values like [min, max], which are not markup
            consoles.errors.print(f"[bold red]error:[/] {escape(message)}", highlight=False, soft_wrap=True, markup=True)
            raise typer.Exit(EXIT_BAD_INPUT) from None
        except KeyboardInterrupt:
            consoles.errors.print(f"interrupted: sspm {function.__name__} did not finish; every file already in place "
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
ConfigOption = typer.Option(
    None, "--config", metavar="CONFIG", help="The design (same as the CONFIG argument). Default: case_a.")


def out_option(default: str):
    """``--out`` of a command that writes into ``sspm-out/<config name>/<default>`` unless told."""
    return typer.Option(None, "--out", help=f"Folder for the files. Default: sspm-out/<config name>/{default} here.")


def chosen_config(argument: Optional[str], option: Optional[str]) -> Optional[str]:
    """The config given as the CONFIG argument or as --config (both only when they name the same)."""
    if argument is not None and option is not None and argument != option:
        raise ConfigError(f"two configs given ({argument} and --config {option}): give one")
    return argument if argument is not None else option


def config_stem(config: Optional[str]) -> str:
    """The file stem of the config ``config`` names (``case_a`` when none is given)."""
    from ..config.load import find_config

    return Path(find_config(config)).stem


def result_folder(out: Optional[Path], config: Optional[str], subfolder: str = "") -> Path:
    """The folder a command writes into, created: ``--out``, else ``sspm-out/<config file
    stem>/<subfolder>`` in the working directory."""
    return prepare_folder(out if out is not None else Path("sspm-out") / config_stem(config) / subfolder)


def say(text: str) -> None:
    """A progress line or message on stderr (silenced by --quiet)."""
    consoles.stderr.print(text, highlight=False)


def say_wrote(paths) -> None:
    say(f"wrote {', '.join(str(path) for path in paths)}")


def emit(report: dict, as_json: bool, tables) -> None:
    """Print ``report`` as JSON on stdout, or its rich tables."""
    if as_json:
        sys.stdout.write(dumps(report) + "\n")
        return
    for table in tables(report):
        consoles.stdout.print(table)


def exit_on_failed_specs(report: dict) -> None:
    """Exit with :data:`EXIT_SPECS_FAILED` when the reported design fails a step (e) specification."""
    summary = report.get("specs_summary") or {}
    if summary.get("failed"):
        consoles.stderr.print(f"the design fails its specifications: {', '.join(summary['failed'])} "
                     f"(exit code {EXIT_SPECS_FAILED})", soft_wrap=True, highlight=False)
        raise typer.Exit(EXIT_SPECS_FAILED)


def parse_pose(text: str) -> tuple[float, ...]:
    """``"x=0.1,rz=0.2"`` -> the six pose coordinates (x, y, z, rx, ry, rz), omitted ones 0."""
    from ..model.workspace import AXES
    from ..studies.pose import PoseInputError

    values = dict.fromkeys(AXES, 0.0)
    seen = set()
    for item in text.split(","):
        key, sep, value = (part.strip() for part in item.partition("="))
        if not sep or key not in AXES:
            raise PoseInputError(f"--pose {text}: expected KEY=VALUE pairs with keys {', '.join(AXES)} "
                                 "(m, rad), for example --pose x=0.1,rz=0.2")
        if key in seen:
            raise PoseInputError(f"--pose {text}: {key} given twice; give each coordinate once")
        seen.add(key)
        try:
            number = float(value)
        except ValueError:
            number = float("nan")
        if not math.isfinite(number):
            raise PoseInputError(f"--pose {text}: {key}={value} is not a finite number")
        values[key] = number
    return tuple(values.values())


@app.command()
@user_errors
def evaluate(
    config: Optional[str] = ConfigArgument,
    set_: List[str] = SetOption,
    normalization: Normalization = typer.Option(
        Normalization.stiffness, "--normalization",
        help="Mode normalisation for D: stiffness (the paper's eq. 14, default) or mass (symmetric D)."),
    pose: Optional[str] = typer.Option(
        None, "--pose", metavar="x=X,rz=RZ",
        help="Evaluate at a moved pose: keys x, y, z (m, COG displacement) and rx, ry, rz (rad, rotation "
             "vector), omitted ones 0, e.g. --pose x=0.1,rz=0.2. Outside the stroke/joint limits is an error."),
    as_json: bool = JsonOption,
    out: Optional[Path] = OutOption,
):
    """Everything about one design: resolved geometry, theta and delta, each joint part's theta,
    the modes and the modal damping matrix D, and the step (e) specifications (exit code 3 when one
    fails). With --pose, theta, delta, the matrices and the modes at that pose (the model at a moved
    pose: README).

    Example: sspm evaluate case_b --set geometry.alpha=0 --set geometry.beta=0
    """
    from ..reports.evaluate import evaluate_config
    from ..render.tables import evaluate_tables

    cfg = load_config(config, set_)
    report = evaluate_config(cfg, normalization.value, None if pose is None else parse_pose(pose))
    if report.get("pose_warning"):
        say(f"warning: {report['pose_warning']}")
    if out is not None:
        folder = prepare_folder(out)
        path = write_json(folder / "evaluate.json", report)
        report["files"] = [str(path)]
        if not as_json:
            consoles.stderr.print(f"wrote {path}")
    emit(report, as_json, evaluate_tables)
    exit_on_failed_specs(report)


@app.command()
@user_errors
def init(
    name: str = typer.Argument(..., help="Name of the new design; the file is NAME.yaml unless NAME ends in .yaml."),
    out: Optional[Path] = typer.Option(None, "--out", help="Folder to write the file into (default: here)."),
):
    """Write a commented starter config (the paper's Case A with every key explained).

    Example: sspm init my_rig && sspm evaluate my_rig.yaml
    """
    from ..config.load import starter_config_text
    from ..render.output import write_text

    filename = name if name.endswith((".yaml", ".yml")) else f"{name}.yaml"
    folder = prepare_folder(out) if out is not None else Path(".")
    path = folder / Path(filename).name
    if path.exists():
        raise OutputError(f"{path}: already exists; sspm init never overwrites a config, choose another NAME")
    write_text(path, starter_config_text(Path(filename).stem))
    consoles.stderr.print(f"wrote {path}")


@app.command()
@user_errors
def configs(as_json: bool = JsonOption):
    """List the bundled configs (usable by bare name from any folder).

    Example: sspm configs && sspm evaluate case_b
    """
    from ..reports.evaluate import bundled_config_summaries
    from ..render.tables import configs_table

    emit({"configs": bundled_config_summaries()}, as_json, lambda report: [configs_table(report)])


@app.command()
def schema():
    """Print the JSON Schema of a config, for editors' YAML support.

    Example: sspm schema > sspm.schema.json
    """
    from ..config.schema import config_schema

    sys.stdout.write(dumps(config_schema()) + "\n")


class WeightDistribution(str, Enum):
    uniform = "uniform"
    loguniform = "loguniform"


@app.command()
@user_errors
def tolerance(
    config_argument: Optional[str] = ConfigArgument,
    config_option: Optional[str] = ConfigOption,
    set_: List[str] = SetOption,
    samples: str = typer.Option(
        "1000", "--samples", metavar="N",
        help="Number of random samples, 1 to 20_000_000 (1000, 1_000_000 or 1e6 all work)."),
    seed: int = typer.Option(0, "--seed", metavar="S", help="Random seed; the same seed gives the same samples."),
    weights: WeightDistribution = typer.Option(
        WeightDistribution.uniform, "--weights",
        help="How each free joint weight is drawn: uniform (default) or loguniform on --weight-range."),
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
    from ..studies.tolerance import (Draws, check_seed, check_threshold, check_tolerance_applies, design_summaries,
                                     parse_samples, parse_weight_range, run_tolerance_designs, tolerance_report)
    from ..render.tolerance_files import write_tolerance_files

    config = chosen_config(config_argument, config_option)
    draws = Draws(parse_samples(samples), check_seed(seed))
    threshold = check_threshold(threshold)
    sampling = parse_weight_range(weight_range, weights.value)
    cfg = load_config(config, set_)
    sources = [config_stem(config)]
    configs = [cfg]
    if compare is not None:
        other = load_config(compare)
        check_tolerance_applies(cfg.tolerance, other, f"--compare {compare}")
        if other.tolerance.items() and other.tolerance != cfg.tolerance:
            say(f"note: the tolerance section of {compare} is not used; both designs get the "
                f"perturbations of {config or 'the first config'}")
        configs.append(other)
        sources.append(config_stem(compare))

    runs = run_tolerance_designs(configs, sources, sampling, draws, progress=say)
    report = tolerance_report(runs, threshold)
    for summary in design_summaries(report):
        if not summary["evaluated"]:
            say(f"warning: no sample of {summary['name']} is a buildable machine, so there are no "
                f"statistics; reduce the tolerances")
    say_wrote(write_tolerance_files(result_folder(out, config, "tolerance"), runs, report))
    emit(report, as_json, tolerance_tables)


@app.command()
@user_errors
def simulate(
    config: Optional[str] = ConfigArgument,
    set_: List[str] = SetOption,
    mode: str = typer.Option(
        "2", "--mode", metavar="K",
        help="The excited mode: 1..6 in the paper's order (1 yaw, 2 y-rx 1, 3 y-rx 2, 4 heave, 5 x-ry 1, "
             "6 x-ry 2) or its label. Default: 2."),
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
    (exact matrix exponential): all six modal coordinates against time and the cross-talk ratio.
    Needs legs.stiffness. Writes simulate.png, response.csv and simulate.json.

    Example: sspm simulate case_a --mode 2 --compare case_a --compare-set geometry.alpha=0
    """
    from ..studies.simulate import parse_mode, simulate_configs
    from ..render.simulate_files import write_simulate_files
    from ..render.tables import simulate_table

    column = parse_mode(mode)
    configs = [load_config(config, set_)]
    if compare is not None:
        configs.append(load_config(compare, compare_set))
    elif compare_set:
        raise ConfigError("--compare-set needs --compare OTHER")
    report, times, responses = simulate_configs(configs, column, duration)
    say_wrote(write_simulate_files(result_folder(out, config, "simulate"), report, times, responses, column))
    emit(report, as_json, lambda r: [simulate_table(r)])


class ExportFormat(str, Enum):
    json = "json"
    csv = "csv"
    npz = "npz"


@app.command()
@user_errors
def export(
    config: Optional[str] = ConfigArgument,
    set_: List[str] = SetOption,
    format_: ExportFormat = typer.Option(ExportFormat.json, "--format", help="json (default), csv or npz."),
    as_json: bool = JsonOption,
    out: Optional[Path] = out_option("export/"),
):
    """The matrices a modal-space controller needs (README "Dynamics"): J and its (pseudo-)inverse,
    U and its inverse, Omega, M_d, D, and the transforms from strut length errors to modal coordinates
    and from modal forces to strut forces. Needs legs.stiffness.

    Example: sspm export case_a --format csv --out controller/
    """
    from ..render.controller_files import write_controller_files
    from ..studies.controller import config_controller_matrices, export_report
    from ..render.tables import export_table

    header, matrices = config_controller_matrices(load_config(config, set_))
    paths = write_controller_files(result_folder(out, config, "export"), format_.value, header, matrices)
    report = export_report(header, format_.value, matrices, paths)
    say_wrote(report["files"])
    emit(report, as_json, lambda r: [export_table(r)])


from ..studies.maps import PARAMETERS as MAP_PARAMETERS  # noqa: E402  (names and default ranges for --help)

_MAP_PARAMETER_HELP = "; ".join(f"{p.name} {p.default}" + (f" {p.plain_unit}" if p.unit else "")
                                for p in MAP_PARAMETERS.values())


@app.command("map")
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
        "201", "--resolution", metavar="N|N1xN2", help="Grid points per axis: N for both, or N1xN2. Default: 201."),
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
    from ..studies.maps import (MapInputError, check_params, check_parts, check_points, coupling_map, map_report,
                                parse_range, parse_resolution, refine_map, resolve_ranges)
    from ..render.map_files import write_map_files
    from ..render.tables import map_tables

    config = chosen_config(config_argument, config_option)
    cfg = load_config(config, set_)
    names = check_params(cfg, [name.strip() for name in params.split(",")])
    if len(names) != 2:
        raise MapInputError(f"--params {params}: give two parameter names separated by a comma, e.g. --params n,h")
    ranges = {}
    for text in range_:
        name, low, high = parse_range(text)
        if name in ranges:
            raise MapInputError(f"--range {name}: given twice; give each parameter's range once")
        ranges[name] = (low, high)
    resolve_ranges(cfg, names, ranges)
    shape = check_points(parse_resolution(resolution, 2), parts)
    check_parts(names, parts)
    if not 0 < threshold < 90:
        raise MapInputError(f"--threshold {threshold:g}: give an angle in degrees between 0 and 90")
    folder = result_folder(out, config, f"map-{names[0]}-{names[1]}")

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
    report = map_report(result, refine_map(result), threshold)
    details = write_map_files(folder, result, report, parts, surface)
    say(f"wrote {len(details)} files into {folder}")
    emit(report, as_json, map_tables)


@app.command()
@user_errors
def optimize(
    config: Optional[str] = ConfigArgument,
    set_: List[str] = SetOption,
    as_json: bool = JsonOption,
    out: Optional[Path] = out_option(""),
):
    """The paper's design procedure (section 5.2), steps (a)-(e): (c) theta over (n, h) at alpha = beta = 0,
    h free and h held, refined; (d) the optimal line alpha + beta = s*, split by a step (e) criterion;
    (e) the specifications, and while one fails, theta minimised with the failing ones as constraints.
    Settings in the config's optimize: section (README). Writes the optimised design as a config that
    sspm evaluate loads, the two maps, a before/after drawing and a JSON summary. Exit code 3 when no
    design meets every specification.

    Example: sspm optimize case_a --set optimize.h=free --out my_run/
    """
    from ..config.load import apply_overrides, find_config, read_config_data
    from ..studies.optimize import run_optimize
    from ..render.optimize_files import optimised_config_path, write_optimize_files
    from ..reports.optimize import optimised_config, optimize_report
    from ..reports.evaluate import evaluate_config
    from ..render.tables import optimize_tables

    cfg = load_config(config, set_)
    raw, source = read_config_data(config)
    raw = apply_overrides(raw, set_)  # the data the optimised config is a copy of
    folder = result_folder(out, config)
    say(f"optimize {cfg.display_name}: steps (a)-(e) of section 5.2")
    run = run_optimize(cfg, progress=say)

    yaml_path = optimised_config_path(folder, Path(find_config(config)))
    text, final = optimised_config(run, raw, source, yaml_path)
    report = optimize_report(run, evaluate_config(cfg), final)
    details = write_optimize_files(folder, run, report, yaml_path, text)
    say(f"theta {report['theta_start_deg']:.4g} deg -> {report['theta_final_deg']:.4g} deg; "
        f"{report['verdict']}; {run.seconds:.1f} s")
    say(f"wrote {len(details)} files into {folder}")
    emit(report, as_json, optimize_tables)
    if not run.specs_ok:
        raise typer.Exit(EXIT_SPECS_FAILED)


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
        app(args=kept, prog_name="sspm")  # standalone: always ends in SystemExit
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else int(exc.code is not None)
    finally:
        _main_flags = {name: False for name in GLOBAL_FLAGS.values()}
    return 0
