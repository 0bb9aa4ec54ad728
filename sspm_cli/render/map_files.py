"""The files of ``sspm map``: the grid as data (CSV and/or NPZ), the figures and the summary JSON.

Every file is written into the run's :class:`sspm_cli.render.output.RunFolder` (one complete run).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from ..reports.map import neutral_label
from ..studies.map_singular import singular_cells
from ..studies.map_space import MASK_DESCRIPTIONS, MASK_REASONS, PARAMETERS, POSE_PARAMETERS, config_point
from ..studies.maps import MapResult
from ..labels import PART_NAMES, PARTS
from .output import RunFolder, atomic_path, write_summary, write_text
from .text import figure_text

#: Grids up to this many points are also written as CSV (one row per point); NPZ is always written.
CSV_MAX_POINTS = 250_000


def _status_names(reason: np.ndarray) -> np.ndarray:
    return np.array(("ok",) + MASK_REASONS, dtype=object)[reason]


def grid_csv_text(result: MapResult) -> str:
    """One row per grid point: the parameters, theta (deg, ``nan`` where masked), each part's theta
    (with ``--parts``) and the point's status (``ok`` or the mask reason)."""
    axes = np.meshgrid(*result.axes, indexing="ij")
    columns = [a.ravel() for a in axes] + [result.theta_deg.ravel()]
    header = list(result.params) + ["theta_deg"]
    if result.theta_parts_deg is not None:
        columns += [result.theta_parts_deg[..., k].ravel() for k in range(len(PARTS))]
        header += [f"theta_{part}_deg" for part in PARTS]
    numbers = np.column_stack(columns)
    buffer = io.StringIO()
    np.savetxt(buffer, numbers, fmt="%.17g", delimiter=",")
    rows = buffer.getvalue().splitlines()
    status = _status_names(result.reason.ravel())
    return ",".join(header + ["status"]) + "\n" + "".join(f"{row},{s}\n" for row, s in zip(rows, status))


def write_grid_npz(path: Path, result: MapResult) -> Path:
    """The grid as NumPy arrays: one axis per parameter (by name), ``theta_deg`` (N1, N2; NaN where
    masked), ``mask_code`` (0 valid, k: ``mask_reasons[k - 1]``), with ``--parts`` ``theta_parts_deg``
    (N1, N2, 5) in the order of ``parts``."""
    arrays = {name: axis for name, axis in zip(result.params, result.axes)}
    arrays |= {"params": np.array(result.params), "theta_deg": result.theta_deg, "mask_code": result.reason,
               "mask_reasons": np.array(MASK_REASONS)}
    if result.theta_parts_deg is not None:
        arrays |= {"theta_parts_deg": result.theta_parts_deg, "parts": np.array(PARTS)}
    with atomic_path(path) as temporary, open(temporary, "wb") as handle:
        np.savez(handle, **arrays)
    return path


SYMBOLS = {"alpha": "α", "beta": "β"}


def _subtitle(result: MapResult) -> str:
    config = result.config
    point = config_point(config)
    held = config.held
    fixed = [f"{SYMBOLS.get(name, name)} = {point[name]:.4g}" + (f" {PARAMETERS[name].plain_unit}" if PARAMETERS[name].unit else "")
             for name in ("n", "alpha", "beta", "h", held) if name not in result.params]
    return f"{config.limb}, {config.struts} struts, {config.geometry.constraint}; " + ", ".join(fixed)


def _markers(report: dict, result: MapResult):
    """The config's design and the refined optimum (over poses: the largest theta) as markers
    (:class:`~sspm_cli.render.map_plot.Marker`; None for a map without either)."""
    from .map_plot import Marker

    p1, p2 = result.params
    point = report["config_point"]
    config = Marker(point[p1], point[p2], report["theta_at_config_deg"], neutral_label(result.params), "config")
    largest = report.get("largest")
    if largest is not None:
        return config, Marker(largest[p1], largest[p2], largest["theta_deg"], "largest θ", "largest")
    best = report["best"]
    if best is None:
        return config, None
    label = "refined optimum"
    edges = best.get("at_edge", [])
    if edges:
        label += f" (at the edge of {' and '.join(SYMBOLS.get(name, name) for name in edges)})"
    return config, Marker(best[p1], best[p2], best["theta_deg"], label, "optimum")


def edge_note(report: dict) -> str | None:
    """The figure's title line for an optimum on the edge of the map (None when it is inside)."""
    edges = (report["best"] or {}).get("at_edge") or []
    if not edges:
        return None
    if edges == ["alpha_plus_beta"]:
        return "the optimal line lies where the α, β ranges end: widen them to look beyond"
    names = " and ".join(SYMBOLS.get(name, name) for name in edges)
    return f"the refined optimum lies on the edge of the {names} range: the best inside the map, not a minimum"


def _drawn_mask(result: MapResult, report: dict):
    """What a map's figures draw as masked: the masked grid points, and the cells that the singular line
    alpha + beta = pi/p crosses (:func:`~sspm_cli.studies.map_singular.singular_cells`, whose own grid
    points are real, nearly singular designs: a bright ridge otherwise).  Returns the mask, theta with
    NaN there, and the legend's words for it."""
    mask, theta = result.reason != 0, result.theta_deg
    words = [MASK_DESCRIPTIONS[name] for name in report["masked_by_reason"]]
    singular = singular_cells(result)
    if singular is not None:
        mask, theta = mask | singular, np.where(singular, np.nan, theta)
        words.append(f"K singular on α + β = π/{result.config.struts // 2} (the cells it crosses)")
    return mask, theta, "; ".join(words) or "no design"


#: The file that lists a map's files.
MAP_SUMMARY = "map.json"


def _optimum_line_and_note(report: dict, p1: str, p2: str):
    """The optimal alpha + beta line of the map's figure (its two ends as (p1, p2) points, or None) with its
    label, and the figure's note (None when nothing needs saying)."""
    line, line_label = None, ""
    if report["alpha_plus_beta_line"]:
        ends = report["alpha_plus_beta_line"]
        line = tuple((end[p1], end[p2]) for end in (ends["from"], ends["to"]))
        line_label = f"α + β = {ends['alpha_plus_beta']:.6g} rad"
    notes = [text for text, applies in (
        ("θ depends on α + β only (constant along α + β = const): the optimum is a line", report["optimum_is_line"]),
        ("Ixx = Iyy: θ = 0 along whole curves (the valleys); the red point is one of many", report["zero_curves"]),
        (edge_note(report), edge_note(report) is not None))
        if applies]
    return line, line_label, "\n".join(notes) or None


def write_map_files(out: RunFolder, result: MapResult, report: dict, parts: bool, surface: bool) -> list[dict]:
    """Write the figures and data files of a 2-parameter map into ``out`` and last ``map.json`` (the
    report, listing them all); returns one ``{"path", "kind", ...}`` entry per file (figures carry
    ``width``, ``height`` in pixels)."""
    from . import map_plot as plots_map

    p1, p2 = result.params
    x, y = result.axes
    labels = {"xlabel": PARAMETERS[p1].axis_label, "ylabel": PARAMETERS[p2].axis_label}
    title = (f"{figure_text(result.config.display_name)}: damping coupling angle θ (eq. 17) over "
             f"({SYMBOLS.get(p1, p1)}, {SYMBOLS.get(p2, p2)})")
    mask, theta, mask_label = _drawn_mask(result, report)
    config_marker, optimum_marker = _markers(report, result)
    files = []

    def figure(kind: str, name: str):
        width, height = plots_map.pixel_size(kind)
        files.append({"path": str(out.final(name)), "kind": f"{kind} figure (PNG)", "width": width, "height": height})
        return out.file(name)

    line, line_label, note = _optimum_line_and_note(report, p1, p2)
    markers = [marker for marker in (config_marker, optimum_marker) if marker is not None]
    subtitle = _subtitle(result)
    plots_map.map_figure(figure("map", "map.png"), x, y, theta, mask, title=title, subtitle=subtitle,
                         threshold_deg=report["threshold_deg"], markers=markers, line=line, line_label=line_label,
                         mask_label=mask_label, note=note, span=bool(set(result.params) & set(POSE_PARAMETERS)),
                         **labels)
    if parts and result.theta_parts_deg is not None:
        weights = ", ".join(f"{w:g}" for w in result.config.effective_weights())
        panels = []
        for k, part in enumerate(PARTS):
            value = report["theta_parts_at_config_deg"][part]
            panels.append({"title": f"$C_{{{part}}}$ alone: {PART_NAMES[part]}",
                           "theta_deg": np.where(mask, np.nan, result.theta_parts_deg[..., k]),
                           "markers": [plots_map.Marker(config_marker.x, config_marker.y, value, "config")]})
        panels.append({"title": f"weighted sum $B_t$ (w = {weights})", "theta_deg": theta,
                       "markers": markers})
        plots_map.parts_figure(figure("parts", "map-parts.png"), x, y, panels, threshold_deg=report["threshold_deg"],
                               mask=mask, mask_label=mask_label, title=f"{figure_text(result.config.display_name)}: θ of each passive-joint part alone "
                                                f"and of their sum (Figs. 3, 4)\n{subtitle}", **labels)
    if surface:
        plots_map.surface_figure(figure("surface", "map-surface.png"), x, y, theta, title=title,
                                 subtitle=subtitle, threshold_deg=report["threshold_deg"], markers=markers, **labels)
    if result.points <= CSV_MAX_POINTS:
        write_text(out.file("map-grid.csv"), grid_csv_text(result))
        files.append({"path": str(out.final("map-grid.csv")), "kind": "grid data (CSV)"})
    write_grid_npz(out.file("map-grid.npz"), result)
    files.append({"path": str(out.final("map-grid.npz")), "kind": "grid data (NPZ)"})
    files.append({"path": str(out.final(MAP_SUMMARY)), "kind": "summary (JSON)"})
    write_summary(out.file(MAP_SUMMARY), report, files)
    return files
