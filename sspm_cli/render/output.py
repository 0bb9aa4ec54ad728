"""Writing result files so that they never half-exist and a folder holds one complete run.

Each file is written to a temporary name in its destination folder and renamed into place once
complete, so an interrupted run leaves the previous file intact.  A command's files go through one
:class:`RunFolder`: written into a temporary folder inside the destination, then moved into place
together at the end (the summary JSON, which lists them, last), the command's own earlier files
that this run does not write removed, and never over the input config.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import tempfile
import threading
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from ..plain_data import finite_or_none


class OutputError(OSError):
    """An output location that cannot be written, phrased for the user."""


class WriteError(OutputError):
    """Writing the results failed part-way (disk full, a folder in the way, permissions): nothing of
    the run was put in place."""


def prepare_folder(folder: str | Path) -> Path:
    """Create ``folder`` (and parents) or raise :class:`OutputError` saying why it cannot be written."""
    if str(folder) == "":
        raise OutputError("--out is empty: give a folder (--out . for the current one)")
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
        return finite_or_none(value)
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


#: Prefix of the temporary folder a run is written into (inside its destination folder).
STAGING_PREFIX = ".sspm-run-"


def _same_file(path: Path, others: list[str]) -> bool:
    return os.path.realpath(path) in others


class RunFolder:
    """The files of one run of a command, put into ``folder`` together.

    Writers write each file at :meth:`file` (inside a temporary folder in ``folder``) and list it by
    :meth:`final` (where it ends up); :meth:`commit` then removes the previous ``summary`` (the JSON
    that lists a run's files), removes the files that summary listed (and the ``owned`` names) which
    this run does not write, moves the new files into place and the new summary last, so that a
    summary present always describes the files beside it (a process killed within those renames leaves
    their plan, and the next run into the folder finishes them: :func:`_remove_abandoned_runs`).  Made
    before the computing (the folder is
    created then, so that a bad ``--out`` is reported at once); the files are written in a ``with``
    block, committed when it ends normally and discarded (nothing changed) when it raises.

    ``protected``: paths that are never written over or removed (the input configs): a file of the
    run that would be one of them is written as ``<config stem>_<name>`` instead (see :attr:`notes`).
    """

    def __init__(self, folder: str | Path, summary: str | None, protected=(), owned=()):
        self.folder = prepare_folder(folder)
        self.summary = summary
        self.owned = tuple(owned)
        self._protected = [os.path.realpath(path) for path in protected]
        self._protected_stems = [Path(path).stem for path in protected]
        self.notes: list[str] = []
        self._names: dict[str, str] = {}
        self.staging: Path | None = None

    def __enter__(self) -> "RunFolder":
        """Start writing: the temporary folder is made here (the destination was made at once, so
        that a folder that cannot be written is reported before any computing)."""
        _remove_abandoned_runs(self.folder)
        try:
            self.staging = Path(tempfile.mkdtemp(prefix=f"{STAGING_PREFIX}{os.getpid()}-", dir=self.folder))
        except OSError as exc:
            raise OutputError(f"--out {self.folder}: cannot write into the folder: {exc.strerror or exc}") from None
        return self

    def _name(self, name: str) -> str:
        if name not in self._names:
            final = name
            while _same_file(self.folder / final, self._protected):
                final = f"{self._protected_stems[self._protected.index(os.path.realpath(self.folder / final))]}_{final}"
            if final != name:
                self.notes.append(f"note: {self.folder / name} is the input config, which sspm never writes "
                                  f"over: writing {self.folder / final} instead")
            self._names[name] = final
        return self._names[name]

    def file(self, name: str) -> Path:
        """Where a writer writes the file ``name`` of this run (a temporary folder until the commit);
        ``sub/name``: a file of the run's own subfolder ``sub``, which the commit puts in place whole
        (replacing the previous run's)."""
        if self.staging is None:
            raise RuntimeError("RunFolder.file: write inside a 'with' block of the run folder")
        path = self.staging / self._name(name)
        path.parent.mkdir(parents=True, exist_ok=True)
        return path

    def final(self, name: str) -> Path:
        """Where the file ``name`` of this run ends up (the path its summary lists)."""
        return self.folder / self._name(name)

    def _listed(self) -> list[Path]:
        """Every file the previous run's summary lists (anywhere)."""
        if self.summary is None:
            return []
        try:
            files = json.loads((self.folder / self.summary).read_text(encoding="utf-8")).get("files", [])
        except (OSError, ValueError, AttributeError):
            files = []
        if isinstance(files, dict):
            files = list(files.values())
        return [Path(str(path)) for path in files if isinstance(path, (str, int, float))]

    def _blocked(self, final: Path) -> bool:
        """Whether the folder ``final`` stands where this run puts its subfolder of the same name and is
        not the previous run's (holds anything that run's summary does not list)."""
        listed = {os.path.realpath(path) for path in self._listed()}
        for root, folders, files in os.walk(final):
            if any(os.path.realpath(os.path.join(root, name)) not in listed for name in files):
                return True
        return False

    def _previous(self) -> list[Path]:
        """The files of the previous run of this command: its summary, the files it listed and
        the ``owned`` names, each directly inside the folder."""
        listed = ([self.folder / self.summary] if self.summary is not None else []) + self._listed()
        listed += [self.folder / name for name in self.owned]
        inside = os.path.realpath(self.folder)
        return [path for path in listed
                if os.path.realpath(path.parent) == inside and not _same_file(path, self._protected)
                and (path.is_file() or path.is_symlink())]

    def commit(self) -> None:
        """Put the run's files in place (see the class docstring)."""
        assert self.staging is not None
        finals = {name: self.folder / name for name in os.listdir(self.staging)}
        summary = self._names.get(self.summary) if self.summary is not None else None
        blocked = [str(final) for name, final in finals.items() if final.is_dir() and not final.is_symlink()
                   and (not (self.staging / name).is_dir() or self._blocked(final))]
        if blocked:
            self.discard()
            raise WriteError(f"{blocked[0]}: is a folder, where sspm writes a file of this run; move it away or "
                             f"choose another --out (nothing was changed)")
        stale = [path.name for path in self._previous() if path.name not in finals or path.name == summary]
        with _no_interrupt():
            try:
                _put_in_place(self.staging, self.folder, stale, summary)
            except OSError as exc:
                raise WriteError(f"{self.folder}: could not put the results in place: {exc.strerror or exc}"
                                 + (f" ({exc.filename})" if exc.filename else "")) from None
            finally:
                self.discard()

    def discard(self) -> None:
        if self.staging is not None:
            shutil.rmtree(self.staging, ignore_errors=True)
            self.staging = None

    def __exit__(self, kind, error, traceback) -> None:
        if kind is None:
            self.commit()
            return
        self.discard()
        if isinstance(error, OSError) and not isinstance(error, OutputError):
            raise WriteError(f"{self.folder}: could not write the results: {error.strerror or error}; "
                             f"nothing was changed") from None


#: The plan of a commit, written into the staging folder before its first change to the destination:
#: a run killed part-way through its renames (SIGKILL cannot be held) is finished from it by the next run.
COMMIT_PLAN = ".commit.json"
#: A previous run's subfolder is moved into the staging folder under this prefix as its own is moved in.
REPLACED_PREFIX = ".replaced-"


def _put_in_place(staging: Path, folder: Path, stale: list[str], summary: str | None) -> None:
    """Remove the ``stale`` files of ``folder``, then move every file of ``staging`` into it, the
    ``summary`` last, so that a summary present describes the files beside it.  The plan is written
    first (:data:`COMMIT_PLAN`); every step can be done again, so a commit that was cut short is
    finished by calling this once more (:func:`_remove_abandoned_runs`)."""
    plan = staging / COMMIT_PLAN
    if not plan.exists():
        write_text(plan, json.dumps({"stale": stale, "summary": summary}))
    for name in stale:
        (folder / name).unlink(missing_ok=True)
    names = [name for name in os.listdir(staging) if name not in (COMMIT_PLAN, summary)
             and not name.startswith(REPLACED_PREFIX)]
    for name in names + ([summary] if summary is not None and (staging / summary).exists() else []):
        if (staging / name).is_dir() and (folder / name).is_dir():
            # the previous run's subfolder: moved into the staging folder, removed with it
            os.replace(folder / name, staging / f"{REPLACED_PREFIX}{name}")
        os.replace(staging / name, folder / name)


def _finish_commit(staging: Path, folder: Path) -> None:
    """Finish the commit planned in the staging folder of a killed run, if it was cut short: its summary
    (moved last) or, without one, any of its files is still there.  No plan: killed before its commit."""
    try:
        plan = json.loads((staging / COMMIT_PLAN).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return
    if not isinstance(plan, dict):
        return
    stale = [name for name in plan.get("stale") or [] if isinstance(name, str) and Path(name).name == name]
    summary = plan.get("summary") if isinstance(plan.get("summary"), str) else None
    left = (staging / summary).exists() if summary is not None else \
        any(name != COMMIT_PLAN for name in os.listdir(staging))
    if left:
        _put_in_place(staging, folder, stale, summary)


def _remove_abandoned_runs(folder: Path) -> None:
    """Deal with the temporary folders of runs whose process is gone (killed, e.g. by SIGKILL):
    ``.sspm-run-<pid>-*`` of a process id that no longer exists.  One killed before its commit is
    removed (the folder is as it was); one killed during its commit's renames is finished first
    (its plan, :data:`COMMIT_PLAN`, says what was left), so the folder holds one complete run."""
    for entry in folder.glob(f"{STAGING_PREFIX}*"):
        pid = entry.name[len(STAGING_PREFIX):].split("-")[0]
        if not (pid.isdigit() and entry.is_dir()) or int(pid) == os.getpid():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            try:
                _finish_commit(entry, folder)
            except OSError:
                pass  # left as it is; the folder is no worse than the kill left it
            shutil.rmtree(entry, ignore_errors=True)
        except OSError:  # another user's live process
            pass


@contextmanager
def _no_interrupt():
    """Hold Ctrl-C (SIGINT) while a run's files are moved into place, so the folder is never left
    between two runs by it; the interrupt is raised right after.

    Held by a Python handler that notes it, not by blocking the signal: a signal that the main thread
    blocks is delivered to another thread that does not (a Python thread, a library's native worker),
    and Python raises KeyboardInterrupt in the main thread all the same, in the middle of the renames
    (a Ctrl-C as a tolerance run's files moved in left its folder without a summary, 5 runs of 8)."""
    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGINT) is None:
        yield  # a handler can only be set (and one set outside Python restored) in the main thread
        return
    held: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: held.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if held:
            signal.raise_signal(signal.SIGINT)  # to the previous handler: KeyboardInterrupt, as if it came now
