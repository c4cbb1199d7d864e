"""Convolutional PML on absorbing edges (Komatitsch & Martin 2007, Geophysics 72, SM155).

An absorbing edge adds `width` cells of the same material beyond the body, closed by a rigid
outer plane. In those cells every spatial derivative along the edge normal gets the CPML
correction D f -> D f + psi, psi^{n} = b psi^{n-1} + a (D f), with kappa = 1 and

    d(s) = d0 (s / L)^2,   d0 = -3 cp ln(R) / (2 L)        (K&M 2007 eq. 28, N = 2)
    alpha(s) = pi f0 (1 - s / L)                           (K&M 2007, sec. "CPML"; f0 the source frequency)
    b = exp(-(d + alpha) dt),  a = d (b - 1) / (d + alpha)  (K&M 2007 eqs. 24-25)

s the distance into the layer at the point the derivative lands on, L = width h, R the target
reflection coefficient. The corrections run as separate passes over the strips only, so a scene
with no absorbing edge allocates and computes nothing here; the memory variables psi exist only
on the strips of the edges that ask for them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from ._sweeps import PML_COLUMNS, SCALES
from .grid import VELOCITY_NAME, G, Grid, shear_name


@dataclass
class _Term:
    src: str
    axis: str
    forward: bool
    lo: tuple          # array start of the strip, per 3D-view axis
    b: np.ndarray
    a: np.ndarray
    c1: np.ndarray
    c2: np.ndarray
    psi: np.ndarray
    targets: list      # [(field name, scale key)]


def as_3d(f: np.ndarray) -> np.ndarray:
    """A 2D (z, x) field as the (z, 1, x) view the 3D-shaped kernels take; 3D fields as they are."""
    return f.reshape(f.shape[0], 1, f.shape[1]) if f.ndim == 2 else f


class CPML:
    """The memory variables and coefficients of every absorbing edge of a grid."""

    def __init__(self, grid: Grid, origin: dict, body_n: dict, absorbing: list, width: int, cp: float, f0: float,
                 dt: float, reflection: float, dtype: np.typing.DTypeLike,
                 velocity_stencil: tuple[float, float]):
        self.grid, self.origin, self.body_n = grid, origin, body_n
        self.width, self.cp, self.f0, self.dt, self.R = width, cp, f0, dt, reflection
        self.dtype = dtype
        self.terms = {"velocity": [], "stress": []}
        axes = grid.axes
        c1v, c2v = velocity_stencil
        for axis, side in absorbing:
            for a in axes:  # v_a += dt/rho D_b sigma_ab: forward for the normal stress, backward for shears
                src = "s" + a + a if a == axis else shear_name(a, axis)
                self._add("velocity", src, axis, side, a == axis, VELOCITY_NAME[a],
                          [(VELOCITY_NAME[a], "bdt")], (c1v, c2v))
            self._add("stress", VELOCITY_NAME[axis], axis, side, False, "s" + axis + axis,
                      [("s" + c + c, "dt_lam" if c != axis else "dt_l2m") for c in axes], None)
            for a in axes:
                if a != axis:
                    s = shear_name(a, axis)
                    self._add("stress", VELOCITY_NAME[a], axis, side, True, s, [(s, "dt_mu")], None)

    def _strip(self, target: str, axis: str, side: int):
        """Array index range along `axis` of the target's points beyond the body, and their depth s."""
        g = self.grid
        half = 0.5 if axis in g.stagger[target] else 0.0
        n_valid = g.n[axis] - (1 if half else 0)
        O, nb = self.origin[axis], self.body_n[axis]
        idx = np.arange(n_valid)
        pos = idx + half  # in cells from the grid's first node
        if side == 0:
            depth = O - pos
        else:
            depth = pos - (O + nb - 1)
        keep = depth > 0
        return idx[keep], depth[keep] * g.h

    def _add(self, phase, src, axis, side, forward, target, targets, stencil):
        g = self.grid
        idx, s = self._strip(target, axis, side)
        L = self.width * g.h
        d = -3.0 * self.cp * math.log(self.R) / (2.0 * L) * (s / L) ** 2
        alpha = math.pi * self.f0 * (1.0 - s / L)
        b = np.exp(-(d + alpha) * self.dt)
        a = np.where(d > 0, d * (b - 1.0) / np.maximum(d + alpha, 1e-300), 0.0)
        if stencil is None:
            k1, k2 = g.coeffs[axis]["half" if forward else "int"]
            c1, c2 = k1[idx], k2[idx]
        else:
            c1, c2 = np.full(len(idx), stencil[0]), np.full(len(idx), stencil[1])
        lo, shape = [], []
        for q in g.axes:
            if q == axis:
                lo.append(G + int(idx[0]))
                shape.append(len(idx))
            else:
                lo.append(G)
                shape.append(g.n[q] - (1 if q in g.stagger[target] else 0))
        if g.dim == 2:
            lo.insert(1, 0)
            shape.insert(1, 1)
        view_axis = {"z": 0, "y": 1, "x": 2}[axis]
        cast = [np.ascontiguousarray(x, dtype=self.dtype) for x in (b, a, c1, c2)]
        self.terms[phase].append(_Term(src, view_axis, forward, tuple(lo), *cast, np.zeros(shape, dtype=self.dtype), targets))

    def pack(self, index: dict[str, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The terms as the arrays fdm/_sweeps.py takes: (terms table, coefficients (4, total), every
        psi in one flat buffer, targets (field index, scale index)); index maps a field name onto the
        stacked fields' first axis. From here on each term's psi is a view into the flat buffer, so
        `apply` and the numba loop share one state."""
        terms = [(p, t) for p, phase in enumerate(("velocity", "stress")) for t in self.terms[phase]]
        table = np.zeros((len(terms), PML_COLUMNS), dtype=np.int64)
        psi = np.zeros(sum(t.psi.size for _, t in terms), dtype=self.dtype)
        coef = np.zeros((4, sum(t.b.size for _, t in terms)), dtype=self.dtype)
        targets, c_off, p_off = [], 0, 0
        for row, (phase, t) in enumerate(terms):
            m = t.b.size
            coef[:, c_off:c_off + m] = (t.b, t.a, t.c1, t.c2)
            view = psi[p_off:p_off + t.psi.size].reshape(t.psi.shape)
            view[...] = t.psi
            t.psi = view
            table[row] = (phase, index[t.src], t.axis, t.forward, *t.lo, *t.psi.shape, c_off, p_off, len(targets),
                          len(t.targets))
            targets += [(index[name], SCALES.index(key)) for name, key in t.targets]
            c_off, p_off = c_off + m, p_off + t.psi.size
        return table, coef, psi, np.array(targets, dtype=np.int64).reshape(-1, 2)

    def apply(self, phase: str, F: dict, scales: dict, inv_h: float, kern: ModuleType) -> None:
        """Update the memory variables of `phase` ("velocity" or "stress") and correct the fields."""
        for t in self.terms[phase]:
            kern.pml_memory(as_3d(F[t.src]), t.psi, t.b, t.a, t.c1, t.c2, t.psi.dtype.type(inv_h), t.forward, t.axis, *t.lo)
            for name, key in t.targets:
                kern.pml_add(as_3d(F[name]), t.psi, F[name].dtype.type(scales[key]), *t.lo)

    def nbytes(self) -> int:
        return sum(t.psi.nbytes for ts in self.terms.values() for t in ts)
