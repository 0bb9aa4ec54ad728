"""Drawing of mechanisms at the neutral pose: top view and side view, several designs side by side.

Plotting only: the joint points come from :func:`sspm_cli.model.geometry.joint_points` (the caller).
Made and saved through :mod:`sspm_cli.render.canvas`.
"""

from __future__ import annotations

import matplotlib.patches
import numpy as np
from matplotlib.figure import Figure
from matplotlib.legend_handler import HandlerTuple
from matplotlib.lines import Line2D
from matplotlib.path import Path

from . import canvas

UPPER = "#1f5fa8"
LOWER = "#7a4f1d"
STRUT = "#444444"
COG = "#e41a1c"
GHOST = "#b0b0b0"


def _cog(ax, x, y, size):
    """The payload COG as the usual quartered circle."""
    ax.add_patch(matplotlib.patches.Circle((x, y), size, fc="white", ec="black", lw=1.0, zorder=6))
    ax.add_patch(matplotlib.patches.Wedge((x, y), size, 0, 90, fc="black", zorder=7))
    ax.add_patch(matplotlib.patches.Wedge((x, y), size, 180, 270, fc="black", zorder=7))


def _top(ax, design: dict, reach: float, ghost: dict | None = None):
    """Top view (x, y): joint circles, struts, joints, the COG; ``ghost`` drawn faintly behind."""
    circle = np.linspace(0, 2 * np.pi, 361)
    if ghost is not None:
        for i in range(ghost["a"].shape[0]):
            ax.plot([ghost["b"][i, 0], ghost["a"][i, 0]], [ghost["b"][i, 1], ghost["a"][i, 1]], color=GHOST,
                    lw=1.4, ls="--", zorder=2)
    a, b = design["a"], design["b"]
    ax.plot(design["r_b"] * np.cos(circle), design["r_b"] * np.sin(circle), color=LOWER, lw=1.0, ls="--")
    ax.plot(design["r_a"] * np.cos(circle), design["r_a"] * np.sin(circle), color=UPPER, lw=1.0, ls="--")
    for i in range(a.shape[0]):
        ax.plot([b[i, 0], a[i, 0]], [b[i, 1], a[i, 1]], color=STRUT, lw=2.2, solid_capstyle="round", zorder=3)
        # the strut's number at its middle, in a white disc that reads over the struts and circles
        ax.text(0.5 * (a[i, 0] + b[i, 0]), 0.5 * (a[i, 1] + b[i, 1]), str(i), fontsize=10, fontweight="bold",
                color=STRUT, ha="center", va="center", zorder=8,
                bbox={"boxstyle": "circle,pad=0.22", "fc": "white", "ec": STRUT, "lw": 0.9})
    # the upper platform: the polygon through its joints in azimuth order
    ring = a[np.argsort(np.arctan2(a[:, 1], a[:, 0])), :2]
    ax.fill(ring[:, 0], ring[:, 1], color=UPPER, alpha=0.12, zorder=1)
    ax.plot(a[:, 0], a[:, 1], "o", color=UPPER, ms=5, zorder=5)
    ax.plot(b[:, 0], b[:, 1], "s", color=LOWER, ms=5, zorder=5)
    _cog(ax, 0.0, 0.0, 0.03 * reach)
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("top view", fontsize=10, loc="left")
    ax.grid(True)


def _side(ax, design: dict, reach: float, z_range, ghost: dict | None = None):
    """Side view (x, z): joint planes, struts projected on the xz-plane, the COG at the origin;
    ``ghost`` drawn faintly behind."""
    if ghost is not None:
        for i in range(ghost["a"].shape[0]):
            ax.plot([ghost["b"][i, 0], ghost["a"][i, 0]], [ghost["b"][i, 2], ghost["a"][i, 2]], color=GHOST,
                    lw=1.4, ls="--", zorder=2)
    a, b = design["a"], design["b"]
    z_up, z_low = a[0, 2], b[0, 2]
    ax.plot([-design["r_a"], design["r_a"]], [z_up, z_up], color=UPPER, lw=3.0, solid_capstyle="butt", alpha=0.5)
    ax.plot([-design["r_b"], design["r_b"]], [z_low, z_low], color=LOWER, lw=3.0, solid_capstyle="butt", alpha=0.5)
    for i in range(a.shape[0]):
        ax.plot([b[i, 0], a[i, 0]], [b[i, 2], a[i, 2]], color=STRUT, lw=1.8, alpha=0.8, zorder=3)
    ax.plot(a[:, 0], a[:, 2], "o", color=UPPER, ms=5, zorder=5)
    ax.plot(b[:, 0], b[:, 2], "s", color=LOWER, ms=5, zorder=5)
    ax.axhline(0.0, color=COG, lw=0.8, ls=":")
    _cog(ax, 0.0, 0.0, 0.03 * reach)
    span = z_range[1] - z_range[0]
    ax.annotate("", (1.02 * reach * 0.9, z_up), (1.02 * reach * 0.9, z_low),
                arrowprops={"arrowstyle": "<->", "color": "#555555", "lw": 0.9})
    ax.text(0.85 * reach, 0.5 * (z_up + z_low), f"H = {design['H']:.4g} m", rotation=90, ha="center", va="center",
            fontsize=9, color="#555555", bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1.0})
    if abs(z_up) > 0.02 * span:
        ax.annotate("", (-0.92 * reach, 0.0), (-0.92 * reach, z_up),
                    arrowprops={"arrowstyle": "<->", "color": COG, "lw": 0.9})
    ax.text(-0.88 * reach, 0.5 * z_up, f"h = {design['h']:.4g} m", ha="left", va="center", fontsize=9, color=COG)
    ax.set_xlim(-reach, reach)
    ax.set_ylim(*z_range)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_title("side view (struts projected on the xz-plane)", fontsize=10, loc="left")
    ax.grid(True)


@canvas.styled
def mechanism_figure(path, designs: list[dict], title: str) -> Figure:
    """One row per design: its top view and its side view, all on one scale; every row after the
    first also shows the first design faintly (dashed grey) so the change can be seen.

    Each entry of ``designs``: ``label``, ``subtitle``, ``a``, ``b`` (2p, 3) joint points relative to
    the payload COG (z up), ``r_a``, ``r_b``, ``h``, ``H``.  Returns the saved figure.
    """
    reach = 1.12 * max(max(d["r_a"], d["r_b"]) for d in designs)
    z_low = min(float(np.min(d["b"][:, 2])) for d in designs)
    z_high = max(0.0, max(float(np.max(d["a"][:, 2])) for d in designs))
    pad = 0.12 * (z_high - z_low)
    z_range = (z_low - pad, z_high + pad)
    figure = canvas.new_figure((12.0, 5.4 * len(designs) + 0.6))
    rows = figure.subfigures(len(designs), 1, squeeze=False)[:, 0]
    for k, (row, design) in enumerate(zip(rows, designs)):
        ghost = designs[0] if k else None
        top, side = row.subplots(1, 2)
        _top(top, design, reach, ghost)
        _side(side, design, reach, z_range, ghost)
        row.suptitle(f"{design['label']}: {design['subtitle']}", fontsize=11, x=0.02, ha="left")
    handles = [Line2D([], [], marker="o", ls="--", color=UPPER, label="upper joints, circle $r_a$"),
               Line2D([], [], marker="s", ls="--", color=LOWER, label="lower joints, circle $r_b$"),
               Line2D([], [], color=STRUT, lw=2.2, label="struts (numbered as in docs/model.md)"),
               (Line2D([], [], marker="o", ls="none", mfc="white", mec="black", ms=9),  # the quartered disc
                Line2D([], [], marker=Path.make_compound_path(Path.wedge(0, 90), Path.wedge(180, 270)), ls="none",
                       mfc="black", mec="none", ms=9))]
    labels = [handle.get_label() for handle in handles[:-1]] + ["payload COG (origin)"]
    if len(designs) > 1:
        handles.append(Line2D([], [], color=GHOST, lw=1.4, ls="--"))
        labels.append(f"struts of the {designs[0]['label']} design")
    figure.legend(handles, labels, loc="outside lower center", ncols=len(handles), fontsize=9, frameon=False,
                  handler_map={tuple: HandlerTuple(ndivide=1)})
    figure.suptitle(title, fontsize=12)
    return canvas.save_png(figure, path)
