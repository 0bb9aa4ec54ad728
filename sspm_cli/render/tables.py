"""Rich tables of the reports in :mod:`sspm_cli.reports.evaluate` (rendering only, no computation)."""

from __future__ import annotations

from rich.markup import escape
from rich.table import Table

from ..labels import AXES, MODE_LABELS, PART_NAMES, UNITS
from .numbers import is_round_off, share as _share
from .text import literal



def part_name(part: str, limb: str) -> str:
    """The joint part's name on a limb of type ``limb`` (its letters: lower joint, strut, upper joint): the
    parts of a spherical joint are named after it ("upper S, axis 1" on a UPS limb), not after a U joint."""
    name = PART_NAMES[part]
    joint = {"lower": limb[:1], "upper": limb[-1:]}.get(name.split(" ", 1)[0])
    return name.replace(" U,", f" {joint},", 1) if joint in ("U", "S") else name

def _number(value, digits: int = 6) -> str:
    if value is None:
        return "-"
    return f"{value:.{digits}g}"


def design_table(report: dict) -> Table:
    table = Table(title=f"{literal(report['name'])}: resolved design ({report['limb']}, {report['struts']} struts, "
                        f"{report['constraint']})", title_justify="left")
    table.add_column("parameter")
    table.add_column("value", justify="right")
    table.add_column("unit")
    for key in ("r_a", "r_b", "n", "alpha", "beta", "h", "H", "L"):
        table.add_row(key, _number(report["design"][key]), UNITS[key])
    table.add_row("mass", _number(report["payload"]["mass"]), UNITS["mass"])
    for name, value in zip(("Ixx", "Iyy", "Izz"), report["payload"]["inertia"]):
        table.add_row(name, _number(value), UNITS[name])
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
    for key, value in (report["theta_parts_deg"] or {}).items():
        table.add_row(f"theta, {key} alone ({part_name(key, report.get('limb', 'UCU'))})", f"{value:.4f} deg")
    if report.get("pose"):
        table.title += " at the pose " + ", ".join(f"{k} = {v:g}" for k, v in report["pose"].items() if v)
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
    labels = [row["label"] for row in report["modes"]]  # at a pose: mode 1..6, ascending
    return [design_table(report), coupling_table(report), mode_table(report),
            matrix_table(f"Modal damping matrix D (eq. 16, {report['normalization']}-normalised modes)",
                         report["D"], labels, labels)] + (
        [damped_mode_table(report)] if report.get("damped_modes") else []) + (
        [specs_table(report)] if report.get("specs") else [])


def configs_table(report: dict) -> Table:
    table = Table(title="Bundled configs (use the bare name, e.g. sspm evaluate case_b)", title_justify="left")
    for column in ("config", "name", "limb", "struts", "constraint", "theta"):
        table.add_column(column, justify="right" if column in ("struts", "theta") else "left")
    for row in report["configs"]:
        table.add_row(literal(row["config"]), literal(row["name"]), row["limb"], str(row["struts"]), row["constraint"],
                      f"{row['theta_deg']:.4f} deg")
    return table


# ---------------------------------------------------------------------------------------------
# sspm tolerance

def _tolerance_designs(report: dict) -> list[dict]:
    return [report] + ([report["compare"]] if report.get("compare") else [])


def _percent(value) -> str:
    return "-" if value is None else f"{_share(value)} %"


def tolerance_setup_table(report: dict) -> Table:
    weights = report["weights"]
    table = Table(title=f"Tolerance: {report['samples']:,} samples, seed {report['seed']}", title_justify="left")
    table.add_column("setting")
    table.add_column("value")
    table.add_row("joint weights", f"{weights['distribution']} on [{weights['range'][0]:g}, {weights['range'][1]:g}], "
                                   "independent (replace the config's weights)")
    for design in _tolerance_designs(report):
        table.add_row(f"free weights, {literal(design['name'])}", f"{design['limb']}: {', '.join(design['free_weights'])}")
    for key, spec in report["tolerance"].items():
        unit = "of nominal" if spec["relative"] else UNITS[key]
        amount = f"{100 * spec['amount']:g} %" if spec["relative"] else f"{spec['amount']:g} {unit}"
        shape = f"uniform +- {amount}" if spec["distribution"] == "uniform" else f"normal, sd {amount}"
        table.add_row(f"tolerance {key}", shape + (" (Ixx, Iyy, Izz each)" if key == "inertia" else ""))
    if not report["tolerance"]:
        table.add_row("tolerances", "none (add a tolerance: section to the config to perturb the design)")
    table.add_row("threshold", f"{report['threshold_deg']:g} deg")
    return table


def tolerance_statistics_table(report: dict) -> Table:
    designs = _tolerance_designs(report)
    table = Table(title="theta over the samples (eq. 17)", title_justify="left")
    table.add_column("statistic")
    for design in designs:
        table.add_column(literal(design["name"]), justify="right")
    labels = {"min": "min", "median": "median", "mean": "mean", "p90": "90th percentile",
              "p99": "99th percentile", "max": "max"}
    for key, label in labels.items():
        table.add_row(label, *("-" if d["stats"][key] is None else f"{d['stats'][key]:.4f} deg" for d in designs))
    threshold = report["threshold_deg"]
    table.add_row(f"at or below {threshold:g} deg", *(f"{_percent(d['fraction_below'])} "
                                                      f"({d['count_below']:,})" for d in designs))
    table.add_row("95 % CI (Wilson)", *(f"{_percent(d['fraction_below_ci95'][0])} to "
                                        f"{_percent(d['fraction_below_ci95'][1])}" for d in designs))
    table.add_row("evaluated", *(f"{d['evaluated']:,}" for d in designs))
    table.add_row("not buildable", *(f"{d['not_buildable']['count']:,}" for d in designs))
    reasons = sorted({reason for d in designs for reason in d["not_buildable"]["reasons"]})
    for reason in reasons:
        table.add_row(f"  {reason}", *(f"{d['not_buildable']['reasons'].get(reason, 0):,}" for d in designs))
    if any(d["not_buildable"]["count"] for d in designs):
        table.caption = "statistics and fractions are over the evaluated samples; not buildable ones are excluded"
    return table


def tolerance_worst_table(report: dict) -> Table:
    designs = [d for d in _tolerance_designs(report) if d["worst"] is not None]
    table = Table(title="Worst sample (largest theta)", title_justify="left")
    table.add_column("")
    for design in designs:
        table.add_column(literal(design["name"]), justify="right")
    table.add_row("sample", *(str(d["worst"]["index"]) for d in designs))
    table.add_row("theta", *(f"{d['worst']['theta_deg']:.4f} deg" for d in designs))
    for i in range(5):
        table.add_row(f"w{i + 1}", *(_number(d["worst"]["weights"][i], 4) for d in designs))
    parameters = list(dict.fromkeys(p for d in designs for p in d["worst"]["values"]))
    for parameter in parameters:
        cells = []
        for d in designs:
            if parameter in d["worst"]["values"]:
                cells.append(f"{_number(d['worst']['values'][parameter], 6)} ({d['worst']['offsets'][parameter]:+.3g})")
            else:
                cells.append("-")
        table.add_row(f"{parameter} ({UNITS[parameter]})", *cells)
    if parameters:
        table.caption = "perturbed values with their offsets from the nominal in brackets"
    return table


def tolerance_tables(report: dict) -> list[Table]:
    tables = [tolerance_setup_table(report), tolerance_statistics_table(report)]
    if any(d["worst"] is not None for d in _tolerance_designs(report)):
        tables.append(tolerance_worst_table(report))
    return tables


# ---------------------------------------------------------------------------------------------
# dynamics: damped modes (sspm evaluate), sspm simulate, sspm export

def damped_mode_table(report: dict) -> Table:
    """Exact damped modes beside the proportional approximation from diag(D)."""
    table = Table(title="Damped modes: exact (state matrix) vs proportional (diag D)", title_justify="left")
    for column in ("mode", "s (1/s)", "f (Hz)", "zeta", "zeta prop", "1 - MPC", "error"):
        table.add_column(column, justify="left" if column == "mode" else "right")
    for row in report["damped_modes"]:
        table.add_row(row["label"], f"{row['eigenvalue_re']:.3g}{row['eigenvalue_im']:+.4g}j",
                      f"{row['frequency_hz']:.5g}", f"{row['damping_ratio']:.4g}",
                      f"{row['proportional_damping_ratio']:.4g}", f"{max(1 - row['mpc'], 0.0):.2g}",
                      f"{row['eigenvalue_error']:.2g}")
    table.caption = ("f, zeta from the exact roots; zeta prop = D_ii / (2 omega_i) (its f is the undamped one); "
                     "error = |s - s_prop| / |s_prop|; MPC: mode phase collinearity (1: a real mode); "
                     f"commutator ||B M^-1 K - K M^-1 B|| / (||B|| ||M^-1|| ||K||) = {report['commutator']:.4g} "
                     "(0 iff classical damping)")
    return table


def simulate_table(report: dict) -> Table:
    table = Table(title=f"Free response from mode {report['mode']} ({report['excited_mode']}), "
                        f"{report['duration_s']:.4g} s, {report['samples']} samples", title_justify="left")
    table.add_column("")
    from .simulate_files import design_labels

    for label in design_labels(report):  # a compared design of the same name: "(compare)"
        table.add_column(literal(label), justify="right")
    designs = report["designs"]
    table.add_row("theta", *(f"{d['theta_deg']:.4f} deg" for d in designs))
    table.add_row("cross-talk ratio", *(f"{d['cross_talk']:.4g}" for d in designs))
    for label in designs[0]["peaks"]:
        table.add_row(f"peak |q {label}| / q0", *(_number(d["peaks"][label], 4) for d in designs))
    table.caption = ("cross-talk: the peak of the largest other modal coordinate over the excited one's "
                     "initial value (stiffness-normalised modes)")
    return table


def export_table(report: dict) -> Table:
    table = Table(title=f"{literal(report['name'])}: controller matrices ({report['format']})", title_justify="left")
    for column in ("matrix", "size", "unit", "definition"):
        table.add_column(column)
    for name, info in report["matrices"].items():
        table.add_row(name, f"{info['shape'][0]} x {info['shape'][1]}", escape(info["unit"]),
                      escape(info["definition"]))  # definitions contain [..] that is not markup
    table.caption = literal("files: " + ", ".join(report["files"]))
    return table


def _pose_text(pose) -> str:
    """A pose vector [x, y, z, rx, ry, rz] as its non-zero components ("neutral" if none)."""
    if pose is None:
        return "-"
    parts = [f"{axis}={value:.4g}" for axis, value in zip(AXES, pose) if abs(value) > 1e-12]
    return " ".join(parts) if parts else "neutral"


def _spec_value(entry: dict) -> str:
    value = entry["value"]
    if value is None:
        return entry.get("note", "-")
    text = f"{value:.4g}" + (f" {entry['unit']}" if entry["unit"] else "")
    if entry["unit"] == "rad":
        text += f" ({value * 180 / 3.141592653589793:.3g} deg)"
    return text


def specs_table(report: dict) -> Table:
    """Step (e): each quantity, its requirement, pass/fail and the pose that limits it."""
    table = Table(title="Step (e): technical specifications", title_justify="left")
    for column in ("quantity", "value", "required", "", "limiting pose", "limited by"):
        table.add_column(column, justify="right" if column in ("value", "required") else "left",
                         no_wrap=column in ("quantity", "required", ""))
    for name, entry in report["specs"].items():
        required = "-" if entry["required"] is None else (
            f"{'>=' if entry['sense'] == 'at least' else '<='} {entry['required']:.4g}")
        verdict = {None: "", True: "[green]pass[/]", False: "[bold red]FAIL[/]"}[entry["ok"]]
        table.add_row(name, _spec_value(entry), required, verdict, _pose_text(entry["pose"]),
                      entry["limited_by"] or "")
    summary = report["specs_summary"]
    limits = summary["limits"]
    if limits["stroke"] is None:
        caption = "give limits.stroke (and limits.strut_diameter) for the workspace quantities"
    else:
        joint = "unlimited" if limits["joint_angle"] is None else f"{limits['joint_angle']:.4g} rad"
        caption = (f"stroke [{limits['stroke'][0]:.4g}, {limits['stroke'][1]:.4g}] m, joint angle {joint}, "
                   f"L_c = {limits['characteristic_length']:.4g} m; workspace at the neutral orientation, "
                   f"volume error ~{summary['volume_error']:.2g} m^3 ({summary['directions']} directions), "
                   f"{'star-shaped' if summary['star_shaped'] else 'NOT star-shaped: volume counts only what a straight line from neutral reaches'}; "
                   f"indices over {summary['samples']} poses; pose: x y z in m, rx ry rz a rotation vector in rad")
    if summary["passed"] is not None:
        caption += "; " + ("all specs met" if summary["passed"] else "fails: " + ", ".join(summary["failed"]))
    table.caption = caption
    return table


# ---------------------------------------------------------------------------------------------
# sspm map

def _map_point(report: dict, point: dict | None) -> str:
    if point is None:
        return "-"
    return ", ".join(f"{name} = {point[name]:.8g}" for name in report["params"])


def _round_off(value: float) -> str | None:
    """An exact zero's round-off (:func:`~sspm_cli.render.numbers.is_round_off`) as the figures read it,
    with the computed value beside it; None for any other value."""
    if is_round_off(value):
        return f"≈ 0 deg ({value:.1e}, round-off)"
    return None


def _map_theta(value) -> str:
    if value is None:
        return "masked"
    return _round_off(value) or (f"{value:.6g} deg" if value >= 1e-4 or value == 0 else f"{value:.3e} deg")


def _edge_warning(best: dict) -> str:
    """What an optimum on the edge of its map means (empty when it is inside)."""
    edges = best.get("at_edge") or []
    if not edges:
        return ""
    if edges == ["alpha_plus_beta"]:
        return "; ON THE EDGE: alpha + beta = s* is where the ranges end; widen --range alpha or beta to look beyond"
    names = " and ".join(edges)
    return (f"; ON THE EDGE of the {names} range: the best inside the map, not a minimum; widen "
            + ", ".join(f"--range {name}" for name in edges) + " to look beyond")


def map_summary_table(report: dict) -> Table:
    """The parameters and grid, the white point, the best grid point, the refined optimum and the
    acceptable region of a coupling map."""
    from ..reports.map import neutral_label, point_noun  # (here: the other commands' tables do not need the map)

    table = Table(title=f"{literal(report['name'])}: coupling map over ({', '.join(report['params'])}) "
                        f"({report['limb']}, {report['struts']} struts, {report['constraint']})", title_justify="left")
    table.add_column("")
    table.add_column("value")
    for name in report["params"]:
        low, high = report["ranges"][name]
        unit = report["units"][name]
        table.add_row(f"range of {name}", f"[{low:.6g}, {high:.6g}]" + (f" {unit}" if unit else ""))
    n1, n2 = report["resolution"]
    rate = report["designs_per_second"]
    noun = point_noun(report["params"])  # a map over poses evaluates poses
    table.add_row("resolution", f"{n1} x {n2} = {report['points']:,} {noun} in {report['seconds']:.3g} s"
                  + (f" ({rate:,.0f} {noun}/s)" if rate else ""))
    masked = report["masked"]
    reasons = ", ".join(f"{name.replace('_', ' ')} {count:,}" for name, count in report["masked_by_reason"].items())
    table.add_row("masked points", f"{masked:,}" + (f" ({reasons})" if reasons else ""))
    inside = "" if report["config_point"]["inside_map"] else " (outside the map)"
    table.add_row(f"the {neutral_label(report['params'])} (white)", f"{_map_point(report, report['config_point'])}: "
                  f"theta = {_map_theta(report['theta_at_config_deg'])}{inside}")
    grid = report["grid_best"]
    table.add_row("best grid point", "-" if grid is None else f"{_map_point(report, grid)}: "
                  f"theta = {_map_theta(grid['theta_deg'])}")
    best = report["best"]
    table.add_row("refined optimum (red)", "-" if best is None else f"{_map_point(report, best)}: "
                  f"theta = {_map_theta(best['theta_deg'])}" + _edge_warning(best))
    if report.get("largest"):
        table.add_row("largest theta (poses)", f"{_map_point(report, report['largest'])}: "
                      f"theta = {_map_theta(report['largest']['theta_deg'])}")
    line = report["alpha_plus_beta_line"]
    if line:
        table.add_row("optimal line", f"alpha + beta = {line['alpha_plus_beta']:.8g} rad, from (alpha, beta) = "
                      f"({line['from']['alpha']:.6g}, {line['from']['beta']:.6g}) to "
                      f"({line['to']['alpha']:.6g}, {line['to']['beta']:.6g}); the red point is the line's "
                      f"point nearest the config")
    threshold = report["threshold_deg"]
    valid = report["acceptable_fraction_of_valid"]
    table.add_row(f"acceptable (theta <= {threshold:g} deg)",
                  f"{_share(report['acceptable_fraction'])} % of the map's points"
                  + ("" if valid is None or not masked else f" ({_share(valid)} % of the valid ones)"))
    for name, extent in report["acceptable_extent"].items():
        table.add_row(f"  extent along {name}", "-" if extent is None else f"[{extent[0]:.6g}, {extent[1]:.6g}]")
    if report["note"]:
        table.caption = report["note"]
    return table


def map_files_table(report: dict) -> Table:
    table = Table(title="Files", title_justify="left")
    table.add_column("file")
    table.add_column("content")
    for entry in report["file_details"]:
        size = f", {entry['width']} x {entry['height']} px" if "width" in entry else ""
        table.add_row(literal(entry["path"]), entry["kind"] + size)
    return table


def map_tables(report: dict) -> list[Table]:
    return [map_summary_table(report), map_files_table(report)]


# ---------------------------------------------------------------------------------------------
# sspm sweep

def _sweep_value(value) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, (int, float)):
        return f"{value:.6g}"
    return str(value)


def sweep_summary_table(report: dict) -> Table:
    """What was swept, what ran, and how many designs are valid and feasible."""
    settings = report["settings"]
    table = Table(title=f"{literal(report['name'])}: sweep of {report['designs']:,} designs ({settings['sampling']}"
                        f"{', with specs' if settings['specs'] else ''})", title_justify="left")
    table.add_column("")
    table.add_column("value")
    for key in settings["keys"]:
        count = f", {key['count']} points" if key["count"] else ""
        table.add_row(escape(key["key"]), f"[{key['low']:.6g}, {key['high']:.6g}]{count}")
    if settings["samples"] is not None:
        table.add_row("Sobol points", f"{settings['samples']:,} (seed {settings['seed']})")
    table.add_row("chunks", f"{report['chunks']:,} of {settings['chunk_size']:,} designs: {report['chunks_run']:,} run, "
                            f"{report['chunks_skipped']:,} already done")
    table.add_row("ran on", f"{escape(report['executor'])}, {report['seconds']:.3g} s")
    if report["complete"]:
        table.add_row("valid designs", f"{report['valid']:,}")
        table.add_row("feasible designs", f"{report['feasible']:,}")
        for reason, count in list(report["not_feasible_by_reason"].items())[:5]:
            table.add_row(f"  not feasible: {escape(reason)}", f"{count:,}")
        best = report["best_theta"]
        if best is not None:
            keys = ", ".join(f"{k['key']} = {best[k['key']]:.6g}" for k in settings["keys"])
            table.add_row("lowest theta (feasible)", f"{best['theta_deg']:.6g} deg at {escape(keys)}")
    row = report["config_design"]
    table.add_row("the config's design", f"theta = {_sweep_value(row['theta_deg'])} deg, feasible {row['feasible']}")
    return table


def sweep_pareto_table(report: dict, limit: int = 20) -> Table:
    """The first ``limit`` Pareto designs: the swept keys and the objectives."""
    objectives = report["settings"]["pareto"]
    keys = [k["key"] for k in report["settings"]["keys"]]
    shown = report["pareto"][:limit]
    table = Table(title=f"Pareto front of {', '.join(o['name'] for o in objectives)}: {len(report['pareto'])} designs"
                        + (f" (first {limit} shown)" if len(report["pareto"]) > limit else ""), title_justify="left")
    columns = ["design"] + keys + [o["column"] for o in objectives if o["column"] not in keys]
    for name in columns:
        table.add_column(escape(name))
    for row in shown:
        table.add_row(*(_sweep_value(row[name]) for name in columns))
    return table


def sweep_tables(report: dict) -> list[Table]:
    tables = [sweep_summary_table(report)]
    if report["complete"] and report["settings"]["pareto"]:
        tables.append(sweep_pareto_table(report))
    if report.get("file_details"):
        tables.append(map_files_table(report))
    return tables
