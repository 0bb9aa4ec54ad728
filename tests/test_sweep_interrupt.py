"""Ctrl-C during a sweep on a 2-worker local cluster (issue 27): exit 130, one line saying what is kept,
none of Dask's own tracebacks (the nanny's KeyboardInterrupt, ``AssertionError: Status.init``), and the
same command resumes to a complete sweep."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _sweep(out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "sspm_cli", "sweep", "case_a", "--param", "geometry.n=0.3:1:12",
            "--param", "geometry.h=-0.5:0.1:4", "--specs", "--chunk-size", "2", "--out", str(out), *extra]


def _own_group_with_ctrl_c():
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # as a terminal's foreground job has it
    os.setpgrp()


def test_ctrl_c_during_a_two_worker_sweep(tmp_path):
    out = tmp_path / "sweep"
    env = dict(os.environ, PYTHONPATH=str(ROOT), COLUMNS="200")
    process = subprocess.Popen(_sweep(out, "--workers", "2"), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, env=env, preexec_fn=_own_group_with_ctrl_c)
    try:
        deadline = time.monotonic() + 120
        dataset = out / "sweep.parquet"
        while time.monotonic() < deadline and process.poll() is None:
            if dataset.is_dir() and any(dataset.glob("chunk-*.parquet")):
                break
            time.sleep(0.1)
        assert process.poll() is None, process.communicate()
        os.killpg(process.pid, signal.SIGINT)  # what Ctrl-C does: the whole foreground group
        _, stderr = process.communicate(timeout=90)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.communicate()
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr and "Error" not in stderr, stderr
    assert stderr.strip().splitlines()[-1].startswith("interrupted: "), stderr
    kept = len(list((out / "sweep.parquet").glob("chunk-*.parquet")))
    assert 1 <= kept < 24
    resumed = subprocess.run(_sweep(out, "--workers", "0", "--json"), capture_output=True, text=True, env=env,
                             timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    report = json.loads(resumed.stdout)
    assert report["chunks_skipped"] == kept and report["chunks_run"] == 24 - kept and report["designs"] == 48
