"""Where the particles sit: on the nodes (the paper's layout, the default) or at the cell centres.

"node": one particle per FDM node, so each particle's volume l0^d overhangs every face by l0/2 and
the body carries the mass and stiffness of a body one spacing larger per axis; a driven or fixed
edge prescribes its row of particles.

"cell": one particle per cell of the FDM grid, so the particle volumes tile the scene's body
exactly and each free surface lies l0/2 beyond the outer row. A driven or fixed edge gets rows of
ghost particles l0/2, 3 l0/2, ... outside it, the regular lattice continued, as many as complete
the neighbourhood (re l0) of the first body row (`ghost_rows`: two at re = 2.1; one row left the
first row's neighbourhood truncated, a first-order error of the emitted wave: TLSPH's plate error
at l0 = 1.25 mm fell 25 % with the second row). Each is set every step to the image of its mirror
particle inside: odd about the prescribed value for the prescribed components, even for the free
ones, so that the mean of a ghost and its mirror, the motion of the edge itself, is the
prescribed motion as in the node layout and in the FDM's velocity images. Node outputs are the mean of the
neighbouring particles along each axis (the ghost and its mirror on a ghost edge), extrapolated
linearly, 3/2 c0 - 1/2 c1, onto a free edge's nodes.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import sparse

from mpsfdm.shared.cracks import crack_nodes
from scene import EDGES, Boundary, ConfigError, Scene, SceneError

from .bonds import Bonds, frame_bonds, lattice, lattice_bonds, own_rows
from .cracks import changed_rows, cracked_bonds, face_copies
from .edges import Halo, build_halo, check_halo, halo_rows, reach
from .state import Particles

LAYOUTS = ("node", "cell")


@dataclass
class Ghosts:
    """The ghost row of one edge: ghost particle indices, their mirror particles, the edge's
    Boundary, and the column of the edge's normal."""

    index: np.ndarray
    mirror: np.ndarray
    boundary: Boundary
    normal: str


@dataclass
class Layout:
    """Particle counts per axis, the lattice's origin [m] per axis, the ghost rows, per axis the
    node operator (nodes x particles along that axis), and the rows beyond the body (ghost rows and
    the halo's, mps.edges)."""

    counts: dict[str, int]
    origin: dict[str, float]
    ghosts: list[Ghosts] = field(default_factory=list)
    node_ops: dict[str, sparse.csr_matrix] = field(default_factory=dict)
    rows: tuple[dict[str, int], dict[str, int]] = ({}, {})  # rows beyond the body per axis, (below, above)


def ghost_edges(scene: Scene) -> list[tuple[str, Boundary]]:
    return [(n, b) for n, b in scene.edges() if b.kind in ("driven", "fixed")]


def ghost_rows(re: float) -> int:
    """Ghost rows that complete the first body row's neighbourhood: rows at l0/2 + k l0 beyond the
    edge lie within re l0 of the row l0/2 inside it while (k + 1) l0 < re l0, as many as the
    lattice rows within re l0 of a particle (mps.edges.reach)."""
    return reach(re)


def cell_layout(scene: Scene, body_n: dict[str, int], l0: float, axes: tuple[str, ...], re: float,
                halo: tuple[dict, dict] | None = None) -> Layout:
    """The cell-centred lattice of a scene with body_n nodes per axis and the halo's rows (lo, hi)
    beyond its symmetry and absorbing edges (mps.edges; see the module docstring)."""
    rows = ghost_rows(re)
    lo, hi = ({a: 0 for a in axes}, {a: 0 for a in axes}) if halo is None else (dict(halo[0]), dict(halo[1]))
    for name, b in ghost_edges(scene):
        axis, side = EDGES[name]
        if b.kind == "driven" and b.after == "free":
            raise SceneError(f"boundaries.{name}.after", "the cell layout's driven edges hold their ghost row",
                             "use after = \"hold\" or layout = \"node\"")
        (hi if side else lo)[axis] = rows
    if len({EDGES[name][0] for name, _ in ghost_edges(scene)}) > 1:
        raise ConfigError("config.layout", "driven or fixed edges meet at a corner: their ghost rows would overlap",
                         "use layout = \"node\" for this scene")
    counts = {a: body_n[a] - 1 + lo[a] + hi[a] for a in axes}
    origin = {a: (0.5 - lo[a]) * l0 for a in axes}
    out = Layout(counts, origin, rows=(lo, hi))
    shape = tuple(counts[a] for a in axes)
    flat = np.arange(int(np.prod(shape))).reshape(shape)
    for name, b in ghost_edges(scene):
        axis, side = EDGES[name]
        k = axes.index(axis)
        take = lambda i: np.take(flat, i, axis=k).ravel()
        for r in range(rows):  # the r-th ghost row beyond the edge mirrors the r-th body row inside it
            inner, outer = rows - 1 - r, rows + r
            ghost, mirror = ((take(inner), take(outer)) if side == 0 else
                             (take(counts[axis] - 1 - inner), take(counts[axis] - 1 - outer)))
            out.ghosts.append(Ghosts(ghost, mirror, b, axis))
    for a in axes:
        N, m = body_n[a], counts[a]
        op = np.zeros((N, m))
        for i in range(N):  # node i lies between particles i - 1 + lo and i + lo
            left, right = i - 1 + lo[a], i + lo[a]
            if left >= 0 and right < m:
                op[i, left] = op[i, right] = 0.5
            elif left < 0:
                op[i, right], op[i, right + 1] = 1.5, -0.5
            else:
                op[i, left], op[i, left - 1] = 1.5, -0.5
        out.node_ops[a] = sparse.csr_matrix(op)  # two entries per node: applied as a dense matrix it cost 70 % of a cell run
    return out


def place_particles(scene: Scene, layout: str, re: float, body_n: dict[str, int], l0: float, axes: tuple[str, ...],
                    width: int, rows_only: bool = False
                    ) -> tuple[Layout | None, np.ndarray, Bonds, np.ndarray, bool, Halo, np.ndarray | None]:
    """(the cell layout or None for the node layout, reference positions, bonds, the lattice
    particles whose - face copies follow the lattice on duplicated crack nodes, whether the bonds
    are the full lattice's: no crack cut one and none added a particle, the halo beyond the
    symmetry and absorbing edges with `width` layer rows, mps.edges, and on a cracked body the
    particles whose bond rows the cracks changed, mps.cracks.changed_rows, else None). rows_only:
    only the rows a lattice stencil cannot apply (mps.bonds.frame_bonds, own_rows), the others empty."""
    check_halo(scene)
    lo, hi = halo_rows(scene, re, width)
    cells = cell_layout(scene, body_n, l0, axes, re, (lo, hi)) if layout == "cell" else None
    counts = cells.counts if cells else {a: body_n[a] + lo[a] + hi[a] for a in axes}
    origin = cells.origin if cells else {a: -lo[a] * l0 for a in axes}
    x0 = lattice(counts, l0, axes)
    # the columns of x0 are (x, z) or (x, y, z)
    x0 += np.array([origin[c] for c in (("x", "z") if len(axes) == 2 else ("x", "y", "z"))])
    halo = build_halo(scene, counts, *(cells.rows if cells else (lo, hi)), axes, cells is not None, l0, re, width)
    if rows_only and not scene.cracks:  # the whole list is never built
        return cells, x0, frame_bonds(counts, l0, axes, re), np.zeros(0, np.int64), True, halo, None
    bonds = lattice_bonds(counts, l0, axes, re)
    full, copies, changed = bonds.n_bonds, np.zeros(0, np.int64), None
    if scene.cracks:
        cracks = crack_nodes(scene, l0, body_n)
        copies = face_copies(x0, cracks, l0)
        lattice_rows, (x0, bonds) = bonds, cracked_bonds(bonds, x0, copies, cracks, l0, re)
        changed = changed_rows(lattice_rows, bonds, len(lattice_rows.indptr) - 1)
    whole = bonds.n_bonds == full and not len(copies)
    return cells, x0, own_rows(bonds, counts, axes, re) if rows_only else bonds, copies, whole, halo, changed


def to_nodes(values: np.ndarray, layout: Layout, axes: tuple[str, ...]) -> np.ndarray:
    """Per-particle values of a cell layout on the nodes (flat, array order `axes`)."""
    v = np.asarray(values, float).reshape(tuple(layout.counts[a] for a in axes))
    for k, a in enumerate(axes):
        front = np.moveaxis(v, k, 0)
        v = np.moveaxis((layout.node_ops[a] @ front.reshape(front.shape[0], -1)).reshape((-1,) + front.shape[1:]), 0, k)
    return np.ascontiguousarray(v).ravel()


def image_components(b: Boundary, normal: str, dim: int) -> tuple[int | None, list[int], list[int]]:
    """(the prescribed component's column or None, the other columns held at zero by odd images,
    the columns imaged even) of a ghost row's edge normal to axis `normal`."""
    comps = list(range(dim))
    if b.kind == "fixed":
        return None, comps, []
    driven = (("x", "z") if dim == 2 else ("x", "y", "z")).index(b.driven_axis(normal))
    others = [c for c in comps if c != driven]
    return driven, (others if b.others == "fixed" else []), ([] if b.others == "fixed" else others)


def set_ghosts(layout: Layout, run: Particles, t: float, cp: float) -> None:
    """Each ghost row of a cell layout set to the images of its mirror row at time t: positions
    and velocities odd about the prescribed (or zero) value or even, rotations even."""
    for g in layout.ghosts:
        driven, odd, even = image_components(g.boundary, g.normal, run.dim)
        value, rate = (0.0, 0.0) if g.boundary.kind == "fixed" else (float(a) for a in g.boundary.wavelet.evaluate(t, cp))
        q = g.mirror
        u_q = run.pos[q] - run.x0[q]
        for c, (a, b) in ([(driven, (2 * value, 2 * rate))] if driven is not None else []) + [(c, (0.0, 0.0)) for c in odd]:
            run.pos[g.index, c] = run.x0[g.index, c] + a - u_q[:, c]
            run.vel[g.index, c] = b - run.vel[q, c]
        for c in even:
            run.pos[g.index, c] = run.x0[g.index, c] + u_q[:, c]
            run.vel[g.index, c] = run.vel[q, c]
        if run.dim == 2:
            run.theta[g.index], run.omega[g.index] = run.theta[q], run.omega[q]
        else:
            run.quat[g.index], run.omega[g.index] = run.quat[q], run.omega[q]
