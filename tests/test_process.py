"""What needs a real process: the installed entry point, ``python -m sspm_cli``, exit statuses seen
by a shell and the global flags on a real command line (Ctrl-C: tests/test_output.py). Everything
else runs in-process through the ``sspm`` fixture."""

import json


def test_entry_point_prints_the_version(sspm_process):
    from sspm_cli import __version__

    result = sspm_process("--version")
    assert result.returncode == 0 and result.stdout.strip() == f"sspm {__version__}"


def test_python_dash_m_gives_the_same_json_as_in_process(sspm_process, sspm):
    process, from_process = sspm_process("evaluate", "case_b", "--json", module=True, check_json=True)
    _, in_process = sspm("evaluate", "case_b", "--json", check_json=True)
    assert from_process == in_process


def test_bad_input_exits_2_with_one_line_and_no_traceback(sspm_process, tmp_path):
    result = sspm_process("map", "--params", "n,h", "--resolution", "1", cwd=tmp_path)
    assert result.returncode == 2 and result.stdout == ""
    assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr
    assert "--resolution" in result.stderr and not (tmp_path / "sspm-out").exists()


def test_failing_specs_exit_3_with_check(sspm_process, tmp_path):
    for check, code in (([], 0), (["--check"], 3)):
        result = sspm_process("evaluate", "--set", "specs={condition_number: 1.01}", "--json", *check, cwd=tmp_path)
        assert result.returncode == code
        assert json.loads(result.stdout)["specs_summary"]["failed"] == ["condition_number"]
        assert "fails its specifications: condition_number" in result.stderr


def test_global_flags_after_the_command(sspm_process, tmp_path):
    result = sspm_process("evaluate", "--no-color", "-q", "--out", str(tmp_path))
    assert result.returncode == 0 and result.stderr == "" and "\x1b[" not in result.stdout
    assert "theta" in result.stdout
