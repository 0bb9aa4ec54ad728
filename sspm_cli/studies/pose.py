"""Studies at moved poses: the check of a pose against the limits, and theta at the points of a pose map.

The model is :mod:`sspm_cli.model.pose` / :mod:`sspm_cli.model.pose_coupling` (docs/model.md, "The
model at a moved pose").  A pose is a tuple of six floats ``(x, y, z, rx, ry, rz)``: the COG
displacement (m) and the platform's rotation vector (rad).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..config.resolve import config_limits, design_from_config
from ..config.schema import Config
from ..model.design import Design
from ..model.pose_coupling import pose_coupling
from ..labels import AXES
from ..model.workspace import LIMIT_KINDS, excursions, limit_slack, pose_from_vector

#: Default half-range of a pose coordinate on a map without limits (m, rad).
UNLIMITED_HALF_RANGE = {"x": 0.2, "y": 0.2, "z": 0.2, "rx": 0.3, "ry": 0.3, "rz": 0.3}
#: A map with limits reaches this far past the excursion, so the masked border shows.
MARGIN = 1.1


class PoseInputError(InputError):
    """A bad pose (outside the limits, or where the model is undefined): parameter ``pose``."""


def pose_text(pose) -> str:
    """``x=0.1,rz=0.2`` for the non-zero coordinates (``neutral`` for none)."""
    parts = [f"{axis}={value:g}" for axis, value in zip(AXES, pose) if value != 0]
    return ",".join(parts) if parts else "neutral"


def check_pose(config: Config, design: Design, pose) -> str | None:
    """Raise :class:`PoseInputError` naming the limit when ``pose`` is outside the config's stroke or
    joint-angle limits; return a warning (about the pose) when the config gives no limits (``None`` when
    inside)."""
    limits = config_limits(config, design)
    if limits is None:
        return "the config gives no limits.stroke, so the pose is not checked against the stroke or joint limits"
    c, R = pose_from_vector(np.asarray(pose, dtype=float))
    slack = limit_slack(design, limits, c, R)[0]                     # (2p, 4)
    strut, kind = np.unravel_index(np.argmin(slack), slack.shape)
    if slack[strut, kind] < 0:
        raise PoseInputError("pose", f"outside the limits, strut {strut} passes its {LIMIT_KINDS[kind]}; give a pose "
                             "inside the workspace (see the excursions in `sspm evaluate`)", value=pose_text(pose))
    return None


# ---------------------------------------------------------------------------------------------
# pose maps

def default_pose_range(config: Config, name: str) -> tuple[float, float]:
    """``+-`` the config design's excursion along ``name`` (both signs, the larger) times
    :data:`MARGIN` with limits, else ``+-`` :data:`UNLIMITED_HALF_RANGE`."""
    design = design_from_config(config)
    limits = config_limits(config, design)
    if limits is None:
        half = UNLIMITED_HALF_RANGE[name]
    else:
        k = AXES.index(name)
        reach = excursions(design, limits).reach[0]
        half = MARGIN * max(float(reach[k]), float(reach[6 + k]))
    return -half, half


def pose_point_theta(config: Config, design_values: dict, pose_values: dict):
    """theta (rad), the model validity and whether each point is within the limits, for points that
    set design parameters (``design_from_config`` keywords, flat arrays) and pose coordinates
    (``{axis: flat array}``, the others 0).  Returns ``(design, theta, valid, inside)``, each (M,)."""
    design = design_from_config(config, **design_values)
    count = max([np.size(v) for v in pose_values.values()] + [design.size])
    pose = np.zeros((count, 6))
    for axis, values in pose_values.items():
        pose[:, AXES.index(axis)] = values
    # one pose per point: every pose for the single design, or pose k for design k
    result = pose_coupling(design, pose if design.size == 1 else pose[None])
    theta, valid = (x[:, 0] if design.size == 1 else x[0] for x in (result.theta, result.valid))
    limits = config_limits(config, design)
    if limits is None:
        inside = np.ones(count, dtype=bool)
    else:
        c, R = pose_from_vector(pose)
        inside = np.all(limit_slack(design, limits, c, R) >= 0.0, axis=(-2, -1))
    return design, theta, valid, inside
