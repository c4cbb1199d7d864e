"""Staggered-grid velocity-stress updates (Virieux 1986; fourth order in space after Levander 1988).

All arrays are padded by G ghost layers on every side; a field's data index i sits at array index
i + G. Layout (2D arrays are (z, x), 3D arrays (z, y, x)); normal stresses at integer nodes,
velocity v_a half a cell along a, shear s_ab half a cell along a and b:

    D+_a f[i] = (c1 (f[i+1] - f[i]) + c2 (f[i+2] - f[i-1])) / h     (value at i + 1/2)
    D-_a f[i] = (c1 (f[i] - f[i-1]) + c2 (f[i+1] - f[i-2])) / h     (value at i - 1/2)

with (c1, c2) = (1, 0) at order 2 and (9/8, -1/24) at order 4. Velocity updates use one (c1, c2)
everywhere (stress ghosts are imaged); stress updates take per-index coefficient arrays so that
nodes next to a non-mirror boundary fall back to the order-2 stencil.
"""
from __future__ import annotations

import numba as nb
from numba import prange


@nb.njit(parallel=True, cache=True, fastmath=False)
def velocity_2d(vx, vz, sxx, szz, sxz, bdt, inv_h, c1, c2, G, Nz, Nx):
    """v += dt/rho div(sigma)  (Virieux 1986, eq. 5-6).

    vx[k, i+1/2] += dt/rho (D+_x sxx + D-_z sxz),  vz[k+1/2, i] += dt/rho (D-_x sxz + D+_z szz)
    Rows are taken as 1D views once per k so that the inner loops are unit-stride streams.
    """
    s = bdt * inv_h
    for kk in prange(Nz):
        k = kk + G
        vxk, sxxk = vx[k], sxx[k]
        sxz_k, sxz_m, sxz_p, sxz_mm = sxz[k], sxz[k - 1], sxz[k + 1], sxz[k - 2]
        for ii in range(Nx - 1):
            i = ii + G
            dsxx = c1 * (sxxk[i + 1] - sxxk[i]) + c2 * (sxxk[i + 2] - sxxk[i - 1])
            dsxz = c1 * (sxz_k[i] - sxz_m[i]) + c2 * (sxz_p[i] - sxz_mm[i])
            vxk[i] += s * (dsxx + dsxz)
        if kk < Nz - 1:
            vzk = vz[k]
            szz_k, szz_p, szz_pp, szz_m = szz[k], szz[k + 1], szz[k + 2], szz[k - 1]
            for ii in range(Nx):
                i = ii + G
                dsxz = c1 * (sxz_k[i] - sxz_k[i - 1]) + c2 * (sxz_k[i + 1] - sxz_k[i - 2])
                dszz = c1 * (szz_p[i] - szz_k[i]) + c2 * (szz_pp[i] - szz_m[i])
                vzk[i] += s * (dsxz + dszz)


@nb.njit(parallel=True, cache=True, fastmath=False)
def integrate(u, v, dt, lo0, n0, lo1, n1, lo2, n2):
    """u += dt v on the block lo + [0, n) of 3D views (2D fields as (Nz, 1, Nx)): the displacement,
    kept only when a scene asks for it (snapshots or receivers)."""
    for a in prange(n0):
        for b in range(n1):
            for c in range(n2):
                u[lo0 + a, lo1 + b, lo2 + c] += dt * v[lo0 + a, lo1 + b, lo2 + c]


@nb.njit(parallel=True, cache=True, fastmath=False)
def stress_2d(vx, vz, sxx, szz, sxz, dt_lam, dt_mu, inv_h, ax1, ax2, az1, az2, bx1, bx2, bz1, bz2,
              G, Nz, Nx):
    """sigma += dt C : grad v  (Virieux 1986, eqs. 7-9), per-index stencil coefficients.

    sxx += dt ((lam+2mu) exx + lam ezz), szz += dt (lam exx + (lam+2mu) ezz), exx = D-_x vx, ezz = D-_z vz
    sxz += dt mu (D+_z vx + D+_x vz)
    """
    dt_l2m = dt_lam + 2.0 * dt_mu
    s = dt_mu * inv_h
    for kk in prange(Nz):
        k = kk + G
        a1z, a2z = az1[kk] * inv_h, az2[kk] * inv_h
        vxk, vzk, vz_m, vz_p, vz_mm = vx[k], vz[k], vz[k - 1], vz[k + 1], vz[k - 2]
        sxxk, szzk = sxx[k], szz[k]
        for ii in range(Nx):
            i = ii + G
            exx = inv_h * (ax1[ii] * (vxk[i] - vxk[i - 1]) + ax2[ii] * (vxk[i + 1] - vxk[i - 2]))
            ezz = a1z * (vzk[i] - vz_m[i]) + a2z * (vz_p[i] - vz_mm[i])
            sxxk[i] += dt_l2m * exx + dt_lam * ezz
            szzk[i] += dt_lam * exx + dt_l2m * ezz
        if kk < Nz - 1:
            b1z, b2z = bz1[kk], bz2[kk]
            vx_p, vx_pp, vx_m = vx[k + 1], vx[k + 2], vx[k - 1]
            sxzk = sxz[k]
            for ii in range(Nx - 1):
                i = ii + G
                dvx = b1z * (vx_p[i] - vxk[i]) + b2z * (vx_pp[i] - vx_m[i])
                dvz = bx1[ii] * (vzk[i + 1] - vzk[i]) + bx2[ii] * (vzk[i + 2] - vzk[i - 1])
                sxzk[i] += s * (dvx + dvz)


@nb.njit(parallel=True, cache=True, fastmath=False)
def velocity_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, bdt, inv_h, c1, c2,
                G, Nz, Ny, Nx):
    """3D v += dt/rho div(sigma) (Graves 1996 layout).

    vx[k, j, i+1/2]: D+_x sxx + D-_y sxy + D-_z sxz;  vy[k, j+1/2, i]: D-_x sxy + D+_y syy + D-_z syz;
    vz[k+1/2, j, i]: D-_x sxz + D-_y syz + D+_z szz
    """
    for kk in prange(Nz):
        k = kk + G
        for jj in range(Ny):
            j = jj + G
            for ii in range(Nx - 1):
                i = ii + G
                d = (c1 * (sxx[k, j, i + 1] - sxx[k, j, i]) + c2 * (sxx[k, j, i + 2] - sxx[k, j, i - 1])
                     + c1 * (sxy[k, j, i] - sxy[k, j - 1, i]) + c2 * (sxy[k, j + 1, i] - sxy[k, j - 2, i])
                     + c1 * (sxz[k, j, i] - sxz[k - 1, j, i]) + c2 * (sxz[k + 1, j, i] - sxz[k - 2, j, i]))
                vx[k, j, i] += bdt * inv_h * d
            if jj < Ny - 1:
                for ii in range(Nx):
                    i = ii + G
                    d = (c1 * (sxy[k, j, i] - sxy[k, j, i - 1]) + c2 * (sxy[k, j, i + 1] - sxy[k, j, i - 2])
                         + c1 * (syy[k, j + 1, i] - syy[k, j, i]) + c2 * (syy[k, j + 2, i] - syy[k, j - 1, i])
                         + c1 * (syz[k, j, i] - syz[k - 1, j, i]) + c2 * (syz[k + 1, j, i] - syz[k - 2, j, i]))
                    vy[k, j, i] += bdt * inv_h * d
            if kk < Nz - 1:
                for ii in range(Nx):
                    i = ii + G
                    d = (c1 * (sxz[k, j, i] - sxz[k, j, i - 1]) + c2 * (sxz[k, j, i + 1] - sxz[k, j, i - 2])
                         + c1 * (syz[k, j, i] - syz[k, j - 1, i]) + c2 * (syz[k, j + 1, i] - syz[k, j - 2, i])
                         + c1 * (szz[k + 1, j, i] - szz[k, j, i]) + c2 * (szz[k + 2, j, i] - szz[k - 1, j, i]))
                    vz[k, j, i] += bdt * inv_h * d


@nb.njit(parallel=True, cache=True, fastmath=False)
def stress_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, dt_lam, dt_mu, inv_h,
              ax1, ax2, ay1, ay2, az1, az2, bx1, bx2, by1, by2, bz1, bz2, G, Nz, Ny, Nx):
    """3D sigma += dt C : grad v; a* coefficients at integer nodes, b* at half nodes, per axis."""
    dt_l2m = dt_lam + 2.0 * dt_mu
    for kk in prange(Nz):
        k = kk + G
        for jj in range(Ny):
            j = jj + G
            for ii in range(Nx):
                i = ii + G
                exx = ax1[ii] * (vx[k, j, i] - vx[k, j, i - 1]) + ax2[ii] * (vx[k, j, i + 1] - vx[k, j, i - 2])
                eyy = ay1[jj] * (vy[k, j, i] - vy[k, j - 1, i]) + ay2[jj] * (vy[k, j + 1, i] - vy[k, j - 2, i])
                ezz = az1[kk] * (vz[k, j, i] - vz[k - 1, j, i]) + az2[kk] * (vz[k + 1, j, i] - vz[k - 2, j, i])
                tr = dt_lam * inv_h * (exx + eyy + ezz)
                sxx[k, j, i] += tr + 2.0 * dt_mu * inv_h * exx
                syy[k, j, i] += tr + 2.0 * dt_mu * inv_h * eyy
                szz[k, j, i] += tr + 2.0 * dt_mu * inv_h * ezz
                if ii < Nx - 1 and jj < Ny - 1:
                    d = (by1[jj] * (vx[k, j + 1, i] - vx[k, j, i]) + by2[jj] * (vx[k, j + 2, i] - vx[k, j - 1, i])
                         + bx1[ii] * (vy[k, j, i + 1] - vy[k, j, i]) + bx2[ii] * (vy[k, j, i + 2] - vy[k, j, i - 1]))
                    sxy[k, j, i] += dt_mu * inv_h * d
                if ii < Nx - 1 and kk < Nz - 1:
                    d = (bz1[kk] * (vx[k + 1, j, i] - vx[k, j, i]) + bz2[kk] * (vx[k + 2, j, i] - vx[k - 1, j, i])
                         + bx1[ii] * (vz[k, j, i + 1] - vz[k, j, i]) + bx2[ii] * (vz[k, j, i + 2] - vz[k, j, i - 1]))
                    sxz[k, j, i] += dt_mu * inv_h * d
                if jj < Ny - 1 and kk < Nz - 1:
                    d = (bz1[kk] * (vy[k + 1, j, i] - vy[k, j, i]) + bz2[kk] * (vy[k + 2, j, i] - vy[k - 1, j, i])
                         + by1[jj] * (vz[k, j + 1, i] - vz[k, j, i]) + by2[jj] * (vz[k, j + 2, i] - vz[k, j - 1, i]))
                    syz[k, j, i] += dt_mu * inv_h * d


@nb.njit(parallel=True, cache=True, fastmath=False)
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


@nb.njit(parallel=True, cache=True, fastmath=False)
def pml_add(target, psi, scale, lo0, lo1, lo2):
    """target += scale psi on the strip psi covers (the CPML correction of one derivative)."""
    n0, n1, n2 = psi.shape
    for m0 in prange(n0):
        for m1 in range(n1):
            for m2 in range(n2):
                target[lo0 + m0, lo1 + m1, lo2 + m2] += scale * psi[m0, m1, m2]


# ---- heterogeneous media (scenes with layers): per-point coefficients ---------------------------
@nb.njit(parallel=True, cache=True, fastmath=False)
def velocity_2d_var(vx, vz, sxx, szz, sxz, bx, bz, dt, inv_h, c1, c2, G, Nz, Nx):
    """velocity_2d with the buoyancy 1/rho per velocity point (bx at vx, bz at vz; arrays shaped
    like the fields), the density averaged arithmetically onto the staggered points (Graves 1996)."""
    s = dt * inv_h
    for kk in prange(Nz):
        k = kk + G
        vxk, sxxk, bxk = vx[k], sxx[k], bx[k]
        sxz_k, sxz_m, sxz_p, sxz_mm = sxz[k], sxz[k - 1], sxz[k + 1], sxz[k - 2]
        for ii in range(Nx - 1):
            i = ii + G
            dsxx = c1 * (sxxk[i + 1] - sxxk[i]) + c2 * (sxxk[i + 2] - sxxk[i - 1])
            dsxz = c1 * (sxz_k[i] - sxz_m[i]) + c2 * (sxz_p[i] - sxz_mm[i])
            vxk[i] += s * bxk[i] * (dsxx + dsxz)
        if kk < Nz - 1:
            vzk, bzk = vz[k], bz[k]
            szz_k, szz_p, szz_pp, szz_m = szz[k], szz[k + 1], szz[k + 2], szz[k - 1]
            for ii in range(Nx):
                i = ii + G
                dsxz = c1 * (sxz_k[i] - sxz_k[i - 1]) + c2 * (sxz_k[i + 1] - sxz_k[i - 2])
                dszz = c1 * (szz_p[i] - szz_k[i]) + c2 * (szz_pp[i] - szz_m[i])
                vzk[i] += s * bzk[i] * (dsxz + dszz)


@nb.njit(parallel=True, cache=True, fastmath=False)
def stress_2d_var(vx, vz, sxx, szz, sxz, lam, mu_n, mu_s, dt, inv_h, ax1, ax2, az1, az2, bx1, bx2, bz1, bz2,
                  G, Nz, Nx):
    """stress_2d with lam, mu per normal-stress node and mu_s per shear node (the harmonic mean of
    the four surrounding nodes, Graves 1996), arrays shaped like the fields."""
    for kk in prange(Nz):
        k = kk + G
        a1z, a2z = az1[kk] * inv_h, az2[kk] * inv_h
        vxk, vzk, vz_m, vz_p, vz_mm = vx[k], vz[k], vz[k - 1], vz[k + 1], vz[k - 2]
        sxxk, szzk, lamk, muk = sxx[k], szz[k], lam[k], mu_n[k]
        for ii in range(Nx):
            i = ii + G
            exx = inv_h * (ax1[ii] * (vxk[i] - vxk[i - 1]) + ax2[ii] * (vxk[i + 1] - vxk[i - 2]))
            ezz = a1z * (vzk[i] - vz_m[i]) + a2z * (vz_p[i] - vz_mm[i])
            dl, d2m = dt * lamk[i], 2.0 * dt * muk[i]
            sxxk[i] += (dl + d2m) * exx + dl * ezz
            szzk[i] += dl * exx + (dl + d2m) * ezz
        if kk < Nz - 1:
            b1z, b2z = bz1[kk], bz2[kk]
            vx_p, vx_pp, vx_m = vx[k + 1], vx[k + 2], vx[k - 1]
            sxzk, msk = sxz[k], mu_s[k]
            for ii in range(Nx - 1):
                i = ii + G
                dvx = b1z * (vx_p[i] - vxk[i]) + b2z * (vx_pp[i] - vx_m[i])
                dvz = bx1[ii] * (vzk[i + 1] - vzk[i]) + bx2[ii] * (vzk[i + 2] - vzk[i - 1])
                sxzk[i] += dt * msk[i] * inv_h * (dvx + dvz)
