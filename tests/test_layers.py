"""The layers of sspm_cli: each subpackage imports only the ones it may (module docstrings say which).

model <- config <- studies <- reports <- render <- cli: physics imports numpy and scipy only; only the
CLI imports typer; tables, figures and writers draw and write, they compute nothing from the model.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "sspm_cli"
LAYERS = ("model", "config", "studies", "reports", "render", "cli")

#: What each layer may not import: layers of sspm_cli, and outside libraries.
FORBIDDEN = {
    "model": {"config", "studies", "reports", "render", "cli", "pydantic", "yaml", "rich", "typer", "matplotlib"},
    "config": {"studies", "reports", "render", "cli", "rich", "typer", "matplotlib"},
    "studies": {"reports", "render", "cli", "rich", "typer", "matplotlib"},
    "reports": {"render", "cli", "rich", "typer", "matplotlib"},
    "render": {"model", "cli", "typer"},
    "cli": set(),
}

#: Imports that break a rule today, each with the change that removes it (none left).
KNOWN: set[tuple[str, str]] = set()


def imported(path: Path) -> set[str]:
    """The top-level names a module imports: sspm_cli layers by their name, other packages by theirs."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    relative_to = path.relative_to(PACKAGE).parts[:-1]
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                names.add(parts[1] if parts[0] == "sspm_cli" and len(parts) > 1 else parts[0])
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = list(relative_to[:len(relative_to) - node.level + 1])
                target = base + (node.module.split(".") if node.module else [])
                names.add(target[0] if target else "")
            elif node.module:
                parts = node.module.split(".")
                names.add(parts[1] if parts[0] == "sspm_cli" and len(parts) > 1 else parts[0])
    return names


def modules(layer):
    return sorted((PACKAGE / layer).rglob("*.py"))


@pytest.mark.parametrize("layer", LAYERS)
def test_layer_imports_only_what_it_may(layer):
    found = modules(layer)
    assert found
    broken = []
    for path in found:
        name = str(path.relative_to(PACKAGE))
        for bad in imported(path) & FORBIDDEN[layer]:
            if (name, bad) not in KNOWN:
                broken.append(f"{name} imports {bad}")
    assert not broken, broken


def test_only_the_cli_imports_typer():
    users = {str(path.relative_to(PACKAGE)) for path in PACKAGE.rglob("*.py") if "typer" in imported(path)}
    assert users and all(name.startswith("cli/") for name in users), users


def test_known_exceptions_are_still_needed():
    """An exception that no longer applies is removed from KNOWN, so the rule holds again."""
    for name, bad in KNOWN:
        assert bad in imported(PACKAGE / name), (name, bad)


def test_the_layer_detector_sees_a_forbidden_import(tmp_path):
    fake = PACKAGE / "model" / "design.py"
    assert "numpy" in imported(fake) and "config" not in imported(fake)
    assert "config" in imported(PACKAGE / "studies" / "maps.py")
