"""The one matplotlib set-up of every sspm figure: renderer, style, fonts, pixel density, PNG writing.

Figures are :class:`matplotlib.figure.Figure` objects drawn by the Agg renderer attached to each one,
never through pyplot: no display is needed, no global backend is switched and no figure is left
registered anywhere, so a program that imports sspm keeps its own matplotlib state.  Each figure
writer runs under :func:`styled` (the shared rc settings, applied while its artists are created) and
saves through :func:`save_png`.  Fonts are matplotlib's bundled DejaVu, so a figure has the same
pixels on every machine.
"""

from __future__ import annotations

import functools
from pathlib import Path

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .output import atomic_path

#: Pixels per inch of every figure (the size a figure's entry in a run's JSON gives in pixels).
DPI = 150
#: Line colours of the designs of one figure, in order.
COLORS = ("#1f5fa8", "#d9730d", "#2e8b57", "#8e44ad")
#: Colour map of theta (perceptually uniform, legible in grey and to colour-blind readers).
CMAP = "viridis"

STYLE = {
    "font.family": "DejaVu Sans",
    "mathtext.fontset": "dejavusans",
    "font.size": 10.0,
    "figure.dpi": DPI,  # layout and text are measured at the pixel density they are saved at
    "savefig.dpi": DPI,
    "image.cmap": CMAP,
    "axes.titlesize": 11.0,
    "legend.fontsize": 9.0,
    "grid.color": "#dddddd",
    "grid.linewidth": 0.6,
    "axes.axisbelow": True,
    "figure.autolayout": False,
    "figure.constrained_layout.use": False,
}


def style():
    """A context in which :data:`STYLE` holds (rc settings apply to the artists created while they
    are active, so a figure is built inside it from start to savefig)."""
    return matplotlib.rc_context(STYLE)


def styled(writer):
    """Decorator of a figure writer: run it under :func:`style`."""

    @functools.wraps(writer)
    def wrapper(*args, **kwargs):
        with style():
            return writer(*args, **kwargs)

    return wrapper


def new_figure(size: tuple[float, float], layout: str | None = "constrained") -> Figure:
    """An empty figure of ``size`` inches at :data:`DPI`, with its own Agg canvas."""
    figure = Figure(figsize=size, dpi=DPI, layout=layout)
    FigureCanvasAgg(figure)
    return figure


def freeze_layout(figure: Figure) -> None:
    """Lay ``figure`` out now, from what it holds so far (axes, labels, titles, colour bars,
    legends), and keep those positions.

    The layout engine runs once, here, measuring the tight boxes it needs itself; savefig with an
    engine would draw the whole figure once more only to run it.  The artists added after this call
    (a million-cell image, contours, markers inside the axes) do not move the axes.  The pixels are
    those of matplotlib's own way (tests/test_figures.py compares them)."""
    engine = figure.get_layout_engine()
    if engine is not None:
        engine.execute(figure)
    # no engine at all ("none" leaves a placeholder, and savefig draws twice for any engine); the
    # style holds figure.autolayout and figure.constrained_layout.use off, so None means none
    figure.set_layout_engine(None)


def _tight_box(figure: Figure):
    """What savefig's bbox_inches="tight" crops to (the drawn extent plus savefig.pad_inches),
    measured without the whole extra draw savefig makes for it."""
    renderer = figure.canvas.get_renderer()
    return figure.get_tightbbox(renderer).padded(matplotlib.rcParams["savefig.pad_inches"])


def save_png(figure: Figure, path: str | Path, tight: bool = False) -> Figure:
    """Write ``figure`` as a PNG at ``path`` (atomically: complete or not at all); ``tight`` crops it
    to what is drawn (the pixel size then follows the content).  Returns the figure."""
    freeze_layout(figure)  # a figure not laid out yet is laid out without an extra draw
    with atomic_path(path) as temporary:
        # zlib level 1 instead of PIL's 6: the same pixels in a somewhat larger file, written in a
        # fraction of the time (the encoder is a large part of a big map's file writing)
        figure.savefig(temporary, dpi=DPI, format="png", bbox_inches=_tight_box(figure) if tight else None,
                       pil_kwargs={"compress_level": 1})
    return figure
