"""The paper's closed form (eqs. 13, 14, 16, 17 and Appendix B), with the errata of docs/model.md applied.

A second, independent implementation of the model: everything is written from the first strut's
``l_n1`` and ``a_1`` in the paper's own variables and notation, and the tests hold it to the
numerical strut sums of :mod:`sspm_cli.model.matrices` and :mod:`sspm_cli.model.modal`.

Variables (eq. 18, paper's frame, z down): ``l_n1 = [r_a cos a - r_b cos(pi/p - b),
r_a sin a - r_b sin(pi/p - b), -H] / L`` and ``a_1 = [r_a cos a, r_a sin a, h]`` (erratum 1:
``a_1y = +r_a sin(alpha)``).  ``v_1 = a_1 x l_n1`` with the components printed under eq. (13).

Errata applied (docs/model.md, "Errata in the paper"): 2 (columns 2-3 of eq. 14 use phi from t1 and Ixx), 3 (``C_cd1xx`` has
``l_n1y^2 a_1x^2``), 4 (``B_tz`` includes ``B_cu1 C_cu1z``), 5 (``D_zz`` uses ``B_tzz``),
6 (``rho_cu1z = +(p/L^2) l_n1z (L - l_n1 . a_1)``), 7 (the upper-right block of ``B_t`` is ``+rho~``,
as eq. 16 uses it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .design import Design


@dataclass(frozen=True)
class ClosedForm:
    """Closed-form results for a batch (all arrays (N,) or (N, k))."""

    B_tx: np.ndarray      # = B_ty
    B_tz: np.ndarray
    B_txx: np.ndarray     # = B_tyy
    B_tzz: np.ndarray
    rho_tz: np.ndarray
    eigenvalues: np.ndarray   # (N, 6): lambda_1..lambda_6 of eq. (13)
    U: np.ndarray             # (N, 6, 6), eq. (14)
    diagonal: np.ndarray      # (N, 6): D_zz, D_xxy, D_yxx, D_z, D_yyx, D_xyy
    coupling: np.ndarray      # (N, 4): rho_xxy, rho_yxx, rho_yyx, rho_xyy
    theta: np.ndarray         # (N,), radians, eq. (17)


def part_coefficients(design: Design):
    """The Appendix B coefficients of the five parts, as a dict of (N, 5) arrays.

    Keys ``x`` (= y), ``z``, ``xx`` (= yy), ``zz``, ``rho``; the part axis is cd1, cd2, cu1, cu2, cr.
    """
    p = design.p
    L = design.L
    lx = (design.r_a * np.cos(design.alpha) - design.r_b * np.cos(np.pi / p - design.beta)) / L
    ly = (design.r_a * np.sin(design.alpha) - design.r_b * np.sin(np.pi / p - design.beta)) / L
    lz = -design.H / L
    ax = design.r_a * np.cos(design.alpha)
    ay = design.r_a * np.sin(design.alpha)
    az = design.h
    q = p / L**2
    la = lx * ax + ly * ay + lz * az
    one_m = 1.0 - lz**2
    zero = np.zeros_like(L)
    # (B1) lower U, axis 1 (erratum 3 in xx)
    cd1 = dict(x=q * lz**2, z=2 * q * one_m,
               xx=q * ((lx * ax + lz * az) ** 2 + (ly * ay + lz * az) ** 2
                       + (lx**2 * ay**2 + ly**2 * ax**2 - lz**2 * az**2)),
               zz=2 * q * lz**2 / one_m * (ly * ax - lx * ay) ** 2,
               rho=-q * lz * la)
    # (B2) lower U, axis 2
    cd2 = dict(x=q * np.ones_like(L), z=zero, xx=q * az**2,
               zz=2 * q / one_m * (lx * ax + ly * ay) ** 2, rho=-q * az)
    # (B3) upper U, axis 1 (erratum 6 in rho)
    cu1 = dict(x=q * lz**2, z=2 * q * one_m,
               xx=q * (L**2 - 2 * L * la + (lx * ax + lz * az) ** 2 + (ly * ay + lz * az) ** 2
                       + (lx**2 * ay**2 + ly**2 * ax**2 - lz**2 * az**2)),
               zz=2 * q * lz**2 / one_m * (ly * ax - lx * ay) ** 2,
               rho=q * lz * (L - la))
    # (B4) upper U, axis 2
    cu2 = dict(x=q * np.ones_like(L), z=zero, xx=q * (az - L * lz) ** 2,
               zz=2 * q / one_m * ((lx * ax + ly * ay) - L * one_m) ** 2,
               rho=-q * (az - L * lz))
    # (B5) strut spin
    cr = dict(x=zero, z=zero, xx=p * one_m, zz=2 * p * lz**2, rho=zero)
    parts = (cd1, cd2, cu1, cu2, cr)
    return {key: np.stack([part[key] for part in parts], axis=-1) for key in ("x", "z", "xx", "zz", "rho")}, \
        dict(lx=lx, ly=ly, lz=lz, ax=ax, ay=ay, az=az)


def _modal_matrix(design: Design, strut, v1):
    """U (eq. 14) in closed form from the strut components ``strut = (lx, ly, lz)`` and ``v1 = l x a``:
    the coupled pairs (y, rx) and (x, ry) turned by the angles phi and psi."""
    p, m = design.p, design.mass
    lx, ly, lz = strut
    v1x, v1y, v1z = v1
    mux, muy = m / design.Ixx, m / design.Iyy
    t1 = 0.5 * (mux * (v1x**2 - v1y**2) + ly**2 - lx**2
                + np.sqrt((mux * (v1y**2 - v1x**2) + lx**2 - ly**2) ** 2
                          + 4 * (mux * v1y * v1x - lx * ly) ** 2)) / (-mux * v1y * v1x + lx * ly)
    t2 = 0.5 * (muy * (v1x**2 - v1y**2) + ly**2 - lx**2
                + np.sqrt((muy * (v1x**2 + v1y**2) + ly**2 + lx**2) ** 2
                          - 4 * muy * (lx * v1x + ly * v1y) ** 2)) / (muy * v1y * v1x - lx * ly)
    cos_phi, sin_phi = t1 / np.sqrt(t1**2 + 1), 1 / np.sqrt(t1**2 + 1)
    cos_psi, sin_psi = t2 / np.sqrt(t2**2 + 1), 1 / np.sqrt(t2**2 + 1)

    s = 1.0 / (np.sqrt(p) * lz * v1z)
    U = np.zeros(design.r_a.shape + (6, 6))
    U[:, 5, 0] = lz / np.sqrt(2) * s
    U[:, 1, 1] = (v1y * sin_phi - v1x * cos_phi) * s
    U[:, 1, 2] = (v1y * cos_phi + v1x * sin_phi) * s
    U[:, 3, 1] = (ly * cos_phi + lx * sin_phi) * s
    U[:, 3, 2] = (lx * cos_phi - ly * sin_phi) * s
    U[:, 2, 3] = v1z / np.sqrt(2) * s
    U[:, 0, 4] = (-v1y * sin_psi - v1x * cos_psi) * s
    U[:, 0, 5] = (v1x * sin_psi - v1y * cos_psi) * s
    U[:, 4, 4] = (lx * sin_psi - ly * cos_psi) * s
    U[:, 4, 5] = (lx * cos_psi + ly * sin_psi) * s
    return U


def closed_form(design: Design) -> ClosedForm:
    """B_t (B6 with erratum 4), the eigenvalues (13), U (14), D (16) and theta (17) in closed form."""
    p = design.p
    coeff, v = part_coefficients(design)
    w = design.weights
    B_tx = np.sum(w * coeff["x"], axis=-1)
    B_tz = np.sum(w * coeff["z"], axis=-1)
    B_txx = np.sum(w * coeff["xx"], axis=-1)
    B_tzz = np.sum(w * coeff["zz"], axis=-1)
    rho = np.sum(w * coeff["rho"], axis=-1)
    B_ty, B_tyy = B_tx, B_txx

    lx, ly, lz, ax, ay, az = (v[k] for k in ("lx", "ly", "lz", "ax", "ay", "az"))
    v1x = lz * ay - ly * az
    v1y = lx * az - lz * ax
    v1z = ly * ax - lx * ay
    m, Ixx, Iyy, Izz = design.mass, design.Ixx, design.Iyy, design.Izz

    def pair_eigenvalues(inertia):
        mu = m / inertia
        radical = np.sqrt((mu * (v1y**2 - v1x**2) + lx**2 - ly**2) ** 2
                          + 4 * (mu * v1y * v1x - lx * ly) ** 2)
        base = mu * (v1x**2 + v1y**2) + ly**2 + lx**2
        return p / (2 * m) * (base - radical), p / (2 * m) * (base + radical)

    lam1 = 2 * p * v1z**2 / Izz
    lam2, lam3 = pair_eigenvalues(Ixx)
    lam4 = 2 * p * lz**2 / m
    lam5, lam6 = pair_eigenvalues(Iyy)

    U = _modal_matrix(design, (lx, ly, lz), (v1x, v1y, v1z))

    U61, U22, U23, U42, U43 = U[:, 5, 0], U[:, 1, 1], U[:, 1, 2], U[:, 3, 1], U[:, 3, 2]
    U34, U15, U16, U55, U56 = U[:, 2, 3], U[:, 0, 4], U[:, 0, 5], U[:, 4, 4], U[:, 4, 5]
    # eq. (16) with erratum 5 (D_zz uses B_tzz)
    D_zz = lam1 * B_tzz * U61**2
    D_z = lam4 * B_tz * U34**2
    D_xxy = lam2 * (B_ty * U22**2 + B_txx * U42**2 + 2 * rho * U22 * U42)
    D_yxx = lam3 * (B_ty * U23**2 + B_txx * U43**2 + 2 * rho * U23 * U43)
    D_yyx = lam5 * (B_tx * U15**2 + B_tyy * U55**2 - 2 * rho * U15 * U55)
    D_xyy = lam6 * (B_tx * U16**2 + B_tyy * U56**2 - 2 * rho * U16 * U56)
    yrx = B_ty * U22 * U23 + B_txx * U42 * U43 + rho * (U22 * U43 + U23 * U42)
    xry = B_tx * U15 * U16 + B_tyy * U55 * U56 - rho * (U15 * U56 + U16 * U55)
    coupling = np.stack([lam2 * yrx, lam3 * yrx, lam5 * xry, lam6 * xry], axis=-1)
    diagonal = np.stack([D_zz, D_xxy, D_yxx, D_z, D_yyx, D_xyy], axis=-1)
    theta = np.arctan(np.abs(coupling).sum(axis=-1) / diagonal.sum(axis=-1))
    return ClosedForm(B_tx=B_tx, B_tz=B_tz, B_txx=B_txx, B_tzz=B_tzz, rho_tz=rho,
                      eigenvalues=np.stack([lam1, lam2, lam3, lam4, lam5, lam6], axis=-1),
                      U=U, diagonal=diagonal, coupling=coupling, theta=theta)
