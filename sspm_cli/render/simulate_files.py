"""The files of ``sspm simulate``: the free-response figure, the modal coordinates against time (CSV)
and the summary JSON.

Every file is written through :mod:`sspm_cli.render.output` (complete or absent).
"""

from __future__ import annotations

from pathlib import Path

from ..studies.simulate import response_csv
from ..labels import MODE_LABELS
from .output import write_json, write_text


def design_labels(report: dict) -> list[str]:
    """Each simulated design's name; a compared design of the same name gets `` (compare)``."""
    designs = report["designs"]
    return [d["name"] + (" (compare)" if k and d["name"] == designs[0]["name"] else "")
            for k, d in enumerate(designs)]


def write_response_figure(path: Path, report: dict, times, responses: list, mode: int) -> Path:
    """All six modal coordinates against time, one column per design (:func:`sspm_cli.render.plots.modal_response_figure`)."""
    from .plots import modal_response_figure

    title = (f"Free response from q[{report['excited_mode']}](0) = 1\n(stiffness-normalised modal coordinates, "
             f"exact matrix exponential)")
    modal_response_figure(path, times, [
        {"label": f"{name}: theta = {d['theta_deg']:.3g} deg", "q": r.q[0], "cross_talk": d["cross_talk"]}
        for name, d, r in zip(design_labels(report), report["designs"], responses)], mode, MODE_LABELS, title)
    return path


def write_simulate_files(folder: Path, report: dict, times, responses: list, mode: int) -> list[Path]:
    """Write ``simulate.png``, ``response.csv`` and last ``simulate.json`` (the report, whose ``files``
    lists them all) into ``folder``; returns their paths.  ``mode``: the excited column 0..5."""
    figure = write_response_figure(folder / "simulate.png", report, times, responses, mode)
    csv = write_text(folder / "response.csv", response_csv(times, design_labels(report), responses))
    files = [figure, csv, folder / "simulate.json"]
    report["files"] = [str(path) for path in files]
    write_json(folder / "simulate.json", report)
    return files
