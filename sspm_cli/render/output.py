"""Writing result files so that they never half-exist.

Each file is written to a temporary name in its destination folder and renamed into place once
complete, so an interrupted run leaves the previous file intact.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np


class OutputError(OSError):
    """An output location that cannot be written, phrased for the user."""


def prepare_folder(folder: str | Path) -> Path:
    """Create ``folder`` (and parents) or raise :class:`OutputError` saying why it cannot be written."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"--out {folder}: cannot create the folder: {exc.strerror or exc}") from None
    if not os.access(folder, os.W_OK):
        raise OutputError(f"--out {folder}: the folder is not writable; choose another with --out")
    return folder


@contextmanager
def atomic_path(path: str | Path):
    """Yield a temporary path beside ``path``; on success it is renamed onto ``path``."""
    path = Path(path)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    os.close(handle)
    try:
        yield Path(temporary)
        # mkstemp creates the file owner-only; give it the permissions a plain open() would
        os.chmod(temporary, 0o666 & ~_umask())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path: str | Path, text: str) -> Path:
    with atomic_path(path) as temporary:
        temporary.write_text(text, encoding="utf-8")
    return Path(path)


def to_jsonable(value):
    """Numpy arrays and scalars to lists and floats; NaN and infinity to None (valid JSON)."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, Path):
        return str(value)
    return value


def dumps(value) -> str:
    return json.dumps(to_jsonable(value), indent=2, allow_nan=False)


def write_json(path: str | Path, value) -> Path:
    return write_text(path, dumps(value) + "\n")


def write_summary(path: str | Path, report: dict, details: list[dict]) -> Path:
    """Write a command's ``report`` as JSON to ``path`` with the files it comes with: ``files`` (their
    paths) and ``file_details`` (one ``{"path", "kind", ...}`` entry each)."""
    report["files"] = [entry["path"] for entry in details]
    report["file_details"] = details
    return write_json(path, report)
