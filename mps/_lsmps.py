"""The LSMPS operator (mps.lsmps) on the particle lattice: a constant stencil inside, own rows at the edges.

On the reference lattice every particle whose neighbourhood is complete and that has no face fits
the same least-squares system, so its operator block per neighbour offset k is one matrix B_k for
all of them: out_i = sum_k B_k (y_{i + off_k} - y_i). The particles within reach of the lattice's
box (faces, corners, symmetry and absorbing rows, ghost rows) and those whose bonds a crack cut keep
rows of their own in CSR form (mps.bonds.own_rows). Each kernel first applies the stencil to every
particle at least `reach` rows and columns inside the box (unit-stride row slices, as the paper
scheme's passes in mps._stencil), then overwrites the own-row particles from their rows. Blocks
are (K, C, 2): C output components per 2-component input (C = 2 for the operator, 4 for the
displacement gradient); accumulators have the output's dtype.
"""
from __future__ import annotations

import numpy as np
from numba import prange

from mpsfdm.shared.jit import kernel


@kernel(parallel=True)
def stencil_blocks_2d(y, nz, nx, off, reach, blocks, own, own_indptr, own_indices, own_blocks, out):
    """out_i[c] = sum_k blocks[k, c, :] . (y_{i + off_k} - y_i) on the lattice's inner particles,
    then out_i[c] = sum_b own_blocks[b, c, :] . (y_j - y_i) over own particle own[p]'s bonds b
    (own_indptr[p]:own_indptr[p + 1], neighbour own_indices[b])."""
    C = out.shape[1]
    m = nx - 2 * reach
    for iz in prange(reach, nz - reach):
        acc = np.zeros((C, max(m, 0)), out.dtype)
        i0 = iz * nx + reach
        for k in range(off.shape[0]):
            j0 = i0 + off[k, 0] * nx + off[k, 1]
            for c in range(C):
                b0, b1 = blocks[k, c, 0], blocks[k, c, 1]
                a = acc[c]
                for t in range(m):
                    a[t] += b0 * (y[j0 + t, 0] - y[i0 + t, 0]) + b1 * (y[j0 + t, 1] - y[i0 + t, 1])
        for c in range(C):
            for t in range(m):
                out[i0 + t, c] = acc[c, t]
    for p in prange(own.shape[0]):
        i = own[p]
        for c in range(C):
            s = 0.0
            for b in range(own_indptr[p], own_indptr[p + 1]):
                j = own_indices[b]
                s += own_blocks[b, c, 0] * (y[j, 0] - y[i, 0]) + own_blocks[b, c, 1] * (y[j, 1] - y[i, 1])
            out[i, c] = s
