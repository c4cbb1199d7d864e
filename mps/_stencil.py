"""The paper scheme's 2D passes on a regular particle lattice, as SIMD row stencils.

Particle i = iz nx + ix and its neighbours are fixed index offsets (dz, dx), so the bond arrays of
the CSR kernels (mps._kernels: indices, r0, dist, w, 40 bytes per bond and pass) reduce to one
entry per offset. The state is read from a structure-of-arrays frame (4, n) = (x, z, cos theta/2,
sin theta/2), written once per step by `lattice_frame_2d`; the bond loops then run over unit-stride
row slices with no index arithmetic in the loop, which LLVM vectorises (4 float64 or 8 float32
lanes with AVX2).
Accumulators have the state's dtype.

Same equations and, in float64, the same summation order as pressure_2d / force_2d (offsets in
ascending flat index, as mps.bonds.lattice_bonds sorts the bonds), so the results agree to rounding
(r0 = offset l0 here, x0_j - x0_i there); the averaged pressure p_ij = (p_i + p_j)/2 enters as
(p_i + p_j) times the halved weight w_p, which is exact in binary arithmetic.

Per offset k: off[k] = (dz, dx), r0o[k] = (dx, dz) l0, w_d[k] = w / |r0|, w_d2[k] = w / |r0|^2,
w_p[k] = w_d[k] (literal p_j) or w_d[k] / 2 (averaged).
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np
from numba import prange

from mpsfdm.shared.jit import kernel


@nb.njit(inline="always")
def _row_span(off, k, iz, nz, nx):
    """(first column lo, length m, flat index of i and of j at lo) of offset k's pairs from row iz;
    m <= 0: the offset leaves the body."""
    jz = iz + off[k, 0]
    lo = max(0, -off[k, 1])
    m = min(nx, nx - off[k, 1]) - lo if 0 <= jz < nz else 0
    return lo, m, iz * nx + lo, jz * nx + off[k, 1] + lo


@nb.njit(inline="always")
def _plane_span(off, k, iz, nz, ny, nx):
    """As _row_span for the flat (y, x) plane iz: (first plane index t0, length m, flat i and j at
    t0); pairs that wrap around a row end are inside the span and dropped by the column mask."""
    plane = ny * nx
    jz = iz + off[k, 0]
    d = off[k, 1] * nx + off[k, 2]
    t0 = max(max(0, -off[k, 1]) * nx, -d)
    m = min(min(ny, ny - off[k, 1]) * nx, plane - d) - t0 if 0 <= jz < nz else 0
    return t0, m, iz * plane + t0, jz * plane + t0 + d


@nb.njit(inline="always")
def _rows_3d(frame, i0, m):
    """The twelve 3D frame rows (x, y, z, R row-major) from particle i0 on, m long."""
    return (frame[0, i0:i0 + m], frame[1, i0:i0 + m], frame[2, i0:i0 + m], frame[3, i0:i0 + m], frame[4, i0:i0 + m],
            frame[5, i0:i0 + m], frame[6, i0:i0 + m], frame[7, i0:i0 + m], frame[8, i0:i0 + m], frame[9, i0:i0 + m],
            frame[10, i0:i0 + m], frame[11, i0:i0 + m])


@kernel(parallel=True)
def lattice_frame_2d(pos, theta, frame):
    """frame[:, i] = (x_i, z_i, cos(theta_i/2), sin(theta_i/2)); the mean rotation of eq. 3 is then
    formed per bond by the angle-sum rule."""
    for i in prange(pos.shape[0]):
        frame[0, i] = pos[i, 0]
        frame[1, i] = pos[i, 1]
        frame[2, i] = math.cos(0.5 * theta[i])
        frame[3, i] = math.sin(0.5 * theta[i])


@kernel(parallel=True)
def lattice_pressure_2d(frame, nz, nx, off, r0o, w_d, coef_p, p):
    """p_i = -lam d/n0 sum_j eps^n_ij w_ij (eq. 10), eps^n_ij = u_ij . r_ij/|r_ij| / |r0_ij| (eq. 9),
    u_ij = r_ij - R((theta_i + theta_j)/2) r0_ij (eqs. 2-3), over the neighbours inside the body."""
    X, Z, C, S = frame[0], frame[1], frame[2], frame[3]
    for iz in prange(nz):
        acc = np.zeros(nx, frame.dtype)
        for k in range(off.shape[0]):
            lo, m, i0, j0 = _row_span(off, k, iz, nz, nx)
            if m <= 0:
                continue
            xi, xj, zi, zj = X[i0:i0 + m], X[j0:j0 + m], Z[i0:i0 + m], Z[j0:j0 + m]
            ci, cj, si, sj = C[i0:i0 + m], C[j0:j0 + m], S[i0:i0 + m], S[j0:j0 + m]
            a = acc[lo:lo + m]
            r0x, r0z, wk = r0o[k, 0], r0o[k, 1], w_d[k]
            for t in range(m):
                rx = xj[t] - xi[t]
                rz = zj[t] - zi[t]
                c = ci[t] * cj[t] - si[t] * sj[t]
                s = si[t] * cj[t] + ci[t] * sj[t]
                ux = rx - (c * r0x - s * r0z)
                uz = rz - (s * r0x + c * r0z)
                a[t] += (ux * rx + uz * rz) / math.sqrt(rx * rx + rz * rz) * wk
        row = iz * nx
        for ix in range(nx):
            p[row + ix] = coef_p[row + ix] * acc[ix]


@kernel(parallel=True)
def lattice_force_2d(frame, p, nz, nx, off, r0o, w_p, w_d2, coef_a, coef_r, two_mu, literal_pj, acc, alpha):
    """Acceleration (eq. 13) and angular acceleration (eqs. 15-17), as mps._kernels.force_2d:
    a_i = coef_a [sum_j 2 mu u_ij w/|r0|^2 - sum_j p_ij r_ij w/(|r0||r|)],
    alpha_i = -coef_r sum_j (u_ij x r_ij) w/|r0|^2."""
    X, Z, C, S = frame[0], frame[1], frame[2], frame[3]
    for iz in prange(nz):
        ax = np.zeros(nx, frame.dtype)
        az = np.zeros(nx, frame.dtype)
        tq = np.zeros(nx, frame.dtype)
        for k in range(off.shape[0]):
            lo, m, i0, j0 = _row_span(off, k, iz, nz, nx)
            if m <= 0:
                continue
            xi, xj, zi, zj = X[i0:i0 + m], X[j0:j0 + m], Z[i0:i0 + m], Z[j0:j0 + m]
            ci, cj, si, sj = C[i0:i0 + m], C[j0:j0 + m], S[i0:i0 + m], S[j0:j0 + m]
            pi, pj = p[i0:i0 + m], p[j0:j0 + m]
            axs, azs, tqs = ax[lo:lo + m], az[lo:lo + m], tq[lo:lo + m]
            r0x, r0z, wp, wd2 = r0o[k, 0], r0o[k, 1], w_p[k], w_d2[k]
            for t in range(m):
                rx = xj[t] - xi[t]
                rz = zj[t] - zi[t]
                c = ci[t] * cj[t] - si[t] * sj[t]
                s = si[t] * cj[t] + ci[t] * sj[t]
                ux = rx - (c * r0x - s * r0z)
                uz = rz - (s * r0x + c * r0z)
                pij = pj[t] if literal_pj else pi[t] + pj[t]
                pf = pij * wp / math.sqrt(rx * rx + rz * rz)
                axs[t] += two_mu * ux * wd2 - pf * rx
                azs[t] += two_mu * uz * wd2 - pf * rz
                tqs[t] += (ux * rz - uz * rx) * wd2
        row = iz * nx
        for ix in range(nx):
            acc[row + ix, 0] = coef_a[row + ix] * ax[ix]
            acc[row + ix, 1] = coef_a[row + ix] * az[ix]
            alpha[row + ix] = -coef_r[row + ix] * tq[ix]


# ---- TLSPH (mps._schemes, Ganzenmueller 2015) on the lattice ---------------------------------------
# g_ij = V W'(|r0|) r0/|r0| and W(|r0|)/|r0|^2 depend on the offset only (g[k], hk[k]); M_i^-T is
# per particle (MinvT, row-major), so F_i = sum_j r_ij (x) (M_i^-T g_ij) = G_i M_i^-1 with
# G_i = sum_k r_ij (x) g_k. The stress pass leaves F and A = P M^-T as (4, n) rows for the force pass.

@kernel(parallel=True)
def lattice_positions_2d(pos, frame):
    """frame[:2, i] = (x_i, z_i)."""
    for i in prange(pos.shape[0]):
        frame[0, i] = pos[i, 0]
        frame[1, i] = pos[i, 1]


@kernel(parallel=True)
def tlsph_lattice_stress_2d(frame, nz, nx, off, g, MinvT, lam, mu, F, A, p):
    """F_i, p_i = -lam tr(E_i) and A_i = P_i M_i^-T, P = F S, S = lam tr(E) I + 2 mu E (St Venant-Kirchhoff);
    F, A: (4, n) rows (a00, a01, a10, a11)."""
    X, Z = frame[0], frame[1]
    one, two = frame.dtype.type(1.0), frame.dtype.type(2.0)
    for iz in prange(nz):
        G00 = np.zeros(nx, frame.dtype)
        G01 = np.zeros(nx, frame.dtype)
        G10 = np.zeros(nx, frame.dtype)
        G11 = np.zeros(nx, frame.dtype)
        for k in range(off.shape[0]):
            lo, m, i0, j0 = _row_span(off, k, iz, nz, nx)
            if m <= 0:
                continue
            xi, xj, zi, zj = X[i0:i0 + m], X[j0:j0 + m], Z[i0:i0 + m], Z[j0:j0 + m]
            a00, a01, a10, a11 = G00[lo:lo + m], G01[lo:lo + m], G10[lo:lo + m], G11[lo:lo + m]
            g0, g1 = g[k, 0], g[k, 1]
            for t in range(m):
                rx = xj[t] - xi[t]
                rz = zj[t] - zi[t]
                a00[t] += rx * g0
                a01[t] += rx * g1
                a10[t] += rz * g0
                a11[t] += rz * g1
        row = iz * nx
        for ix in range(nx):
            i = row + ix
            m0, m1, m2, m3 = MinvT[i, 0], MinvT[i, 1], MinvT[i, 2], MinvT[i, 3]
            f00 = G00[ix] * m0 + G01[ix] * m1
            f01 = G00[ix] * m2 + G01[ix] * m3
            f10 = G10[ix] * m0 + G11[ix] * m1
            f11 = G10[ix] * m2 + G11[ix] * m3
            e00 = (f00 * f00 + f10 * f10 - one) / two
            e01 = (f00 * f01 + f10 * f11) / two
            e11 = (f01 * f01 + f11 * f11 - one) / two
            tr = e00 + e11
            p[i] = -lam * tr
            s00 = lam * tr + two * mu * e00
            s01 = two * mu * e01
            s11 = lam * tr + two * mu * e11
            p00, p01 = f00 * s00 + f01 * s01, f00 * s01 + f01 * s11
            p10, p11 = f10 * s00 + f11 * s01, f10 * s01 + f11 * s11
            F[0, i], F[1, i], F[2, i], F[3, i] = f00, f01, f10, f11
            A[0, i] = p00 * m0 + p01 * m2
            A[1, i] = p00 * m1 + p01 * m3
            A[2, i] = p10 * m0 + p11 * m2
            A[3, i] = p10 * m1 + p11 * m3


@kernel(parallel=True)
def tlsph_lattice_force_2d(frame, F, A, nz, nx, off, r0o, g, hk, inv_rho, hg, acc):
    """a_i = (1/rho) sum_j (A_i + A_j) g_ij - hg W/|r0|^2 [((F_i + F_j) r0_ij - 2 r_ij) . r^_ij] r^_ij
    (mps._schemes.tlsph_force_2d); hk[k] = W(|r0_k|)/|r0_k|^2."""
    X, Z = frame[0], frame[1]
    two = frame.dtype.type(2.0)
    for iz in prange(nz):
        ax = np.zeros(nx, frame.dtype)
        az = np.zeros(nx, frame.dtype)
        for k in range(off.shape[0]):
            lo, m, i0, j0 = _row_span(off, k, iz, nz, nx)
            if m <= 0:
                continue
            xi, xj, zi, zj = X[i0:i0 + m], X[j0:j0 + m], Z[i0:i0 + m], Z[j0:j0 + m]
            A0i, A0j, A1i, A1j = A[0, i0:i0 + m], A[0, j0:j0 + m], A[1, i0:i0 + m], A[1, j0:j0 + m]
            A2i, A2j, A3i, A3j = A[2, i0:i0 + m], A[2, j0:j0 + m], A[3, i0:i0 + m], A[3, j0:j0 + m]
            F0i, F0j, F1i, F1j = F[0, i0:i0 + m], F[0, j0:j0 + m], F[1, i0:i0 + m], F[1, j0:j0 + m]
            F2i, F2j, F3i, F3j = F[2, i0:i0 + m], F[2, j0:j0 + m], F[3, i0:i0 + m], F[3, j0:j0 + m]
            axs, azs = ax[lo:lo + m], az[lo:lo + m]
            g0, g1, r0x, r0z, c = g[k, 0], g[k, 1], r0o[k, 0], r0o[k, 1], hg * hk[k]
            for t in range(m):
                rx = xj[t] - xi[t]
                rz = zj[t] - zi[t]
                rl2 = rx * rx + rz * rz
                ex = (F0i[t] + F0j[t]) * r0x + (F1i[t] + F1j[t]) * r0z - two * rx
                ez = (F2i[t] + F2j[t]) * r0x + (F3i[t] + F3j[t]) * r0z - two * rz
                hgf = c * (ex * rx + ez * rz) / rl2
                axs[t] += inv_rho * ((A0i[t] + A0j[t]) * g0 + (A1i[t] + A1j[t]) * g1) - hgf * rx
                azs[t] += inv_rho * ((A2i[t] + A2j[t]) * g0 + (A3i[t] + A3j[t]) * g1) - hgf * rz
        row = iz * nx
        for ix in range(nx):
            acc[row + ix, 0] = ax[ix]
            acc[row + ix, 1] = az[ix]


# ---- the corrected scheme (mps._schemes) on the lattice: L_i as (4, n) rows ------------------------

@kernel(parallel=True)
def corrected_lattice_pressure_2d(frame, nz, nx, off, r0o, w_d2, L, lam, p):
    """p_i = -lam sum_j w_ij u_ij . (R_ij L_i r0_ij) / |r0_ij|^2 (mps._schemes.corrected_pressure_2d)."""
    X, Z, C, S = frame[0], frame[1], frame[2], frame[3]
    for iz in prange(nz):
        acc = np.zeros(nx, frame.dtype)
        for k in range(off.shape[0]):
            lo, m, i0, j0 = _row_span(off, k, iz, nz, nx)
            if m <= 0:
                continue
            xi, xj, zi, zj = X[i0:i0 + m], X[j0:j0 + m], Z[i0:i0 + m], Z[j0:j0 + m]
            ci, cj, si, sj = C[i0:i0 + m], C[j0:j0 + m], S[i0:i0 + m], S[j0:j0 + m]
            L0, L1, L2, L3 = L[0, i0:i0 + m], L[1, i0:i0 + m], L[2, i0:i0 + m], L[3, i0:i0 + m]
            a = acc[lo:lo + m]
            r0x, r0z, wk = r0o[k, 0], r0o[k, 1], w_d2[k]
            for t in range(m):
                c = ci[t] * cj[t] - si[t] * sj[t]
                s = si[t] * cj[t] + ci[t] * sj[t]
                ux = xj[t] - xi[t] - (c * r0x - s * r0z)
                uz = zj[t] - zi[t] - (s * r0x + c * r0z)
                lx = L0[t] * r0x + L1[t] * r0z
                lz = L2[t] * r0x + L3[t] * r0z
                a[t] += wk * (ux * (c * lx - s * lz) + uz * (s * lx + c * lz))
        row = iz * nx
        for ix in range(nx):
            p[row + ix] = -lam * acc[ix]


@kernel(parallel=True)
def corrected_lattice_force_2d(frame, p, nz, nx, off, r0o, w_d2, L, coef_a, coef_r, two_mu, inv_rho, acc, alpha):
    """a_i = coef_a 2 mu sum_j w u_ij/|r0|^2 - (1/rho) sum_j w R_ij (p_i L_i + p_j L_j) r0_ij/|r0|^2 and
    the paper's torques (mps._schemes.corrected_force_2d)."""
    X, Z, C, S = frame[0], frame[1], frame[2], frame[3]
    for iz in prange(nz):
        ax = np.zeros(nx, frame.dtype)
        az = np.zeros(nx, frame.dtype)
        tq = np.zeros(nx, frame.dtype)
        for k in range(off.shape[0]):
            lo, m, i0, j0 = _row_span(off, k, iz, nz, nx)
            if m <= 0:
                continue
            xi, xj, zi, zj = X[i0:i0 + m], X[j0:j0 + m], Z[i0:i0 + m], Z[j0:j0 + m]
            ci, cj, si, sj = C[i0:i0 + m], C[j0:j0 + m], S[i0:i0 + m], S[j0:j0 + m]
            pi, pj = p[i0:i0 + m], p[j0:j0 + m]
            L0i, L0j, L1i, L1j = L[0, i0:i0 + m], L[0, j0:j0 + m], L[1, i0:i0 + m], L[1, j0:j0 + m]
            L2i, L2j, L3i, L3j = L[2, i0:i0 + m], L[2, j0:j0 + m], L[3, i0:i0 + m], L[3, j0:j0 + m]
            cai = coef_a[i0:i0 + m]
            axs, azs, tqs = ax[lo:lo + m], az[lo:lo + m], tq[lo:lo + m]
            r0x, r0z, wk = r0o[k, 0], r0o[k, 1], w_d2[k]
            for t in range(m):
                rx = xj[t] - xi[t]
                rz = zj[t] - zi[t]
                c = ci[t] * cj[t] - si[t] * sj[t]
                s = si[t] * cj[t] + ci[t] * sj[t]
                ux = rx - (c * r0x - s * r0z)
                uz = rz - (s * r0x + c * r0z)
                mx = (pi[t] * L0i[t] + pj[t] * L0j[t]) * r0x + (pi[t] * L1i[t] + pj[t] * L1j[t]) * r0z
                mz = (pi[t] * L2i[t] + pj[t] * L2j[t]) * r0x + (pi[t] * L3i[t] + pj[t] * L3j[t]) * r0z
                axs[t] += cai[t] * two_mu * ux * wk - inv_rho * wk * (c * mx - s * mz)
                azs[t] += cai[t] * two_mu * uz * wk - inv_rho * wk * (s * mx + c * mz)
                tqs[t] += (ux * rz - uz * rx) * wk
        row = iz * nx
        for ix in range(nx):
            acc[row + ix, 0] = ax[ix]
            acc[row + ix, 1] = az[ix]
            alpha[row + ix] = -coef_r[row + ix] * tq[ix]


# ---- the paper scheme in 3D: rows along x of a (z, y) column; frame (12, n) = x, y, z, R(q) ---------

@kernel(parallel=True)
def lattice_frame_3d(pos, quat, frame):
    """frame[:, i] = (x, y, z, R(q_i) row-major): eq. 7's rotation matrix of each particle."""
    for i in prange(pos.shape[0]):
        qx, qy, qz, s = quat[i, 0], quat[i, 1], quat[i, 2], quat[i, 3]
        frame[0, i], frame[1, i], frame[2, i] = pos[i, 0], pos[i, 1], pos[i, 2]
        frame[3, i] = 1 - 2 * qy * qy - 2 * qz * qz
        frame[4, i] = 2 * qx * qy - 2 * s * qz
        frame[5, i] = 2 * qx * qz + 2 * s * qy
        frame[6, i] = 2 * qx * qy + 2 * s * qz
        frame[7, i] = 1 - 2 * qx * qx - 2 * qz * qz
        frame[8, i] = 2 * qy * qz - 2 * s * qx
        frame[9, i] = 2 * qx * qz - 2 * s * qy
        frame[10, i] = 2 * qy * qz + 2 * s * qx
        frame[11, i] = 1 - 2 * qx * qx - 2 * qy * qy


@kernel(parallel=True)
def lattice_pressure_3d(frame, nz, ny, nx, off, r0o, w_d, column_mask, lo_dx, coef_p, p):
    """3D eq. 10 with u_ij = r_ij - (R(q_i) + R(q_j)) r0_ij / 2 (eq. 8), as mps._kernels.pressure_3d.
    A (y, x) plane is one flat loop per offset (rows of 47 particles are too short for SIMD to pay
    for its set-up); column_mask[dx - lo_dx, t] = 0 drops the pairs that wrap around a row end."""
    half = frame.dtype.type(0.5)
    plane = ny * nx
    for iz in prange(nz):
        acc = np.zeros(plane, frame.dtype)
        for k in range(off.shape[0]):
            t0, m, i0, j0 = _plane_span(off, k, iz, nz, ny, nx)
            if m <= 0:
                continue
            xi, yi, zi, R0i, R1i, R2i, R3i, R4i, R5i, R6i, R7i, R8i = _rows_3d(frame, i0, m)
            xj, yj, zj, R0j, R1j, R2j, R3j, R4j, R5j, R6j, R7j, R8j = _rows_3d(frame, j0, m)
            mk = column_mask[off[k, 2] - lo_dx, t0:t0 + m]
            a = acc[t0:t0 + m]
            ra, rb, rc, wk = r0o[k, 0], r0o[k, 1], r0o[k, 2], w_d[k]
            for t in range(m):
                rx = xj[t] - xi[t]
                ry = yj[t] - yi[t]
                rz = zj[t] - zi[t]
                u0 = rx - half * ((R0i[t] + R0j[t]) * ra + (R1i[t] + R1j[t]) * rb + (R2i[t] + R2j[t]) * rc)
                u1 = ry - half * ((R3i[t] + R3j[t]) * ra + (R4i[t] + R4j[t]) * rb + (R5i[t] + R5j[t]) * rc)
                u2 = rz - half * ((R6i[t] + R6j[t]) * ra + (R7i[t] + R7j[t]) * rb + (R8i[t] + R8j[t]) * rc)
                a[t] += (u0 * rx + u1 * ry + u2 * rz) / math.sqrt(rx * rx + ry * ry + rz * rz) * wk * mk[t]
        row = iz * plane
        for t in range(plane):
            p[row + t] = coef_p[row + t] * acc[t]


@kernel(parallel=True)
def lattice_force_3d(frame, p, nz, ny, nx, off, r0o, w_p, w_d2, column_mask, lo_dx, coef_a, coef_r, two_mu, literal_pj,
                     acc, alpha):
    """3D eq. 13 and eqs. 15-17, as mps._kernels.force_3d: alpha_i = -coef_r sum_j (u_ij x r_ij) w/|r0|^2;
    planes as in lattice_pressure_3d."""
    half = frame.dtype.type(0.5)
    plane = ny * nx
    for iz in prange(nz):
        a0 = np.zeros(plane, frame.dtype)
        a1 = np.zeros(plane, frame.dtype)
        a2 = np.zeros(plane, frame.dtype)
        g0 = np.zeros(plane, frame.dtype)
        g1 = np.zeros(plane, frame.dtype)
        g2 = np.zeros(plane, frame.dtype)
        for k in range(off.shape[0]):
            t0, m, i0, j0 = _plane_span(off, k, iz, nz, ny, nx)
            if m <= 0:
                continue
            xi, yi, zi, R0i, R1i, R2i, R3i, R4i, R5i, R6i, R7i, R8i = _rows_3d(frame, i0, m)
            xj, yj, zj, R0j, R1j, R2j, R3j, R4j, R5j, R6j, R7j, R8j = _rows_3d(frame, j0, m)
            mk = column_mask[off[k, 2] - lo_dx, t0:t0 + m]
            pi, pj = p[i0:i0 + m], p[j0:j0 + m]
            b0, b1, b2 = a0[t0:t0 + m], a1[t0:t0 + m], a2[t0:t0 + m]
            c0, c1, c2 = g0[t0:t0 + m], g1[t0:t0 + m], g2[t0:t0 + m]
            ra, rb, rc, wp, wd2 = r0o[k, 0], r0o[k, 1], r0o[k, 2], w_p[k], w_d2[k]
            # two loops (forces, torques), each within LLVM's budget of runtime alias checks
            for t in range(m):
                rx = xj[t] - xi[t]
                ry = yj[t] - yi[t]
                rz = zj[t] - zi[t]
                u0 = rx - half * ((R0i[t] + R0j[t]) * ra + (R1i[t] + R1j[t]) * rb + (R2i[t] + R2j[t]) * rc)
                u1 = ry - half * ((R3i[t] + R3j[t]) * ra + (R4i[t] + R4j[t]) * rb + (R5i[t] + R5j[t]) * rc)
                u2 = rz - half * ((R6i[t] + R6j[t]) * ra + (R7i[t] + R7j[t]) * rb + (R8i[t] + R8j[t]) * rc)
                pij = pj[t] if literal_pj else pi[t] + pj[t]
                pf = pij * wp / math.sqrt(rx * rx + ry * ry + rz * rz)
                b0[t] += (two_mu * u0 * wd2 - pf * rx) * mk[t]
                b1[t] += (two_mu * u1 * wd2 - pf * ry) * mk[t]
                b2[t] += (two_mu * u2 * wd2 - pf * rz) * mk[t]
            for t in range(m):
                rx = xj[t] - xi[t]
                ry = yj[t] - yi[t]
                rz = zj[t] - zi[t]
                u0 = rx - half * ((R0i[t] + R0j[t]) * ra + (R1i[t] + R1j[t]) * rb + (R2i[t] + R2j[t]) * rc)
                u1 = ry - half * ((R3i[t] + R3j[t]) * ra + (R4i[t] + R4j[t]) * rb + (R5i[t] + R5j[t]) * rc)
                u2 = rz - half * ((R6i[t] + R6j[t]) * ra + (R7i[t] + R7j[t]) * rb + (R8i[t] + R8j[t]) * rc)
                c0[t] += (u1 * rz - u2 * ry) * wd2 * mk[t]
                c1[t] += (u2 * rx - u0 * rz) * wd2 * mk[t]
                c2[t] += (u0 * ry - u1 * rx) * wd2 * mk[t]
        row = iz * plane
        for t in range(plane):
            i = row + t
            acc[i, 0] = coef_a[i] * a0[t]
            acc[i, 1] = coef_a[i] * a1[t]
            acc[i, 2] = coef_a[i] * a2[t]
            alpha[i, 0] = -coef_r[i] * g0[t]
            alpha[i, 1] = -coef_r[i] * g1[t]
            alpha[i, 2] = -coef_r[i] * g2[t]
