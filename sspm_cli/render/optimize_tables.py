"""Rich tables of ``sspm optimize``'s report (:func:`sspm_cli.reports.optimize.optimize_report`):
one per step of the procedure, the global search, before and after (rendering only, no computation)."""

from __future__ import annotations

from rich.table import Table

from ..labels import UNITS
from .numbers import share as _share
from .tables import _number, _round_off, map_files_table
from .text import literal


#: The design parameters of optimize's before-and-after table, in its order.
_OPTIMIZE_KEYS = ("n", "r_a", "r_b", "alpha", "beta", "h", "H", "L")


def _optimize_point(params: dict, names=("n", "h", "alpha", "beta")) -> str:
    return ", ".join(f"{name} = {params[name]:.6g}" + (f" {UNITS[name]}" if UNITS[name] else "")
                     for name in names)


def _optimize_theta(value) -> str:
    if value is None:
        return "-"
    return _round_off(value) or (f"{value:.4f} deg" if value >= 1e-3 else f"{value:.3e} deg")


def _optimize_step_table(title: str, rows) -> Table:
    table = Table(title=title, title_justify="left")
    table.add_column("")
    table.add_column("value")
    for label, value in rows:
        table.add_row(label, value)
    return table


def _acceptable_rows(step: dict) -> list:
    threshold = step["threshold_deg"]
    rows = [(f"acceptable (theta <= {threshold:g} deg)", f"{_share(step['acceptable_fraction'])} % of the map")]
    for name, extent in step["acceptable_extent"].items():
        rows.append((f"  extent along {name}", "-" if extent is None else f"[{extent[0]:.6g}, {extent[1]:.6g}]"))
    return rows


def _optimize_specs_table(title: str, specs: dict) -> Table:
    table = Table(title=title, title_justify="left")
    for column in ("spec", "value", "required", "margin", ""):
        table.add_column(column, justify="left" if column in ("spec", "") else "right")
    for name, entry in specs.items():
        table.add_row(name, _number(entry["value"], 5), _number(entry["required"], 5),
                      "-" if entry["margin"] is None else f"{100 * entry['margin']:+.3g} %",
                      "[green]pass[/]" if entry["ok"] else "[bold red]FAIL[/]")
    table.caption = "margin: value / required - 1 (at least) or 1 - value / required (at most); >= 0 when met"
    return table


def _theta_row(step: dict) -> tuple:
    return ("theta", f"{_optimize_theta(step['theta_deg'])} (delta {step['delta']:.4g})")


def _rows_a(step: dict) -> list:
    return [("limb", step["limb"]),
            ("weights given", ", ".join("null" if w is None else f"{w:g}" for w in step["weights"])),
            ("w1..w5 after the ties", ", ".join(f"{w:.6g}" for w in step["effective_weights"])),
            ("independent weights", ", ".join(step["free_weights"])), ("start design", _optimize_point(step["params"])),
            _theta_row(step)]


def _rows_b(step: dict) -> list:
    return [("held", f"{step['held']} = {step['held_value']:.6g} m ({step['constraint']})"),
            ("payload", f"m = {step['mass']:.6g} kg, I = " + ", ".join(f"{v:.6g}" for v in step["inertia"])
             + " kg m^2")]


def _rows_c(step: dict) -> list:
    ranges = ", ".join(f"{name} in [{low:.6g}, {high:.6g}]" for name, (low, high) in step["ranges"].items())
    grid = step["grid_best"]
    return [("map", f"{ranges}, {' x '.join(map(str, step['resolution']))} designs"),
            ("start on this map", _optimize_theta(step["theta_at_start_deg"])),
            ("best grid point", ", ".join(f"{name} = {grid[name]:.6g}" for name in step["free"])
             + f": {_optimize_theta(grid['theta_deg'])}"),
            ("refined optimum", _optimize_point(step["params"], step["free"])), _theta_row(step),
            *_acceptable_rows(step),
            ("carries on to (d)", "yes" if step["carried"] else "no")]


def _rows_d(step: dict) -> list:
    line, tie = step["line"], step["tie_break"]
    values = [s["value"] for s in tie["splits"] if s["value"] is not None]
    rows = [("optimal line", f"alpha + beta = {step['alpha_plus_beta']:.8g} rad, from (alpha, beta) = "
                             f"({line['from']['alpha']:.6g}, {line['from']['beta']:.6g}) to "
                             f"({line['to']['alpha']:.6g}, {line['to']['beta']:.6g})"),
            ("theta on the line", _optimize_theta(step["line_theta_deg"])),
            ("tie-break", (f"{tie['quantity']} ({'largest' if tie['sense'] == 'max' else 'least'}) over "
                           f"{len(tie['splits'])} splits" + (f": {min(values):.4g} to {max(values):.4g}"
                                                             if values else "")) if tie["applied"]
             else f"none: {tie['choice']}"),
            ("chosen split", f"alpha = {tie['chosen']['alpha']:.6g}, beta = {tie['chosen']['beta']:.6g} rad: "
                             f"{tie['quantity']} = {_number(tie['chosen']['value'], 5)}"),
            ("design", _optimize_point(step["params"])), _theta_row(step), *_acceptable_rows(step)]
    if tie["note"]:
        rows.append(("note", tie["note"]))
    return rows


def _rows_final(report: dict, step: dict) -> list:
    return [("design", _optimize_point(step["params"])), _theta_row(step),
            *((("minimised", f"{report['objective']}: {report['objective_label']} = "
                             f"{_optimize_theta(report['objective_value_deg'])}"),)
              if report["objective"] != "neutral" else ()),
            ("found by", step["origin"]),
            ("on a bound", "; ".join(step["at_bounds"]) or "no"),
            *((f"family {f['family']}", f"{f['note']} (residual {f['residual']:.2g})")
              for f in step["special_family"]),
            ("guarantee", step["guarantee"])]


def _step_title(step: dict) -> str:
    key = step["step"]
    head = f"Step ({key})" if ":" not in key else (f"Step ({key[0]}), " + key.split(":", 1)[1].replace("-", " "))
    return f"{head}: {step['title']}"


#: The rows of each step's table, by the step's key (its part before ``:``).
_STEP_ROWS = {"a": _rows_a, "b": _rows_b, "c": _rows_c, "d": _rows_d}


def optimize_step_tables(report: dict) -> list[Table]:
    """One table per step of the procedure (a), (b), (c) both variants, (d), (e), the search and the answer."""
    tables = []
    for step in report["steps"]:
        key, title = step["step"], _step_title(step)
        rows = _STEP_ROWS.get(key.split(":")[0])
        if rows is not None:
            tables.append(_optimize_step_table(title, rows(step)))
            continue
        if key == "e:final":
            tables.append(optimize_search_table(report))
            tables.append(_optimize_step_table(title, _rows_final(report, step)))
        if step["specs"]:
            tables.append(_optimize_specs_table(title if key == "e" else "Step (e): the answer's specifications",
                                                step["specs"]))
    return tables


def optimize_search_table(report: dict) -> Table:
    """What step (e)'s global search evaluated and the best design of each stage."""
    search = report["search"]
    if search["method"] == "grid":
        grid = search["grid"]
        names = {"s": "alpha + beta", "f": "splits"}
        axes = " x ".join(f"{axis['points']} {names.get(name, name)}" for name, axis in grid["axes"].items())
        rows = [("grid", f"{grid['designs']:,} designs ({axes})"),
                ("neutral-pose checks", f"{grid['cells_passing_neutral']:,} of {grid['usable_cells']:,} usable cells "
                                        f"pass"),
                ("full spec evaluations", f"{grid['full_evaluations']:,} (budget {grid['budget']:,}"
                                          + ("; exhausted" if grid["budget_exhausted"] else "") + ")")]
        stage_label = "best feasible grid design"
    else:
        evolution = search["evolution"]
        rows = [("differential evolution", f"{evolution['evaluations']:,} designs in {evolution['generations']} "
                                           f"generations of {evolution['population']} (budget "
                                           f"{evolution['budget']:,}, seed {evolution['seed']})"),
                ("stopped", evolution["message"])]
        stage_label = "best feasible design of the evolution"
    rows.insert(0, ("minimised", f"{report['objective']}: {report['objective_label']}"
                                 + (f" ({report['objective_about']})" if report["objective_about"] else "")))
    refinement = search["refinement"]
    stopped = sum(start.get("stopped") is not None for start in refinement["starts"])
    rows += [("refinement", f"{len(refinement['starts'])} starts, {refinement['evaluations']:,} "
                            f"designs ({refinement['minimizer']})"
                            + (f"; {stopped} stopped early" if stopped else "")),
             ("designs evaluated", f"{search['designs_evaluated']:,}")]
    for stage, label in (("procedure", "best of the start and steps (c), (d)"), ("global", stage_label),
                         ("refinement", "best of the refinement"), ("final", "answer")):
        best = search["best"][stage]
        if best is None:
            rows.append((label, "-"))
            continue
        verdict = "every spec met" if best["violation"] == 0 else f"violation {best['violation']:.3g}"
        value = _optimize_theta(best["theta_deg"]) if report["objective"] == "neutral" else (
            f"{report['objective']} {_optimize_theta(best['objective_deg'])}, theta {_optimize_theta(best['theta_deg'])}")
        rows.append((label, f"{value} ({verdict}); {_optimize_point(best['point'])}"))
    return _optimize_step_table("Step (e): global search", rows)


def optimize_before_after_table(report: dict) -> Table:
    """Every design parameter, theta, delta, each part's theta and each spec, start vs final."""
    start, final = report["start"], report["final"]
    table = Table(title=f"{literal(report['name'])}: before and after", title_justify="left")
    for column in ("", "start", "final", "change"):
        table.add_column(column, justify="left" if column == "" else "right")
    for key in _OPTIMIZE_KEYS:
        a, b = start["design"][key], final["design"][key]
        table.add_row(key + (f" ({UNITS[key]})" if UNITS[key] else ""), f"{a:.6g}", f"{b:.6g}", f"{b - a:+.4g}")
    table.add_row("theta (eq. 17)", _optimize_theta(start["theta_deg"]), _optimize_theta(final["theta_deg"]),
                  f"{final['theta_deg'] - start['theta_deg']:+.4g} deg")
    table.add_row("delta (eq. 4)", f"{start['delta']:.6g}", f"{final['delta']:.6g}",
                  f"{final['delta'] - start['delta']:+.4g}")
    for part, value in start["theta_parts_deg"].items():
        table.add_row(f"theta, {part} alone", _optimize_theta(value), _optimize_theta(final["theta_parts_deg"][part]), "")
    for name, measure in report["measures"].items():
        if name == "neutral":
            continue
        a, b = measure["start_deg"], measure["final_deg"]
        table.add_row(f"{name}{' (minimised)' if name == report['objective'] else ''}", _optimize_theta(a),
                      _optimize_theta(b), "" if a is None or b is None else f"{b - a:+.4g} deg")
    for name, entry in start["specs"].items():
        if entry["required"] is None:
            continue
        after = final["specs"][name]
        sense = ">=" if entry["sense"] == "at least" else "<="

        def cell(e):
            verdict = "[green]pass[/]" if e["ok"] else "[bold red]FAIL[/]"
            return f"{_number(e['value'], 5)} {verdict}"

        table.add_row(f"{name} ({sense} {entry['required']:.4g})", cell(entry), cell(after), "")
    table.caption = report["verdict"] + (f"; at their limit: {', '.join(report['binding'])}" if report["binding"] else "")
    return table


def _robust_rows(robust: dict) -> list:
    rows = []
    for key, label in (("workspace_max_deg", "theta, worst over the workspace"),
                       ("workspace_mean_deg", "theta, mean over the workspace"),
                       ("weights_median_deg", "theta, median over joint weights"),
                       ("weights_p90_deg", "theta, 90th percentile over joint weights")):
        if key.startswith("workspace") and not robust["workspace_given"]:
            continue
        rows.append((label, f"{_optimize_theta(robust[key])} (start {_optimize_theta(robust['start'][key])})"))
    if not robust["workspace_given"]:
        rows.append(("workspace", robust["workspace_about"]))
    rows.append(("joint weights", robust["weights_about"]))
    return rows


def optimize_answer_table(report: dict) -> Table:
    """The answer block: the verdict, theta against the threshold, what each binding spec costs, how
    robust theta is, and, when nothing is feasible, the failing specs and the best compromise."""
    answer = report["answer"]
    rows = [("verdict", answer["verdict"]),
            ("theta", f"{_optimize_theta(answer['theta_deg'])} (threshold {answer['threshold_deg']:g} deg: "
                      + ("decoupled" if answer["decoupled"] else "not decoupled") + ")"),
            ("every spec met", "yes" if answer["feasible"] else f"no (total violation {answer['violation']:.4g})")]
    rows += [("binding: " + entry["spec"], entry["words"]) for entry in answer["binding"]]
    if answer["no_spec_binds"]:
        rows.append(("binding", answer["no_spec_binds"]))
    rows += [("failing: " + f["spec"], f"{_number(f['value'], 5)} vs {f['limit']:.4g}"
              + ("" if f["shortfall"] is None else f" (short by {100 * f['shortfall']:.3g} %)"))
             for f in answer["failing"]]
    lowest = answer["least_violation"]
    if lowest is not None:
        rows.append(("best compromise", lowest["words"] + "; " + _optimize_point(lowest["point"])))
    rows += [("dropping " + entry["spec"], entry["words"]) for entry in answer["feasible_without"]]
    rows += _robust_rows(answer["robustness"])
    return _optimize_step_table(f"{literal(report['name'])}: the answer", rows)


def optimize_tables(report: dict) -> list[Table]:
    head = [optimize_answer_table(report)] if "answer" in report else []
    return head + optimize_step_tables(report) + [optimize_before_after_table(report), map_files_table(report)]
