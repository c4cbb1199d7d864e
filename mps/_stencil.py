"""The paper scheme's 2D passes on a regular particle lattice, as SIMD row stencils.

Particle i = iz nx + ix and its neighbours are fixed index offsets (dz, dx), so the bond arrays of
the CSR kernels (mps._kernels: indices, r0, dist, w, 40 bytes per bond and pass) reduce to one
entry per offset. The state is read from a structure-of-arrays frame (4, n) = (x, z, cos theta/2,
sin theta/2), written once per step by `lattice_frame_2d`; the bond loops then run over unit-stride
row slices with no index arithmetic in the loop, which LLVM vectorises (4 float64 or 8 float32
lanes with AVX2). Accumulators have the state's dtype. The 3D passes are in mps._stencil_3d, the
remedy schemes' in mps._stencil_remedies.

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
def _pair_rows_2d(frame, i0, j0, m):
    """The 2D frame rows (x, z, cos, sin of the half angle) of a span's i and j ends, m long:
    (xi, xj, zi, zj, ci, cj, si, sj)."""
    return (frame[0, i0:i0 + m], frame[0, j0:j0 + m], frame[1, i0:i0 + m], frame[1, j0:j0 + m],
            frame[2, i0:i0 + m], frame[2, j0:j0 + m], frame[3, i0:i0 + m], frame[3, j0:j0 + m])


@nb.njit(inline="always")
def _bond_2d(xi, xj, zi, zj, ci, cj, si, sj, t, r0x, r0z):
    """u_ij = r_ij - R((theta_i + theta_j)/2) r0_ij (eqs. 2-3) of pair t of a row span, with r_ij and
    the mean rotation's cos and sin (angle-sum rule on the half angles)."""
    rx = xj[t] - xi[t]
    rz = zj[t] - zi[t]
    c = ci[t] * cj[t] - si[t] * sj[t]
    s = si[t] * cj[t] + ci[t] * sj[t]
    return rx - (c * r0x - s * r0z), rz - (s * r0x + c * r0z), rx, rz, c, s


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
def field_rows_2d(v, rows):
    """rows[c, i] = v[i, c] for c < 2: a 2D field (n, 2) as structure-of-arrays rows (the positions
    of the TLSPH lattice passes, the lsmps operand)."""
    for i in prange(v.shape[0]):
        rows[0, i] = v[i, 0]
        rows[1, i] = v[i, 1]


@kernel(parallel=True)
def lattice_pressure_2d(frame, nz, nx, off, r0o, w_d, coef_p, p):
    """p_i = -lam d/n0 sum_j eps^n_ij w_ij (eq. 10), eps^n_ij = u_ij . r_ij/|r_ij| / |r0_ij| (eq. 9),
    u_ij = r_ij - R((theta_i + theta_j)/2) r0_ij (eqs. 2-3), over the neighbours inside the body."""
    for iz in prange(nz):
        acc = np.zeros(nx, frame.dtype)
        for k in range(off.shape[0]):
            lo, m, i0, j0 = _row_span(off, k, iz, nz, nx)
            if m <= 0:
                continue
            xi, xj, zi, zj, ci, cj, si, sj = _pair_rows_2d(frame, i0, j0, m)
            a = acc[lo:lo + m]
            r0x, r0z, wk = r0o[k, 0], r0o[k, 1], w_d[k]
            for t in range(m):
                ux, uz, rx, rz, _, _ = _bond_2d(xi, xj, zi, zj, ci, cj, si, sj, t, r0x, r0z)
                a[t] += (ux * rx + uz * rz) / math.sqrt(rx * rx + rz * rz) * wk
        row = iz * nx
        for ix in range(nx):
            p[row + ix] = coef_p[row + ix] * acc[ix]


@kernel(parallel=True)
def lattice_force_2d(frame, p, nz, nx, off, r0o, w_p, w_d2, coef_a, coef_r, two_mu, literal_pj, acc, alpha):
    """Acceleration (eq. 13) and angular acceleration (eqs. 15-17), as mps._kernels.force_2d:
    a_i = coef_a [sum_j 2 mu u_ij w/|r0|^2 - sum_j p_ij r_ij w/(|r0||r|)],
    alpha_i = -coef_r sum_j (u_ij x r_ij) w/|r0|^2."""
    for iz in prange(nz):
        ax = np.zeros(nx, frame.dtype)
        az = np.zeros(nx, frame.dtype)
        tq = np.zeros(nx, frame.dtype)
        for k in range(off.shape[0]):
            lo, m, i0, j0 = _row_span(off, k, iz, nz, nx)
            if m <= 0:
                continue
            xi, xj, zi, zj, ci, cj, si, sj = _pair_rows_2d(frame, i0, j0, m)
            pi, pj = p[i0:i0 + m], p[j0:j0 + m]
            axs, azs, tqs = ax[lo:lo + m], az[lo:lo + m], tq[lo:lo + m]
            r0x, r0z, wp, wd2 = r0o[k, 0], r0o[k, 1], w_p[k], w_d2[k]
            for t in range(m):
                ux, uz, rx, rz, _, _ = _bond_2d(xi, xj, zi, zj, ci, cj, si, sj, t, r0x, r0z)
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
