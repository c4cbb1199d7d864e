"""Temporally blocked 2D stepping: many leapfrog steps per call, each grid row loaded once per block.

The two-pass step (velocity sweep, stress sweep, boundary images) reads every field twice per
step from memory. Here the rows are cut into tiles a few hundred kB long; each tile advances
T steps (2T half-steps) while it sits in cache, its updated row range shrinking by L = order/2
rows per half-step on each inner side (the stencil radius); a second sweep fills the inverted
trapezoids around the tile seams (trapezoidal time skewing; Frigo & Strumpen 2005, Wonnacott
2000). Both sweeps run in parallel over tiles (seams) without races: tiles and seams touch
disjoint rows. Every row is updated once per half-step, in the same arithmetic as the two-pass
kernels (`velocity_row_2d`, `stress_row_2d`), so results are unchanged (tests/test_fdm.py).

Boundary conditions are those of `fdm.grid` (see its docstring), applied row by row on the x
edges and on whole rows at the z edges (only the first and last tile touch them), in the order
`Grid.velocity_bc` / `Grid.stress_bc` use: images on every edge, then traction-free ghosts.

Edge slots 0..3 are left, right, bottom, top; per step and edge `modes` holds the normal and
tangential condition codes and `vals` the offsets (2 vn, 2 un, vt, ut) in the fields' precision.
State S stacks vx, vz, sxx, szz, sxz[, ux, uz] on its first axis; rp = (dt/(rho h), c1, c2, dt lam,
dt mu, 1/h, dt) in the fields' precision, fp = (h, lam, mu, dt) in double, as the two-pass code has them.
"""
from __future__ import annotations

import numba as nb
from numba import prange

from ._kernels import stress_row_2d, velocity_row_2d

TRACTION, VELOCITY, MIRROR = 0, 1, 2


@nb.njit(cache=True)
def _x_velocity_images(S, has_u, modes, vals, G, Nx, r0, r1):
    """Velocity (and displacement) images about the x edges on rows [r0, r1)."""
    for side in range(2):
        nm, tm = modes[side, 0], modes[side, 1]
        p = G if side == 0 else G + Nx - 1
        for kk in range(r0, r1):
            k = kk + G
            if tm == VELOCITY:
                S[1, k, p] = vals[side, 2]
                if has_u:
                    S[6, k, p] = vals[side, 3]
            for m in range(1, G + 1):
                gh, sh = (G - m, G + m - 1) if side == 0 else (p + m - 1, p - m)
                gi, si = (G - m, G + m) if side == 0 else (p + m, p - m)
                if nm != TRACTION:
                    S[0, k, gh] = vals[side, 0] - S[0, k, sh]
                    if has_u:
                        S[5, k, gh] = vals[side, 1] - S[5, k, sh]
                if tm == MIRROR:
                    S[1, k, gi] = S[1, k, si]
                    if has_u:
                        S[6, k, gi] = S[6, k, si]
                elif tm == VELOCITY:
                    S[1, k, gi] = 2.0 * vals[side, 2] - S[1, k, si]
                    if has_u:
                        S[6, k, gi] = 2.0 * vals[side, 3] - S[6, k, si]


@nb.njit(cache=True)
def _z_velocity_images(S, has_u, modes, vals, G, Nz, side):
    """Velocity (and displacement) images about a z edge, whole rows (ghost columns included)."""
    e = 2 + side
    nm, tm = modes[e, 0], modes[e, 1]
    p = G if side == 0 else G + Nz - 1
    width = S.shape[2]
    if tm == VELOCITY:
        for i in range(width):
            S[0, p, i] = vals[e, 2]
            if has_u:
                S[5, p, i] = vals[e, 3]
    for m in range(1, G + 1):
        gh, sh = (G - m, G + m - 1) if side == 0 else (p + m - 1, p - m)
        gi, si = (G - m, G + m) if side == 0 else (p + m, p - m)
        for i in range(width):
            if nm != TRACTION:
                S[1, gh, i] = vals[e, 0] - S[1, sh, i]
                if has_u:
                    S[6, gh, i] = vals[e, 1] - S[6, sh, i]
            if tm == MIRROR:
                S[0, gi, i] = S[0, si, i]
                if has_u:
                    S[5, gi, i] = S[5, si, i]
            elif tm == VELOCITY:
                S[0, gi, i] = 2.0 * vals[e, 2] - S[0, si, i]
                if has_u:
                    S[5, gi, i] = 2.0 * vals[e, 3] - S[5, si, i]


@nb.njit(cache=True)
def _x_free_ghosts(S, has_u, modes, az1, az2, h, lam, mu, dt, G, Nz, Nx, r0, r1):
    """Traction-free ghost vx beyond the free x edges on rows [r0, r1): D_x vx = -lam K /
    (2 mu + |F| lam), K = D-_z vz unless the node also lies on a free z edge (Graves 1996, eq. 14)."""
    bottom_free, top_free = modes[2, 0] == TRACTION, modes[3, 0] == TRACTION
    for side in range(2):
        if modes[side, 0] != TRACTION:
            continue
        p = G if side == 0 else G + Nx - 1
        g1, s1, g2, s2 = (G - 1, G, G - 2, G + 1) if side == 0 else (p, p - 1, p + 1, p - 2)
        sign = -1.0 if side == 0 else 1.0
        for kk in range(r0, r1):
            k = kk + G
            on_free = (kk == 0 and bottom_free) or (kk == Nz - 1 and top_free)
            n_free = 1.0 + (1.0 if kk == 0 and bottom_free else 0.0) + (1.0 if kk == Nz - 1 and top_free else 0.0)
            K = 0.0
            if not on_free:
                K = (az1[kk] * (S[1, k, p] - S[1, k - 1, p]) + az2[kk] * (S[1, k + 1, p] - S[1, k - 2, p])) / h
            e_n = -lam * K / (2 * mu + n_free * lam)
            S[0, k, g1] = S[0, k, s1] + sign * h * e_n
            S[0, k, g2] = S[0, k, s2]
            if has_u:
                S[5, k, g1] += dt * S[0, k, g1]
                S[5, k, g2] += dt * S[0, k, g2]


@nb.njit(cache=True)
def _z_free_ghosts(S, has_u, modes, ax1, ax2, h, lam, mu, dt, G, Nz, Nx, side):
    """Traction-free ghost vz beyond a free z edge (see _x_free_ghosts), valid columns."""
    if modes[2 + side, 0] != TRACTION:
        return
    left_free, right_free = modes[0, 0] == TRACTION, modes[1, 0] == TRACTION
    p = G if side == 0 else G + Nz - 1
    g1, s1, g2, s2 = (G - 1, G, G - 2, G + 1) if side == 0 else (p, p - 1, p + 1, p - 2)
    sign = -1.0 if side == 0 else 1.0
    for i in range(Nx):
        on_free = (i == 0 and left_free) or (i == Nx - 1 and right_free)
        n_free = 1.0 + (1.0 if i == 0 and left_free else 0.0) + (1.0 if i == Nx - 1 and right_free else 0.0)
        K = 0.0
        if not on_free:
            c = G + i
            K = (ax1[i] * (S[0, p, c] - S[0, p, c - 1]) + ax2[i] * (S[0, p, c + 1] - S[0, p, c - 2])) / h
        e_n = -lam * K / (2 * mu + n_free * lam)
        S[1, g1, G + i] = S[1, s1, G + i] + sign * h * e_n
        S[1, g2, G + i] = S[1, s2, G + i]
        if has_u:
            S[6, g1, G + i] += dt * S[1, g1, G + i]
            S[6, g2, G + i] += dt * S[1, g2, G + i]


@nb.njit(cache=True)
def _x_stress_images(S, modes, G, Nx, r0, r1):
    """Stress images about the x edges on rows [r0, r1): odd sxx (zero on the plane) where the
    normal traction vanishes, even elsewhere; sxz even beside a tangential velocity, odd otherwise."""
    for side in range(2):
        nm, tm = modes[side, 0], modes[side, 1]
        p = G if side == 0 else G + Nx - 1
        parity = 1.0 if tm == VELOCITY else -1.0
        for kk in range(r0, r1):
            k = kk + G
            if nm == TRACTION:
                S[2, k, p] = 0.0
            for m in range(1, G + 1):
                gh, sh = (G - m, G + m - 1) if side == 0 else (p + m - 1, p - m)
                gi, si = (G - m, G + m) if side == 0 else (p + m, p - m)
                S[2, k, gi] = -S[2, k, si] if nm == TRACTION else S[2, k, si]
                S[4, k, gh] = parity * S[4, k, sh]


@nb.njit(cache=True)
def _z_stress_images(S, modes, G, Nz, side):
    """Stress images about a z edge on whole rows (see _x_stress_images)."""
    e = 2 + side
    nm, tm = modes[e, 0], modes[e, 1]
    p = G if side == 0 else G + Nz - 1
    parity = 1.0 if tm == VELOCITY else -1.0
    width = S.shape[2]
    if nm == TRACTION:
        for i in range(width):
            S[3, p, i] = 0.0
    for m in range(1, G + 1):
        gh, sh = (G - m, G + m - 1) if side == 0 else (p + m - 1, p - m)
        gi, si = (G - m, G + m) if side == 0 else (p + m, p - m)
        for i in range(width):
            S[3, gi, i] = -S[3, si, i] if nm == TRACTION else S[3, si, i]
            S[4, gh, i] = parity * S[4, sh, i]


@nb.njit(cache=True)
def _half_step(S, has_u, half, n, lo, hi, glo, ghi, bottom, top, modes, vals, fcomp, frow, fcol, famp,
               cx, cz, rp, fp, G, Nz, Nx):
    """Half-step `half` (1-based within the block; odd: velocity of step n, even: stress) on rows
    [lo, hi), traction-free ghosts on rows [glo, ghi), the z edges' conditions if bottom / top."""
    if half % 2 == 1:
        m, v = modes[n], vals[n]
        for kk in range(lo, hi):
            velocity_row_2d(S[0], S[1], S[2], S[3], S[4], rp[0], rp[1], rp[2], Nz, Nx, kk)
        for f in range(fcomp.shape[0]):
            if lo <= frow[f] - G < hi:
                S[fcomp[f], frow[f], fcol[f]] += famp[n, f]
        if has_u:
            dt = rp[6]
            for kk in range(lo, hi):
                k = kk + G
                for i in range(G, G + Nx - 1):
                    S[5, k, i] += dt * S[0, k, i]
                if kk < Nz - 1:
                    for i in range(G, G + Nx):
                        S[6, k, i] += dt * S[1, k, i]
        _x_velocity_images(S, has_u, m, v, G, Nx, lo, hi)
        if bottom:
            _z_velocity_images(S, has_u, m, v, G, Nz, 0)
        if top:
            _z_velocity_images(S, has_u, m, v, G, Nz, 1)
        _x_free_ghosts(S, has_u, m, cz[0], cz[1], fp[0], fp[1], fp[2], fp[3], G, Nz, Nx, glo, ghi)
        if bottom:
            _z_free_ghosts(S, has_u, m, cx[0], cx[1], fp[0], fp[1], fp[2], fp[3], G, Nz, Nx, 0)
        if top:
            _z_free_ghosts(S, has_u, m, cx[0], cx[1], fp[0], fp[1], fp[2], fp[3], G, Nz, Nx, 1)
    else:
        m = modes[n]
        order2 = rp[2] == 0.0
        for kk in range(lo, hi):
            stress_row_2d(S[0], S[1], S[2], S[3], S[4], rp[3], rp[4], rp[5], cx[0], cx[1], cz[0], cz[1],
                          cx[2], cx[3], cz[2], cz[3], Nz, Nx, kk, order2)
        _x_stress_images(S, m, G, Nx, lo, hi)
        if bottom:
            _z_stress_images(S, m, G, Nz, 0)
        if top:
            _z_stress_images(S, m, G, Nz, 1)


@nb.njit(cache=True)
def _tile(S, has_u, a, b, first, last, n0, T, L, modes, vals, fcomp, frow, fcol, famp, cx, cz, rp, fp, G, Nz, Nx):
    """Tile rows [a, b) through T steps: half-step h on [a + hL, b - hL) (no shrink at the body's edges)."""
    for half in range(1, 2 * T + 1):
        lo = a if first else a + half * L
        hi = b if last else b - half * L
        glo = lo if first else lo + L
        ghi = hi if last else hi - L
        _half_step(S, has_u, half, n0 + (half - 1) // 2, lo, hi, glo, ghi, first, last, modes, vals,
                   fcomp, frow, fcol, famp, cx, cz, rp, fp, G, Nz, Nx)


@nb.njit(cache=True)
def _seam(S, has_u, b, n0, T, L, modes, vals, fcomp, frow, fcol, famp, cx, cz, rp, fp, G, Nz, Nx):
    """The inverted trapezoid around the seam row b: half-step h on [b - hL, b + hL)."""
    for half in range(1, 2 * T + 1):
        _half_step(S, has_u, half, n0 + (half - 1) // 2, b - half * L, b + half * L, b - (half + 1) * L,
                   b + (half + 1) * L, False, False, modes, vals, fcomp, frow, fcol, famp, cx, cz, rp, fp, G, Nz, Nx)


@nb.njit(parallel=True, cache=True)
def advance_tiles_2d(S, has_u, n_steps, T, tiles, L, modes, vals, fcomp, frow, fcol, famp, cx, cz, rp, fp, G, Nz, Nx):
    """n_steps leapfrog steps in blocks of T: the tiles (rows tiles[t] ... tiles[t+1]) in parallel,
    then the seams in parallel."""
    n_tiles = tiles.shape[0] - 1
    n_blocks = (n_steps + T - 1) // T
    for blk in range(n_blocks):
        n0 = blk * T
        tb = min(T, n_steps - n0)
        for t in prange(n_tiles):
            _tile(S, has_u, tiles[t], tiles[t + 1], t == 0, t == n_tiles - 1, n0, tb, L, modes, vals,
                  fcomp, frow, fcol, famp, cx, cz, rp, fp, G, Nz, Nx)
        for j in prange(n_tiles - 1):
            _seam(S, has_u, tiles[j + 1], n0, tb, L, modes, vals, fcomp, frow, fcol, famp, cx, cz, rp, fp, G, Nz, Nx)


@nb.njit(cache=True)
def advance_whole_2d(S, has_u, n_steps, modes, vals, fcomp, frow, fcol, famp, cx, cz, rp, fp, G, Nz, Nx):
    """n_steps leapfrog steps of a grid small enough to stay in cache: one tile, one thread, no
    parallel start-up cost."""
    _tile(S, has_u, 0, Nz, True, True, 0, n_steps, 1, modes, vals, fcomp, frow, fcol, famp, cx, cz, rp, fp, G, Nz, Nx)
