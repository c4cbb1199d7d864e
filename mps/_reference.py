"""All-pairs numpy twins of `mps._kernels` (no neighbour list: every pair closer than re counts).

Same signatures as the kernels, except that the bond arrays are replaced by the reference
positions x0 and the radius re, from which each twin forms its own dense pair matrices.

`use_bond_lists` swaps an lsmps run's lattice operator (mps.lsmps_scheme) for the bond-list
operator over every particle's whole bond list, the reference its stencil is tested against.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from mpsfdm.shared.lattice import AXES

from . import _schemes
from .bonds import Bonds, weight
from .build import absorbing_rows
from .layout import place_particles
from .lsmps import assemble, lsmps_weight


def _pairs(x0, re):
    r0 = x0[None, :, :] - x0[:, None, :]          # r0[i, j] = x0_j - x0_i
    d = np.linalg.norm(r0, axis=-1)
    inside = (d > 0) & (d < re * (1 - 1e-12))
    w = np.where(inside, re / np.where(inside, d, 1.0) - 1.0, 0.0)
    return r0, np.where(inside, d, 1.0), w


def _rot2(th):
    c, s = np.cos(th), np.sin(th)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def relative_2d(pos, theta, x0, re):
    r0, d, w = _pairs(x0, re)
    r = pos[None, :, :] - pos[:, None, :]
    R = _rot2(0.5 * (theta[:, None] + theta[None, :]))
    u = r - np.einsum("ijab,ijb->ija", R, r0)
    return u, r, d, w


def pressure_2d(pos, theta, x0, re, coef_p):
    u, r, d, w = relative_2d(pos, theta, x0, re)
    rl = np.linalg.norm(r, axis=-1) + np.eye(len(pos))
    eps = np.sum(u * r, -1) / (rl * d)
    return coef_p * np.sum(eps * w, axis=1)


def _translational(u, r, d, w, p, coef_a, two_mu, literal_pj):
    """Eq. 13 summed over all pairs (2D and 3D), and w/|r0|^2 for the torque sums."""
    rl = np.linalg.norm(r, axis=-1) + np.eye(len(p))
    pij = np.broadcast_to(p[None, :], w.shape) if literal_pj else 0.5 * (p[:, None] + p[None, :])
    wr2 = w / d ** 2
    acc = coef_a[:, None] * (np.sum(two_mu * u * wr2[..., None], 1) - np.sum((pij * w / (d * rl))[..., None] * r, 1))
    return acc, wr2


def force_2d(pos, theta, p, x0, re, coef_a, coef_r, two_mu, literal_pj):
    u, r, d, w = relative_2d(pos, theta, x0, re)
    acc, wr2 = _translational(u, r, d, w, p, coef_a, two_mu, literal_pj)
    cross = u[..., 0] * r[..., 1] - u[..., 1] * r[..., 0]
    alpha = -coef_r * np.sum(cross * wr2, 1)
    return acc, alpha


def rotation_matrices(quat):
    qx, qy, qz, s = quat.T
    return np.stack([1 - 2 * qy ** 2 - 2 * qz ** 2, 2 * qx * qy - 2 * s * qz, 2 * qx * qz + 2 * s * qy,
                     2 * qx * qy + 2 * s * qz, 1 - 2 * qx ** 2 - 2 * qz ** 2, 2 * qy * qz - 2 * s * qx,
                     2 * qx * qz - 2 * s * qy, 2 * qy * qz + 2 * s * qx, 1 - 2 * qx ** 2 - 2 * qy ** 2], 1)


def relative_3d(pos, quat, x0, re):
    r0, d, w = _pairs(x0, re)
    R = rotation_matrices(quat).reshape(-1, 3, 3)
    r = pos[None, :, :] - pos[:, None, :]
    Ri = np.einsum("iab,ijb->ija", R, r0)
    Rj = np.einsum("jab,ijb->ija", R, r0)
    return r - 0.5 * (Ri + Rj), r, d, w


def pressure_3d(pos, quat, x0, re, coef_p):
    u, r, d, w = relative_3d(pos, quat, x0, re)
    rl = np.linalg.norm(r, axis=-1) + np.eye(len(pos))
    return coef_p * np.sum(np.sum(u * r, -1) / (rl * d) * w, 1)


def force_3d(pos, quat, p, x0, re, coef_a, coef_r, two_mu, literal_pj):
    u, r, d, w = relative_3d(pos, quat, x0, re)
    acc, wr2 = _translational(u, r, d, w, p, coef_a, two_mu, literal_pj)
    alpha = -coef_r[:, None] * np.sum(np.cross(u, r) * wr2[..., None], 1)
    return acc, alpha


def quaternion_step(quat, omega, dt):
    """q <- q' q (eq. 21), q' the rotation by |omega| dt about omega (eq. 20), renormalised."""
    wn = np.linalg.norm(omega, axis=1)
    half = 0.5 * wn * dt
    sh = np.where(wn > 0, np.sin(half) / np.where(wn > 0, wn, 1.0), 0.0)
    p = np.concatenate([omega * sh[:, None], np.cos(half)[:, None]], 1)
    pv, ps = p[:, :3], p[:, 3:]
    qv, qs = quat[:, :3], quat[:, 3:]
    out = np.concatenate([ps * qv + qs * pv + np.cross(pv, qv), ps * qs - np.sum(pv * qv, 1, keepdims=True)], 1)
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def bond_energy_2d(pos, theta, x0, re, coef_a):
    u, _, d, w = relative_2d(pos, theta, x0, re)
    return float(np.sum(coef_a[:, None] * w * np.sum(u ** 2, -1) / d ** 2))


def bond_energy_3d(pos, quat, x0, re, coef_a):
    u, _, d, w = relative_3d(pos, quat, x0, re)
    return float(np.sum(coef_a[:, None] * w * np.sum(u ** 2, -1) / d ** 2))


def build_bonds(x0: np.ndarray, re_abs: float) -> Bonds:
    """All pairs closer than re (both directions, sorted by i then j) by a cKDTree search: the
    reference for `bonds.lattice_bonds`."""
    tree = cKDTree(x0)
    pairs = tree.query_pairs(re_abs * (1 - 1e-12), output_type="ndarray")
    i = np.concatenate([pairs[:, 0], pairs[:, 1]])
    j = np.concatenate([pairs[:, 1], pairs[:, 0]])
    order = np.lexsort((j, i))
    i, j = i[order], j[order]
    indptr = np.zeros(len(x0) + 1, dtype=np.int64)
    np.add.at(indptr, i + 1, 1)
    indptr = np.cumsum(indptr)
    r0 = x0[j] - x0[i]
    dist = np.linalg.norm(r0, axis=1)
    return Bonds(indptr, j.astype(np.int64), np.ascontiguousarray(r0), dist, weight(dist, re_abs))


class BondListOperator:
    """The lsmps operator of one stage over every particle's bond list (B, D per bond, S per
    particle), with the interface of mps.lsmps_scheme.LatticeOperator."""

    def __init__(self, bonds: Bonds, run, faces: list, re: float):
        op = assemble(bonds.indptr, bonds.indices, bonds.r0, lsmps_weight(bonds.dist, re, run.l0), run.l0, run.lam,
                      run.mu, run.rho, faces)
        self.bonds, self.B, self.D, self.S = bonds, op["B"].astype(run.pos.dtype), op["D"], op["S"]
        self.i_of = np.repeat(np.arange(len(bonds.indptr) - 1), np.diff(bonds.indptr))  # each bond's particle

    def apply(self, y: np.ndarray, out: np.ndarray) -> None:
        if len(y) == 2:
            _schemes.lsmps_operator_2d(np.ascontiguousarray(y.T), self.bonds.indptr, self.bonds.indices, self.B, out)
        else:
            out[:] = self._sum(self.B, y.T)

    def gradient(self, u: np.ndarray) -> np.ndarray:
        u = np.ascontiguousarray(u.T)
        if u.shape[1] == 3:
            return self._sum(self.D, u)
        g = np.zeros((len(u), 2, 2))
        _schemes.lsmps_gradient_2d(u, np.zeros_like(u), self.bonds.indptr, self.bonds.indices, self.D, g)
        return g

    def _sum(self, blocks: np.ndarray, u: np.ndarray) -> np.ndarray:
        """sum_j blocks_ij (u_j - u_i) per particle, in numpy (the 3D reference)."""
        out = np.zeros((len(u),) + blocks.shape[1:-1])
        np.add.at(out, self.i_of, np.einsum("b...e,be->b...", blocks, u[self.bonds.indices] - u[self.i_of]))
        return out

    def traction_response(self, i: int) -> np.ndarray:
        return self.S[i]


def use_bond_lists(run) -> None:
    """Swap the lsmps scheme of an mps.MPSRun for the bond-list operators over the scene's whole
    bond lists (every stage of its edges), in place, before its first step."""
    scene, config = run.scene, run.config
    bonds = place_particles(scene, config.layout, config.re, run.body_n, run.l0, AXES[run.dim],
                            absorbing_rows(scene, config))[2]
    p = run.particles
    stages = [(-np.inf, p.faces)] + list(p.released_faces or [])
    run.scheme.stages = [(t, BondListOperator(bonds, p, faces, config.re)) for t, faces in stages]
    run.scheme.op = run.scheme.stages[0][1]
