"""What the damping coupling does to the machine: exact damped modes, non-proportionality indices,
and the free response.

The linearised dynamics at the neutral pose are ``M x'' + B x' + K x = 0`` (``x`` the platform pose
``[x, y, z, rx, ry, rz]``, ``M = M_t``, ``B = B_t`` of eq. 23, ``K = k J^T J`` of eq. 1).  Their exact
modes are the eigenpairs of the state matrix

    A = [[0, I], [-M^-1 K, -M^-1 B]],   A [phi; s phi] = s [phi; s phi],

i.e. the roots of ``det(s^2 M + s B + K) = 0``.  The paper's decoupling (eqs. 15-17) drops the
off-diagonal entries of ``D`` and keeps, per mode, ``q'' + D_ii q' + k lambda_i q = 0`` (the
proportional-damping approximation); the difference between the two eigenvalue sets is what
theta means for the machine.

Every function works on stacks ``(..., n, n)``.  At the neutral pose ``M``, ``B`` and ``K`` split
into the symmetry blocks ``{rz}``, ``{y, rx}``, ``{z}``, ``{x, ry}`` (docs/model.md, "Modal analysis and the index"), and
:func:`damped_modes` solves each block on its own, exactly like :mod:`sspm_cli.model.modal`: modes never mix
across blocks, so when ``Ixx = Iyy`` the degenerate pairs are still resolved deterministically (a
12 x 12 eigensolver would return an arbitrary basis of each degenerate pair, and its MPC values
would depend on round-off).

Indices of non-proportionality:

- Mode phase collinearity (Pappa, Elliott & Schenk 1993) of a complex mode ``phi``, computed in
  mass-weighted coordinates ``M^(1/2) phi`` so that it does not depend on the units of the twist:
  ``MPC = |phi^T M phi|^2 / (phi^H M phi)^2``.  This equals the usual
  ``((l1 - l2) / (l1 + l2))^2`` with ``l1, l2`` the eigenvalues of ``[[Re.Re, Re.Im], [Re.Im,
  Im.Im]]``: 1 for a real (monophase) mode, 0 for a circular one.
- The normalised commutator ``||B M^-1 K - K M^-1 B||_F / (||B||_F ||M^-1||_F ||K||_F)``, zero
  exactly when the damping is classical (Caughey & O'Kelly 1965); homogeneous of degree 0 in ``B``
  and in ``K``, so it does not depend on the leg stiffness ``k``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .matrices import mass_matrix
from .modal import _PAIRS, _SINGLES
from .evaluate import Evaluation

#: Symmetry blocks at the neutral pose: (mode columns, twist indices), in the order of MODE_LABELS.
SYMMETRY_BLOCKS = tuple(((column,), (index,)) for column, index in _SINGLES) + tuple(
    (columns, indices) for columns, indices, _ in _PAIRS)


def state_matrix(M, B, K):
    """``A = [[0, I], [-M^-1 K, -M^-1 B]]`` (..., 2n, 2n) of ``M x'' + B x' + K x = 0``."""
    M, B, K = (np.asarray(X, dtype=float) for X in (M, B, K))
    n = M.shape[-1]
    lower = -np.linalg.solve(M, np.concatenate([K, B], axis=-1))
    upper = np.broadcast_to(np.concatenate([np.zeros((n, n)), np.eye(n)], axis=-1), lower.shape)
    return np.concatenate([upper, lower], axis=-2)


def mode_phase_collinearity(shapes, M):
    """MPC ``|phi^T M phi|^2 / (phi^H M phi)^2`` (...) of complex mode shapes (..., n, modes).

    Pappa, Elliott & Schenk (1993), in mass-weighted coordinates (see the module docstring).
    """
    M = np.asarray(M, dtype=float)
    Mphi = M @ shapes
    bilinear = np.sum(shapes * Mphi, axis=-2)                  # phi^T M phi (complex)
    hermitian = np.sum(np.conj(shapes) * Mphi, axis=-2).real   # phi^H M phi (> 0)
    return np.abs(bilinear) ** 2 / hermitian**2


def normalized_commutator(M, B, K):
    """``||B M^-1 K - K M^-1 B||_F / (||B||_F ||M^-1||_F ||K||_F)`` (...): zero iff classical damping
    (Caughey & O'Kelly 1965)."""
    M, B, K = (np.asarray(X, dtype=float) for X in (M, B, K))
    M_inv = np.linalg.inv(M)
    commutator = B @ M_inv @ K - K @ M_inv @ B
    norm = lambda X: np.linalg.norm(X, axis=(-2, -1))  # noqa: E731 (Frobenius)
    with np.errstate(invalid="ignore", divide="ignore"):
        return norm(commutator) / (norm(B) * norm(M_inv) * norm(K))


@dataclass(frozen=True)
class DampedModes:
    """Exact damped modes matched to the undamped ones (columns in the reference modes' order).

    ``eigenvalues`` (..., n): one root ``s`` per mode, the one with ``Im s > 0`` (an overdamped mode's
    two real roots: the slower one); ``partners`` (..., n): the mode's other root (the conjugate, or
    the faster real root); ``shapes`` (..., n, n): displacement parts ``phi`` of the representative
    roots, columns are modes; ``mpc`` (..., n).  The natural frequency and damping ratio of a mode are
    defined from its two roots, ``s^2 + 2 zeta omega s + omega^2 = (s - s1)(s - s2)``, which covers
    under- and overdamped modes alike.
    """

    eigenvalues: np.ndarray
    partners: np.ndarray
    shapes: np.ndarray
    mpc: np.ndarray

    @property
    def natural_frequency(self) -> np.ndarray:
        """``omega = sqrt(s1 s2)`` in rad/s (``|s|`` for a complex pair)."""
        return np.sqrt(np.real(self.eigenvalues * self.partners))

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.natural_frequency / (2.0 * np.pi)

    @property
    def damping_ratio(self) -> np.ndarray:
        """``zeta = -(s1 + s2) / (2 omega)`` (``-Re s / |s|`` for a complex pair)."""
        return -np.real(self.eigenvalues + self.partners) / (2.0 * self.natural_frequency)


def _representatives(roots):
    """Order the two roots of each mode (..., 2) as (representative, partner)."""
    first, second = roots[..., 0], roots[..., 1]
    # complex pair: Im > 0 first; real pair: the slower (larger real part) first
    key_first = np.where(np.abs(first.imag) > 0, first.imag, first.real)
    key_second = np.where(np.abs(second.imag) > 0, second.imag, second.real)
    swap = key_second > key_first
    return np.where(swap, second, first), np.where(swap, first, second), swap


def _take(array, index):
    """``array[..., index]`` per stack member (``index`` shaped like ``array[..., 0]``)."""
    return np.take_along_axis(array, index[..., None], axis=-1)[..., 0]


def _put(array, index, value, where):
    """``array[..., index] = value`` per stack member, only where ``where`` is true."""
    np.put_along_axis(array, index[..., None], np.where(where, value, _take(array, index))[..., None], axis=-1)


def quadratic_modes(M, B, K, reference) -> DampedModes:
    """Exact modes of ``M x'' + B x' + K x = 0`` (stacks (..., n, n)), matched to reference modes.

    The 2n eigenpairs of the state matrix (:func:`state_matrix`) are assigned two to each column of
    ``reference`` (..., n, n), normally the undamped modes: greedily, the largest remaining share
    ``|u_j^T M phi|^2 / sum_j |u_j^T M phi|^2`` (columns ``u_j`` scaled to unit modal mass) first, a
    complex root taking its conjugate along.  Complex pairs are placed before the real roots of
    overdamped modes, which then fill the remaining places one by one (so two real roots that share a
    reference mode need not be the two roots of one uncoupled mode: with strong overdamping the
    pairing is a convention).  The greedy loop runs 2n times over the whole stack (no per-design
    loop); it is deterministic, and unambiguous whenever each exact mode has a dominant undamped
    component.
    """
    M, B, K = (np.asarray(X, dtype=float) for X in (M, B, K))
    reference = np.asarray(reference, dtype=float)
    n = M.shape[-1]
    roots, vectors = np.linalg.eig(state_matrix(M, B, K))
    phi = vectors[..., :n, :]
    unit = reference / np.sqrt(np.einsum("...ij,...ik,...kj->...j", reference, M, reference))[..., None, :]
    share = np.abs(np.swapaxes(unit, -1, -2) @ (M @ phi)) ** 2          # (..., n modes, 2n roots)
    share = np.swapaxes(share / share.sum(axis=-2, keepdims=True), -1, -2)  # (..., 2n roots, n modes)
    # conjugate partner of each root (itself for a real root): for a real matrix LAPACK's geev returns
    # each complex pair consecutively, Im > 0 first, as exact conjugates (eigenvectors too), which holds
    # even for repeated roots, where matching by distance would be ambiguous
    complex_root = roots.imag != 0
    position = np.arange(2 * n)
    partner = np.where(complex_root, np.where(roots.imag > 0, position + 1, position - 1), position)
    partner = np.clip(partner, 0, 2 * n - 1)
    if np.any(np.take_along_axis(roots, partner, axis=-1) != np.conj(roots)):
        raise ArithmeticError("the eigensolver did not return complex roots as consecutive conjugate pairs")

    stack = roots.shape[:-1]
    assigned = np.full(stack + (2 * n,), -1)
    capacity = np.full(stack + (n,), 2)
    need = np.where(complex_root, 2, 1)
    # a complex root with Im < 0 follows its conjugate
    eligible = ~(complex_root & (roots.imag < 0))
    for _ in range(2 * n):
        open_root = eligible & (assigned < 0)
        fits = capacity[..., None, :] >= need[..., :, None]
        # complex pairs first (each takes a whole mode, so they can never be left without one),
        # then the real roots of overdamped modes fill the remaining places
        score = np.where(open_root[..., :, None] & fits, share + 2.0 * complex_root[..., :, None], -np.inf)
        flat = score.reshape(stack + (-1,))
        best = np.argmax(flat, axis=-1)
        found = np.take_along_axis(flat, best[..., None], axis=-1)[..., 0] > -np.inf
        root, mode = np.divmod(best, n)
        for index in (root, _take(partner, root)):
            _put(assigned, index, mode, found)
        _put(capacity, mode, _take(capacity, mode) - _take(need, root), found)
    if np.any(assigned < 0):
        raise ArithmeticError("could not pair the damped eigenvalues with the undamped modes")
    # the two roots of each mode, in root order: a stable sort of the assignment
    order = np.argsort(assigned, axis=-1, kind="stable").reshape(stack + (n, 2))
    pair_roots = np.take_along_axis(roots, order.reshape(stack + (2 * n,)), axis=-1).reshape(stack + (n, 2))
    representative, other, swap = _representatives(pair_roots)
    chosen = np.where(swap, order[..., 1], order[..., 0])
    shapes = np.take_along_axis(phi, chosen[..., None, :], axis=-1)
    return DampedModes(eigenvalues=representative, partners=other, shapes=shapes,
                       mpc=mode_phase_collinearity(shapes, M))


def proportional_roots(diagonal, omega):
    """Roots of the decoupled modal equations ``s^2 + D_ii s + omega_i^2 = 0`` (eqs. 15-17 with the
    off-diagonal ``D`` dropped): (representative, partner), ordered as in :class:`DampedModes`."""
    diagonal = np.asarray(diagonal, dtype=float)
    discriminant = (0.5 * diagonal) ** 2 - np.asarray(omega, dtype=float) ** 2
    root = np.sqrt(discriminant.astype(complex))
    first = -0.5 * diagonal + np.where(discriminant < 0, root, root.real)  # Im > 0 or the slower real root
    second = -0.5 * diagonal - np.where(discriminant < 0, root, root.real)
    return first, second


def dense_matrices(evaluation: Evaluation, leg_stiffness: float):
    """Dense ``M``, ``B``, ``K = k K_unit`` (N, 6, 6) of an evaluation."""
    return (mass_matrix(evaluation.design), evaluation.B.dense(),
            leg_stiffness * evaluation.K_unit.dense())


@dataclass(frozen=True)
class DampedModeAnalysis:
    """Exact damped modes of a batch beside the proportional approximation, in the paper's mode order.

    ``exact``: :class:`DampedModes` (shapes (N, 6, 6) in twist coordinates); ``proportional`` and
    ``proportional_partner`` (N, 6): roots of ``s^2 + D_ii s + k lambda_i = 0``; ``commutator`` (N,).
    """

    exact: DampedModes
    proportional: np.ndarray
    proportional_partner: np.ndarray
    omega: np.ndarray
    commutator: np.ndarray

    @property
    def proportional_damping_ratio(self) -> np.ndarray:
        return -np.real(self.proportional + self.proportional_partner) / (2.0 * self.omega)

    @property
    def eigenvalue_error(self) -> np.ndarray:
        """``|s - s_prop| / |s_prop|`` per mode: the relative error of the proportional approximation."""
        return np.abs(self.exact.eigenvalues - self.proportional) / np.abs(self.proportional)


def damped_modes(evaluation: Evaluation, leg_stiffness: float) -> DampedModeAnalysis:
    """Exact damped modes of each symmetry block (see the module docstring), the proportional
    approximation from ``diag(D)`` and the commutator, for the whole batch.  Invalid designs
    (``evaluation.valid`` False: no geometry, a singular K) get NaN everywhere."""
    valid = evaluation.valid[:, None, None]
    # invalid members are solved with stand-ins (an eigensolver rejects NaN) and masked: identity
    # matrices, and modes that map each mode column onto its block's twist coordinates
    stand_in_modes = np.zeros((6, 6))
    for columns, indices in SYMMETRY_BLOCKS:
        stand_in_modes[indices, columns] = 1.0
    M, B, K = (np.where(valid, X, np.eye(6)) for X in dense_matrices(evaluation, leg_stiffness))
    U = np.where(valid, evaluation.basis.U, stand_in_modes)
    N = M.shape[0]
    eigenvalues = np.zeros((N, 6), dtype=complex)
    partners = np.zeros((N, 6), dtype=complex)
    shapes = np.zeros((N, 6, 6), dtype=complex)
    for columns, indices in SYMMETRY_BLOCKS:
        cols, idx = np.array(columns), np.array(indices)
        block = np.ix_(idx, idx)
        modes = quadratic_modes(M[(slice(None),) + block], B[(slice(None),) + block],
                                K[(slice(None),) + block], U[:, idx][:, :, cols])
        eigenvalues[:, cols] = modes.eigenvalues
        partners[:, cols] = modes.partners
        shapes[:, idx[:, None], cols[None, :]] = modes.shapes
    ok = evaluation.valid
    mask = lambda X: np.where(ok.reshape(ok.shape + (1,) * (X.ndim - 1)), X, np.nan)  # noqa: E731
    exact = DampedModes(eigenvalues=mask(eigenvalues), partners=mask(partners), shapes=mask(shapes),
                        mpc=mask(mode_phase_collinearity(shapes, M)))
    with np.errstate(invalid="ignore"):
        omega = mask(np.sqrt(leg_stiffness * evaluation.eigenvalues))
        proportional, proportional_partner = proportional_roots(evaluation.D.diagonal, omega)
    return DampedModeAnalysis(exact=exact, proportional=mask(proportional),
                              proportional_partner=mask(proportional_partner), omega=omega,
                              commutator=mask(normalized_commutator(M, B, K)))


# ---------------------------------------------------------------------------------------------
# free response

#: Above this condition number of the eigenvector matrix, :func:`free_response` uses the matrix
#: exponential (the eigen-expansion's round-off grows with it: 1e8 leaves about 1e-8 relative).
EIGENVECTOR_CONDITION_LIMIT = 1e8


def free_response(M, B, K, x0, v0, times):
    """Pose and velocity of ``M x'' + B x' + K x = 0`` from ``(x0, v0)`` at ``times`` (T,).

    The exact solution ``[x; x'](t) = expm(A t) [x0; v0]`` (:func:`state_matrix`), from one
    eigendecomposition ``A = V diag(s) V^-1`` per design: ``z(t) = V (exp(s t) * c)`` with
    ``V c = z0``, evaluated at every time of the grid (no accumulation along the grid, and no matrix
    exponential per time).  A design whose eigenvectors are nearly dependent (close to critical
    damping, where the decomposition loses accuracy: condition of ``V`` above
    :data:`EIGENVECTOR_CONDITION_LIMIT`) takes the matrix exponential at every time instead.
    Stacks: ``M, B, K`` (N, n, n), ``x0, v0`` (N, n); returns ``x``, ``v`` (N, T, n).
    """
    A = state_matrix(M, B, K)
    times = np.asarray(times, dtype=float)
    z0 = np.concatenate([np.asarray(x0, dtype=float), np.asarray(v0, dtype=float)], axis=-1)
    n = M.shape[-1]
    z = np.zeros(z0.shape[:1] + times.shape + z0.shape[1:])
    # each group of coordinates that M, B, K never couple (the symmetry blocks) on its own: exact
    # zeros between the blocks, and smaller eigenproblems
    for group in _coupled_groups(np.abs(M) + np.abs(B) + np.abs(K)):
        index = np.concatenate([group, group + n])
        block, start = A[:, index[:, None], index[None, :]], z0[:, index]
        s, V = np.linalg.eig(block)
        c = np.linalg.solve(V, start[..., None].astype(complex))[..., 0]
        z[:, :, index] = np.einsum("nij,ntj->nti", V, np.exp(s[:, None, :] * times[None, :, None])
                                   * c[:, None, :]).real
        for k in np.flatnonzero(np.linalg.cond(V) > EIGENVECTOR_CONDITION_LIMIT):
            propagators = scipy.linalg.expm(block[k, None, :, :] * times[:, None, None])  # (T, m, m)
            z[k][:, index] = np.einsum("tij,j->ti", propagators, start[k])
    return z[..., :n], z[..., n:]


def _coupled_groups(magnitude) -> list[np.ndarray]:
    """The coordinates of a batch of (n, n) matrices split into groups that no entry couples
    (connected components of the non-zero pattern, over the whole batch)."""
    linked = np.any(magnitude != 0, axis=0)
    unseen, groups = set(range(linked.shape[0])), []
    while unseen:
        group, frontier = set(), [min(unseen)]
        while frontier:
            i = frontier.pop()
            if i in group:
                continue
            group.add(i)
            frontier.extend(int(j) for j in np.flatnonzero(linked[i] | linked[:, i]) if j not in group)
        unseen -= group
        groups.append(np.array(sorted(group)))
    return groups


@dataclass(frozen=True)
class ModalResponse:
    """Free response in modal coordinates ``q = U^-1 x`` (stiffness-normalised modes, eq. 14).

    ``times`` (T,); ``q`` (N, T, 6) divided by the excited coordinate's initial value;
    ``mode`` the excited column; ``cross_talk`` (N,) the peak over the grid of the largest other
    modal coordinate, relative to the excited one's initial value.
    """

    times: np.ndarray
    q: np.ndarray
    mode: int
    cross_talk: np.ndarray

    @property
    def peaks(self) -> np.ndarray:
        """Peak ``|q_j(t)| / q_mode(0)`` per modal coordinate (N, 6)."""
        return np.abs(self.q).max(axis=1)


def modal_free_response(evaluation: Evaluation, leg_stiffness: float, mode: int, times) -> ModalResponse:
    """Release every design of the batch from ``q_mode(0) = 1`` (all other modal coordinates and all
    velocities zero) and follow all six modal coordinates.

    With stiffness-normalised modes (``U^T K U = k I``) ``q_j^2`` is proportional to mode ``j``'s
    potential energy, so the cross-talk ratio is the square root of an energy ratio and does not
    depend on how the modes are scaled.
    """
    M, B, K = dense_matrices(evaluation, leg_stiffness)
    basis = evaluation.basis
    U = basis.mass_normalised_U() / np.sqrt(basis.eigenvalues)[:, None, :]  # eq. 14, whatever basis.normalization
    x0 = U[:, :, mode]
    x, _ = free_response(M, B, K, x0, np.zeros_like(x0), times)
    q = np.linalg.solve(U[:, None, :, :], x[..., None])[..., 0]
    others = np.delete(np.abs(q), mode, axis=-1)
    return ModalResponse(times=np.asarray(times, dtype=float), q=q, mode=mode,
                         cross_talk=others.max(axis=(1, 2)))
