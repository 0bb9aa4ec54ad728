"""Honest maps: an optimum on the edge of its range is flagged (JSON, table, figure), default ranges
hold the config's own design, and a legend lists only what is drawn."""

from __future__ import annotations

import io

import numpy as np
import pytest
from rich.console import Console

from sspm_cli.config.load import load_config
from sspm_cli.render import map_files, map_plot
from sspm_cli.render.fit import print_tables
from sspm_cli.render.tables import map_tables
from sspm_cli.reports.map import map_report
from sspm_cli.studies.map_space import PARAMETERS, config_point, default_range
from sspm_cli.studies.maps import coupling_map


def report_of(config, params, ranges=None, resolution=(41, 41)):
    result = coupling_map(config, params, ranges or {}, resolution)
    return result, map_report(result, 10.0)


def table_text(report) -> str:
    report = dict(report, file_details=[])
    buffer = io.StringIO()
    print_tables(Console(file=buffer, width=200, color_system=None), map_tables(report))
    return buffer.getvalue()


def test_an_optimum_on_the_edge_is_flagged_and_widening_the_range_moves_it():
    config = load_config("case_a", [])  # the Table alpha, beta: the (n, h) optimum runs into the top of h
    result, report = report_of(config, ["n", "h"])
    best = report["best"]
    assert best["at_edge"] == ["h"]
    assert best["h"] == pytest.approx(result.ranges[1][1], abs=1e-6 * np.ptp(result.ranges[1]))
    assert "ON THE EDGE of the h range" in table_text(report)
    config_marker, optimum_marker = map_files._markers(report, result)
    assert "edge of h" in optimum_marker.label and "edge of the h range" in map_files.edge_note(report)
    # not a minimum: with room beyond the old edge theta goes lower, and the new optimum lies past it
    low, high = result.ranges[1]
    _, wider = report_of(config, ["n", "h"], {"h": (low, 3.0)})
    assert wider["best"]["theta_deg"] < best["theta_deg"]
    assert wider["best"]["h"] > high


def test_an_interior_optimum_is_not_flagged():
    # alpha = beta = 0, h held at Case A's: in 1-D over n in [0.2, 1.2] theta vanishes at n = 0.973 (README)
    config = load_config("case_a", ["geometry.alpha=0", "geometry.beta=0"])
    result, report = report_of(config, ["n", "h"], {"n": (0.2, 1.2), "h": (-0.8, 0.8)})
    assert report["best"]["at_edge"] == []
    assert "EDGE" not in table_text(report) and map_files.edge_note(report) is None


def test_an_alpha_beta_line_inside_the_box_is_not_flagged_and_one_past_it_is():
    config = load_config("case_b", [])
    _, report = report_of(config, ["alpha", "beta"], resolution=(21, 21))
    assert report["best"]["at_edge"] == []  # s* = 0.2101 inside [0, 1]
    _, narrow = report_of(config, ["alpha", "beta"], {"alpha": (0, 0.08), "beta": (0, 0.08)}, (21, 21))
    assert narrow["best"]["alpha_plus_beta"] == pytest.approx(0.16, abs=1e-6)
    assert narrow["best"]["at_edge"] == ["alpha_plus_beta"]


@pytest.mark.parametrize("name, overrides", [
    ("case_a", []), ("case_b", []), ("simona", []),
    ("case_a", ["geometry.n=1.3"]), ("case_a", ["geometry.alpha=0.9"]), ("case_a", ["geometry.h=-2.5"]),
    ("case_a", ["geometry.n=0.1"]),
])
def test_default_ranges_hold_the_configs_value(name, overrides):
    config = load_config(name, overrides)
    point = config_point(config)
    held = "H" if config.geometry.constraint == "fixed_H" else "L"
    for parameter in PARAMETERS:
        if parameter in ("H", "L") and parameter != held:
            continue
        low, high = default_range(config, parameter)
        assert low < point[parameter] < high, (parameter, low, point[parameter], high)
        if parameter in ("alpha", "beta"):
            assert 0 <= low and high < np.pi / config.p


def test_case_b_config_point_is_on_its_default_n_h_map():
    config = load_config("case_b", [])
    _, report = report_of(config, ["n", "h"], resolution=(11, 11))
    assert report["config_point"]["inside_map"]
    assert report["ranges"]["h"][0] < config.geometry.h  # -1.772, outside the old +-|H|/2 = 1.33
    assert report["ranges"]["n"] == [0.2, 1.0]  # unchanged where the config's value was inside


def legend_texts(figure):
    return [text.get_text() for legend in figure.legends for text in legend.get_texts()]


def test_a_legend_lists_only_the_markers_drawn(tmp_path):
    x, y = np.linspace(0, 1, 5), np.linspace(0, 1, 4)
    theta = np.ones((5, 4))
    outside = map_plot.Marker(2.0, 0.5, 1.0, "config")
    inside = map_plot.Marker(0.5, 0.5, 0.5, "refined optimum", "optimum")
    heat = map_plot.map_figure(tmp_path / "a.png", x, y, theta, theta == 0, xlabel="x", ylabel="y", title="t",
                               subtitle="s", threshold_deg=10, markers=[outside, inside])
    panels = [{"title": "p", "theta_deg": theta, "markers": [outside, inside]} for _ in range(6)]
    parts = map_plot.parts_figure(tmp_path / "b.png", x, y, panels, xlabel="x", ylabel="y", title="t",
                                  threshold_deg=10, mask=theta == 0)
    # theta = 1 everywhere: no threshold contour either, so the optimum is all the legend lists
    assert legend_texts(heat) == legend_texts(parts) == ["refined optimum"]


class _Slope:
    """A stand-in objective: theta = sum of u (its minimum at the corner u = 0), calls counted."""

    def __init__(self):
        self.calls = 0

    def theta(self, u):
        self.calls += 1
        return np.sum(np.atleast_2d(u), axis=-1)


def test_the_zoom_search_shrinks_onto_a_corner_instead_of_sliding_along_the_edge():
    """At the box's edge the window's points are clipped onto it; the window shrinks by its best point's
    own displacement (once 400 steps along the edge, now one per factor 2.5 of the width)."""
    from sspm_cli.studies.maps import ZOOM_KEEP_CELLS, ZOOM_POINTS, ZOOM_TOL, _zoom_search

    objective = _Slope()
    x, fx = _zoom_search(objective, np.array([0.3, 0.05]), 0.1)
    assert np.all(x == 0.0) and fx == 0.0
    shrink = ZOOM_KEEP_CELLS / ((ZOOM_POINTS - 1) / 2)
    steps = np.log(ZOOM_TOL / 0.1) / np.log(shrink)
    assert objective.calls <= steps + 5, objective.calls
