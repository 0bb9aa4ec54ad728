"""The files of ``sspm optimize``: the optimised config (YAML), the (n, h) and (alpha, beta) maps
(Figs. 5-7), the drawing of the start and final designs and the summary JSON.

Every file is written into the run's :class:`sspm_cli.render.output.RunFolder` (one complete run).
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

from ..config.schema import Config
from ..labels import UNITS
from ..studies.maps import MASK_DESCRIPTIONS, PARAMETERS
from .map_files import SYMBOLS
from ..studies.optimize import OptimizeResult
from .numbers import share, theta_label
from .output import RunFolder, write_summary, write_text
from .text import figure_text

YAML_NAME = "optimised.yaml"
#: Characters per line of the verdict in the mechanism drawing's title.
TITLE_WIDTH = 110
#: The legend entry of the shaded region of optimize's maps (:mod:`sspm_cli.studies.optimize.regions`).
FAILING_LABEL = "a spec fails here at the neutral pose (necessary checks, this slice)"
#: The file that lists an optimize run's files.
OPTIMIZE_SUMMARY = "optimize.json"


def optimised_config_path(out: RunFolder) -> Path:
    """Where the optimised config ends up: ``optimised.yaml`` in the run's folder, or
    ``<config stem>_optimised.yaml`` when that would be the input config itself (sspm never
    overwrites a config)."""
    return out.final(YAML_NAME)


def _mask_label(result) -> str:
    return "; ".join(MASK_DESCRIPTIONS[name] for name in result.masked_by_reason()) or "no design"


def _fixed_text(config: Config, params: dict, mapped) -> str:
    parts = [f"{SYMBOLS.get(name, name)} = {params[name]:.4g}" + (f" {UNITS[name]}" if UNITS[name] else "")
             for name in ("n", "alpha", "beta", "h", config.held) if name not in mapped]
    return f"{config.limb}, {config.struts} struts, {config.geometry.constraint}; " + ", ".join(parts)


def _map_png(path: Path, run: OptimizeResult, key: str, design: dict, title: str, markers, note: str,
             **line) -> Path:
    """One map of the run (``run.maps[key]``) through :func:`sspm_cli.render.map_plot.map_figure`."""
    from .map_plot import map_figure

    result = run.maps[key]
    x, y = result.axes
    p1, p2 = result.params
    failing = run.regions.get(key)
    map_figure(path, x, y, result.theta_deg, result.reason != 0, xlabel=PARAMETERS[p1].axis_label,
               ylabel=PARAMETERS[p2].axis_label, title=f"{figure_text(run.config.display_name)}, {title}",
               subtitle=_fixed_text(run.config, design, result.params), threshold_deg=run.settings.threshold,
               markers=markers, mask_label=_mask_label(result), note=note, failing=failing,
               failing_label=FAILING_LABEL if failing is not None else "", **line)
    return path


def _final_marker(final: dict, mapped, plane: dict):
    """The run's final design on a map of ``mapped`` drawn in the plane ``plane`` (the values of the
    other parameters); labelled with the values where it lies off that plane, since its theta is
    then not the map's value under it."""
    from .map_plot import Marker

    params = final["params"]
    off = [name for name in ("n", "h", "alpha", "beta")
           if name not in mapped and not math.isclose(params[name], plane[name], rel_tol=1e-9, abs_tol=1e-12)]
    values = [f"{SYMBOLS.get(name, name)} = {params[name]:.4g}" + (" m" if name == "h" else "") for name in off]
    if {"alpha", "beta"} & set(off):
        values[-1] += " rad"
    if not off:
        return Marker(params[mapped[0]], params[mapped[1]], final["theta_deg"], "final", "final")
    return Marker(params[mapped[0]], params[mapped[1]], final["theta_deg"],
                  f"final, projected: off this slice (its {', '.join(values)})", "projected")


def write_map_figures(out: RunFolder, run: OptimizeResult, report: dict) -> list[str]:
    """map-n-h.png (step c: the start's (n, h), both refined optima, the final design) and
    map-alpha-beta.png (step d: the start's (alpha, beta), the chosen split, the optimal line, the
    final design); the points are named as the tables name them."""
    from .map_plot import Marker

    start, settings = run.start, run.settings
    steps = {step["step"]: step for step in report["steps"]}
    alpha0, beta0 = settings.alpha_beta
    carried = steps[f"c:h-{settings.h}"]
    other_h = "free" if settings.h == "held" else "held"
    other = steps[f"c:h-{other_h}"]
    final = steps["e:final"]
    c_plane = {"n": math.nan, "h": math.nan, "alpha": alpha0, "beta": beta0}
    _map_png(
        out.file("map-n-h.png"), run, "n_h", carried["params"], "step (c): θ over (n, h) (Figs. 5, 6)",
        [Marker(start["n"], start["h"], carried["theta_at_start_deg"], "start on this map", "config"),
         Marker(other["params"]["n"], other["params"]["h"], other["theta_deg"], f"refined optimum, h {other_h}",
                "other"),
         Marker(carried["params"]["n"], carried["params"]["h"], carried["theta_deg"],
                f"refined optimum, h {settings.h}", "optimum"),
         _final_marker(final, ("n", "h"), c_plane)],
        f"acceptable (θ ≤ {settings.threshold:g}°): {share(steps['c:h-free']['acceptable_fraction'])} % of the map; "
        f"the h-{settings.h} optimum carries on to (d)")

    d = steps["d"]
    line, quantity = d["line"], d["tie_break"]["quantity"].replace("_", " ")
    d_plane = {"n": carried["params"]["n"], "h": carried["params"]["h"], "alpha": math.nan, "beta": math.nan}
    _map_png(
        out.file("map-alpha-beta.png"), run, "alpha_beta", carried["params"],
        "step (d): θ over (α, β) at the step (c) design (Fig. 7)",
        [Marker(start["alpha"], start["beta"], d["theta_at_start_deg"], "start on this map", "config"),
         Marker(d["params"]["alpha"], d["params"]["beta"], d["theta_deg"], "chosen split", "optimum"),
         _final_marker(final, ("alpha", "beta"), d_plane)],
        "θ depends on α + β only: the optimum is a line; " + (f"chosen split: its best {quantity}"
                                                               if d["tie_break"]["applied"] else
                                                               "it meets the bounds in one point, the chosen split"),
        line=((line["from"]["alpha"], line["from"]["beta"]), (line["to"]["alpha"], line["to"]["beta"])),
        line_label=f"α + β = {d['alpha_plus_beta']:.6g} rad")
    return [str(out.final("map-n-h.png")), str(out.final("map-alpha-beta.png"))]


def _drawn(drawing: dict, label: str, theta_deg: float) -> dict:
    g = drawing
    subtitle = (f"{theta_label(theta_deg)}; n = {g['r_a'] / g['r_b']:.4g}, r_a = {g['r_a']:.4g} m, "
                f"α = {g['alpha']:.4g}, β = {g['beta']:.4g} rad, L = {g['L']:.4g} m")
    return {"label": label, "subtitle": subtitle} | g


def write_mechanism_figure(out: RunFolder, run: OptimizeResult, report: dict) -> str:
    from .mechanism_plot import mechanism_figure

    path = out.file("mechanism.png")
    mechanism_figure(path, [_drawn(run.drawings["before"], "start", report["theta_start_deg"]),
                            _drawn(run.drawings["after"], "final", report["theta_final_deg"])],
                     f"{figure_text(run.config.display_name)}: the start and final designs of sspm optimize "
                     f"(neutral pose)" + ("".join(f"\n{line}" for line in textwrap.wrap(
                         figure_text(report["answer"]["verdict"]), TITLE_WIDTH)) if "answer" in report else ""))
    return str(out.final("mechanism.png"))


def write_optimize_files(out: RunFolder, run: OptimizeResult, report: dict,
                         yaml_text: str) -> list[dict]:
    """Write every file, last ``optimize.json`` (the report, listing them all); returns one
    ``{"path", "kind"}`` entry per file."""
    write_text(out.file(YAML_NAME), yaml_text)
    files = [{"path": str(out.final(YAML_NAME)), "kind": "optimised design (YAML config)"}]
    n_h, alpha_beta = write_map_figures(out, run, report)
    files.append({"path": str(n_h), "kind": "step (c) map over (n, h) (PNG)"})
    files.append({"path": str(alpha_beta), "kind": "step (d) map over (alpha, beta) (PNG)"})
    mechanism = write_mechanism_figure(out, run, report)
    files.append({"path": str(mechanism), "kind": "start and final design, top and side view (PNG)"})
    files.append({"path": str(out.final(OPTIMIZE_SUMMARY)), "kind": "summary (JSON)"})
    write_summary(out.file(OPTIMIZE_SUMMARY), report, files)
    return files

