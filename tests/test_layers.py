"""The layers of sspm_cli: each subpackage imports only the ones it may (module docstrings say which).

model <- config <- studies <- reports <- render <- cli: physics imports numpy and scipy only; only the
CLI imports typer; tables, figures and writers draw and write, they compute nothing from the model.
"""

import ast
import re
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


#: The modules beside the layers that every layer may import: standard library only.
SHARED = {"labels.py": set(), "plain_data.py": {"__future__", "math"}, "_version.py": set(),
          "errors.py": {"__future__", "collections", "dataclasses"}}


@pytest.mark.parametrize("name", sorted(SHARED))
def test_shared_modules_import_only_the_standard_library(name):
    assert imported(PACKAGE / name) <= SHARED[name], imported(PACKAGE / name)


def test_known_exceptions_are_still_needed():
    """An exception that no longer applies is removed from KNOWN, so the rule holds again."""
    for name, bad in KNOWN:
        assert bad in imported(PACKAGE / name), (name, bad)


def test_the_layer_detector_sees_a_forbidden_import(tmp_path):
    fake = PACKAGE / "model" / "design.py"
    assert "numpy" in imported(fake) and "config" not in imported(fake)
    assert "config" in imported(PACKAGE / "studies" / "maps.py")


# ---------------------------------------------------------------------------------------------
# option names live in the CLI: the other layers raise errors that name a parameter

#: A command-line option word: ``--range``, ``--compare-set`` (not ``---`` rules, not ``a--b``).
FLAG = re.compile(r"(?<![\w-])--[a-z][a-z-]*")
#: The layers below the CLI: what they can show (messages, report text) names no option.
BELOW_THE_CLI = ("model", "config", "studies", "reports")


def shown_strings(source: str) -> list[tuple[int, str]]:
    """(line, text) of each string literal a module can show: every one but the docstrings, which may
    say which command or option uses a function (they document, they are never shown)."""
    tree = ast.parse(source)
    docstrings = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                docstrings.add(id(first.value))
    return [(node.lineno, node.value) for node in ast.walk(tree)
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings]


def option_words(source: str) -> list[str]:
    return [f"line {line}: {word}" for line, text in shown_strings(source) for word in FLAG.findall(text)]


@pytest.mark.parametrize("layer", BELOW_THE_CLI)
def test_no_option_name_below_the_cli(layer):
    """Studies raise :class:`~sspm_cli.errors.InputError` naming a parameter (``ranges``); only the
    CLI (sspm_cli/cli/options.py) spells it as an option (``--range``)."""
    found = [f"{path.relative_to(PACKAGE)} {word}" for path in modules(layer)
             for word in option_words(path.read_text(encoding="utf-8"))]
    assert not found, found


def test_the_option_detector_sees_an_option_and_skips_docstrings():
    source = ('"""The ``sspm map --json`` object."""\n'
              'def f():\n    """Parse --range."""\n    raise ValueError(f"--range {x}: bad; a--b and --- are not options")\n')
    assert option_words(source) == ["line 4: --range"]
    assert option_words((PACKAGE / "cli" / "options.py").read_text(encoding="utf-8"))


#: The exception classes whose first argument is a parameter name.
INPUT_ERRORS = {"InputError", "MapInputError", "ToleranceError", "PoseInputError"}


def _input_names(path: Path) -> set[str]:
    """The parameter names a module's :class:`InputError` (and subclass) calls and :class:`InputRef` use."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
            function = node.func.id if isinstance(node.func, ast.Name) else getattr(node.func, "attr", "")
            if function == "InputRef" or function in INPUT_ERRORS:
                names.add(node.args[0].value)
    return names - {None}



def test_every_parameter_a_message_names_has_an_option():
    """A parameter without an option would show under its Python name on the command line."""
    from sspm_cli.cli.options import OPTION_FLAGS
    from sspm_cli.errors import InputError
    from sspm_cli.studies import map_space, pose, tolerance

    assert all(issubclass(cls, InputError) for cls in (map_space.MapInputError, pose.PoseInputError,
                                                        tolerance.ToleranceError))
    names = set().union(*(_input_names(path) for layer in BELOW_THE_CLI for path in modules(layer)))
    # require_leg_stiffness takes the name of the overrides' parameter
    names |= {"overrides", "compare_overrides"}
    assert {"params", "ranges", "resolution", "pose", "weight_range"} <= names
    assert names <= set(OPTION_FLAGS), names - set(OPTION_FLAGS)


def test_an_input_error_reads_as_python_or_as_options():
    from sspm_cli.cli.options import error_line
    from sspm_cli.config.load import InputError, InputRef

    error = InputError("resolution", ("too many points", " with ", InputRef("parts", "parts=True")), value="9x9")
    assert str(error) == "resolution 9x9: too many points with parts=True"
    assert error_line(error) == "--resolution 9x9: too many points with --parts"
    assert (error.parameter, error.value) == ("resolution", "9x9")
    assert str(InputError(None, "{no} format: [braces] stay")) == "{no} format: [braces] stay"


def test_the_shared_names_are_defined_once():
    """The axes, modes, parts and units are written out in labels.py only; every other module imports them."""
    from sspm_cli import labels

    shared = {name: getattr(labels, name) for name in ("AXES", "MODE_LABELS", "PARTS", "UNITS")}
    copies = []
    for path in PACKAGE.rglob("*.py"):
        if path.name == "labels.py" and path.parent == PACKAGE:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.Tuple, ast.List, ast.Dict)):
                try:
                    value = ast.literal_eval(node)
                except ValueError:
                    continue
                found = [name for name, known in shared.items()
                         if value == known or (isinstance(known, tuple) and value == list(known))]
                copies += [f"{path.relative_to(PACKAGE)}:{node.lineno} {name}" for name in found]
    assert not copies, copies
