"""Figures of coupling maps (the paper's Figs. 3-7): heatmap, per-part panels, 3-D surface.

Plotting only: every number drawn is computed in :mod:`sspm_cli.studies.maps` (or the optimiser).
Figures are made and saved through :mod:`sspm_cli.render.canvas`, at a fixed pixel size (no tight
bounding box).  Every function returns the figure it saved.

A marked point is a :class:`Marker`; its ``label`` is the one name it has on the figure, in the
legend and (for the commands' own points) in the tables and the JSON: ``config``, ``refined
optimum``, ``start on this map``, ``final``.  A legend lists only what the figure draws.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib import colormaps, colors, patheffects
from matplotlib.cm import ScalarMappable
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from . import canvas
from .numbers import theta_label

#: Figure sizes in inches; at :data:`canvas.DPI` they give the pixel sizes of :func:`pixel_size`.
SIZES = {"map": (8.4, 7.0), "parts": (15.0, 9.4), "surface": (9.0, 7.4)}
MASK_COLOR = "#cfcfcf"
SURFACE_MAX_SIDE = 140  # a 3-D surface of more facets than this per side draws no more detail


def prepare() -> None:
    """Load what the first figure of a process would otherwise load as it is drawn: the font look-ups
    of its text sizes (matplotlib caches them for the process), the mathtext parser and its fonts (the
    axis labels), the contour library and PIL's image plugins.  The map command runs this in a
    background thread while its grid is evaluated; nothing is drawn."""
    import contourpy  # noqa: F401  (imported by the first contour)
    from matplotlib import font_manager, mathtext
    from matplotlib.font_manager import FontProperties
    from PIL import Image

    Image.preinit()  # (the PNG writer's plugins)
    with canvas.style():
        for size in _TEXT_SIZES:
            for fallback in (True, False):  # (a text's own look-up, without the fallback)
                font_manager.findfont(FontProperties(size=size), fallback_to_default=fallback)
        mathtext.MathTextParser("agg").parse("$h$", dpi=canvas.DPI, prop=FontProperties(size=10.0))


#: The text sizes (points) of the map figures: legends, marker labels, ticks and axis labels, titles.
_TEXT_SIZES = (8.0, 8.5, 9.0, 10.0, 11.0, 12.0)


def pixel_size(kind: str) -> tuple[int, int]:
    """(width, height) in pixels of the figure ``kind`` ("map", "parts" or "surface")."""
    width, height = SIZES[kind]
    return round(width * canvas.DPI), round(height * canvas.DPI)


@dataclass(frozen=True)
class Marker:
    """A point to mark: where, its theta, its name (``label``: the same words beside the point and
    in the legend) and how it is drawn (``kind``: a key of :data:`MARKER_STYLES`)."""

    x: float
    y: float
    theta_deg: float
    label: str
    kind: str = "config"


#: How each kind of point is drawn: the config's (or a run's start), an optimum, another optimum
#: (the step (c) variant not carried on), the final design of a run.
MARKER_STYLES = {
    "config": {"marker": "o", "ms": 10, "mfc": "white", "mec": "black", "mew": 1.6},
    "optimum": {"marker": "*", "ms": 17, "mfc": "#e41a1c", "mec": "white", "mew": 1.2},
    "other": {"marker": "*", "ms": 15, "mfc": "white", "mec": "#e41a1c", "mew": 1.4},
    "final": {"marker": "D", "ms": 9, "mfc": "#ffb000", "mec": "black", "mew": 1.4},
}
MARKER_STYLES["projected"] = {"marker": "D", "ms": 9, "mfc": "none", "mec": "#b07800", "mew": 1.8}
#: The largest theta of a map over poses (what matters there, not a minimum).
MARKER_STYLES["largest"] = {"marker": "^", "ms": 13, "mfc": "#e41a1c", "mec": "white", "mew": 1.2}
_TEXT = {"config": "black", "optimum": "#b10000", "other": "#b10000", "final": "black", "projected": "#6b4a00",
         "largest": "#b10000"}
_FRAME = {"config": "black", "optimum": "#e41a1c", "other": "#e41a1c", "final": "#b07800", "projected": "#b07800",
          "largest": "#e41a1c"}
_LAYER = {"config": 6, "other": 7, "optimum": 8, "final": 9, "projected": 9, "largest": 8}
#: The shade over the region where the specs fail (``map_figure``'s ``failing``): darkened, hatched.
FAILING_SHADE = (0.0, 0.0, 0.0, 0.35)
#: The threshold contour's look: white over a black stroke, so it reads on any colour.
_STROKE = [patheffects.withStroke(linewidth=3.0, foreground="black")]


def _cmap():
    return colormaps[canvas.CMAP].with_extremes(bad=MASK_COLOR)


def _norm(*arrays, span: bool = False) -> colors.Normalize:
    """0 to the largest theta on a square-root scale: the low, acceptable end (where the design
    choices are) gets as much colour as the rest.  ``span``: the smallest to the largest theta on a
    linear scale instead (a map over poses, whose theta lies far from 0 and whose largest matters)."""
    finite = [a[np.isfinite(a)] for a in arrays]
    top = max([float(a.max()) for a in finite if a.size] + [1e-9])
    if span:
        low = min([float(a.min()) for a in finite if a.size] + [top])
        return colors.Normalize(vmin=low, vmax=top if top > low else low + 1e-9)
    return colors.PowerNorm(gamma=0.5, vmin=0.0, vmax=top)


def _extent(x, y):
    dx = (x[-1] - x[0]) / max(len(x) - 1, 1)
    dy = (y[-1] - y[0]) / max(len(y) - 1, 1)
    return [x[0] - dx / 2, x[-1] + dx / 2, y[0] - dy / 2, y[-1] + dy / 2]


def _label_bar(bar, norm, threshold_deg) -> None:
    """Colour bar ticks that read on the square-root scale (dense near 0), the threshold among them
    and marked across the bar."""
    if not isinstance(norm, colors.PowerNorm):  # a linear scale over the data's span: matplotlib's own ticks
        bar.set_label("coupling angle θ (deg)")
        if norm.vmin < threshold_deg < norm.vmax:
            bar.ax.axhline(threshold_deg, color="white", lw=2.0)
            bar.ax.axhline(threshold_deg, color="black", lw=0.8)
        return
    candidates = [0, 0.5, 1, 2, 5, 10, 20, 30, 45, 60, 75, 90]
    ticks = sorted({t for t in candidates if t <= norm.vmax} | ({threshold_deg} if threshold_deg <= norm.vmax else set()))
    bar.set_ticks(ticks)
    bar.set_ticklabels([f"{t:g}" for t in ticks])
    bar.set_label("coupling angle θ (deg)")
    if norm.vmin < threshold_deg < norm.vmax:
        bar.ax.axhline(threshold_deg, color="white", lw=2.0)
        bar.ax.axhline(threshold_deg, color="black", lw=0.8)


def _crosses(theta, threshold_deg) -> bool:
    """Whether the threshold contour exists on ``theta`` (the map has points on both sides)."""
    finite = np.isfinite(theta)
    return bool(finite.any() and np.nanmin(theta) < threshold_deg < np.nanmax(theta))


def _heat(ax, x, y, theta, norm, threshold_deg, mask) -> None:
    """One heatmap panel: theta (len(x), len(y)) as colour, masked cells grey and hatched, and the
    threshold contour."""
    # colour each cell once, here, and hand the picture over as RGBA: the same pixels as imshow of
    # the data with ``norm`` and nearest interpolation (PowerNorm(0.5, vmin=0) is sqrt(theta / vmax)),
    # without its masked-array pipeline; float32 in [0, 1], since imshow turns uint8 into that with a
    # masked division as slow as the rest of the drawing (a million-point map draws in a fraction of
    # the time)
    finite = np.isfinite(theta)
    cmap = _cmap()
    # the colour map's own lookup (index floor(N x), the top value in the last colour), on a float32 table
    table = cmap(np.arange(cmap.N)).astype(np.float32)
    if isinstance(norm, colors.PowerNorm):
        share = np.sqrt(np.where(finite, theta, 0.0) / norm.vmax)
    else:  # a linear scale from vmin
        share = np.clip((np.where(finite, theta, norm.vmin) - norm.vmin) / (norm.vmax - norm.vmin), 0.0, 1.0)
    index = np.minimum((share * cmap.N).astype(np.intp), cmap.N - 1)
    rgba = table[index.T]
    rgba[~finite.T] = colors.to_rgba(MASK_COLOR, 1.0)
    ax.imshow(rgba, origin="lower", extent=_extent(x, y), aspect="auto", interpolation="nearest")
    X, Y = np.meshgrid(x, y, indexing="ij")
    if mask.any():
        ax.contourf(X, Y, mask.astype(float), levels=[0.5, 1.5], colors="none", hatches=["////"])
    if _crosses(theta, threshold_deg):
        filled = np.where(finite, theta, np.nanmax(theta) + 1.0)  # no contour along the mask's edge
        contour = ax.contour(X, Y, filled, levels=[threshold_deg], colors="white", linewidths=1.4)
        contour.set_path_effects(_STROKE)


def _inside(marker: Marker | None, x, y) -> bool:
    return (marker is not None and np.isfinite(marker.x) and np.isfinite(marker.y)
            and min(x[0], x[-1]) <= marker.x <= max(x[0], x[-1]) and min(y[0], y[-1]) <= marker.y <= max(y[0], y[-1]))


#: Where a marker's label box may go, in order of preference: (x, y) offsets in points from the
#: point, as multiples of the side towards the middle of the axes (+1) or away from it (-1).
_LABEL_OFFSETS = [(1, 1), (1, -1), (-1, 1), (-1, -1), (1, 3), (1, -3), (-1, 3), (-1, -3)]


def _overlap(box, others) -> float:
    """The area ``box`` shares with ``others`` (display units)."""
    total = 0.0
    for other in others:
        width = min(box.x1, other.x1) - max(box.x0, other.x0)
        height = min(box.y1, other.y1) - max(box.y0, other.y0)
        if width > 0 and height > 0:
            total += width * height
    return total


def _mark(ax, markers: list[Marker], x, y, fontsize=9) -> None:
    """Each marker (not clipped: a point on the edge of the map shows whole) with its label and
    theta in a box.  A box goes towards the middle of the axes unless it would cover another marker,
    an earlier box or leave the axes; then to the first of :data:`_LABEL_OFFSETS` that does not
    (the least bad one when none is clear)."""
    from matplotlib.text import Text
    from matplotlib.transforms import Bbox

    renderer = ax.figure.canvas.get_renderer()
    frame = ax.get_window_extent(renderer)
    points = [ax.transData.transform((marker.x, marker.y)) for marker in markers]
    radius = [0.5 * MARKER_STYLES[m.kind]["ms"] * ax.figure.dpi / 72 for m in markers]
    dots = [Bbox.from_extents(p[0] - r, p[1] - r, p[0] + r, p[1] + r) for p, r in zip(points, radius)]
    boxes: list = []
    for k, (marker, point) in enumerate(zip(markers, points)):
        style = MARKER_STYLES[marker.kind]
        ax.plot(marker.x, marker.y, ls="none", zorder=_LAYER[marker.kind], clip_on=False, **style)
        inward = (-1 if point[0] > (frame.x0 + frame.x1) / 2 else 1, -1 if point[1] > (frame.y0 + frame.y1) / 2 else 1)
        best = None
        for fx, fy in _LABEL_OFFSETS:
            sx, sy = inward[0] * fx, inward[1] * fy
            label = ax.annotate(
                f"{marker.label}\n{theta_label(marker.theta_deg)}", (marker.x, marker.y),
                xytext=(14 * sx, 16 * sy), textcoords="offset points", ha="left" if sx > 0 else "right",
                va="bottom" if sy > 0 else "top", multialignment="left", fontsize=fontsize, zorder=10,
                color=_TEXT[marker.kind],
                bbox={"boxstyle": "round,pad=0.3", "fc": "white", "ec": _FRAME[marker.kind], "alpha": 0.9},
                arrowprops={"arrowstyle": "-", "color": "black", "lw": 0.8})
            label.update_positions(renderer)
            box = Text.get_window_extent(label, renderer).padded(0.4 * fontsize * ax.figure.dpi / 72)
            outside = box.width * box.height - _overlap(box, [frame])
            cost = _overlap(box, boxes + [d for j, d in enumerate(dots) if j != k]) + outside
            if best is None or cost < best[0]:
                if best is not None:
                    best[1].remove()
                best = (cost, label, box)
            else:
                label.remove()
            if cost == 0:
                break
        assert best is not None
        boxes.append(best[2])


def _legend_handles(threshold_deg: float | None, masked: int, mask_label: str, line: str | None,
                    markers: list[Marker]):
    """One entry per thing drawn: the threshold contour (``threshold_deg``, None when the map does
    not cross it), the markers, the optimal line and the masked cells."""
    handles = []
    if threshold_deg is not None:
        handles.append(Line2D([], [], color="white", lw=1.4, path_effects=_STROKE,
                              label=f"θ = {threshold_deg:g}° (acceptable: θ ≤ {threshold_deg:g}°)"))
    for marker in markers:
        style = MARKER_STYLES[marker.kind] | {"ms": 0.8 * MARKER_STYLES[marker.kind]["ms"]}
        handles.append(Line2D([], [], ls="none", label=marker.label, **style))
    if line:
        handles.append(Line2D([], [], color="#e41a1c", ls="--", lw=1.8, label=f"optimal line {line}"))
    if masked:
        handles.append(Patch(facecolor=MASK_COLOR, edgecolor="black", hatch="////",
                             label=f"masked: {mask_label} ({masked:,} points)"))
    return handles


def _title_pad(markers: list[Marker], y) -> float:
    """The title's distance (points) above the axes: more when a marker sits on the top edge, so the
    marker (drawn unclipped) does not run into the title."""
    return 15.0 if any(abs(m.y - y[-1]) <= 0.02 * abs(y[-1] - y[0]) for m in markers) else 6.0


@canvas.styled
def map_figure(path, x, y, theta_deg, mask, *, xlabel: str, ylabel: str, title: str, subtitle: str,
               threshold_deg: float, markers=(), line=None, line_label: str = "", mask_label: str = "no design",
               note: str | None = None, failing=None, failing_label: str = "", span: bool = False) -> Figure:
    """The coupling map heatmap (Figs. 5-7): theta (len(x), len(y)) in degrees.

    ``markers``: the points to mark (those outside the map are left out, of the figure and of its
    legend); ``line``: the two ends ((x0, y0), (x1, y1)) of an optimal line to draw (the
    alpha + beta = s* line; not drawn when it is a single point), ``line_label`` what it is;
    ``note``: a last title line; ``failing``: (len(x), len(y)) bool, a region to shade darker (where
    the specs fail), ``failing_label`` what it is; ``span``: the colour scale runs over theta's span,
    linearly (:func:`_norm`).
    """
    figure = canvas.new_figure(SIZES["map"])
    ax = figure.subplots()
    norm = _norm(theta_deg, span=span)
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(y[0], y[-1])
    _label_bar(figure.colorbar(ScalarMappable(norm=norm, cmap=_cmap()), ax=ax, pad=0.02), norm, threshold_deg)
    drawn = [marker for marker in markers if _inside(marker, x, y)]
    line_drawn = line is not None and tuple(line[0]) != tuple(line[1])
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title("\n".join([title, subtitle] + ([note] if note else [])), fontsize=11, pad=_title_pad(drawn, y))
    handles = _legend_handles(threshold_deg if _crosses(theta_deg, threshold_deg) else None, int(mask.sum()),
                              mask_label, line_label if line_drawn else None, drawn)
    shaded = failing is not None and bool(np.any(failing))
    if shaded:
        handles.append(Patch(facecolor=FAILING_SHADE, edgecolor="black", hatch="\\\\", label=failing_label))
    if handles:
        figure.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8.5, frameon=False)
    canvas.freeze_layout(figure)  # what follows is drawn once, at savefig
    _heat(ax, x, y, theta_deg, norm, threshold_deg, mask)
    if shaded:
        X, Y = np.meshgrid(x, y, indexing="ij")
        ax.contourf(X, Y, np.asarray(failing, dtype=float), levels=[0.5, 1.5], colors=[FAILING_SHADE],
                    hatches=["\\\\"], zorder=2)
    if line_drawn:
        (x0, y0), (x1, y1) = line
        ax.plot([x0, x1], [y0, y1], "--", color="#e41a1c", lw=1.8, zorder=5)
    _mark(ax, drawn, x, y)
    return canvas.save_png(figure, path)


@canvas.styled
def parts_figure(path, x, y, panels: list[dict], *, xlabel: str, ylabel: str, title: str,
                 threshold_deg: float, mask, mask_label: str = "no design") -> Figure:
    """Six panels (Figs. 3, 4): theta of each joint part alone and of their weighted sum.

    Each entry of ``panels``: ``title``, ``theta_deg`` (len(x), len(y)) and ``markers`` (a list of
    :class:`Marker`).  One colour scale for all panels; the legend names each kind of marker once.
    """
    figure = canvas.new_figure(SIZES["parts"])
    axes = figure.subplots(2, 3, sharex=True, sharey=True)
    norm = _norm(*[panel["theta_deg"] for panel in panels])
    drawn = [[marker for marker in panel.get("markers", ()) if _inside(marker, x, y)] for panel in panels]
    for ax, panel, marks in zip(axes.flat, panels, drawn):
        ax.set_xlim(x[0], x[-1])
        ax.set_ylim(y[0], y[-1])
        ax.set_title(panel["title"], fontsize=10, pad=_title_pad(marks, y))
    for ax in axes[-1]:
        ax.set_xlabel(xlabel)
    for ax in axes[:, 0]:
        ax.set_ylabel(ylabel)
    bar = figure.colorbar(ScalarMappable(norm=norm, cmap=_cmap()), ax=axes, shrink=0.9, pad=0.01)
    _label_bar(bar, norm, threshold_deg)
    figure.suptitle(title, fontsize=12)
    named: dict[str, Marker] = {}
    for marks in drawn:
        for marker in marks:
            named.setdefault(marker.label, marker)
    crossed = any(_crosses(panel["theta_deg"], threshold_deg) for panel in panels)
    handles = _legend_handles(threshold_deg if crossed else None, int(mask.sum()), mask_label, None,
                              list(named.values()))
    if handles:
        figure.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=9, frameon=False)
    canvas.freeze_layout(figure)
    for ax, panel, marks in zip(axes.flat, panels, drawn):
        _heat(ax, x, y, panel["theta_deg"], norm, threshold_deg, mask)
        _mark(ax, marks, x, y, fontsize=8)
    return canvas.save_png(figure, path)


def _viewer_azimuth(theta_deg) -> float:
    """The azimuth (deg) of the grid corner with the least high ground near it, weighted by
    closeness, so that peaks stand at the back or the sides instead of hiding the valleys."""
    u, v = np.meshgrid(np.linspace(0, 1, theta_deg.shape[0]), np.linspace(0, 1, theta_deg.shape[1]), indexing="ij")
    values = np.where(np.isfinite(theta_deg), theta_deg, np.nanmax(theta_deg) if np.isfinite(theta_deg).any() else 0)
    best, azimuth = np.inf, 45.0
    for cu in (0.0, 1.0):
        for cv in (0.0, 1.0):
            weight = np.clip(1.0 - np.hypot(u - cu, v - cv) / np.sqrt(2.0) * 1.5, 0.0, None)
            score = float(np.sum(values * weight) / np.sum(weight))
            if score < best:
                best, azimuth = score, float(np.degrees(np.arctan2(2 * cv - 1, 2 * cu - 1)))
    return azimuth


@canvas.styled
def surface_figure(path, x, y, theta_deg, *, xlabel: str, ylabel: str, title: str, subtitle: str,
                   threshold_deg: float, markers=()) -> Figure:
    """The paper's "3D map": theta as a surface over the two parameters, with the threshold contour
    drawn on the floor and the markers at their heights."""
    figure = canvas.new_figure(SIZES["surface"])
    ax = figure.add_subplot(projection="3d", computed_zorder=False)  # markers drawn over the surface
    stride = (max(1, int(np.ceil(len(x) / SURFACE_MAX_SIDE))), max(1, int(np.ceil(len(y) / SURFACE_MAX_SIDE))))
    xs, ys = x[::stride[0]], y[::stride[1]]
    Z = theta_deg[::stride[0], ::stride[1]]
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    norm = _norm(theta_deg)
    ax.plot_surface(X, Y, np.ma.masked_invalid(Z), cmap=canvas.CMAP, norm=norm, rstride=1, cstride=1, linewidth=0,
                    antialiased=False, alpha=0.95, zorder=1)
    finite = np.isfinite(Z)
    crossed = _crosses(Z, threshold_deg)
    if crossed:
        ax.contour(X, Y, np.where(finite, Z, np.nanmax(Z) + 1.0), levels=[threshold_deg], zdir="z", offset=0.0,
                   colors="black", linewidths=1.2)
    for marker in markers:
        if _inside(marker, x, y) and np.isfinite(marker.theta_deg):
            style = MARKER_STYLES[marker.kind]
            # a stem from the floor keeps a marker findable when the surface hides it
            ax.plot([marker.x, marker.x], [marker.y, marker.y], [0.0, marker.theta_deg], color="black", lw=1.0,
                    zorder=9)
            ax.scatter([marker.x], [marker.y], [marker.theta_deg], marker=style["marker"], s=1.1 * style["ms"] ** 2,
                       c=style["mfc"], edgecolors="black", depthshade=False, zorder=10,
                       label=f"{marker.label}: {theta_label(marker.theta_deg)}")
    ax.set_zlim(0.0, norm.vmax)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    # a fixed rotation: mplot3d turns the z label with the view, upside down on some azimuths
    ax.zaxis.set_rotate_label(False)
    ax.set_zlabel("θ (deg)", rotation=90)
    ax.view_init(elev=28, azim=_viewer_azimuth(theta_deg))
    if crossed:
        floor = f"threshold θ = {threshold_deg:g}° contour on the floor"
    elif finite.any():
        floor = f"θ {'above' if np.nanmin(Z) >= threshold_deg else 'below'} the threshold {threshold_deg:g}° everywhere"
    else:
        floor = "every point masked"
    ax.set_title(f"{title}\n{subtitle}\n{floor}", fontsize=11)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper left", fontsize=8.5, markerscale=0.7)
    figure.colorbar(ScalarMappable(norm=norm, cmap=canvas.CMAP), ax=ax, shrink=0.6, pad=0.08,
                    label="coupling angle θ (deg)")
    return canvas.save_png(figure, path)
