"""Report-quality figures (PNG) of ``sspm tolerance`` and ``sspm simulate``.  Plotting only: every
number shown is computed elsewhere.

Each function takes plain arrays and labels, makes and saves its figure through
:mod:`sspm_cli.render.canvas` and returns it.
"""

from __future__ import annotations

import matplotlib.lines
import numpy as np
from matplotlib.figure import Figure

from . import canvas
from .canvas import COLORS
from .numbers import percent


# ---------------------------------------------------------------------------------------------
# sspm tolerance

#: How many samples the per-sample panel shows at most (a cloud of a million dots says no more).
TOLERANCE_SCATTER_MAX = 2000


def _tolerance_axes(axes, threshold_deg: float, threshold_style: dict, upper: float, shown: int, samples: int):
    """The threshold line, limits, labels and titles of the tolerance figure's three panels."""
    ax_samples, ax_histogram, ax_cdf = axes
    ax_samples.axhline(threshold_deg, **threshold_style)
    ax_samples.set_xlim(0, shown + 1)
    ax_samples.set_ylim(0, upper)
    ax_samples.set_xlabel("sample" + (f" (the first {shown:,} of {samples:,})" if shown < samples else ""))
    ax_samples.set_ylabel(r"coupling angle $\theta$ (deg)")
    ax_samples.set_title(r"(a) $\theta$ per sample", loc="left")

    ax_histogram.axvline(threshold_deg, **threshold_style)
    ax_histogram.set_xlim(0, upper)
    ax_histogram.set_xlabel(r"$\theta$ (deg)")
    ax_histogram.set_ylabel("fraction of evaluated samples per bin")
    ax_histogram.set_title("(b) histogram", loc="left")

    ax_cdf.axvline(threshold_deg, **threshold_style)
    ax_cdf.set_xlim(0, upper)
    ax_cdf.set_ylim(0, 1.02)
    ax_cdf.set_xlabel(r"$\theta$ (deg)")
    ax_cdf.set_ylabel(r"fraction of samples with $\theta$ at or below")
    ax_cdf.set_title("(c) empirical CDF", loc="left")

    for axis in (ax_samples, ax_histogram, ax_cdf):
        axis.grid(True)


@canvas.styled
def tolerance_figure(path, series: list[dict], threshold_deg: float, title: str) -> Figure:
    """The spirit of the paper's Fig. 9: theta per sample with the threshold, its histogram and its
    empirical CDF, one colour per design.

    Each entry of ``series``: ``label``, ``theta_deg`` (every sample, NaN where not evaluated),
    ``fraction_below``, ``ci`` (low, high) and ``not_buildable`` (a count).
    """
    figure = canvas.new_figure((14.5, 4.6), layout=None)
    ax_samples, ax_histogram, ax_cdf = figure.subplots(1, 3, gridspec_kw={"width_ratios": [1.35, 1, 1]})
    evaluated = [s["theta_deg"][np.isfinite(s["theta_deg"])] for s in series]
    top = max([float(t.max()) for t in evaluated if t.size] + [threshold_deg])
    upper = min(90.0, 1.08 * top)
    samples = max(s["theta_deg"].size for s in series)
    shown = min(samples, TOLERANCE_SCATTER_MAX)
    edges = np.linspace(0.0, upper, 61)
    threshold_style = {"color": "#c0392b", "linestyle": "--", "linewidth": 1.3}

    handles = []
    for k, (entry, theta) in enumerate(zip(series, evaluated)):
        color = COLORS[k % len(COLORS)]
        first = entry["theta_deg"][:shown]
        ax_samples.plot(np.arange(first.size) + 1, first, "o", markersize=2.6 if shown > 300 else 3.6,
                        color=color, alpha=0.55, markeredgewidth=0)
        if theta.size:
            share = np.full(theta.size, 1.0 / theta.size)
            ax_histogram.hist(theta, bins=edges, weights=share, histtype="stepfilled", alpha=0.22, color=color)
            ax_histogram.hist(theta, bins=edges, weights=share, histtype="step", linewidth=1.4, color=color)
            ordered = np.sort(theta)
            # a step through at most ~4000 order statistics draws the same curve as all of them
            picks = np.unique(np.linspace(0, ordered.size - 1, min(ordered.size, 4000)).astype(int))
            ax_cdf.step(ordered[picks], (picks + 1) / ordered.size, where="post", color=color, linewidth=1.6)
            ax_cdf.plot([threshold_deg], [entry["fraction_below"]], "o", color=color, markersize=5, zorder=5)
        label = (f"{entry['label']}: {percent(entry['fraction_below'])} at or below {threshold_deg:g} deg "
                 f"(95 % CI {percent(entry['ci'][0])} to {percent(entry['ci'][1])})")
        if entry["not_buildable"]:
            label += f", {entry['not_buildable']:,} samples not buildable (excluded)"
        handles.append(matplotlib.lines.Line2D([], [], color=color, marker="o", linewidth=1.6, label=label))
    handles.append(matplotlib.lines.Line2D([], [], **threshold_style, label=f"threshold {threshold_deg:g} deg"))

    _tolerance_axes((ax_samples, ax_histogram, ax_cdf), threshold_deg, threshold_style, upper, shown, samples)
    figure.suptitle(title, fontsize=11, x=0.01, ha="left")
    figure.tight_layout(rect=(0, 0.09 + 0.035 * (len(handles) - 2), 1, 1))
    figure.legend(handles=handles, loc="lower left", bbox_to_anchor=(0.01, 0.0), fontsize=9, frameon=False,
                  ncol=1)
    return canvas.save_png(figure, path, tight=True)


# ---------------------------------------------------------------------------------------------
# sspm simulate

#: Characters of an 11-point heading per inch of figure width (DejaVu Sans: about 6 points a character).
TITLE_CHARS_PER_INCH = 11.5
#: The height of one line of an 11-point heading, in inches.
HEADING_LINE_INCHES = 0.2


def wrap_lines(text: str, width: int) -> str:
    """``text`` with each of its lines wrapped at spaces to at most ``width`` characters (a word longer
    than that stays whole)."""
    import textwrap

    return "\n".join(textwrap.fill(line, width, break_long_words=False, break_on_hyphens=False) or line
                     for line in text.split("\n"))

@canvas.styled
def modal_response_figure(path, times, responses: list[dict], excited: int, mode_labels, title: str) -> Figure:
    """The modal coordinates against time, one column per design, one row per mode that moves.

    Each entry of ``responses``: ``label`` (the column heading), ``q`` (T, 6) the modal coordinates
    divided by the excited one's initial value (dimensionless), ``cross_talk``.  Every row shares its
    vertical scale across the columns, so a design with less cross-talk shows visibly smaller curves;
    the coordinates that stay exactly zero in every design (other symmetry blocks) get no panel, and
    the title names them.
    """
    peaks = np.array([[float(np.abs(r["q"][:, row]).max()) for r in responses] for row in range(len(mode_labels))])
    shown = [row for row in range(len(mode_labels)) if peaks[row].max() > 0]
    still = [mode_labels[row] for row in range(len(mode_labels)) if row not in shown]
    rows, columns = len(shown), len(responses)
    note = (f"\n$q$ {', '.join(still)}: exactly 0 in every design (other symmetry blocks, not coupled to the "
            f"excited mode); $q_0$ = the excited coordinate's initial value" if still else "")
    # the heading wrapped to the figure's width: a line longer than the panels would widen the
    # (tightly cropped) picture and leave blank space beside them; the figure grows by its lines
    width = 6.4 * columns + 1.0
    heading = wrap_lines(title + note, round(TITLE_CHARS_PER_INCH * width))
    lines = heading.count("\n") + 1
    figure = canvas.new_figure((width, 0.8 + HEADING_LINE_INCHES * lines + 1.75 * rows), layout=None)
    axes = figure.subplots(rows, columns, sharex=True, squeeze=False)
    for place, row in enumerate(shown):
        limit = 1.12 * peaks[row].max()
        for column, response in enumerate(responses):
            axis = axes[place, column]
            axis.plot(times, response["q"][:, row], color=COLORS[0] if row == excited else COLORS[1],
                      linewidth=1.1 if row == excited else 0.9)
            axis.set_ylim(-limit, limit)
            axis.ticklabel_format(axis="y", style="sci", scilimits=(-2, 3))
            axis.yaxis.get_offset_text().set_fontsize(8)
            axis.set_title(f"peak {peaks[row, column]:.3g}", loc="right", fontsize=8, pad=2)
            axis.tick_params(labelsize=8)
            axis.grid(True)
            if column == 0:
                excited_note = " (excited)" if row == excited else ""
                axis.set_ylabel(f"$q$ {mode_labels[row]}{excited_note}\n/ $q_0$ (1)", fontsize=9)
            if place == 0:
                axis.set_title(f"{response['label']}\ncross-talk {response['cross_talk']:.3g}", fontsize=10,
                               pad=8)
    for column in range(columns):
        axes[-1, column].set_xlabel("time (s)")
    figure.suptitle(heading, fontsize=11, x=0.01, y=0.995, ha="left", va="top")
    figure.tight_layout()  # (below the heading: tight_layout leaves a figure's suptitle room)
    return canvas.save_png(figure, path, tight=True)
