"""The coupling angle at moved poses and over the workspace (docs/model.md, "The model at a moved pose").

At a moved pose the symmetry blocks of the neutral pose are gone, so the modes come from a generic
symmetric-definite eigensolver: with ``M(pose) = T diag(m, m, m, Ixx, Iyy, Izz) T^T``,
``T = diag(R, R)``, every matrix is first written in platform-aligned twist coordinates (the
coupling indices do not depend on the twist coordinates), where ``M`` is the constant diagonal
``M_0`` and ``S = M_0^(-1/2)`` scales the rows; ``A = S K S`` is then decomposed by
``numpy.linalg.eigh`` (ascending eigenvalues ``lambda`` of ``K u = lambda M u``, eq. 12).  The
mass-normalised modes are ``U~ = S V``, the stiffness-normalised ones ``U = U~ diag(lambda)^(-1/2)``
(``U^T K U = I``, as at neutral), ``D~ = U~^T B U~`` and ``D_ij = sqrt(lambda_i / lambda_j) D~_ij``
(eq. 15); theta (eq. 17) and delta (eq. 4) as at neutral.  Both are independent of the order and the
signs of the modes.

Clusters of equal eigenvalues (neighbours closer than :data:`CLUSTER_TOLERANCE` of themselves): a
degenerate eigenspace has no preferred basis, and theta depends on the basis chosen in it.  sspm
takes the basis that **minimises theta**: the one a modal controller, free to choose any basis of the
eigenspace, would use.  It is found by rotating pairs of modes inside each cluster, each rotation the
exact minimiser of the off-diagonal sum over its angle (a sum of ``|a cos(psi) + b sin(psi)|`` terms is
concave between its zeros, so the minimum is at one of them), in sweeps until no rotation improves
it (a descent: exact for a single pair of modes; with several clusters it stops at a minimum over
every pair rotation, which in the symmetric cases the tests check is the symmetric path's value).  At the neutral pose with ``Ixx = Iyy`` (SIMONA) this gives the symmetry-adapted basis's theta
(docs/model.md, "Degenerate modes"); where no eigenvalues coincide the basis is the eigenvectors' and
the result equals the symmetric path of :mod:`sspm_cli.model.modal` to round-off.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .design import Design
from .samples import workspace_samples
from .pose import dense, dissipation_rows, gram_entries, joint_rates, leg_rows, pose_rows, strut_state
from .workspace import MotionLimits, neutral_within, pose_from_vector

#: Neighbouring eigenvalues closer than this fraction of themselves are one cluster (a degenerate
#: eigenspace).
CLUSTER_TOLERANCE = 1e-9
NORMALIZATIONS = ("stiffness", "mass")
_SWEEPS = 6


def as_pose_batch(pose):
    """Pose vectors as an array ``S + (6,)`` whose ``S`` broadcasts against the design axis: a single
    pose (6,) -> (1, 6); (P, 6) -> (P, 1, 6), P poses for every design; (P, N, 6) as given."""
    pose = np.asarray(pose, dtype=float)
    if pose.shape[-1] != 6:
        raise ValueError(f"a pose vector has 6 entries [x, y, z, rx, ry, rz], got shape {pose.shape}")
    if pose.ndim == 1:
        return pose[None, None, :]
    if pose.ndim == 2:
        return pose[:, None, :]
    return pose


def _scale(design: Design):
    """``diag(M_0)^(-1/2)`` (N, 6)."""
    mass = np.stack([design.mass] * 3 + [design.Ixx, design.Iyy, design.Izz], axis=-1)
    return 1.0 / np.sqrt(mass)


def scaled_matrices(design: Design, pose):
    """``A = S K S / k`` and ``B~ = S B S`` (..., 6, 6) in platform-aligned twist coordinates."""
    state = strut_state(design, pose, "platform")
    K = gram_entries([leg_rows(state)])
    B = gram_entries(dissipation_rows(joint_rates(state), design.limb), design.weights)
    s = _scale(design)
    return tuple(dense({(i, j): X[i, j] * (s[:, i] * s[:, j]) for (i, j) in X}) for X in (K, B))


def _off_diagonal(D):
    """``sum_{i != j} |D_ij|`` (...)."""
    return np.sum(np.abs(D), axis=(-2, -1)) - np.sum(np.abs(np.diagonal(D, axis1=-2, axis2=-1)), axis=-1)


def _ratios(eigenvalues, normalization: str):
    """``sqrt(lambda_i / lambda_j)`` (..., 6, 6) for stiffness-normalised modes, 1 for mass-normalised."""
    if normalization == "mass":
        return np.ones(eigenvalues.shape + eigenvalues.shape[-1:])
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.sqrt(eigenvalues[..., :, None] / eigenvalues[..., None, :])


def _joined(eigenvalues, tolerance: float = CLUSTER_TOLERANCE):
    """(..., 5) whether neighbouring ascending eigenvalues are one cluster: their gap is below
    ``tolerance`` of the larger one, or below the solver's round-off (``64 eps`` of the largest)."""
    scale = np.max(np.abs(eigenvalues), axis=-1, keepdims=True)
    gap = np.diff(eigenvalues, axis=-1)
    return gap <= np.maximum(tolerance * np.abs(eigenvalues[..., 1:]), 64 * np.finfo(float).eps * scale)


def clusters(eigenvalues, tolerance: float = CLUSTER_TOLERANCE):
    """The clusters (lists of mode indices, two or more) of one member's ascending eigenvalues."""
    gap = _joined(eigenvalues, tolerance)
    out, current = [], [0]
    for k, joined in enumerate(gap):
        if joined:
            current.append(k + 1)
        else:
            if len(current) > 1:
                out.append(current)
            current = [k + 1]
    if len(current) > 1:
        out.append(current)
    return out


def _pair_rotation(Dt, ratio, i, j):
    """The rotation of modes ``i, j`` (one cluster) that minimises the off-diagonal sum of
    ``ratio * (G^T Dt G)``: ``(G, value)``."""
    others = [k for k in range(Dt.shape[-1]) if k not in (i, j)]
    x, y = Dt[i, others], Dt[j, others]
    # zeros of c x - s y, of s x + c y (entries with the other modes), and of the (i, j) entry
    candidates = np.concatenate([[0.0], np.arctan2(x, y), np.arctan2(-y, x),
                                 [0.5 * np.arctan2(-2.0 * Dt[i, j], Dt[i, i] - Dt[j, j])]])
    G = np.broadcast_to(np.eye(Dt.shape[-1]), candidates.shape + Dt.shape).copy()
    c, s = np.cos(candidates), np.sin(candidates)
    G[:, i, i], G[:, j, i], G[:, i, j], G[:, j, j] = c, -s, s, c
    rotated = np.swapaxes(G, -1, -2) @ Dt @ G
    value = _off_diagonal(ratio * rotated)
    best = int(np.argmin(value))
    return G[best], value[best]


def resolve_clusters(eigenvalues, V, Dt, normalization: str):
    """Rotate the modes inside each cluster of equal eigenvalues to the basis that minimises theta
    (module docstring).  Arrays of one member: eigenvalues (6,), V (6, 6), Dt (6, 6); returns V, Dt."""
    groups = clusters(eigenvalues)
    if not groups:
        return V, Dt
    ratio = _ratios(eigenvalues, normalization)
    for group in groups:  # inside a cluster the ratios are 1 to round-off: make them exactly equal
        for k in group:
            ratio[k, :] = ratio[group[0], :]
            ratio[:, k] = ratio[:, group[0]]
    best = _off_diagonal(ratio * Dt)
    for _ in range(_SWEEPS):
        start = best
        for group in groups:
            for a in range(len(group)):
                for b in range(a + 1, len(group)):
                    G, value = _pair_rotation(Dt, ratio, group[a], group[b])
                    if value < best:
                        V, Dt, best = V @ G, G.T @ Dt @ G, value
        if best >= start * (1.0 - 1e-14):
            break
    return V, Dt


@dataclass(frozen=True)
class PoseCoupling:
    """Coupling indices at poses, shape ``broadcast(pose batch, (N,))`` (e.g. (P, N)).

    ``theta`` (rad, eq. 17) and ``delta`` (eq. 4), NaN where not ``valid`` (no geometry, or ``K`` not
    positive definite at the pose); ``eigenvalues`` (..., 6) of ``K/k u = lambda M u``, ascending.
    """

    theta: np.ndarray
    delta: np.ndarray
    valid: np.ndarray
    eigenvalues: np.ndarray


def _modal(design: Design, pose, normalization: str):
    """Eigenvalues, mass-normalised ``V`` of ``A`` (platform frame), ``D~``, ``D``, theta, delta, valid."""
    if normalization not in NORMALIZATIONS:
        raise ValueError(f"normalization must be one of {NORMALIZATIONS}")
    with np.errstate(invalid="ignore", divide="ignore"):
        A, Bt = scaled_matrices(design, pose)
        finite = np.all(np.isfinite(A), axis=(-2, -1)) & np.all(np.isfinite(Bt), axis=(-2, -1))
        if not np.all(finite):  # e.g. a U joint at its gimbal lock: placeholders, marked invalid below
            A = np.where(finite[..., None, None], A, np.eye(6))
            Bt = np.where(finite[..., None, None], Bt, 0.0)
        eigenvalues, V = np.linalg.eigh(A)
        Dt = np.swapaxes(V, -1, -2) @ Bt @ V
        degenerate = np.any(_joined(eigenvalues), axis=-1)
        for index in zip(*np.nonzero(degenerate & finite)):
            V[index], Dt[index] = resolve_clusters(eigenvalues[index], V[index], Dt[index], normalization)
        D = _ratios(eigenvalues, normalization) * Dt
        off = _off_diagonal(D)
        diagonal = np.sum(np.diagonal(D, axis1=-2, axis2=-1), axis=-1)
        theta = np.arctan2(off, diagonal)
        delta = off / (off + np.sum(np.abs(np.diagonal(D, axis1=-2, axis2=-1)), axis=-1))
    valid = finite & design.exists & (eigenvalues[..., 0] > 0) & np.isfinite(theta)
    return eigenvalues, V, Dt, D, theta, delta, valid


#: Members per block of :func:`pose_coupling`: small enough that a block's arrays stay in the cache.
BLOCK = 4096


def pose_coupling(design: Design, pose, normalization: str = "stiffness") -> PoseCoupling:
    """theta and delta of every design at every pose: ``pose`` (6,), (P, 6) (every pose for every
    design) or (P, N, 6); results (P, N) (:func:`as_pose_batch`).  Uses the design's limb type
    (:mod:`sspm_cli.model.pose`).  Computed in blocks of about :data:`BLOCK` (pose, design) pairs."""
    pose = as_pose_batch(pose)
    shape = np.broadcast_shapes(pose.shape[:-1], (design.size,))
    pose = np.broadcast_to(pose, shape + (6,)).reshape(-1, design.size, 6)
    out = {name: np.full(pose.shape[:2] + tail, np.nan) for name, tail in
           (("theta", ()), ("delta", ()), ("eigenvalues", (6,)))}
    valid = np.zeros(pose.shape[:2], dtype=bool)
    designs = max(1, min(design.size, BLOCK))
    poses = max(1, BLOCK // designs)
    for n0 in range(0, design.size, designs):
        part = design if designs == design.size else design.take(slice(n0, n0 + designs))
        columns = slice(n0, n0 + designs)
        for p0 in range(0, pose.shape[0], poses):
            rows = slice(p0, p0 + poses)
            eigenvalues, _, _, _, theta, delta, ok = _modal(part, pose[rows, columns], normalization)
            valid[rows, columns] = ok
            out["theta"][rows, columns] = np.where(ok, theta, np.nan)
            out["delta"][rows, columns] = np.where(ok, delta, np.nan)
            out["eigenvalues"][rows, columns] = np.where(ok[..., None], eigenvalues, np.nan)
    reshape = lambda x: x.reshape(shape + x.shape[2:])  # noqa: E731
    return PoseCoupling(theta=reshape(out["theta"]), delta=reshape(out["delta"]), valid=reshape(valid),
                        eigenvalues=reshape(out["eigenvalues"]))


@dataclass(frozen=True)
class PoseModes:
    """The full modal result at poses, in base-frame twist coordinates (``[v_COG, omega]``): ``M``,
    ``K_unit`` (``K / k``), ``B`` (..., 6, 6); ``eigenvalues`` (..., 6) ascending; ``U`` (..., 6, 6) the
    modes as columns, normalised as ``normalization`` says; ``D`` (..., 6, 6) (eq. 15); ``theta``,
    ``delta``, ``valid``."""

    M: np.ndarray
    K_unit: np.ndarray
    B: np.ndarray
    eigenvalues: np.ndarray
    U: np.ndarray
    D: np.ndarray
    theta: np.ndarray
    delta: np.ndarray
    valid: np.ndarray
    normalization: str


def pose_modes(design: Design, pose, normalization: str = "stiffness") -> PoseModes:
    """Everything :func:`pose_coupling` computes, plus ``M``, ``K``, ``B`` and the modes ``U`` in the base
    frame (for reports; shapes as in :func:`pose_coupling`)."""
    pose = as_pose_batch(pose)
    eigenvalues, V, _, D, theta, delta, valid = _modal(design, pose, normalization)
    rows = pose_rows(design, pose)
    _, R = pose_from_vector(pose)
    U = _scale(design)[..., :, None] * V                      # platform-aligned coordinates
    if normalization == "stiffness":
        with np.errstate(invalid="ignore", divide="ignore"):
            U = U / np.sqrt(eigenvalues)[..., None, :]
    U = np.concatenate([R @ U[..., :3, :], R @ U[..., 3:, :]], axis=-2)
    return PoseModes(M=rows.M, K_unit=rows.K_unit, B=rows.B, eigenvalues=eigenvalues, U=U, D=D,
                     theta=np.where(valid, theta, np.nan), delta=np.where(valid, delta, np.nan), valid=valid,
                     normalization=normalization)


@dataclass(frozen=True)
class WorkspaceCoupling:
    """theta over the step (e) workspace samples of each design (N,): ``max_deg`` the largest,
    ``mean_deg`` the volume-weighted mean (the plain mean over the samples where no sample has a
    volume weight), ``argmax_pose`` (N, 6) where the largest is; NaN where the design is invalid (no
    geometry, neutral length outside the stroke, or theta undefined at a sample)."""

    max_deg: np.ndarray
    mean_deg: np.ndarray
    argmax_pose: np.ndarray


def workspace_coupling(design: Design, limits: MotionLimits, samples=None) -> WorkspaceCoupling:
    """theta over ``samples`` (:func:`sspm_cli.model.samples.workspace_samples`, computed when ``None``)."""
    if samples is None:
        samples = workspace_samples(design, limits)
    theta = np.degrees(pose_coupling(design, samples.pose).theta)             # (Q, N)
    ok = neutral_within(design, limits) & np.all(np.isfinite(theta), axis=0)
    filled = np.where(np.isfinite(theta), theta, -np.inf)
    worst = np.argmax(filled, axis=0)
    columns = np.arange(design.size)
    weight = samples.weight
    total = np.sum(weight, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(total > 0, np.sum(weight * theta, axis=0) / total, np.mean(theta, axis=0))
    return WorkspaceCoupling(max_deg=np.where(ok, theta[worst, columns], np.nan), mean_deg=np.where(ok, mean, np.nan),
                             argmax_pose=np.where(ok[:, None], samples.pose[worst, columns], np.nan))
