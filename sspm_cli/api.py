"""The Python API: configs in, typed study results out, with typed arguments (see ``sspm_cli.__all__``).

Each function is a thin door onto a study; the CLI uses the same studies.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .config.arguments import check_bool, check_callable, check_pair, check_params, check_ranges, check_resolution
from .config.schema import Config
from .config.text import shown
from .studies.evaluate import ConfigEvaluation, evaluate_config
from .studies.maps import MapResult
from .studies.optimize import OptimizeResult
from .studies.tradeoff.result import TradeoffResult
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


def export_mjcf(config: Config, path: str | Path, strut_mass: float | None = None, actuators: bool = False) -> Path:
    """Write the design as a MuJoCo model (MJCF text; MuJoCo itself is not needed to write it).

    Parameters
    ----------
    config : Config
        The design; its ``legs.stiffness`` is required (the struts' axial stiffness).
    path : str or Path
        The ``.xml`` file to write (its folder must exist).
    strut_mass : float, optional
        The mass of each strut in kg (> 0); default: small enough that the task-space mass matrix
        changes by at most 5e-4 relative (the file's comments state the bound).
    actuators : bool
        Add a force actuator (N) on every strut's slide, ready for a controller.

    Returns
    -------
    Path
        The file written: the base, the payload as a free body, each leg a chain of the limb type's joints
        with the damping weights w1..w5 and the strut stiffness, welded to the payload (docs/commands/export.md).
    """
    from .render.mjcf_files import mjcf_text
    from .render.output import write_text
    from .studies.mjcf import mjcf_model

    model = mjcf_model(_check_config(config), strut_mass, actuators)
    return write_text(Path(path), mjcf_text(model))


def tradeoff(config: Config, spec: str | Sequence[str], values: Sequence[float] | Sequence[Sequence[float]],
             progress: Callable[[str], None] | None = None, client=None) -> TradeoffResult:
    """The optimal front: the answer of :func:`optimize` at every limit of one spec (or every pair of
    limits of two), every other spec unchanged, the work shared between the points.

    Parameters
    ----------
    config : Config
        The design and its ``optimize``, ``limits`` and ``specs`` sections (``optimize.search: grid``).
    spec : str or (str, str)
        A spec with a limit (``workspace_volume``, ``strut_clearance``, ``excursions.rz``, ...; the
        names of ``sspm sweep --specs``), or two of them for a grid of limits.
    values : sequence of float, or two of them
        The limits (> 0) of ``spec``; with two specs, one sequence each.
    progress : callable, optional
        Called with one line of text per stage.
    client : dask.distributed.Client, optional
        Run the points' refinements as tasks on this cluster (the loosest point first, here, then
        every other point at once, each warm-started from the loosest answer); default: in this
        process, each point warm-started from the answers of the looser points before it.

    Returns
    -------
    TradeoffResult
        ``points``: each point's ``limits``, ``theta_deg``, ``feasible``, ``decoupled``, ``violation``,
        ``binding`` and ``run`` (the whole :class:`OptimizeResult` at those limits, ``run.final.config``
        its design); ``monotone`` and ``breaks``: whether a looser limit ever gave a worse optimum;
        ``to_dict()`` is the plain data of ``sspm tradeoff --json``.
    """
    from .errors import InputError
    from .studies.tradeoff import limit_axis, run_tradeoff
    from .studies.tradeoff.parallel import refine_on

    config, progress = _check_config(config), check_callable(progress, "progress")
    specs = (spec,) if isinstance(spec, str) else tuple(spec)
    lists = (values,) if isinstance(spec, str) else tuple(values)  # type: ignore[arg-type]
    if not 1 <= len(specs) <= 2 or len(lists) != len(specs) or len(set(specs)) != len(specs):
        raise InputError("spec", "give one spec name, or two different ones with one list of values each")
    axes = tuple(limit_axis(config, key, np.atleast_1d(np.asarray(limits, dtype=float)).tolist())
                 for key, limits in zip(specs, lists))
    return run_tradeoff(config, axes, progress=progress, pool=None if client is None else refine_on(client))
