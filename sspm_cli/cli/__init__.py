"""The ``sspm`` command line: the typer app and its option parsing. Every ``--flag`` lives here.

The only layer that imports typer.  :func:`main` is the ``sspm`` entry point; it imports the app
itself, so that a Ctrl-C while the libraries load ends quietly too.  Modules: ``app`` (the typer app,
its global flags, the inner ``main``), ``commands/`` (one module per command: parse, call, render),
``subcommand`` (what every command shares: its declaration, error mapping and exit codes),
``options`` (the shared option declarations and option values as text), ``consoles`` (what a call
prints, passed down to each command).
"""

from __future__ import annotations

import functools
import signal
import sys
import threading
import types
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .app import app

__all__ = ["app", "main", "run"]

from .exit_codes import EXIT_INTERRUPTED


def _deliver_again(unraisable, previous=sys.__unraisablehook__) -> None:
    """``sys.unraisablehook`` while sspm runs (``previous``: the hook it stands in for).  A Ctrl-C that
    lands in a finaliser or weakref callback (matplotlib has many) cannot propagate there, and Python
    would print "Exception ignored ... Traceback" and carry on as if no key was pressed; it is raised
    again, once that callback returns, in the main thread (then handled as every Ctrl-C: one line,
    exit 130)."""
    if _INTERRUPT_SEEN and not issubclass(unraisable.exc_type, KeyboardInterrupt):
        # a finaliser of an object that Ctrl-C left half-built (zipfile's ZipFile.__del__ without its
        # _writing attribute): the interruption, already told in one line, is what happened
        return
    if issubclass(unraisable.exc_type, KeyboardInterrupt):
        import threading

        # from another thread, once the main thread has left this hook: raised in the hook it would be
        # "ignored" once more; should it land in a callback again, this hook sends it again
        threading.Thread(target=_interrupt_after_hook, args=(threading.main_thread().ident,), daemon=True).start()
        return
    previous(unraisable)


def _interrupt_after_hook(main_ident) -> None:
    """Send SIGINT to the main thread once no frame of :func:`_deliver_again` is on its stack."""
    import _thread
    import time

    while True:
        frame = sys._current_frames().get(main_ident)
        while frame is not None and frame.f_code is not _deliver_again.__code__:
            frame = frame.f_back
        if frame is None:
            _thread.interrupt_main()
            return
        time.sleep(0.001)


#: Set once a Ctrl-C (SIGINT) reached this process: later errors of finalisers are its consequences.
_INTERRUPT_SEEN = False


def _note_interrupt(signum, frame) -> None:
    """SIGINT while sspm runs: noted (:data:`_INTERRUPT_SEEN`), then Python's own KeyboardInterrupt."""
    global _INTERRUPT_SEEN
    _INTERRUPT_SEEN = True
    signal.default_int_handler(signum, frame)


def main(argv: list[str] | None = None) -> int:
    """Run ``sspm`` on ``argv`` (default: the process's arguments); returns the exit code."""
    previous = sys.unraisablehook
    sys.unraisablehook = functools.partial(_deliver_again, previous=previous)
    global _INTERRUPT_SEEN
    _INTERRUPT_SEEN = False
    noted = threading.current_thread() is threading.main_thread() and \
        signal.getsignal(signal.SIGINT) is signal.default_int_handler
    if noted:
        signal.signal(signal.SIGINT, _note_interrupt)
    try:
        try:
            from .app import main as run
        except KeyboardInterrupt:
            sys.stderr.write("interrupted: sspm did not start; nothing was written\n")
            return EXIT_INTERRUPTED
        return run(argv)
    finally:
        sys.unraisablehook = previous
        if noted:
            signal.signal(signal.SIGINT, signal.default_int_handler)


def run() -> None:
    """The ``sspm`` process: :func:`main` on the process's arguments, then the process ends with its
    exit code without Python's own shutdown, which tears down every module and object one by one
    (0.1-0.3 s here, a seventh of ``sspm evaluate``): the output is flushed and the ``atexit``
    handlers run first (Dask, multiprocessing), and where another thread is still running the
    ordinary exit is taken, so that it finishes as it would."""
    import atexit
    import os
    import threading

    code = main()
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except (OSError, ValueError):  # a closed pipe (sspm ... | head): the reader has what it wanted
        pass
    if any(thread.is_alive() and not thread.daemon for thread in threading.enumerate()
           if thread is not threading.main_thread()):
        sys.exit(code)
    try:
        atexit._run_exitfuncs()
    except KeyboardInterrupt:
        code = EXIT_INTERRUPTED
    os._exit(code)


def __getattr__(name: str) -> Any:
    if name == "app":
        from .app import app

        return app
    raise AttributeError(f"module 'sspm_cli.cli' has no attribute {name!r}")


class _Package(types.ModuleType):
    """This package, whose ``app`` is the typer app: importing the module ``sspm_cli.cli.app`` binds the
    package's attribute of that name to the module, which this keeps the module's app instead (the
    module itself stays ``sys.modules["sspm_cli.cli.app"]``)."""

    def __setattr__(self, name: str, value: Any) -> None:
        if name == "app" and isinstance(value, types.ModuleType):
            value = value.app
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
