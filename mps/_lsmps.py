"""The LSMPS operator (mps.lsmps) on the particle lattice, 2D and 3D: a constant stencil inside, own rows at the edges.

On the reference lattice every particle whose neighbourhood is complete and that has no face fits
the same least-squares system, so its operator block per neighbour offset k is one matrix B_k for
all of them: out_i = sum_k B_k (y_{i + off_k} - y_i). The particles within reach of the lattice's
box (faces, corners, symmetry and absorbing rows, ghost rows) and those whose bonds a crack cut keep
rows of their own (mps.bonds.own_rows), stored once per kind of row (the same faces and neighbour
offsets give the same fit) as neighbour offsets j - i. The kernel applies the stencil to every
particle at least `reach` rows and columns inside the box, then overwrites the own particles from
their rows, a run of consecutive ones of one kind (a face's row) as a stencil along it. The input
is read as structure-of-arrays rows (2, n), so that the loops run over unit-stride row slices,
which LLVM vectorises (7x the same loop over an (n, 2) field at 2e5 particles); blocks are
(K, C, 2), C output components per input pair (2 for the operator, 4 for the displacement
gradient); accumulators have the output's dtype.
"""
from __future__ import annotations

import numba as nb
import numpy as np
from numba import prange

from mpsfdm.shared.jit import kernel

RUN_FROM = 4  # own particles in a run of this many of one kind or more: a stencil along it (vectorised)


@nb.njit(inline="always")
def _operator_row_2d(y, i0, m, nx, off, blocks, even, a0, a1):
    """a0, a1 (m) += the operator's (C = 2) stencil over the lattice row of m particles from i0:
    both components in one sweep, its coefficients in registers; an even stencil takes two pairs of
    offsets per sweep, so that the accumulators are read and written half as often (per particle at
    2.8e5 particles: 5.6 ns with a loop over component pairs, 3.4 in one sweep per pair, 2.6 with two
    pairs per sweep)."""
    two = y.dtype.type(2.0)
    xi, zi = y[0, i0:i0 + m], y[1, i0:i0 + m]
    K = off.shape[0]
    first = 0
    if even:
        for k in range(0, K - 1, 2):
            d, e = off[k, 0] * nx + off[k, 1], off[k + 1, 0] * nx + off[k + 1, 1]
            xj, zj, xl, zl = y[0, i0 + d:i0 + d + m], y[1, i0 + d:i0 + d + m], y[0, i0 - d:i0 - d + m], y[1, i0 - d:i0 - d + m]
            xp, zp, xq, zq = y[0, i0 + e:i0 + e + m], y[1, i0 + e:i0 + e + m], y[0, i0 - e:i0 - e + m], y[1, i0 - e:i0 - e + m]
            b00, b01, b10, b11 = blocks[k, 0, 0], blocks[k, 0, 1], blocks[k, 1, 0], blocks[k, 1, 1]
            c00, c01, c10, c11 = blocks[k + 1, 0, 0], blocks[k + 1, 0, 1], blocks[k + 1, 1, 0], blocks[k + 1, 1, 1]
            for t in range(m):
                x2, z2 = two * xi[t], two * zi[t]
                dx, dz = (xj[t] + xl[t]) - x2, (zj[t] + zl[t]) - z2
                ex, ez = (xp[t] + xq[t]) - x2, (zp[t] + zq[t]) - z2
                a0[t] += (b00 * dx + b01 * dz) + (c00 * ex + c01 * ez)
                a1[t] += (b10 * dx + b11 * dz) + (c10 * ex + c11 * ez)
        first = K - K % 2
    for k in range(first, K):  # the odd pair of an even stencil, or every offset of a whole one
        _offset_2d(y, i0, m, off[k, 0] * nx + off[k, 1], blocks[k, 0, 0], blocks[k, 0, 1], blocks[k, 1, 0], blocks[k, 1, 1],
                   even, a0, a1)


@nb.njit(inline="always")
def _offset_2d(y, i0, m, d, b00, b01, b10, b11, even, a0, a1):
    """a0, a1 (m) += one 2 x 2 block applied to the differences at flat offset d (even: +-d) of the
    lattice row of m particles from i0."""
    two = y.dtype.type(2.0)
    xi, zi = y[0, i0:i0 + m], y[1, i0:i0 + m]
    xj, zj = y[0, i0 + d:i0 + d + m], y[1, i0 + d:i0 + d + m]
    if even:
        xl, zl = y[0, i0 - d:i0 - d + m], y[1, i0 - d:i0 - d + m]
        for t in range(m):
            dx = (xj[t] + xl[t]) - two * xi[t]
            dz = (zj[t] + zl[t]) - two * zi[t]
            a0[t] += b00 * dx + b01 * dz
            a1[t] += b10 * dx + b11 * dz
    else:
        for t in range(m):
            dx = xj[t] - xi[t]
            dz = zj[t] - zi[t]
            a0[t] += b00 * dx + b01 * dz
            a1[t] += b10 * dx + b11 * dz


@nb.njit(inline="always")
def _own_operator_row_2d(y, i, lo, hi, kind_offsets, own_blocks):
    """The operator (C = 2) of own particle i from its kind's rows lo:hi, each neighbour read once."""
    yi0, yi1 = y[0, i], y[1, i]
    s0 = s1 = 0.0
    for b in range(lo, hi):
        j = i + kind_offsets[b]
        d0, d1 = y[0, j] - yi0, y[1, j] - yi1
        s0 += own_blocks[b, 0, 0] * d0 + own_blocks[b, 0, 1] * d1
        s1 += own_blocks[b, 1, 0] * d0 + own_blocks[b, 1, 1] * d1
    return s0, s1


@nb.njit(inline="always")
def _own_run_2d(y, i0, L, lo, hi, kind_offsets, own_blocks, a0, a1):
    """a0, a1 (L) += the operator (C = 2) of L own particles i0 ... of one kind (rows lo:hi) at unit stride."""
    xi, zi = y[0, i0:i0 + L], y[1, i0:i0 + L]
    for b in range(lo, hi):
        o = kind_offsets[b]
        xj, zj = y[0, i0 + o:i0 + o + L], y[1, i0 + o:i0 + o + L]
        b00, b01, b10, b11 = own_blocks[b, 0, 0], own_blocks[b, 0, 1], own_blocks[b, 1, 0], own_blocks[b, 1, 1]
        for t in range(L):
            dx = xj[t] - xi[t]
            dz = zj[t] - zi[t]
            a0[t] += b00 * dx + b01 * dz
            a1[t] += b10 * dx + b11 * dz


@kernel(parallel=True)
def stencil_blocks_2d(y, nz, nx, off, reach, blocks, even, run_start, run_len, run_kind, kind_indptr, kind_offsets,
                      own_blocks, out):
    """out_i[c] = sum_k blocks[k, c, :] . (y_{i + off_k} - y_i) on the lattice's inner particles,
    then out_i[c] = sum_b own_blocks[b, c, :] . (y_j - y_i) over the rows b of an own particle's
    kind q (kind_indptr[q]:kind_indptr[q + 1], neighbour j = i + kind_offsets[b]), the own particles
    given as runs of consecutive particles of one kind (run_start[r] ... + run_len[r] - 1, kind
    run_kind[r]), a run of RUN_FROM or more taken as a stencil along it; y (2, n) rows, out (n, C).
    even: off and blocks are the forward half of an even stencil (B_-k = B_k, the second-derivative
    operator on a symmetric neighbourhood), applied as
    sum_k B_k (y_{i + off_k} + y_{i - off_k} - 2 y_i): one block product per pair of offsets."""
    C = out.shape[1]
    m = max(nx - 2 * reach, 0)
    for iz in prange(reach, nz - reach):
        acc = np.zeros((C, m), out.dtype)
        i0 = iz * nx + reach
        if C == 2:
            _operator_row_2d(y, i0, m, nx, off, blocks, even, acc[0], acc[1])
            o, a0, a1 = out[i0:i0 + m], acc[0], acc[1]
            for t in range(m):  # both components of a particle stored together
                o[t, 0] = a0[t]
                o[t, 1] = a1[t]
            continue
        for k in range(off.shape[0]):
            for c in range(0, C, 2):  # the output components two at a time
                _offset_2d(y, i0, m, off[k, 0] * nx + off[k, 1], blocks[k, c, 0], blocks[k, c, 1], blocks[k, c + 1, 0],
                           blocks[k, c + 1, 1], even, acc[c], acc[c + 1])
        for c in range(C):
            oc, ac = out[i0:i0 + m, c], acc[c]
            for t in range(m):
                oc[t] = ac[t]
    for r in prange(run_start.shape[0]):
        i0, L, q = run_start[r], run_len[r], run_kind[r]
        lo, hi = kind_indptr[q], kind_indptr[q + 1]
        if C == 2 and L >= RUN_FROM:
            acc = np.zeros((2, L), out.dtype)
            _own_run_2d(y, i0, L, lo, hi, kind_offsets, own_blocks, acc[0], acc[1])
            o, a0, a1 = out[i0:i0 + L], acc[0], acc[1]
            for t in range(L):
                o[t, 0] = a0[t]
                o[t, 1] = a1[t]
            continue
        for i in range(i0, i0 + L):
            if C == 2:
                out[i, 0], out[i, 1] = _own_operator_row_2d(y, i, lo, hi, kind_offsets, own_blocks)
                continue
            for c in range(C):
                s = 0.0
                for b in range(lo, hi):
                    j = i + kind_offsets[b]
                    s += own_blocks[b, c, 0] * (y[0, j] - y[0, i]) + own_blocks[b, c, 1] * (y[1, j] - y[1, i])
                out[i, c] = s


@kernel(parallel=True)
def damped_displacement_rows_2d(pos, x0, w, zeta, rows):
    """rows[c, i] = (pos - x0)[i, c] - zeta w[i, c]: the hyperviscous step's operand as the stencil's
    rows (formed in the stencil's row loop instead: no faster, 1.83 against 1.80 ms at 2.8e5 particles)."""
    for i in prange(pos.shape[0]):
        rows[0, i] = (pos[i, 0] - x0[i, 0]) - zeta * w[i, 0]
        rows[1, i] = (pos[i, 1] - x0[i, 1]) - zeta * w[i, 1]


@kernel(parallel=True)
def stencil_blocks_3d(y, nz, ny, nx, off, reach, blocks, even, run_start, run_len, run_kind, kind_indptr, kind_offsets,
                      own_blocks, out):
    """The 3D form of stencil_blocks_2d: y (3, n) rows of a (z, y, x) lattice, off (K, 3) in the
    array axes' order, blocks (K, C, 3); the stencil runs along the x rows of every (z, y) line at
    least `reach` inside the box, then the own rows overwrite their particles. even: as in 2D (the
    operator, C = 3, only)."""
    C = out.shape[1]
    two = y.dtype.type(2.0)
    m = max(nx - 2 * reach, 0)
    plane = ny * nx
    for iz in prange(reach, nz - reach):
        acc = np.zeros((C, m), out.dtype)
        for iy in range(reach, ny - reach):
            acc[:] = 0.0
            i0 = iz * plane + iy * nx + reach
            xi, yi, zi = y[0, i0:i0 + m], y[1, i0:i0 + m], y[2, i0:i0 + m]
            for k in range(off.shape[0]):
                d = off[k, 0] * plane + off[k, 1] * nx + off[k, 2]
                j0, l0 = i0 + d, i0 - d
                xj, yj, zj = y[0, j0:j0 + m], y[1, j0:j0 + m], y[2, j0:j0 + m]
                if C == 3:  # the operator: the three components in one sweep, its nine coefficients in registers
                    b00, b01, b02 = blocks[k, 0, 0], blocks[k, 0, 1], blocks[k, 0, 2]
                    b10, b11, b12 = blocks[k, 1, 0], blocks[k, 1, 1], blocks[k, 1, 2]
                    b20, b21, b22 = blocks[k, 2, 0], blocks[k, 2, 1], blocks[k, 2, 2]
                    a0, a1, a2 = acc[0], acc[1], acc[2]
                    if even:  # the pair of offsets +-k in one block product
                        xl, yl, zl = y[0, l0:l0 + m], y[1, l0:l0 + m], y[2, l0:l0 + m]
                        for t in range(m):
                            dx = (xj[t] + xl[t]) - two * xi[t]
                            dy = (yj[t] + yl[t]) - two * yi[t]
                            dz = (zj[t] + zl[t]) - two * zi[t]
                            a0[t] += b00 * dx + b01 * dy + b02 * dz
                            a1[t] += b10 * dx + b11 * dy + b12 * dz
                            a2[t] += b20 * dx + b21 * dy + b22 * dz
                    else:
                        for t in range(m):
                            dx, dy, dz = xj[t] - xi[t], yj[t] - yi[t], zj[t] - zi[t]
                            a0[t] += b00 * dx + b01 * dy + b02 * dz
                            a1[t] += b10 * dx + b11 * dy + b12 * dz
                            a2[t] += b20 * dx + b21 * dy + b22 * dz
                    continue
                for c in range(C):
                    b0, b1, b2 = blocks[k, c, 0], blocks[k, c, 1], blocks[k, c, 2]
                    a = acc[c]
                    for t in range(m):
                        a[t] += b0 * (xj[t] - xi[t]) + b1 * (yj[t] - yi[t]) + b2 * (zj[t] - zi[t])
            for c in range(C):
                oc, ac = out[i0:i0 + m, c], acc[c]
                for t in range(m):
                    oc[t] = ac[t]
    for r in prange(run_start.shape[0]):
        i0, L, q = run_start[r], run_len[r], run_kind[r]
        lo, hi = kind_indptr[q], kind_indptr[q + 1]
        if C == 3 and L >= RUN_FROM:  # a run as a stencil along x, as in 2D
            acc = np.zeros((3, L), out.dtype)
            xi, yi, zi = y[0, i0:i0 + L], y[1, i0:i0 + L], y[2, i0:i0 + L]
            a0, a1, a2 = acc[0], acc[1], acc[2]
            for b in range(lo, hi):
                o = i0 + kind_offsets[b]
                xj, yj, zj = y[0, o:o + L], y[1, o:o + L], y[2, o:o + L]
                ob = own_blocks[b]
                for t in range(L):
                    dx, dy, dz = xj[t] - xi[t], yj[t] - yi[t], zj[t] - zi[t]
                    a0[t] += ob[0, 0] * dx + ob[0, 1] * dy + ob[0, 2] * dz
                    a1[t] += ob[1, 0] * dx + ob[1, 1] * dy + ob[1, 2] * dz
                    a2[t] += ob[2, 0] * dx + ob[2, 1] * dy + ob[2, 2] * dz
            for t in range(L):
                out[i0 + t, 0], out[i0 + t, 1], out[i0 + t, 2] = a0[t], a1[t], a2[t]
            continue
        for i in range(i0, i0 + L):
            yi0, yi1, yi2 = y[0, i], y[1, i], y[2, i]
            if C == 3:  # each neighbour read once for the three components
                s0 = s1 = s2 = 0.0
                for b in range(lo, hi):
                    j = i + kind_offsets[b]
                    d0, d1, d2 = y[0, j] - yi0, y[1, j] - yi1, y[2, j] - yi2
                    ob = own_blocks[b]
                    s0 += ob[0, 0] * d0 + ob[0, 1] * d1 + ob[0, 2] * d2
                    s1 += ob[1, 0] * d0 + ob[1, 1] * d1 + ob[1, 2] * d2
                    s2 += ob[2, 0] * d0 + ob[2, 1] * d1 + ob[2, 2] * d2
                out[i, 0], out[i, 1], out[i, 2] = s0, s1, s2
                continue
            for c in range(C):
                s = 0.0
                for b in range(lo, hi):
                    j = i + kind_offsets[b]
                    s += (own_blocks[b, c, 0] * (y[0, j] - yi0) + own_blocks[b, c, 1] * (y[1, j] - yi1)
                          + own_blocks[b, c, 2] * (y[2, j] - yi2))
                out[i, c] = s


@kernel(parallel=True)
def field_rows_3d(field, rows):
    """rows[c, i] = field[i, c] for a (n, 3) field: the 3D stencil's operand."""
    for i in prange(field.shape[0]):
        rows[0, i], rows[1, i], rows[2, i] = field[i, 0], field[i, 1], field[i, 2]


@kernel(parallel=True)
def damped_displacement_rows_3d(pos, x0, w, zeta, rows):
    """The 3D form of damped_displacement_rows_2d."""
    for i in prange(pos.shape[0]):
        for c in range(3):
            rows[c, i] = (pos[i, c] - x0[i, c]) - zeta * w[i, c]


@kernel(parallel=True)
def strain_energy_sum(g, lam, mu, weight):
    """sum_i weight_i (lam tr(eps_i)^2 / 2 + mu eps_i : eps_i), eps_i = (G_i + G_i^T) / 2, G_i the d x d
    gradient row-major in g[i] (n, d * d) (in numpy: 380 us at 7.8e3 particles, two lsmps steps)."""
    d = int(np.sqrt(g.shape[1]) + 0.5)
    total = 0.0
    for i in prange(g.shape[0]):
        tr = ee = 0.0
        for c in range(d):
            tr += g[i, c * d + c]
            for e in range(d):
                s = 0.5 * (g[i, c * d + e] + g[i, e * d + c])
                ee += s * s
        total += weight[i] * (0.5 * lam * tr * tr + mu * ee)
    return total
