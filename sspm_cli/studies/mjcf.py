"""The optimised mechanism as a MuJoCo model: bodies, joints, damping, stiffness and closures (data only).

:func:`mjcf_model` describes a config's design at the neutral pose in the frame of docs/model.md (z up,
origin at the payload COG); :mod:`sspm_cli.render.mjcf_files` writes it as MJCF text.  Each of the 2p legs
is a chain from the base:

- ``leg<i>_lower`` at the lower joint ``b_i``, its frame ``[r1, r2, n]`` (so the strut is its z axis),
  carrying the lower joint: U = hinge ``r1`` (fixed in the base, ``w1``) then hinge ``r2`` (fixed in
  the strut, ``w2``); S = a ball joint (``w1 = w2``, and the strut's spin ``w5`` for SPU);
- ``leg<i>_piston`` at the upper joint (``z = L`` in the lower frame): the slide along ``n`` with the
  strut's axial stiffness ``k`` (spring reference 0: the neutral length), and for C the hinge about
  ``n`` (``w5``);
- ``leg<i>_upper`` at the upper joint, the platform side of the upper joint: U = hinge ``r4`` (fixed in
  the strut, ``w4``) then hinge ``r3`` (fixed in the platform, ``w3``); S = a ball joint (``w3 = w4``,
  and ``w5`` for UPS), welded to the payload (an equality constraint anchored at the joint centre).

The SPS strut keeps its free spin (a passive degree of freedom in MuJoCo too: its two ball joints
carry it in series, which is where eq. 23's series ``w5`` comes from).

Masses: MuJoCo bodies need one.  Each strut gets ``strut_mass`` (0.45 on each half, a thin tube of
the strut's radius, 0.1 on the upper joint).  MuJoCo's equality constraints are soft, with a stiffness
that scales with the welded bodies' mass, so the platform side of each upper joint also carries a
share ``upper_joint_mass`` of the payload (rigidly welded to it): the payload body holds the rest,
and together they are the payload's mass and inertia at its COG exactly.  The legs change the
task-space mass matrix by at most :attr:`MjcfModel.mass_bound` (relative, in the metric of ``M``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._version import __version__
from ..config.resolve import design_from_config
from ..config.schema import Config
from ..errors import ConfigError
from ..model.geometry import joint_points, strut_vectors
from ..model.joints import u_joint_axes
from .simulate import require_leg_stiffness

#: Relative change of the task-space mass matrix (metric of M) that the default strut mass allows.
DEFAULT_MASS_BOUND = 5e-4
#: Share of the payload's mass that the 2p upper joints carry together (at most; see upper_joint_mass).
UPPER_JOINT_SHARE = 0.05
#: Time step (s) and weld softness: time constant (s) and impedance of MuJoCo's soft constraints.
TIMESTEP = 1e-4
WELD_SOLREF = (2e-4, 1.0)
WELD_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)

Vector = tuple[float, float, float]


@dataclass(frozen=True)
class MjcfJoint:
    """One MuJoCo joint: ``kind`` hinge, slide or ball; ``axis`` in its body's frame (unused for a ball);
    ``damping`` N m s/rad (N s/m on a slide), ``stiffness`` N/m about the spring reference 0."""

    name: str
    kind: str
    axis: Vector
    damping: float
    note: str
    stiffness: float = 0.0


@dataclass(frozen=True)
class MjcfBody:
    """One body: ``pos`` in its parent's frame, ``xyaxes`` its x and y axes there (None: the parent's);
    its mass, centre of mass ``com`` and principal inertia (along its axes) in its own frame."""

    name: str
    pos: Vector
    xyaxes: tuple[float, ...] | None
    mass: float
    com: Vector
    inertia: Vector
    joints: tuple[MjcfJoint, ...]
    note: str
    children: tuple["MjcfBody", ...] = ()


@dataclass(frozen=True)
class MjcfWeld:
    """An equality weld of ``body1`` to ``body2``, anchored at ``anchor`` in ``body2``'s frame."""

    body1: str
    body2: str
    anchor: Vector


@dataclass(frozen=True)
class MjcfModel:
    """A config's design as a MuJoCo model (see the module docstring)."""

    name: str
    limb: str
    struts: int
    leg_stiffness: float
    strut_mass: float
    upper_joint_mass: float
    mass_bound: float
    payload: MjcfBody
    legs: tuple[MjcfBody, ...]
    welds: tuple[MjcfWeld, ...]
    actuators: tuple[str, ...]
    strut_radius: float
    base_radius: float
    base_height: float
    source: dict


def _vec(v) -> Vector:
    return (float(v[0]), float(v[1]), float(v[2]))


def _tube(mass: float, length: float, radius: float) -> Vector:
    transverse = mass * (length**2 / 12.0 + radius**2 / 2.0)
    return (transverse, transverse, mass * radius**2)


def default_strut_mass(struts: int, mass: float, inertia_min: float, arm_sq: float, radius: float,
                       bound: float = DEFAULT_MASS_BOUND) -> float:
    """The strut mass whose :func:`mass_change_bound` is ``bound``."""
    return bound / mass_change_bound(struts, 1.0, mass, inertia_min, arm_sq, radius)


def mass_change_bound(struts: int, strut_mass: float, mass: float, inertia_min: float, arm_sq: float,
                      radius: float) -> float:
    """An upper bound of the legs' relative change of the task-space mass matrix, the largest eigenvalue
    of ``M^-1 dM``: no point of a strut moves faster than the upper joint plus the strut's spin at its
    radius, ``|v| <= |v_a| + radius |w|``, so ``dM <= 2 * 2p * m_s * G^T G`` with ``G`` the map from
    the twist to ``(v_a, radius w)``, whose size in the metric of ``M`` is at most
    ``1/m + (|a|^2 + radius^2) / I_min``."""
    return 2.0 * struts * strut_mass * (1.0 / mass + (arm_sq + radius**2) / inertia_min)


def _lower_joints(limb: str, i: int, w) -> tuple[MjcfJoint, ...]:
    if limb in ("UCU", "UPS"):
        return (MjcfJoint(f"leg{i}_lower_r1", "hinge", (1.0, 0.0, 0.0), w[0], "lower U axis 1: r1, fixed in the base (w1)"),
                MjcfJoint(f"leg{i}_lower_r2", "hinge", (0.0, 1.0, 0.0), w[1], "lower U axis 2: r2, fixed in the strut (w2)"))
    return (MjcfJoint(f"leg{i}_lower_ball", "ball", (0.0, 0.0, 1.0), w[0], "lower S joint (w1 = w2)"),)


def _strut_joints(limb: str, i: int, w, k: float) -> tuple[MjcfJoint, ...]:
    slide = MjcfJoint(f"leg{i}_slide", "slide", (0.0, 0.0, 1.0), 0.0,
                      "strut extension along n: the axial stiffness k at the neutral length", stiffness=k)
    if limb == "UCU":
        return (MjcfJoint(f"leg{i}_spin", "hinge", (0.0, 0.0, 1.0), w[4], "cylindrical joint's spin about n (w5)"), slide)
    return (slide,)


def _upper_joints(limb: str, i: int, w) -> tuple[MjcfJoint, ...]:
    if limb in ("UCU", "SPU"):
        return (MjcfJoint(f"leg{i}_upper_r4", "hinge", (0.0, 1.0, 0.0), w[3], "upper U axis 2: r4, fixed in the strut (w4)"),
                MjcfJoint(f"leg{i}_upper_r3", "hinge", (1.0, 0.0, 0.0), w[2], "upper U axis 1: r3, fixed in the platform (w3)"))
    return (MjcfJoint(f"leg{i}_upper_ball", "ball", (0.0, 0.0, 1.0), w[2], "upper S joint (w3 = w4)"),)


def _leg(limb: str, i: int, b, frame, length: float, w, k: float, strut_mass: float, tip_mass: float,
         radius: float) -> MjcfBody:
    half = 0.45 * strut_mass
    tip_radius = radius / 2.0
    tip = 0.1 * strut_mass + tip_mass
    upper = MjcfBody(f"leg{i}_upper", (0.0, 0.0, 0.0), None, tip, (0.0, 0.0, 0.0), (0.4 * tip * tip_radius**2,) * 3,
                     _upper_joints(limb, i, w), "platform side of the upper joint, welded to the payload")
    piston = MjcfBody(f"leg{i}_piston", (0.0, 0.0, length), None, half, (0.0, 0.0, -length / 4.0),
                      _tube(half, length / 2.0, radius), _strut_joints(limb, i, w, k), "upper half of the strut",
                      (upper,))
    return MjcfBody(f"leg{i}_lower", _vec(b), tuple(float(x) for x in np.concatenate([frame[:, 0], frame[:, 1]])),
                    half, (0.0, 0.0, length / 4.0), _tube(half, length / 2.0, radius), _lower_joints(limb, i, w),
                    "lower half of the strut, frame [r1, r2, n]", (piston,))


def upper_joint_mass(struts: int, mass: float, inertia, a, radius: float) -> float:
    """The payload mass each upper joint carries: :data:`UPPER_JOINT_SHARE` of the payload over the 2p
    joints, less where the payload body's remaining inertia would lose more than a tenth of a principal
    moment or half the margin of its triangle inequality (``Ixx + Iyy >= Izz`` and its permutations)."""
    share = UPPER_JOINT_SHARE * mass / struts
    per_unit = _removed_inertia(np.ones(1), a, radius)[0]       # inertia removed per kg on each joint
    inertia = np.asarray(inertia, dtype=float)
    limits = [share]
    for j in range(3):
        if per_unit[j] > 0:
            limits.append(0.1 * inertia[j] / per_unit[j])
        others = [x for x in range(3) if x != j]
        margin = inertia[others].sum() - inertia[j]
        loss = per_unit[others].sum() - per_unit[j]
        if loss > 0:
            limits.append(0.5 * margin / loss)
    return max(0.0, float(min(limits)))


def _removed_inertia(masses, a, radius: float):
    """Principal moments about the COG (x, y, z) of point-like upper joints of ``masses`` at ``a``."""
    tip_radius = radius / 2.0
    arm = np.sum(a**2, axis=-1)
    moments = np.stack([arm - a[:, 0] ** 2, arm - a[:, 1] ** 2, arm - a[:, 2] ** 2], axis=-1)
    return np.asarray(masses)[:, None] * (moments.sum(axis=0) + a.shape[0] * 0.4 * tip_radius**2)[None, :]


def _payload_rest(mass: float, inertia, a, tip: float, radius: float) -> MjcfBody:
    """The payload body: the payload less the upper joints' ``tip`` masses at ``a``, its frame at the
    payload's COG (the origin), its own centre of mass where the two parts' balance puts it."""
    rest = mass - a.shape[0] * tip
    com = np.array([0.0, 0.0, -tip * a[:, 2].sum() / rest])   # the joints' first moment is (0, 0, -2p tip h)
    removed = _removed_inertia(np.array([tip]), a, radius)[0]
    # principal moments about the rest's own centre of mass (com lies on the z axis)
    own = np.asarray(inertia, dtype=float) - removed - rest * np.array([com[2] ** 2, com[2] ** 2, 0.0])
    return MjcfBody("payload", (0.0, 0.0, 0.0), None, rest, _vec(com), _vec(own),
                    (MjcfJoint("payload_free", "free", (0.0, 0.0, 0.0), 0.0, "the platform twist"),),
                    "the payload less its upper joints' share; frame at the payload COG, principal axes x, y, z")


def _source(config: Config, config_label: str) -> dict:
    return {"sspm_version": __version__, "config": config_label, "name": config.display_name,
            "design": {"limb": config.limb, "struts": config.struts,
                       "geometry": config.geometry.model_dump(mode="json"),
                       "payload": config.payload.model_dump(mode="json"),
                       "damping.weights (w1..w5)": config.effective_weights(),
                       "legs.stiffness": config.legs.stiffness}}


def mjcf_model(config: Config, strut_mass: float | None = None, actuators: bool = False,
               config_label: str | None = None) -> MjcfModel:
    """The :class:`MjcfModel` of a config's design (``legs.stiffness`` is required).

    ``strut_mass`` (kg per strut, > 0): default the mass whose :func:`mass_change_bound` is
    :data:`DEFAULT_MASS_BOUND`.  ``actuators``: a force actuator on every slide.  ``config_label``:
    where the config came from, for the file's comments.
    """
    k = require_leg_stiffness(config, "export")
    design = design_from_config(config)
    if not bool(design.exists[0]):
        raise ConfigError(f"{config.display_name}: the geometry does not exist (geometry.L shorter than the "
                          "chord): change geometry.L, geometry.H or the radii")
    a, b = (x[0] for x in joint_points(design))
    n, length = strut_vectors(a, b)
    r1, r2 = u_joint_axes(n)
    weights = [float(x) for x in design.weights[0]]
    mass, inertia = float(design.mass[0]), np.array([design.Ixx[0], design.Iyy[0], design.Izz[0]], dtype=float)
    struts = a.shape[0]
    diameter = config.limits.strut_diameter
    radius = float(diameter) / 2.0 if diameter else float(length.max()) / 50.0
    arm_sq = float(np.max(np.sum(a**2, axis=-1)))
    if strut_mass is None:
        strut_mass = default_strut_mass(struts, mass, float(inertia.min()), arm_sq, radius)
    elif not (math.isfinite(strut_mass) and strut_mass > 0):
        raise ConfigError(f"strut_mass {strut_mass}: give the mass of each strut in kg, > 0")
    tip = upper_joint_mass(struts, mass, inertia, a, radius)
    payload = _payload_rest(mass, inertia, a, tip, radius)
    legs = tuple(_leg(config.limb, i, b[i], np.stack([r1[i], r2[i], n[i]], axis=-1), float(length[i]), weights, k,
                      float(strut_mass), tip, radius) for i in range(struts))
    welds = tuple(MjcfWeld(f"leg{i}_upper", "payload", _vec(a[i])) for i in range(struts))
    return MjcfModel(
        name=config.display_name, limb=config.limb, struts=struts, leg_stiffness=k, strut_mass=float(strut_mass),
        upper_joint_mass=tip, payload=payload, legs=legs, welds=welds,
        mass_bound=mass_change_bound(struts, float(strut_mass), mass, float(inertia.min()), arm_sq, radius),
        actuators=tuple(f"leg{i}_slide" for i in range(struts)) if actuators else (),
        strut_radius=radius, base_radius=float(np.max(np.hypot(b[:, 0], b[:, 1]))), base_height=float(b[0, 2]),
        source=_source(config, config_label or config.display_name))
