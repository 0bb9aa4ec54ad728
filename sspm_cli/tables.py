"""Rich tables of the reports in :mod:`sspm_cli.report` (rendering only, no computation)."""

from __future__ import annotations

from rich.table import Table

from .joints import PART_NAMES
from .modal import MODE_LABELS

AXES = ("x", "y", "z", "rx", "ry", "rz")


def _number(value, digits: int = 6) -> str:
    if value is None:
        return "-"
    return f"{value:.{digits}g}"


def design_table(report: dict) -> Table:
    table = Table(title=f"{report['name']}: resolved design ({report['limb']}, {report['struts']} struts, "
                        f"{report['constraint']})", title_justify="left")
    table.add_column("parameter")
    table.add_column("value", justify="right")
    table.add_column("unit")
    units = {"r_a": "m", "r_b": "m", "n": "", "alpha": "rad", "beta": "rad", "h": "m", "H": "m", "L": "m"}
    for key, unit in units.items():
        table.add_row(key, _number(report["design"][key]), unit)
    table.add_row("mass", _number(report["payload"]["mass"]), "kg")
    for name, value in zip(("Ixx", "Iyy", "Izz"), report["payload"]["inertia"]):
        table.add_row(name, _number(value), "kg m^2")
    table.add_row("weights w1..w5", ", ".join(_number(w, 4) for w in report["weights"]), "N m s/rad")
    if report.get("leg_stiffness"):
        table.add_row("leg stiffness k", _number(report["leg_stiffness"]), "N/m")
    return table


def coupling_table(report: dict) -> Table:
    table = Table(title=f"Damping coupling ({report['normalization']}-normalised modes)", title_justify="left")
    table.add_column("index")
    table.add_column("value", justify="right")
    table.add_row("theta (eq. 17)", f"{report['theta_deg']:.4f} deg")
    table.add_row("delta (eq. 4)", f"{report['delta']:.6f}")
    for key, value in report["theta_parts_deg"].items():
        table.add_row(f"theta, {key} alone ({PART_NAMES[key]})", f"{value:.4f} deg")
    return table


def mode_table(report: dict) -> Table:
    table = Table(title="Undamped modes (K u = lambda M u)", title_justify="left")
    for column in ("mode", "lambda (per unit k)", "frequency", "damping ratio"):
        table.add_column(column, justify="right" if column != "mode" else "left")
    for row in report["modes"]:
        frequency = "-" if row["frequency_hz"] is None else f"{row['frequency_hz']:.4g} Hz"
        table.add_row(row["label"], _number(row["lambda"]), frequency, _number(row["damping_ratio"], 4))
    if report["modes"][0]["frequency_hz"] is None:
        table.caption = "give legs.stiffness to see frequencies and damping ratios"
    return table


def matrix_table(title: str, matrix, rows=MODE_LABELS, columns=MODE_LABELS) -> Table:
    table = Table(title=title, title_justify="left")
    table.add_column("")
    for label in columns:
        table.add_column(label, justify="right")
    for label, row in zip(rows, matrix):
        table.add_row(label, *(("0" if value == 0 else f"{value:.4g}") for value in row))
    return table


def evaluate_tables(report: dict) -> list[Table]:
    return [design_table(report), coupling_table(report), mode_table(report),
            matrix_table("Modal damping matrix D (eq. 16)", report["D"])]


def configs_table(report: dict) -> Table:
    table = Table(title="Bundled configs (use the bare name, e.g. sspm evaluate case_b)", title_justify="left")
    for column in ("config", "name", "limb", "struts", "constraint", "theta"):
        table.add_column(column, justify="right" if column in ("struts", "theta") else "left")
    for row in report["configs"]:
        table.add_row(row["config"], row["name"], row["limb"], str(row["struts"]), row["constraint"],
                      f"{row['theta_deg']:.4f} deg")
    return table
