"""The objectives step (e) of ``sspm optimize`` can minimise (``optimize.objective``): one record each.

- ``neutral``: theta (eq. 17) at the neutral pose, the paper's measure.
- ``workspace_max``, ``workspace_mean``: the largest and the mean theta over the step (e) workspace
  samples (:func:`sspm_cli.model.specs.workspace_samples`, the samples of the
  ``coupling_over_workspace`` spec; the mean volume-weighted,
  :func:`sspm_cli.model.pose_coupling.workspace_coupling`).  The neutral pose is one of the samples,
  so theta at neutral is a lower bound of the largest.
- ``weights_p90``: the 90th percentile (numpy's linear interpolation, as ``sspm tolerance``) of theta at
  the neutral pose over draws of the joint weights (``tolerance.weights``, drawn once and shared by
  every design: common random numbers, so the objective is a deterministic function of the design).
  Like theta it depends on n, h and alpha + beta only (the alpha + beta theorem holds for every part
  ``C_j``, so for any weights).

Every measure takes a batch of designs and :class:`ObjectiveInputs` and returns (N,) values in
degrees, NaN where the measure is undefined (an invalid design, a neutral pose outside the stroke).
The config's allowed ``optimize.objective`` values and what each needs come from :data:`OBJECTIVES`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .design import Design
from .epigraph import usable_theta_deg
from .evaluate import evaluate, theta_for_weights
from .pose_coupling import workspace_coupling
from .specs import PATH_FRACTIONS, SAMPLE_POLAR, SAMPLE_RADIAL, SpecEvaluation, WorkspaceSamples
from .workspace import MotionLimits, sphere_rule

#: The percentile of ``weights_p90``.
PERCENTILE = 90.0
#: Designs x draws combined at once by :func:`weights_p90_deg` (about 8 MB of arrays).
PERCENTILE_BUDGET = 100_000


@dataclass(frozen=True)
class ObjectiveInputs:
    """What a measure may need besides the designs: the motion limits of the batch (a workspace
    objective), its workspace samples (computed from the limits when None) and the effective weight
    draws (S, 5) of ``weights_p90``."""

    limits: MotionLimits | None = None
    samples: WorkspaceSamples | None = None
    weights: np.ndarray | None = None


def neutral_deg(design: Design, inputs: ObjectiveInputs) -> np.ndarray:
    """theta (deg) at the neutral pose, NaN where the design is invalid or K singular."""
    return usable_theta_deg(design)[0]


def weights_p90_deg(design: Design, inputs: ObjectiveInputs) -> np.ndarray:
    """The :data:`PERCENTILE` th percentile of theta (deg) over the weight draws, in chunks of designs
    (bounded memory)."""
    weights = inputs.weights
    assert weights is not None  # weights_p90 needs tolerance.weights (the config check)
    chunk = max(1, PERCENTILE_BUDGET // weights.shape[0])
    parts = []
    for start in range(0, design.size, chunk):
        part = design if design.size <= chunk else design.take(slice(start, start + chunk))
        theta = np.degrees(theta_for_weights(evaluate(part, parts=True), weights))
        parts.append(np.percentile(theta, PERCENTILE, axis=-1))
    return np.concatenate(parts)


def workspace_max_deg(design: Design, inputs: ObjectiveInputs) -> np.ndarray:
    """The largest theta (deg) over the workspace samples."""
    assert inputs.limits is not None  # a workspace objective needs limits.stroke (the config check)
    return workspace_coupling(design, inputs.limits, inputs.samples).max_deg


def workspace_mean_deg(design: Design, inputs: ObjectiveInputs) -> np.ndarray:
    """The volume-weighted mean theta (deg) over the workspace samples."""
    assert inputs.limits is not None  # a workspace objective needs limits.stroke (the config check)
    return workspace_coupling(design, inputs.limits, inputs.samples).mean_deg


def _spec_max_deg(evaluation: SpecEvaluation) -> np.ndarray:
    return evaluation.values["coupling_over_workspace"]


def _spec_mean_deg(evaluation: SpecEvaluation) -> np.ndarray:
    return evaluation.causes["coupling_over_workspace"]["mean_deg"]


@dataclass(frozen=True)
class Objective:
    """One of :data:`OBJECTIVES`: its name, words for tables and sentences, what it needs of the config,
    what it depends on, and its measure."""

    name: str
    label: str                 # "largest theta over the workspace samples"
    short: str                 # a column heading: "workspace max"
    needs: str | None          # the config entry it cannot do without ("limits.stroke"), or None
    split_free: bool           # depends on n, h and alpha + beta only (not on the split of alpha + beta)
    workspace: bool            # needs the step (e) workspace samples
    measure: Callable[[Design, ObjectiveInputs], np.ndarray]
    #: this objective read off a spec evaluation that has the ``coupling_over_workspace`` spec (which
    #: took theta at every workspace sample already), if it can be
    from_specs: Callable[[SpecEvaluation], np.ndarray] | None = None
    #: theta at the neutral pose is a lower bound of it (the neutral pose is one of its samples)
    bounded_by_neutral: bool = False
    #: it is theta at neutral, so the refinement minimises it on the smooth epigraph of eq. 17's two
    #: blocks (:mod:`sspm_cli.model.epigraph`); any other objective is minimised as it is
    epigraph: bool = False


OBJECTIVES: dict[str, Objective] = {objective.name: objective for objective in (
    Objective("neutral", "theta at the neutral pose", "neutral theta", None, True, False, neutral_deg, epigraph=True),
    Objective("workspace_max", "largest theta over the workspace samples", "workspace max", "limits.stroke",
              False, True, workspace_max_deg, _spec_max_deg, True),
    Objective("workspace_mean", "mean theta over the workspace samples (volume-weighted)", "workspace mean",
              "limits.stroke", False, True, workspace_mean_deg, _spec_mean_deg),
    Objective("weights_p90", "90th percentile of theta over the joint-weight draws", "weights p90",
              "tolerance.weights", True, False, weights_p90_deg),
)}
#: The paper's measure: theta at the neutral pose.
NEUTRAL = OBJECTIVES["neutral"]


def workspace_sample_count(p: int) -> int:
    """Workspace samples per design of a machine with ``p``-fold symmetry (the neutral pose, the
    radial nodes and boundary point of every ray, four fractions of each of the twelve excursions)."""
    rays = sphere_rule(SAMPLE_POLAR, p)[0].shape[0]
    return 1 + (SAMPLE_RADIAL + 1) * rays + 12 * len(PATH_FRACTIONS)
