"""Cracks in the particle body: a second particle per duplicated crack node (the - face) and no bond
across an open crack; the discrete definition is mpsfdm.shared.cracks' (the FDM's too).

Every scheme builds its number densities, corrections and kernels from the bond list, so cutting
the bonds makes each scheme treat the crack faces as it treats the outer surfaces."""
from __future__ import annotations

import numpy as np

from mpsfdm.shared.cracks import CrackNodes

from .bonds import Bonds


def face_copies(x0: np.ndarray, cracks: list[CrackNodes], l0: float) -> np.ndarray:
    """Indices of the lattice particles on duplicated crack nodes: they keep the + face, their
    copies appended after the lattice take the - face."""
    col = {"x": 0, "z": 1}
    idx = []
    for c in cracks:
        on_line = np.isclose(x0[:, col[c.normal]], c.line * l0, atol=1e-9 * l0)
        t = np.rint(x0[:, col[c.tangent]] / l0)
        idx.append(np.flatnonzero(on_line & (t >= c.first) & (t <= c.last)))
    return (np.concatenate(idx) if idx else np.zeros(0)).astype(np.int64)


def crossing(xi: np.ndarray, xj: np.ndarray, si: np.ndarray, sj: np.ndarray, c: CrackNodes, l0: float) -> np.ndarray:
    """Whether the bonds from xi to xj (rows, reference positions [m]) pass through crack c's open
    faces; s = +1 / -1 for the two faces of a duplicated node, 0 elsewhere, so that a face particle
    counts as lying just on its side of the line."""
    col = {"x": 0, "z": 1}
    # offsets from the line in spacings: whole numbers in the node layout, halves in the cell layout
    ni = np.round(xi[:, col[c.normal]] / l0 - c.line, 9)
    nj = np.round(xj[:, col[c.normal]] / l0 - c.line, 9)
    ti, tj = xi[:, col[c.tangent]] / l0, xj[:, col[c.tangent]] / l0
    sign_i = np.where(ni != 0, np.sign(ni), si)
    sign_j = np.where(nj != 0, np.sign(nj), sj)
    across = sign_i * sign_j < 0
    with np.errstate(invalid="ignore", divide="ignore"):
        t_cross = np.where(ni != nj, ti + (tj - ti) * ni / (ni - nj), ti)
    return across & c.is_open(t_cross)


def cracked_bonds(bonds: Bonds, x0: np.ndarray, copies: np.ndarray, cracks: list[CrackNodes], l0: float,
                  re: float) -> tuple[np.ndarray, Bonds]:
    """(positions with the - face copies appended, the bonds of that set with every bond through an
    open crack removed), sorted by i then j like `lattice_bonds`. A copy is offered the bonds of its
    original and of the originals' copies; the crossing test keeps those on its own side."""
    n = len(x0)
    copy_of = np.full(n, -1, np.int64)
    copy_of[copies] = n + np.arange(len(copies))
    side = np.zeros(n + len(copies))
    side[copies], side[n:] = 1.0, -1.0
    i = np.repeat(np.arange(n), np.diff(bonds.indptr))
    j = bonds.indices
    pairs = [np.stack([i, j], 1)]
    for a, b in ((copy_of[i], j), (i, copy_of[j]), (copy_of[i], copy_of[j])):
        keep = (a >= 0) & (b >= 0)
        pairs.append(np.stack([a[keep], b[keep]], 1))
    ij = np.concatenate(pairs)
    x = np.concatenate([x0, x0[copies]])
    cut = np.zeros(len(ij), bool)
    for c in cracks:
        cut |= crossing(x[ij[:, 0]], x[ij[:, 1]], side[ij[:, 0]], side[ij[:, 1]], c, l0)
    ij = ij[~cut]
    ij = ij[np.lexsort((ij[:, 1], ij[:, 0]))]
    r0 = x[ij[:, 1]] - x[ij[:, 0]]
    dist = np.sqrt(np.sum(r0 * r0, axis=1))
    w = re * l0 / dist - 1.0
    counts = np.bincount(ij[:, 0], minlength=len(x))
    indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    return x, Bonds(indptr, np.ascontiguousarray(ij[:, 1]), r0, dist, w)


def changed_rows(full: Bonds, cracked: Bonds, n_lattice: int) -> np.ndarray:
    """The particles whose bond row in `cracked` differs from their row in the full lattice's
    `full` (a bond cut, or one to a face copy added), and every face copy (index >= n_lattice):
    the rows a lattice pass cannot apply, exactly."""
    length_full = np.diff(full.indptr)
    length_cut = np.diff(cracked.indptr)
    changed = length_full != length_cut[:n_lattice]
    i = np.repeat(np.arange(n_lattice), length_full)
    same_length = ~changed[i]
    b = np.flatnonzero(same_length)
    at = cracked.indptr[i[b]] + (b - full.indptr[i[b]])
    changed[np.unique(i[b[cracked.indices[at] != full.indices[b]]])] = True
    return np.concatenate([np.flatnonzero(changed), np.arange(n_lattice, len(length_cut))]).astype(np.int64)


def face_mean(values: np.ndarray, n_lattice: int, copies: np.ndarray) -> np.ndarray:
    """Per-particle values on the lattice nodes: the lattice particles', with the mean of the two
    faces on duplicated crack nodes (their - face copies follow the lattice)."""
    out = np.array(values[:n_lattice], dtype=float)
    if len(copies):
        out[copies] = 0.5 * (out[copies] + values[n_lattice:])
    return out
