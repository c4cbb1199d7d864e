"""Particles on the reference lattice and their fixed bonds (built once, from the lattice's index offsets)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing
from numpy.typing import ArrayLike

from . import _kernels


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


def lattice_bonds(n: dict[str, int], l0: float, axes: tuple[str, ...], re: float) -> Bonds:
    """All pairs of the lattice `lattice(n, l0, axes)` closer than re l0 (both directions, sorted by i
    then j). On the regular lattice a particle's neighbours are fixed index offsets, so the list is
    the offsets with |offset| < re kept where both ends lie inside, filled by a numba pass: no
    search. Offsets are taken in ascending flat index, which sorts each particle's bonds by j; r0
    and |r0| are computed from the positions as a search would (tests/mps/test_mps.py checks equality
    with scipy's cKDTree, mps._reference.build_bonds)."""
    shape = tuple(n[a] for a in axes)
    shape3 = np.array((1,) * (3 - len(shape)) + shape, dtype=np.int64)
    offsets = lattice_offsets(shape, re)
    offsets = np.ascontiguousarray(np.hstack([np.zeros((len(offsets), 3 - len(axes)), np.int64), offsets]))
    N = int(np.prod(shape3))
    counts = np.zeros(N, np.int64)
    _kernels.count_lattice_bonds(shape3, offsets, counts)
    indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    nb_ = int(indptr[-1])
    indices, r0 = np.empty(nb_, np.int64), np.empty((nb_, len(axes)))
    dist, w = np.empty(nb_), np.empty(nb_)
    _kernels.fill_lattice_bonds(shape3, offsets, float(l0), float(re * l0), len(axes), indptr, indices, r0, dist, w)
    return Bonds(indptr, indices, r0, dist, w)


def lattice_offsets(shape: tuple[int, ...], re: float) -> np.ndarray:
    """The index offsets (K, d) of a lattice particle's neighbours closer than re l0, in the array
    axes' order, sorted by ascending flat index on a lattice of this shape."""
    d = len(shape)
    m = int(np.ceil(re))
    grid = np.stack(np.meshgrid(*([np.arange(-m, m + 1)] * d), indexing="ij"), -1).reshape(-1, d)
    r2 = (grid ** 2).sum(1)
    offsets = grid[(r2 > 0) & (np.sqrt(r2) < re * (1 - 1e-12))].astype(np.int64)
    strides = np.cumprod((1,) + shape[:0:-1])[::-1]
    return np.ascontiguousarray(offsets[np.argsort(offsets @ strides, kind="stable")])


def inner_particles(shape: tuple[int, ...], reach: int) -> np.ndarray:
    """Which particles of a lattice of this shape lie at least `reach` rows inside its box on every
    axis (their neighbourhood is complete), as a boolean array of that shape."""
    inner = np.zeros(shape, bool)
    inner[tuple(slice(reach, max(size - reach, reach)) for size in shape)] = True
    return inner


def frame_bonds(n: dict[str, int], l0: float, axes: tuple[str, ...], re: float) -> Bonds:
    """The rows of `lattice_bonds(n, l0, axes, re)` of the particles within reach of the lattice's
    box (an offset leaves it), every other row empty: the rows a lattice stencil cannot apply, built
    without the whole list (mps._lsmps). r0, |r0| and w as lattice_bonds forms them."""
    shape = tuple(n[a] for a in axes)
    off = lattice_offsets(shape, re)
    frame = ~inner_particles(shape, int(np.abs(off).max()))
    rows = np.flatnonzero(frame)
    i_idx = np.stack(np.unravel_index(rows, shape), 1)                 # (F, d)
    j_idx = i_idx[:, None, :] + off[None, :, :]                        # (F, K, d)
    inside = np.all((j_idx >= 0) & (j_idx < np.array(shape)), axis=2)
    counts = np.zeros(frame.size, np.int64)
    counts[rows] = inside.sum(1)
    indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    j_in = j_idx[inside]
    i_in = np.repeat(i_idx, inside.sum(1), axis=0)
    indices = np.ravel_multi_index(tuple(j_in.T), shape).astype(np.int64)
    r0 = (j_in * l0 - i_in * l0)[:, ::-1].astype(float)                # position columns: the axes reversed
    dist = np.sqrt((r0 ** 2).sum(1))
    return Bonds(indptr, indices, np.ascontiguousarray(r0), dist, re * l0 / np.maximum(dist, 1e-300) - 1.0)


def own_rows(bonds: Bonds, n: dict[str, int], axes: tuple[str, ...], re: float) -> Bonds:
    """`bonds` with the rows a lattice stencil applies emptied: a lattice particle keeps its row
    when it lies within reach of the box, when its row is not the full set of offsets in their
    order (a crack cut or redirected a bond), and every particle beyond the lattice (a crack face's
    copy) keeps its row."""
    shape = tuple(n[a] for a in axes)
    off = lattice_offsets(shape, re)
    strides = np.cumprod((1,) + shape[:0:-1])[::-1]
    N, K, reach = int(np.prod(shape)), len(off), int(np.abs(off).max())
    counts = np.diff(bonds.indptr)
    keep = np.ones(len(counts), bool)
    candidates = np.flatnonzero(inner_particles(shape, reach).ravel() & (counts[:N] == K))
    rows = bonds.indices[bonds.indptr[candidates][:, None] + np.arange(K)]
    standard = np.all(rows == candidates[:, None] + (off @ strides)[None, :], axis=1)
    keep[candidates[standard]] = False
    kept = np.where(keep, counts, 0)
    take = np.repeat(keep, counts)
    return Bonds(np.concatenate([[0], np.cumsum(kept)]).astype(np.int64), bonds.indices[take], bonds.r0[take],
                 bonds.dist[take], bonds.w[take])


def interior_n0(dim: int, re: float) -> float:
    """n0 of a particle with a full neighbourhood on the square/cubic lattice (eq. 11), re in l0."""
    m = int(np.ceil(re))
    rng = np.arange(-m, m + 1)
    offs = np.stack(np.meshgrid(*([rng] * dim), indexing="ij"), -1).reshape(-1, dim)
    r = np.linalg.norm(offs, axis=1)
    r = r[(r > 0) & (r < re)]
    return float(np.sum(re / r - 1.0))


@dataclass
class Stencil:
    """The lattice's bonds as index offsets, for the stencil kernels (mps._stencil): counts along
    the array axes (z, x) or (z, y, x) (ny = 1 in 2D), offsets in the array axes' order in ascending
    flat index, r0 = offset l0 in the position columns (x, z) or (x, y, z), w/|r0|, w/|r0|^2 and
    w/(2|r0|) (the averaged pressure's weight), and column_mask[dx - lo_dx, t] (one (y, x) plane, t =
    iy nx + ix): 1 where ix + dx stays in the row (the 3D passes loop over whole planes)."""

    nz: int
    ny: int
    nx: int
    off: np.ndarray
    r0: np.ndarray
    w_d: np.ndarray
    w_d2: np.ndarray
    w_dh: np.ndarray
    column_mask: np.ndarray
    lo_dx: int


def lattice_stencil(n: dict[str, int], l0: float, re: float, dtype: np.typing.DTypeLike) -> Stencil:
    """The lattice `lattice(n, l0, axes)`'s bonds as offsets (the order lattice_bonds uses); 2D when
    n has no "y"."""
    axes = ("z", "y", "x") if "y" in n else ("z", "x")
    m = int(np.ceil(re))
    off = lattice_offsets(tuple(n[a] for a in axes), re)
    r = np.sqrt((off ** 2).sum(1)) * l0
    w = re * l0 / r - 1.0
    columns = off[:, ::-1] if len(axes) == 2 else off[:, [2, 1, 0]]  # (x, z) or (x, y, z)
    cast = lambda a: np.ascontiguousarray(a, dtype=dtype)
    ix = np.tile(np.arange(n["x"]), n.get("y", 1))
    mask = np.stack([(ix + dx >= 0) & (ix + dx < n["x"]) for dx in range(-m, m + 1)])
    return Stencil(n["z"], n.get("y", 1), n["x"], np.ascontiguousarray(off, dtype=np.int64), cast(columns * l0),
                   cast(w / r), cast(w / r ** 2), cast(0.5 * (w / r)), cast(mask), -m)
