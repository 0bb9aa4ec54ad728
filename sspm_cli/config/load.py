"""Loading configs: YAML in, ``key=value`` overrides applied, validated into a :class:`~.schema.Config`.

Every problem with a config raises :class:`ConfigError` with one line that names the file, the key
and what is allowed; the CLI prints it and exits with code 2.
"""

from __future__ import annotations

import copy
import difflib
import json
import re
import typing
from importlib import resources
from pathlib import Path
from collections.abc import Iterable, Mapping
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from .schema import Config, _KeyError

DEFAULT_CONFIG = "case_a"


class ConfigError(ValueError):
    """A config problem, already phrased as the one line the user sees."""


# ---------------------------------------------------------------------------------------------
# YAML: YAML 1.2 numbers (PyYAML's 1.1 rules read 2.0e6 as a string)

class _Loader(yaml.SafeLoader):
    pass


_FLOAT = re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                    |[-+]?\.(?:inf|Inf|INF)
                    |\.(?:nan|NaN|NAN))$""", re.X)
_Loader.yaml_implicit_resolvers = {k: [r for r in v if r[0] != "tag:yaml.org,2002:float"]
                                   for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))


def parse_yaml(text: str, source: str) -> Any:
    """Parse YAML text; a syntax error names the line."""
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f" line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ConfigError(f"{source}:{where}: YAML syntax error: {exc.problem or exc}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: YAML error: {exc}") from None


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
    """A path as given, else a bundled config by bare name (``case_a`` or ``case_a.yaml``)."""
    name = name or DEFAULT_CONFIG
    path = Path(name)
    if path.exists():
        if path.is_dir():
            raise ConfigError(f"{name}: is a folder, not a config file")
        return path
    bundled = bundled_configs()
    stem = path.stem if path.suffix in (".yaml", ".yml") else path.name
    if path.parent == Path(".") and stem in bundled:
        return bundled[stem]
    raise ConfigError(f"{name}: no such config file and no bundled config of that name "
                      f"(bundled: {', '.join(sorted(bundled))})")


_ALTERNATIVES = {("geometry", "r_a"): [("geometry", "n")], ("geometry", "n"): [("geometry", "r_a")],
                 ("geometry", "H"): [("geometry", "L")], ("geometry", "L"): [("geometry", "H")]}


class OverrideError(ConfigError):
    """A bad override: ``key`` is the key path (or the text given), ``reason`` what is wrong.

    ``str()`` is ``"key: reason"``; the CLI puts its ``--set`` in front."""

    def __init__(self, key: str, reason: str):
        super().__init__(f"{key}: {reason}")
        self.key = key
        self.reason = reason


def parse_override(item: str) -> tuple[str, Any]:
    """``"key.path=value"`` (the value in YAML) -> ``("key.path", value)``."""
    if "=" not in item:
        raise OverrideError(item, "expected key.path=value, for example geometry.h=-0.2")
    key, _, text = item.partition("=")
    if not any(key.strip().split(".")):
        raise OverrideError(item, "empty key; for example geometry.h=-0.2")
    try:
        return key.strip(), parse_yaml(text, key)
    except ConfigError as exc:
        raise OverrideError(key, str(exc).removeprefix(f"{key}:").strip()) from None


def override_items(overrides: Mapping[str, Any] | Iterable[str] | None) -> list[tuple[str, Any]]:
    """Overrides as ``(key path, value)`` pairs: from a mapping of key paths to values, or from
    ``"key.path=value"`` strings with YAML values."""
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return list(overrides.items())
    if isinstance(overrides, str):
        raise TypeError("overrides: give a mapping {key.path: value} or a list of 'key.path=value' strings")
    return [parse_override(item) for item in overrides]


def apply_overrides(raw: dict, overrides: Mapping[str, Any] | Iterable[str] | None) -> dict:
    """A copy of raw config data with ``overrides`` set (key paths such as ``geometry.h``).

    Setting one of ``r_a``/``n`` removes the other; setting ``H`` (``L``) removes ``L`` (``H``) and,
    unless ``geometry.constraint`` is also set, makes the constraint ``fixed_H`` (``fixed_L``).
    """
    raw = copy.deepcopy(raw) if raw is not None else {}
    keys_set = []
    for key, value in override_items(overrides):
        path = tuple(part for part in key.strip().split(".") if part)
        if not path:
            raise OverrideError(key, "empty key; for example geometry.h=-0.2")
        node = raw
        for part in path[:-1]:
            child = node.get(part) if isinstance(node, dict) else None
            if child is None:
                child = {}
                node[part] = child
            if not isinstance(child, dict):
                raise OverrideError(key, f"{part} is not a section")
            node = child
        node[path[-1]] = copy.deepcopy(value)
        for other in _ALTERNATIVES.get(path, []):
            raw.get(other[0], {}).pop(other[1], None)
        keys_set.append(path)
    geometry = raw.get("geometry")
    if isinstance(geometry, dict) and ("geometry", "constraint") not in keys_set:
        for held in ("H", "L"):
            if ("geometry", held) in keys_set:
                geometry["constraint"] = f"fixed_{held}"
    return raw


def _section_model(annotation):
    """The model of a section field, also inside an optional one (``Perturbation | None``)."""
    for candidate in typing.get_args(annotation) or (annotation,):
        if isinstance(candidate, type) and issubclass(candidate, BaseModel):
            return candidate
    return None


def _allowed_keys(model: type[BaseModel], loc: tuple) -> list[str]:
    for part in loc[:-1]:
        field = model.model_fields.get(part) if isinstance(part, str) else None
        annotation = _section_model(getattr(field, "annotation", None))
        if annotation is not None:
            model = annotation
        else:
            return []
    return list(model.model_fields)


def _field_description(model: type[BaseModel], loc: tuple) -> str | None:
    for part in loc:
        field = model.model_fields.get(part) if isinstance(part, str) else None
        if field is None:
            return None
        annotation = _section_model(field.annotation)
        if annotation is not None and part != loc[-1]:
            model = annotation
    return field.description


def _describe(error: dict, source: str) -> str:
    loc = tuple(error["loc"])
    kind = error["type"]
    key = ".".join(str(part) for part in loc) or "(top level)"
    if kind == "extra_forbidden":
        allowed = _allowed_keys(Config, loc)
        close = difflib.get_close_matches(str(loc[-1]), allowed, n=1, cutoff=0.5)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        return f"{source}: {key}: unknown key{hint} (allowed here: {', '.join(allowed)})"
    if kind == "missing":
        described = _field_description(Config, loc)
        return f"{source}: {key}: missing key" + (f" ({described})" if described else "")
    ctx = error.get("ctx") or {}
    inner = ctx.get("error")
    if isinstance(inner, _KeyError):
        return f"{source}: {inner.key}: {inner.message}"
    message = error["msg"]
    got = error.get("input")
    shown = "" if isinstance(got, dict) else f", got {got!r}"
    if kind == "value_error":
        message, shown = message.removeprefix("Value error, "), ""
    return f"{source}: {key}: {message}{shown}"


def validate_config(raw: Any, source: str) -> Config:
    """Validate raw YAML data; the first problem becomes a one-line :class:`ConfigError`."""
    if not isinstance(raw, dict):
        raise ConfigError(f"{source}: a config is a YAML mapping of keys (name, limb, struts, geometry, "
                          f"payload, damping, legs, tolerance), got {type(raw).__name__}")
    try:
        return Config.model_validate(raw)
    except ValidationError as exc:
        # a misspelt key also makes its correct spelling "missing": report the misspelling first
        errors = sorted(exc.errors(), key=lambda error: error["type"] != "extra_forbidden")
        raise ConfigError(_describe(errors[0], source)) from None
    except _KeyError as exc:  # raised outside pydantic's wrapping
        raise ConfigError(f"{source}: {exc.key}: {exc.message}") from None


def read_config_data(name: str | None) -> tuple[dict, str]:
    """Raw YAML data of a config and the name to show in messages."""
    path = find_config(name)
    source = str(name or path.name)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{source}: cannot read the config: {exc.strerror or exc}") from None
    return parse_yaml(text, source), source


def load_config(name: str | None = None, overrides: Mapping[str, Any] | Iterable[str] | None = None) -> Config:
    """Find, read, override and validate a config.

    Parameters
    ----------
    name : str, optional
        A config file, or the bare name of a bundled config (``case_a``, ``case_b``, ``simona``).
        Default: ``case_a``.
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
    """
    raw, source = read_config_data(name)
    if overrides:
        if not isinstance(raw, dict):
            validate_config(raw, source)
        raw = apply_overrides(raw, overrides)
    config = validate_config(raw, source)
    if config.name is None:
        config = config.model_copy(update={"name": Path(source).stem})  # a name is always valid
    return config


#: Optional sections shown commented out in a starter config (README: tolerance, optimize).
_STARTER_EXTRAS = [
    "# tolerance:             # sspm tolerance: random build and payload tolerances, each uniform or normal",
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
