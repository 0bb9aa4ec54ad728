"""The files of ``sspm simulate``: the free-response figure, the modal coordinates against time (CSV)
and the summary JSON.

Every file is written into the run's :class:`sspm_cli.render.output.RunFolder` (one complete run).
"""

from __future__ import annotations

from pathlib import Path

from ..studies.simulate import response_csv
from ..labels import MODE_LABELS
from .output import RunFolder, write_json, write_text
from .text import figure_text


def design_labels(report: dict) -> list[str]:
    """Each simulated design's name; a compared design of the same name gets `` (compare)``."""
    designs = report["designs"]
    return [d["name"] + (" (compare)" if k and d["name"] == designs[0]["name"] else "")
            for k, d in enumerate(designs)]


def write_response_figure(path: Path, report: dict, times, responses: list, mode: int) -> Path:
    """All six modal coordinates against time, one column per design (:func:`sspm_cli.render.plots.modal_response_figure`)."""
    from .plots import modal_response_figure

    title = (f"Free response from q[{report['excited_mode']}](0) = 1\n(stiffness-normalised modal coordinates, "
             f"exact solution from the state matrix's eigendecomposition)")
    modal_response_figure(path, times, [
        {"label": f"{figure_text(name)}: theta = {d['theta_deg']:.3g} deg", "q": r.q[0], "cross_talk": d["cross_talk"]}
        for name, d, r in zip(design_labels(report), report["designs"], responses)], mode, MODE_LABELS, title)
    return path


#: The file that lists a simulate run's files.
SIMULATE_SUMMARY = "simulate.json"


def write_simulate_files(out: RunFolder, report: dict, times, responses: list, mode: int) -> list[Path]:
    """Write ``simulate.png``, ``response.csv`` and last ``simulate.json`` (the report, whose ``files``
    lists them all) into ``out``; returns where they end up.  ``mode``: the excited column 0..5."""
    write_response_figure(out.file("simulate.png"), report, times, responses, mode)
    write_text(out.file("response.csv"), response_csv(times, design_labels(report), responses))
    files = [out.final(name) for name in ("simulate.png", "response.csv", SIMULATE_SUMMARY)]
    report["files"] = [str(path) for path in files]
    write_json(out.file(SIMULATE_SUMMARY), report)
    return files
