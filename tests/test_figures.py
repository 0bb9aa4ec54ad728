"""What the figures say, read from the matplotlib Figure objects the commands save (no pixels): titles,
legends, the labels beside marked points, axis labels; one vocabulary with the tables and the JSON.
One test reads pixels: the shared layout step draws what matplotlib's own would."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sspm_cli.render import canvas, plots
from sspm_cli.render.numbers import theta_label
from sspm_cli.render.optimize_files import FAILING_LABEL


@pytest.fixture
def figures(monkeypatch):
    """Every figure saved during the test, by file name (the last one saved under that name)."""
    saved = {}
    original = canvas.save_png

    def record(figure, path, tight=False):
        saved[Path(path).name] = figure
        return original(figure, path, tight)

    monkeypatch.setattr(canvas, "save_png", record)
    return saved


def named(figures, name):
    assert name in figures, sorted(figures)
    return figures[name]


def legend_texts(figure):
    return [text.get_text() for legend in figure.legends + [ax.get_legend() for ax in figure.axes if ax.get_legend()]
            for text in legend.get_texts()]


def point_labels(figure):
    """The text boxes beside marked points: {name: the theta line}."""
    labels = {}
    for ax in figure.axes:
        for text in ax.texts:
            if text.get_text().count("\n") == 1 and "θ" in text.get_text():
                name, value = text.get_text().split("\n")
                labels[name] = value
    return labels


def titles(figure):
    return [ax.get_title() for ax in figure.axes if ax.get_title()]


def test_map_figures_name_their_points_as_the_table_does_and_read_round_off_as_zero(sspm, figures, tmp_path):
    table = sspm("map", "--params", "n,h", "--set", "geometry.alpha=0", "--set", "geometry.beta=0",
                 "--resolution", "31", "--parts", "--surface", "--out", tmp_path / "m").stdout
    report = json.loads((tmp_path / "m" / "map.json").read_text())
    best = report["best"]
    assert best["at_edge"] == ["n"]  # Case A at alpha = beta = 0: theta -> 0 at n = 1, the top of the range
    optimum = "refined optimum (at the edge of n)"
    heat = named(figures, "map.png")
    labels = point_labels(heat)
    assert labels == {"config": theta_label(report["theta_at_config_deg"]), optimum: theta_label(best["theta_deg"])}
    assert abs(best["theta_deg"]) < 1e-9 and labels[optimum] == "θ ≈ 0°"  # round-off of an exact zero
    assert legend_texts(heat)[1:] == ["config", optimum]
    assert legend_texts(heat)[0].startswith("θ = 10°")  # the threshold contour, drawn: theta crosses 10 deg
    # the table calls the two points the same
    assert "the config (white)" in table and "refined optimum (red)" in table

    parts = named(figures, "map-parts.png")
    assert set(legend_texts(parts)[1:]) == {"config", optimum}
    assert "α = 0 rad, β = 0 rad" in parts._suptitle.get_text()  # the values held fixed, as on the map

    surface = named(figures, "map-surface.png")
    ax = surface.axes[0]
    assert ax.zaxis.label.get_text() == "θ (deg)" and ax.zaxis.label.get_rotation() == 90  # never mirrored
    assert "α = 0 rad, β = 0 rad" in ax.get_title()
    assert legend_texts(surface) == [f"config: {theta_label(report['theta_at_config_deg'])}", f"{optimum}: θ ≈ 0°"]


def test_the_surface_z_label_reads_upwards_from_every_side(figures, tmp_path):
    from sspm_cli.render.map_plot import surface_figure

    x, y = np.linspace(0, 1, 9), np.linspace(0, 2, 7)
    X, Y = np.meshgrid(x, y, indexing="ij")
    views = set()
    for corner, theta in enumerate([X + Y, 3 - X - Y, X - Y + 2, Y - X + 1]):  # lowest ground at each corner
        figure = surface_figure(tmp_path / f"s{corner}.png", x, y, 10 * theta, xlabel="x", ylabel="y", title="t",
                                subtitle="s", threshold_deg=10)
        ax = figure.axes[0]
        views.add(ax.azim)
        assert ax.zaxis.label.get_rotation() == 90, ax.azim
    assert len(views) == 4  # seen from each corner


def test_a_map_that_never_crosses_the_threshold_lists_no_contour_and_a_point_line_no_line(sspm, figures, tmp_path):
    _, report = sspm("map", "--params", "alpha,beta", "--resolution", "21", "--out", tmp_path / "m", "--json",
                     check_json=True)
    line = report["alpha_plus_beta_line"]
    assert line["from"] == line["to"]  # Case A: the best alpha + beta is 0, a single point of the box
    legend = legend_texts(named(figures, "map.png"))
    assert legend == ["config", "refined optimum"]  # theta > 10 deg everywhere: no contour drawn or listed


def test_optimize_maps_mark_start_optima_and_final_design_in_the_tables_words(sspm, figures, tmp_path):
    tables = sspm("optimize", "case_a", "--set", "optimize.resolution=41", "--set", "optimize.grid_points=11",
                  "--set", "optimize.refine_starts=0", "--out", tmp_path / "o").stdout  # the grid's answer: no refinement
    report = json.loads((tmp_path / "o" / "optimize.json").read_text())
    steps = {step["step"]: step for step in report["steps"]}
    final = steps["e:final"]["params"]
    n_h = named(figures, "map-n-h.png")
    title = n_h.axes[0].get_title()
    assert title.count("α = 0") == 1 and title.count("β = 0") == 1  # said once, in the fixed values line
    labels = point_labels(n_h)
    assert labels == {
        "start on this map": theta_label(steps["c:h-held"]["theta_at_start_deg"]),
        "refined optimum, h free": theta_label(steps["c:h-free"]["theta_deg"]),
        "refined optimum, h held": theta_label(steps["c:h-held"]["theta_deg"]),
        f"final, projected: off this slice (its α = {final['alpha']:.4g}, β = {final['beta']:.4g} rad)":
            theta_label(report["theta_final_deg"]),
    }
    # the legend uses the same words, and names the shade where a spec fails (alpha = beta = 0: clearance)
    assert sorted(legend_texts(n_h)[1:]) == sorted(list(labels) + [FAILING_LABEL])
    # the final design is drawn where it is: its (n, h)
    final_points = [line.get_xydata()[0] for line in n_h.axes[0].lines if line.get_marker() == "D"]
    assert np.allclose(final_points, [[final["n"], final["h"]]])

    alpha_beta = named(figures, "map-alpha-beta.png")
    labels = point_labels(alpha_beta)
    assert set(labels) == {"start on this map", "chosen split", f"final, projected: off this slice (its n = {final['n']:.4g})"}
    legend = legend_texts(alpha_beta)
    assert legend[0].startswith("θ = 10°") and sorted(legend[1:]) == sorted(list(labels) + [FAILING_LABEL])
    assert steps["d"]["line"]["from"] == steps["d"]["line"]["to"]  # alpha + beta = 0: the line is a point
    assert not any("optimal line" in text for text in legend)

    for words in ("start on this map", "refined optimum", "chosen split", "start", "final"):
        assert words in tables

    mechanism = named(figures, "mechanism.png")
    rows = [sub._suptitle.get_text() for sub in mechanism.subfigs]
    assert rows[0].startswith("start: θ = ") and rows[1].startswith("final: θ = ")
    numbers = [t for ax in mechanism.axes for t in ax.texts if t.get_text().isdigit()]
    assert len(numbers) == 2 * 6  # every strut of both designs numbered
    # legible at the saved size: at least 9 pt, about 19 pixels at the figures' density
    assert min(t.get_fontsize() for t in numbers) * canvas.DPI / 72 >= 18


def test_tolerance_figure_prints_shares_as_the_table_does(figures, tmp_path):
    series = [{"label": "A", "theta_deg": np.linspace(1, 20, 50), "fraction_below": 0.99998,
               "ci": (0.9999, 0.999995), "not_buildable": 0}]
    figure = plots.tolerance_figure(tmp_path / "t.png", series, 15.0, "t")
    text = legend_texts(figure)[0]
    assert "99.998 %" in text and "99.99 %" in text and "100 %" not in text


def test_d_table_names_the_normalisation(sspm):
    assert "D (eq. 16, mass-normalised modes)" in sspm("evaluate", "case_b", "--normalization", "mass").stdout
    assert "D (eq. 16, stiffness-normalised modes)" in sspm("evaluate", "case_b").stdout


def test_tables_read_round_off_as_zero_as_the_figures_do():
    """A theta below 1e-9 deg is an exact zero's round-off: the tables say "≈ 0" as the figures do, and keep
    the computed value beside it; other values are printed as before."""
    from sspm_cli.render.numbers import ROUND_OFF_DEG, degrees
    from sspm_cli.render.optimize_tables import _optimize_theta
    from sspm_cli.render.tables import _map_theta

    for format_theta in (_map_theta, _optimize_theta):
        assert format_theta(2.2e-15) == "≈ 0 deg (2.2e-15, round-off)" and degrees(2.2e-15) == "≈ 0°"
        assert "round-off" not in format_theta(0.0) and "round-off" not in format_theta(2 * ROUND_OFF_DEG)
    assert _optimize_theta(26.188795) == "26.1888 deg" and _map_theta(0.005146) == "0.005146 deg"


@pytest.mark.parametrize("layout, tight", [("constrained", False), (None, True)])
def test_laying_out_without_a_draw_gives_the_pixels_matplotlib_does(tmp_path, layout, tight):
    """canvas.save_png runs the constrained layout, or measures the tight crop, once itself instead of
    letting savefig draw the whole figure an extra time for it: the pixels must be those of
    matplotlib's own savefig (sub-figures, a colour bar, an outside legend, titles and labels that
    set the margins or the crop)."""
    from matplotlib.image import imread

    def build():
        with canvas.style():
            figure = canvas.new_figure((7.0, 6.0), layout=layout)
            for k, row in enumerate(figure.subfigures(2, 1)):
                left, right = row.subplots(1, 2)
                left.plot([0, 1, 2], [0, 10 ** (3 * k), 5], label=f"line {k}")
                left.set_ylabel("a label wide enough to move the axes")
                image = right.imshow(np.arange(12.0).reshape(3, 4))
                row.colorbar(image, ax=right, label="colour")
                row.suptitle(f"row {k}", x=0.02, ha="left")
            figure.legend(loc="outside lower center" if layout else "lower center")
            figure.suptitle("title")
        return figure

    ours, theirs = tmp_path / "ours.png", tmp_path / "theirs.png"
    canvas.save_png(build(), ours, tight=tight)
    reference = build()
    with canvas.style():
        reference.savefig(theirs, dpi=canvas.DPI, bbox_inches="tight" if tight else None)
    assert np.array_equal(imread(ours), imread(theirs))


# ---------------------------------------------------------------------------------------------
# issue 27's figure polish: pose maps, the 8-strut singular line, simulate.png's width

def _map_figure(config, params, resolution, tmp_path, monkeypatch):
    """The map of ``params`` (its result and report) and the map.png Figure write_map_files draws."""
    from sspm_cli.render import map_plot
    from sspm_cli.render.map_files import write_map_files
    from sspm_cli.render.output import RunFolder
    from sspm_cli.reports.map import map_report
    from sspm_cli.studies.maps import coupling_map

    result = coupling_map(config, params, resolution=resolution)
    report = map_report(result, 10.0)
    drawn = {}
    original = map_plot.map_figure

    def record(*args, **kwargs):
        drawn["theta"], drawn["mask"] = args[3], args[4]
        drawn["figure"] = original(*args, **kwargs)
        return drawn["figure"]

    monkeypatch.setattr(map_plot, "map_figure", record)
    with RunFolder(tmp_path / "run", "map.json") as out:
        write_map_files(out, result, report, False, False)
    return result, report, drawn


def test_a_pose_map_marks_its_largest_theta_spans_its_data_and_names_poses(tmp_path, monkeypatch):
    from rich.console import Console

    from sspm_cli import load_config
    from sspm_cli.render.tables import map_summary_table

    result, report, drawn = _map_figure(load_config("case_a"), ("x", "z"), 15, tmp_path, monkeypatch)
    figure = drawn["figure"]
    texts = legend_texts(figure)
    assert "neutral pose" in texts and "largest θ" in texts and "config" not in texts
    low, high = np.nanmin(result.theta_deg), np.nanmax(result.theta_deg)
    assert 40 < low < high < 60  # Case A over (x, z): about 44-56 deg, nowhere near 0
    bar = figure.axes[1]
    assert bar.get_ylim() == pytest.approx((low, high))
    largest = [line for line in figure.axes[0].get_lines() if line.get_marker() == "^"]
    assert len(largest) == 1
    at = np.unravel_index(np.nanargmax(result.theta_deg), result.theta_deg.shape)
    assert (largest[0].get_xdata()[0], largest[0].get_ydata()[0]) == (result.axes[0][at[0]], result.axes[1][at[1]])
    console = Console(record=True, width=160, color_system=None)
    console.print(map_summary_table(report))
    table = console.export_text()
    assert f"{result.points:,} poses in" in table and "designs" not in table
    assert "the neutral pose (white)" in table


def test_an_8_strut_alpha_beta_map_masks_the_cells_the_singular_line_crosses(tmp_path, monkeypatch):
    from sspm_cli import load_config
    from sspm_cli.model.evaluate import evaluate
    from sspm_cli.config.resolve import design_from_config

    config = load_config("case_a", ["struts=8", "geometry.alpha=0.3", "geometry.beta=0.2"])
    result, report, drawn = _map_figure(config, ("alpha", "beta"), 41, tmp_path, monkeypatch)
    alpha, beta = np.meshgrid(*result.axes, indexing="ij")
    step = result.spacing()
    crossed = np.abs(alpha + beta - np.pi / 4) <= (step[0] + step[1]) / 2  # the cells the line runs through
    assert 30 < crossed.sum() < 3 * 41 and not result.reason.any()  # the grid's own points are real designs
    assert np.array_equal(drawn["mask"], crossed) and np.array_equal(np.isnan(drawn["theta"]), crossed)
    assert any("K singular on α + β = π/4" in text for text in legend_texts(drawn["figure"]))
    # independently: K on the line is singular (its smallest eigenvalue round-off), beside it it is not
    on_line = evaluate(design_from_config(config, alpha=np.array([0.4, 0.3]), beta=np.pi / 4 - np.array([0.4, 0.3])))
    beside = evaluate(design_from_config(config, alpha=np.array([0.4]), beta=np.array([np.pi / 4 - 0.4 + step[1] / 2])))
    for evaluation, singular in ((on_line, True), (beside, False)):
        lam = evaluation.eigenvalues
        assert np.all((lam.min(axis=1) < 1e-14 * lam.max(axis=1)) == singular)
    assert np.nanmax(drawn["theta"]) < np.nanmax(result.theta_deg)  # the ridge's top is among the cells masked


def test_simulate_figure_of_one_design_is_as_wide_as_its_panels_and_wraps_its_heading(figures, tmp_path):
    times = np.linspace(0.0, 1.0, 200)
    q = np.zeros((times.size, 6))
    q[:, 1], q[:, 2] = np.cos(20 * times), 1e-4 * np.sin(35 * times)
    labels = ["yaw", "y-rx 1", "y-rx 2", "heave", "x-ry 1", "x-ry 2"]
    title = "Free response " + "with a very long heading line, " * 8
    plots.modal_response_figure(tmp_path / "simulate.png", times, [{"label": "Case A", "q": q, "cross_talk": 1e-4}],
                                1, labels, title)
    figure = named(figures, "simulate.png")
    heading = figure.get_suptitle().split("\n")
    width = figure.get_figwidth()
    assert len(heading) > 3 and max(len(line) for line in heading) <= plots.TITLE_CHARS_PER_INCH * width
    from PIL import Image

    with Image.open(tmp_path / "simulate.png") as image:
        pixels = np.asarray(image.convert("L"))
    # the picture (cropped to what is drawn) is no wider than the figure; its right fifth is not blank
    assert pixels.shape[1] <= width * canvas.DPI * 1.02
    assert (pixels[:, -pixels.shape[1] // 5:] < 128).any(axis=0).mean() > 0.5
