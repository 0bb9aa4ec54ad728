"""Files never half-exist: atomic writes, interrupted writes, JSON without NaN."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from sspm_cli.render.output import atomic_path, dumps, write_json, write_text
from helpers import QUICK_OPTIMIZE


def test_interrupted_write_leaves_the_previous_file(tmp_path):
    target = tmp_path / "result.json"
    write_text(target, "previous")
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(target) as temporary:
            temporary.write_text("half of the new cont")
            raise KeyboardInterrupt
    assert target.read_text() == "previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.json"]


def test_completed_write_replaces(tmp_path):
    target = tmp_path / "result.json"
    write_text(target, "previous")
    write_json(target, {"theta": np.float64(1.5), "bad": np.nan, "matrix": np.eye(2)})
    assert json.loads(target.read_text()) == {"theta": 1.5, "bad": None, "matrix": [[1.0, 0.0], [0.0, 1.0]]}


def test_dumps_is_strict_json():
    text = dumps({"x": float("inf"), "y": [np.float32(2.0), np.int64(3)], "z": np.bool_(True)})
    assert json.loads(text) == {"x": None, "y": [2.0, 3], "z": True}


def _interruptible(command, **kwargs):
    """A Python process with Ctrl-C's default meaning: a shell that starts the test run in the
    background leaves SIGINT ignored, and a child inherits that."""
    return subprocess.Popen([sys.executable, "-c", command], stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL), **kwargs)


def test_ctrl_c_exits_130_with_a_message(forked):
    """SIGINT during a command (in a process of its own, forked from this one, with Ctrl-C's default
    meaning): exit code 130, a one-line note, no traceback."""
    from sspm_cli.cli import app, main
    from sspm_cli.cli.subcommand import user_errors

    ready, said = os.pipe()

    def work():
        signal.signal(signal.SIGINT, signal.default_int_handler)

        @app.command()
        @user_errors
        def slow():
            os.write(said, b"ready")
            time.sleep(30)

        return main(["slow"])

    process = forked(work, argv=["slow"])
    os.close(said)
    with open(ready, "rb") as reading:
        assert reading.read(5) == b"ready"  # the command is running
    os.kill(process.pid, signal.SIGINT)
    result = process.wait(30)
    assert result.returncode == 130
    assert "interrupted" in result.stderr and "Traceback" not in result.stderr


def test_files_get_ordinary_permissions(tmp_path):
    target = write_text(tmp_path / "result.txt", "x")
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    assert os.stat(target).st_mode & 0o777 == os.stat(plain).st_mode & 0o777


# ---------------------------------------------------------------------------------------------
# a folder holds one complete run: the run folder, stale files, interruptions

def test_ctrl_c_at_any_moment_of_start_up_is_one_line(tmp_path):
    """Ctrl-C while the libraries load or the command line is parsed: exit 130, no traceback.  The
    delays count from the first act of ``main`` (the ``sspm`` entry point), loading the libraries: the
    child says "main" from an import hook as that import begins.  Before it, the interpreter, the two
    small modules that define ``main`` and the call itself take a few milliseconds that no Python
    program can guard (a signal there would interrupt the caller, not sspm)."""
    announce = ("import sys, importlib.abc\n"
                "class Announce(importlib.abc.MetaPathFinder):\n"
                "    def find_spec(self, name, path, target=None):\n"
                "        if name == 'sspm_cli.cli.app':\n"
                "            print('main', flush=True)\n"
                "sys.meta_path.insert(0, Announce())\n"
                "from sspm_cli.cli import main\n"
                "sys.exit(main(['map', '--params', 'n,h', '--resolution', '401']))\n")
    for delay in (0.0, 0.1, 0.3):
        process = _interruptible(announce, stdout=subprocess.PIPE, cwd=tmp_path)
        assert process.stdout.readline() == "main\n"
        time.sleep(delay)
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=60)
        assert process.returncode == 130, (delay, err)
        assert "Traceback" not in err and len(err.strip().splitlines()) == 1, (delay, err)
        assert "interrupted" in err and "map_" not in err


def _consistent(folder):
    """The summary there describes the files beside it: each listed file exists, the sample count is
    the samples file's, and nothing else of the command is there."""
    summary = json.loads((folder / "tolerance.json").read_text())
    names = {p.name for p in folder.iterdir() if not p.name.startswith(".sspm-run-")}  # a killed run's work
    assert names == {p.split("/")[-1] for p in summary["files"]}, (names, summary["files"])
    samples = [folder / name for name in names if name.startswith("samples")]
    rows = (np.load(samples[0])["sample"].size if samples[0].suffix == ".npz"
            else len(samples[0].read_text().splitlines()) - 1)
    assert rows == summary["samples"]
    return rows


def _staged(folder, pid: int) -> list:
    """What process ``pid``'s run in ``folder`` has written so far: the entries of its staging folder,
    or the folder itself while empty (a killed run's staging folder stays until the next run)."""
    found = []
    for staging in folder.glob(f".sspm-run-{pid}-*"):
        try:
            found += list(staging.iterdir()) or [staging]
        except FileNotFoundError:  # committed or discarded meanwhile
            pass
    return found


def _kill_when(process, moment, kill, timeout=60.0):
    """Send ``kill`` to ``process`` as soon as ``moment()`` is true (polled every half millisecond);
    False when the process ended first."""
    deadline = time.monotonic() + timeout
    while process.poll() is None and time.monotonic() < deadline:
        if moment():
            process.send_signal(kill)
            return True
        time.sleep(0.0005)
    return False


@pytest.mark.parametrize("kill", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_an_interrupted_run_leaves_one_complete_run(bounded_sspm, tmp_path, kill):
    """tolerance.json said 200000 samples while samples.npz held 1,000,000 after a SIGINT or SIGKILL.
    The run is interrupted at three moments found by watching its folder: as its staging folder
    appears, while its files are written there, and as they are moved into place (its samples file
    has just appeared beside the earlier run's)."""
    out = tmp_path / "out"
    assert bounded_sspm("tolerance", "--samples", "200", "--out", out, "-q").returncode == 0
    counts = set()
    moments = {"staging": lambda pid: bool(_staged(out, pid)),
               "writing": lambda pid: any(p.is_file() for p in _staged(out, pid)),
               "moving into place": lambda pid: (out / "samples.npz").exists()}
    for name, moment in moments.items():
        process = _interruptible("import sys; from sspm_cli.cli import main; "
                                 f"sys.exit(main(['tolerance', '--samples', '300000', '--out', '{out}', '-q']))",
                                 stdout=subprocess.DEVNULL)
        _kill_when(process, lambda: moment(process.pid), kill)
        _, err = process.communicate(timeout=120)
        assert "Traceback" not in err, (name, err)
        if not (out / "tolerance.json").exists():
            # SIGKILL (which cannot be held) within the commit's renames: its plan is left for the
            # next run, which finishes it (test_a_run_killed_within_its_renames_is_finished_by_the_next)
            assert kill == signal.SIGKILL and list(out.glob(f".sspm-run-{process.pid}-*/.commit.json")), name
            continue
        counts.add(_consistent(out))
    assert counts <= {200, 300000}
    # the next run removes what a killed one left
    assert bounded_sspm("tolerance", "--samples", "200", "--out", out, "-q").returncode == 0
    assert not list(out.glob(".sspm-run-*"))
    assert _consistent(out) == 200


def _as_a_killed_process(staging):
    """Rename a run's staging folder of this process as one of a process that is gone."""
    from sspm_cli.render.output import STAGING_PREFIX

    dead = os.fork()  # a process that has ended: its pid names the folder
    if dead == 0:
        os._exit(0)
    os.waitpid(dead, 0)
    os.rename(staging, staging.parent / f"{STAGING_PREFIX}{dead}-killed")


def test_a_run_killed_within_its_renames_is_finished_by_the_next(tmp_path, monkeypatch):
    """A process killed (SIGKILL) after its commit removed the earlier summary and moved one file,
    before the rest: the next run into the folder finds the killed run's plan and finishes its
    commit, so the folder holds that run complete before the new one starts."""
    from sspm_cli.render import output

    folder = tmp_path / "out"
    with output.RunFolder(folder, "summary.json") as first:
        write_text(first.file("a.txt"), "old a")
        write_text(first.file("old-only.txt"), "old")
        write_json(first.file("summary.json"), {"files": [str(first.final(n)) for n in ("a.txt", "old-only.txt")]})

    class Killed(BaseException):
        """Stands for SIGKILL: nothing after it runs, not even the clean-up."""

    renames = []

    def replace_then_die(source, target):
        if Path(target).parent == folder:  # a rename into place (the plan's own is inside the staging folder)
            if renames:
                raise Killed
            renames.append(target)
        os.rename(source, target)

    killed = output.RunFolder(folder, "summary.json")
    monkeypatch.setattr(output.os, "replace", replace_then_die)
    monkeypatch.setattr(output.RunFolder, "discard", lambda self: None)
    with pytest.raises(Killed):
        with killed:
            for name in ("a.txt", "b.txt"):
                write_text(killed.file(name), f"new {name[0]}")
            write_json(killed.file("summary.json"), {"files": [str(killed.final(n)) for n in ("a.txt", "b.txt")]})
    monkeypatch.undo()
    # the kill left: no summary, the earlier run's other file gone, one new file in place
    staged = killed.staging
    assert staged is not None and len(renames) == 1
    assert not (folder / "summary.json").exists() and not (folder / "old-only.txt").exists()
    _as_a_killed_process(staged)

    with output.RunFolder(folder, "summary.json") as following:  # the next run finishes it as it starts
        names = sorted(p.name for p in folder.iterdir() if not p.name.startswith(output.STAGING_PREFIX))
        assert names == ["a.txt", "b.txt", "summary.json"]
        assert [(folder / n).read_text() for n in ("a.txt", "b.txt")] == ["new a", "new b"]
        assert [p for p in folder.glob(f"{output.STAGING_PREFIX}*") if p != following.staging] == []
        write_text(following.file("c.txt"), "c")
        write_json(following.file("summary.json"), {"files": [str(following.final("c.txt"))]})
    assert sorted(p.name for p in folder.iterdir()) == ["c.txt", "summary.json"]


def test_a_run_killed_after_its_renames_is_left_as_it_ended(tmp_path, monkeypatch):
    """Killed after its last rename, before its temporary folder was removed: the plan is still there,
    and the next run must not act on it again (it would remove the files the plan calls stale, which
    by then may be the finished run's own)."""
    from sspm_cli.render import output

    folder = tmp_path / "out"
    with output.RunFolder(folder, "summary.json") as first:
        write_text(first.file("a.csv"), "old")
        write_json(first.file("summary.json"), {"files": [str(first.final("a.csv"))]})
    killed = output.RunFolder(folder, "summary.json")
    monkeypatch.setattr(output.RunFolder, "discard", lambda self: None)  # the kill came first
    with killed:
        write_text(killed.file("a.npz"), "new")
        write_json(killed.file("summary.json"), {"files": [str(killed.final("a.npz"))]})
    monkeypatch.undo()
    assert killed.staging is not None and [p.name for p in killed.staging.iterdir()] == [output.COMMIT_PLAN]
    _as_a_killed_process(killed.staging)
    with output.RunFolder(folder, None) as following:  # another command into the same folder
        write_text(following.file("other.txt"), "x")
    assert sorted(p.name for p in folder.iterdir()) == ["a.npz", "other.txt", "summary.json"]


def test_a_command_removes_its_own_stale_files_and_nothing_else(bounded_sspm, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert bounded_sspm("export", "--format", "csv", "--out", out, "-q").returncode == 0
    assert bounded_sspm("tolerance", "--samples", "50", "--out", out, "-q").returncode == 0
    assert (out / "samples.csv").exists()
    assert bounded_sspm("tolerance", "--samples", "100001", "--out", out, "-q").returncode == 0
    assert (out / "samples.npz").exists() and not (out / "samples.csv").exists()   # the CSV was stale
    assert bounded_sspm("export", "--format", "json", "--out", out, "-q").returncode == 0
    names = {p.name for p in out.iterdir()}
    assert "controller.json" in names and "J.csv" not in names and "matrices.json" not in names
    assert {"notes.txt", "tolerance.json", "tolerance.png", "samples.npz"} <= names   # others' files stay
    assert not [name for name in names if name.startswith(".sspm-run-")]


def test_a_map_grid_csv_does_not_outlive_its_run(bounded_sspm, tmp_path):
    out = tmp_path / "map"
    assert bounded_sspm("map", "--params", "n,h", "--resolution", "11", "--out", out, "-q").returncode == 0
    assert (out / "map-grid.csv").exists()
    result = bounded_sspm("map", "--params", "n,h", "--resolution", "501", "--out", out, "--json", "-q")
    assert result.returncode == 0
    listed = {p.split("/")[-1] for p in json.loads(result.stdout)["files"]}
    assert {p.name for p in out.iterdir()} == listed and "map-grid.csv" not in listed


def test_each_command_has_its_own_default_folder(bounded_sspm, tmp_path):
    assert bounded_sspm("optimize", "case_b", *QUICK_OPTIMIZE, "--set", "specs={}", "-q",
                        cwd=tmp_path).returncode == 0
    assert bounded_sspm("map", "case_b", "--params", "alpha,beta", "--resolution", "11", "-q",
                        cwd=tmp_path).returncode == 0
    case = tmp_path / "sspm-out" / "case_b"
    assert sorted(p.name for p in case.iterdir()) == ["map-alpha-beta", "optimize"]
    assert "map-alpha-beta.png" in {p.name for p in (case / "optimize").iterdir()}
    assert "map.png" in {p.name for p in (case / "map-alpha-beta").iterdir()}


def test_a_clean_up_that_fails_after_ctrl_c_is_still_the_interruption(capsys):
    """A Ctrl-C inside zipfile's member close left the archive unable to close: its ValueError ("Can't
    close the ZIP file while there is an open writing handle") replaced the interrupt and was printed
    as a traceback (found by killing a run as its NPZ was written).  Any error raised while an
    interrupt unwinds is the interruption: one line, exit 130."""
    import typer

    from sspm_cli.cli.subcommand import user_errors

    @user_errors
    def tolerance():
        try:
            raise KeyboardInterrupt
        finally:
            raise ValueError("Can't close the ZIP file while there is an open writing handle on it.")

    @user_errors
    def evaluate():
        raise ValueError("a real bug")

    @user_errors
    def sweep():  # a command that handles its own Ctrl-C (sspm sweep says how many chunks are stored)
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            print("interrupted: 3 of 9 chunks are stored", file=sys.stderr)
            raise typer.Exit(130) from None

    with pytest.raises(typer.Exit) as stopped:
        tolerance()
    assert stopped.value.exit_code == 130
    err = capsys.readouterr().err
    assert "interrupted: sspm tolerance did not finish" in err and "ZIP" not in err
    with pytest.raises(typer.Exit) as stopped:
        sweep()
    assert stopped.value.exit_code == 130
    assert capsys.readouterr().err.strip() == "interrupted: 3 of 9 chunks are stored"  # its own line only
    with pytest.raises(ValueError, match="a real bug"):  # an error of its own is not hidden
        evaluate()


def test_a_ctrl_c_inside_a_weakref_callback_is_raised_again_not_printed(capsys):
    """A Ctrl-C that lands in a finaliser (matplotlib's transforms have weakref callbacks) was printed as
    "Exception ignored ... Traceback" and the run went on; sspm's hook raises it again in the main
    thread."""
    import gc
    import sys
    import weakref

    from sspm_cli.cli import _deliver_again

    class Thing:
        pass

    def callback(_):
        raise KeyboardInterrupt

    previous_hook, previous_handler = sys.unraisablehook, signal.signal(signal.SIGINT, signal.default_int_handler)
    sys.unraisablehook = _deliver_again
    thing = Thing()
    reference = weakref.ref(thing, callback)
    try:
        with pytest.raises(KeyboardInterrupt):
            del thing
            gc.collect()
            deadline = time.monotonic() + 10.0
            while time.monotonic() < deadline:  # the interrupt sent again lands here, in plain code
                pass
    finally:
        sys.unraisablehook = previous_hook
        signal.signal(signal.SIGINT, previous_handler)
    assert reference() is None
    assert "Traceback" not in capsys.readouterr().err
