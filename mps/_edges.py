"""Kernels of the MPS's symmetry and absorbing edges (mps.edges): mirror rows and the sponge's damping.

ghost[k] is set to the image of partner[k] across a plane normal to column `normal`; plane[k] = 1
marks the plane's own row (ghost == partner), which is projected onto its symmetric part instead.
Under the mirror a displacement or velocity flips its normal component; a rotation, an axial
vector, keeps its normal component and flips the others (2D: theta, about y, always flips).
"""
from __future__ import annotations

import math

from mpsfdm.shared.jit import kernel


@kernel()
def mirror_translations(pos, vel, x0, ghost, partner, plane, normal):
    for k in range(ghost.shape[0]):
        g, q = ghost[k], partner[k]
        for c in range(pos.shape[1]):
            s = -1.0 if c == normal else 1.0
            u, v = pos[q, c] - x0[q, c], vel[q, c]
            if plane[k]:
                pos[g, c] = x0[g, c] + 0.5 * (u + s * u)
                vel[g, c] = 0.5 * (v + s * v)
            else:
                pos[g, c] = x0[g, c] + s * u
                vel[g, c] = s * v


@kernel()
def mirror_rotations_2d(theta, omega, ghost, partner, plane):
    for k in range(ghost.shape[0]):
        g, q = ghost[k], partner[k]
        theta[g] = 0.0 if plane[k] else -theta[q]
        omega[g] = 0.0 if plane[k] else -omega[q]


@kernel()
def mirror_rotations_3d(quat, omega, ghost, partner, plane, normal):
    for k in range(ghost.shape[0]):
        g, q = ghost[k], partner[k]
        for c in range(3):
            a = 1.0 if c == normal else -1.0
            if plane[k]:
                quat[g, c] = 0.5 * (quat[q, c] + a * quat[q, c])
                omega[g, c] = 0.5 * (omega[q, c] + a * omega[q, c])
            else:
                quat[g, c] = a * quat[q, c]
                omega[g, c] = a * omega[q, c]
        quat[g, 3] = quat[q, 3]
        if plane[k]:
            norm = math.sqrt(quat[g, 0] ** 2 + quat[g, 1] ** 2 + quat[g, 2] ** 2 + quat[g, 3] ** 2)
            for c in range(4):
                quat[g, c] /= norm


@kernel()
def damp(vel, omega, index, decay):
    """v <- decay v on the layer particles (and their rotation rates, omega (n,) or (n, 3))."""
    for k in range(index.shape[0]):
        i = index[k]
        for c in range(vel.shape[1]):
            vel[i, c] *= decay[k]
        if omega.ndim == 1:
            omega[i] *= decay[k]
        else:
            for c in range(omega.shape[1]):
                omega[i, c] *= decay[k]
