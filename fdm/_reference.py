"""Plain numpy twins of `fdm._kernels` (same signatures, in place) and of the edge rules of
`fdm._edges`, written for obviousness; the tests run them as the `numpy` backend."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._edges import MIRROR, TRACTION, VELOCITY
from .grid import DISPLACEMENT_NAME, VELOCITY_NAME, G, shear_name


def _view(f, G, region, shift):
    """f over `region` [(start, count) per axis, data indices] moved by `shift` cells per axis."""
    return f[tuple(slice(G + s + d, G + s + n + d) for (s, n), d in zip(region, shift))]


def _diff(f, G, region, axis, plus, c1, c2):
    """D+ (plus) or D- of f along `axis` over `region`; c1, c2 scalars or arrays along `axis`."""
    def at(d):
        shift = [0] * f.ndim
        shift[axis] = d
        return _view(f, G, region, shift)
    shape = [1] * f.ndim
    shape[axis] = -1
    c1 = np.reshape(c1, shape) if np.ndim(c1) else c1
    c2 = np.reshape(c2, shape) if np.ndim(c2) else c2
    if plus:
        return c1 * (at(1) - at(0)) + c2 * (at(2) - at(-1))
    return c1 * (at(0) - at(-1)) + c2 * (at(1) - at(-2))


def velocity_2d(vx, vz, sxx, szz, sxz, bdt, inv_h, c1, c2, G, Nz, Nx, order2):
    rx = ((0, Nz), (0, Nx - 1))
    rz = ((0, Nz - 1), (0, Nx))
    _view(vx, G, rx, (0, 0))[...] += bdt * inv_h * (_diff(sxx, G, rx, 1, True, c1, c2) + _diff(sxz, G, rx, 0, False, c1, c2))
    _view(vz, G, rz, (0, 0))[...] += bdt * inv_h * (_diff(sxz, G, rz, 1, False, c1, c2) + _diff(szz, G, rz, 0, True, c1, c2))


def integrate(u, v, dt, lo0, n0, lo1, n1, lo2, n2):
    block = (slice(lo0, lo0 + n0), slice(lo1, lo1 + n1), slice(lo2, lo2 + n2))
    u[block] += dt * v[block]


def stress_2d(vx, vz, sxx, szz, sxz, dt_lam, dt_mu, inv_h, ax1, ax2, az1, az2, bx1, bx2, bz1, bz2, G, Nz, Nx, order2):
    rn = ((0, Nz), (0, Nx))
    rs = ((0, Nz - 1), (0, Nx - 1))
    exx = inv_h * _diff(vx, G, rn, 1, False, ax1, ax2)
    ezz = inv_h * _diff(vz, G, rn, 0, False, az1, az2)
    _view(sxx, G, rn, (0, 0))[...] += (dt_lam + 2 * dt_mu) * exx + dt_lam * ezz
    _view(szz, G, rn, (0, 0))[...] += dt_lam * exx + (dt_lam + 2 * dt_mu) * ezz
    _view(sxz, G, rs, (0, 0))[...] += dt_mu * inv_h * (_diff(vx, G, rs, 0, True, bz1, bz2) + _diff(vz, G, rs, 1, True, bx1, bx2))


def velocity_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, bdt, inv_h, c1, c2, G, Nz, Ny, Nx, order2=False):
    Z, Y, X = 0, 1, 2
    r = {"x": ((0, Nz), (0, Ny), (0, Nx - 1)), "y": ((0, Nz), (0, Ny - 1), (0, Nx)), "z": ((0, Nz - 1), (0, Ny), (0, Nx))}
    d = {
        "x": _diff(sxx, G, r["x"], X, True, c1, c2) + _diff(sxy, G, r["x"], Y, False, c1, c2) + _diff(sxz, G, r["x"], Z, False, c1, c2),
        "y": _diff(sxy, G, r["y"], X, False, c1, c2) + _diff(syy, G, r["y"], Y, True, c1, c2) + _diff(syz, G, r["y"], Z, False, c1, c2),
        "z": _diff(sxz, G, r["z"], X, False, c1, c2) + _diff(syz, G, r["z"], Y, False, c1, c2) + _diff(szz, G, r["z"], Z, True, c1, c2),
    }
    for c, v in (("x", vx), ("y", vy), ("z", vz)):
        _view(v, G, r[c], (0, 0, 0))[...] += bdt * inv_h * d[c]


def stress_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, dt_lam, dt_mu, inv_h,
              ax1, ax2, ay1, ay2, az1, az2, bx1, bx2, by1, by2, bz1, bz2, G, Nz, Ny, Nx, order2=False):
    Z, Y, X = 0, 1, 2
    rn = ((0, Nz), (0, Ny), (0, Nx))
    exx = inv_h * _diff(vx, G, rn, X, False, ax1, ax2)
    eyy = inv_h * _diff(vy, G, rn, Y, False, ay1, ay2)
    ezz = inv_h * _diff(vz, G, rn, Z, False, az1, az2)
    tr = dt_lam * (exx + eyy + ezz)
    for s, e in ((sxx, exx), (syy, eyy), (szz, ezz)):
        _view(s, G, rn, (0, 0, 0))[...] += tr + 2 * dt_mu * e
    rxy = ((0, Nz), (0, Ny - 1), (0, Nx - 1))
    rxz = ((0, Nz - 1), (0, Ny), (0, Nx - 1))
    ryz = ((0, Nz - 1), (0, Ny - 1), (0, Nx))
    _view(sxy, G, rxy, (0, 0, 0))[...] += dt_mu * inv_h * (_diff(vx, G, rxy, Y, True, by1, by2) + _diff(vy, G, rxy, X, True, bx1, bx2))
    _view(sxz, G, rxz, (0, 0, 0))[...] += dt_mu * inv_h * (_diff(vx, G, rxz, Z, True, bz1, bz2) + _diff(vz, G, rxz, X, True, bx1, bx2))
    _view(syz, G, ryz, (0, 0, 0))[...] += dt_mu * inv_h * (_diff(vy, G, ryz, Z, True, bz1, bz2) + _diff(vz, G, ryz, Y, True, by1, by2))


def pml_memory(src, psi, b, a, c1, c2, inv_h, forward, axis, lo0, lo1, lo2):
    lo = (lo0, lo1, lo2)

    def at(d):
        return src[tuple(slice(lo[q] + (d if q == axis else 0), lo[q] + psi.shape[q] + (d if q == axis else 0))
                         for q in range(3))]
    shape = [1, 1, 1]
    shape[axis] = -1
    c1, c2, b, a = (np.reshape(v, shape) for v in (c1, c2, b, a))
    s = 0 if forward else -1
    d = c1 * (at(s + 1) - at(s)) + c2 * (at(s + 2) - at(s - 1))
    psi[...] = b * psi + a * inv_h * d


def pml_add(target, psi, scale, lo0, lo1, lo2):
    target[lo0:lo0 + psi.shape[0], lo1:lo1 + psi.shape[1], lo2:lo2 + psi.shape[2]] += scale * psi


def velocity_2d_var(vx, vz, sxx, szz, sxz, bx, bz, dt, inv_h, c1, c2, G, Nz, Nx):
    rx = ((0, Nz), (0, Nx - 1))
    rz = ((0, Nz - 1), (0, Nx))
    _view(vx, G, rx, (0, 0))[...] += dt * inv_h * _view(bx, G, rx, (0, 0)) * (
        _diff(sxx, G, rx, 1, True, c1, c2) + _diff(sxz, G, rx, 0, False, c1, c2))
    _view(vz, G, rz, (0, 0))[...] += dt * inv_h * _view(bz, G, rz, (0, 0)) * (
        _diff(sxz, G, rz, 1, False, c1, c2) + _diff(szz, G, rz, 0, True, c1, c2))


def stress_2d_var(vx, vz, sxx, szz, sxz, lam, mu_n, mu_s, dt, inv_h, ax1, ax2, az1, az2, bx1, bx2, bz1, bz2, G, Nz, Nx):
    rn = ((0, Nz), (0, Nx))
    rs = ((0, Nz - 1), (0, Nx - 1))
    exx = inv_h * _diff(vx, G, rn, 1, False, ax1, ax2)
    ezz = inv_h * _diff(vz, G, rn, 0, False, az1, az2)
    dl, d2m = dt * _view(lam, G, rn, (0, 0)), 2 * dt * _view(mu_n, G, rn, (0, 0))
    _view(sxx, G, rn, (0, 0))[...] += (dl + d2m) * exx + dl * ezz
    _view(szz, G, rn, (0, 0))[...] += dl * exx + (dl + d2m) * ezz
    _view(sxz, G, rs, (0, 0))[...] += dt * inv_h * _view(mu_s, G, rs, (0, 0)) * (
        _diff(vx, G, rs, 0, True, bz1, bz2) + _diff(vz, G, rs, 1, True, bx1, bx2))


# ---- the edge rules (twin of fdm/_edges.py, written from fdm.grid's docstring) -----------------
@dataclass
class EdgeState:
    """One step's condition on one edge, in the codes of fdm._edges."""

    axis: str
    side: int
    normal: int
    tangential: int
    tangential_axes: tuple
    vn: float = 0.0    # prescribed normal velocity at t^{n+1/2} [m/s]
    un: float = 0.0    # prescribed normal displacement at t^{n+1} [m]
    vt: float = 0.0
    ut: float = 0.0
    drive_axis: str = "z"
    traction: np.ndarray | None = None       # normal load s_nn on the plane (other axes' array shape) [Pa]
    traction_rate: np.ndarray | None = None  # its rate [Pa/s]


def edge_states(grid, edges: list, modes: np.ndarray, vals: np.ndarray, plane: np.ndarray | None = None) -> list:
    """EdgeStates of one step from the kernels' modes [edges, 2], vals [edges, 4] and loads
    (plane[e, 2:4] as in fdm._edges, or None)."""
    out = []
    for e, (axis, side) in enumerate(edges):
        others = tuple(a for a in grid.axes if a != axis)
        shape = tuple(grid.shape[grid.axis_index[b]] for b in others)
        load = rate = None
        if plane is not None:
            load = plane[e, 2, :1 if grid.dim == 2 else shape[0], :shape[-1]].reshape(shape)
            rate = plane[e, 3, :1 if grid.dim == 2 else shape[0], :shape[-1]].reshape(shape)
        out.append(EdgeState(axis, side, int(modes[e, 0]), int(modes[e, 1]), others, vn=vals[e, 0] / 2,
                             un=vals[e, 1] / 2, vt=vals[e, 2], ut=vals[e, 3], drive_axis="z" if axis != "z" else "x",
                             traction=load, traction_rate=rate))
    return out


def _sl(grid, axis, index, valid_other=True):
    """Array slice: `index` along `axis`, valid nodes (or everything) along the others."""
    return tuple(index if a == axis else (slice(G, G + grid.n[a]) if valid_other else slice(None)) for a in grid.axes)


def _plane(grid, axis, side):
    return G if side == 0 else G + grid.n[axis] - 1


def _mirror_pairs(grid, axis, side, half):
    """[(ghost index, interior index)] for ghost levels 1..G along axis (array indices)."""
    N = grid.n[axis]
    if side == 0:
        return [(G - m, G + m - 1) if half else (G - m, G + m) for m in range(1, G + 1)]
    p = G + N - 1
    return [(p + m - 1, p - m) if half else (p + m, p - m) for m in range(1, G + 1)]


def _image(grid, f, axis, side, half, parity, offset=0.0):
    for ghost, src in _mirror_pairs(grid, axis, side, half):
        f[_sl(grid, axis, ghost, False)] = offset + parity * f[_sl(grid, axis, src, False)]


def velocity_bc(grid, F: dict, edges: list, lam, mu, dt: float) -> None:
    """Velocity ghosts and prescribed values after the velocity update."""
    for e in edges:
        vn, un = VELOCITY_NAME[e.axis], DISPLACEMENT_NAME[e.axis]
        if e.normal in (VELOCITY, MIRROR):
            _image(grid, F[vn], e.axis, e.side, True, -1.0, 2.0 * e.vn)
            if un in F:
                _image(grid, F[un], e.axis, e.side, True, -1.0, 2.0 * e.un)
        for t in e.tangential_axes:
            vt, ut = VELOCITY_NAME[t], DISPLACEMENT_NAME[t]
            p = _plane(grid, e.axis, e.side)
            if e.tangential == MIRROR:
                _image(grid, F[vt], e.axis, e.side, False, 1.0)
                if ut in F:
                    _image(grid, F[ut], e.axis, e.side, False, 1.0)
            elif e.tangential == VELOCITY:
                value_v = e.vt if t == e.drive_axis else 0.0
                value_u = e.ut if t == e.drive_axis else 0.0
                F[vt][_sl(grid, e.axis, p, False)] = value_v
                _image(grid, F[vt], e.axis, e.side, False, -1.0, 2.0 * value_v)
                if ut in F:
                    F[ut][_sl(grid, e.axis, p, False)] = value_u
                    _image(grid, F[ut], e.axis, e.side, False, -1.0, 2.0 * value_u)
    free = {(e.axis, e.side) for e in edges if e.normal == TRACTION}
    for e in edges:
        if e.normal == TRACTION:
            _free_normal_ghost(grid, F, e, free, lam, mu, dt)


def _free_normal_ghost(grid, F, e, free, lam, mu, dt):
    a, h = e.axis, grid.h
    p = _plane(grid, a, e.side)
    # divergence along the other axes at the plane nodes, and how many free planes meet there
    K = np.zeros(tuple(grid.n[b] for b in grid.axes if b != a))
    n_free = np.ones_like(K)
    others = [b for b in grid.axes if b != a]
    for b in others:
        on_free = np.zeros(grid.n[b], dtype=bool)
        on_free[0] = (b, 0) in free
        on_free[-1] = (b, 1) in free
        shape = [1] * len(others)
        shape[others.index(b)] = -1
        on_free = on_free.reshape(shape)
        n_free = n_free + on_free
        K = K + np.where(on_free, 0.0, _d_minus_at_plane(grid, F[VELOCITY_NAME[b]], a, p, b))
    if np.ndim(lam):  # layered media: the local Lame constants on the plane
        lam, mu = lam[_sl(grid, a, p)], mu[_sl(grid, a, p)]
    e_n = -lam * K / (2 * mu + n_free * lam)
    if e.traction_rate is not None:
        e_n = e_n + e.traction_rate[tuple(slice(G, G + grid.n[b]) for b in others)] / (2 * mu + n_free * lam)
    vel = F[VELOCITY_NAME[a]]
    (g1, s1), (g2, s2) = _mirror_pairs(grid, a, e.side, True)
    sign = -1.0 if e.side == 0 else 1.0
    vel[_sl(grid, a, g1)] = vel[_sl(grid, a, s1)] + sign * h * e_n
    vel[_sl(grid, a, g2)] = vel[_sl(grid, a, s2)]
    if DISPLACEMENT_NAME[a] in F:
        for g in (g1, g2):
            F[DISPLACEMENT_NAME[a]][_sl(grid, a, g)] += dt * vel[_sl(grid, a, g)]


def _d_minus_at_plane(grid, v, a, p, b):
    """D-_b v (integer nodes along b, coefficients of the stress update) on the plane a = p."""
    k1, k2 = grid.coeffs[b]["int"]
    N = grid.n[b]

    def take(shift):
        return v[tuple(p if c == a else slice(G + shift, G + N + shift) if c == b else slice(G, G + grid.n[c])
                       for c in grid.axes)]

    shape = [1] * (grid.dim - 1)
    shape[[c for c in grid.axes if c != a].index(b)] = -1
    k1, k2 = k1.reshape(shape), k2.reshape(shape)
    return (k1 * (take(0) - take(-1)) + k2 * (take(1) - take(-2))) / grid.h


def stress_bc(grid, F: dict, edges: list) -> None:
    """Stress images after the stress update: odd where a traction is prescribed, even elsewhere."""
    for e in edges:
        snn = "s" + e.axis + e.axis
        if e.normal == TRACTION:
            load = 0.0 if e.traction is None else e.traction
            F[snn][_sl(grid, e.axis, _plane(grid, e.axis, e.side), False)] = load
            _image(grid, F[snn], e.axis, e.side, False, -1.0, 2.0 * load)
        else:
            _image(grid, F[snn], e.axis, e.side, False, 1.0)
        for t in e.tangential_axes:
            parity = 1.0 if e.tangential == VELOCITY else -1.0
            _image(grid, F[shear_name(e.axis, t)], e.axis, e.side, True, parity)


def surface_loads(plane: np.ndarray, slots: np.ndarray, T: np.ndarray, dt: float) -> None:
    """numpy twin of fdm._edges.surface_loads for one step: T [2, load] = the tractions at t^n and
    t^{n+1}; the loaded edges' planes take T^{n+1} and its rate (T^{n+1} - T^n)/dt (0 at dt = 0)."""
    plane[np.unique(slots[:, 0]), 2:4] = 0.0
    rate = (T[1] - T[0]) / dt if dt > 0 else np.zeros_like(T[1])
    np.add.at(plane, (slots[:, 0], 2, slots[:, 1], slots[:, 2]), T[1])
    np.add.at(plane, (slots[:, 0], 3, slots[:, 1], slots[:, 2]), rate)
