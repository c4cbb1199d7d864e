"""Particles on the reference lattice and their fixed bonds (built once, with scipy's cKDTree)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree


def weight(r: ArrayLike, re: float) -> np.ndarray:
    """w(r) = re/r - 1 for r < re, else 0 (eq. 12)."""
    r = np.asarray(r, float)
    return np.where(r < re, re / np.maximum(r, 1e-300) - 1.0, 0.0)


@dataclass
class Bonds:
    """CSR neighbour list: particle i's neighbours are indices[indptr[i]:indptr[i+1]].

    r0 : (n_bonds, d) reference vectors r0_ij = r0_j - r0_i [m]; dist : |r0_ij| [m]; w : w(|r0_ij|)
    """

    indptr: np.ndarray
    indices: np.ndarray
    r0: np.ndarray
    dist: np.ndarray
    w: np.ndarray

    @property
    def n_bonds(self) -> int:
        return int(self.indices.size)

    def nbytes(self) -> int:
        return sum(a.nbytes for a in (self.indptr, self.indices, self.r0, self.dist, self.w))


def lattice(n: dict[str, int], l0: float, axes: tuple[str, ...]) -> np.ndarray:
    """Reference positions (n_particles, d) in the order of the array axes, last axis fastest,
    with columns ordered (x, z) in 2D and (x, y, z) in 3D."""
    grids = np.meshgrid(*(np.arange(n[a]) * l0 for a in axes), indexing="ij")
    by_axis = dict(zip(axes, (g.ravel() for g in grids)))
    order = ("x", "z") if len(axes) == 2 else ("x", "y", "z")
    return np.stack([by_axis[a] for a in order], axis=1)


def build_bonds(x0: np.ndarray, re_abs: float) -> Bonds:
    """All pairs closer than re (both directions, sorted by i then j)."""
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


def interior_n0(dim: int, re: float) -> float:
    """n0 of a particle with a full neighbourhood on the square/cubic lattice (eq. 11), re in l0."""
    m = int(np.ceil(re))
    rng = np.arange(-m, m + 1)
    offs = np.stack(np.meshgrid(*([rng] * dim), indexing="ij"), -1).reshape(-1, dim)
    r = np.linalg.norm(offs, axis=1)
    r = r[(r > 0) & (r < re)]
    return float(np.sum(re / r - 1.0))
