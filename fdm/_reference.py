"""Plain numpy twins of `fdm._kernels`, written for obviousness (same signatures, in place)."""
from __future__ import annotations

import numpy as np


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


def velocity_2d(vx, vz, sxx, szz, sxz, bdt, inv_h, c1, c2, G, Nz, Nx):
    rx = ((0, Nz), (0, Nx - 1))
    rz = ((0, Nz - 1), (0, Nx))
    _view(vx, G, rx, (0, 0))[...] += bdt * inv_h * (_diff(sxx, G, rx, 1, True, c1, c2) + _diff(sxz, G, rx, 0, False, c1, c2))
    _view(vz, G, rz, (0, 0))[...] += bdt * inv_h * (_diff(sxz, G, rz, 1, False, c1, c2) + _diff(szz, G, rz, 0, True, c1, c2))


def integrate(u, v, dt, lo0, n0, lo1, n1, lo2, n2):
    block = (slice(lo0, lo0 + n0), slice(lo1, lo1 + n1), slice(lo2, lo2 + n2))
    u[block] += dt * v[block]


def stress_2d(vx, vz, sxx, szz, sxz, dt_lam, dt_mu, inv_h, ax1, ax2, az1, az2, bx1, bx2, bz1, bz2, G, Nz, Nx):
    rn = ((0, Nz), (0, Nx))
    rs = ((0, Nz - 1), (0, Nx - 1))
    exx = inv_h * _diff(vx, G, rn, 1, False, ax1, ax2)
    ezz = inv_h * _diff(vz, G, rn, 0, False, az1, az2)
    _view(sxx, G, rn, (0, 0))[...] += (dt_lam + 2 * dt_mu) * exx + dt_lam * ezz
    _view(szz, G, rn, (0, 0))[...] += dt_lam * exx + (dt_lam + 2 * dt_mu) * ezz
    _view(sxz, G, rs, (0, 0))[...] += dt_mu * inv_h * (_diff(vx, G, rs, 0, True, bz1, bz2) + _diff(vz, G, rs, 1, True, bx1, bx2))


def velocity_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, bdt, inv_h, c1, c2, G, Nz, Ny, Nx):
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
              ax1, ax2, ay1, ay2, az1, az2, bx1, bx2, by1, by2, bz1, bz2, G, Nz, Ny, Nx):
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
