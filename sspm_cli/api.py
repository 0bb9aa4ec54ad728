"""The Python API: configs in, typed study results out, with typed arguments (see ``sspm_cli.__all__``).

Each function is a thin door onto a study; the CLI uses the same studies.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from .config.arguments import check_bool, check_callable, check_pair, check_params, check_ranges, check_resolution
from .config.schema import Config
from .config.text import shown
from .studies.evaluate import ConfigEvaluation, evaluate_config
from .studies.maps import MapResult
from .studies.optimize import OptimizeResult
from .studies.tolerance import DEFAULT_SAMPLES, MAX_SAMPLES, ToleranceRun


def _check_config(config: Any, argument: str = "config") -> Any:
    """``config`` must be a :class:`~sspm_cli.config.schema.Config`."""
    if not isinstance(config, Config):
        hint = (f"; load it first: sspm.load_config({shown(str(config), 80)})" if isinstance(config, (str, os.PathLike))
                else "; build one with sspm.load_config(...)")
        raise TypeError(f"{argument}: a Config, got {type(config).__name__} {shown(config, 80)}{hint}")
    return config


def evaluate(config: Config, normalization: str = "stiffness") -> ConfigEvaluation:
    """Evaluate one design: its matrices, modes, coupling indices and specifications.

    Parameters
    ----------
    config : Config
        From :func:`~sspm_cli.load_config` (or :meth:`Config.replace`).
    normalization : {"stiffness", "mass"}
        How the modes are normalised (``U^T K U = k I`` or ``U^T M U = I``); theta does not depend on it.

    Returns
    -------
    ConfigEvaluation
        Built from the model's results; the ``sspm evaluate --json`` object is made from it
        (:func:`sspm_cli.reports.evaluate.evaluation_report`).
    """
    _check_config(config)
    if not isinstance(normalization, str) or normalization not in ("stiffness", "mass"):
        raise ValueError(f"normalization: 'stiffness' or 'mass', got {normalization!r}")
    return evaluate_config(config, normalization)


def coupling_map(config: Config, params: Sequence[str] = ("n", "h"),
                 ranges: Mapping[str, tuple[float, float]] | None = None,
                 resolution: int | tuple[int, ...] = 201, parts: bool = False,
                 progress: Callable[[int, int], None] | None = None) -> MapResult:
    """theta over a grid of one or two design parameters (the paper's Figs. 3-8).

    Parameters
    ----------
    config : Config
        The design; every parameter not mapped keeps its value.
    params : sequence of str
        One or two of ``n``, ``r_a``, ``r_b``, ``alpha``, ``beta``, ``h``, the held length (``H``
        or ``L``), ``mass``, ``Ixx``, ``Iyy``, ``Izz``.
    ranges : mapping of str to (float, float), optional
        ``{name: (low, high)}`` (two finite numbers each); the default ranges are the paper's where it has one.
    resolution : int or tuple of int
        Points per axis (each >= 2).
    parts : bool
        Also theta of each joint part's damping alone.
    progress : callable, optional
        ``progress(done, total)`` after each batch of grid points.

    Raises
    ------
    TypeError, ValueError, ConfigError
        An argument of the wrong type or value, named in the message (``resolution: ...``).

    Returns
    -------
    MapResult
        ``theta_deg`` over the grid (``axes``), the mask ``reason`` and the ranges; ``refined`` the
        refined optimum (``refined.theta_deg``, ``refined.point``; computed on first use).
    """
    from .studies.maps import coupling_map as study

    _check_config(config)
    return study(config, check_params(params), check_ranges(ranges), check_resolution(resolution),
                 check_bool(parts, "parts"), progress=check_callable(progress, "progress"))


def optimize(config: Config, progress: Callable[[str], None] | None = None) -> OptimizeResult:
    """The paper's design procedure (section 5.2, steps a-e) with the config's ``optimize`` section.

    Parameters
    ----------
    config : Config
        The starting design and the ``optimize``, ``limits`` and ``specs`` sections.
    progress : callable, optional
        Called with one line of text per step.

    Returns
    -------
    OptimizeResult
        The steps by key (``run.steps["d"]``, ``run.steps["e:final"]``), the maps, the answer
        (``run.final``: its parameters, ``theta_deg``, margins and ``config``, a ``Config`` to
        evaluate or save), the search, whether every specification is met (``run.specs_ok``);
        ``run.to_dict()`` is the plain data of ``sspm optimize --json``.
    """
    from .studies.optimize import run_optimize

    return run_optimize(_check_config(config), progress=check_callable(progress, "progress"))


def tolerance(config: Config, samples: int = DEFAULT_SAMPLES, seed: int = 0, weights: str | None = None,
              weight_range: tuple[float, float] | None = None,
              progress: Callable[[int, int], None] | None = None) -> ToleranceRun:
    """theta for random joint weights and, with a ``tolerance`` section, random build and payload
    perturbations (the paper's Fig. 9).

    Parameters
    ----------
    config : Config
        The design and its ``tolerance`` section.
    samples : int
        Number of random samples, 1 to 20 000 000.
    seed : int
        Random seed (>= 0); the same seed gives the same samples.
    weights : {"uniform", "loguniform"}, optional
        How each free joint weight is drawn.  Without ``weights`` and ``weight_range``: the config's
        ``tolerance.weights``, else uniform on (0, 1).
    weight_range : (float, float), optional
        Range of the weights; default (0, 1) for uniform, (0.01, 1) for loguniform.
    progress : callable, optional
        ``progress(done, total)`` after each block of samples.

    Returns
    -------
    ToleranceRun
        ``theta_deg`` and ``status`` of every sample; ``run.summary(threshold_deg)`` gives the share
        at or below a threshold with its 95 % interval (a ``ToleranceSummary``: ``fraction_below``,
        ``fraction_below_ci95``, ``stats``, ``worst``).
    """
    from .studies.tolerance import Draws, chosen_weight_sampling, run_tolerance

    _check_config(config)
    check_callable(progress, "progress")
    if weights is not None and not isinstance(weights, str):
        raise TypeError(f"weights: 'uniform' or 'loguniform', got {type(weights).__name__}")
    if weight_range is not None:
        weight_range = check_pair(weight_range, "weight_range")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or not 1 <= samples <= MAX_SAMPLES:
        raise ValueError(f"samples: an integer from 1 to {MAX_SAMPLES}, got {samples!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed: an integer >= 0, got {seed!r}")
    return run_tolerance(config, chosen_weight_sampling(config, weights, weight_range), config.tolerance,
                         Draws(int(samples), int(seed)), progress=progress)
