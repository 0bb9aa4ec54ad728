"""Loading configs: YAML in, ``key=value`` overrides applied, validated into a :class:`~.schema.Config`.

Every problem with a config raises :class:`ConfigError` with one line that names the file, the key
and what is allowed; the CLI prints it and exits with code 2.  The pieces live in :mod:`.reading`
(YAML text), :mod:`.overrides` and :mod:`.validation`; this module finds and loads configs, and
hands on their names (and the errors of :mod:`sspm_cli.errors`) to the modules that import them here.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from collections.abc import Iterable, Mapping
from typing import Any

from ..errors import ConfigError, InputError, InputRef
from .arguments import check_config_name
from .overrides import OverrideError, apply_overrides, override_items, parse_override
from .reading import MAX_CONFIG_BYTES, MAX_DEPTH, MAX_EXPANDED_NODES, parse_yaml, read_config_text
from .schema import Config
from .text import shorten
from .validation import validate_model

__all__ = ["DEFAULT_CONFIG", "MAX_CONFIG_BYTES", "MAX_DEPTH", "MAX_EXPANDED_NODES", "ConfigError", "ConfigFile",
           "InputError", "InputRef", "OverrideError", "apply_overrides", "bundled_configs", "find_config",
           "load_config", "open_config", "override_items", "parse_override", "parse_yaml", "read_config_data",
           "read_config_text", "starter_config_text", "validate_config"]

DEFAULT_CONFIG = "case_a"


# ---------------------------------------------------------------------------------------------
# finding, loading, overriding

def bundled_configs() -> dict[str, Path]:
    """The bundled configs by bare name."""
    try:
        folder = resources.files("sspm_cli.configs")
    except ModuleNotFoundError:  # running from a source tree that is not installed
        folder = Path(__file__).resolve().parents[2] / "configs"
    return {Path(str(entry)).stem: Path(str(entry)) for entry in folder.iterdir()
            if str(entry).endswith(".yaml")}


def find_config(name: str | None) -> Path:
    """A path as given, else a bundled config by bare name (``case_a`` or ``case_a.yaml``).

    A folder is never a config: a bare bundled name wins over a folder of that name."""
    if name is None:
        name = DEFAULT_CONFIG
    if not name.strip():
        raise ConfigError("the config name is empty: give a config file or the bare name of a bundled one "
                          "(case_a, case_b, simona)")
    path = Path(name)
    bundled = bundled_configs()
    stem = path.stem if path.suffix in (".yaml", ".yml") else path.name
    is_bundled = path.parent == Path(".") and stem in bundled
    try:
        exists = path.exists()
    except OSError as exc:  # a name too long for the file system, a loop of symlinks, ...
        raise ConfigError(f"{shorten(name)}: cannot look for the config: {exc.strerror or exc}") from None
    if exists and not (path.is_dir() and is_bundled):
        if path.is_dir():
            raise ConfigError(f"{shorten(name)}: is a folder, not a config file")
        return path
    if is_bundled:
        return bundled[stem]
    raise ConfigError(f"{shorten(name)}: no such config file and no bundled config of that name "
                      f"(bundled: {', '.join(sorted(bundled))})")


@dataclass(frozen=True)
class ConfigFile:
    """A config found and read once: its path, the name messages show and its raw YAML data."""

    path: Path
    source: str
    raw: Any

    @property
    def stem(self) -> str:
        return self.path.stem

    @property
    def folder_name(self) -> str:
        """The name of the config's default output folder (``sspm-out/<folder_name>/``): its stem, but for
        a design that ``sspm optimize`` wrote (``<run>/optimize/optimised.yaml``) the run's name and
        ``_optimised`` (``rig8_optimised``), so that optimised designs do not all share one folder."""
        parent = self.path.parent
        if self.path.stem.endswith("optimised") and parent.name == "optimize" and parent.parent.name:
            return f"{parent.parent.name}_{self.path.stem}"
        return self.path.stem


def open_config(name: "str | None | ConfigFile") -> ConfigFile:
    """Find and read a config once (a :class:`ConfigFile` is returned as it is)."""
    if isinstance(name, ConfigFile):
        return name
    path = find_config(name)
    source = shorten(name or path.name)
    return ConfigFile(path, source, parse_yaml(read_config_text(path, source), source))


def validate_config(raw: Any, source: str) -> Config:
    """Validate raw YAML data; the first problem becomes a one-line :class:`ConfigError`."""
    return validate_model(Config, raw, source)


def read_config_data(name: "str | None | ConfigFile") -> tuple[dict, str]:
    """Raw YAML data of a config and the name to show in messages."""
    config_file = open_config(name)
    return config_file.raw, config_file.source


def load_config(name: "str | os.PathLike[str] | ConfigFile | None" = None,
                overrides: Mapping[str, Any] | Iterable[str] | None = None) -> Config:
    """Find, read, override and validate a config.

    Parameters
    ----------
    name : str, pathlib.Path or ConfigFile, optional
        A config file (a str or any path object), or the bare name of a bundled config (``case_a``, ``case_b``, ``simona``), or
        a :class:`ConfigFile` already read (:func:`open_config`). Default: ``case_a``.
    overrides : mapping or iterable of str, optional
        Values to set, by key path: ``{"geometry.alpha": 0.0}``, or ``"key.path=value"`` strings
        with YAML values (the CLI's ``--set``). See :func:`apply_overrides` for the r_a/n and H/L rules.

    Returns
    -------
    Config
        The validated config; its ``name`` defaults to the file stem.

    Raises
    ------
    ConfigError
        One line naming the file, the key and what is allowed.
    TypeError
        ``name`` or ``overrides`` of a type they cannot be (an int, a key that is not text, a generator).
    """
    if not isinstance(name, ConfigFile):
        name = check_config_name(name)
    raw, source = read_config_data(name)
    if overrides:
        if not isinstance(raw, dict):
            validate_config(raw, source)
        raw = apply_overrides(raw, overrides)
    config = validate_config(raw, source)
    if config.name is None:
        config = config.model_copy(update={"name": Path(source).stem})  # a name is always valid
    return config


#: Optional sections shown commented out in a starter config (docs/commands/configs.md: tolerance, optimize).
_STARTER_EXTRAS = [
    "# tolerance:             # sspm tolerance: random build and payload tolerances, each uniform or normal",
    "#   weights: {distribution: uniform, range: [0, 1]}   # the joint weights' spread (also objective weights_p90)",
    "#   r_a: {uniform: 0.002}        # m: r_a uniform on nominal +- 2 mm",
    "#   alpha: {normal: 0.005}       # rad: standard deviation",
    "#   mass: {uniform: 0.1, relative: true}   # +- 10 % of the nominal mass",
    "# optimize:              # sspm optimize: the paper's procedure (a)-(e); these are the defaults",
    "#   h: held                      # held | free: which step (c) variant carries on",
    "#   alpha_beta: [0, 0]           # alpha, beta during step (c), rad",
    "#   bounds: {n: [0.2, 1.0], h: null, alpha: [0, 0.5], beta: [0, 0.5]}",
    "#   threshold: 10                # deg: acceptable region theta <= threshold",
    "#   resolution: 201              # map points per axis",
    "#   tie_break: strut_clearance   # how step (d) splits alpha + beta",
    "#   grid_points: 31              # step (e) grid: points per axis of n, h (free), alpha + beta",
    "#   grid_splits: 9               # splits of each alpha + beta line",
    "#   full_evaluations: 4096       # budget of full spec evaluations of the grid",
    "#   refine_starts: 4             # local refinements from the best grid designs",
    "#   search: grid                 # grid | differential_evolution (seeded by seed: 0)",
    "#   minimizer: COBYLA            # COBYLA | COBYQA",
    "#   objective: neutral           # neutral | workspace_max | workspace_mean | weights_p90 (tolerance.weights)",
]


def starter_config_text(name: str) -> str:
    """A commented starter config (the bundled Case A with every key explained), named ``name``."""
    text = bundled_configs()[DEFAULT_CONFIG].read_text(encoding="utf-8")
    lines = text.splitlines()
    body = [line if not line.startswith("name:") else f"name: {json.dumps(name)}" for line in lines
            if not line.startswith("# Case A")]
    header = [f"# {name}: an sspm design config (started from the paper's Case A, Table II).",
              "# Units SI, angles in rad.  Check it with:  sspm evaluate <this file>",
              "# Editors with YAML language support can validate it against:  sspm schema"]
    return "\n".join(header + body + _STARTER_EXTRAS) + "\n"
