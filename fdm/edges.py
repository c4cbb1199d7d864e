"""A run's edges on its stacked fields: the edge table, the edge views and plane coefficients
the edge kernels take (fdm/_edges.py), and the two calls per two-pass step."""
from __future__ import annotations

import numpy as np

from scene import EDGES, Boundary, Scene

from . import _edges
from ._edges import MJ, MK, OJ, OK, TABLE_COLUMNS
from .grid import DISPLACEMENT_NAME, VELOCITY_NAME, G, Grid, shear_name

DUMMY = "-"  # the length-1 j axis of a 2D field seen as 3D


def spatial_axes(dim: int) -> tuple[str, ...]:
    """Axes of a field in the 4D view convention: 2D fields (z, x) are seen as (-, z, x)."""
    return (DUMMY, "z", "x") if dim == 2 else ("z", "y", "x")


def as_4d(S: np.ndarray, dim: int) -> np.ndarray:
    """The stacked fields S [component, *grid] as [component, j-ish, ..., x] with three spatial axes."""
    return S.reshape((S.shape[0], 1) + S.shape[1:]) if dim == 2 else S


def edge_axes(dim: int, axis: str) -> tuple[tuple[int, ...], tuple[str, str]]:
    """The axis order of S4's view whose last axis is the normal of an edge along `axis`, and the
    view's (j, k) axes."""
    axes = spatial_axes(dim)
    others = [b for b in axes if b != axis]
    return (0,) + tuple(1 + axes.index(b) for b in others + [axis]), (others[0], others[1])


def edge_view(S4: np.ndarray, dim: int, axis: str) -> tuple[np.ndarray, tuple[str, str]]:
    """A view of S4 whose last axis is the normal of an edge along `axis`, and its (j, k) axes."""
    perm, tangential = edge_axes(dim, axis)
    return S4.transpose(perm), tangential


class EdgeRules:
    """The edge conditions of one run (see fdm.grid for the rules, fdm._edges for the kernels)."""

    def __init__(self, scene: Scene, grid: Grid, S: np.ndarray, names: list[str], lam: float | np.ndarray,
                 mu: float | np.ndarray):
        """lam, mu: scalars, or per-point arrays shaped like a field (layered bodies)."""
        self.dim, self.grid = scene.dim, grid
        self.edges = [EDGES[name] for name, _ in scene.edges()]
        index = {name: i for i, name in enumerate(names)}
        at = lambda name: index.get(name, -1)
        S4 = as_4d(S, self.dim)
        self.views, self.coeffs, lines = [], [], []
        self.table = np.full((len(self.edges), len(TABLE_COLUMNS)), -1, dtype=np.int64)
        for e, (a, side) in enumerate(self.edges):
            view, (j, k) = edge_view(S4, self.dim, a)
            self.views.append(view)
            drive_axis = Boundary(direction="tangential").driven_axis(a)  # where a tangential drive moves
            row = {"vn": at(VELOCITY_NAME[a]), "un": at(DISPLACEMENT_NAME[a]), "snn": at("s" + a + a),
                   "drive": 0 if j == drive_axis else 1, "N": grid.n[a], "side": side}
            for tag, b in (("j", j), ("k", k)):
                real = b != DUMMY
                row.update({"vt" + tag: at(VELOCITY_NAME[b]) if real else -1,
                            "ut" + tag: at(DISPLACEMENT_NAME[b]) if real else -1,
                            "st" + tag: at(shear_name(a, b)) if real else -1,
                            "across_" + tag + "lo": self._edge_index(b, 0), "across_" + tag + "hi": self._edge_index(b, 1),
                            "o" + tag: G if real else 0, "M" + tag: grid.n[b] if real else 1})
            self.table[e] = [row[c] for c in TABLE_COLUMNS]
            self.coeffs.append(tuple(np.stack(grid.coeffs[b]["int"]) if b != DUMMY else np.zeros((2, 1), grid.dtype)
                                     for b in (j, k)))
            lines.append(view.shape[1:3])
        J, K = max(s[0] for s in lines), max(s[1] for s in lines)
        # (lam, mu, normal load T, its rate) on each edge's plane nodes, in double
        self.plane = np.zeros((len(self.edges), 4, J, K))
        for e, (a, side) in enumerate(self.edges):
            p = G if side == 0 else G + grid.n[a] - 1
            for q, c in ((0, lam), (1, mu)):
                if np.ndim(c):
                    self.plane[e, q, :lines[e][0], :lines[e][1]] = edge_view(as_4d(c[None], self.dim), self.dim, a)[0][0, ..., p]
                else:
                    self.plane[e, q] = c
        self.lines = lines
        # the body lines [j0, j1) x [k0, k1) of each edge's plane, where its traction ghosts are set
        self.body_lines = [(r[OJ], r[OJ] + r[MJ], r[OK], r[OK] + r[MK]) for r in self.table.tolist()]

    def _edge_index(self, axis: str, side: int) -> int:
        return self.edges.index((axis, side)) if (axis, side) in self.edges else -1

    def plane_index(self, e: int, plane: tuple[int, ...]) -> tuple[int, int]:
        """(j, k) on edge e's plane of a node given by its array indices along the other grid axes."""
        return (0, plane[0]) if self.dim == 2 else (plane[0], plane[1])

    def velocity(self, modes: np.ndarray, vals: np.ndarray, dt: float) -> None:
        """After the velocity update: images on every edge, then the traction ghosts (one step's
        modes [edges, 2] and vals [edges, 4], vals in the fields' precision)."""
        for e, view in enumerate(self.views):
            J, K = self.lines[e]
            _edges.velocity_images(view, self.table, e, modes, vals, G, 0, J, 0, K)
        for e, view in enumerate(self.views):
            if modes[e, 0] == _edges.TRACTION:
                cj, ck = self.coeffs[e]
                _edges.traction_ghosts(view, self.table, e, modes, self.plane, cj, ck, self.grid.h, dt,
                                       *self.body_lines[e], G)

    def stress(self, modes: np.ndarray) -> None:
        """After the stress update: the stress images of every edge."""
        for e, view in enumerate(self.views):
            J, K = self.lines[e]
            _edges.stress_images(view, self.table, e, modes, self.plane, G, 0, J, 0, K)
