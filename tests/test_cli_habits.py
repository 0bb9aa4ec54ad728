"""Habits: --version, init, configs, schema, --quiet, --no-color, pure JSON on stdout."""

import json

from sspm_cli import __version__
from sspm_cli.config.load import bundled_configs


def test_version(sspm):
    result = sspm("--version")
    assert result.returncode == 0 and __version__ in result.stdout


def test_init_writes_a_loadable_commented_config_and_never_overwrites(sspm, tmp_path):
    result = sspm("init", "my rig", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    path = tmp_path / "my rig.yaml"
    text = path.read_text()
    assert text.count("#") > 20
    _, report = sspm("evaluate", str(path), "--json", check_json=True)
    assert report["name"] == "my rig"
    # the optional sections shown commented out are valid once uncommented
    header = 3
    lines = text.splitlines()
    full = lines[:header] + [line[2:] if line.startswith("# ") else line for line in lines[header:]]
    (tmp_path / "full.yaml").write_text("\n".join(full) + "\n")
    assert sspm("evaluate", str(tmp_path / "full.yaml")).returncode == 0
    again = sspm("init", "my rig", cwd=tmp_path)
    assert again.returncode == 2 and "already exists" in again.stderr
    assert path.read_text() == text


def test_configs_lists_every_bundled_config(sspm):
    _, report = sspm("configs", "--json", check_json=True)
    assert {row["config"] for row in report["configs"]} == set(bundled_configs())


def test_schema_is_json_schema_of_the_config(sspm):
    result = sspm("schema")
    schema = json.loads(result.stdout)
    assert schema["type"] == "object"
    assert {"limb", "struts", "geometry", "payload", "damping"} <= set(schema["required"])
    assert schema["additionalProperties"] is False


def test_quiet_silences_messages_not_errors(sspm, tmp_path):
    loud = sspm("evaluate", "--out", str(tmp_path / "a"))
    quiet = sspm("evaluate", "--quiet", "--out", str(tmp_path / "b"))
    assert "wrote" in loud.stderr and quiet.stderr == ""
    bad = sspm("evaluate", "-q", "--set", "payload.mass=-1")
    assert bad.returncode == 2 and "payload.mass" in bad.stderr
    # each call builds its own consoles: --quiet and --no-color do not outlast their call
    again = sspm("evaluate", "--out", str(tmp_path / "c"))
    assert "wrote" in again.stderr


def test_no_colour_and_pure_json(sspm, tmp_path):
    plain = sspm("evaluate", "--no-color")
    assert "\x1b[" not in plain.stdout
    result = sspm("map", "--params", "n,h", "--resolution", "11", "--json", "--out", str(tmp_path))
    json.loads(result.stdout)  # stdout is exactly one JSON object; messages went to stderr


def test_a_command_receives_its_consoles_and_its_config_input():
    """A command declares ``consoles`` and ``config: ConfigInput = CONFIG``; typer sees the CONFIG argument,
    --config and --set in its place and the global flags, and the command gets the call's consoles (no
    module global) and the config as given."""
    import inspect

    from sspm_cli.cli.consoles import Consoles
    from sspm_cli.cli.options import CONFIG, ConfigInput
    from sspm_cli.cli.subcommand import user_errors

    def probe(consoles: Consoles, config: ConfigInput = CONFIG, as_json: bool = False):
        return consoles, config, as_json

    wrapped = user_errors(probe)
    assert list(inspect.signature(wrapped).parameters) == [
        "config_argument", "config_option", "set_", "as_json", "global_quiet", "global_no_color", "sspm_context"]
    consoles, config, as_json = wrapped(config_argument="case_b", config_option=None, set_=["geometry.h=-0.2"],
                                        as_json=True, global_quiet=True)
    assert consoles.quiet and consoles.stderr.quiet and not consoles.no_color and as_json
    assert config.name == "case_b" and config.load().geometry.h == -0.2 and config.file.stem == "case_b"
    assert wrapped(config_argument=None, config_option=None, set_=[], as_json=False)[0].quiet is False


def test_global_flags_after_the_command_add_to_those_before_it():
    from sspm_cli.cli.consoles import Consoles

    colourless = Consoles.build(no_color=True)
    both = colourless.with_flags(quiet=True, no_color=False)
    assert (both.quiet, both.no_color) == (True, True) and both.stderr.quiet and both.stdout.no_color
    assert colourless.with_flags(quiet=False, no_color=True) is colourless


def test_the_package_app_stays_the_typer_app():
    """``sspm_cli.cli.app`` is the typer app, also once the module of that name is imported (the import
    system then binds the package's attribute to the module)."""
    import sys

    import typer

    import sspm_cli.cli as cli
    from sspm_cli.cli import app

    assert isinstance(app, typer.Typer)
    cli.app = sys.modules["sspm_cli.cli.app"]  # what the import system does as it loads the module
    assert cli.app is app and sys.modules["sspm_cli.cli.app"].app is app


def test_a_large_map_says_its_size_once_the_study_has_accepted_it(sspm, tmp_path, monkeypatch):
    """Above ANNOUNCE_DESIGNS designs, ``sspm map`` into a file or pipe says the grid's size in one line,
    at the study's first progress call (it has checked every input by then): a refused input says
    nothing but its error and writes nothing."""
    from sspm_cli.cli.commands import map as map_command

    monkeypatch.setattr(map_command, "ANNOUNCE_DESIGNS", 100)
    result = sspm("map", "--params", "n,h", "--resolution", "11", "--out", tmp_path / "big", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stderr.splitlines()[0] == "map: evaluating 121 designs ..."
    small = sspm("map", "--params", "n,h", "--resolution", "9", "--out", tmp_path / "small", cwd=tmp_path)
    assert "evaluating" not in small.stderr
    refused = sspm("map", "--params", "n,h", "--resolution", "11", "--range", "h=1:0", cwd=tmp_path)
    assert refused.returncode == 2 and refused.stderr.startswith("error: --range h=1:0")
    assert "evaluating" not in refused.stderr and not (tmp_path / "sspm-out").exists()


def test_a_finaliser_error_after_ctrl_c_is_not_printed_but_one_before_is(monkeypatch):
    """A Ctrl-C that lands while zipfile builds its ZipFile leaves an object whose ``__del__`` raises
    AttributeError ('_writing'); Python prints that as "Exception ignored ... Traceback" after sspm's
    one-line interruption (seen once in .ci/run). Once SIGINT was noted such errors are dropped;
    before it they are printed as Python prints them."""
    import types

    import sspm_cli.cli as cli

    seen = []
    unraisable = types.SimpleNamespace(exc_type=AttributeError, exc_value=AttributeError("_writing"),
                                       exc_traceback=None, err_msg="Exception ignored in", object=None)
    monkeypatch.setattr(cli, "_INTERRUPT_SEEN", False)
    cli._deliver_again(unraisable, previous=seen.append)
    assert seen == [unraisable]
    monkeypatch.setattr(cli, "_INTERRUPT_SEEN", True)
    cli._deliver_again(unraisable, previous=seen.append)
    assert seen == [unraisable]
