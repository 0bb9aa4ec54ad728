"""The shape of sspm_cli: no function over 60 lines, no module over 600, and no import circle between
its modules (imports inside functions included): a newcomer can read any piece on a page or two and
follow the imports one way."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "sspm_cli"
MAX_FUNCTION_LINES = 60
MAX_MODULE_LINES = 600
MODULES = sorted(PACKAGE.rglob("*.py"))


def module_name(path: Path) -> str:
    parts = ("sspm_cli",) + path.relative_to(PACKAGE).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def long_functions(source: str, limit: int = MAX_FUNCTION_LINES) -> list[str]:
    """``name (lines)`` of each function or method of ``source`` longer than ``limit`` lines (decorators
    and docstring included)."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            first = min([node.lineno] + [decorator.lineno for decorator in node.decorator_list])
            length = node.end_lineno - first + 1
            if length > limit:
                found.append(f"{node.name} ({length})")
    return found


def imports_of(path: Path, known: set[str]) -> set[str]:
    """The sspm_cli modules ``path`` imports, anywhere in it (a ``from X import Y`` counts as X.Y where
    that is a module)."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[:len(anchor) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            # ``from P import m`` of a module m is an arrow to m; P itself counts only for a name it defines
            targets = [f"{base}.{alias.name}" for alias in node.names]
            if any(target not in known for target in targets):
                targets.append(base)
        else:
            continue
        for target in targets:
            while target and target not in known:
                target = target.rpartition(".")[0]
            if target and target != name:
                found.add(target)
    return found


def import_graph() -> dict[str, set[str]]:
    known = {module_name(path) for path in MODULES}
    return {module_name(path): imports_of(path, known) for path in MODULES}


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected groups of more than one module (Tarjan's algorithm), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    groups = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for other in sorted(graph.get(node, ())):
            if other not in index:
                visit(other)
                low[node] = min(low[node], low[other])
            elif other in on_stack:
                low[node] = min(low[node], index[other])
        if low[node] == index[node]:
            group = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                group.append(member)
                if member == node:
                    break
            if len(group) > 1:
                groups.append(sorted(group))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return groups


@pytest.mark.parametrize("path", MODULES, ids=lambda path: str(path.relative_to(PACKAGE)))
def test_no_function_over_60_lines(path):
    assert not long_functions(path.read_text(encoding="utf-8")), long_functions(path.read_text(encoding="utf-8"))


@pytest.mark.parametrize("path", MODULES, ids=lambda path: str(path.relative_to(PACKAGE)))
def test_no_module_over_600_lines(path):
    lines = len(path.read_text(encoding="utf-8").splitlines())
    assert lines <= MAX_MODULE_LINES, lines


def test_no_import_circle_between_modules():
    assert not circles(import_graph()), circles(import_graph())


def test_the_package_root_is_imported_by_no_lower_module():
    """The layers read the version from sspm_cli._version, never the package root (an arrow back up)."""
    users = [name for name, targets in import_graph().items() if "sspm_cli" in targets and name != "sspm_cli"]
    assert not users, users


def test_the_checks_see_what_they_look_for():
    source = "def f():\n" + "    x = 1\n" * 60 + "\n\ndef g():\n    return 1\n"
    assert long_functions(source) == ["f (61)"]
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert circles({"a": {"b"}, "b": set()}) == []
    graph = import_graph()
    assert "sspm_cli.config.schema" in graph["sspm_cli.config.load"]
    assert "sspm_cli.errors" in graph["sspm_cli.studies.map_space"]
    assert "sspm_cli.model.samples" in graph["sspm_cli.model.pose_coupling"]   # the import once inside a function


def test_every_package_is_listed_for_the_wheel():
    """pyproject.toml lists the packages by hand (the bundled configs are a package of their own): a
    package missing there is absent from an installed sspm (``pip install .``) though the source tree
    imports it."""
    import tomllib

    listed = set(tomllib.loads((PACKAGE.parent / "pyproject.toml").read_text(encoding="utf-8"))
                 ["tool"]["setuptools"]["packages"])
    found = {module_name(path) for path in PACKAGE.rglob("__init__.py")}
    assert found <= listed, sorted(found - listed)
    assert listed - found == {"sspm_cli.configs"}
