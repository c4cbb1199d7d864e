"""The MPS receivers' sampler: a sparse map from the few particles the receivers read to the
receiver points, so that a sample costs the receivers, not the body (sampled every step or two,
the whole-body node fields took more than half of an lsmps run's loop: the fits' gradient of every
particle for the rotation, at 70,965 particles on Lamb's half block)."""
from __future__ import annotations

import math
from typing import Callable, Protocol

import numpy as np
from scipy import sparse

from mpsfdm.shared.lattice import curl_operator, lattice_interpolator, symmetry_planes
from scene import Scene

from .layout import Layout
from .schemes import Scheme
from .state import Particles

COMPONENT = {"ux": "x", "uz": "z", "uy": "y"}  # output field -> displacement component


class SampledRun(Protocol):
    """What the sampler reads of an mps.MPSRun."""

    scene: Scene
    x0: np.ndarray
    pos: np.ndarray
    l0: float
    n_lattice: int
    body_n: dict[str, int]
    axes: tuple[str, ...]
    layout: Layout | None
    face_copies: np.ndarray
    particles: Particles
    scheme: Scheme

    def column(self, axis: str) -> int: ...

    def node_field(self, name: str) -> np.ndarray: ...


def node_operator(run: SampledRun) -> sparse.csr_matrix:
    """run.node_values as a sparse matrix (nodes, particles) of an mps.MPSRun: the cell layout's
    per-axis node operators as one Kronecker product; on the node layout each lattice particle
    its node, a duplicated crack node the mean of its two faces, then the body's nodes."""
    n, m = len(run.x0), run.n_lattice
    if run.layout is not None:
        op = run.layout.node_ops[run.axes[0]]
        for a in run.axes[1:]:
            op = sparse.kron(op, run.layout.node_ops[a])
        return sparse.hstack([op, sparse.csr_matrix((op.shape[0], n - m))]).tocsr()
    copies = np.asarray(run.face_copies, np.int64)
    vals = np.ones(m)
    vals[copies] = 0.5
    rows, cols = np.r_[np.arange(m), copies], np.r_[np.arange(m), m + np.arange(len(copies))]
    op = sparse.csr_matrix((np.r_[vals, np.full(len(copies), 0.5)], (rows, cols)), shape=(m, n))
    return op if run.particles.inside is None else op[run.particles.inside]


def receiver_sampler(run: SampledRun, points: list[tuple[float, ...]], names: list[str]) -> Callable[[], dict[str, np.ndarray]]:
    """The sampler of the fields `names` at reference points of an mps.MPSRun: displacements and
    rotations from the particles the points' interpolation reaches (the scheme's rotation of those
    alone); curl, a difference on the node grid, from the particles its nodes read
    (mpsfdm.shared.lattice.curl_operator). Every field linear in the displacement (the
    displacements, curl, and the rotation where the scheme's is linear) comes from one sparse map of
    one gather, u = pos - x0 of the particles read (a sample of the plate's 525 receivers: 4 gathers and
    6 sparse products took 110-140 us, as long as an lsmps step at 7.8e3 particles)."""
    idx, w = lattice_interpolator(points, run.l0, run.body_n, run.axes)
    nodes = node_operator(run)
    to_points = sparse.csr_matrix((w.ravel(), (np.repeat(np.arange(len(idx)), idx.shape[1]), idx.ravel())),
                                  shape=(len(idx), math.prod(run.body_n.values()))) @ nodes
    at = np.flatnonzero(np.diff(to_points.tocsc().indptr))  # the particles the points read
    near = to_points[:, at].tocsr()
    dim = len(run.axes)
    # the linear fields' maps: (name, the particles it reads, its matrix over those particles x components)
    blocks = [(f, at, sparse.kron(near, np.eye(dim)[run.column(COMPONENT[f])][None, :])) for f in names if f in COMPONENT]
    linear = run.scheme.linear_rotation(at) if "rotation" in names else None
    if linear is not None:
        blocks.append(("rotation", linear[0], near @ linear[1]))
    if "curl" in names:  # the curl's differences reach the next nodes: their own particles
        shape = tuple(run.body_n[a] for a in run.axes)
        of_ux, of_uz = (op @ nodes for op in curl_operator(idx, w, shape, run.l0, symmetry_planes(run.scene)))
        curl_at = np.flatnonzero(np.diff((abs(of_ux) + abs(of_uz)).tocsc().indptr))
        ex, ez = (np.eye(dim)[run.column(a)][None, :] for a in ("x", "z"))
        blocks.append(("curl", curl_at, sparse.kron(of_ux[:, curl_at], ex) + sparse.kron(of_uz[:, curl_at], ez)))
    read = np.unique(np.concatenate([cols for _, cols, _ in blocks] + [np.zeros(0, np.int64)])).astype(np.int64)
    maps, bounds, start = [], {}, 0
    for f, cols, M in blocks:
        where = (np.searchsorted(read, cols)[:, None] * dim + np.arange(dim)).ravel()  # cols x components -> read x components
        maps.append(_columns_to(M, where, len(read) * dim))
        bounds[f] = (start, start + M.shape[0])
        start += M.shape[0]
    L = sparse.vstack(maps).tocsr() if maps else None
    other = [f for f in names if f not in bounds]  # the rotation where it is not linear

    def sample() -> dict[str, np.ndarray]:
        out = {}
        if L is not None:
            y = L @ (np.take(run.pos, read, 0) - np.take(run.x0, read, 0)).ravel()  # take: 10x a fancy index's speed here
            out.update((f, y[a:b]) for f, (a, b) in bounds.items())
        for f in other:
            out[f] = near @ run.scheme.rotation(run.particles, at)
        return {f: out[f] for f in names}
    return sample


def _columns_to(M: sparse.spmatrix, where: np.ndarray, n: int) -> sparse.csr_matrix:
    """M (rows, len(where)) with its column c moved to column where[c] of n."""
    M = sparse.coo_matrix(M)
    return sparse.csr_matrix((M.data, (M.row, where[M.col])), shape=(M.shape[0], n))
