"""Shared fixtures: ``sspm`` runs the command line in this process, ``sspm_process`` in a new
interpreter (the entry point, ``python -m``), ``forked`` and ``bounded_process`` in a process forked
from this one (limits, signals, streams that are files), ``direct_theta_deg`` builds designs by hand,
``rng`` is a seeded generator."""

from __future__ import annotations

import contextlib
import functools
import io
import json
import os
import shutil
import subprocess
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from sspm_cli.cli import main
from sspm_cli.model.design import make_design
from sspm_cli.model.evaluate import evaluate

#: The terminal width every CLI test sees (tables wrap at it), in-process and in a real process alike.
COLUMNS = "200"


@dataclass
class Completed:
    """What one ``sspm`` call did, as :class:`subprocess.CompletedProcess` reports it."""

    args: list[str]
    returncode: int
    stdout: str
    stderr: str


def _finish(result, check_json: bool, expect: int):
    """With ``check_json`` the exit code must be ``expect`` and stdout one JSON object: returns both."""
    if check_json:
        assert result.returncode == expect, result.stderr
        return result, json.loads(result.stdout)
    return result


def _in_process(monkeypatch):
    """``sspm ARGS`` in this process through :func:`sspm_cli.cli.main`, with stdout and stderr
    captured and ``cwd`` the working directory for the call: ``run(*args, cwd=None, check_json=False,
    expect=0)``."""
    monkeypatch.setenv("COLUMNS", COLUMNS)

    def run(*args, cwd=None, check_json=False, expect=0):
        argv = [str(arg) for arg in args]
        out, err = io.StringIO(), io.StringIO()
        with contextlib.chdir(cwd or Path.cwd()), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv)
        return _finish(Completed(argv, code, out.getvalue(), err.getvalue()), check_json, expect)

    return run


@pytest.fixture
def sspm(monkeypatch):
    """Run ``sspm ARGS`` in this process (:func:`_in_process`)."""
    return _in_process(monkeypatch)


@pytest.fixture(scope="module")
def sspm_module():
    """:func:`sspm` for module-scoped fixtures: one run shared by the tests that only read it."""
    with pytest.MonkeyPatch.context() as monkeypatch:
        yield _in_process(monkeypatch)


@pytest.fixture
def sspm_process():
    """Run the installed ``sspm`` console script in a new process (``python -m sspm_cli`` when it is
    not on PATH): for what needs a real process (entry point, exit status, signals)."""

    def run(*args, cwd=None, check_json=False, expect=0, module=False):
        exe = shutil.which("sspm")
        command = [exe, *args] if exe and not module else [sys.executable, "-m", "sspm_cli", *args]
        env = dict(os.environ, COLUMNS=COLUMNS)
        result = subprocess.run(command, capture_output=True, text=True, cwd=cwd, env=env, timeout=300)
        return _finish(result, check_json, expect)

    return run


#: The limits of a bounded call: seconds, and megabytes of peak memory (in-process: the
#: growth of the resident set during the call; in a process: the growth of its address space).
TIME_LIMIT_S = 60
MEMORY_LIMIT_MB = 500
PROCESS_MEMORY_LIMIT_MB = 2500


class OverTime(Exception):
    pass


def _resident_peak_reset() -> float | None:
    """Reset this process's peak resident set (Linux ``clear_refs`` 5) and return the resident set in
    bytes, or None where the kernel does not offer it."""
    try:
        with open("/proc/self/clear_refs", "w") as handle:
            handle.write("5")
    except OSError:
        return None
    return _status_bytes("VmRSS")


def _status_bytes(field: str) -> float:
    with open("/proc/self/status") as handle:
        for line in handle:
            if line.startswith(field + ":"):
                return float(line.split()[1]) * 1024
    raise KeyError(field)


@pytest.fixture
def bounded_sspm(sspm):
    """``sspm`` in this process under a time limit (an alarm interrupts the call) and a memory limit:
    ``bounded_sspm(*args, cwd=None, seconds=TIME_LIMIT_S, megabytes=MEMORY_LIMIT_MB)``; the limits are
    asserted.  The memory is the growth of the resident set's peak during the call (the kernel's
    high-water mark, reset before it); where the kernel cannot reset it, the tracemalloc peak, which
    slows the call about fourfold."""
    import signal
    import tracemalloc

    def run(*args, cwd=None, seconds=TIME_LIMIT_S, megabytes=MEMORY_LIMIT_MB):
        def alarm(signum, frame):
            raise OverTime(f"sspm {' '.join(map(str, args))[:200]} took more than {seconds} s")

        previous = signal.signal(signal.SIGALRM, alarm)
        resident = _resident_peak_reset()
        if resident is None:
            tracemalloc.start()
        signal.setitimer(signal.ITIMER_REAL, seconds)
        try:
            result = sspm(*args, cwd=cwd)
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
            if resident is None:
                peak = tracemalloc.get_traced_memory()[1]
                tracemalloc.stop()
            else:
                peak = _status_bytes("VmHWM") - resident
        assert peak < megabytes * 2**20, f"peak memory {peak / 2**20:.0f} MB > {megabytes} MB"
        return result

    return run


@functools.cache
def _import_all_of_sspm() -> None:
    """Import every module of sspm_cli (but the ``__main__`` ones, which run), once per test process:
    a forked call then starts with them imported instead of importing what it needs (scipy.linalg,
    matplotlib) again in every child."""
    import importlib
    import pkgutil

    import sspm_cli

    for module in pkgutil.walk_packages(sspm_cli.__path__, "sspm_cli."):
        if not module.name.endswith("__main__"):
            importlib.import_module(module.name)


@dataclass
class Forked:
    """A process forked from this one by :func:`fork`, its stdout and stderr in two files."""

    pid: int
    argv: list[str]
    stdout_path: Path
    stderr_path: Path

    def wait(self, seconds: float) -> Completed:
        """Its exit, as :class:`Completed`; over ``seconds`` it is killed and the test fails."""
        import signal
        import time

        deadline = time.monotonic() + seconds
        while True:
            done, status = os.waitpid(self.pid, os.WNOHANG)
            if done:
                break
            if time.monotonic() > deadline:
                os.kill(self.pid, signal.SIGKILL)
                os.waitpid(self.pid, 0)
                pytest.fail(f"sspm {' '.join(self.argv)[:200]} took more than {seconds} s")
            time.sleep(0.002)
        return Completed(self.argv, os.waitstatus_to_exitcode(status), self.stdout_path.read_text(encoding="utf-8"),
                         self.stderr_path.read_text(encoding="utf-8", errors="backslashreplace"))


def fork(folder: Path, work, argv=(), cwd=None, env=None) -> Forked:
    """Run ``work()`` (returning an exit code) in a process forked from this one, with the streams
    a process started with two files would have (stdout, stderr in ``folder``), ``env`` added to its
    environment and ``cwd`` its working directory; the child ends with os._exit of that code (1 and
    a traceback when ``work`` raises).  sspm is imported here once (every module), not in every
    child, and no new interpreter starts (0.5-0.8 s a call)."""
    import traceback

    _import_all_of_sspm()
    stdout_path, stderr_path = folder / "stdout", folder / "stderr"
    sys.stdout.flush()
    sys.stderr.flush()
    with warnings.catch_warnings():
        # Python 3.12+ warns of fork() beside other threads (pytest-xdist's): the child only runs
        # sspm, which takes none of their locks, and ends with os._exit
        warnings.simplefilter("ignore", DeprecationWarning)
        pid = os.fork()
    if pid:
        return Forked(pid, [str(arg) for arg in argv], stdout_path, stderr_path)
    code = 70
    try:
        os.environ.update({"COLUMNS": COLUMNS, **(env or {})})
        if cwd is not None:
            os.chdir(cwd)
        for fd, path in ((1, stdout_path), (2, stderr_path)):
            handle = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
            os.dup2(handle, fd)
            os.close(handle)
        sys.stdin = open(os.devnull)
        sys.stdout = open(1, "w", encoding="utf-8", closefd=False)
        sys.stderr = open(2, "w", encoding="utf-8", errors="backslashreplace", closefd=False)
        code = work()
    except SystemExit as exit:
        code = exit.code if isinstance(exit.code, int) else 1
    except BaseException:
        traceback.print_exc()
        code = 1
    finally:
        with contextlib.suppress(BaseException):
            sys.stdout.flush()
            sys.stderr.flush()
        os._exit(code)


@pytest.fixture
def forked(tmp_path_factory):
    """:func:`fork` with a folder of the test's own for the streams: ``forked(work, argv=(), cwd=None,
    env=None)`` returns the running :class:`Forked`."""
    return lambda work, **kwargs: fork(tmp_path_factory.mktemp("process"), work, **kwargs)


@pytest.fixture
def bounded_process(forked):
    """``sspm`` in a process of its own (:func:`fork`, through :func:`sspm_cli.cli.main` as the
    console script runs it) whose address space may grow by at most ``megabytes`` (RLIMIT_AS) and
    which is killed after a time limit: ``bounded_process(*args, cwd=None, seconds=TIME_LIMIT_S,
    megabytes=PROCESS_MEMORY_LIMIT_MB, file_bytes=None, env=None)`` (``file_bytes``: RLIMIT_FSIZE, a
    file system that fills up, with SIGXFSZ ignored so that a write fails with EFBIG instead of
    killing the process).  A call over the time limit fails the test; over the memory limit,
    Python's MemoryError ends it with a traceback."""
    import resource
    import signal

    def run(*args, cwd=None, seconds=TIME_LIMIT_S, megabytes=PROCESS_MEMORY_LIMIT_MB, file_bytes=None, env=None):
        argv = [str(arg) for arg in args]
        address_bytes = int(_status_bytes("VmSize")) + megabytes * 2**20

        def work():
            resource.setrlimit(resource.RLIMIT_AS, (address_bytes, address_bytes))
            if file_bytes is not None:
                signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
                resource.setrlimit(resource.RLIMIT_FSIZE, (file_bytes, file_bytes))
            return main(argv)

        return forked(work, argv=argv, cwd=cwd, env=env).wait(seconds)

    return run


def _direct_theta_deg(config, weights=None, **changes):
    """theta (deg) of designs built by hand from the config's numbers (not through the config's own
    resolution), with ``changes`` to any of r_a, n (then r_a = n r_b), r_b, alpha, beta, h, the held
    length (H or L), mass, Ixx, Iyy, Izz and ``weights`` (effective w1..w5); arrays broadcast.
    NaN where the model is undefined; a float when every input is a scalar."""
    g = config.geometry
    ixx, iyy, izz = config.payload.inertia
    values = {"r_b": g.r_b, "r_a": g.radius_a, "alpha": g.alpha, "beta": g.beta, "h": g.h,
              "mass": config.payload.mass, "Ixx": ixx, "Iyy": iyy, "Izz": izz}
    held = "H" if g.constraint == "fixed_H" else "L"
    values[held] = getattr(g, held)
    scalar = all(np.ndim(value) == 0 for value in changes.values())
    if "n" in changes:
        changes["r_a"] = np.asarray(changes.pop("n")) * changes.get("r_b", g.r_b)
    values |= changes
    w = np.asarray(config.effective_weights() if weights is None else weights, dtype=float)
    evaluation = evaluate(make_design(config.p, weights=w, constraint=g.constraint, **values))
    theta = np.where(evaluation.valid, np.degrees(evaluation.theta), np.nan)
    return float(theta[0]) if scalar and w.ndim == 1 else theta


@pytest.fixture
def direct_theta_deg():
    """:func:`_direct_theta_deg`: theta of a design built by hand, the reference the studies are held to."""
    return _direct_theta_deg


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)


#: The test files that take longest, run first: each pytest-xdist worker takes whole files
#: (`--dist loadfile`) in collection order (`--no-loadscope-reorder`: xdist would otherwise order files
#: by their number of tests), and a long file taken last leaves the other core idle while it runs.
#: The order is the CPU-seconds per file of a whole run (`-n 2`, 2026-12-21, on busy cores: 88, 61, 60,
#: 52, 48, 47, 35, 30, 22, 17, 15, 14, 9, 9, 9, 8, 7, 7, without test_docs.py's ~45: every code block of
#: the README and the site, second); the rest take under 4 s each.
LONGEST_FIRST = ("test_tradeoff.py", "test_docs.py", "test_optimize_search.py", "test_optimize.py", "test_bad_input.py",
                 "test_properties.py", "test_optimize_answer.py", "test_optimize_objective.py", "test_output.py",
                 "test_figures.py", "test_tolerance.py", "test_map.py", "test_process.py",
                 "test_sweep.py", "test_sweep_interrupt.py", "test_optimize_result.py", "test_finite_differences.py",
                 "test_map_edges.py")


def pytest_collection_modifyitems(session, config, items):
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: each file keeps its order
