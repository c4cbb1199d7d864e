"""Lattice helpers both solvers share: node counts, Lagrange weights of points off the nodes
(receivers, point sources), the receiver block of the Dataset and the curl operator."""
from __future__ import annotations

import math
from typing import Callable

import numpy as np
from scipy import sparse

from scene import EDGES, Scene, SceneError

AXES = {2: ("z", "x"), 3: ("z", "y", "x")}  # array order of both solvers' node fields, last fastest


def node_counts(scene: Scene, h: float) -> dict[str, int]:
    """Nodes per axis; every length must be a whole number (>= 2) of spacings."""
    n = {}
    for a, L in (("x", scene.geometry.Lx), ("z", scene.geometry.Lz), ("y", scene.geometry.Ly)):
        if L is None:
            continue
        cells = L / h
        if abs(cells - round(cells)) > 1e-6 * max(1.0, cells) or round(cells) < 2:
            raise SceneError(f"geometry.L{a}", f"{L} m is not a whole number (>= 2) of spacings {h} m",
                             "choose config.spacing that divides every length")
        n[a] = int(round(cells)) + 1
    return n


def lagrange_weights(s: float, count: int, lo: int, hi: int) -> tuple[int, np.ndarray]:
    """(first index, weights) of the `count` consecutive nodes lo <= k <= hi nearest to the
    coordinate s (in node units) and their Lagrange weights at s: sum_k w_k k^m = s^m for
    m < count. As an interpolator this is exact for polynomials of degree < count; as a point
    source spread over the nodes (the adjoint use) it has the point's moments up to that degree,
    which is what an order-`count` scheme needs of a discrete delta away from the source (Walden
    1999, Numer. Methods PDE 15:503; Tornberg & Engquist 2004, J. Comput. Phys. 200:462). Near
    an end the window stays inside [lo, hi] and the weights become one-sided (still exact); where
    fewer than `count` nodes exist (a body a few cells thin), all of them."""
    count = min(count, hi - lo + 1)
    first = int(math.floor(s)) - (count - 1) // 2 if count % 2 == 0 else int(round(s)) - count // 2
    first = min(max(first, lo), hi - count + 1)
    k = first + np.arange(count, dtype=float)
    w = np.array([np.prod([(s - k[m]) / (k[j] - k[m]) for m in range(count) if m != j]) for j in range(count)])
    return first, w


def tensor_weights(pos: dict[str, float], axes: tuple[str, ...], shifts: dict[str, float], lo: dict[str, int],
                   hi: dict[str, int], h: float, count: int) -> list[tuple[tuple[int, ...], float]]:
    """A point's (node indices, weight) pairs on nodes at (k + shift) h along each axis for
    lo <= k <= hi: the tensor product of `lagrange_weights` (zero weights dropped)."""
    terms = [((), 1.0)]
    for b in axes:
        first, w = lagrange_weights(pos[b] / h - shifts[b], count, lo[b], hi[b])
        terms = [(c + (first + j,), cw * wj) for c, cw in terms for j, wj in enumerate(w) if wj != 0.0]
    return terms


def lattice_interpolator(points: list[tuple[float, ...]], h: float, n: dict[str, int],
                         axes: tuple[str, ...], count: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """(indices, weights), each (n_points, count^d): value = sum(w * f.ravel()[idx], 1)
    interpolates a node field (array order `axes`, last fastest) at reference points (x, z[, y])
    with `count` nodes per axis (`tensor_weights`; 2: multilinear; a point on a node has zero
    weights padded with index 0)."""
    shape = tuple(n[a] for a in axes)
    rows = [tensor_weights(dict(zip(("x", "z", "y"), p)), axes, dict.fromkeys(axes, 0.0), dict.fromkeys(axes, 0),
                           {a: n[a] - 1 for a in axes}, h, count) for p in points]
    return weight_table(rows, lambda node: np.ravel_multi_index(node, shape))


def weight_table(rows: list[list[tuple[tuple[int, ...], float]]], flat_index: Callable[[tuple[int, ...]], int]
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(indices, weights) arrays [point, term] of `tensor_weights` rows, each node turned into a
    flat index by `flat_index`; rows shorter than the longest are padded with weight 0 at index 0."""
    width = max((len(r) for r in rows), default=0)
    idx, w = np.zeros((len(rows), width), np.int64), np.zeros((len(rows), width))
    for r, terms in enumerate(rows):
        for c, (node, wt) in enumerate(terms):
            idx[r, c], w[r, c] = flat_index(node), wt
    return idx, w


def receiver_line_names(scene: Scene) -> list[str]:
    names = ["" for _ in scene.receivers.points]
    for ln in scene.receivers.lines:
        names += [ln.name] * ln.n
    return names


def receiver_block(scene: Scene, times: list, traces: dict[str, list]) -> dict | None:
    """The `receivers` argument of schema.build_dataset from per-sample lists of trace values
    (None for a scene without receivers)."""
    points = scene.receivers.coordinates()
    if not points:
        return None
    rc = np.array(points)
    coords = {"receiver_x": rc[:, 0], "receiver_z": rc[:, 1]}
    if scene.dim == 3:
        coords["receiver_y"] = rc[:, 2]
    return {"coords": coords, "line": receiver_line_names(scene), "time": times,
            "traces": {k: np.array(v).T for k, v in traces.items()}}


def node_curl(ux: np.ndarray, uz: np.ndarray, h: float, mirrored: tuple[tuple[str, int], ...] = ()) -> np.ndarray:
    """(du_z/dx - du_x/dz)/2 on (z, x) node arrays: the local rotation, positive from x towards z,
    with numpy.gradient (second-order central inside, one-sided second-order on the edges). Both
    solvers use this one operator, so their curl traces differ only by their displacements. On a
    symmetry plane (`mirrored`: (axis, side) of each) the difference is central over the mirror
    image (the normal component odd, the other even), as a run of the whole body takes it there."""
    pad = [[0, 0], [0, 0]]
    for axis, side in mirrored:
        pad[0 if axis == "z" else 1][side] = 1
    if not mirrored:
        return 0.5 * (np.gradient(uz, h, axis=1, edge_order=2) - np.gradient(ux, h, axis=0, edge_order=2))
    fields = {"x": ux, "z": uz}
    for axis, side in mirrored:
        k = 0 if axis == "z" else 1
        for c, f in fields.items():
            edge = np.take(f, [1] if side == 0 else [f.shape[k] - 2], axis=k)
            image = -edge if c == axis else edge
            fields[c] = np.concatenate([image, f] if side == 0 else [f, image], axis=k)
    curl = 0.5 * (np.gradient(fields["z"], h, axis=1, edge_order=2) - np.gradient(fields["x"], h, axis=0, edge_order=2))
    return curl[pad[0][0]:curl.shape[0] - pad[0][1], pad[1][0]:curl.shape[1] - pad[1][1]]


def _gradient_terms(i: np.ndarray, n: int, lo: bool, hi: bool) -> tuple[np.ndarray, np.ndarray]:
    """(nodes, coefficients), each (len(i), 3), of numpy.gradient(edge_order=2) along an axis of n
    nodes at the nodes i, times the spacing, as node_curl takes it: with a mirror row of the even
    image beyond a symmetry plane (lo: at node 0, hi: at node n - 1), the image of node 1 (n - 2)."""
    m = n + lo + hi
    if m < 3:
        raise ValueError(f"a derivative along {n} nodes needs 3 (numpy.gradient, edge_order=2)")
    j = np.asarray(i) + lo  # in the mirror-padded row
    nodes = np.stack([j - 1, j, j + 1], 1)
    coef = np.tile([-0.5, 0.0, 0.5], (len(j), 1))
    first, last = j == 0, j == m - 1
    nodes[first], coef[first] = [0, 1, 2], [-1.5, 2.0, -0.5]
    nodes[last], coef[last] = [m - 3, m - 2, m - 1], [0.5, -2.0, 1.5]
    nodes -= lo
    if lo:
        nodes[nodes < 0] = 1
    if hi:
        nodes[nodes > n - 1] = n - 2
    return nodes, coef


def curl_operator(idx: np.ndarray, w: np.ndarray, shape: tuple[int, int], h: float,
                  mirrored: tuple[tuple[str, int], ...] = ()) -> tuple[sparse.csr_matrix, sparse.csr_matrix]:
    """(of_ux, of_uz), sparse (points, nodes): of_ux @ ux.ravel() + of_uz @ uz.ravel() is the curl
    of node_curl(ux, uz, h, mirrored) interpolated by (idx, w) (`lattice_interpolator`) on (z, x)
    node arrays of `shape`, to rounding, from the few nodes the receivers' windows and differences
    reach: a sample costs the receivers, not the body (the whole field's curl every step took 4x
    the FDM o4's own steps on the paper plate at 1.25 mm)."""
    nz, nx = shape
    row = np.repeat(np.arange(len(idx)), idx.shape[1])
    iz, ix = np.unravel_index(idx.ravel(), shape)
    planes = set(mirrored)
    out = []
    for along, sign in (("z", -0.5), ("x", 0.5)):  # d ux/dz, then d uz/dx
        n = nz if along == "z" else nx
        k, c = _gradient_terms(iz if along == "z" else ix, n, (along, 0) in planes, (along, 1) in planes)
        cols = (np.ravel_multi_index((k, np.repeat(ix[:, None], 3, 1)), shape) if along == "z"
                else np.ravel_multi_index((np.repeat(iz[:, None], 3, 1), k), shape))
        vals = sign / h * c * w.ravel()[:, None]
        out.append(sparse.csr_matrix((vals.ravel(), (np.repeat(row, 3), cols.ravel())), shape=(len(idx), nz * nx)))
    return out[0], out[1]


def symmetry_planes(scene: Scene) -> tuple[tuple[str, int], ...]:
    """(axis, side) of each symmetry edge of a scene (side 0: the plane at 0, 1: at the far end)."""
    return tuple(EDGES[name] for name, b in scene.edges() if b.kind == "symmetry")


def fold_mirrors(terms: list[tuple[tuple[int, ...], float]], axes: tuple[str, ...], shifts: dict[str, float],
                 n: dict[str, int], planes: tuple[tuple[str, int], ...], component: str) -> list[tuple[tuple[int, ...], float]]:
    """Interpolation terms on nodes (k + shift) h whose window reaches across a symmetry plane (node
    row 0 or n - 1 of `n` body nodes) folded onto their mirror nodes inside, the weight's sign
    flipped for the plane's normal component: the window a run of the whole body would use."""
    out: dict[tuple[int, ...], float] = {}
    for node, w in terms:
        node = list(node)
        for axis, side in planes:
            k = axes.index(axis)
            s2 = int(round(2 * shifts[axis]))
            if side == 0 and node[k] + shifts[axis] < 0:
                node[k], w = -node[k] - s2, (-w if component == axis else w)
            elif side == 1 and node[k] + shifts[axis] > n[axis] - 1:
                node[k], w = 2 * (n[axis] - 1) - node[k] - s2, (-w if component == axis else w)
        out[tuple(node)] = out.get(tuple(node), 0.0) + w
    return [(node, w) for node, w in out.items() if w != 0.0]
