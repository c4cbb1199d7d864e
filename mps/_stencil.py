"""The paper scheme's 2D passes on a regular particle lattice, as stencils: particle i = iz nx + ix
and its neighbours are fixed index offsets (dz, dx), so the bond arrays of the CSR kernels
(mps._kernels: indices, r0, dist, w, 40 bytes per bond and pass) reduce to one entry per offset,
and a thread's rows stay in cache. Same equations and the same summation order as
pressure_2d / force_2d (offsets in ascending flat index, as mps.bonds.lattice_bonds sorts the
bonds), so the results agree to rounding (r0 = offset l0 here, x0_j - x0_i there).

Per offset k: off[k] = (dz, dx), r0o[k] = (dx, dz) l0, w_d[k] = w / |r0|, w_d2[k] = w / |r0|^2.
"""
from __future__ import annotations

import math

from numba import prange

from mpsfdm.shared.jit import kernel

from ._kernels import _relative_2d


@kernel(parallel=True)
def lattice_pressure_2d(pos, half, nz, nx, off, r0o, w_d, coef_p, p):
    """p_i = -lam d/n0 sum_j eps^n_ij w_ij (eq. 10) over the lattice neighbours inside the body."""
    K = off.shape[0]
    for iz in prange(nz):
        for ix in range(nx):
            i = iz * nx + ix
            acc = 0.0
            for k in range(K):
                jz, jx = iz + off[k, 0], ix + off[k, 1]
                if 0 <= jz < nz and 0 <= jx < nx:
                    ux, uz, rx, rz, _, _ = _relative_2d(pos, half, i, jz * nx + jx, r0o, k)
                    acc += (ux * rx + uz * rz) / math.sqrt(rx * rx + rz * rz) * w_d[k]
            p[i] = coef_p[i] * acc


@kernel(parallel=True)
def lattice_force_2d(pos, half, p, nz, nx, off, r0o, w_d, w_d2, coef_a, coef_r, two_mu, literal_pj, acc, alpha):
    """Acceleration (eq. 13) and angular acceleration (eqs. 15-17) as in mps._kernels.force_2d."""
    K = off.shape[0]
    for iz in prange(nz):
        for ix in range(nx):
            i = iz * nx + ix
            ax = 0.0
            az = 0.0
            tq = 0.0
            for k in range(K):
                jz, jx = iz + off[k, 0], ix + off[k, 1]
                if 0 <= jz < nz and 0 <= jx < nx:
                    j = jz * nx + jx
                    ux, uz, rx, rz, _, _ = _relative_2d(pos, half, i, j, r0o, k)
                    pij = p[j] if literal_pj else 0.5 * (p[i] + p[j])
                    pf = pij * w_d[k] / math.sqrt(rx * rx + rz * rz)
                    ax += two_mu * ux * w_d2[k] - pf * rx
                    az += two_mu * uz * w_d2[k] - pf * rz
                    tq += (ux * rz - uz * rx) * w_d2[k]
            acc[i, 0] = coef_a[i] * ax
            acc[i, 1] = coef_a[i] * az
            alpha[i] = -coef_r[i] * tq
