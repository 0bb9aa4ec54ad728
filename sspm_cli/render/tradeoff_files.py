"""The files of ``sspm tradeoff``: ``tradeoff.csv`` (one row a point), ``tradeoff.png`` (theta* against
the limit with the threshold, the infeasible points' region and the config's own limit; a heatmap for
two specs), ``tradeoff.json`` and each point's optimised config as ``points/point-NN.yaml``; and its tables."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
from rich.table import Table

from . import canvas
from .canvas import COLORS
from .output import RunFolder, write_summary, write_text
from .text import figure_text, literal

TRADEOFF_SUMMARY = "tradeoff.json"
#: The folder of the points' optimised configs, inside the run folder.
POINTS_FOLDER = "points"


def point_name(index: int) -> str:
    """Point ``index``'s optimised config, inside the run folder."""
    return f"{POINTS_FOLDER}/point-{index:02d}.yaml"


def tradeoff_csv(report: dict) -> str:
    """One row per point: its limits, theta*, decoupled, feasible, violation, the design, what binds."""
    keys = report["specs"]
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow([*keys, "theta_deg", "objective_deg", "decoupled", "feasible", "violation", "n", "h", "alpha",
                     "beta", "binding", "failing"])
    for point in report["points"]:
        design = point["design"]["point"]
        writer.writerow([*(repr(point["limits"][key]) for key in keys), repr(point["theta_deg"]),
                         repr(point["objective_deg"]), point["decoupled"], point["feasible"], repr(point["violation"]),
                         *(repr(design[name]) for name in ("n", "h", "alpha", "beta")), " ".join(point["binding"]),
                         " ".join(point["failing"])])
    return out.getvalue()


def _front_axes(ax, report: dict) -> None:
    key = report["specs"][0]
    points = sorted(report["points"], key=lambda p: p["limits"][key])
    x = np.array([p["limits"][key] for p in points])
    theta = np.array([p["theta_deg"] if p["theta_deg"] is not None else np.nan for p in points])
    feasible = np.array([p["feasible"] for p in points])
    ax.plot(x, theta, "-", color=COLORS[0], linewidth=1.4, zorder=2)
    ax.plot(x[feasible], theta[feasible], "o", color=COLORS[0], label="optimum (every spec met)", zorder=3)
    if (~feasible).any():
        ax.plot(x[~feasible], theta[~feasible], "x", color="#c0392b", label="least violation (infeasible)", zorder=3)
        step = float(np.min(np.diff(x))) / 2 if x.size > 1 else 0.05 * abs(x[0])
        for value in x[~feasible]:
            ax.axvspan(value - step, value + step, color="#c0392b", alpha=0.12, linewidth=0)
        ax.plot([], [], "s", color="#c0392b", alpha=0.25, label="nothing feasible")
    ax.axhline(report["threshold_deg"], color="#c0392b", linestyle="--", linewidth=1.2,
               label=f"threshold {report['threshold_deg']:g} deg")
    own = report["own_limits"].get(key)
    if own is not None:
        ax.axvline(own, color=COLORS[2], linestyle=":", linewidth=1.5, label=f"the config's limit {own:g}")
    ax.set_xlabel(report["labels"][key])
    ax.set_ylabel(r"optimum $\theta^*$ (deg)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")


def _heatmap_axes(figure, ax, report: dict) -> None:
    k1, k2 = report["specs"]
    v1, v2 = report["values"][k1], report["values"][k2]
    grid = np.full((len(v2), len(v1)), np.nan)
    bad = np.zeros_like(grid, dtype=bool)
    for p in report["points"]:
        i, j = v2.index(p["limits"][k2]), v1.index(p["limits"][k1])
        grid[i, j] = p["theta_deg"] if p["theta_deg"] is not None else np.nan
        bad[i, j] = not p["feasible"]
    image = ax.imshow(np.where(bad, np.nan, grid), origin="lower", aspect="auto", cmap=canvas.CMAP)
    for i, j in zip(*np.nonzero(bad)):
        ax.text(j, i, "x", ha="center", va="center", color="#c0392b", fontsize=12)
    shown = np.where(bad, np.nan, grid)
    middle = (np.nanmin(shown) + np.nanmax(shown)) / 2 if np.isfinite(shown).any() else 0.0
    for i, j in zip(*np.nonzero(np.isfinite(shown))):
        ax.text(j, i, f"{grid[i, j]:.3g}", ha="center", va="center", fontsize=8,
                color="white" if grid[i, j] < middle else "black")
    ax.set_xticks(range(len(v1)), [f"{v:.3g}" for v in v1])
    ax.set_yticks(range(len(v2)), [f"{v:.3g}" for v in v2])
    own = report["own_limits"]
    if own.get(k1) is not None and own.get(k2) is not None:
        ax.plot(np.interp(own[k1], v1, range(len(v1))), np.interp(own[k2], v2, range(len(v2))), "*",
                color=COLORS[1], markersize=12, label="the config's limits")
        ax.legend(fontsize=8, loc="upper left")
    ax.set_xlabel(report["labels"][k1])
    ax.set_ylabel(report["labels"][k2])
    figure.colorbar(image, ax=ax, label=r"optimum $\theta^*$ (deg); x: nothing feasible")


@canvas.styled
def tradeoff_figure(path: Path, report: dict) -> Path:
    """theta* against the limit (one spec) or a heatmap over the two limits."""
    figure = canvas.new_figure((8.0, 5.0))
    ax = figure.subplots()
    if len(report["specs"]) == 1:
        _front_axes(ax, report)
    else:
        _heatmap_axes(figure, ax, report)
    ax.set_title(f"{figure_text(report['name'])}: the optimal front ({report['objective']})", fontsize=10, loc="left")
    canvas.save_png(figure, path)
    return path


def write_tradeoff_files(out: RunFolder, report: dict, yaml_texts: list[str]) -> list[dict]:
    """tradeoff.csv, tradeoff.png and tradeoff.json (last, listing every file) and each point's
    optimised config as ``points/point-NN.yaml``, all into the run folder in one commit (the previous
    run's ``points/`` replaced whole)."""
    write_text(out.file("tradeoff.csv"), tradeoff_csv(report))
    files = [{"path": str(out.final("tradeoff.csv")), "kind": "the front, one row a point (CSV)"}]
    tradeoff_figure(out.file("tradeoff.png"), report)
    files.append({"path": str(out.final("tradeoff.png")), "kind": "theta* against the limit (PNG)"})
    for k, text in enumerate(yaml_texts, 1):  # in the run's own commit: a folder never holds half a front
        write_text(out.file(point_name(k)), text)
        files.append({"path": str(out.final(point_name(k))), "kind": "a point's optimised design (YAML)"})
    files.append({"path": str(out.final(TRADEOFF_SUMMARY)), "kind": "summary (JSON)"})
    write_summary(out.file(TRADEOFF_SUMMARY), report, files)
    return files


def tradeoff_tables(report: dict) -> list[Table]:
    """The front (limit, theta*, decoupled, the design, what binds) and the files."""
    table = Table(title=f"{literal(report['name'])}: the optimal front", title_justify="left",
                  caption=report["monotonicity"] + (f"; {report['summary']}" if report.get("summary") else ""))
    for key in report["specs"]:
        table.add_column(key, justify="right")
    for name in ("theta* (deg)", "decoupled", "n", "h (m)", "alpha", "beta (rad)", "binding / failing"):
        table.add_column(name, justify="right" if name not in ("decoupled", "binding / failing") else "left")
    for p in report["points"]:
        d = p["design"]["point"]
        theta = "-" if p["theta_deg"] is None else f"{p['theta_deg']:.4g}"
        table.add_row(*(f"{p['limits'][key]:.4g}" for key in report["specs"]),
                      theta if p["feasible"] else f"{theta} (infeasible, violation {p['violation']:.3g})",
                      "yes" if p["decoupled"] else "no", *(f"{d[name]:.4g}" for name in ("n", "h", "alpha", "beta")),
                      ", ".join(p["binding"]) if p["feasible"] else "fails " + ", ".join(p["failing"]))
    tables = [table]
    if report.get("file_details"):
        files = Table(title="Files", title_justify="left")
        files.add_column("file")
        files.add_column("content")
        for entry in report["file_details"]:
            files.add_row(literal(entry["path"]), entry["kind"])
        tables.append(files)
    return tables
