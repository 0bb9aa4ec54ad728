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


def test_the_process_ends_without_pythons_shutdown_but_keeps_what_it_does(tmp_path):
    """``run`` ends the process with os._exit (Python's module-by-module shutdown took 0.1-0.3 s of
    every command): the output is all there, the exit code is main's and the atexit handlers ran; an
    object's finaliser, which only that shutdown calls, does not run.  With a thread still running
    (not a daemon), the ordinary exit is taken and the thread finishes."""
    import subprocess
    import sys

    late = tmp_path / "late.txt"

    def sspm_run(thread: bool):
        code = ("import atexit, sys, threading, time\n"
                "atexit.register(lambda: print('atexit ran', file=sys.stderr))\n"
                "class Finalised:\n    def __del__(self):\n        print('finalised', file=sys.stderr)\n"
                "kept = Finalised()\n"
                "sys.argv = ['sspm', 'evaluate', '--json', '--set', 'specs={condition_number: 1.01}', '--check']\n"
                "import sspm_cli.cli as cli\n"
                + ("command = cli.main\n"
                   "def main():\n"  # the thread starts as the command returns: still running when run() looks
                   "    code = command()\n"
                   f"    threading.Thread(target=lambda: (time.sleep(0.5), open({str(late)!r}, 'w').write('done'))).start()\n"
                   "    return code\n"
                   "cli.main = main\n" if thread else "")
                + "cli.run()\n")
        result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=120)
        assert result.returncode == 3
        assert json.loads(result.stdout)["specs_summary"]["failed"] == ["condition_number"]
        assert "atexit ran" in result.stderr
        return result.stderr

    assert "finalised" not in sspm_run(thread=False)
    assert "finalised" in sspm_run(thread=True) and late.read_text() == "done"
