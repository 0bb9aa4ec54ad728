"""Plain-data report and the optimised config of ``sspm optimize`` (no rendering library here).

The optimised design is written as a copy of the input config's data (after ``--set``) with only
``geometry`` replaced, floats in full precision (``repr``), so ``sspm evaluate`` of the file gives
bit-identical numbers; the ``final`` report is computed from that very text, parsed back.
"""

from __future__ import annotations

import copy

import yaml

from ..config.schema import Config
from ..config.load import parse_yaml, validate_config
from ..config.text import visible
from ..model.design import FIXED_H
from ..studies.optimize import NEUTRAL_IN_STROKE, OptimizeRun
from .evaluate import evaluate_report

NEUTRAL_IN_STROKE_LABEL = "neutral strut length within limits.stroke"


def optimised_config_data(raw: dict, config: Config, point: dict) -> dict:
    """The input config's data with its geometry at ``point`` (r_b kept, r_a = n r_b, the held length
    kept) and the name ``<name> (optimised)``; every other section as given."""
    g = config.geometry
    held = "H" if g.constraint == FIXED_H else "L"
    data = copy.deepcopy(raw)
    data["name"] = f"{config.display_name} (optimised)"
    data["geometry"] = {"r_b": float(g.r_b), "r_a": float(point["n"] * g.r_b), "alpha": float(point["alpha"]),
                        "beta": float(point["beta"]), "h": float(point["h"]), "constraint": g.constraint,
                        held: float(getattr(g, held))}
    return data


class _Dumper(yaml.SafeDumper):
    """Sections as blocks, lists of numbers on one line (``inertia: [36.7, 40.0, 67.1]``)."""


_Dumper.add_representer(list, lambda dumper, value: dumper.represent_sequence(
    "tag:yaml.org,2002:seq", value, flow_style=True))


def optimised_config_text(data: dict, header: list[str]) -> str:
    """YAML text of ``data`` (PyYAML writes floats as ``repr``, which reads back exactly) under ``#``
    header lines."""
    body = yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=False, allow_unicode=True, width=100)
    return "".join(f"# {line}\n" for line in header) + body


def load_optimised(text: str, source: str) -> Config:
    """The optimised config from its YAML text, validated as ``sspm evaluate`` would load it."""
    return validate_config(parse_yaml(text, source), source)


def optimised_config(run: OptimizeRun, raw: dict, source: str, yaml_path) -> tuple[str, Config]:
    """The optimised design as a config: its YAML text (``raw``, the input's data after ``--set``, at
    the run's final point, under a header naming ``source`` and how to check the file at
    ``yaml_path``) and that text loaded back."""
    data = optimised_config_data(raw, run.config, run.final)
    # YAML comments: a name or path with a line break or control character must not end the comment
    header = [f"{visible(data['name'])}: written by sspm optimize from {visible(source)} (section 5.2, steps a-e).",
              f"Check it with: sspm evaluate {visible(yaml_path)}"]
    text = optimised_config_text(data, header)
    return text, load_optimised(text, str(yaml_path))


def spec_shortfalls(specs: dict) -> list[dict]:
    """The failing specs of a step's ``specs`` entry: name, value, required, relative margin."""
    return [{"spec": name, "label": NEUTRAL_IN_STROKE_LABEL if name == NEUTRAL_IN_STROKE else name,
             "value": entry["value"], "required": entry["required"], "margin": entry["margin"]}
            for name, entry in specs.items() if not entry["ok"]]


def optimize_report(run: OptimizeRun, start_report: dict, final_config: Config) -> dict:
    """The ``sspm optimize --json`` object (``files`` added by the caller)."""
    s = run.settings
    final_report = evaluate_report(final_config)
    last_specs = next((step["specs"] for step in reversed(run.steps) if "specs" in step), {})
    binding = [name for name, entry in last_specs.items()
               if entry["ok"] and entry["margin"] is not None and entry["margin"] < 1e-3]
    verdict = ("all specifications met" if run.specs_ok and last_specs else
               "no specifications given" if not last_specs else
               "no design met every specification: " + "; ".join(
                   f"{f['label']} {_format(f['value'])} vs required {_format(f['required'])} "
                   f"(margin {100 * f['margin']:.3g} %)" if f["margin"] is not None else
                   f"{f['label']} cannot be computed" for f in spec_shortfalls(last_specs)))
    tie_break = next(step["tie_break"] for step in run.steps if step["step"] == "d")
    return {
        "name": run.config.display_name,
        "limb": run.config.limb,
        "struts": run.config.struts,
        "constraint": run.config.geometry.constraint,
        "settings": {"h": s.h, "alpha_beta": list(s.alpha_beta), "bounds": {k: list(v) for k, v in s.bounds.items()},
                     "threshold_deg": s.threshold, "resolution": s.resolution, "tie_break": s.tie_break,
                     "tie_break_used": tie_break["quantity"], "minimizer": s.minimizer,
                     "grid_points": s.grid_points, "grid_splits": s.grid_splits,
                     "full_evaluations": s.full_evaluations, "refine_starts": s.refine_starts,
                     "free": list(s.free), "objective": s.objective,
                     "weight_samples": run.config.optimize.weight_samples,
                     "objective_evaluations": s.objective_evaluations},
        "start": start_report,
        "final": final_report,
        "theta_start_deg": start_report["theta_deg"],
        "theta_final_deg": final_report["theta_deg"],
        "objective": run.objective["name"],
        "objective_label": run.objective["label"],
        "objective_about": run.objective["about"],
        "objective_value_deg": run.objective["value_deg"],
        "measures": run.objective["measures"],
        "steps": run.steps,
        "search": run.search,
        "at_bounds": run.at_bounds,
        "special_family": run.special_family,
        "specs_ok": run.specs_ok,
        "failing": spec_shortfalls(last_specs),
        "binding": binding,
        "verdict": verdict,
        "seconds": run.seconds,
    }


def _format(value) -> str:
    return "-" if value is None else f"{value:.4g}"
