"""Files never half-exist: atomic writes, interrupted writes, JSON without NaN."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from sspm_cli.render.output import atomic_path, dumps, write_json, write_text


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


def test_ctrl_c_exits_130_with_a_message(tmp_path):
    """SIGINT during a command: exit code 130, a one-line note, no traceback."""
    code = ("import time, sspm_cli.cli.commands as cli\n"
            "@cli.app.command()\n@cli.user_errors\ndef slow():\n    time.sleep(30)\n"
            "import sys; sys.argv = ['sspm', 'slow']; sys.exit(cli.main())\n")
    process = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    time.sleep(3)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=30)
    assert process.returncode == 130
    assert "interrupted" in err and "Traceback" not in err


def test_files_get_ordinary_permissions(tmp_path):
    import os
    target = write_text(tmp_path / "result.txt", "x")
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    assert os.stat(target).st_mode & 0o777 == os.stat(plain).st_mode & 0o777
