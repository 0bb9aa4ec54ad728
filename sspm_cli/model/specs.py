"""Step (e) of the paper's procedure: the technical specifications a design must also meet.

The paper names "workspace volume, manipulability, dexterity, singularity, accuracy, actuator
interference and dynamic isotropy" without defining them; sspm defines them here (docs/reference/specs.md):

- **Homogenised Jacobian** ``J_h = J diag(I, I / L_c)`` at a pose ``(c, R)``: ``J`` has the rows
  ``[n_i^T, ((R a_i) x n_i)^T]`` with ``n_i = unit(c + R a_i - b_i)`` (eq. 1 at a moved pose), and
  ``J_h`` acts on ``[v, L_c w]``, ``L_c`` the characteristic length (default ``r_a``).  With its
  singular values ``sigma_1 >= ... >= sigma_6``: condition number ``sigma_1 / sigma_6``,
  manipulability ``sqrt(det(J_h^T J_h)) = prod sigma_k``, singularity margin ``sigma_6``, accuracy
  ``1 / sigma_6`` (the largest singular value of ``J_h^+``: pose error per unit strut error).
- **Global conditioning index**: the volume mean of ``1 / cond`` over the translational workspace.
- **Strut clearance**: the smallest segment-to-segment distance between two strut centre lines
  (:mod:`sspm_cli.model.segments`) minus the strut diameter.
- **Frequency spread** (dynamic isotropy): ``omega_max / omega_min = sqrt(lambda_max / lambda_min)``
  of ``K u = lambda M u`` (eq. 12), independent of the leg stiffness ``k``.
- Workspace volume and single-axis excursions: :mod:`sspm_cli.model.workspace`.
- **Coupling over the workspace**: the largest coupling angle theta (deg) over the workspace samples,
  on the model at a moved pose (:mod:`sspm_cli.model.pose_coupling`); the report adds the
  volume-weighted mean and the pose of the largest.

Condition number, manipulability, accuracy and frequency spread are taken at the neutral pose; the
global conditioning index, singularity margin and strut clearance over *workspace samples*: the neutral
pose, Gauss-Jacobi radial nodes on the rays of a sphere rule (the volume quadrature), the boundary
point of each ray, and points along all twelve single-axis excursions up to their limits.
Everything is batched over designs; one design is a batch of one.

How the batch is evaluated (the numbers are those of evaluating every sample in full): a large batch
goes through in blocks of :data:`BLOCK` designs; at the samples, ``sigma_min`` and ``sigma_max`` come
from the eigenvalues of ``J_h^T J_h`` (the SVD where that is ill-conditioned), the strut distances from
a one-candidate closed form for the pairs that can be closest; both only pick the candidates of each
minimum, whose value, pose and tie-break come from the SVD and the five-candidate segment distance.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields

import numpy as np

from .design import Design
from .geometry import joint_points
from .kinematics import pose_points, rotation_matrix
from .joints import cross_components
from .matrices import leg_jacobian, mass_diagonal, stiffness_unit
from .modal import MODE_LABELS, modal_basis
from .pose_coupling import workspace_coupling
from .samples import PATH_FRACTIONS as PATH_FRACTIONS  # the studies read the sample resolution here
from .samples import SAMPLE_POLAR, SAMPLE_RADIAL, WorkspaceSamples, workspace_samples
from .segments import segment_distance, segment_distance_squared, segment_minimum
from ..labels import AXES
from .workspace import (LIMIT_KINDS, MAX_ROTATION, Excursions, MotionLimits, TranslationWorkspace,
                        binding_limit, excursions, neutral_within, pose_from_vector,
                        translation_workspace)

AT_LEAST = "at least"
AT_MOST = "at most"


@dataclass(frozen=True)
class Quantity:
    """One step (e) quantity: its name (the ``specs`` key path), label, unit, the sense of its
    requirement (``None``: reported, never required) and the limits it needs (``limits`` keys).

    ``bounds`` (pydantic's ``gt``, ``ge``, ``lt``, ``le``) and ``description`` make its config field
    (``specs.<name>``, :class:`sspm_cli.config.schema.Specs`), which is built from this table.

    ``relax_step`` (in ``unit``) is the quantity's absolute step where a relative one means nothing:
    a limit of 0 is relaxed by it (``sspm optimize``'s binding specs) and a margin against a limit of
    0 is measured in it (:func:`relative_margin`)."""

    name: str
    label: str
    unit: str
    sense: str | None
    needs: tuple[str, ...] = ()
    bounds: Mapping[str, float] = field(default_factory=dict, hash=False)
    description: str = ""
    relax_step: float | None = None


QUANTITIES = (
    Quantity("workspace_volume", "workspace volume", "m^3", AT_LEAST, ("stroke",), {"gt": 0},
             "constant-orientation translational workspace, m^3, at least", 0.01),
    *(Quantity(f"excursions.{axis}", f"excursion {axis}", "m" if axis in "xyz" else "rad", AT_LEAST, ("stroke",),
               {"gt": 0}, f"at least, {'m' if axis in 'xyz' else 'rad'}", 0.01)
      for axis in AXES),
    Quantity("condition_number", "condition number (neutral)", "", AT_MOST, (), {"ge": 1},
             "homogenised Jacobian at the neutral pose, at most", 0.5),
    Quantity("manipulability", "manipulability (neutral)", "", None),
    Quantity("global_conditioning", "global conditioning index", "", AT_LEAST, ("stroke",), {"gt": 0, "le": 1},
             "mean of 1/cond over the workspace, at least", 0.01),
    Quantity("singularity_margin", "singularity margin", "", AT_LEAST, ("stroke",), {"gt": 0},
             "min over the workspace of sigma_min(J_h), at least", 0.01),
    Quantity("strut_clearance", "strut clearance", "m", AT_LEAST, ("stroke", "strut_diameter"), {},
             "min strut centre-line distance minus strut_diameter, m, at least", 0.005),
    Quantity("frequency_spread", "frequency spread", "", AT_MOST, (), {"ge": 1},
             "omega_max / omega_min of the undamped modes, at most", 0.5),
    Quantity("accuracy", "accuracy (neutral)", "", AT_MOST, (), {"gt": 0},
             "max singular value of J_h^-1 at the neutral pose, at most", 0.1),
    Quantity("coupling_over_workspace", "coupling over the workspace", "deg", AT_MOST, ("stroke",),
             {"gt": 0, "lt": 90}, "largest coupling angle theta over the workspace samples, deg, at most", 1.0),
)
QUANTITY = {q.name: q for q in QUANTITIES}


def relative_margin(name: str, value, required: float):
    """The margin of ``value`` against the limit ``required`` of spec ``name``, ``>= 0`` when met:
    relative, ``value / required - 1`` (at least) or ``1 - value / required`` (at most), for a limit
    above 0; below 0 the same shortfall over ``|required|``; for a limit of 0, in units of the
    quantity's :attr:`Quantity.relax_step` (a relative margin is undefined there)."""
    at_least = QUANTITY[name].sense == AT_LEAST
    if required > 0:
        ratio = value / required
        return ratio - 1.0 if at_least else 1.0 - ratio
    scale = abs(required) if required != 0 else QUANTITY[name].relax_step
    return (value - required if at_least else required - value) / scale


def margin_value(name: str, margin, required: float):
    """The value whose :func:`relative_margin` against ``required`` is ``margin`` (its inverse)."""
    at_least = QUANTITY[name].sense == AT_LEAST
    if required > 0:
        return (margin + 1.0) * required if at_least else (1.0 - margin) * required
    scale = abs(required) if required != 0 else QUANTITY[name].relax_step
    return required + margin * scale if at_least else required - margin * scale


#: The quantities a config can require (``specs``): every one with a sense.
SPEC_QUANTITIES = tuple(q for q in QUANTITIES if q.sense is not None)
#: The quantities that can split an alpha + beta line in ``sspm optimize`` (``optimize.tie_break``), the
#: default first; each is best at its largest (at least) or smallest (at most).
TIE_BREAKS = ("strut_clearance", "condition_number", "global_conditioning", "singularity_margin", "workspace_volume")


# ---------------------------------------------------------------------------------------------
# the Jacobian and its indices

def pose_jacobian(design: Design, c, R):
    """The leg Jacobian at poses: rows ``[n_i^T, ((R a_i) x n_i)^T]``, broadcast(S, (N,)) + (2p, 6).

    ``n_i = unit(c + R a_i - b_i)`` (eq. A1); the strut extension rate is ``J [c_dot, w]`` with ``w``
    the platform's angular velocity in the base frame (pose shapes as in :mod:`sspm_cli.model.kinematics`).
    """
    a, b = joint_points(design)
    c = np.asarray(c, dtype=float)[..., None, :]
    R = np.asarray(R, dtype=float)[..., None, :, :]
    moved = pose_points(a, c, R)                 # c + R a
    strut = moved - b
    n = strut / np.linalg.norm(strut, axis=-1, keepdims=True)
    return leg_jacobian(np.broadcast_to(moved - c, n.shape), n)


def homogenised(jacobian, characteristic_length):
    """``J_h = J diag(I, I / L_c)`` (..., N, 2p, 6) with ``L_c`` (N,): acts on ``[v, L_c w]``."""
    scale = np.concatenate([np.ones((np.size(characteristic_length), 3)),
                            np.broadcast_to(1.0 / np.asarray(characteristic_length, dtype=float)[:, None],
                                            (np.size(characteristic_length), 3))], axis=-1)
    return jacobian * scale[:, None, :]


def singular_values(jacobian):
    """Singular values (..., 6), largest first; NaN for a Jacobian with non-finite entries (a design
    whose geometry does not exist)."""
    finite = np.all(np.isfinite(jacobian), axis=(-2, -1))
    sigma = np.linalg.svd(np.where(finite[..., None, None], jacobian, 0.0), compute_uv=False)
    return np.where(finite[..., None], sigma, np.nan)


def condition_number(sigma):
    """``sigma_max / sigma_min`` (inf at a singularity)."""
    with np.errstate(divide="ignore"):
        return sigma[..., 0] / sigma[..., -1]


def manipulability(sigma):
    """``sqrt(det(J_h^T J_h))``: the product of the singular values."""
    return np.prod(sigma, axis=-1)


def accuracy(sigma):
    """The largest singular value of ``J_h^+``: ``1 / sigma_min`` (pose error per unit strut error)."""
    with np.errstate(divide="ignore"):
        return 1.0 / sigma[..., -1]


def frequency_spread(design: Design):
    """``omega_max / omega_min`` (N,) of the undamped modes and the mode indices (N, 2) (max, min)."""
    lam = modal_basis(stiffness_unit(design), mass_diagonal(design)).eigenvalues
    high, low = np.argmax(lam, axis=-1), np.argmin(lam, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        spread = np.sqrt(np.max(lam, axis=-1) / np.min(lam, axis=-1))
    return spread, np.stack([high, low], axis=-1)


def strut_pairs(struts: int):
    """Index arrays ``(i, j)`` of every unordered pair of struts, ``i < j``."""
    return np.triu_indices(struts, k=1)


def strut_distances(design: Design, c, R):
    """Centre-line distance (..., N, pairs) of every pair of struts (:func:`strut_pairs`) at poses: the
    segments from each lower joint ``b_i`` to its moved upper joint ``c + R a_i``."""
    a, b = joint_points(design)
    upper = pose_points(a, np.asarray(c, dtype=float)[..., None, :], np.asarray(R, dtype=float)[..., None, :, :])
    b = np.broadcast_to(b, upper.shape)
    i, j = strut_pairs(design.struts)
    return segment_distance(b[..., i, :], upper[..., i, :], b[..., j, :], upper[..., j, :])[0]


# ---------------------------------------------------------------------------------------------
# indices over the samples, batched

#: The fast estimates (eigenvalues of ``J_h^T J_h``, one-candidate segment distances) only choose the
#: candidates: the minima reported are the SVD's and :func:`segment_distance`'s at every sample within
#: this relative margin of the smallest estimate, and the first of the smallest wins, so values, poses and
#: ties are those of a full evaluation by those two.
CANDIDATE_MARGIN = 1e-7
#: Where ``lambda_min / lambda_max`` of ``J_h^T J_h`` is below this (``cond(J_h)`` above ~300), its
#: eigenvalues would lose more than ~1e-10 of ``sigma_min``'s relative accuracy: such samples take the SVD.
ILL_CONDITIONED = 1e-5


def _first_minimum(estimate, exact, margin: float, absolute=0.0):
    """Per design, the first index (over axis 0 of ``estimate`` (Q, N)) of the smallest exact value, and
    that value.  ``estimate`` is within ``margin`` (relative, plus ``absolute`` (N,)) of the exact values;
    ``exact(q, n)`` gives them at index arrays.  Where a design's estimates hold NaN (or are all inf),
    its first NaN (first inf) is taken, as :func:`numpy.argmin` would."""
    columns = np.arange(estimate.shape[1])
    first = np.argmin(estimate, axis=0)
    low = estimate[first, columns]
    index, value = first.copy(), np.full(estimate.shape[1], np.nan)
    finite = np.isfinite(low)
    with np.errstate(invalid="ignore"):
        bound = np.where(finite, low + margin * np.abs(low) + absolute, -np.inf)
        q, k = np.nonzero(estimate <= bound)
    if q.size:
        exact_value = exact(q, k)
        order = np.lexsort((q, exact_value, k))
        keep = order[np.unique(k[order], return_index=True)[1]]
        index[k[keep]], value[k[keep]] = q[keep], exact_value[keep]
    value[~finite] = low[~finite]
    return index, value


def _upper_joints(a, c, R):
    """The upper joints ``c + R a`` (eq. A1) at sample poses, component-major: 3 arrays (Q, N, 2p) for ``c``
    (Q, N, 3) and ``R`` (Q, N, 3, 3) (the arithmetic of :func:`~sspm_cli.model.kinematics.pose_points`)."""
    return tuple(c[..., k, None] + (R[..., k, 0, None] * a[..., 0] + R[..., k, 1, None] * a[..., 1]
                                    + R[..., k, 2, None] * a[..., 2]) for k in range(3))


def _sample_jacobian(design: Design, samples: WorkspaceSamples, characteristic_length, q, k):
    """``J_h`` (K, 2p, 6) at samples ``q`` of designs ``k`` (index arrays), as :func:`pose_jacobian`."""
    c, R = pose_from_vector(samples.pose[q, k])
    return homogenised(pose_jacobian(design.take(k), c, R), characteristic_length[k])


def sample_indices(design: Design, samples: WorkspaceSamples, characteristic_length, strut_diameter=None) -> dict:
    """Global conditioning index, singularity margin and (with ``strut_diameter``) strut clearance over the
    samples: name -> (value (N,), pose (N, 6), cause).

    The singular values of ``J_h`` at every sample come from the eigenvalues of ``J_h^T J_h``
    (``sigma^2``), the SVD where that is ill-conditioned and at the candidates of each minimum
    (:data:`CANDIDATE_MARGIN`).  Strut distances: every pair of neighbouring struts (sharing a joint pair)
    by :func:`segment_distance_squared`; any other pair only where its lower bound, the neutral
    distance less the two upper joints' displacements, does not rule it out.
    """
    L_c = np.asarray(characteristic_length, dtype=float)
    a, b = joint_points(design)
    pose = samples.pose
    rotated = np.nonzero(np.any(pose[..., 3:] != 0.0, axis=(1, 2)))[0]
    upper = tuple(pose[..., k, None] + a[..., k] for k in range(3))       # R = I
    if rotated.size:
        moved = _upper_joints(a, pose[rotated, :, :3], rotation_matrix(pose[rotated, :, 3:]))
        for k in range(3):
            upper[k][rotated] = moved[k]
    strut = tuple(upper[k] - b[..., k] for k in range(3))
    length_sq = strut[0] * strut[0] + strut[1] * strut[1] + strut[2] * strut[2]
    length = np.sqrt(length_sq)
    n = tuple(x / length for x in strut)
    arm = tuple(upper[k] - pose[..., k, None] for k in range(3))
    scale = (1.0 / L_c)[:, None]
    jacobian = np.stack(n + tuple(x * scale for x in cross_components(arm, n)), axis=-1)  # (Q, N, 2p, 6)
    finite = np.all(np.isfinite(jacobian), axis=(-2, -1))
    gram = np.matmul(np.swapaxes(jacobian, -1, -2), jacobian)
    gram[~finite] = 0.0
    lam = np.linalg.eigvalsh(gram)
    with np.errstate(invalid="ignore", divide="ignore"):
        sigma_min = np.where(finite, np.sqrt(np.maximum(lam[..., 0], 0.0)), np.nan)
        sigma_max = np.where(finite, np.sqrt(lam[..., -1]), np.nan)
        inverse_cond = sigma_min / sigma_max
        ill = np.nonzero(finite & ~(lam[..., 0] >= ILL_CONDITIONED * lam[..., -1]))
    if ill[0].size:
        sigma = singular_values(_sample_jacobian(design, samples, L_c, *ill))
        sigma_min[ill] = sigma[:, -1]
        inverse_cond[ill] = 1.0 / condition_number(sigma)

    def exact_sigma(q, k):
        return singular_values(_sample_jacobian(design, samples, L_c, q, k))

    out: dict[str, tuple] = {}
    weighted = samples.weight > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        gci = np.sum(samples.weight * inverse_cond, axis=0) / np.sum(samples.weight, axis=0)
    worst, _ = _first_minimum(np.where(weighted, inverse_cond, np.inf),
                              lambda q, k: 1.0 / condition_number(exact_sigma(q, k)), CANDIDATE_MARGIN)
    out["global_conditioning"] = (gci, _take(pose, worst), {"text": "largest cond"})
    lowest, margin = _first_minimum(sigma_min, lambda q, k: exact_sigma(q, k)[:, -1], CANDIDATE_MARGIN)
    out["singularity_margin"] = (margin, _take(pose, lowest), {"text": "smallest sigma_min"})
    if strut_diameter is not None:
        where, closest, pair = _closest_struts(design, samples, a, b, upper, strut, length_sq)
        i, j = strut_pairs(design.struts)
        out["strut_clearance"] = (closest - strut_diameter, _take(pose, where),
                                  {"pair": np.stack([i[pair], j[pair]], axis=-1)})
    return out


def neighbour_pairs(p: int):
    """(2p,) indices into :func:`strut_pairs` of the struts that share a joint pair: ``2k, 2k+1`` (the upper
    pair at azimuth 2 pi k / p) and ``2k, 2k+3`` (mod 2p; the lower pair at (2k+1) pi / p)."""
    i, j = strut_pairs(2 * p)
    k = 2 * np.arange(p)
    lookup = {(x, y): m for m, (x, y) in enumerate(zip(i.tolist(), j.tolist()))}
    wanted = [(min(int(x), int(y)), max(int(x), int(y))) for x, y in zip(np.r_[k, k], np.r_[k + 1, (k + 3) % (2 * p)])]
    return np.array([lookup[w] for w in wanted])


#: The one-candidate squared distances are within ``~eps`` of the squared lengths of the five-candidate
#: ones: candidates of the clearance are within this of the smallest, times ``L^2``.
SQUARED_MARGIN = 1e-12


def _closest_struts(design: Design, samples: WorkspaceSamples, a, b, upper, strut, length_sq):
    """Per design, the sample index, distance and pair index of the closest two strut centre lines over
    the samples (the first of the smallest in sample then pair order, as one array of all distances gives)."""
    Q, N = samples.pose.shape[:2]
    i, j = strut_pairs(design.struts)
    P = i.size
    estimate = np.full((Q, P, N), np.inf)
    r = tuple(b[..., k][:, i] - b[..., k][:, j] for k in range(3))                  # (N, P)
    near = neighbour_pairs(design.p)
    estimate[:, near] = np.moveaxis(segment_distance_squared(
        tuple(x[:, :, i[near]] for x in strut), tuple(x[:, :, j[near]] for x in strut),
        tuple(x[:, near] for x in r), length_sq[:, :, i[near]], length_sq[:, :, j[near]]), -1, 1)
    absolute = SQUARED_MARGIN * np.where(np.isfinite(design.L), design.L, 0.0) ** 2
    with np.errstate(invalid="ignore"):
        # no candidate's exact distance exceeds this: the candidates' estimates are within `absolute` of
        # the smallest neighbour estimate, and the exact squares within `absolute` of the estimates
        bound = (1.0 + 1e-9) * np.sqrt(np.min(estimate[:, near], axis=(0, 1)) + 2.0 * absolute)  # (N,)
    others = np.setdiff1d(np.arange(P), near)
    if others.size:
        # a segment whose moving end moves by delta moves nowhere by more: distance >= neutral - both deltas
        neutral = segment_distance(b[:, i[others]], a[:, i[others]], b[:, j[others]], a[:, j[others]])[0]
        shift = np.sqrt(sum((upper[k] - a[..., k]) ** 2 for k in range(3)))              # (Q, N, 2p)
        with np.errstate(invalid="ignore"):
            possible = neutral - shift[..., i[others]] - shift[..., j[others]] <= bound[:, None]
        q, k, m = np.nonzero(possible)
        if q.size:
            pairs = others[m]
            estimate[q, pairs, k] = segment_distance_squared(
                tuple(x[q, k, i[pairs]] for x in strut), tuple(x[q, k, j[pairs]] for x in strut),
                tuple(x[k, pairs] for x in r), length_sq[q, k, i[pairs]], length_sq[q, k, j[pairs]])
    # NaN geometry: the first entry, as argmin over all distances gives
    estimate[:, :, ~np.all(np.isfinite(b), axis=(1, 2))] = np.nan

    def exact(flat, k):
        q, pairs = np.divmod(flat, P)
        row = (q * N + k) * design.struts  # flat indices into the (Q, N, 2p) and (N, P) arrays
        first, second = (tuple(np.take(x, row + m[pairs]) for x in strut) for m in (i, j))
        return segment_minimum(first, second, tuple(np.take(x, k * P + pairs) for x in r))

    flat, closest = _first_minimum(estimate.reshape(Q * P, N), exact, 0.0, absolute)
    where, pair = np.divmod(flat, P)
    return where, closest, pair


# ---------------------------------------------------------------------------------------------
# the evaluation

@dataclass(frozen=True)
class SpecEvaluation:
    """Step (e) quantities of a batch of N designs.

    ``values``: name -> (N,) (NaN where the quantity needs a limit that was not given);
    ``poses``: name -> (N, 6), the pose vector ``[x, y, z, rx, ry, rz]`` that limits the quantity;
    ``causes``: name -> arrays saying what limits it there (see :meth:`describe`);
    ``required``: the specs given, name -> value; ``workspace``, ``excursions``, ``samples``: the
    underlying results (``None`` without limits).
    """

    values: dict
    poses: dict
    causes: dict
    required: dict
    characteristic_length: np.ndarray
    limits: MotionLimits | None = None
    strut_diameter: float | None = None
    workspace: object = None
    excursions: object = None
    samples: WorkspaceSamples | None = None
    missing: dict = field(default_factory=dict)

    @property
    def size(self) -> int:
        return int(self.characteristic_length.shape[0])

    def ok(self, name: str):
        """(N,) whether the design meets the spec ``name`` (False where its value is NaN)."""
        value, required = self.values[name], self.required[name]
        with np.errstate(invalid="ignore"):
            return value >= required if QUANTITY[name].sense == AT_LEAST else value <= required

    def margins(self) -> dict:
        """name -> (N,) relative margin of every spec given, ``>= 0`` when met: ``value / required - 1``
        (at least) or ``1 - value / required`` (at most) (:func:`relative_margin`: a limit <= 0 too); NaN
        where the value is."""
        return {name: relative_margin(name, self.values[name], required) for name, required in self.required.items()}

    @property
    def passed(self):
        """(N,) every spec given is met."""
        result = np.ones(self.size, dtype=bool)
        for name in self.required:
            result &= self.ok(name)
        return result

    def describe(self, name: str, index: int = 0) -> str:
        """What limits quantity ``name`` of design ``index``, in words."""
        cause = self.causes.get(name, {})
        if "unlimited" in cause and cause["unlimited"][index]:
            return f"no limit reached up to {MAX_ROTATION:.4g} rad"
        if "strut" in cause:
            return f"strut {int(cause['strut'][index])} {LIMIT_KINDS[int(cause['limit'][index])]}"
        if "pair" in cause:
            i, j = cause["pair"][index]
            return f"struts {int(i)} and {int(j)}"
        if "mean_deg" in cause:
            return f"largest theta; mean {cause['mean_deg'][index]:.4g} deg"
        if "modes" in cause:
            high, low = cause["modes"][index]
            return f"{MODE_LABELS[int(high)]} / {MODE_LABELS[int(low)]}"
        return cause.get("text", "")


def _take(array, index):
    """``array[index[n], n]`` for an array (Q, N, ...) and indices (N,)."""
    return array[index, np.arange(array.shape[1])]


#: Designs per block: :func:`evaluate_specs` works through a larger batch in blocks, whose arrays stay in
#: cache (every design's evaluation is independent of the others).
BLOCK = 32


def evaluate_specs(design: Design, limits: MotionLimits | None = None, required: dict | None = None,
                   strut_diameter: float | None = None, characteristic_length=None,
                   volume_polar: int | None = None, sample_polar: int = SAMPLE_POLAR,
                   sample_radial: int = SAMPLE_RADIAL, coupling: bool | None = None) -> SpecEvaluation:
    """Every step (e) quantity of a batch (see the module docstring), and which pose limits it.

    ``limits`` ``None``: only the neutral-pose quantities (condition number, manipulability, accuracy,
    frequency spread); the others are NaN and listed in ``missing`` with the limit they need.
    ``required``: spec name -> required value (the config's ``specs``).  ``characteristic_length``:
    ``L_c`` (m), scalar or (N,); default ``r_a``.  ``coupling``: compute the coupling over the workspace
    (theta at every sample pose, the costliest quantity); ``None``: only when it is ``required``
    (otherwise its value is NaN, "not computed").
    """
    n = design.size
    required = dict(required or {})
    unknown = set(required) - set(QUANTITY)
    if unknown:
        raise ValueError(f"unknown specs: {sorted(unknown)}")
    L_c = design.r_a if characteristic_length is None else np.broadcast_to(
        np.asarray(characteristic_length, dtype=float), (n,))
    options: dict = dict(required=required, strut_diameter=strut_diameter, volume_polar=volume_polar,
                   sample_polar=sample_polar, sample_radial=sample_radial, coupling=coupling)
    if n <= BLOCK:
        return _evaluate_block(design, limits, L_c, **options)
    parts = []
    for start in range(0, n, BLOCK):
        rows = slice(start, start + BLOCK)
        part_limits = None if limits is None else MotionLimits(
            stroke_min=limits.stroke_min[rows], stroke_max=limits.stroke_max[rows], joint_angle=limits.joint_angle)
        parts.append(_evaluate_block(design.take(rows), part_limits, L_c[rows], **options))
    return _joined(parts, limits)


def _joined(parts, limits):
    """One :class:`SpecEvaluation` of the blocks ``parts`` in order (arrays joined along the design axis)."""
    def join(items, axis=0):
        first = items[0]
        if isinstance(first, np.ndarray):
            return np.concatenate(items, axis=axis)
        if isinstance(first, dict):
            return {key: join([item[key] for item in items], axis) for key in first}
        if isinstance(first, (TranslationWorkspace, Excursions, WorkspaceSamples)):
            axis = 1 if isinstance(first, WorkspaceSamples) else 0
            return type(first)(**{f.name: join([getattr(item, f.name) for item in items], axis)
                                  for f in fields(first)})
        return first                                   # the same in every block: text, numbers, None

    whole = {f.name: join([getattr(part, f.name) for part in parts]) for f in fields(SpecEvaluation)}
    return SpecEvaluation(**(whole | {"limits": limits}))


#: The neutral-pose quantities of the homogenised Jacobian's singular values, by name.
NEUTRAL_INDICES = {"condition_number": condition_number, "manipulability": manipulability, "accuracy": accuracy}


@dataclass
class _Found:
    """What one block's evaluation has found so far: name -> value (N,), pose (N, 6) and cause."""

    values: dict = field(default_factory=dict)
    poses: dict = field(default_factory=dict)
    causes: dict = field(default_factory=dict)
    missing: dict = field(default_factory=dict)

    def put(self, name: str, value, pose, cause=None) -> None:
        self.values[name], self.poses[name] = value, pose
        if cause is not None:
            self.causes[name] = cause

    def unknown(self, name: str, n: int, needs=None, cause=None) -> None:
        """``name`` has no value (NaN): it needs ``needs`` (limits), or was not computed (``cause``)."""
        self.put(name, np.full(n, np.nan), np.full((n, 6), np.nan), cause)
        if needs:
            self.missing[name] = needs


def _evaluate_block(design: Design, limits: MotionLimits | None, L_c, required: dict, strut_diameter,
                    volume_polar, sample_polar: int, sample_radial: int,
                    coupling: bool | None = None) -> SpecEvaluation:
    """:func:`evaluate_specs` of one block."""
    n = design.size
    neutral = np.zeros((n, 6))
    found = _Found()
    sigma0 = singular_values(homogenised(pose_jacobian(design, np.zeros(3), np.eye(3)), L_c))
    for name, index in NEUTRAL_INDICES.items():
        found.put(name, index(sigma0), neutral, {"text": "at neutral"})
    spread, modes = frequency_spread(design)
    found.put("frequency_spread", spread, neutral, {"modes": modes})
    workspace = excursion_result = samples = None
    if limits is None:
        for q in QUANTITIES:
            if q.needs:
                found.unknown(q.name, n, q.needs)
    else:
        workspace, excursion_result = _reach(design, limits, volume_polar, found)
        samples = workspace_samples(design, limits, excursion_result, sample_polar, sample_radial)
        for name, (value, pose, cause) in sample_indices(design, samples, L_c, strut_diameter).items():
            found.put(name, value, pose, cause)
        if strut_diameter is None:
            found.unknown("strut_clearance", n, ("strut_diameter",))
        # theta at the same samples, on the model at a moved pose (docs/model.md)
        if coupling or (coupling is None and "coupling_over_workspace" in required):
            result = workspace_coupling(design, limits, samples)
            found.put("coupling_over_workspace", result.max_deg, result.argmax_pose, {"mean_deg": result.mean_deg})
        else:
            found.unknown("coupling_over_workspace", n, cause={"text": "not computed"})
        ok = neutral_within(design, limits)
        for name in ("global_conditioning", "singularity_margin", "strut_clearance"):
            found.values[name] = np.where(ok, found.values[name], np.nan)
    return SpecEvaluation(values=found.values, poses=found.poses, causes=found.causes, required=required,
                          characteristic_length=np.asarray(L_c, dtype=float), limits=limits,
                          strut_diameter=strut_diameter, workspace=workspace, excursions=excursion_result,
                          samples=samples, missing=found.missing)


def _reach(design: Design, limits: MotionLimits, volume_polar, found: _Found):
    """The workspace volume (limited where the boundary is nearest to neutral) and the six single-axis
    excursions, into ``found``; returns the :class:`TranslationWorkspace` and the :class:`Excursions`."""
    n = design.size
    workspace = translation_workspace(design, limits, **({"polar": volume_polar} if volume_polar else {}))
    nearest = np.concatenate([workspace.min_reach[:, None] * workspace.min_reach_direction, np.zeros((n, 3))], -1)
    found.put("workspace_volume", workspace.volume, nearest, _binding(design, limits, nearest))
    excursion_result = excursions(design, limits)
    ends = excursion_result.limiting_pose()                                   # (N, 6 axes, 6)
    binding = _binding(design, limits, np.moveaxis(ends, 1, 0))               # arrays (6, N)
    rotation_free = excursion_result.unlimited.reshape(n, 2, 6)
    for k, axis in enumerate(AXES):
        free = np.where(excursion_result.sign[:, k] > 0, rotation_free[:, 0, k], rotation_free[:, 1, k])
        found.put(f"excursions.{axis}", excursion_result.value[:, k], ends[:, k],
                  {"strut": binding["strut"][k], "limit": binding["limit"][k], "unlimited": free})
    return workspace, excursion_result


def _binding(design: Design, limits: MotionLimits, pose):
    """The binding limit at pose vectors (..., N, 6): ``{"strut": (..., N), "limit": (..., N)}``."""
    c, R = pose_from_vector(pose)
    strut, limit = binding_limit(design, limits, c, R)
    return {"strut": strut, "limit": limit}
