"""sspm: modal-space decoupled design of symmetric spatial parallel mechanisms.

The Python API::

    import sspm_cli as sspm
    cfg = sspm.load_config("case_a", {"geometry.alpha": 0.0, "geometry.beta": 0.0})
    r = sspm.evaluate(cfg)                       # r.theta_deg, r.delta, r.D, r.modes, ...
    m = sspm.coupling_map(cfg, params=("n", "h"), resolution=201)   # m.theta_deg, m.refined.theta_deg, ...
    run = sspm.optimize(cfg)
    t = sspm.tolerance(cfg, samples=1000)
    sspm.export_mjcf(cfg, "case_a.xml")          # the mechanism as a MuJoCo model (docs/commands/export.md)
    f = sspm.tradeoff(cfg, spec="workspace_volume", values=[0.2, 0.3])   # f.points[0].theta_deg, ...

Subpackages, each importing only those above it: ``model`` (the physics, numpy and scipy only),
``config``, ``studies``, ``reports``, ``render`` and ``cli``. Model notes: docs/model.md.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ._version import __version__

#: Public name -> the module it lives in; imported on first use, so ``import sspm_cli`` (and the
#: ``sspm`` command) stay fast.
_EXPORTS = {
    "Config": "sspm_cli.config.schema",
    "ConfigError": "sspm_cli.errors",
    "load_config": "sspm_cli.config.load",
    "bundled_configs": "sspm_cli.config.load",
    "design_from_config": "sspm_cli.config.resolve",
    "ConfigEvaluation": "sspm_cli.studies.evaluate",
    "evaluate": "sspm_cli.api",
    "coupling_map": "sspm_cli.api",
    "optimize": "sspm_cli.api",
    "tolerance": "sspm_cli.api",
    "export_mjcf": "sspm_cli.api",
    "MapResult": "sspm_cli.studies.maps",
    "OptimizeResult": "sspm_cli.studies.optimize",
    "OptimizeRun": "sspm_cli.studies.optimize",
    "ToleranceRun": "sspm_cli.studies.tolerance",
    "tradeoff": "sspm_cli.api",
    "TradeoffResult": "sspm_cli.studies.tradeoff",
}

__all__ = ["Config", "ConfigError", "ConfigEvaluation", "MapResult", "OptimizeResult", "OptimizeRun", "ToleranceRun",
           "TradeoffResult", "__version__", "bundled_configs", "coupling_map", "design_from_config", "evaluate",
           "export_mjcf", "load_config", "optimize", "tolerance", "tradeoff"]

if TYPE_CHECKING:
    from .api import coupling_map, evaluate, export_mjcf, optimize, tolerance, tradeoff
    from .config.load import bundled_configs, load_config
    from .config.resolve import design_from_config
    from .config.schema import Config
    from .errors import ConfigError
    from .studies.evaluate import ConfigEvaluation
    from .studies.maps import MapResult
    from .studies.optimize import OptimizeResult, OptimizeRun
    from .studies.tolerance import ToleranceRun
    from .studies.tradeoff import TradeoffResult


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'sspm_cli' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
