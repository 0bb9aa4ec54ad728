"""Every cross-reference in sspm_cli's docstrings and comments (``:func:`...```, ``:mod:`...```,
``:class:`...```, ...) names something that exists: a renamed or removed function leaves no stale link."""

import ast
import dataclasses
import importlib
import inspect
import re
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "sspm_cli"
ROLE = re.compile(r":(func|mod|class|meth|data|attr|exc|obj):`([^`]+)`")


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _attribute(owner, name: str):
    """``owner.name``, also for a dataclass field without a default and an attribute ``__init__`` sets."""
    if hasattr(owner, name):
        return getattr(owner, name)
    if inspect.isclass(owner):
        fields = {field.name for field in dataclasses.fields(owner)} if dataclasses.is_dataclass(owner) else set()
        assigned = re.search(rf"\bself\.{re.escape(name)}\s*[:=]", inspect.getsource(owner))
        if name in fields or name in getattr(owner, "__annotations__", {}) or assigned:
            return name
    raise AttributeError(name)


def _lookup(owner, parts) -> bool:
    try:
        _walk(owner, parts)
        return True
    except AttributeError:
        return False


def resolves(target: str, module, scope: list[str]) -> bool:
    """Whether ``target`` (as Sphinx's Python domain reads it) names an object: in the enclosing classes
    ``scope``, in ``module``, relative to its package (``.name``) or by its full dotted name."""
    target = target.lstrip("~")
    if target.startswith("."):
        package = module.__name__ if hasattr(module, "__path__") else module.__name__.rpartition(".")[0]
        dots = len(target) - len(target.lstrip("."))
        base = package.split(".")[:len(package.split(".")) - dots + 1]
        target = ".".join(base + [target.lstrip(".")])
    parts = target.split(".")
    for depth in range(len(scope), -1, -1):  # the innermost class first, then the module
        try:
            owner = _walk(module, scope[:depth])
        except AttributeError:
            continue
        if _lookup(owner, parts):
            return True
    for k in range(len(parts), 0, -1):
        try:
            found = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        return _lookup(found, parts[k:])
    return False


def _walk(owner, parts):
    for part in parts:
        owner = _attribute(owner, part)
    return owner


def references(path: Path):
    """(line, role, target, enclosing class names) of each cross-reference in a module's source."""
    source = path.read_text(encoding="utf-8")
    classes = [(node.lineno, node.end_lineno, node) for node in ast.walk(ast.parse(source))
               if isinstance(node, ast.ClassDef)]
    for number, line in enumerate(source.splitlines(), 1):
        for role, target in ROLE.findall(line):
            scope = [node.name for first, last, node in sorted(classes, key=lambda c: c[0])
                     if first <= number <= (last or first)]
            yield number, role, target, scope


MODULES = sorted(path for path in PACKAGE.rglob("*.py") if path.name != "__main__.py")


@pytest.mark.parametrize("path", MODULES, ids=lambda path: str(path.relative_to(PACKAGE)))
def test_cross_references_resolve(path):
    module = importlib.import_module(module_name(path))
    stale = [f"line {number}: :{role}:`{target}`" for number, role, target, scope in references(path)
             if not resolves(target, module, scope)]
    assert not stale, stale


def test_the_resolver_finds_a_stale_reference():
    from sspm_cli.studies import maps

    assert resolves("refine_optimum", maps, [])
    assert resolves("~sspm_cli.model.matrices.SymmetricTaskMatrix.from_row", maps, [])
    assert resolves(".pose.pose_text", maps, [])
    assert resolves("points", maps, ["MapResult"]) and resolves("theta_deg", maps, ["MapResult"])
    assert not resolves("sspm_cli.model.matrices.symmetrise", maps, [])
    assert not resolves("sspm_cli.matrices", maps, [])
    assert not resolves("refine_by_brent", maps, ["MapResult"])
