"""Reference-configuration set-up of the remedy schemes (see `mps._schemes` for their equations)."""
from __future__ import annotations

import numpy as np

SCHEMES = ("paper", "corrected", "tlsph")


def _inv2(M):
    """Inverses of (n, 2, 2) matrices, flattened row-major to (n, 4)."""
    return np.linalg.inv(M).reshape(len(M), 4)


def correction_matrices(bonds, n_particles: int) -> np.ndarray:
    """L_i = (sum_j w r0 r0^T / |r0|^2)^-1 per particle (n, 4): the renormalisation that makes the
    bond sums of the pressure and its gradient exact for linear fields at every particle."""
    i = np.repeat(np.arange(n_particles), np.diff(bonds.indptr))
    outer = bonds.w[:, None, None] * bonds.r0[:, :, None] * bonds.r0[:, None, :] / bonds.dist[:, None, None] ** 2
    M = np.zeros((n_particles, 2, 2))
    np.add.at(M, i, outer)
    return _inv2(M)


def wendland_c2(r, H):
    """2D Wendland C2 kernel with support radius H and its derivative: W = 7/(pi H^2) (1-q)^4 (1+4q)."""
    q = np.clip(np.asarray(r, float) / H, 0.0, 1.0)
    c = 7.0 / (np.pi * H * H)
    return c * (1 - q) ** 4 * (1 + 4 * q), c * (-20.0 * q * (1 - q) ** 3) / H


def tlsph_setup(bonds, n_particles: int, l0: float, re: float):
    """Kernel values per bond, g_ij = V W'(|r0|) r0/|r0|, M_i^-T (n, 4) and gt_ij = M_i^-T g_ij."""
    V = l0 * l0
    W, dW = wendland_c2(bonds.dist, re * l0)
    g = V * dW[:, None] * bonds.r0 / bonds.dist[:, None]
    i = np.repeat(np.arange(n_particles), np.diff(bonds.indptr))
    M = np.zeros((n_particles, 2, 2))
    np.add.at(M, i, bonds.r0[:, :, None] * g[:, None, :])
    MinvT = np.transpose(np.linalg.inv(M), (0, 2, 1))
    gt = np.einsum("bij,bj->bi", MinvT[i], g)
    return W, np.ascontiguousarray(g), MinvT.reshape(n_particles, 4).copy(), np.ascontiguousarray(gt)
