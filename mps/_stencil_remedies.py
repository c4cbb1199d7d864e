"""The remedy schemes' 2D passes (mps._schemes: "corrected", "tlsph") on the lattice, as row
stencils in the form of mps._stencil (unit-stride row slices that LLVM vectorises, accumulators in
the state's dtype; the corrected scheme's bonds evaluated once for both ends, in mps._stencil's
chunks)."""
from __future__ import annotations

import numpy as np
from numba import prange

from mpsfdm.shared.jit import kernel

from ._stencil import _add_both_ends, _bond_2d, _chunk_pairs, _chunks, _forward_span, _pair_rows_2d, _row_span

# ---- TLSPH (mps._schemes, Ganzenmueller 2015) on the lattice ---------------------------------------
# g_ij = V W'(|r0|) r0/|r0| and W(|r0|)/|r0|^2 depend on the offset only (g[k], hk[k]); M_i^-T is
# per particle (MinvT, row-major), so F_i = sum_j r_ij (x) (M_i^-T g_ij) = G_i M_i^-1 with
# G_i = sum_k r_ij (x) g_k. The stress pass leaves F and A = P M^-T as (4, n) rows for the force pass.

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
def tlsph_lattice_force_2d(frame, F, A, nz, nx, off, r0o, g, hk, inv_rho, hg, sums, acc):
    """a_i = (1/rho) sum_j (A_i + A_j) g_ij - hg W/|r0|^2 [((F_i + F_j) r0_ij - 2 r_ij) . r^_ij] r^_ij
    (mps._schemes.tlsph_force_2d); hk[k] = W(|r0_k|)/|r0_k|^2. Both terms are antisymmetric under
    i <-> j (g, r0 and r change sign), so each bond is evaluated once for both ends (mps._stencil);
    sums: (>= 2, n) scratch."""
    X, Z = frame[0], frame[1]
    two = frame.dtype.type(2.0)
    n = nz * nx
    for i in prange(n):
        sums[0, i] = 0.0
        sums[1, i] = 0.0
    for colour in range(2):
        for chunk in prange(_chunks(nz, colour)):
            bx = np.empty(nx, frame.dtype)
            bz = np.empty(nx, frame.dtype)
            for pair in range(_chunk_pairs(chunk, colour, nz, off)):
                k, m, i0, j0 = _forward_span(pair, chunk, colour, off, nz, nx)
                if m <= 0:
                    continue
                xi, xj, zi, zj = X[i0:i0 + m], X[j0:j0 + m], Z[i0:i0 + m], Z[j0:j0 + m]
                A0i, A0j, A1i, A1j = A[0, i0:i0 + m], A[0, j0:j0 + m], A[1, i0:i0 + m], A[1, j0:j0 + m]
                A2i, A2j, A3i, A3j = A[2, i0:i0 + m], A[2, j0:j0 + m], A[3, i0:i0 + m], A[3, j0:j0 + m]
                F0i, F0j, F1i, F1j = F[0, i0:i0 + m], F[0, j0:j0 + m], F[1, i0:i0 + m], F[1, j0:j0 + m]
                F2i, F2j, F3i, F3j = F[2, i0:i0 + m], F[2, j0:j0 + m], F[3, i0:i0 + m], F[3, j0:j0 + m]
                g0, g1, r0x, r0z, c = g[k, 0], g[k, 1], r0o[k, 0], r0o[k, 1], hg * hk[k]
                for t in range(m):
                    rx = xj[t] - xi[t]
                    rz = zj[t] - zi[t]
                    rl2 = rx * rx + rz * rz
                    ex = (F0i[t] + F0j[t]) * r0x + (F1i[t] + F1j[t]) * r0z - two * rx
                    ez = (F2i[t] + F2j[t]) * r0x + (F3i[t] + F3j[t]) * r0z - two * rz
                    hgf = c * (ex * rx + ez * rz) / rl2
                    bx[t] = inv_rho * ((A0i[t] + A0j[t]) * g0 + (A1i[t] + A1j[t]) * g1) - hgf * rx
                    bz[t] = inv_rho * ((A2i[t] + A2j[t]) * g0 + (A3i[t] + A3j[t]) * g1) - hgf * rz
                _add_both_ends(sums[0], i0, j0, bx, -1.0, m)
                _add_both_ends(sums[1], i0, j0, bz, -1.0, m)
    for i in prange(n):
        acc[i, 0] = sums[0, i]
        acc[i, 1] = sums[1, i]


# ---- the corrected scheme (mps._schemes) on the lattice: L_i as (4, n) rows ------------------------
# The force pass evaluates each bond once for both ends (mps._stencil): 2 mu w u/|r0|^2 and
# w R (p_i L_i + p_j L_j) r0/|r0|^2 are antisymmetric under i <-> j, the torque term symmetric. The
# pressure pass, with no square root or division per bond, is faster over every offset with one
# accumulator than once per bond with the four of (R^T u) (x) r0 (measured).

@kernel(parallel=True)
def corrected_lattice_pressure_2d(frame, nz, nx, off, r0o, w_d2, L, lam, p):
    """p_i = -lam sum_j w_ij u_ij . (R_ij L_i r0_ij) / |r0_ij|^2 (mps._schemes.corrected_pressure_2d)."""
    for iz in prange(nz):
        acc = np.zeros(nx, frame.dtype)
        for k in range(off.shape[0]):
            lo, m, i0, j0 = _row_span(off, k, iz, nz, nx)
            if m <= 0:
                continue
            xi, xj, zi, zj, ci, cj, si, sj = _pair_rows_2d(frame, i0, j0, m)
            L0, L1, L2, L3 = L[0, i0:i0 + m], L[1, i0:i0 + m], L[2, i0:i0 + m], L[3, i0:i0 + m]
            a = acc[lo:lo + m]
            r0x, r0z, wk = r0o[k, 0], r0o[k, 1], w_d2[k]
            for t in range(m):
                ux, uz, _, _, c, s = _bond_2d(xi, xj, zi, zj, ci, cj, si, sj, t, r0x, r0z)
                lx = L0[t] * r0x + L1[t] * r0z
                lz = L2[t] * r0x + L3[t] * r0z
                a[t] += wk * (ux * (c * lx - s * lz) + uz * (s * lx + c * lz))
        row = iz * nx
        for ix in range(nx):
            p[row + ix] = -lam * acc[ix]


@kernel(parallel=True)
def corrected_lattice_force_2d(frame, p, nz, nx, off, r0o, w_d2, L, coef_a, coef_r, two_mu, inv_rho, sums, acc, alpha):
    """a_i = coef_a 2 mu sum_j w u_ij/|r0|^2 - (1/rho) sum_j w R_ij (p_i L_i + p_j L_j) r0_ij/|r0|^2 and
    the paper's torques (mps._schemes.corrected_force_2d); sums: (5, n) scratch for the elastic,
    pressure and torque sums before their coefficients."""
    n = nz * nx
    for i in prange(n):
        for c in range(5):
            sums[c, i] = 0.0
    for colour in range(2):
        for chunk in prange(_chunks(nz, colour)):
            b = np.empty((5, nx), frame.dtype)
            for pair in range(_chunk_pairs(chunk, colour, nz, off)):
                k, m, i0, j0 = _forward_span(pair, chunk, colour, off, nz, nx)
                if m <= 0:
                    continue
                xi, xj, zi, zj, ci, cj, si, sj = _pair_rows_2d(frame, i0, j0, m)
                pi, pj = p[i0:i0 + m], p[j0:j0 + m]
                L0i, L0j, L1i, L1j = L[0, i0:i0 + m], L[0, j0:j0 + m], L[1, i0:i0 + m], L[1, j0:j0 + m]
                L2i, L2j, L3i, L3j = L[2, i0:i0 + m], L[2, j0:j0 + m], L[3, i0:i0 + m], L[3, j0:j0 + m]
                b0, b1, b2, b3, b4 = b[0], b[1], b[2], b[3], b[4]
                r0x, r0z, wk = r0o[k, 0], r0o[k, 1], w_d2[k]
                for t in range(m):
                    ux, uz, rx, rz, c, s = _bond_2d(xi, xj, zi, zj, ci, cj, si, sj, t, r0x, r0z)
                    mx = (pi[t] * L0i[t] + pj[t] * L0j[t]) * r0x + (pi[t] * L1i[t] + pj[t] * L1j[t]) * r0z
                    mz = (pi[t] * L2i[t] + pj[t] * L2j[t]) * r0x + (pi[t] * L3i[t] + pj[t] * L3j[t]) * r0z
                    b0[t] = two_mu * ux * wk
                    b1[t] = two_mu * uz * wk
                    b2[t] = wk * (c * mx - s * mz)
                    b3[t] = wk * (s * mx + c * mz)
                    b4[t] = (ux * rz - uz * rx) * wk
                for c in range(4):
                    _add_both_ends(sums[c], i0, j0, b[c], -1.0, m)
                _add_both_ends(sums[4], i0, j0, b4, 1.0, m)
    for i in prange(n):
        acc[i, 0] = coef_a[i] * sums[0, i] - inv_rho * sums[2, i]
        acc[i, 1] = coef_a[i] * sums[1, i] - inv_rho * sums[3, i]
        alpha[i] = -coef_r[i] * sums[4, i]
