"""Plain-data report of ``sspm tradeoff`` and its words: each point's sentence (its limits, the optimum,
decoupled or not, what binds, or the least violation) with the ``sspm optimize`` guarantee of its
answer, the monotonicity statement and, along one spec, where the limit stops mattering."""

from __future__ import annotations

from ..model.specs import AT_LEAST, QUANTITY
from ..studies.tradeoff import TradeoffPoint, TradeoffResult
from .optimize import guarantee, optimised_config_data, optimised_config_text, spec_shortfalls


def limit_text(key: str, value: float) -> str:
    """``workspace_volume >= 0.3 m^3``."""
    quantity = QUANTITY[key]
    unit = f" {quantity.unit}" if quantity.unit else ""
    return f"{key} {'>=' if quantity.sense == AT_LEAST else '<='} {value:.6g}{unit}"


def _limits_text(limits: dict) -> str:
    return ", ".join(limit_text(key, value) for key, value in limits.items())


def point_sentence(point: TradeoffPoint, threshold: float) -> str:
    """What one point's optimum is, in words."""
    head = f"with {_limits_text(point.limits)}"
    if not point.feasible:
        short = "; ".join(f"{f['label']} {f['value']:.4g} vs required {f['required']:.4g}" if f["value"] is not None
                          else f"{f['label']} cannot be computed" for f in spec_shortfalls(point.specs))
        return (f"{head}: no design meets every spec; the least violation is {point.violation:.4g} "
                f"({short}), at theta {point.theta_deg:.4g} deg")
    coupled = "decoupled" if point.decoupled else "not decoupled"
    binds = ", ".join(point.binding) or "nothing"
    return (f"{head}: the best design has theta {point.theta_deg:.4g} deg ({coupled}: the threshold is "
            f"{threshold:g} deg); binding: {binds}")


def monotonicity_statement(result: TradeoffResult) -> str:
    """Whether a looser limit ever gave a worse optimum, in words."""
    if result.monotone:
        return (f"monotone: no looser limit gives a worse optimum (every pair of the {len(result.points)} points "
                f"checked; every design evaluated for any point is a candidate of every point)")
    first = result.breaks[0]
    return (f"NOT monotone at {len(result.breaks)} pair(s): e.g. {_limits_text(first['looser'])} gives "
            f"{first['looser_deg']} deg, worse than {_limits_text(first['tighter'])} with {first['tighter_deg']} deg")


def flat_statement(result: TradeoffResult) -> str | None:
    """Along one spec: the loosest limits at which the spec does not bind (theta stays at the loosest
    point's optimum), and the first limit at which nothing is feasible."""
    if len(result.axes) != 1:
        return None
    axis = result.axes[0]
    ordered = sorted(result.points, key=lambda p: p.limits[axis.key], reverse=not axis.at_least)
    words = []
    flat = [p for p in ordered if p.feasible and axis.key not in p.binding]
    if flat and flat[0] is ordered[0]:
        run = [p for p in ordered[:len(flat)] if p in flat]
        side = "below" if axis.at_least else "above"
        unit = f" {QUANTITY[axis.key].unit}" if QUANTITY[axis.key].unit else ""
        words.append(f"at and {side} {run[-1].limits[axis.key]:.6g}{unit}, {axis.key} does not bind: theta* stays "
                     f"{run[0].theta_deg:.4g} deg ({_binding_words(run[0].binding)})")
    infeasible = [p for p in ordered if not p.feasible]
    if infeasible:
        words.append(f"from {limit_text(axis.key, infeasible[0].limits[axis.key])} no design meets every spec")
    return "; ".join(words) or None


def point_yaml(point: TradeoffPoint, raw: dict, source: str, index: int) -> str:
    """The point's optimised design as a config: the input's data with its geometry at the answer and
    the point's limits in ``specs``."""
    data = optimised_config_data(raw, point.run.config, point.design.point)
    specs = dict(data.get("specs") or {})
    for key, value in point.limits.items():
        head, _, axis = key.partition(".")
        if axis:
            specs[head] = dict(specs.get(head) or {}) | {axis: value}
        else:
            specs[key] = value
    data["specs"] = specs
    data["name"] = f"{point.run.config.display_name} (tradeoff point {index}: {_limits_text(point.limits)})"
    header = [f"written by sspm tradeoff from {source}: the sspm optimize answer with {_limits_text(point.limits)}."]
    return optimised_config_text(data, header)


def tradeoff_report(result: TradeoffResult) -> dict:
    """The ``sspm tradeoff --json`` object (``files`` added by the caller)."""
    report = result.to_dict()
    for entry, point in zip(report["points"], result.points):
        entry["sentence"] = point_sentence(point, result.threshold_deg)
        entry["guarantee"] = guarantee(point.run)
    report["labels"] = {axis.key: f"{QUANTITY[axis.key].label} limit" + (f" ({QUANTITY[axis.key].unit})"
                                                                      if QUANTITY[axis.key].unit else "")
                        for axis in result.axes}
    report["monotonicity"] = monotonicity_statement(result)
    report["summary"] = flat_statement(result)
    report["feasible_points"] = sum(1 for point in result.points if point.feasible)
    return report


def _binding_words(binding) -> str:
    """'nothing binds', 'strut_clearance binds', 'a and b bind'."""
    if not binding:
        return "nothing binds"
    return f"{', '.join(binding)} {'binds' if len(binding) == 1 else 'bind'}"
