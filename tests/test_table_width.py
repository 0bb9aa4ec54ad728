"""Tables at 80 and 60 columns: no number, word or file path is ever cut (rendered in-process)."""

from __future__ import annotations

import io
import re

import numpy as np
import pytest
from rich.console import Console

from sspm_cli.config.load import load_config
from sspm_cli.render.fit import print_tables
from sspm_cli.render import tables

NUMBER = re.compile(r"[-+]?(?:\d[\d,_]*\.?\d*|\.\d+)(?:e[-+]?\d+)?(?:[-+]\d[\d.]*(?:e[-+]?\d+)?j)?")
LONG_FOLDER = "results/a-rather-long-folder-name-for-this-run/and-one-more-level-below-it"


def render(table_list, width: int) -> str:
    buffer = io.StringIO()
    print_tables(Console(file=buffer, width=width, color_system=None, legacy_windows=False), table_list)
    return buffer.getvalue()


def numbers(text: str) -> set[str]:
    return set(NUMBER.findall(text))


def evaluate_report(name, *overrides):
    from sspm_cli.reports.evaluate import evaluate_report as summary

    return summary(load_config(name, list(overrides)))


def map_report():
    from sspm_cli.reports.map import map_report as summary
    from sspm_cli.studies.maps import coupling_map

    cfg = load_config("case_a", [])
    result = coupling_map(cfg, ["n", "h"], {}, (41, 41))
    report = summary(result, 10.0)
    report["file_details"] = [{"path": f"{LONG_FOLDER}/{name}", "kind": "file"} for name in
                              ("map.png", "map-grid.csv", "map-grid.npz", "map.json")]
    report["files"] = [entry["path"] for entry in report["file_details"]]
    return report


def tolerance_report():
    from sspm_cli.reports.tolerance import tolerance_report as summary
    from sspm_cli.studies.tolerance import Draws, run_tolerance_designs, weight_sampling

    configs = [load_config("case_b", ["tolerance.h={uniform: 0.05}"]), load_config("case_a", [])]
    runs = run_tolerance_designs(configs, ["case_b", "case_a"], weight_sampling("uniform"), Draws(2000))
    return summary(runs, 15.0)


def simulate_report():
    from sspm_cli.studies.simulate import simulate_configs

    configs = [load_config("case_a", []), load_config("case_a", ["geometry.alpha=0"])]
    return simulate_configs(configs, 1, None)[0]


def export_report():
    from sspm_cli.reports.export import config_controller_matrices, export_report as summary

    header, matrices = config_controller_matrices(load_config("case_a", []))
    return summary(header, "json", matrices, [f"{LONG_FOLDER}/controller.json"])


def configs_report():
    from sspm_cli.reports.evaluate import bundled_config_summaries

    return {"configs": bundled_config_summaries()}


CASES = {
    "evaluate case_b": (lambda: evaluate_report("case_b"), tables.evaluate_tables),
    "evaluate 8 struts": (lambda: evaluate_report("case_a", "struts=8", "geometry.alpha=0.1", "geometry.beta=0.1"),
                          tables.evaluate_tables),
    "map": (map_report, tables.map_tables),
    "tolerance": (tolerance_report, tables.tolerance_tables),
    "simulate": (simulate_report, lambda r: [tables.simulate_table(r)]),
    "export": (export_report, lambda r: [tables.export_table(r)]),
    "configs": (configs_report, lambda r: [tables.configs_table(r)]),
}


@pytest.fixture(scope="module", params=list(CASES))
def case(request):
    build, table_list = CASES[request.param]
    report = build()
    return report, table_list


@pytest.mark.parametrize("width", [80, 60])
def test_nothing_is_cut_at_narrow_widths(case, width):
    report, table_list = case
    wide = render(table_list(report), 400)
    narrow = render(table_list(report), width)
    assert "…" not in wide and "…" not in narrow
    # every number of the unconstrained layout appears, whole, in the narrow one
    missing = numbers(wide) - numbers(narrow)
    assert not missing, f"cut or missing at {width} columns: {sorted(missing)[:10]}"
    for path in report.get("files", []):
        assert path in narrow


@pytest.mark.parametrize("width", [80, 60])
def test_the_json_numbers_of_evaluate_appear_in_full(width):
    report = evaluate_report("case_b", "legs.stiffness=2e6")
    text = render(tables.evaluate_tables(report), width)
    found = numbers(text)
    for value in np.ravel(report["D"]):  # the paper's key matrix, as the table formats it
        assert ("0" if value == 0 else f"{value:.4g}") in found
    for row in report["damped_modes"]:
        assert f"{row['eigenvalue_re']:.3g}{row['eigenvalue_im']:+.4g}j" in found
    for value in report["design"].values():
        assert f"{value:.6g}" in found


def test_a_table_that_fits_is_printed_as_built():
    from rich.table import Table

    table = Table(title="t")
    table.add_column("a")
    table.add_column("b")
    table.add_row("x", "1.25")
    buffer = io.StringIO()
    Console(file=buffer, width=80, color_system=None).print(table)
    assert render([table], 80) == buffer.getvalue()


def test_a_share_short_of_100_percent_never_prints_as_100():
    from sspm_cli.render.tables import _share

    assert _share(0.99998) == "99.998" and _share(1.0) == "100" and _share(0.5) == "50"
    assert _share(2e-7) != "0" and _share(0.0) == "0" and float(_share(0.123456)) == 12.35


def test_a_round_off_zero_reads_as_zero_on_a_figure():
    from sspm_cli.render.numbers import degrees, theta_label

    assert degrees(2.2e-15) == "≈ 0°" and degrees(0.0) == "0°" and degrees(0.1508) == "0.1508°"
    assert theta_label(-3e-16) == "θ ≈ 0°" and theta_label(45.3476) == "θ = 45.35°"  # never "θ = ≈ 0°"
