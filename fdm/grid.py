"""The padded staggered grid and its boundary conditions by imaging (Levander 1988; Graves 1996).

Every edge lies on a plane of normal-stress nodes. Per edge and per displacement component the
condition is one of: traction-free, prescribed velocity, or mirror (symmetry plane).

* traction-free normal: s_nn = 0 on the plane and odd images of s_nn; the ghost normal velocity
  just outside is chosen so that the order-2 update of s_nn on the plane is zero, i.e.
  D_n v_n = -lam K / (2 mu + |F| lam), K the divergence along the non-free directions, |F| the
  number of free planes through the node (the free-surface condition of Graves 1996, eq. 14,
  written for edges and corners at once);
* a normal surface load T on a free plane (a point force lying on a free face): s_nn = T on the
  plane, images odd about T (s_nn(ghost) = 2 T - s_nn(mirror)), and the ghost normal velocity
  chosen so that the order-2 update of s_nn on the plane is dT/dt: D_n v_n = (dT/dt - lam K) /
  (2 mu + |F| lam) (the stress-imaging traction condition; Graves 1996, sec. "free surface");
* traction-free tangential: odd images of the shear stress (zero on the plane);
* prescribed velocity: odd images of the velocity about the prescribed value, even stress images;
* mirror: exact even/odd images of every field; the stencil keeps its full order.

Next to a non-mirror plane the stress update uses the order-2 stencil (its order-4 stencil would
need ghost velocities that the conditions above do not define), so a free surface lowers the
order of the order-4 scheme locally.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpsfdm.lattice import AXES

from ._kernels import GHOSTS as G  # ghost layers on every side
from .config import STENCILS

VELOCITY = {"x": "vx", "y": "vy", "z": "vz"}
DISPLACEMENT = {"x": "ux", "y": "uy", "z": "uz"}


def shear_name(a: str, b: str) -> str:
    return "s" + "".join(sorted((a, b), key="xyz".index))


def field_names(dim: int) -> dict[str, frozenset]:
    """Field name -> the axes along which it sits half a cell off the nodes."""
    axes = "xz" if dim == 2 else "xyz"
    out = {}
    for a in axes:
        out[VELOCITY[a]] = frozenset(a)
        out[DISPLACEMENT[a]] = frozenset(a)
        out["s" + a + a] = frozenset()
    for i, a in enumerate(axes):
        for b in axes[i + 1:]:
            out[shear_name(a, b)] = frozenset((a, b))
    return out


@dataclass
class EdgeState:
    """Per-step condition on one edge: mode of the normal and tangential components and values."""

    axis: str
    side: int          # 0 low (x = 0), 1 high (x = Lx)
    normal: str        # "traction", "velocity", "mirror"
    tangential: str
    tangential_axes: tuple = ()
    vn: float = 0.0    # prescribed normal velocity at t^{n+1/2} [m/s]
    un: float = 0.0    # prescribed normal displacement at t^{n+1} [m]
    vt: float = 0.0
    ut: float = 0.0
    drive_axis: str | None = None  # the tangential axis a tangential drive acts along
    traction: np.ndarray | None = None       # applied normal traction s_nn on the plane at t^{n+1} [Pa]
    traction_rate: np.ndarray | None = None  # its rate (T^{n+1} - T^n)/dt on the plane [Pa/s]


class Grid:
    """Shapes, ghost indexing and the boundary-condition operations of the staggered grid."""

    def __init__(self, dim: int, n: dict[str, int], h: float, order: int, mirror: dict[tuple, bool],
                 dtype=np.float64):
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

    # ---- indexing -------------------------------------------------------------------------
    def _sl(self, axis: str, index, valid_other: bool = True):
        """Array slice: `index` (array index or slice) along `axis`, valid nodes along the others."""
        out = []
        for a in self.axes:
            if a == axis:
                out.append(index)
            else:
                out.append(slice(G, G + self.n[a]) if valid_other else slice(None))
        return tuple(out)

    def plane(self, axis: str, side: int) -> int:
        return G if side == 0 else G + self.n[axis] - 1

    def mirror_pairs(self, axis: str, side: int, half: bool) -> list[tuple[int, int]]:
        """[(ghost index, interior index)] for ghost levels 1..G along axis (array indices)."""
        N = self.n[axis]
        if side == 0:
            return [(G - m, G + m - 1) if half else (G - m, G + m) for m in range(1, G + 1)]
        p = G + N - 1
        return [(p + m - 1, p - m) if half else (p + m, p - m) for m in range(1, G + 1)]

    def _image(self, f, axis, side, half, parity, offset=0.0):
        for ghost, src in self.mirror_pairs(axis, side, half):
            f[self._sl(axis, ghost, False)] = offset + parity * f[self._sl(axis, src, False)]

    # ---- boundary conditions ----------------------------------------------------------------
    def velocity_bc(self, F: dict, edges: list[EdgeState], lam: float, mu: float, dt: float) -> None:
        """Velocity ghosts and prescribed values after the velocity update (see module docstring)."""
        for e in edges:
            vn, un = VELOCITY[e.axis], DISPLACEMENT[e.axis]
            if e.normal in ("velocity", "mirror"):
                self._image(F[vn], e.axis, e.side, True, -1.0, 2.0 * e.vn)
                if un in F:
                    self._image(F[un], e.axis, e.side, True, -1.0, 2.0 * e.un)
            for t in e.tangential_axes:
                vt, ut = VELOCITY[t], DISPLACEMENT[t]
                p = self.plane(e.axis, e.side)
                if e.tangential == "mirror":
                    self._image(F[vt], e.axis, e.side, False, 1.0)
                    if ut in F:
                        self._image(F[ut], e.axis, e.side, False, 1.0)
                elif e.tangential == "velocity":
                    value_v = e.vt if t == e.drive_axis else 0.0
                    value_u = e.ut if t == e.drive_axis else 0.0
                    F[vt][self._sl(e.axis, p, False)] = value_v
                    self._image(F[vt], e.axis, e.side, False, -1.0, 2.0 * value_v)
                    if ut in F:
                        F[ut][self._sl(e.axis, p, False)] = value_u
                        self._image(F[ut], e.axis, e.side, False, -1.0, 2.0 * value_u)
        free = {(e.axis, e.side) for e in edges if e.normal == "traction"}
        for e in edges:
            if e.normal == "traction":
                self._free_normal_ghost(F, e, free, lam, mu, dt)

    def _free_normal_ghost(self, F, e, free, lam, mu, dt):
        a, h = e.axis, self.h
        p = self.plane(a, e.side)
        # divergence along the other axes at the plane nodes, and how many free planes meet there
        K = np.zeros(tuple(self.n[b] for b in self.axes if b != a))
        n_free = np.ones_like(K)
        others = [b for b in self.axes if b != a]
        for b in others:
            on_free = np.zeros(self.n[b], dtype=bool)
            on_free[0] = (b, 0) in free
            on_free[-1] = (b, 1) in free
            shape = [1] * len(others)
            shape[others.index(b)] = -1
            on_free = on_free.reshape(shape)
            n_free = n_free + on_free
            K = K + np.where(on_free, 0.0, self._d_minus_at_plane(F[VELOCITY[b]], a, p, b))
        if np.ndim(lam):  # layered media: the local Lame constants on the plane
            lam, mu = lam[self._sl(a, p)], mu[self._sl(a, p)]
        e_n = -lam * K / (2 * mu + n_free * lam)
        if e.traction_rate is not None:
            e_n = e_n + e.traction_rate[tuple(slice(G, G + self.n[b]) for b in others)] / (2 * mu + n_free * lam)
        vel = F[VELOCITY[a]]
        (g1, s1), (g2, s2) = self.mirror_pairs(a, e.side, True)
        sign = -1.0 if e.side == 0 else 1.0
        vel[self._sl(a, g1)] = vel[self._sl(a, s1)] + sign * h * e_n
        vel[self._sl(a, g2)] = vel[self._sl(a, s2)]
        if DISPLACEMENT[a] in F:
            for g in (g1, g2):
                F[DISPLACEMENT[a]][self._sl(a, g)] += dt * vel[self._sl(a, g)]

    def _d_minus_at_plane(self, v, a, p, b):
        """D-_b v (integer nodes along b, coefficients of the stress update) on the plane a = p."""
        k1, k2 = self.coeffs[b]["int"]
        N = self.n[b]

        def take(shift):
            idx = []
            for c in self.axes:
                if c == a:
                    idx.append(p)
                elif c == b:
                    idx.append(slice(G + shift, G + N + shift))
                else:
                    idx.append(slice(G, G + self.n[c]))
            return v[tuple(idx)]

        shape = [1] * (self.dim - 1)
        shape[[c for c in self.axes if c != a].index(b)] = -1
        k1, k2 = k1.reshape(shape), k2.reshape(shape)
        return (k1 * (take(0) - take(-1)) + k2 * (take(1) - take(-2))) / self.h

    def stress_bc(self, F: dict, edges: list[EdgeState]) -> None:
        """Stress images after the stress update: odd where a traction vanishes, even elsewhere."""
        for e in edges:
            snn = "s" + e.axis + e.axis
            if e.normal == "traction":
                load = 0.0 if e.traction is None else e.traction
                F[snn][self._sl(e.axis, self.plane(e.axis, e.side), False)] = load
                self._image(F[snn], e.axis, e.side, False, -1.0, 2.0 * load)
            else:
                self._image(F[snn], e.axis, e.side, False, 1.0)
            for t in e.tangential_axes:
                parity = 1.0 if e.tangential == "velocity" else -1.0
                self._image(F[shear_name(e.axis, t)], e.axis, e.side, True, parity)

    # ---- outputs ------------------------------------------------------------------------------
    def node_values(self, f, name: str) -> np.ndarray:
        """A field on the integer nodes (valid region). Half-staggered fields are interpolated with
        (1/2, 1/2) at order 2 and (-1/16, 9/16, 9/16, -1/16) at order 4, falling back to (1/2, 1/2)
        on non-mirror edge planes where the outer ghost is not a true image."""
        out = f[tuple(slice(G, G + self.n[a]) for a in self.axes)].astype(float)
        assert len(self.stagger[name]) <= 1, "node_values interpolates along one staggered axis only"
        for a in self.stagger[name]:
            ax, N = self.axis_index[a], self.n[a]

            def shifted(d):
                idx = [slice(G, G + self.n[b]) for b in self.axes]
                idx[ax] = slice(G + d, G + N + d)
                return f[tuple(idx)].astype(float)

            second = 0.5 * (shifted(-1) + shifted(0))
            if self.order == 4:
                fourth = (9.0 * (shifted(-1) + shifted(0)) - (shifted(-2) + shifted(1))) / 16.0
                shape = [1] * self.dim
                shape[ax] = -1
                use4 = np.ones(N, dtype=bool)
                use4[0], use4[-1] = self.mirror[(a, 0)], self.mirror[(a, 1)]
                second = np.where(use4.reshape(shape), fourth, second)
            out = second
        return out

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

    def valid(self, f, name: str) -> np.ndarray:
        return f[tuple(slice(G, G + self.n[a] - (1 if a in self.stagger[name] else 0)) for a in self.axes)]
