"""Staggered-grid velocity-stress updates (Virieux 1986; fourth order in space after Levander 1988).

All arrays are padded by G ghost layers on every side; a field's data index i sits at array index
i + G. Layout (2D arrays are (z, x), 3D arrays (z, y, x)); normal stresses at integer nodes,
velocity v_a half a cell along a, shear s_ab half a cell along a and b:

    D+_a f[i] = (c1 (f[i+1] - f[i]) + c2 (f[i+2] - f[i-1])) / h     (value at i + 1/2)
    D-_a f[i] = (c1 (f[i] - f[i-1]) + c2 (f[i+1] - f[i-2])) / h     (value at i - 1/2)

with (c1, c2) = (1, 0) at order 2 and (9/8, -1/24) at order 4. Velocity updates use one (c1, c2)
everywhere (stress ghosts are imaged); stress updates take per-index coefficient arrays so that
nodes next to a non-mirror boundary fall back to the order-2 stencil.

Over 300 lines: every stencil update of the FDM, 2D and 3D, lives in this one file, so that the
two-pass kernels and the blocked steppers inline the same row operations.
"""
from __future__ import annotations

import numba as nb
from numba import prange

from mpsfdm.shared.jit import kernel

GHOSTS = 2  # ghost layers on every side (fdm.grid.G); a compile-time constant of the row kernels


@nb.njit(inline="always")
def velocity_row_2d(vx, vz, sxx, szz, sxz, s, c1, c2, Nz, Nx, kk, order2):
    """Row kk of velocity_2d (s = dt/(rho h); order2: c2 is zero, its loads are skipped); also the
    row operation of the blocked stepper.
    Indices are offsets from the compile-time GHOSTS, so LLVM drops the negative-index checks and
    vectorises the row without building per-row views."""
    k = kk + GHOSTS
    o = GHOSTS
    if order2:
        for i in range(Nx - 1):
            vx[k, o + i] += s * (c1 * (sxx[k, o + 1 + i] - sxx[k, o + i]) + c1 * (sxz[k, o + i] - sxz[k - 1, o + i]))
    else:
        for i in range(Nx - 1):
            vx[k, o + i] += s * (c1 * (sxx[k, o + 1 + i] - sxx[k, o + i]) + c2 * (sxx[k, o + 2 + i] - sxx[k, o - 1 + i])
                                 + c1 * (sxz[k, o + i] - sxz[k - 1, o + i]) + c2 * (sxz[k + 1, o + i] - sxz[k - 2, o + i]))
    if kk < Nz - 1:
        if order2:
            for i in range(Nx):
                vz[k, o + i] += s * (c1 * (sxz[k, o + i] - sxz[k, o - 1 + i]) + c1 * (szz[k + 1, o + i] - szz[k, o + i]))
        else:
            for i in range(Nx):
                vz[k, o + i] += s * (c1 * (sxz[k, o + i] - sxz[k, o - 1 + i]) + c2 * (sxz[k, o + 1 + i] - sxz[k, o - 2 + i])
                                     + c1 * (szz[k + 1, o + i] - szz[k, o + i]) + c2 * (szz[k + 2, o + i] - szz[k - 1, o + i]))


@kernel(parallel=True, fastmath=False)
def velocity_2d(vx, vz, sxx, szz, sxz, bdt, inv_h, c1, c2, G, Nz, Nx, order2):
    """v += dt/rho div(sigma)  (Virieux 1986, eq. 5-6).

    vx[k, i+1/2] += dt/rho (D+_x sxx + D-_z sxz),  vz[k+1/2, i] += dt/rho (D-_x sxz + D+_z szz)
    row by row (velocity_row_2d).
    """
    if G != GHOSTS:
        raise ValueError("the 2D kernels are compiled for GHOSTS ghost layers")
    s = bdt * inv_h
    for kk in prange(Nz):
        velocity_row_2d(vx, vz, sxx, szz, sxz, s, c1, c2, Nz, Nx, kk, order2)


@nb.njit(inline="always")
def integrate_row(u, v, dt, lo, n):
    """u[lo:lo+n] += dt v[lo:lo+n] on one row (1D views): the displacement's one update rule, used by
    `integrate` and by the blocked steppers row by row."""
    for i in range(lo, lo + n):
        u[i] += dt * v[i]


@kernel(parallel=True, fastmath=False)
def integrate(u, v, dt, lo0, n0, lo1, n1, lo2, n2):
    """u += dt v on the block lo + [0, n) of 3D views (2D fields as (Nz, 1, Nx)): the displacement,
    kept only when a scene asks for it (snapshots or receivers)."""
    for a in prange(n0):
        for b in range(n1):
            integrate_row(u[lo0 + a, lo1 + b], v[lo0 + a, lo1 + b], dt, lo2, n2)


@nb.njit(inline="always")
def stress_row_2d(vx, vz, sxx, szz, sxz, dt_lam, dt_mu, inv_h, ax1, ax2, az1, az2, bx1, bx2, bz1, bz2,
                  Nz, Nx, kk, order2):
    """Row kk of stress_2d (order2: every second-neighbour coefficient is zero); also the row
    operation of the blocked stepper (indices as in velocity_row_2d)."""
    dt_l2m = dt_lam + (dt_mu + dt_mu)  # = dt (lam + 2 mu), in the fields' precision (no float64 literal)
    s = dt_mu * inv_h
    k = kk + GHOSTS
    o = GHOSTS
    a1z, a2z = az1[kk] * inv_h, az2[kk] * inv_h
    if order2:
        for i in range(Nx):
            exx = inv_h * (ax1[i] * (vx[k, o + i] - vx[k, o - 1 + i]))
            ezz = a1z * (vz[k, o + i] - vz[k - 1, o + i])
            sxx[k, o + i] += dt_l2m * exx + dt_lam * ezz
            szz[k, o + i] += dt_lam * exx + dt_l2m * ezz
    else:
        for i in range(Nx):
            exx = inv_h * (ax1[i] * (vx[k, o + i] - vx[k, o - 1 + i]) + ax2[i] * (vx[k, o + 1 + i] - vx[k, o - 2 + i]))
            ezz = a1z * (vz[k, o + i] - vz[k - 1, o + i]) + a2z * (vz[k + 1, o + i] - vz[k - 2, o + i])
            sxx[k, o + i] += dt_l2m * exx + dt_lam * ezz
            szz[k, o + i] += dt_lam * exx + dt_l2m * ezz
    if kk < Nz - 1:
        b1z, b2z = bz1[kk], bz2[kk]
        if order2:
            for i in range(Nx - 1):
                sxz[k, o + i] += s * (b1z * (vx[k + 1, o + i] - vx[k, o + i]) + bx1[i] * (vz[k, o + 1 + i] - vz[k, o + i]))
        else:
            for i in range(Nx - 1):
                sxz[k, o + i] += s * (b1z * (vx[k + 1, o + i] - vx[k, o + i]) + b2z * (vx[k + 2, o + i] - vx[k - 1, o + i])
                                      + bx1[i] * (vz[k, o + 1 + i] - vz[k, o + i]) + bx2[i] * (vz[k, o + 2 + i] - vz[k, o - 1 + i]))


@kernel(parallel=True, fastmath=False)
def stress_2d(vx, vz, sxx, szz, sxz, dt_lam, dt_mu, inv_h, ax1, ax2, az1, az2, bx1, bx2, bz1, bz2,
              G, Nz, Nx, order2):
    """sigma += dt C : grad v  (Virieux 1986, eqs. 7-9), per-index stencil coefficients (order2:
    every second-neighbour coefficient is zero).

    sxx += dt ((lam+2mu) exx + lam ezz), szz += dt (lam exx + (lam+2mu) ezz), exx = D-_x vx, ezz = D-_z vz
    sxz += dt mu (D+_z vx + D+_x vz); row by row (stress_row_2d).
    """
    if G != GHOSTS:
        raise ValueError("the 2D kernels are compiled for GHOSTS ghost layers")
    for kk in prange(Nz):
        stress_row_2d(vx, vz, sxx, szz, sxz, dt_lam, dt_mu, inv_h, ax1, ax2, az1, az2, bx1, bx2, bz1, bz2,
                      Nz, Nx, kk, order2)


@nb.njit(inline="always")
def _d(c1, c2, a1, a0, a2, am, i, order2):
    """c1 (a1 - a0) + c2 (a2 - am) at i: one staggered difference from four shifted row views;
    order2: c2 is zero and the outer pair is not read (half the loads of the 3D sweeps)."""
    if order2:
        return c1 * (a1[i] - a0[i])
    return c1 * (a1[i] - a0[i]) + c2 * (a2[i] - am[i])


@nb.njit(inline="always")
def _diff(f, k, j, i, dk, dj, di, c1, c2, order2):
    """c1 (f[p + d] - f[p]) + c2 (f[p + 2d] - f[p - d]) at p = (k, j, i), d = (dk, dj, di): D+ at p,
    or D- at p + d (order2: c2 is zero and the outer pair is not read). The steps are literals at
    every call, so after inlining the row loops index with constant offsets and vectorise."""
    if order2:
        return c1 * (f[k + dk, j + dj, i + di] - f[k, j, i])
    return c1 * (f[k + dk, j + dj, i + di] - f[k, j, i]) + c2 * (f[k + 2 * dk, j + 2 * dj, i + 2 * di] - f[k - dk, j - dj, i - di])


@nb.njit(inline="always")
def velocity_row_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, s, c1, c2, Nz, Ny, Nx, kk, jj, order2):
    """Row (kk, jj) of velocity_3d; also the row operation of the 3D wavefront stepper. The order is
    passed on as a literal, so that each form's loops carry no branch on it."""
    if order2:
        _velocity_row_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, s, c1, c2, Nz, Ny, Nx, kk, jj, True)
    else:
        _velocity_row_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, s, c1, c2, Nz, Ny, Nx, kk, jj, False)


@nb.njit(inline="always")
def _velocity_row_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, s, c1, c2, Nz, Ny, Nx, kk, jj, order2):
    """velocity_row_3d for one order. Indices are offsets from the compile-time GHOSTS (as in
    velocity_row_2d)."""
    k, j, o = kk + GHOSTS, jj + GHOSTS, GHOSTS
    for i in range(Nx - 1):
        vx[k, j, o + i] += s * (_diff(sxx, k, j, o + i, 0, 0, 1, c1, c2, order2) + _diff(sxy, k, j - 1, o + i, 0, 1, 0, c1, c2, order2)
                                + _diff(sxz, k - 1, j, o + i, 1, 0, 0, c1, c2, order2))
    if jj < Ny - 1:
        for i in range(Nx):
            vy[k, j, o + i] += s * (_diff(sxy, k, j, o + i - 1, 0, 0, 1, c1, c2, order2)
                                    + _diff(syy, k, j, o + i, 0, 1, 0, c1, c2, order2)
                                    + _diff(syz, k - 1, j, o + i, 1, 0, 0, c1, c2, order2))
    if kk < Nz - 1:
        for i in range(Nx):
            vz[k, j, o + i] += s * (_diff(sxz, k, j, o + i - 1, 0, 0, 1, c1, c2, order2)
                                    + _diff(syz, k, j - 1, o + i, 0, 1, 0, c1, c2, order2)
                                    + _diff(szz, k, j, o + i, 1, 0, 0, c1, c2, order2))


@kernel(parallel=True, fastmath=False)
def velocity_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, bdt, inv_h, c1, c2,
                G, Nz, Ny, Nx, order2):
    """3D v += dt/rho div(sigma) (Graves 1996 layout), row by row (velocity_row_3d):

    vx[k, j, i+1/2]: D+_x sxx + D-_y sxy + D-_z sxz;  vy[k, j+1/2, i]: D-_x sxy + D+_y syy + D-_z syz;
    vz[k+1/2, j, i]: D-_x sxz + D-_y syz + D+_z szz.
    """
    if G != GHOSTS:
        raise ValueError("the 3D kernels are compiled for GHOSTS ghost layers")
    s = bdt * inv_h
    for kk in prange(Nz):
        for jj in range(Ny):
            velocity_row_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, s, c1, c2, Nz, Ny, Nx, kk, jj, order2)


@nb.njit(inline="always")
def stress_row_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, dt_lam, dt_mu, inv_h,
                  ax1, ax2, ay1, ay2, az1, az2, bx1, bx2, by1, by2, bz1, bz2, Nz, Ny, Nx, kk, jj, order2):
    """Row (kk, jj) of stress_3d; also the row operation of the 3D wavefront stepper (the order
    passed on as a literal, as in velocity_row_3d)."""
    if order2:
        _stress_row_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, dt_lam, dt_mu, inv_h, ax1, ax2, ay1, ay2, az1, az2,
                       bx1, bx2, by1, by2, bz1, bz2, Nz, Ny, Nx, kk, jj, True)
    else:
        _stress_row_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, dt_lam, dt_mu, inv_h, ax1, ax2, ay1, ay2, az1, az2,
                       bx1, bx2, by1, by2, bz1, bz2, Nz, Ny, Nx, kk, jj, False)


@nb.njit(inline="always")
def _stress_row_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, dt_lam, dt_mu, inv_h,
                   ax1, ax2, ay1, ay2, az1, az2, bx1, bx2, by1, by2, bz1, bz2, Nz, Ny, Nx, kk, jj, order2):
    """stress_row_3d for one order."""
    l, m2 = dt_lam * inv_h, (dt_mu + dt_mu) * inv_h  # no float64 literal: float32 fields stay float32
    s = dt_mu * inv_h
    k, j, o = kk + GHOSTS, jj + GHOSTS, GHOSTS
    cy1, cy2, cz1, cz2 = ay1[jj], ay2[jj], az1[kk], az2[kk]
    for i in range(Nx):
        exx = _diff(vx, k, j, o + i - 1, 0, 0, 1, ax1[i], ax2[i], order2)
        eyy = _diff(vy, k, j - 1, o + i, 0, 1, 0, cy1, cy2, order2)
        ezz = _diff(vz, k - 1, j, o + i, 1, 0, 0, cz1, cz2, order2)
        tr = l * (exx + eyy + ezz)
        sxx[k, j, o + i] += tr + m2 * exx
        syy[k, j, o + i] += tr + m2 * eyy
        szz[k, j, o + i] += tr + m2 * ezz
    if jj < Ny - 1:
        d1, d2 = by1[jj], by2[jj]
        for i in range(Nx - 1):
            sxy[k, j, o + i] += s * (_diff(vx, k, j, o + i, 0, 1, 0, d1, d2, order2)
                                     + _diff(vy, k, j, o + i, 0, 0, 1, bx1[i], bx2[i], order2))
    if kk < Nz - 1:
        d1, d2 = bz1[kk], bz2[kk]
        for i in range(Nx - 1):
            sxz[k, j, o + i] += s * (_diff(vx, k, j, o + i, 1, 0, 0, d1, d2, order2)
                                     + _diff(vz, k, j, o + i, 0, 0, 1, bx1[i], bx2[i], order2))
    if jj < Ny - 1 and kk < Nz - 1:
        d1, d2, e1, e2 = bz1[kk], bz2[kk], by1[jj], by2[jj]
        for i in range(Nx):
            syz[k, j, o + i] += s * (_diff(vy, k, j, o + i, 1, 0, 0, d1, d2, order2)
                                     + _diff(vz, k, j, o + i, 0, 1, 0, e1, e2, order2))


@kernel(parallel=True, fastmath=False)
def stress_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, dt_lam, dt_mu, inv_h,
              ax1, ax2, ay1, ay2, az1, az2, bx1, bx2, by1, by2, bz1, bz2, G, Nz, Ny, Nx, order2):
    """3D sigma += dt C : grad v; a* coefficients at integer nodes, b* at half nodes, per axis; row
    by row (stress_row_3d)."""
    if G != GHOSTS:
        raise ValueError("the 3D kernels are compiled for GHOSTS ghost layers")
    for kk in prange(Nz):
        for jj in range(Ny):
            stress_row_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, dt_lam, dt_mu, inv_h, ax1, ax2, ay1, ay2, az1, az2,
                          bx1, bx2, by1, by2, bz1, bz2, Nz, Ny, Nx, kk, jj, order2)


@kernel(parallel=True, fastmath=False)
def pml_memory(src, psi, b, a, c1, c2, inv_h, forward, axis, lo0, lo1, lo2):
    """CPML memory update (Komatitsch & Martin 2007, eqs. 24-25 with kappa = 1) on one strip:

        psi = b psi + a D_axis src,   b = exp(-(d + alpha) dt),  a = d (b - 1) / (d + alpha)

    src is a 3D view (2D fields as (Nz, 1, Nx)); psi covers array indices lo + [0, psi.shape) per
    axis; b, a, c1, c2 run along `axis` over the strip. D is D+ (forward) or D- as in the updates.
    """
    n0, n1, n2 = psi.shape
    d0 = 1 if axis == 0 else 0
    d1 = 1 if axis == 1 else 0
    d2 = 1 if axis == 2 else 0
    f = 1 if forward else 0
    for m0 in prange(n0):
        k = lo0 + m0
        for m1 in range(n1):
            j = lo1 + m1
            for m2 in range(n2):
                i = lo2 + m2
                m = m0 * d0 + m1 * d1 + m2 * d2
                s = f - 1
                d = (c1[m] * (src[k + (s + 1) * d0, j + (s + 1) * d1, i + (s + 1) * d2] - src[k + s * d0, j + s * d1, i + s * d2])
                     + c2[m] * (src[k + (s + 2) * d0, j + (s + 2) * d1, i + (s + 2) * d2]
                                - src[k + (s - 1) * d0, j + (s - 1) * d1, i + (s - 1) * d2]))
                psi[m0, m1, m2] = b[m] * psi[m0, m1, m2] + a[m] * inv_h * d


@kernel(parallel=True, fastmath=False)
def pml_add(target, psi, scale, lo0, lo1, lo2):
    """target += scale psi on the strip psi covers (the CPML correction of one derivative)."""
    n0, n1, n2 = psi.shape
    for m0 in prange(n0):
        for m1 in range(n1):
            for m2 in range(n2):
                target[lo0 + m0, lo1 + m1, lo2 + m2] += scale * psi[m0, m1, m2]


# ---- heterogeneous media (scenes with layers): per-point coefficients ---------------------------
@kernel(parallel=True, fastmath=False)
def velocity_2d_var(vx, vz, sxx, szz, sxz, bx, bz, dt, inv_h, c1, c2, G, Nz, Nx):
    """velocity_2d with the buoyancy 1/rho per velocity point (bx at vx, bz at vz; arrays shaped
    like the fields), the density averaged arithmetically onto the staggered points (Graves 1996)."""
    s = dt * inv_h
    n = Nx - 1
    for kk in prange(Nz):
        k = kk + G
        v, bb = vx[k, G:G + n], bx[k, G:G + n]
        a0, a1, a2, am = sxx[k, G:G + n], sxx[k, G + 1:G + 1 + n], sxx[k, G + 2:G + 2 + n], sxx[k, G - 1:G - 1 + n]
        b0, bm, bp, bmm = sxz[k, G:G + n], sxz[k - 1, G:G + n], sxz[k + 1, G:G + n], sxz[k - 2, G:G + n]
        for i in range(n):
            v[i] += s * bb[i] * (_d(c1, c2, a1, a0, a2, am, i, False) + _d(c1, c2, b0, bm, bp, bmm, i, False))
        if kk < Nz - 1:
            w, bb = vz[k, G:G + Nx], bz[k, G:G + Nx]
            d0, dm, dp, dmm = sxz[k, G:G + Nx], sxz[k, G - 1:G - 1 + Nx], sxz[k, G + 1:G + 1 + Nx], sxz[k, G - 2:G - 2 + Nx]
            e0, e1, e2, em = szz[k, G:G + Nx], szz[k + 1, G:G + Nx], szz[k + 2, G:G + Nx], szz[k - 1, G:G + Nx]
            for i in range(Nx):
                w[i] += s * bb[i] * (_d(c1, c2, d0, dm, dp, dmm, i, False) + _d(c1, c2, e1, e0, e2, em, i, False))


@kernel(parallel=True, fastmath=False)
def stress_2d_var(vx, vz, sxx, szz, sxz, lam, mu_n, mu_s, dt, inv_h, ax1, ax2, az1, az2, bx1, bx2, bz1, bz2,
                  G, Nz, Nx):
    """stress_2d with lam, mu per normal-stress node and mu_s per shear node (the harmonic mean of
    the four surrounding nodes, Graves 1996), arrays shaped like the fields."""
    n = Nx - 1
    for kk in prange(Nz):
        k = kk + G
        a1z, a2z = az1[kk] * inv_h, az2[kk] * inv_h
        p, q, lk, mk = sxx[k, G:G + Nx], szz[k, G:G + Nx], lam[k, G:G + Nx], mu_n[k, G:G + Nx]
        x0, xm, xp, xmm = vx[k, G:G + Nx], vx[k, G - 1:G - 1 + Nx], vx[k, G + 1:G + 1 + Nx], vx[k, G - 2:G - 2 + Nx]
        z0, zm, zp, zmm = vz[k, G:G + Nx], vz[k - 1, G:G + Nx], vz[k + 1, G:G + Nx], vz[k - 2, G:G + Nx]
        for i in range(Nx):
            exx = inv_h * (ax1[i] * (x0[i] - xm[i]) + ax2[i] * (xp[i] - xmm[i]))
            ezz = _d(a1z, a2z, z0, zm, zp, zmm, i, False)
            dl, d2m = dt * lk[i], 2.0 * dt * mk[i]
            p[i] += (dl + d2m) * exx + dl * ezz
            q[i] += dl * exx + (dl + d2m) * ezz
        if kk < Nz - 1:
            b1z, b2z = bz1[kk], bz2[kk]
            r, ms = sxz[k, G:G + n], mu_s[k, G:G + n]
            u0, u1, u2, um = vx[k, G:G + n], vx[k + 1, G:G + n], vx[k + 2, G:G + n], vx[k - 1, G:G + n]
            w0, w1, w2, wm = vz[k, G:G + n], vz[k, G + 1:G + 1 + n], vz[k, G + 2:G + 2 + n], vz[k, G - 1:G - 1 + n]
            for i in range(n):
                r[i] += dt * ms[i] * inv_h * (_d(b1z, b2z, u1, u0, u2, um, i, False) + bx1[i] * (w1[i] - w0[i]) + bx2[i] * (w2[i] - wm[i]))
