"""The paper scheme's 3D passes on the lattice (the 3D form of mps._stencil): the frame has seven
rows (x, y, z and the unit quaternion qx, qy, qz, s) and each task is one (y, x) plane, looped over
flat. A bond rotates r0 by both ends' quaternions, R(q) r0 = r0 + 2 s (v x r0) + 2 v x (v x r0)
with v = (qx, qy, qz) (eq. 7's matrix applied without forming it): fourteen rows read per bond
instead of the matrices' twenty-four."""
from __future__ import annotations

import math

import numba as nb
import numpy as np
from numba import prange

from mpsfdm.shared.jit import kernel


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
    """The seven 3D frame rows (x, y, z, qx, qy, qz, s) from particle i0 on, m long."""
    return (frame[0, i0:i0 + m], frame[1, i0:i0 + m], frame[2, i0:i0 + m], frame[3, i0:i0 + m], frame[4, i0:i0 + m],
            frame[5, i0:i0 + m], frame[6, i0:i0 + m])


@nb.njit(inline="always")
def _half_rotated(qx, qy, qz, s, a, b, c):
    """(R(q) r0 - r0) / 2 for r0 = (a, b, c): s (v x r0) + v x (v x r0)."""
    w0, w1, w2 = qy * c - qz * b, qz * a - qx * c, qx * b - qy * a
    return (s * w0 + qy * w2 - qz * w1, s * w1 + qz * w0 - qx * w2, s * w2 + qx * w1 - qy * w0)


@kernel(parallel=True)
def lattice_frame_3d(pos, quat, frame):
    """frame[:, i] = (x, y, z, qx, qy, qz, s) of particle i."""
    for i in prange(pos.shape[0]):
        frame[0, i], frame[1, i], frame[2, i] = pos[i, 0], pos[i, 1], pos[i, 2]
        frame[3, i], frame[4, i], frame[5, i], frame[6, i] = quat[i, 0], quat[i, 1], quat[i, 2], quat[i, 3]


@kernel(parallel=True)
def lattice_pressure_3d(frame, nz, ny, nx, off, r0o, w_d, column_mask, lo_dx, coef_p, p):
    """3D eq. 10 with u_ij = r_ij - (R(q_i) + R(q_j)) r0_ij / 2 (eq. 8), as mps._kernels.pressure_3d.
    A (y, x) plane is one flat loop per offset (rows of 47 particles are too short for SIMD to pay
    for its set-up); column_mask[dx - lo_dx, t] = 0 drops the pairs that wrap around a row end."""
    plane = ny * nx
    for iz in prange(nz):
        acc = np.zeros(plane, frame.dtype)
        for k in range(off.shape[0]):
            t0, m, i0, j0 = _plane_span(off, k, iz, nz, ny, nx)
            if m <= 0:
                continue
            xi, yi, zi, ai, bi, ci, si = _rows_3d(frame, i0, m)
            xj, yj, zj, aj, bj, cj, sj = _rows_3d(frame, j0, m)
            mk = column_mask[off[k, 2] - lo_dx, t0:t0 + m]
            acc_k = acc[t0:t0 + m]
            ra, rb, rc, wk = r0o[k, 0], r0o[k, 1], r0o[k, 2], w_d[k]
            for t in range(m):
                rx, ry, rz = xj[t] - xi[t], yj[t] - yi[t], zj[t] - zi[t]
                h0, h1, h2 = _half_rotated(ai[t], bi[t], ci[t], si[t], ra, rb, rc)
                g0, g1, g2 = _half_rotated(aj[t], bj[t], cj[t], sj[t], ra, rb, rc)
                u0, u1, u2 = rx - ra - (h0 + g0), ry - rb - (h1 + g1), rz - rc - (h2 + g2)
                acc_k[t] += (u0 * rx + u1 * ry + u2 * rz) / math.sqrt(rx * rx + ry * ry + rz * rz) * wk * mk[t]
        row = iz * plane
        for t in range(plane):
            p[row + t] = coef_p[row + t] * acc[t]


@kernel(parallel=True)
def lattice_force_3d(frame, p, nz, ny, nx, off, r0o, w_p, w_d2, column_mask, lo_dx, coef_a, coef_r, two_mu, literal_pj,
                     acc, alpha):
    """3D eq. 13 and eqs. 15-17, as mps._kernels.force_3d: alpha_i = -coef_r sum_j (u_ij x r_ij) w/|r0|^2;
    planes as in lattice_pressure_3d."""
    plane = ny * nx
    for iz in prange(nz):
        a0 = np.zeros(plane, frame.dtype)
        a1 = np.zeros(plane, frame.dtype)
        a2 = np.zeros(plane, frame.dtype)
        e0 = np.zeros(plane, frame.dtype)
        e1 = np.zeros(plane, frame.dtype)
        e2 = np.zeros(plane, frame.dtype)
        for k in range(off.shape[0]):
            t0, m, i0, j0 = _plane_span(off, k, iz, nz, ny, nx)
            if m <= 0:
                continue
            xi, yi, zi, ai, bi, ci, si = _rows_3d(frame, i0, m)
            xj, yj, zj, aj, bj, cj, sj = _rows_3d(frame, j0, m)
            mk = column_mask[off[k, 2] - lo_dx, t0:t0 + m]
            pi, pj = p[i0:i0 + m], p[j0:j0 + m]
            b0, b1, b2 = a0[t0:t0 + m], a1[t0:t0 + m], a2[t0:t0 + m]
            c0, c1, c2 = e0[t0:t0 + m], e1[t0:t0 + m], e2[t0:t0 + m]
            ra, rb, rc, wp, wd2 = r0o[k, 0], r0o[k, 1], r0o[k, 2], w_p[k], w_d2[k]
            for t in range(m):
                rx, ry, rz = xj[t] - xi[t], yj[t] - yi[t], zj[t] - zi[t]
                h0, h1, h2 = _half_rotated(ai[t], bi[t], ci[t], si[t], ra, rb, rc)
                g0, g1, g2 = _half_rotated(aj[t], bj[t], cj[t], sj[t], ra, rb, rc)
                u0, u1, u2 = rx - ra - (h0 + g0), ry - rb - (h1 + g1), rz - rc - (h2 + g2)
                pij = pj[t] if literal_pj else pi[t] + pj[t]
                pf = pij * wp / math.sqrt(rx * rx + ry * ry + rz * rz)
                b0[t] += (two_mu * u0 * wd2 - pf * rx) * mk[t]
                b1[t] += (two_mu * u1 * wd2 - pf * ry) * mk[t]
                b2[t] += (two_mu * u2 * wd2 - pf * rz) * mk[t]
                c0[t] += (u1 * rz - u2 * ry) * wd2 * mk[t]
                c1[t] += (u2 * rx - u0 * rz) * wd2 * mk[t]
                c2[t] += (u0 * ry - u1 * rx) * wd2 * mk[t]
        row = iz * plane
        for t in range(plane):
            i = row + t
            acc[i, 0] = coef_a[i] * a0[t]
            acc[i, 1] = coef_a[i] * a1[t]
            acc[i, 2] = coef_a[i] * a2[t]
            alpha[i, 0] = -coef_r[i] * e0[t]
            alpha[i, 1] = -coef_r[i] * e1[t]
            alpha[i, 2] = -coef_r[i] * e2[t]
