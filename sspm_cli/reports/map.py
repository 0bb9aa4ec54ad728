"""The ``sspm map --json`` object, made from a :class:`~sspm_cli.studies.maps.MapResult`: the grid, the
config's own point, the refined optimum, the acceptable region and the notes that say how to read it.
"""

from __future__ import annotations

from ..model.joints import PARTS
from ..studies.map_space import PARAMETERS, POSE_PARAMETERS, config_point
from ..studies.map_optimum import AlphaBetaLine, RefinedOptimum
from ..studies.maps import MapResult, acceptable_region, optimum_at_edge

EQUAL_INERTIA_NOTE = ("Ixx = Iyy: the (y, rx) and (x, ry) blocks are alike, both off-diagonal pairs of D vanish "
                      "together and theta = 0 along whole curves (the valleys): the refined optimum is one point "
                      "of many")
ALPHA_BETA_NOTE = ("theta depends on alpha and beta only through alpha + beta (docs/model.md, the alpha + beta "
                   "theorem): the map is constant along alpha + beta = const and its optimum is the line "
                   "alpha + beta = s*, not a point")


POSE_MAP_NOTE = ("theta on the model at a moved pose (docs/model.md); points outside the stroke or joint limits are "
                 "masked; 'largest' is the largest theta inside them")
POSE_MAP_NO_LIMITS_NOTE = ("theta on the model at a moved pose (docs/model.md); the config gives no limits.stroke, so no "
                           "pose is masked")


def point_noun(params) -> str:
    """What a map's grid points are, for its table and figure: ``poses`` over pose coordinates only,
    ``points`` over a pose coordinate and a design parameter, else ``designs``."""
    poses = [name in POSE_PARAMETERS for name in params]
    return "poses" if all(poses) else "points" if any(poses) else "designs"


def neutral_label(params) -> str:
    """The name of the white point of a map of ``params``: the config's design, on a map over poses at
    its neutral pose."""
    poses = [name in POSE_PARAMETERS for name in params]
    return "neutral pose" if all(poses) else "config, neutral pose" if any(poses) else "config"


def map_report(result: MapResult, threshold_deg: float) -> dict:
    """The plain-data summary of a map (the ``sspm map --json`` object, ``files`` added by the caller),
    with its refined optimum (:attr:`~sspm_cli.studies.maps.MapResult.refined`)."""
    config, best = result.config, result.refined
    point = config_point(config)
    config_values = {name: point[name] for name in result.params}
    at_config = result.at_config
    assert at_config.theta_parts_deg is not None  # evaluated with parts
    inside = all(low <= config_values[name] <= high for name, (low, high) in zip(result.params, result.ranges))
    line = set(result.params) == {"alpha", "beta"}
    ixx, iyy, _ = config.payload.inertia
    equal_inertia = ixx == iyy and not {"Ixx", "Iyy"} & set(result.params)
    report = {
        "name": config.display_name,
        "limb": config.limb,
        "struts": config.struts,
        "constraint": config.geometry.constraint,
        "params": list(result.params),
        "units": {name: PARAMETERS[name].plain_unit for name in result.params},
        "ranges": {name: list(r) for name, r in zip(result.params, result.ranges)},
        "resolution": list(result.resolution),
        "points": result.points,
        "threshold_deg": threshold_deg,
        "theta_at_config_deg": float(at_config.theta_deg[0]),
        "theta_parts_at_config_deg": {part: float(at_config.theta_parts_deg[0, k]) for k, part in enumerate(PARTS)},
        "config_point": config_values | {"inside_map": inside},
        "grid_best": None if best is None else best.grid_point | {"theta_deg": best.grid_theta_deg},
        "best": None if best is None else optimum_entry(result, best),
        "optimum_is_line": line,
        "alpha_plus_beta_line": line_entry(best.line) if (line and best and best.line) else None,
        "zero_curves": equal_inertia,
        "note": "; ".join(note for note, applies in ((ALPHA_BETA_NOTE, line), (EQUAL_INERTIA_NOTE, equal_inertia))
                          if applies) or None,
        "masked": result.masked,
        "masked_by_reason": result.masked_by_reason(),
        "seconds": result.seconds,
        "designs_per_second": result.points / result.seconds if result.seconds > 0 else None,
    }
    report |= acceptable_region(result, threshold_deg)
    report["largest"] = None
    largest = result.largest_index()
    if set(result.params) & set(POSE_PARAMETERS) and largest is not None:
        report["largest"] = result.point(largest) | {"theta_deg": float(result.theta_deg[largest])}
        pose_note = POSE_MAP_NOTE if config.limits.stroke is not None else POSE_MAP_NO_LIMITS_NOTE
        report["note"] = f"{report['note']}; {pose_note}" if report["note"] else pose_note
    return report


def optimum_entry(result: MapResult, best: RefinedOptimum) -> dict:
    """The report's ``best``: the refined optimum's point and theta (an (alpha, beta) map: and s*), and the
    ends of the ranges it lies on."""
    line = set(result.params) == {"alpha", "beta"}
    return (dict(best.point) | {"theta_deg": best.theta_deg}
            | ({"alpha_plus_beta": best.alpha_plus_beta} if line else {})
            | {"at_edge": optimum_at_edge(result, best)})


def line_entry(line: AlphaBetaLine) -> dict:
    """The report's ``alpha_plus_beta_line``: s* and the line's two ends inside the box."""
    return {"alpha_plus_beta": line.alpha_plus_beta, "from": dict(line.start), "to": dict(line.end)}
