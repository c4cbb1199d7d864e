"""numba kernels of the remedy schemes (2D), beside the paper's scheme in `mps._kernels`.

"corrected" (renormalised MPS): the paper's bonds, rotations and shear springs, with the scalar
d/n0 of the pressure (eq. 10) and of the pressure gradient (eq. 13) replaced by a per-particle
correction matrix from the reference configuration (Randles & Libersky 1996; Bonet & Lok 1999;
Khayyer & Gotoh 2011 for MPS):

    L_i = (sum_j w_ij r0_ij r0_ij^T / |r0_ij|^2)^-1          (= d/n0 I for an interior particle)
    p_i = -lam sum_j w_ij u_ij . (R_ij L_i r0_ij) / |r0_ij|^2  (exact -lam tr(eps) for linear u)
    a_i = coef_a 2 mu sum_j w u_ij/|r0|^2 - (1/rho) sum_j w (p_i L_i + p_j L_j)(R_ij r0_ij)/|r0|^2

R_ij = R((theta_i + theta_j)/2). The pressure force is minus the gradient of sum_i V p_i^2/(2 lam)
with this p (the paper's p_ij form is the same expression with L = d/n0 I), so it conserves
momentum and leaves free surfaces traction-free in the variational sense. (Weighting boundary
particles by their trapezoidal volume share, 1/2 per face, was tried as well: it made the
free-surface strain excess worse, -0.34 against -0.16, and was dropped.)

"tlsph" (Ganzenmüller 2015, CMAME 286, 87-106): total-Lagrangian SPH with the Wendland C2 kernel,
kernel-gradient correction, St Venant-Kirchhoff stress and the hourglass-control force:

    g_ij = V W'(|r0_ij|) r0_ij/|r0_ij|,  M_i = sum_j r0_ij (x) g_ij,  F_i = sum_j r_ij (x) (M_i^-T g_ij)
    P_i = F_i S_i,  S = lam tr(E) I + 2 mu E,  E = (F^T F - I)/2
    a_i = (1/rho) sum_j (P_i M_i^-T + P_j M_j^-T) g_ij
          - alpha E_Y V W_ij / (2 rho |r0|^2) [((F_i + F_j) r0_ij - 2 r_ij) . r^_ij] r^_ij

Matrices are stored row-major per particle: A[i] = (a00, a01, a10, a11), columns ordered (x, z).
"""
from __future__ import annotations

import math

import numba as nb
from numba import prange

from mpsfdm.shared.jit import kernel

from ._kernels import _relative_2d


@nb.njit(inline="always")
def _corrected_pressure_row_2d(pos, half, i, indptr, indices, r0, dist, w, L):
    acc = 0.0
    for b in range(indptr[i], indptr[i + 1]):
        j = indices[b]
        ux, uz, _, _, c, s = _relative_2d(pos, half, i, j, r0, b)
        lx = L[i, 0] * r0[b, 0] + L[i, 1] * r0[b, 1]
        lz = L[i, 2] * r0[b, 0] + L[i, 3] * r0[b, 1]
        acc += w[b] * (ux * (c * lx - s * lz) + uz * (s * lx + c * lz)) / (dist[b] * dist[b])
    return acc


@kernel(parallel=True)
def corrected_pressure_2d(pos, half, indptr, indices, r0, dist, w, L, lam, p):
    for i in prange(pos.shape[0]):
        p[i] = -lam * _corrected_pressure_row_2d(pos, half, i, indptr, indices, r0, dist, w, L)


@kernel(parallel=True)
def corrected_pressure_rows_2d(rows, pos, half, indptr, indices, r0, dist, w, L, lam, p):
    """corrected_pressure_2d for the listed particles only (a crack's changed rows)."""
    for q in prange(rows.shape[0]):
        i = rows[q]
        p[i] = -lam * _corrected_pressure_row_2d(pos, half, i, indptr, indices, r0, dist, w, L)


@nb.njit(inline="always")
def _corrected_force_row_2d(pos, half, p, i, indptr, indices, r0, dist, w, L, coef_a, coef_r, two_mu, inv_rho, acc, alpha):
    ax = 0.0
    az = 0.0
    tq = 0.0
    for b in range(indptr[i], indptr[i + 1]):
        j = indices[b]
        ux, uz, rx, rz, c, s = _relative_2d(pos, half, i, j, r0, b)
        wr2 = w[b] / (dist[b] * dist[b])
        # (p_i L_i + p_j L_j) r0_ij, then rotated by the bond's mean rotation
        mx = (p[i] * L[i, 0] + p[j] * L[j, 0]) * r0[b, 0] + (p[i] * L[i, 1] + p[j] * L[j, 1]) * r0[b, 1]
        mz = (p[i] * L[i, 2] + p[j] * L[j, 2]) * r0[b, 0] + (p[i] * L[i, 3] + p[j] * L[j, 3]) * r0[b, 1]
        ax += coef_a[i] * two_mu * ux * wr2 - inv_rho * wr2 * (c * mx - s * mz)
        az += coef_a[i] * two_mu * uz * wr2 - inv_rho * wr2 * (s * mx + c * mz)
        tq += (ux * rz - uz * rx) * wr2
    acc[i, 0] = ax
    acc[i, 1] = az
    alpha[i] = -coef_r[i] * tq


@kernel(parallel=True)
def corrected_force_2d(pos, half, p, indptr, indices, r0, dist, w, L, coef_a, coef_r, two_mu, inv_rho, acc, alpha):
    for i in prange(pos.shape[0]):
        _corrected_force_row_2d(pos, half, p, i, indptr, indices, r0, dist, w, L, coef_a, coef_r, two_mu, inv_rho, acc, alpha)


@kernel(parallel=True)
def corrected_force_rows_2d(rows, pos, half, p, indptr, indices, r0, dist, w, L, coef_a, coef_r, two_mu, inv_rho, acc, alpha):
    """corrected_force_2d for the listed particles only (a crack's changed rows)."""
    for q in prange(rows.shape[0]):
        _corrected_force_row_2d(pos, half, p, rows[q], indptr, indices, r0, dist, w, L, coef_a, coef_r, two_mu, inv_rho,
                                acc, alpha)


@nb.njit(inline="always")
def _tlsph_stress_row_2d(pos, i, indptr, indices, gt, MinvT, lam, mu, F, A, p):
    f00 = f01 = f10 = f11 = 0.0
    for b in range(indptr[i], indptr[i + 1]):
        j = indices[b]
        rx = pos[j, 0] - pos[i, 0]
        rz = pos[j, 1] - pos[i, 1]
        f00 += rx * gt[b, 0]
        f01 += rx * gt[b, 1]
        f10 += rz * gt[b, 0]
        f11 += rz * gt[b, 1]
    F[i, 0], F[i, 1], F[i, 2], F[i, 3] = f00, f01, f10, f11
    e00 = 0.5 * (f00 * f00 + f10 * f10 - 1.0)
    e01 = 0.5 * (f00 * f01 + f10 * f11)
    e11 = 0.5 * (f01 * f01 + f11 * f11 - 1.0)
    tr = e00 + e11
    p[i] = -lam * tr
    s00 = lam * tr + 2.0 * mu * e00
    s01 = 2.0 * mu * e01
    s11 = lam * tr + 2.0 * mu * e11
    p00, p01 = f00 * s00 + f01 * s01, f00 * s01 + f01 * s11
    p10, p11 = f10 * s00 + f11 * s01, f10 * s01 + f11 * s11
    m0, m1, m2, m3 = MinvT[i, 0], MinvT[i, 1], MinvT[i, 2], MinvT[i, 3]
    A[i, 0] = p00 * m0 + p01 * m2
    A[i, 1] = p00 * m1 + p01 * m3
    A[i, 2] = p10 * m0 + p11 * m2
    A[i, 3] = p10 * m1 + p11 * m3


@kernel(parallel=True)
def tlsph_stress_2d(pos, indptr, indices, gt, MinvT, lam, mu, F, A, p):
    """F_i = sum_j r_ij (x) gt_ij (gt = M_i^-T g_ij, precomputed), the PK1 stress P_i = F_i S_i as
    A_i = P_i M_i^-T (what the force pass reads) and p_i = -lam tr(E_i), eq. 10's pressure measure
    (for outputs and the patch check)."""
    for i in prange(pos.shape[0]):
        _tlsph_stress_row_2d(pos, i, indptr, indices, gt, MinvT, lam, mu, F, A, p)


@kernel(parallel=True)
def tlsph_stress_rows_2d(rows, pos, indptr, indices, gt, MinvT, lam, mu, F, A, p):
    """tlsph_stress_2d for the listed particles only (a crack's changed rows)."""
    for q in prange(rows.shape[0]):
        _tlsph_stress_row_2d(pos, rows[q], indptr, indices, gt, MinvT, lam, mu, F, A, p)


@nb.njit(inline="always")
def _tlsph_force_row_2d(pos, F, A, i, indptr, indices, r0, dist, g, kern, inv_rho, hg, acc):
    ax = 0.0
    az = 0.0
    for b in range(indptr[i], indptr[i + 1]):
        j = indices[b]
        ax += inv_rho * ((A[i, 0] + A[j, 0]) * g[b, 0] + (A[i, 1] + A[j, 1]) * g[b, 1])
        az += inv_rho * ((A[i, 2] + A[j, 2]) * g[b, 0] + (A[i, 3] + A[j, 3]) * g[b, 1])
        rx = pos[j, 0] - pos[i, 0]
        rz = pos[j, 1] - pos[i, 1]
        rl = math.sqrt(rx * rx + rz * rz)
        ex = (F[i, 0] + F[j, 0]) * r0[b, 0] + (F[i, 1] + F[j, 1]) * r0[b, 1] - 2.0 * rx
        ez = (F[i, 2] + F[j, 2]) * r0[b, 0] + (F[i, 3] + F[j, 3]) * r0[b, 1] - 2.0 * rz
        delta = (ex * rx + ez * rz) / rl
        coef = hg * kern[b] / (dist[b] * dist[b]) * delta / rl
        ax -= coef * rx
        az -= coef * rz
    acc[i, 0] = ax
    acc[i, 1] = az


@kernel(parallel=True)
def tlsph_force_2d(pos, F, A, indptr, indices, r0, dist, g, kern, inv_rho, hg, acc):
    """a_i = (1/rho) sum_j (A_i + A_j) g_ij + hourglass force, A = P M^-T (tlsph_stress_2d);
    hg = alpha E V / (2 rho), kern = W(|r0_ij|) per bond."""
    for i in prange(pos.shape[0]):
        _tlsph_force_row_2d(pos, F, A, i, indptr, indices, r0, dist, g, kern, inv_rho, hg, acc)


@kernel(parallel=True)
def tlsph_force_rows_2d(rows, pos, F, A, indptr, indices, r0, dist, g, kern, inv_rho, hg, acc):
    """tlsph_force_2d for the listed particles only (a crack's changed rows)."""
    for q in prange(rows.shape[0]):
        _tlsph_force_row_2d(pos, F, A, rows[q], indptr, indices, r0, dist, g, kern, inv_rho, hg, acc)


@kernel(parallel=True)
def tlsph_energy_2d(F, lam, mu):
    """sum_i Psi(F_i), Psi = lam/2 tr(E)^2 + mu E:E (St Venant-Kirchhoff), per unit volume."""
    total = 0.0
    for i in prange(F.shape[0]):
        f00, f01, f10, f11 = F[i, 0], F[i, 1], F[i, 2], F[i, 3]
        e00 = 0.5 * (f00 * f00 + f10 * f10 - 1.0)
        e01 = 0.5 * (f00 * f01 + f10 * f11)
        e11 = 0.5 * (f01 * f01 + f11 * f11 - 1.0)
        tr = e00 + e11
        total += 0.5 * lam * tr * tr + mu * (e00 * e00 + 2.0 * e01 * e01 + e11 * e11)
    return total


@kernel(parallel=True)
def lsmps_operator_2d(y, indptr, indices, B, out):
    """out_i = sum_j B_ij (y_j - y_i): the LSMPS operator (mps.lsmps) on a field y (n, 2), with the
    2 x 2 blocks B (bonds, 2, 2) of the bonds in CSR order: the bond-list reference of the lattice
    operator (mps._lsmps, mps._reference.BondListOperator)."""
    for i in prange(indptr.shape[0] - 1):
        yx, yz = y[i, 0], y[i, 1]
        ax = yx * 0.0
        az = yx * 0.0
        for b in range(indptr[i], indptr[i + 1]):
            j = indices[b]
            dx, dz = y[j, 0] - yx, y[j, 1] - yz
            ax += B[b, 0, 0] * dx + B[b, 0, 1] * dz
            az += B[b, 1, 0] * dx + B[b, 1, 1] * dz
        out[i, 0], out[i, 1] = ax, az


@kernel(parallel=True)
def lsmps_gradient_2d(pos, x0, indptr, indices, D, out):
    """out_i[c, d] = sum_j D_ij[c, d, e] (u_j - u_i)_e, u = pos - x0: the displacement gradient of
    the LSMPS fits (mps.lsmps), in double."""
    for i in prange(indptr.shape[0] - 1):
        ux, uz = pos[i, 0] - x0[i, 0], pos[i, 1] - x0[i, 1]
        g00 = g01 = g10 = g11 = 0.0
        for b in range(indptr[i], indptr[i + 1]):
            j = indices[b]
            dx, dz = (pos[j, 0] - x0[j, 0]) - ux, (pos[j, 1] - x0[j, 1]) - uz
            g00 += D[b, 0, 0, 0] * dx + D[b, 0, 0, 1] * dz
            g01 += D[b, 0, 1, 0] * dx + D[b, 0, 1, 1] * dz
            g10 += D[b, 1, 0, 0] * dx + D[b, 1, 0, 1] * dz
            g11 += D[b, 1, 1, 0] * dx + D[b, 1, 1, 1] * dz
        out[i, 0, 0], out[i, 0, 1], out[i, 1, 0], out[i, 1, 1] = g00, g01, g10, g11
