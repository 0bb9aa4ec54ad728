"""Help text, messages and habits a new user meets first: --help of every command, --config, config
messages in plain words, a closed pipe, log-file progress lines, completion, sspm init's NAME."""

from __future__ import annotations

import json
import re
import shutil
import subprocess

import pytest
from typer.testing import CliRunner

from sspm_cli.cli.app import COMMAND_ORDER, app
from sspm_cli.cli.options import complete_config
from sspm_cli.config.load import ConfigError, bundled_configs, load_config

runner = CliRunner()
COMMANDS = list(COMMAND_ORDER)
CONFIG_COMMANDS = ["optimize", "evaluate", "map", "tolerance", "simulate", "export"]


def invoke(*args):
    return runner.invoke(app, list(args), env={"COLUMNS": "100", "TERMINAL_WIDTH": "100"})


def test_command_list_one_line_each_main_job_first():
    text = invoke("--help").output
    listed = [line.split()[1] for line in text.splitlines()
              if len(line.split()) > 1 and line.split()[1] in COMMANDS and line.startswith("│ ")]
    assert listed == COMMANDS  # optimize (the main job) first
    assert "<bool>" not in text


@pytest.mark.parametrize("name", COMMANDS)
def test_every_subcommand_help_is_plain_and_lists_the_global_flags(name):
    result = invoke(name, "--help")
    assert result.exit_code == 0, result.output
    text = result.output
    assert "--quiet" in text and "--no-color" in text
    assert "<bool>" not in text and "[[" not in text and not re.search(r"\{[A-Za-z_]+\}", text)
    # a default is stated once: by typer's [default: ...] or in the help's words, not both
    flat = " ".join(text.replace("│", " ").split())
    for default in re.findall(r"\[default: ([^\]]+)\]", flat):
        assert f"Default: {default}." not in flat and f"Default: {default} " not in flat


@pytest.mark.parametrize("name", CONFIG_COMMANDS)
def test_every_command_with_a_config_takes_config_option(name):
    assert "--config" in invoke(name, "--help").output


def test_config_option_is_the_config_argument(tmp_path):
    by_option = invoke("evaluate", "--config", "case_b", "--json")
    by_argument = invoke("evaluate", "case_b", "--json")
    assert by_option.exit_code == 0, by_option.output
    assert json.loads(by_option.stdout)["theta_deg"] == json.loads(by_argument.stdout)["theta_deg"]
    both = invoke("evaluate", "case_a", "--config", "case_b")
    assert both.exit_code == 2 and "two configs given" in both.output
    export = invoke("export", "--config", "case_a", "--json", "--out", str(tmp_path))
    assert export.exit_code == 0 and json.loads(export.stdout)["name"] == "Case A"


@pytest.mark.parametrize("override, message", [
    ("geometry=null", "geometry: must be a mapping of keys (r_b, r_a, n, alpha, beta, h, constraint, L, H) (it is empty)"),
    ("struts=null", "struts: must be a valid integer (it is empty)"),
    ("tolerance.h={uniform: -1}", "tolerance.h.uniform: must be greater than 0, got -1"),
    ("payload.inertia=[1,2]", "payload.inertia: must have at least 3 items, not 2"),
    ("damping.weights=[0,0,0,0,0]", "damping.weights: all weights are zero"),
])
def test_config_messages_are_in_plain_words(override, message):
    with pytest.raises(ConfigError) as caught:
        load_config("case_a", [override])
    text = str(caught.value)
    assert message in text
    for pydantic_phrase in ("Value error", "Input should", "NoneType", "after validation", "instance of"):
        assert pydantic_phrase not in text


@pytest.mark.parametrize("content, message", [("", "the file is empty"), ("- 1\n", "it holds a list")])
def test_a_file_that_is_no_mapping_says_what_it_holds(tmp_path, content, message):
    path = tmp_path / "mine.yaml"
    path.write_text(content)
    with pytest.raises(ConfigError, match=message) as caught:
        load_config(str(path))
    assert "NoneType" not in str(caught.value)


def test_a_closed_pipe_ends_quietly_with_exit_0():
    """``sspm evaluate | head -1``: the reader stops early; no error, no traceback, exit code 0."""
    for args in (["evaluate", "case_b", "--set", "legs.stiffness=2e6"], ["evaluate", "case_b", "--json"]):
        process = subprocess.Popen([shutil.which("sspm") or "sspm", *args], stdout=subprocess.PIPE,
                                   stderr=subprocess.PIPE)
        process.stdout.readline()
        process.stdout.close()  # what head does after its lines
        code = process.wait(timeout=120)
        stderr = process.stderr.read().decode()
        assert code == 0, stderr
        assert stderr == ""


def test_progress_lines_in_a_log_file_are_not_wrapped(bounded_process, tmp_path):
    """stderr a file (a process of its own writes its streams to files), the terminal 60 columns wide."""
    out = tmp_path / ("a-long-folder-name-" * 4) / "export"
    result = bounded_process("export", "case_a", "--out", str(out), env={"COLUMNS": "60"})
    assert result.returncode == 0
    assert f"wrote {out / 'controller.json'}" in result.stderr.splitlines()  # one line, longer than 60 columns


def test_completion_offers_bundled_names_and_yaml_files(sspm, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "case_mine.yaml").write_text("x")
    (tmp_path / "notes.txt").write_text("x")
    (tmp_path / "rigs").mkdir()
    (tmp_path / "rigs" / "second.yaml").write_text("x")
    assert set(complete_config("case")) == {name for name in bundled_configs() if name.startswith("case")} | {
        "case_mine.yaml"}
    assert complete_config("rigs/") == ["rigs/second.yaml"]
    assert "notes.txt" not in complete_config("")
    # through the shell's completion protocol (bash), which main answers before any command runs
    for name, value in {"_SSPM_COMPLETE": "complete_bash", "COMP_WORDS": "sspm evaluate cas", "COMP_CWORD": "2"}.items():
        monkeypatch.setenv(name, value)
    result = sspm(cwd=tmp_path)
    assert result.returncode == 0 and {"case_a", "case_b", "case_mine.yaml"} <= set(result.stdout.split())


@pytest.mark.parametrize("name", ["", " ", ".yaml", "rigs/"])
def test_init_refuses_a_name_without_a_file_name(tmp_path, name):
    result = invoke("init", name, "--out", str(tmp_path))
    assert result.exit_code == 2 and "give the new design a file name" in result.output
    assert list(tmp_path.iterdir()) == []


def test_init_keeps_the_folders_of_name(tmp_path):
    result = invoke("init", "rigs/second", "--out", str(tmp_path / "sub"))
    assert result.exit_code == 0, result.output
    path = tmp_path / "sub" / "rigs" / "second.yaml"
    assert load_config(str(path)).name == "second"
