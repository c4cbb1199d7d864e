"""The paper scheme's 2D passes on a regular particle lattice, as SIMD row stencils.

Particle i = iz nx + ix and its neighbours are fixed index offsets (dz, dx), so the bond arrays of
the CSR kernels (mps._kernels: indices, r0, dist, w, 40 bytes per bond and pass) reduce to one
entry per offset. The state is read from a structure-of-arrays frame (4, n) = (x, z, cos theta/2,
sin theta/2), written once per step by `lattice_frame_2d`; the bond loops then run over unit-stride
row slices with no index arithmetic in the loop, which LLVM vectorises (4 float64 or 8 float32
lanes with AVX2). Accumulators have the state's dtype. The 3D passes are in mps._stencil_3d, the
remedy schemes' in mps._stencil_remedies.

Same equations as pressure_2d / force_2d, each bond evaluated once for both its ends (below), so
the results agree to rounding (r0 = offset l0 here, x0_j - x0_i there); the averaged pressure p_ij = (p_i + p_j)/2 enters as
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


# Below |theta/2| = SERIES_REACH the half angle's cos and sin come from their Taylor series to
# x^12 and x^11 (the first term left out is below 1e-22 of the value: exact to rounding), in a loop
# that vectorises; libm's cos and sin, one call each per particle, cost as much as the pressure
# pass. The rare larger angles are redone with libm after it.
SERIES_REACH = 0.1
COS_SERIES = (1 / 2, 1 / 24, 1 / 720, 1 / 40320, 1 / 3628800, 1 / 479001600)   # 1/(2k)!
SIN_SERIES = (1 / 6, 1 / 120, 1 / 5040, 1 / 362880, 1 / 39916800)             # 1/(2k+1)!


@nb.njit(inline="always")
def _alternating_series(coef, h2):
    """coef[0] - h2 coef[1] + h2^2 coef[2] - ... by Horner's rule, from the highest term."""
    acc = coef[-1]
    for k in range(len(coef) - 2, -1, -1):
        acc = coef[k] - h2 * acc
    return acc


@kernel(parallel=True)
def lattice_frame_2d(pos, theta, frame):
    """frame[:, i] = (x_i, z_i, cos(theta_i/2), sin(theta_i/2)); the mean rotation of eq. 3 is then
    formed per bond by the angle-sum rule."""
    n = pos.shape[0]
    far = 0
    for i in prange(n):
        h = 0.5 * np.float64(theta[i])
        h2 = h * h
        frame[0, i] = pos[i, 0]
        frame[1, i] = pos[i, 1]
        frame[2, i] = 1.0 - h2 * _alternating_series(COS_SERIES, h2)
        frame[3, i] = h * (1.0 - h2 * _alternating_series(SIN_SERIES, h2))
        far += abs(h) > SERIES_REACH
    if far:
        for i in prange(n):
            if abs(0.5 * theta[i]) > SERIES_REACH:
                frame[2, i] = math.cos(0.5 * theta[i])
                frame[3, i] = math.sin(0.5 * theta[i])


@kernel(parallel=True)
def field_rows_2d(v, rows):
    """rows[c, i] = v[i, c] for c < 2: a 2D field (n, 2) as structure-of-arrays rows (the positions
    of the TLSPH lattice passes, the lsmps operand)."""
    for i in prange(v.shape[0]):
        rows[0, i] = v[i, 0]
        rows[1, i] = v[i, 1]


# Each bond (i, j) is evaluated once, from its end i with the offsets of positive flat index, and
# added to both ends: every quantity of a bond is symmetric or antisymmetric under i <-> j
# (u_ji = -u_ij, r_ji = -r_ij, the mean rotation is shared), which halves the square roots and
# divisions that bound these passes. Rows go in chunks of CHUNK_ROWS; a chunk also adds into the
# first rows of the next one (dz <= CHUNK_ROWS), so the even chunks run in parallel, then the odd
# ones. The chunking is fixed, so the summation order (and the rounding) does not depend on the
# thread count.
CHUNK_ROWS = 8


@nb.njit(inline="always")
def _chunks(nz, colour):
    """The number of chunks of one colour (0: even, 1: odd) on nz rows."""
    n = (nz + CHUNK_ROWS - 1) // CHUNK_ROWS
    return (n - colour + 1) // 2


@nb.njit(inline="always")
def _is_forward(off, k):
    """Whether offset k has a positive flat index (dz > 0, or dz = 0 and dx > 0)."""
    return off[k, 0] > 0 or (off[k, 0] == 0 and off[k, 1] > 0)


@nb.njit(inline="always")
def _chunk_pairs(c, colour, nz, off):
    """How many (row, offset) pairs chunk c of one colour holds: its rows (CHUNK_ROWS, fewer in the
    last) times the offsets, row by row (_forward_span)."""
    first = (2 * c + colour) * CHUNK_ROWS
    return (min(nz, first + CHUNK_ROWS) - first) * off.shape[0]


@nb.njit(inline="always")
def _forward_span(q, c, colour, off, nz, nx):
    """(k, m, i0, j0) of pair q of chunk c of one colour: offset k, and the m pairs (flat index of
    i and of j at the first) it makes from the pair's row when k is a forward offset (m <= 0: none,
    or not forward). The one rule of the passes' order: chunk by chunk, row by row, offset by offset."""
    K = off.shape[0]
    iz, k = (2 * c + colour) * CHUNK_ROWS + q // K, q % K
    if not _is_forward(off, k):
        return k, 0, 0, 0
    _, m, i0, j0 = _row_span(off, k, iz, nz, nx)
    return k, m, i0, j0


@nb.njit(inline="always")
def _add_both_ends(sums, i0, j0, b, sign_j, m):
    """sums[i0 + t] += b[t] and sums[j0 + t] += sign_j b[t], t < m (sign_j = 1: a symmetric bond
    term, -1: antisymmetric; two loops, so that a j end that overlaps the i end, dz = 0, does not
    keep either from vectorising)."""
    si, sj = sums[i0:i0 + m], sums[j0:j0 + m]
    for t in range(m):
        si[t] += b[t]
    for t in range(m):
        sj[t] += sign_j * b[t]


@kernel(parallel=True)
def lattice_pressure_2d(frame, nz, nx, off, r0o, w_d, coef_p, p):
    """p_i = -lam d/n0 sum_j eps^n_ij w_ij (eq. 10), eps^n_ij = u_ij . r_ij/|r_ij| / |r0_ij| (eq. 9),
    u_ij = r_ij - R((theta_i + theta_j)/2) r0_ij (eqs. 2-3), over the neighbours inside the body;
    eps^n_ij w_ij is symmetric, so each bond adds it to both ends."""
    n = nz * nx
    for i in prange(n):
        p[i] = 0.0
    for colour in range(2):
        for c in prange(_chunks(nz, colour)):
            b = np.empty(nx, frame.dtype)
            for pair in range(_chunk_pairs(c, colour, nz, off)):
                k, m, i0, j0 = _forward_span(pair, c, colour, off, nz, nx)
                if m <= 0:
                    continue
                xi, xj, zi, zj, ci, cj, si, sj = _pair_rows_2d(frame, i0, j0, m)
                r0x, r0z, wk = r0o[k, 0], r0o[k, 1], w_d[k]
                for t in range(m):
                    ux, uz, rx, rz, _, _ = _bond_2d(xi, xj, zi, zj, ci, cj, si, sj, t, r0x, r0z)
                    b[t] = (ux * rx + uz * rz) / math.sqrt(rx * rx + rz * rz) * wk
                _add_both_ends(p, i0, j0, b, 1.0, m)
    for i in prange(n):
        p[i] *= coef_p[i]


@kernel(parallel=True)
def lattice_force_2d(frame, p, nz, nx, off, r0o, w_p, w_d2, coef_a, coef_r, two_mu, literal_pj, sums, acc, alpha):
    """Acceleration (eq. 13) and angular acceleration (eqs. 15-17), as mps._kernels.force_2d:
    a_i = coef_a [sum_j 2 mu u_ij w/|r0|^2 - sum_j p_ij r_ij w/(|r0||r|)],
    alpha_i = -coef_r sum_j (u_ij x r_ij) w/|r0|^2. Per bond, 2 mu u w/|r0|^2 and r w/(|r0||r|) are
    antisymmetric and the torque term symmetric; p_ij is p_j at i and p_i at j (literal), or
    p_i + p_j at both. sums: (3, n) scratch for the sums of a, alpha before their coefficients."""
    n = nz * nx
    for i in prange(n):
        sums[0, i] = 0.0
        sums[1, i] = 0.0
        sums[2, i] = 0.0
    ax, az, tq = sums[0], sums[1], sums[2]
    for colour in range(2):
        for c in prange(_chunks(nz, colour)):
            bx = np.empty(nx, frame.dtype)
            bz = np.empty(nx, frame.dtype)
            bt = np.empty(nx, frame.dtype)
            qx = np.empty(nx, frame.dtype)
            qz = np.empty(nx, frame.dtype)
            for pair in range(_chunk_pairs(c, colour, nz, off)):
                k, m, i0, j0 = _forward_span(pair, c, colour, off, nz, nx)
                if m <= 0:
                    continue
                xi, xj, zi, zj, ci, cj, si, sj = _pair_rows_2d(frame, i0, j0, m)
                r0x, r0z, wp, wd2 = r0o[k, 0], r0o[k, 1], w_p[k], w_d2[k]
                for t in range(m):
                    ux, uz, rx, rz, _, _ = _bond_2d(xi, xj, zi, zj, ci, cj, si, sj, t, r0x, r0z)
                    q = wp / math.sqrt(rx * rx + rz * rz)
                    bx[t] = two_mu * ux * wd2
                    bz[t] = two_mu * uz * wd2
                    bt[t] = (ux * rz - uz * rx) * wd2
                    qx[t] = q * rx
                    qz[t] = q * rz
                _add_both_ends(tq, i0, j0, bt, 1.0, m)
                pi, pj = p[i0:i0 + m], p[j0:j0 + m]
                axi, azi, axj, azj = ax[i0:i0 + m], az[i0:i0 + m], ax[j0:j0 + m], az[j0:j0 + m]
                for t in range(m):  # i end: p_ij = p_j (literal) or p_i + p_j
                    pij = pj[t] if literal_pj else pi[t] + pj[t]
                    axi[t] += bx[t] - pij * qx[t]
                    azi[t] += bz[t] - pij * qz[t]
                for t in range(m):  # j end: u and r change sign; p_ji = p_i (literal) or p_i + p_j
                    pji = pi[t] if literal_pj else pi[t] + pj[t]
                    axj[t] += pji * qx[t] - bx[t]
                    azj[t] += pji * qz[t] - bz[t]
    for i in prange(n):
        acc[i, 0] = coef_a[i] * ax[i]
        acc[i, 1] = coef_a[i] * az[i]
        alpha[i] = -coef_r[i] * tq[i]
