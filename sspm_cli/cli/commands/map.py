"""``sspm map``: theta over two design parameters (the paper's Figs. 3-7)."""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import List, Optional

import typer

from ...config.load import ConfigError
from ...studies.map_space import PARAMETERS as MAP_PARAMETERS  # names and default ranges for --help
from ..consoles import Consoles
from ..options import CONFIG, ConfigInput, JsonOption, out_option, parse_ranges, parse_resolution, run_folder
from ..subcommand import command

_MAP_PARAMETER_HELP = "; ".join(f"{p.name} {p.default}" + (f" {p.plain_unit}" if p.unit else "")
                                for p in MAP_PARAMETERS.values())
#: The interpreter's switch interval (s) while the figures' imports run beside the grid (Python's is 5 ms).
PREPARATION_SWITCH_INTERVAL = 0.0005
#: Above this many designs the grid's progress is shown (a live bar, or one line into a file or pipe).
ANNOUNCE_DESIGNS = 1_000_000


@command("map", short_help='theta over two design parameters (Figs. 3-7): refined optimum, acceptable region.')
def map_(
    consoles: Consoles,
    config: ConfigInput = CONFIG,
    params: str = typer.Option(
        ..., "--params", metavar="P1,P2",
        help=f"The two parameters to map, from: {', '.join(MAP_PARAMETERS)}. H only on fixed_H designs, L only "
             f"on fixed_L ones. Default ranges: {_MAP_PARAMETER_HELP}."),
    range_: List[str] = typer.Option(
        [], "--range", metavar="P=LO:HI", help="Override a parameter's range, e.g. --range h=-0.5:0.5 (repeatable)."),
    resolution: str = typer.Option(
        "201", "--resolution", metavar="N|N1xN2", help="Grid points per axis: N for both, or N1xN2."),
    threshold: float = typer.Option(
        10.0, "--threshold", metavar="DEG", help="The acceptable coupling angle: theta <= DEG (the paper's 10 deg)."),
    parts: bool = typer.Option(
        False, "--parts", help="Also theta of each of the five joint parts alone (Figs. 3, 4): a six-panel figure."),
    surface: bool = typer.Option(False, "--surface", help="Also the 3-D surface view (the paper's \"3D map\")."),
    as_json: bool = JsonOption,
    out: Optional[Path] = out_option("map-<P1>-<P2>/"),
):
    """theta over a grid of two design parameters (the paper's Figs. 3-7), every other parameter the
    config's: a heatmap with the acceptable region (theta <= --threshold), the config's design (white)
    and the refined optimum (red), the grid as CSV/NPZ, and a summary. On an (alpha, beta) map theta
    depends on alpha + beta only: the optimum reported is the line alpha + beta = s*. Pose coordinates
    (x, y, z, rx, ry, rz: any two, or one with a design parameter) map theta over the workspace on the
    model at a moved pose, masked outside the stroke/joint limits; the summary gives the largest theta.

    Example: sspm map --params n,h --set geometry.alpha=0 --set geometry.beta=0 --parts --surface
    """
    # the study itself, not sspm_cli.api: that door imports every study (SciPy's linear algebra and
    # special functions, the optimiser) before the grid starts; the options are checked here already
    from ...render.map_files import MAP_SUMMARY, write_map_files
    from ...render.tables import map_tables
    from ...reports.map import map_report
    from ...studies.maps import coupling_map

    cfg = config.load()
    names = _two_names(cfg, params)

    def start():  # the study has accepted the inputs: what only this command checks, then its folder
        if not 0 < threshold < 90:
            raise ConfigError(f"--threshold {threshold:g}: give an angle in degrees between 0 and 90")
        folder = run_folder(out, config.file, f"map-{names[0]}-{names[1]}", MAP_SUMMARY)
        figures.start()  # what the refinement and the figures need, loaded while the grid is evaluated
        return folder

    figures = _FigurePreparation()
    with contextlib.ExitStack() as shown:
        progress = _GridProgress(consoles, start, shown)
        result = coupling_map(cfg, names, parse_ranges(range_), parse_resolution(resolution), parts,
                              progress=progress)
    folder = progress.folder if progress.folder is not None else start()  # (a study that reported no progress)
    if result.masked == result.points:
        consoles.say("warning: every grid point is masked (no machine exists there); change --range")
    report = map_report(result, threshold)
    figures.wait()
    with folder:
        details = write_map_files(folder, result, report, parts, surface)
    consoles.say_run(folder, f"wrote {len(details)} files into {folder.folder}")
    consoles.emit(report, as_json, map_tables)


def _two_names(cfg, params: str) -> list[str]:
    """The two parameter names of ``--params`` (the study checks the names: one name is a map of its
    own there, so a single name is checked before it is refused)."""
    from ...studies.map_space import check_params

    given = [name.strip() for name in params.split(",")]
    if len(given) > 2:
        raise ConfigError(f"--params: give two parameter names separated by a comma, e.g. --params n,h "
                          f"(got {len(given)})")
    if len(given) < 2:
        check_params(cfg, given)
        raise ConfigError(f"--params {params}: give two parameter names separated by a comma, e.g. --params n,h")
    return given


class _FigurePreparation:
    """SciPy's optimiser (the refinement) and matplotlib with the fonts and mathtext of the figures
    (:func:`sspm_cli.render.map_plot.prepare`), loaded in a background thread while the grid's numpy work
    runs: on a second core, and in the gaps where numpy holds no lock.  :meth:`wait` before drawing
    (the preparation sets matplotlib's rc settings while it runs)."""

    def __init__(self):
        self.thread = None

    def start(self) -> None:
        import threading

        self.thread = threading.Thread(target=self._load, name="sspm-map-figures", daemon=True)
        self.thread.start()

    @staticmethod
    def _load() -> None:
        import sys

        # while this thread holds the interpreter's lock (imports are Python code) the grid's thread
        # waits for it after every numpy call, up to the switch interval (5 ms): a shorter one, while
        # both run, keeps the grid from waiting on the imports
        interval = sys.getswitchinterval()
        sys.setswitchinterval(min(interval, PREPARATION_SWITCH_INTERVAL))
        try:
            import scipy.optimize  # noqa: F401  (the refinement's SLSQP)

            from ...render import map_plot

            map_plot.prepare()
        except Exception:  # noqa: BLE001  the command's own imports and figures report any problem
            return
        finally:
            sys.setswitchinterval(interval)

    def wait(self) -> None:
        if self.thread is not None:
            self.thread.join()


class _GridProgress:
    """The progress of the map's grid.  The study checks every input before its first batch of designs,
    so its first progress call is where the run starts: ``start()`` makes the run folder then (an input
    refused leaves nothing written), and a grid of more than :data:`ANNOUNCE_DESIGNS` designs is
    followed by a live bar (entered on ``shown``) or, into a file or pipe, one line."""

    def __init__(self, consoles: Consoles, start, shown: contextlib.ExitStack):
        self.consoles, self.start, self.shown = consoles, start, shown
        self.folder = None
        self.update = None

    def __call__(self, done: int, total: int) -> None:
        if self.folder is None:
            self.folder = self.start()
            self.update = self._shown(total)
        if self.update is not None:
            self.update(done, total)

    def _shown(self, total: int):
        stderr = self.consoles.stderr
        if total <= ANNOUNCE_DESIGNS or stderr.quiet:
            return None
        if not stderr.is_terminal:  # no live bar into a file or pipe: one line instead
            self.consoles.say(f"map: evaluating {total:,} designs ...")
            return None
        from rich.progress import BarColumn, TextColumn, TimeRemainingColumn

        return self.shown.enter_context(self.consoles.progress_bar(
            TextColumn("map"), BarColumn(), TextColumn("{task.completed:,}/{task.total:,} designs"),
            TimeRemainingColumn()))

