"""The workspace of a batch of designs under hardware limits (step (e) of the paper's procedure).

A pose is *within the limits* when every strut length ``|c + R a_i - b_i|`` (eq. A1) lies in the
stroke ``[stroke_min, stroke_max]`` and every joint deflection (the angle of the strut from its
neutral direction at the lower joint, and from the platform-fixed neutral direction at the upper
joint, :func:`sspm_cli.model.kinematics.joint_deflections`) is at most ``joint_angle``.

- **Translational workspace**: positions ``c`` at the neutral orientation (``R = I``) within the
  limits.  Along a ray ``c = r u`` from the neutral point the constraints are exact quadrics, so the
  feasible set of every ray is found in closed form (no linearisation, no bisection):
  strut ``i`` with neutral vector ``d_i = a_i - b_i`` (``|d_i| = L``) has
  ``|d_i + r u|^2 = r^2 + 2 r (d_i . u) + L^2`` (a spherical shell about the lower joint), and at
  ``R = I`` both deflections are the angle between ``d_i + r u`` and ``d_i`` (a convex cone with its
  apex at the lower joint; ``joint_angle < pi/2``).  The *reach* ``r*(u)`` is the first exit along
  the ray.  The volume is ``V = integral over the unit sphere of r*(u)^3 / 3 dOmega`` (the positions
  a straight line from neutral reaches), the radial integral exact, the spherical one by a product
  rule (Gauss-Legendre in ``cos(polar)`` times the midpoint rule in azimuth, :func:`sphere_rule`),
  with an error estimate from the same rule at half the resolution.  The set is star-shaped with
  respect to the neutral point exactly when the feasible set of every ray is ``[0, r*(u)]``, which is
  checked with the exact measure of each ray's whole feasible set (:meth:`RayLimits.measure`).
- **Excursions**: the reach along ``+-x, +-y, +-z`` (closed form as above) and the largest rotation
  angle about ``+-x, +-y, +-z`` through the COG (``c = 0``), found by scanning the full inverse
  kinematics (:mod:`sspm_cli.model.kinematics`) and refining the first exit by repeated subdivision; the
  rotations about ``-x`` and ``-z`` are the mirror images in the xz-plane of those about ``+x``, ``+z``.

Everything is batched over designs (arrays with the design axis ``N``); one design is a batch of one.
A design whose neutral strut length is outside its stroke has an empty workspace.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .design import Design
from .geometry import joint_points
from .kinematics import joint_deflections, neutral_frames, rotation_matrix, strut_lengths

#: The limits a pose can reach, in the order of the last axis of :func:`limit_slack`.
LIMIT_KINDS = ("max stroke", "min stroke", "lower joint angle", "upper joint angle")
#: Rotational excursions are searched up to this angle (a rotation vector of length pi).
MAX_ROTATION = np.pi


@dataclass(frozen=True)
class MotionLimits:
    """Hardware limits of a batch: strut length in ``[stroke_min, stroke_max]`` (each (N,), m) and a
    joint deflection of at most ``joint_angle`` (rad, ``None`` for unlimited joints)."""

    stroke_min: np.ndarray
    stroke_max: np.ndarray
    joint_angle: float | None = None


def motion_limits(design: Design, stroke, joint_angle: float | None = None) -> MotionLimits:
    """Limits from a stroke given as a tuple or list ``(min, max)`` of strut lengths (m, each scalar or
    (N,)) or as ``s`` (scalar or (N,) array): ``L +- s`` about each design's neutral length ``L``."""
    if isinstance(stroke, (tuple, list)):
        lo, hi = (np.broadcast_to(np.asarray(x, dtype=float), design.L.shape) for x in stroke)
    else:
        lo, hi = design.L - np.asarray(stroke, dtype=float), design.L + np.asarray(stroke, dtype=float)
    if np.any(np.asarray(lo) <= 0) or np.any(np.asarray(hi) <= np.asarray(lo)):
        raise ValueError("the stroke needs 0 < min < max")
    if joint_angle is not None and not 0.0 < joint_angle < np.pi / 2:
        raise ValueError("joint_angle must be in (0, pi/2)")
    return MotionLimits(stroke_min=np.asarray(lo, dtype=float), stroke_max=np.asarray(hi, dtype=float),
                        joint_angle=joint_angle)


def neutral_within(design: Design, limits: MotionLimits) -> np.ndarray:
    """(N,) True where the neutral strut length lies strictly inside the stroke (and the design exists)."""
    with np.errstate(invalid="ignore"):
        return design.exists & (limits.stroke_min < design.L) & (design.L < limits.stroke_max)


# ---------------------------------------------------------------------------------------------
# any pose: the full inverse kinematics

def limit_slack(design: Design, limits: MotionLimits, c, R):
    """Slack of every limit at the poses, normalised to its range: broadcast(S, (N,)) + (2p, 4).

    Order :data:`LIMIT_KINDS`: ``(stroke_max - l) / (stroke_max - stroke_min)``,
    ``(l - stroke_min) / (stroke_max - stroke_min)``, ``(joint_angle - deflection) / joint_angle`` for
    the lower and upper joint (``+inf`` without a joint limit).  A pose is within the limits when
    every slack is ``>= 0``.  Lengths and deflections come from :mod:`sspm_cli.model.kinematics` (eq. A1).
    """
    length = strut_lengths(design, c, R)
    lo = limits.stroke_min[:, None]
    hi = limits.stroke_max[:, None]
    span = hi - lo
    slack = [(hi - length) / span, (length - lo) / span]
    if limits.joint_angle is None:
        slack += [np.full_like(length, np.inf)] * 2
    else:
        deflection = joint_deflections(design, c, R)
        slack += list(np.moveaxis((limits.joint_angle - deflection) / limits.joint_angle, -1, 0))
    return np.stack(slack, axis=-1)


def within_limits(design: Design, limits: MotionLimits, c, R):
    """broadcast(S, (N,)) True where every strut and joint is within its limits at the pose."""
    return np.all(limit_slack(design, limits, c, R) >= 0.0, axis=(-2, -1))


def binding_limit(design: Design, limits: MotionLimits, c, R):
    """The limit closest to being reached at the poses: strut index and :data:`LIMIT_KINDS` index."""
    slack = limit_slack(design, limits, c, R)
    flat = np.argmin(slack.reshape(slack.shape[:-2] + (-1,)), axis=-1)
    return np.divmod(flat, slack.shape[-1])


def first_exit(feasible, upper, scan: int = 256, rounds: int = 4, split: int = 16):
    """The last feasible parameter before a path first leaves the feasible set, for many paths at once.

    ``feasible(t)`` maps parameters ``t`` (K,) + P to booleans of the same shape (P: the paths' shape),
    ``t = 0`` being feasible.  The paths are scanned at ``scan`` points of ``(0, upper]`` and the first
    exit is refined ``rounds`` times by ``split``-fold subdivision of its bracket, so the result is
    within ``upper / (scan * split**rounds)`` of the exit (an exit and re-entry between two scan points
    is not seen).  Returns ``(t, exited)``: ``t`` P (``upper`` where the path never leaves) and
    ``exited`` P.  (:func:`first_exits` with ``feasible`` evaluated on every path.)
    """
    upper = np.asarray(upper, dtype=float)

    def on_paths(t, paths):
        full = np.zeros((t.shape[0], upper.size))
        full[:, paths] = t
        return feasible(full.reshape((-1,) + upper.shape)).reshape(t.shape[0], -1)[:, paths]

    return first_exits(on_paths, upper, scan, rounds, split)


#: Scan points x paths that one call of a scan's ``feasible`` should cover at least (a few paths take
#: longer blocks: a call's numpy overhead then weighs less than the points it computes past an exit).
SCAN_CELLS = 512


def first_exits(feasible, upper, scan: int = 256, rounds: int = 4, split: int = 16, block: int = 8):
    """:func:`first_exit` evaluating only the paths that need it: ``feasible(t, paths)`` maps parameters
    ``t`` (K, M) of the paths ``paths`` (M,) (flat indices into ``upper``) to booleans (K, M).

    The scan goes ``block`` points at a time (more when few paths are left, :data:`SCAN_CELLS`) and
    drops each path at its first infeasible point (the same first exit as scanning every point); only
    paths that exit are refined.
    """
    upper = np.asarray(upper, dtype=float)
    flat = upper.ravel()
    steps = np.arange(1, scan + 1) / scan
    first_out = np.full(flat.size, scan)
    pending = np.arange(flat.size)
    start = 0
    while start < scan and pending.size:
        count = max(block, -(-SCAN_CELLS // pending.size))
        inside = feasible(flat[pending] * steps[start:start + count, None], pending)
        out = ~np.all(inside, axis=0)
        first_out[pending[out]] = start + np.argmin(inside[:, out], axis=0)
        pending = pending[~out]
        start += count
    exited = first_out < scan
    width = flat / scan
    low = np.where(exited, first_out * width, flat)
    paths = np.nonzero(exited)[0]
    fractions = (np.arange(1, split) / split)[:, None]
    bracket, width = low[paths], width[paths]
    for _ in range(rounds):
        width = width / split
        trial = bracket + fractions * width * split
        inside = feasible(trial, paths)
        # the bracket's left end moves to the last trial point before the first infeasible one
        steps_inside = np.argmin(np.concatenate([inside, np.zeros_like(inside[:1])], axis=0), axis=0)
        bracket = bracket + steps_inside * width
    low[paths] = bracket
    return low.reshape(upper.shape), exited.reshape(upper.shape)


# ---------------------------------------------------------------------------------------------
# rays from the neutral point at the neutral orientation: closed form

def neutral_strut_vectors(design: Design):
    """Neutral strut vectors ``d_i = a_i - b_i`` (N, 2p, 3), lower to upper joint."""
    a, b = joint_points(design)
    return a - b


@dataclass(frozen=True)
class RayLimits:
    """Where a ray ``c = r u`` (``R = I``) crosses each strut's limits, each (N, K, 2p).

    Strut ``i`` is within its limits on ``[0, min(too_long, cone)]`` except on the gap
    ``(short_from, short_to)`` where it is shorter than the stroke (``inf`` where there is no gap).
    """

    too_long: np.ndarray
    short_from: np.ndarray
    short_to: np.ndarray
    cone: np.ndarray

    @property
    def reach(self):
        """(N, K) the first exit ``r*(u)``: the ray is within the limits on ``[0, r*]``."""
        first = np.minimum(np.minimum(self.too_long, self.cone), self.short_from)
        return np.min(first, axis=-1)

    def measure(self):
        """(N, K) the exact ``integral of 1_feasible(r u) r^2 dr`` over the whole ray."""
        end = np.min(np.minimum(self.too_long, self.cone), axis=-1)  # nothing is feasible beyond
        out = self.reach**3 / 3.0
        # only a ray that leaves a too-short gap before its end has feasible points beyond r*
        again = np.nonzero(np.any(self.short_to < end[..., None], axis=-1))
        if again[0].size:
            out[again] = _gapped_measure(end[again], self.short_from[again], self.short_to[again])
        return out


def _gapped_measure(end, gap_from, gap_to):
    """``integral of r^2 dr`` over ``[0, end]`` minus the union of the gaps ``(gap_from, gap_to)``
    (each (M, m)): cut at every gap end, keep the pieces whose midpoint is in no gap."""
    end = end[:, None]
    cuts = np.sort(np.concatenate([np.zeros_like(end), np.minimum(gap_from, end), np.minimum(gap_to, end), end],
                                  axis=-1), axis=-1)
    mid = 0.5 * (cuts[:, 1:] + cuts[:, :-1])
    in_gap = (gap_from[:, None, :] < mid[:, :, None]) & (mid[:, :, None] < gap_to[:, None, :])
    feasible = ~np.any(in_gap, axis=-1)
    return np.sum(np.where(feasible, (cuts[:, 1:] ** 3 - cuts[:, :-1] ** 3) / 3.0, 0.0), axis=-1)


def ray_limits(d, u, stroke_min, stroke_max, joint_angle: float | None) -> RayLimits:
    """Closed-form crossings of rays ``r u`` with every strut's stroke and joint limits.

    ``d`` (N, m, 3) neutral strut vectors, ``u`` (K, 3) unit directions, ``stroke_min``/``stroke_max``
    (N,).  With ``s = d . u`` and ``L^2 = |d|^2``: the strut is too long beyond the positive root of
    ``r^2 + 2 s r + L^2 = stroke_max^2`` and too short between the roots of
    ``r^2 + 2 s r + L^2 = stroke_min^2`` (real and positive only for ``s < 0``); its direction leaves
    the cone of half-angle ``gamma`` about ``d`` at ``r = L tan(gamma) / (|u_perp| - tan(gamma) u_par)``
    when that denominator is positive (``u_par = s / L``, ``u_perp`` the rest of ``u``).  The roots
    are taken in the cancellation-free form (product of roots).
    """
    d = np.asarray(d, dtype=float)
    s = np.einsum("nmi,ki->nkm", d, np.asarray(u, dtype=float))    # (N, K, m)
    length_sq = np.sum(d * d, axis=-1)[:, None, :]                # (N, 1, m)
    hi_sq = (np.asarray(stroke_max, dtype=float) ** 2)[:, None, None]
    lo_sq = (np.asarray(stroke_min, dtype=float) ** 2)[:, None, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        q = hi_sq - length_sq                                     # >= 0 when L <= stroke_max
        root = np.sqrt(s * s + q)
        too_long = np.where(s > 0, q / (s + root), root - s)
        p = length_sq - lo_sq                                     # > 0 when L > stroke_min
        disc = s * s - p
        gap = (s < 0) & (disc > 0)
        root = np.sqrt(np.where(gap, disc, 0.0))
        short_from = np.where(gap, p / (-s + root), np.inf)
        short_to = np.where(gap, -s + root, np.inf)
        if joint_angle is None:
            cone = np.full_like(s, np.inf)
        else:
            tan_gamma = np.tan(joint_angle)
            length = np.sqrt(length_sq)
            u_par = s / length
            u_perp = np.sqrt(np.maximum(1.0 - u_par * u_par, 0.0))
            slope = u_perp - tan_gamma * u_par
            cone = np.where(slope > 0, length * tan_gamma / np.where(slope > 0, slope, 1.0), np.inf)
    return RayLimits(too_long=too_long, short_from=short_from, short_to=short_to, cone=cone)


def design_ray_limits(design: Design, limits: MotionLimits, u) -> RayLimits:
    """:func:`ray_limits` for a batch of designs; designs whose neutral pose is out of limits (or that
    do not exist) get ``r* = 0`` and an empty feasible set."""
    rays = ray_limits(neutral_strut_vectors(design), u, limits.stroke_min, limits.stroke_max, limits.joint_angle)
    ok = neutral_within(design, limits)[:, None, None]
    return RayLimits(too_long=np.where(ok, rays.too_long, 0.0), short_from=np.where(ok, rays.short_from, 0.0),
                     short_to=np.where(ok, rays.short_to, np.inf), cone=np.where(ok, rays.cone, 0.0))


# ---------------------------------------------------------------------------------------------
# the unit sphere of directions

@lru_cache(maxsize=32)
def sphere_rule(polar: int, p: int | None = None):
    """A product rule on the unit sphere: directions (K, 3) and weights (K,) that sum to ``4 pi``.

    ``polar`` Gauss-Legendre nodes in ``cos(polar angle)`` times midpoint azimuths, about ``2 polar``
    of them round the circle.  With ``p`` the rule is for functions with a symmetric machine's
    symmetry: the C_p rotations about z and the mirror y -> -y leave the workspace unchanged (docs/model.md, "The alpha + beta theorem";
    the limits are the same for every strut), so only the wedge ``[0, pi/p]`` is sampled, with
    ``m = ceil(polar / p)`` azimuths weighted ``2p`` times: exactly the full midpoint rule with
    ``2 p m`` azimuths.  Without ``p``: ``2 polar`` azimuths round the full circle (K = 2 polar^2).
    """
    from scipy.special import roots_legendre  # here: SciPy's special functions take ~0.15 s to import

    z, wz = roots_legendre(polar)
    if p is None:
        azimuths, sector, copies = 2 * polar, 2.0 * np.pi, 1
    else:
        azimuths, sector, copies = max(2, -(-polar // p)), np.pi / p, 2 * p
    phi = (np.arange(azimuths) + 0.5) * sector / azimuths
    z, phi = np.meshgrid(z, phi, indexing="ij")
    rho = np.sqrt(1.0 - z * z)
    directions = np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=-1).reshape(-1, 3)
    weights = np.repeat(wz * (copies * sector / azimuths), azimuths)
    return _read_only(directions), _read_only(weights)


def _read_only(array):
    """``array`` made read-only: the rules are cached and shared by every caller."""
    array.flags.writeable = False
    return array


@lru_cache(maxsize=32)
def radial_rule(nodes: int):
    """Nodes ``t`` (n,) in ``(0, 1)`` and weights with ``sum w f(t) ~ integral_0^1 f(t) t^2 dt``
    (Gauss-Jacobi with weight ``t^2``, exact for polynomials of degree < 2n)."""
    from scipy.special import roots_jacobi  # here: as in sphere_rule

    x, w = roots_jacobi(nodes, 0.0, 2.0)  # weight (1 + x)^2 on [-1, 1]
    return _read_only(0.5 * (x + 1.0)), _read_only(w / 8.0)


# ---------------------------------------------------------------------------------------------
# the translational workspace

#: Default resolution of the volume rule: polar nodes of :func:`sphere_rule` (the error estimate
#: repeats the rule with half as many).
VOLUME_POLAR = 96


@dataclass(frozen=True)
class TranslationWorkspace:
    """The constant-orientation translational workspace of a batch (volumes in m^3, each (N,)).

    ``volume``: the positions reachable in a straight line from the neutral point within the limits,
    ``integral of r*(u)^3 / 3 dOmega``; ``volume_error``: ``|V(polar) - V(polar / 2)|``, an estimate
    of the rule's error (on the bundled designs it exceeds the true error);
    ``unreached_volume``: positions within the limits that no straight line from neutral reaches
    (0 when the set is star-shaped; for example the mirror image of the workspace below the base
    when the joints are unlimited); ``star_shaped``: that is 0 to round-off on every ray;
    ``min_reach`` (m) and ``min_reach_direction`` (N, 3): the boundary point nearest to neutral.
    """

    volume: np.ndarray
    volume_error: np.ndarray
    unreached_volume: np.ndarray
    star_shaped: np.ndarray
    min_reach: np.ndarray
    min_reach_direction: np.ndarray
    directions: int


#: Designs per block of the volume's ray arrays (blocks that stay in cache).
RAY_BLOCK = 8


def _cone_exit(s, length, tan_gamma):
    """The cone crossing of :func:`ray_limits` for ``s = d . u`` and strut lengths ``length``."""
    u_par = s / length
    slope = np.sqrt(np.maximum(1.0 - u_par * u_par, 0.0)) - tan_gamma * u_par
    with np.errstate(divide="ignore"):
        return np.where(slope > 0, length * tan_gamma / np.where(slope > 0, slope, 1.0), np.inf)


def _first_cone_exit(s, length, gamma: float):
    """The struts' first joint-cone crossing (n, K) along each ray, from ``s = d . u`` (n, m, K) and the
    strut length (n, 1): the crossing falls as ``s`` rises to ``-L sin(gamma)`` and rises after it, so
    the first is that of the nearest ``s`` on one side or the other."""
    turn = (-length * np.sin(gamma))[:, :, None]
    below = np.max(np.where(s <= turn, s, -np.inf), axis=1)
    above = np.min(np.where(s >= turn, s, np.inf), axis=1)
    with np.errstate(invalid="ignore"):
        return np.minimum(np.where(below > -np.inf, _cone_exit(below, length, np.tan(gamma)), np.inf),
                          np.where(above < np.inf, _cone_exit(above, length, np.tan(gamma)), np.inf))


def ray_reach(design: Design, limits: MotionLimits, u, measure: bool = True):
    """``r*(u)`` (N, K) of :func:`design_ray_limits` and (with ``measure``) :meth:`RayLimits.measure`,
    computed block by block from the extreme struts of each ray.

    The closed forms of :func:`ray_limits` depend on a strut only through ``s = d . u`` (every strut has
    the length ``L`` and the stroke): the too-long crossing ``q / (s + sqrt(s^2 + q))`` decreases with
    ``s``, so the struts' first is the one of the largest ``s``; the too-short gap
    ``(p / (-s + root), -s + root)``, ``root = sqrt(s^2 - p)``, opens earliest for the smallest ``s``
    and closes earliest for the largest ``s`` that has one; the joint cone's crossing falls with ``s`` up
    to ``s = -L sin(joint_angle)`` (where it is ``L sin(joint_angle)``, the distance from a neutral
    strut's tip to its cone) and rises after it, so the first is one of the two struts nearest that ``s``.
    Rays whose gap closes before their end (the reach and the measure differ) take every strut's gap.
    """
    d = neutral_strut_vectors(design)
    u = np.asarray(u, dtype=float)
    reach = np.zeros((design.size, len(u)))
    out = np.zeros_like(reach) if measure else None
    valid = np.nonzero(neutral_within(design, limits))[0]
    gamma = limits.joint_angle
    for start in range(0, valid.size, RAY_BLOCK):
        rows = valid[start:start + RAY_BLOCK]
        s = np.matmul(d[rows], u.T)                                            # (n, m, K)
        length_sq = np.sum(d[rows] * d[rows], axis=-1)                         # (n, m), all L^2
        q = limits.stroke_max[rows, None] ** 2 - length_sq[:, :1]
        p = length_sq[:, :1] - limits.stroke_min[rows, None] ** 2
        s_max = np.max(s, axis=1)                                              # (n, K)
        s_min = np.min(s, axis=1)
        end = q / (s_max + np.sqrt(s_max * s_max + q))                         # too long, first strut
        with np.errstate(invalid="ignore"):
            opens = s_min < -np.sqrt(p)                                        # some strut has a gap
            short_from = np.where(opens, p / (np.sqrt(s_min * s_min - p) - s_min), np.inf)
        block = np.minimum(end, short_from)
        if gamma is not None:
            cone = _first_cone_exit(s, np.sqrt(length_sq[:, :1]), gamma)
            block = np.minimum(block, cone)
            end = np.minimum(end, cone)
        reach[rows] = block
        if measure:
            result = block**3 / 3.0
            # feasible again beyond r* only where a gap closes before the ray's end: the earliest close
            # is that of the largest s below -sqrt(p)
            with np.errstate(invalid="ignore"):
                s_gap = np.max(np.where(s < -np.sqrt(p)[:, :, None], s, -np.inf), axis=1)
                again = np.nonzero(opens & (np.sqrt(s_gap * s_gap - p) - s_gap < end))
            if again[0].size:
                s_again = s[again[0], :, again[1]]                             # (M, m)
                p_again = p[again[0]]
                with np.errstate(invalid="ignore"):
                    gap = s_again < -np.sqrt(p_again)
                    root = np.sqrt(np.where(gap, s_again * s_again - p_again, 0.0))
                    gap_from = np.where(gap, p_again / (root - s_again), np.inf)
                    gap_to = np.where(gap, root - s_again, np.inf)
                result[again] = _gapped_measure(end[again], gap_from, gap_to)
            out[rows] = result  # type: ignore[index]  # out is an array whenever measure is set
    return reach, out


def _volumes(design: Design, limits: MotionLimits, polar: int, measure: bool = True):
    u, w = sphere_rule(polar, design.p)
    reach, whole = ray_reach(design, limits, u, measure)
    return u, w, reach, whole


def translation_workspace(design: Design, limits: MotionLimits, polar: int = VOLUME_POLAR) -> TranslationWorkspace:
    """Volume of the constant-orientation translational workspace: the exact radial integral on each
    ray of the sphere rule of :func:`sphere_rule` (see the module docstring)."""
    u, w, reach, measure = _volumes(design, limits, polar)
    _, w_coarse, reach_coarse, _ = _volumes(design, limits, max(polar // 2, 2), measure=False)
    radial = reach**3 / 3.0
    volume = radial @ w
    beyond = measure - radial  # >= 0: feasible pieces of a ray after its first exit
    star = np.all(beyond <= 1e-9 * np.maximum(measure, 1e-300), axis=-1)
    nearest = np.argmin(reach, axis=-1)
    return TranslationWorkspace(volume=volume, volume_error=np.abs(volume - (reach_coarse**3 / 3.0) @ w_coarse),
                                unreached_volume=np.maximum(beyond, 0.0) @ w, star_shaped=star,
                                min_reach=np.take_along_axis(reach, nearest[:, None], -1)[:, 0],
                                min_reach_direction=u[nearest], directions=len(u))


# ---------------------------------------------------------------------------------------------
# single-axis excursions

#: The twelve single-axis directions: (axis, sign) for sign +1 then -1 of each of :data:`sspm_cli.labels.AXES`.
EXCURSION_DIRECTIONS = np.concatenate([np.eye(6), -np.eye(6)])  # (12, 6) unit pose vectors


def pose_from_vector(pose):
    """``(c, R)`` from pose vectors ``[x, y, z, rx, ry, rz]`` (..., 6): ``R`` the rotation vector's matrix."""
    pose = np.asarray(pose, dtype=float)
    return pose[..., :3], rotation_matrix(pose[..., 3:])


@dataclass(frozen=True)
class Excursions:
    """Single-axis reach from neutral of a batch.

    ``reach`` (N, 12): along :data:`EXCURSION_DIRECTIONS` (m or rad); ``value`` (N, 6): the smaller of
    the two signs of each axis; ``sign`` (N, 6): +1 or -1, the sign that limits it; ``unlimited``
    (N, 12): the rotation reached :data:`MAX_ROTATION` without leaving the limits.
    """

    reach: np.ndarray
    value: np.ndarray
    sign: np.ndarray
    unlimited: np.ndarray

    def limiting_pose(self):
        """(N, 6, 6): for each axis, the pose vector at the limit of its limiting sign."""
        return self.value[..., None] * self.sign[..., None] * np.eye(6)

    def path_poses(self, fractions):
        """Pose vectors (F, N, 12, 6) at ``fractions`` (F,) of every excursion."""
        fractions = np.asarray(fractions, dtype=float)
        return fractions[:, None, None, None] * self.reach[None, :, :, None] * EXCURSION_DIRECTIONS


#: The rotation axes searched: +x, +y, -y, +z.  A rotation by ``-theta`` about x or z is the mirror image
#: in the xz-plane of ``+theta`` (the mirror maps the rotation vector (rx, ry, rz) to (-rx, ry, -rz) and
#: the machine to itself), so those two excursions are copied; ``-ry`` is its own mirror image.
ROTATION_AXES = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]])
#: Rows of :data:`ROTATION_AXES` for +rx, +ry, +rz, -rx, -ry, -rz.
ROTATION_ORDER = np.array([0, 1, 3, 0, 2, 3])


def rotation_feasibility(design: Design, limits: MotionLimits, axes):
    """``feasible(angle, paths)`` for :func:`first_exits`: whether rotating each design by ``angle`` about
    an axis through the COG (``c = 0``) keeps every strut and joint within the limits.

    Paths are flat indices into (axes, N).  The strut lengths ``|R a - b|`` (eq. A1) against the
    stroke, and the joint deflections by their cosines: the lower ``n . n0 >= cos(joint_angle)``
    and the upper ``n . (R n0) >= cos(joint_angle)`` with ``(R a - b) . (R n0) = a . n0 - b . (R n0)``
    (the conditions of :func:`within_limits`, as cosines of angles below pi/2).
    """
    a, b = joint_points(design)
    n0, _ = neutral_frames(design)
    a_n0 = np.sum(a * n0, axis=-1)
    N = design.size
    cos_gamma = None if limits.joint_angle is None else np.cos(limits.joint_angle)

    def feasible(angle, paths):
        axis, k = np.divmod(paths, N)
        R = rotation_matrix(angle[..., None] * axes[axis])[..., None, :, :]          # (K, M, 1, 3, 3)
        ak, bk = a[k], b[k]
        strut = [R[..., i, 0] * ak[..., 0] + R[..., i, 1] * ak[..., 1] + R[..., i, 2] * ak[..., 2] - bk[..., i]
                 for i in range(3)]
        length = np.sqrt(strut[0] * strut[0] + strut[1] * strut[1] + strut[2] * strut[2])   # (K, M, 2p)
        ok = (length <= limits.stroke_max[k, None]) & (length >= limits.stroke_min[k, None])
        if cos_gamma is not None:
            nk = n0[k]
            reach = cos_gamma * length
            ok &= strut[0] * nk[..., 0] + strut[1] * nk[..., 1] + strut[2] * nk[..., 2] >= reach
            turned = [R[..., i, 0] * nk[..., 0] + R[..., i, 1] * nk[..., 1] + R[..., i, 2] * nk[..., 2]
                      for i in range(3)]
            ok &= a_n0[k] - (bk[..., 0] * turned[0] + bk[..., 1] * turned[1] + bk[..., 2] * turned[2]) >= reach
        return np.all(ok, axis=-1)

    return feasible


def excursions(design: Design, limits: MotionLimits, scan: int = 96, rounds: int = 5, split: int = 12) -> Excursions:
    """Single-axis excursions: translations by the closed form of :func:`ray_limits`; rotations about the
    COG by :func:`first_exits` on the full inverse kinematics (resolution ``pi / (scan * split**rounds)``,
    1.3e-7 rad by default; the scan step pi / 96 = 0.033 rad only misses a limit that is crossed and
    re-crossed within one step), the negative x and z rotations as mirror images of the positive ones."""
    translations = np.concatenate([np.eye(3), -np.eye(3)])
    reach_t = design_ray_limits(design, limits, translations).reach               # (N, 6): +x +y +z -x -y -z
    ok = neutral_within(design, limits)
    upper = np.full((len(ROTATION_AXES), design.size), MAX_ROTATION)
    upper[:, ~ok] = 0.0                                                            # nothing to search
    angle, exited = first_exits(rotation_feasibility(design, limits, ROTATION_AXES), upper, scan, rounds, split)
    angle, exited = angle[ROTATION_ORDER], exited[ROTATION_ORDER] | ~ok
    reach_r = np.where(ok[:, None], angle.T, 0.0)                                  # (N, 6): +rx +ry +rz -rx ...
    reach = np.concatenate([reach_t[:, :3], reach_r[:, :3], reach_t[:, 3:], reach_r[:, 3:]], axis=-1)
    unlimited = np.concatenate([np.zeros((design.size, 3), bool), ~exited.T[:, :3] & ok[:, None],
                                np.zeros((design.size, 3), bool), ~exited.T[:, 3:] & ok[:, None]], axis=-1)
    plus, minus = reach[:, :6], reach[:, 6:]
    return Excursions(reach=reach, value=np.minimum(plus, minus), sign=np.where(minus < plus, -1.0, 1.0),
                      unlimited=unlimited)
