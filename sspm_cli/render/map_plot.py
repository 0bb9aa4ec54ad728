"""Figures of coupling maps (the paper's Figs. 3-7): heatmap, per-part panels, 3-D surface.

Plotting only: every number drawn is computed in :mod:`sspm_cli.studies.maps`.  Figures are saved
at a fixed pixel size (no tight bounding box) through :func:`sspm_cli.render.output.atomic_path`.
"""

from __future__ import annotations

from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import colors, patheffects  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from .output import atomic_path  # noqa: E402

DPI = 150
#: Figure sizes in inches; at :data:`DPI` they give the pixel sizes of :func:`pixel_size`.
SIZES = {"map": (8.4, 7.0), "parts": (15.0, 9.4), "surface": (9.0, 7.4)}
CMAP = "viridis"
MASK_COLOR = "#cfcfcf"
SURFACE_MAX_SIDE = 140  # a 3-D surface of more facets than this per side draws no more detail


def pixel_size(kind: str) -> tuple[int, int]:
    """(width, height) in pixels of the figure ``kind`` ("map", "parts" or "surface")."""
    width, height = SIZES[kind]
    return round(width * DPI), round(height * DPI)


@dataclass(frozen=True)
class Marker:
    """A point to mark: where, its theta and what it is."""

    x: float
    y: float
    theta_deg: float
    label: str


def _save(figure, path) -> None:
    with atomic_path(path) as temporary:
        # zlib level 1 instead of PIL's 6: the same pixels in a somewhat larger file, written in a
        # fraction of the time (the encoder is most of a big map's file writing)
        figure.savefig(temporary, dpi=DPI, format="png", pil_kwargs={"compress_level": 1})
    plt.close(figure)


def _degrees(value: float) -> str:
    if not np.isfinite(value):
        return "masked"
    if value == 0:
        return "0°"
    if abs(value) < 1e-9:  # round-off of an exact zero (theta vanishes there): digits would mislead
        return "≈ 0°"
    return f"{value:.4g}°" if abs(value) >= 1e-3 else f"{value:.2e}°"


def _norm(*arrays) -> colors.Normalize:
    """0 to the largest theta on a square-root scale: the low, acceptable end (where the design
    choices are) gets as much colour as the rest."""
    finite = [a[np.isfinite(a)] for a in arrays]
    top = max([float(a.max()) for a in finite if a.size] + [1e-9])
    return colors.PowerNorm(gamma=0.5, vmin=0.0, vmax=top)


def _extent(x, y):
    dx = (x[-1] - x[0]) / max(len(x) - 1, 1)
    dy = (y[-1] - y[0]) / max(len(y) - 1, 1)
    return [x[0] - dx / 2, x[-1] + dx / 2, y[0] - dy / 2, y[-1] + dy / 2]


def _label_bar(bar, norm, threshold_deg) -> None:
    """Colour bar ticks that read on the square-root scale (dense near 0), the threshold among them."""
    candidates = [0, 0.5, 1, 2, 5, 10, 20, 30, 45, 60, 75, 90]
    ticks = sorted({t for t in candidates if t <= norm.vmax} | ({threshold_deg} if threshold_deg <= norm.vmax else set()))
    bar.set_ticks(ticks)
    bar.set_ticklabels([f"{t:g}" for t in ticks])
    bar.set_label("coupling angle θ (deg)")


def _heat(ax, x, y, theta, norm, threshold_deg, mask):
    """One heatmap panel: theta (len(x), len(y)) as colour, masked cells grey and hatched, and the
    threshold contour drawn white over black so it reads on any colour."""
    cmap = plt.get_cmap(CMAP).with_extremes(bad=MASK_COLOR)
    # colour each cell once, here (a lookup of the square-root scale), and hand the picture over as
    # RGBA: the same pixels as imshow of the data with ``norm`` and nearest interpolation, without
    # its masked-array pipeline (a million-point map draws in a fraction of the time)
    finite = np.isfinite(theta)
    rgba = cmap(norm(np.where(finite, theta, 0.0)).filled(0.0), bytes=True)
    rgba[~finite] = np.array(colors.to_rgba(MASK_COLOR, 1.0)) * 255
    ax.imshow(rgba.transpose(1, 0, 2), origin="lower", extent=_extent(x, y), aspect="auto", interpolation="nearest")
    image = matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap)
    X, Y = np.meshgrid(x, y, indexing="ij")
    if mask.any():
        ax.contourf(X, Y, mask.astype(float), levels=[0.5, 1.5], colors="none", hatches=["////"])
    if finite.any() and np.nanmin(theta) < threshold_deg < np.nanmax(theta):
        filled = np.where(finite, theta, np.nanmax(theta) + 1.0)  # no contour along the mask's edge
        # one contour, white on a black stroke (the legend's line), so it reads on any colour
        contour = ax.contour(X, Y, filled, levels=[threshold_deg], colors="white", linewidths=1.4)
        contour.set_path_effects([patheffects.withStroke(linewidth=3.0, foreground="black")])
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(y[0], y[-1])
    return image


def _mark(ax, marker: Marker, style: str, x_range, y_range, fontsize=9, away_from: Marker | None = None):
    """A marker with a value label placed towards the middle of the axes; with ``away_from`` (an
    already labelled marker near this one) the label goes to the other vertical side so the two
    labels do not overlap."""
    if style == "config":
        ax.plot(marker.x, marker.y, "o", ms=10, mfc="white", mec="black", mew=1.6, zorder=6, clip_on=False)
    else:  # not clipped: a marker on the edge of the map shows whole
        ax.plot(marker.x, marker.y, "*", ms=17, mfc="#e41a1c", mec="white", mew=1.2, zorder=7, clip_on=False)
    right = marker.x > (x_range[0] + x_range[1]) / 2
    top = marker.y > (y_range[0] + y_range[1]) / 2
    if away_from is not None and _close(marker, away_from, x_range, y_range):
        top = not top
    ax.annotate(f"{marker.label}\nθ = {_degrees(marker.theta_deg)}", (marker.x, marker.y),
                xytext=(-14 if right else 14, -16 if top else 16), textcoords="offset points",
                ha="right" if right else "left", va="top" if top else "bottom", fontsize=fontsize, zorder=8,
                color="black" if style == "config" else "#b10000",
                bbox={"boxstyle": "round,pad=0.3", "fc": "white", "ec": "black" if style == "config" else "#e41a1c",
                      "alpha": 0.9},
                arrowprops={"arrowstyle": "-", "color": "black", "lw": 0.8})


def _close(a: Marker, b: Marker, x_range, y_range, fraction=0.2) -> bool:
    """Whether two markers are within ``fraction`` of the axes' spans of each other (labels would collide)."""
    return (abs(a.x - b.x) < fraction * abs(x_range[1] - x_range[0])
            and abs(a.y - b.y) < fraction * abs(y_range[1] - y_range[0]))


def _inside(marker: Marker | None, x, y) -> bool:
    return (marker is not None and np.isfinite(marker.x) and np.isfinite(marker.y)
            and x[0] <= marker.x <= x[-1] and y[0] <= marker.y <= y[-1])


def _legend_handles(threshold_deg, masked: int, mask_label: str, line: str | None, config, optimum):
    handles = [Line2D([], [], color="white", lw=1.4, path_effects=[patheffects.withStroke(linewidth=3.0,
                                                                                          foreground="black")],
                      label=f"θ = {threshold_deg:g}° (acceptable: θ ≤ {threshold_deg:g}°)")]
    if config is not None:
        handles.append(Line2D([], [], marker="o", ls="none", ms=9, mfc="white", mec="black", label="the config's design"))
    if optimum is not None:
        handles.append(Line2D([], [], marker="*", ls="none", ms=14, mfc="#e41a1c", mec="white",
                              label="refined optimum" + (" (on the line)" if line else "")))
    if line:
        handles.append(Line2D([], [], color="#e41a1c", ls="--", lw=1.8, label=f"optimal line {line}"))
    if masked:
        handles.append(Patch(facecolor=MASK_COLOR, edgecolor="black", hatch="////",
                             label=f"masked: {mask_label} ({masked:,} points)"))
    return handles


def map_figure(path, x, y, theta_deg, mask, *, xlabel: str, ylabel: str, title: str, subtitle: str,
               threshold_deg: float, config: Marker | None, optimum: Marker | None, line=None,
               line_label: str = "", mask_label: str = "no design", note: str | None = None) -> None:
    """The coupling map heatmap (Figs. 5-7): theta (len(x), len(y)) in degrees.

    ``config``: the white marker (the config's own design), ``optimum``: the red one; ``line``:
    the two ends ((x0, y0), (x1, y1)) of an optimal line to draw (the alpha + beta = s* line),
    ``line_label`` what it is; ``note``: a last title line.
    """
    figure, ax = plt.subplots(figsize=SIZES["map"], layout="constrained")
    norm = _norm(theta_deg)
    image = _heat(ax, x, y, theta_deg, norm, threshold_deg, mask)
    bar = figure.colorbar(image, ax=ax, pad=0.02)
    _label_bar(bar, norm, threshold_deg)
    if norm.vmin < threshold_deg < norm.vmax:
        bar.ax.axhline(threshold_deg, color="white", lw=2.0)
        bar.ax.axhline(threshold_deg, color="black", lw=0.8)
    if line is not None:
        (x0, y0), (x1, y1) = line
        ax.plot([x0, x1], [y0, y1], "--", color="#e41a1c", lw=1.8, zorder=5)
    shown_config = config if _inside(config, x, y) else None
    shown_optimum = optimum if _inside(optimum, x, y) else None
    if shown_config is not None:
        _mark(ax, shown_config, "config", (x[0], x[-1]), (y[0], y[-1]))
    if shown_optimum is not None:
        _mark(ax, shown_optimum, "optimum", (x[0], x[-1]), (y[0], y[-1]), away_from=shown_config)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title("\n".join([title, subtitle] + ([note] if note else [])), fontsize=11)
    handles = _legend_handles(threshold_deg, int(mask.sum()), mask_label, line_label if line is not None else None,
                              shown_config, shown_optimum)
    figure.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8.5, frameon=False)
    _save(figure, path)


def parts_figure(path, x, y, panels: list[dict], *, xlabel: str, ylabel: str, title: str,
                 threshold_deg: float, mask, mask_label: str = "no design") -> None:
    """Six panels (Figs. 3, 4): theta of each joint part alone and of their weighted sum.

    Each entry of ``panels``: ``title``, ``theta_deg`` (len(x), len(y)), ``config`` (a Marker or
    None) and optionally ``optimum`` (a Marker).  One colour scale for all panels.
    """
    figure, axes = plt.subplots(2, 3, figsize=SIZES["parts"], layout="constrained", sharex=True, sharey=True)
    norm = _norm(*[panel["theta_deg"] for panel in panels])
    image = None
    for ax, panel in zip(axes.flat, panels):
        image = _heat(ax, x, y, panel["theta_deg"], norm, threshold_deg, mask)
        shown = None
        for key, style in (("config", "config"), ("optimum", "optimum")):
            marker = panel.get(key)
            if _inside(marker, x, y):
                _mark(ax, marker, style, (x[0], x[-1]), (y[0], y[-1]), fontsize=8, away_from=shown)
                shown = marker
        ax.set_title(panel["title"], fontsize=10)
    for ax in axes[-1]:
        ax.set_xlabel(xlabel)
    for ax in axes[:, 0]:
        ax.set_ylabel(ylabel)
    bar = figure.colorbar(image, ax=axes, shrink=0.9, pad=0.01)
    _label_bar(bar, norm, threshold_deg)
    figure.suptitle(title, fontsize=12)
    drawn = [marker if _inside(marker, x, y) else None for marker in (panels[0].get("config"), panels[-1].get("optimum"))]
    handles = _legend_handles(threshold_deg, int(mask.sum()), mask_label, None, *drawn)
    figure.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=9, frameon=False)
    _save(figure, path)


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


def surface_figure(path, x, y, theta_deg, *, xlabel: str, ylabel: str, title: str, threshold_deg: float,
                   config: Marker | None, optimum: Marker | None) -> None:
    """The paper's "3D map": theta as a surface over the two parameters, with the threshold contour
    drawn on the floor and the two markers at their heights."""
    figure = plt.figure(figsize=SIZES["surface"], layout="constrained")
    ax = figure.add_subplot(projection="3d", computed_zorder=False)  # markers drawn over the surface
    stride = (max(1, int(np.ceil(len(x) / SURFACE_MAX_SIDE))), max(1, int(np.ceil(len(y) / SURFACE_MAX_SIDE))))
    xs, ys = x[::stride[0]], y[::stride[1]]
    Z = theta_deg[::stride[0], ::stride[1]]
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    norm = _norm(theta_deg)
    ax.plot_surface(X, Y, np.ma.masked_invalid(Z), cmap=CMAP, norm=norm, rstride=1, cstride=1, linewidth=0,
                    antialiased=False, alpha=0.95, zorder=1)
    finite = np.isfinite(Z)
    if finite.any() and np.nanmin(Z) < threshold_deg < np.nanmax(Z):
        ax.contour(X, Y, np.where(finite, Z, np.nanmax(Z) + 1.0), levels=[threshold_deg], zdir="z", offset=0.0,
                   colors="black", linewidths=1.2)
    for marker, face, shape in ((config, "white", "o"), (optimum, "#e41a1c", "*")):
        if _inside(marker, x, y) and np.isfinite(marker.theta_deg):
            # a stem from the floor keeps a marker findable when the surface hides it
            ax.plot([marker.x, marker.x], [marker.y, marker.y], [0.0, marker.theta_deg], color="black", lw=1.0,
                    zorder=9)
            ax.scatter([marker.x], [marker.y], [marker.theta_deg], marker=shape, s=140 if shape == "*" else 70,
                       c=face, edgecolors="black", depthshade=False, zorder=10,
                       label=f"{marker.label}: θ = {_degrees(marker.theta_deg)}")
    ax.set_zlim(0.0, norm.vmax)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_zlabel("θ (deg)")
    ax.view_init(elev=28, azim=_viewer_azimuth(theta_deg))
    ax.set_title(f"{title}\nthreshold θ = {threshold_deg:g}° contour on the floor", fontsize=11)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper left", fontsize=8.5)
    figure.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=CMAP), ax=ax, shrink=0.6, pad=0.08,
                    label="coupling angle θ (deg)")
    _save(figure, path)
