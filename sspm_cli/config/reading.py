"""Reading config text: YAML 1.2 numbers, and refusals of what no config needs (duplicate keys, alias
bombs, deep nesting, huge files), each a one-line :class:`~sspm_cli.errors.ConfigError`.
"""

from __future__ import annotations

import re
import stat
from pathlib import Path
from typing import Any

import yaml

from ..errors import ConfigError
from .text import shorten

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

# YAML 1.2 integers: decimal (010 is ten, not the octal eight), 0o17, 0x1F; YAML 1.1's sexagesimal
# 1:30 (ninety) and 0b101 are strings, which the schema then refuses as not a number
_INT = re.compile(r"^(?:[-+]?[0-9][0-9_]*|0o[0-7_]+|0x[0-9a-fA-F_]+)$")
_Loader.yaml_implicit_resolvers = {k: [r for r in v if r[0] != "tag:yaml.org,2002:int"]
                                   for k, v in _Loader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver("tag:yaml.org,2002:int", _INT, list("-+0123456789"))


def _construct_int(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> int:
    text = str(loader.construct_scalar(node)).replace("_", "")
    sign = -1 if text.startswith("-") else 1
    digits = text.lstrip("+-")
    base = {"0o": 8, "0x": 16}.get(digits[:2], 10)
    return sign * int(digits[2:] if base != 10 else digits, base)


_Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)


def _unprintable(exc: yaml.reader.ReaderError, source: str) -> ConfigError:
    """A character YAML does not allow (a control character such as ESC or NUL, U+FFFE, ...)."""
    character = exc.character if isinstance(exc.character, int) else ord(str(exc.character)[:1] or "\0")
    return ConfigError(f"{source}: character {exc.position + 1} is U+{character:04X}, a control or non-character "
                       f"that YAML does not allow (even in a comment); remove it, or write it as an escape "
                       f'("\\x1b") inside double quotes')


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
        first = seen.setdefault(key_node.value, key_node)
        if first is not key_node:
            lines = (first.start_mark.line + 1, key_node.start_mark.line + 1)
            where = f", on lines {lines[0]} and {lines[1]}" if lines[0] != lines[1] else f" on line {lines[0]}"
            raise ConfigError(f"{source}: key {shorten(key_node.value, 60)!r} given twice{where}; keep one "
                              f"(YAML keeps only the last, silently)")


def parse_yaml(text: str, source: str) -> Any:
    """Parse YAML text; a syntax error names the line.  Duplicate keys, alias bombs, very deep
    nesting and integers too long to convert are refused with one line each."""
    if len(text) > MAX_CONFIG_BYTES:
        raise ConfigError(f"{source}: {len(text):,} characters; a config is at most {MAX_CONFIG_BYTES:,}")
    try:
        loader = _Loader(text)
    except yaml.reader.ReaderError as exc:
        raise _unprintable(exc, source) from None
    try:
        root = loader.get_single_node()
        if root is None:
            return None
        _check_nodes(root, source)
        return loader.construct_document(root)
    except ConfigError:
        raise
    except yaml.reader.ReaderError as exc:
        raise _unprintable(exc, source) from None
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
