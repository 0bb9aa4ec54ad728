"""Plain-data report of step (e) (the ``specs`` and ``specs_summary`` keys of ``sspm evaluate --json``).

Joins a validated config's ``limits`` and ``specs`` sections to :func:`sspm_cli.model.specs.evaluate_specs`.
No rendering library here, so that tables and JSON show the same numbers.
"""

from __future__ import annotations

from ..config.schema import Config
from ..config.resolve import config_specs
from ..model.specs import QUANTITIES, SpecEvaluation
from ..plain_data import finite_or_none


def specs_report(config: Config, evaluation: SpecEvaluation | None = None, index: int = 0) -> dict:
    """``{"specs": {name: {value, required, ok, sense, unit, pose, limited_by}}, "specs_summary": {...}}``.

    ``required`` and ``ok`` are ``None`` for a quantity without a spec; ``value`` is ``None`` (and
    ``note`` names the limits) for one that needs limits the config does not give.  ``pose`` is the
    pose vector ``[x, y, z, rx, ry, rz]`` (m, rad: a rotation vector) that limits the quantity.
    """
    e = config_specs(config) if evaluation is None else evaluation
    specs = {}
    for q in QUANTITIES:
        required = e.required.get(q.name)
        entry = {"value": finite_or_none(e.values[q.name][index]), "required": required,
                 "ok": bool(e.ok(q.name)[index]) if required is not None else None,
                 "sense": q.sense, "unit": q.unit}
        if q.name in e.missing:
            entry["note"] = "needs " + " and ".join(f"limits.{key}" for key in e.missing[q.name])
            entry["pose"], entry["limited_by"] = None, None
        else:
            pose = e.poses[q.name][index] + 0.0  # + 0.0: no negative zeros in the output
            entry["pose"] = [float(x) for x in pose]
            entry["limited_by"] = e.describe(q.name, index)
            if "mean_deg" in e.causes.get(q.name, {}):  # coupling over the workspace: its mean too
                entry["mean"] = finite_or_none(e.causes[q.name]["mean_deg"][index])
        specs[q.name] = entry
    limits = e.limits
    workspace = {
        "limits": {
            "stroke": None if limits is None else [float(limits.stroke_min[index]), float(limits.stroke_max[index])],
            "joint_angle": None if limits is None else limits.joint_angle,
            "strut_diameter": e.strut_diameter,
            "characteristic_length": float(e.characteristic_length[index]),
        },
        "passed": bool(e.passed[index]) if e.required else None,
        "failed": [name for name in e.required if not e.ok(name)[index]],
    }
    if e.workspace is not None:
        w = e.workspace
        workspace |= {"volume_error": float(w.volume_error[index]), "unreached_volume": float(w.unreached_volume[index]),
                      "star_shaped": bool(w.star_shaped[index]), "directions": w.directions,
                      "samples": e.samples.count}
    return {"specs": specs, "specs_summary": workspace}
