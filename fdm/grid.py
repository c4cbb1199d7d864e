"""The padded staggered grid and its boundary conditions by imaging (Levander 1988; Graves 1996).

Every edge lies on a plane of normal-stress nodes. Per edge, the normal and the tangential
components each take one condition code (fdm._edges): TRACTION (the traction is prescribed: zero
on a free edge, a surface load where one acts), VELOCITY (the velocity is prescribed) or MIRROR
(a symmetry plane).

* TRACTION, normal, no load: s_nn = 0 on the plane and odd images of s_nn; the ghost normal velocity
  just outside is chosen so that the order-2 update of s_nn on the plane is zero, i.e.
  D_n v_n = -lam K / (2 mu + |F| lam), K the divergence along the non-free directions, |F| the
  number of free planes through the node (the free-surface condition of Graves 1996, eq. 14,
  written for edges and corners at once);
* TRACTION, normal, a surface load T (a point force lying on a free face): s_nn = T on the
  plane, images odd about T (s_nn(ghost) = 2 T - s_nn(mirror)), and the ghost normal velocity
  chosen so that the order-2 update of s_nn on the plane is dT/dt: D_n v_n = (dT/dt - lam K) /
  (2 mu + |F| lam) (the stress-imaging traction condition; Graves 1996, sec. "free surface");
* TRACTION, tangential: odd images of the shear stress (zero on the plane);
* VELOCITY: odd images of the velocity about the prescribed value, even stress images;
* MIRROR: exact even/odd images of every field; the stencil keeps its full order.

Next to a non-mirror plane the stress update uses the order-2 stencil (its order-4 stencil would
need ghost velocities that the conditions above do not define), so a free surface lowers the
order of the order-4 scheme locally.
"""
from __future__ import annotations

import numpy as np
import numpy.typing
from scipy import sparse

from mpsfdm.shared.lattice import AXES
from scene import Scene

from ._kernels import GHOSTS as G  # ghost layers on every side
from .config import STENCILS

VELOCITY_NAME = {"x": "vx", "y": "vy", "z": "vz"}  # field name of each axis's component
DISPLACEMENT_NAME = {"x": "ux", "y": "uy", "z": "uz"}


def shear_name(a: str, b: str) -> str:
    return "s" + "".join(sorted((a, b), key="xyz".index))


def field_names(dim: int) -> dict[str, frozenset]:
    """Field name -> the axes along which it sits half a cell off the nodes."""
    axes = "xz" if dim == 2 else "xyz"
    out = {}
    for a in axes:
        out[VELOCITY_NAME[a]] = frozenset(a)
        out[DISPLACEMENT_NAME[a]] = frozenset(a)
        out["s" + a + a] = frozenset()
    for i, a in enumerate(axes):
        for b in axes[i + 1:]:
            out[shear_name(a, b)] = frozenset((a, b))
    return out


class Grid:
    """Shapes, stencil bands and node outputs of the staggered grid (the edge rules themselves run in
    fdm/_edges.py; fdm/_reference.py holds their numpy twin for the tests)."""

    def __init__(self, dim: int, n: dict[str, int], h: float, order: int, mirror: dict[tuple, bool],
                 dtype: np.typing.DTypeLike = np.float64):
        self.dim, self.n, self.h, self.order = dim, n, h, order
        self.dtype = np.dtype(dtype)
        self.axes = AXES[dim]
        self.axis_index = {a: i for i, a in enumerate(self.axes)}
        self.shape = tuple(n[a] + 2 * G for a in self.axes)
        self.stagger = field_names(dim)
        self.mirror = mirror
        self.coeffs = {a: self._band(a, mirror) for a in self.axes}

    def _band(self, a, mirror):
        """Per-index (c1, c2) for integer nodes ("int") and half nodes ("half") along axis a."""
        c1, c2 = STENCILS[self.order]
        N = self.n[a]
        out = {}
        for kind, length in (("int", N), ("half", N - 1)):
            k1 = np.full(length, c1)
            k2 = np.full(length, c2)
            for side, idx in ((0, 0), (1, length - 1)):
                if not mirror[(a, side)]:
                    k1[idx], k2[idx] = 1.0, 0.0
            out[kind] = (k1.astype(self.dtype), k2.astype(self.dtype))
        return out

    # ---- outputs ------------------------------------------------------------------------------
    def node_taps(self, name: str) -> tuple[str | None, list[tuple[int, np.ndarray]]]:
        """(the axis a field is staggered along, or None; [(d, w_d)]): its value on integer node i
        along that axis is sum_d w_d[i] f[G + i + d] (one set of taps for node_values and
        node_operator). (1/2, 1/2) at order 2 and (-1/16, 9/16, 9/16, -1/16) at order 4, falling
        back to (1/2, 1/2) on non-mirror edge planes where the outer ghost is not a true image."""
        assert len(self.stagger[name]) <= 1, "node values interpolate along one staggered axis only"
        if not self.stagger[name]:
            return None, []
        (a,) = self.stagger[name]
        N = self.n[a]
        use4 = np.full(N, self.order == 4)
        use4[0] &= self.mirror[(a, 0)]
        use4[-1] &= self.mirror[(a, 1)]
        fourth = {-2: -1 / 16, -1: 9 / 16, 0: 9 / 16, 1: -1 / 16}
        second = {-2: 0.0, -1: 0.5, 0: 0.5, 1: 0.0}
        taps = [(d, np.where(use4, fourth[d], second[d])) for d in (-2, -1, 0, 1)]
        return a, [(d, w) for d, w in taps if w.any()]

    def node_values(self, f: np.ndarray, name: str) -> np.ndarray:
        """A field on the integer nodes (valid region), staggered fields interpolated by node_taps."""
        axis, taps = self.node_taps(name)
        if axis is None:
            return f[tuple(slice(G, G + self.n[a]) for a in self.axes)].astype(float)
        ax, N = self.axis_index[axis], self.n[axis]
        shape = [1] * self.dim
        shape[ax] = -1
        out = np.zeros(tuple(self.n[a] for a in self.axes))
        for d, w in taps:
            idx = [slice(G, G + self.n[b]) for b in self.axes]
            idx[ax] = slice(G + d, G + N + d)
            out += w.reshape(shape) * f[tuple(idx)]
        return out

    def node_operator(self, name: str, nodes: np.ndarray) -> sparse.csr_matrix:
        """Sparse (len(nodes), padded points): row k gives node_values(f, name) at the integer node
        nodes[k] (a grid index per axis, in axis order) from f.ravel()."""
        axis, taps = self.node_taps(name)
        nodes = np.asarray(nodes, np.int64).reshape(len(nodes), self.dim)
        if axis is None:
            taps = [(0, np.ones(self.n[self.axes[0]]))]
            axis = self.axes[0]
        ax = self.axis_index[axis]
        rows, cols, vals = [], [], []
        for d, w in taps:
            at = nodes + G
            at[:, ax] += d
            rows.append(np.arange(len(nodes)))
            cols.append(np.ravel_multi_index(tuple(at.T), self.shape))
            vals.append(w[nodes[:, ax]])
        return sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                                 shape=(len(nodes), int(np.prod(self.shape))))

    def quadrature_weights(self, name: str) -> np.ndarray:
        """Trapezoidal cell weights [m^d] of a field's valid points (half weight on edge planes)."""
        w = np.array(self.h ** self.dim)
        for a in self.axes:
            N = self.n[a] - (1 if a in self.stagger[name] else 0)
            wa = np.ones(N)
            if a not in self.stagger[name]:
                wa[0] = wa[-1] = 0.5
            w = np.multiply.outer(w, wa)
        return w

    def valid(self, f: np.ndarray, name: str) -> np.ndarray:
        return f[tuple(slice(G, G + self.n[a] - (1 if a in self.stagger[name] else 0)) for a in self.axes)]


def layered_coefficients(scene: Scene, grid: Grid, dtype: np.typing.DTypeLike) -> dict[str, np.ndarray]:
    """Per-point coefficients of a layered 2D body on the padded grid (Graves 1996): lam, mu at the
    normal-stress nodes, the harmonic mean of the four surrounding nodes' mu at the shear nodes
    ("mu_s"), and the buoyancy 1/rho of the arithmetic mean density of the two neighbouring nodes
    at each velocity point ("bx", "bz"). Ghost nodes take the material of the nearest body node."""
    L = {"x": scene.geometry.Lx, "z": scene.geometry.Lz}
    c = {a: np.clip(np.arange(-G, grid.n[a] + G) * grid.h, 0.0, L[a]) for a in grid.axes}
    Z, X = np.meshgrid(c["z"], c["x"], indexing="ij")
    idx = scene.material_index({"x": X, "z": Z})
    mats = scene.materials()
    lam = np.array([m.lam(2) for m in mats])[idx]
    mu = np.array([m.mu for m in mats])[idx]
    rho = np.array([m.rho for m in mats])[idx]
    nxt = lambda a, ax: np.concatenate([a[1:], a[-1:]], 0) if ax == 0 else np.concatenate([a[:, 1:], a[:, -1:]], 1)
    mu_s = 4.0 / (1 / mu + 1 / nxt(mu, 0) + 1 / nxt(mu, 1) + 1 / nxt(nxt(mu, 0), 1))
    coef = {"lam": lam, "mu_n": mu, "mu_s": mu_s, "bx": 2.0 / (rho + nxt(rho, 1)), "bz": 2.0 / (rho + nxt(rho, 0))}
    return {k: np.ascontiguousarray(v, dtype=dtype) for k, v in coef.items()}
