"""Command-line options: the declarations several commands share (the config a command is given,
``--json``, ``--out``), option values as text in and typed study arguments out, and the one-line
messages that name the options.

The studies raise :class:`~sspm_cli.config.load.InputError` naming a parameter (``ranges``,
``samples``, ...); :data:`OPTION_FLAGS` spells each as the option that gives it, so every ``--flag``
word of a message is written here, in the CLI.
"""

from __future__ import annotations

import inspect
import math
from pathlib import Path
from typing import TYPE_CHECKING, List, Optional

import typer

from ..config.load import ConfigError, ConfigFile, InputError, OverrideError, load_config, open_config
from ..config.text import shorten
from ..render.output import RunFolder

if TYPE_CHECKING:
    from ..config.schema import Config
    from ..studies.sweep import SweepKey

#: The option that gives each study parameter (and each input a message points at).
OPTION_FLAGS = {
    "params": "--params", "ranges": "--range", "resolution": "--resolution", "parts": "--parts",
    "samples": "--samples", "seed": "--seed", "weights": "--weights", "weight_range": "--weight-range",
    "threshold": "--threshold", "config": "--config", "compare": "--compare", "mode": "--mode",
    "duration": "--duration", "pose": "--pose", "overrides": "--set", "compare_overrides": "--compare-set",
    "spec": "--spec", "values": "--spec",
    "scheduler": "--scheduler",
}


def error_line(exc: Exception) -> str:
    """The one line a bad input shows on the command line: a study's parameters spelled as options, an
    override behind ``--set``."""
    if isinstance(exc, InputError):
        return exc.message(OPTION_FLAGS)
    if isinstance(exc, OverrideError):
        return f"--set {exc}"
    return str(exc)


def parse_range(text: str) -> tuple[str, float, float]:
    """``--range P=lo:hi`` -> (P, lo, hi)."""
    name, sep, span = text.partition("=")
    low, sep2, high = span.partition(":")
    try:
        if not (sep and sep2):
            raise ValueError
        return name.strip(), float(low), float(high)
    except ValueError:
        raise ConfigError(f"--range {shorten(text, 80)}: expected P=lo:hi, for example --range n=0.2:1 "
                          f"or --range h=-0.8:0.8") from None


def parse_resolution(text: str) -> int | tuple[int, ...]:
    """``--resolution 201`` (every axis) or ``301x101`` (one count per axis, each >= 2)."""
    try:
        counts = tuple(int(part) for part in text.lower().split("x"))
    except ValueError:
        raise ConfigError(f"--resolution {text}: expected N or N1xN2, for example 201 or 401x201") from None
    if len(counts) > 2 or any(count < 2 for count in counts):
        raise ConfigError(f"--resolution {text}: give N or N1xN2 with every N >= 2")
    return counts[0] if len(counts) == 1 else counts


def parse_samples(text: str, limit: int) -> int:
    """``--samples`` from ``1000``, ``1_000_000`` or ``1e6``, between 1 and ``limit``."""
    try:
        value = float(text.replace("_", "")) if any(c in text.lower() for c in ".e") else int(text.replace("_", ""))
    except ValueError:
        raise ConfigError(f"--samples {text}: expected a whole number, for example 1000 or 1e6") from None
    if not (math.isfinite(value) and value == int(value)):
        raise ConfigError(f"--samples {text}: expected a whole number, for example 1000 or 1e6")
    if not 1 <= value <= limit:
        raise ConfigError(f"--samples {text}: give 1 to {limit:,} samples".replace(",", "_"))
    return int(value)


def parse_weight_range(text: str | None) -> tuple[float, float] | None:
    """``--weight-range lo:hi`` -> (lo, hi); None when not given (the distribution's default)."""
    if text is None:
        return None
    parts = text.split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        return float(parts[0]), float(parts[1])
    except ValueError:
        raise ConfigError(f"--weight-range {text}: expected lo:hi, two numbers, for example 0:1") from None


def parse_pose(text: str) -> tuple[float, ...]:
    """``--pose x=0.1,rz=0.2`` -> the six pose coordinates (x, y, z, rx, ry, rz), omitted ones 0."""
    from ..labels import AXES

    values = dict.fromkeys(AXES, 0.0)
    seen = set()
    for item in text.split(","):
        key, sep, value = (part.strip() for part in item.partition("="))
        if not sep or key not in AXES:
            raise ConfigError(f"--pose {text}: expected KEY=VALUE pairs with keys {', '.join(AXES)} "
                              "(m, rad), for example --pose x=0.1,rz=0.2")
        if key in seen:
            raise ConfigError(f"--pose {text}: {key} given twice; give each coordinate once")
        seen.add(key)
        try:
            number = float(value)
        except ValueError:
            number = float("nan")
        if not math.isfinite(number):
            raise ConfigError(f"--pose {text}: {key}={value} is not a finite number")
        values[key] = number
    return tuple(values.values())


def parse_ranges(texts: list[str]) -> dict[str, tuple[float, float]]:
    """Every ``--range P=lo:hi`` -> ``{P: (lo, hi)}``, each parameter once."""
    ranges = {}
    for text in texts:
        name, low, high = parse_range(text)
        if name in ranges:
            raise ConfigError(f"--range {name}: given twice; give each parameter's range once")
        ranges[name] = (low, high)
    return ranges


def parse_count(text: str, option: str) -> int:
    """A whole number from ``1000``, ``1_000`` or ``1e3`` (``option``: how the message names it)."""
    try:
        value = float(text.replace("_", ""))
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value == int(value)):
        raise ConfigError(f"{option} {text}: expected a whole number, for example 1000 or 1e4")
    return int(value)


def parse_sweep_key(text: str, sobol: bool) -> SweepKey:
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
        count = None if sobol else parse_count(parts[2], f"--param {key.strip()}=...:")
    except ValueError:
        raise ConfigError(f"--param {text}: expected {form}, for example {example}") from None
    return SweepKey(key.strip(), low, high, count)


# ---------------------------------------------------------------------------------------------
# the options several commands declare alike

def check_cluster_options(scheduler: Optional[str], workers: Optional[int], work: str) -> None:
    """``--scheduler`` and ``--workers`` of a command that runs ``work`` on Dask: not both (the
    cluster's own workers do the work), ``--workers`` >= 0, and a malformed address refused before
    anything is written."""
    if workers is not None and scheduler is not None:
        raise ConfigError(f"--workers {workers}: sizes the local cluster; with --scheduler the cluster's own "
                          f"workers {work}, so leave --workers out")
    if scheduler is not None:
        from ..studies.sweep_dask import scheduler_address

        scheduler_address(scheduler)
    if workers is not None and workers < 0:
        raise ConfigError(f"--workers {workers}: give N >= 1 local workers, or 0 to run in this process")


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


def _out_path(text: str) -> Path:
    """``--out``: an empty folder name is refused (it is not the current folder; that is ``.``)."""
    if not text.strip():
        raise typer.BadParameter("the folder name is empty; give a folder (--out . for the current one)")
    return Path(text)


JsonOption = typer.Option(False, "--json", help="Print one JSON object on stdout instead of tables.")
OutOption = typer.Option(None, "--out", metavar="DIR", parser=_out_path, help="Folder to write result files into.")


def out_option(default: str):
    """``--out`` of a command that writes into ``sspm-out/<config name>/<default>`` unless told."""
    return typer.Option(None, "--out", metavar="DIR", parser=_out_path,
                        help=f"Folder for the files. Default: sspm-out/<config name>/{default} here.")


def run_folder(out: Optional[Path], config: ConfigFile, subfolder: str, summary: Optional[str],
               others: tuple = (), owned: tuple = ()) -> RunFolder:
    """Where a command's run goes (:class:`~sspm_cli.render.output.RunFolder`): ``--out``, else
    ``sspm-out/<config file stem>/<subfolder>`` in the working directory (an optimised design's:
    ``<run>_optimised``, ``ConfigFile.folder_name``); the input configs
    (``config`` and ``others``) are never written over."""
    folder = out if out is not None else Path("sspm-out") / config.folder_name / subfolder
    return RunFolder(folder, summary, protected=[config.path] + [other.path for other in others], owned=owned)


def chosen_config(argument: Optional[str], option: Optional[str]) -> Optional[str]:
    """The config given as the CONFIG argument or as --config (both only when they name the same)."""
    if argument is not None and option is not None and argument != option:
        raise ConfigError(f"two configs given ({argument} and --config {option}): give one")
    return argument if argument is not None else option


class ConfigInput:
    """The design a command is given: the CONFIG argument or ``--config`` (one of them) and the
    ``--set`` overrides.  A command declares it once, ``config: ConfigInput = CONFIG``; two different
    configs are refused at once, and the config is opened and loaded when the command first asks, so
    that the command's checks of its other options may come first."""

    #: The parameters typer sees for it, in their order on the command line and in --help.
    PARAMETERS = tuple(inspect.Parameter(name, inspect.Parameter.POSITIONAL_OR_KEYWORD, annotation=kind, default=default)
                       for name, kind, default in (
        ("config_argument", Optional[str], typer.Argument(
            None, metavar="CONFIG", autocompletion=complete_config, show_default=False,
            help="A config file, or the bare name of a bundled one (case_a, case_b, simona). Default: case_a.")),
        ("config_option", Optional[str], typer.Option(
            None, "--config", metavar="CONFIG", autocompletion=complete_config,
            help="The design (same as the CONFIG argument; give one of them). Default: case_a.")),
        ("set_", List[str], typer.Option(
            [], "--set", metavar="KEY.PATH=VALUE",
            help="Override a config key, e.g. --set geometry.h=-0.2 (repeatable; VALUE is YAML).")),
    ))

    def __init__(self, argument: Optional[str], option: Optional[str], overrides: list[str]):
        #: The config as given (a file or a bundled name), None for the default.
        self.name = chosen_config(argument, option)
        self.overrides = list(overrides)
        self._file: ConfigFile | None = None
        self._config: Config | None = None

    @classmethod
    def take(cls, values: dict) -> "ConfigInput":
        """The config input of a command's parsed ``values``, its three parameters taken out of them."""
        return cls(*(values.pop(parameter.name) for parameter in cls.PARAMETERS))

    @property
    def file(self) -> ConfigFile:
        if self._file is None:
            self._file = open_config(self.name)
        return self._file

    def load(self) -> Config:
        """The validated config, the overrides applied."""
        if self._config is None:
            self._config = load_config(self.file, self.overrides)
        return self._config


#: The default that declares a command's ``config: ConfigInput`` parameter (see
#: :func:`sspm_cli.cli.subcommand.user_errors`, which gives typer :attr:`ConfigInput.PARAMETERS`).
CONFIG: ConfigInput = ConfigInput(None, None, [])
