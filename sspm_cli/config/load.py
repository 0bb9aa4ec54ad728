"""Loading configs: YAML in, ``key=value`` overrides applied, validated into a :class:`~.schema.Config`.

Every problem with a config raises :class:`ConfigError` with one line that names the file, the key
and what is allowed; the CLI prints it and exits with code 2.
"""

from __future__ import annotations

import copy
import difflib
import json
import re
import stat
import typing
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from collections.abc import Iterable, Mapping
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from .schema import Config, _KeyError, shorten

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


#: A config file (and a --set value) is at most this many bytes.
MAX_CONFIG_BYTES = 1_000_000
#: At most this many nodes once every alias is expanded (a "billion laughs" file is refused).
MAX_EXPANDED_NODES = 100_000
#: Collections nest at most this deep.
MAX_DEPTH = 100


def _check_nodes(root: yaml.Node, source: str) -> None:
    """Refuse duplicate keys, nesting deeper than :data:`MAX_DEPTH` and more than
    :data:`MAX_EXPANDED_NODES` nodes once aliases are expanded (shared nodes counted once per use)."""
    expanded: dict[int, int] = {}
    # iterative post-order walk: a deep file must not exhaust Python's recursion limit
    stack = [(root, 1, False)]
    on_path: set[int] = set()
    while stack:
        node, depth, children_done = stack.pop()
        key = id(node)
        if children_done:
            on_path.discard(key)
            children = _children(node)
            expanded[key] = 1 + sum(expanded[id(child)] for child in children)
            if expanded[key] > MAX_EXPANDED_NODES:
                raise ConfigError(f"{source}: more than {MAX_EXPANDED_NODES:,} values once its aliases (*name) are "
                                  f"expanded; a config needs far fewer: write the values out or use fewer aliases")
            continue
        if key in expanded:
            continue
        if key in on_path:
            raise ConfigError(f"{source}: line {node.start_mark.line + 1}: an alias refers to a collection that "
                              f"contains it (a recursive structure); a config is a plain tree of values")
        if depth > MAX_DEPTH:
            raise ConfigError(f"{source}: line {node.start_mark.line + 1}: collections nested more than "
                              f"{MAX_DEPTH} deep; a config is at most a few levels deep")
        if isinstance(node, yaml.MappingNode):
            _check_duplicate_keys(node, source)
        on_path.add(key)
        stack.append((node, depth, True))
        stack.extend((child, depth + 1, False) for child in _children(node) if id(child) not in expanded)


def _children(node: yaml.Node) -> list:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [part for pair in node.value for part in pair]
    return []


def _check_duplicate_keys(node: yaml.MappingNode, source: str) -> None:
    seen: dict = {}
    for key_node, _ in node.value:
        if not isinstance(key_node, yaml.ScalarNode) or key_node.tag == "tag:yaml.org,2002:merge":
            continue
        line = key_node.start_mark.line + 1
        first = seen.setdefault(key_node.value, line)
        if first != line:
            raise ConfigError(f"{source}: key {shorten(key_node.value, 60)!r} given twice, on lines {first} and "
                              f"{line}; keep one (YAML keeps only the last, silently)")


def parse_yaml(text: str, source: str) -> Any:
    """Parse YAML text; a syntax error names the line.  Duplicate keys, alias bombs, very deep
    nesting and integers too long to convert are refused with one line each."""
    if len(text) > MAX_CONFIG_BYTES:
        raise ConfigError(f"{source}: {len(text):,} characters; a config is at most {MAX_CONFIG_BYTES:,}")
    loader = _Loader(text)
    try:
        root = loader.get_single_node()
        if root is None:
            return None
        _check_nodes(root, source)
        return loader.construct_document(root)
    except ConfigError:
        raise
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f" line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ConfigError(f"{source}:{where}: YAML syntax error: {shorten(exc.problem or exc)}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: YAML error: {shorten(exc)}") from None
    except RecursionError:
        raise ConfigError(f"{source}: collections nested too deeply; a config is at most a few levels deep") from None
    except (ValueError, OverflowError) as exc:
        digits = "integer string conversion" in str(exc)
        raise ConfigError(f"{source}: " + ("an integer of more than 4300 digits; no config value needs that many" if digits
                                           else f"a value cannot be read: {shorten(exc, 120)}")) from None
    finally:
        loader.dispose()


def read_config_text(path: Path, source: str) -> str:
    """The text of a config file: a regular file of at most :data:`MAX_CONFIG_BYTES`, in UTF-8."""
    try:
        status = path.stat()
        if not stat.S_ISREG(status.st_mode):
            raise ConfigError(f"{source}: not a regular file (a device, pipe or socket); give a YAML config file")
        if status.st_size > MAX_CONFIG_BYTES:
            raise ConfigError(f"{source}: {status.st_size:,} bytes; a config is at most {MAX_CONFIG_BYTES:,} bytes")
        with open(path, "rb") as handle:
            data = handle.read(MAX_CONFIG_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f"{source}: cannot read the config: {exc.strerror or exc}") from None
    if len(data) > MAX_CONFIG_BYTES:
        raise ConfigError(f"{source}: more than {MAX_CONFIG_BYTES:,} bytes; a config is at most that")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        utf16 = " (it looks like UTF-16)" if data[:2] in (b"\xff\xfe", b"\xfe\xff") else ""
        raise ConfigError(f"{source}: not UTF-8 text{utf16}: byte {exc.start} is 0x{data[exc.start]:02x}; "
                          f"save the config as UTF-8") from None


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
    if path.exists() and not (path.is_dir() and is_bundled):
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


def open_config(name: "str | None | ConfigFile") -> ConfigFile:
    """Find and read a config once (a :class:`ConfigFile` is returned as it is)."""
    if isinstance(name, ConfigFile):
        return name
    path = find_config(name)
    source = shorten(name or path.name)
    return ConfigFile(path, source, parse_yaml(read_config_text(path, source), source))


_ALTERNATIVES = {("geometry", "r_a"): [("geometry", "n")], ("geometry", "n"): [("geometry", "r_a")],
                 ("geometry", "H"): [("geometry", "L")], ("geometry", "L"): [("geometry", "H")]}


class OverrideError(ConfigError):
    """A bad override: ``key`` is the key path (or the text given), ``reason`` what is wrong.

    ``str()`` is ``"key: reason"``; the CLI puts its ``--set`` in front."""

    def __init__(self, key: str, reason: str):
        super().__init__(f"{key}: {reason}")
        self.key = key
        self.reason = reason


@dataclass(frozen=True)
class InputRef:
    """Another input that the reason of an :class:`InputError` points at (its fix is to give that input,
    or to leave it out), named by its parameter; ``python`` is how a Python caller is told about it."""

    name: str
    python: str


class InputError(ConfigError):
    """A bad argument of a study (not a config key).

    ``parameter`` names the argument (``params``, ``ranges``, ``resolution``, ``samples``, ...; ``None``
    for a message about the config as a whole), ``value`` is what was given, as text (``""`` when the
    message shows none), and ``reason`` says what is wrong and how to fix it: text, or pieces of text and
    :class:`InputRef`.  ``str()`` is ``"parameter value: reason"`` in the words of the Python API;
    :meth:`message` spells the parameters another way (the command line gives its option names, which
    only ``sspm_cli.cli`` knows)."""

    def __init__(self, parameter: str | None, reason: str | Iterable[str | InputRef], value: str = ""):
        self.parameter = parameter
        self.value = value
        self.reason = (reason,) if isinstance(reason, str) else tuple(reason)
        super().__init__(self.message())

    def message(self, spelling: Mapping[str, str] | None = None) -> str:
        """The one-line message, each parameter written as ``spelling[name]`` where given (else its
        Python name)."""
        names = spelling or {}
        reason = "".join(piece if isinstance(piece, str) else names.get(piece.name, piece.python)
                         for piece in self.reason)
        if self.parameter is None:
            return reason
        head = names.get(self.parameter, self.parameter)
        return f"{head} {self.value}: {reason}" if self.value else f"{head}: {reason}"


def parse_override(item: str) -> tuple[str, Any]:
    """``"key.path=value"`` (the value in YAML) -> ``("key.path", value)``."""
    if "=" not in item:
        raise OverrideError(shorten(item), "expected key.path=value, for example geometry.h=-0.2")
    key, _, text = item.partition("=")
    if not any(key.strip().split(".")):
        raise OverrideError(shorten(item), "empty key; for example geometry.h=-0.2")
    key = shorten(key, 80)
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


def _list_index(items: list, part: str, key: str, name: str) -> int:
    """``part`` as an index into the list ``items`` (0-based: ``payload.inertia.0`` is Ixx)."""
    if not (part.isdigit() and int(part) < len(items)):
        raise OverrideError(key, f"{name} is a list of {len(items)}; give an index 0 to {len(items) - 1}, "
                                 f"got {part!r}")
    return int(part)


def apply_overrides(raw: dict, overrides: Mapping[str, Any] | Iterable[str] | None) -> dict:
    """A copy of raw config data with ``overrides`` set (key paths such as ``geometry.h``); a list
    entry is ``key.path.INDEX`` (0-based, e.g. ``payload.inertia.0`` for Ixx, ``damping.weights.4``
    for w5).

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
        for depth, part in enumerate(path[:-1]):
            if isinstance(node, list):
                child = node[_list_index(node, part, key, path[depth - 1])]
            else:
                child = node.get(part)
                if child is None:
                    child = {}
                    node[part] = child
            if not isinstance(child, (dict, list)):
                raise OverrideError(key, f"{part} is not a section")
            node = child
        if isinstance(node, list):
            node[_list_index(node, path[-1], key, path[-2])] = copy.deepcopy(value)
        else:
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
    key = shorten(".".join(str(part) for part in loc) or "(top level)", 80)
    if kind == "extra_forbidden":
        allowed = _allowed_keys(Config, loc)
        close = difflib.get_close_matches(shorten(loc[-1], 80), allowed, n=1, cutoff=0.5)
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
    shown = "" if isinstance(got, dict) else " (it is empty)" if got is None else f", got {shorten(repr(got))}"
    if kind == "value_error":
        message, shown = message.removeprefix("Value error, "), ""
    elif kind in ("model_type", "model_attributes_type", "dict_type"):
        message = f"must be a mapping of keys ({', '.join(_allowed_keys(Config, loc + ('',)))})"
    # pydantic's phrasing ("Input should be ...", "List should have ... after validation") in the
    # words of the other messages
    message = (message.replace("Input should be", "must be").replace("List should have", "must have")
               .replace(" after validation", ""))
    return f"{source}: {key}: {message}{shown}"


def _kind_of(value: Any) -> str:
    """What a YAML value is, for a message: "a list", "a string", ..."""
    names = {list: "a list", str: "a string", int: "a number", float: "a number", bool: "true or false"}
    return names.get(type(value), type(value).__name__)


def validate_config(raw: Any, source: str) -> Config:
    """Validate raw YAML data; the first problem becomes a one-line :class:`ConfigError`."""
    if not isinstance(raw, dict):
        problem = "the file is empty" if raw is None else f"it holds {_kind_of(raw)}"
        raise ConfigError(f"{source}: {problem}; a config is a YAML mapping of keys ({', '.join(Config.model_fields)})")
    try:
        return Config.model_validate(raw)
    except ValidationError as exc:
        # a misspelt key also makes its correct spelling "missing": report the misspelling first
        errors = sorted(exc.errors(), key=lambda error: error["type"] != "extra_forbidden")
        raise ConfigError(_describe(errors[0], source)) from None
    except _KeyError as exc:  # raised outside pydantic's wrapping
        raise ConfigError(f"{source}: {exc.key}: {exc.message}") from None


def read_config_data(name: "str | None | ConfigFile") -> tuple[dict, str]:
    """Raw YAML data of a config and the name to show in messages."""
    config_file = open_config(name)
    return config_file.raw, config_file.source


def load_config(name: "str | ConfigFile | None" = None,
                overrides: Mapping[str, Any] | Iterable[str] | None = None) -> Config:
    """Find, read, override and validate a config.

    Parameters
    ----------
    name : str or ConfigFile, optional
        A config file, or the bare name of a bundled config (``case_a``, ``case_b``, ``simona``), or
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
