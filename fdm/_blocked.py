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

from numba import prange

from mpsfdm.jit import kernel

from ._kernels import stress_row_2d, velocity_row_2d

TRACTION, VELOCITY, MIRROR = 0, 1, 2


# The edge operations below act on A = S for the x edges (lines = rows) and on A = S transposed
# to (component, column, row) for the z edges (lines = columns): the edge is normal to A's last
# axis either way. cn is the normal velocity component (0 vx, 1 vz), 1 - cn the tangential one;
# the displacements are 5 + cn, 6 - cn, the normal stress 2 + cn, the shear stress 4.

@kernel()
def _velocity_images(A, cn, has_u, mode, val, G, N, side, k0, k1):
    """Velocity (and displacement) images about one edge on the array lines [k0, k1); N nodes
    along the normal, `mode` = (normal, tangential) codes, `val` = (2 vn, 2 un, vt, ut)."""
    nm, tm = mode[0], mode[1]
    ct, un, ut = 1 - cn, 5 + cn, 6 - cn
    p = G if side == 0 else G + N - 1
    if tm == VELOCITY:
        for k in range(k0, k1):
            A[ct, k, p] = val[2]
            if has_u:
                A[ut, k, p] = val[3]
    # ghost level outermost: along a z edge the inner loop then walks a contiguous row
    for m in range(1, G + 1):
        gh, sh = (G - m, G + m - 1) if side == 0 else (p + m - 1, p - m)
        gi, si = (G - m, G + m) if side == 0 else (p + m, p - m)
        for k in range(k0, k1):
            if nm != TRACTION:
                A[cn, k, gh] = val[0] - A[cn, k, sh]
                if has_u:
                    A[un, k, gh] = val[1] - A[un, k, sh]
            if tm == MIRROR:
                A[ct, k, gi] = A[ct, k, si]
                if has_u:
                    A[ut, k, gi] = A[ut, k, si]
            elif tm == VELOCITY:
                A[ct, k, gi] = 2.0 * val[2] - A[ct, k, si]
                if has_u:
                    A[ut, k, gi] = 2.0 * val[3] - A[ut, k, si]


@kernel()
def _free_ghosts(A, cn, has_u, lo_free, hi_free, c1, c2, h, lam, mu, dt, G, N, M, side, k0, k1):
    """Traction-free ghost normal velocity beyond one free edge on the array lines [k0, k1) (M body
    lines): D_n v_n = -lam K / (2 mu + |F| lam), K = D-_t v_t along the line unless the node also lies
    on a free edge across (lo_free, hi_free at line 0, M - 1) (Graves 1996, eq. 14)."""
    ct, un = 1 - cn, 5 + cn
    p = G if side == 0 else G + N - 1
    g1, s1, g2, s2 = (G - 1, G, G - 2, G + 1) if side == 0 else (p, p - 1, p + 1, p - 2)
    sign = -1.0 if side == 0 else 1.0
    for k in range(k0, k1):
        kk = k - G
        on_lo, on_hi = kk == 0 and lo_free, kk == M - 1 and hi_free
        n_free = 1.0 + (1.0 if on_lo else 0.0) + (1.0 if on_hi else 0.0)
        K = 0.0
        if not (on_lo or on_hi):
            K = (c1[kk] * (A[ct, k, p] - A[ct, k - 1, p]) + c2[kk] * (A[ct, k + 1, p] - A[ct, k - 2, p])) / h
        e_n = -lam * K / (2 * mu + n_free * lam)
        A[cn, k, g1] = A[cn, k, s1] + sign * h * e_n
        A[cn, k, g2] = A[cn, k, s2]
        if has_u:
            A[un, k, g1] += dt * A[cn, k, g1]
            A[un, k, g2] += dt * A[cn, k, g2]


@kernel()
def _stress_images(A, cn, mode, G, N, side, k0, k1):
    """Stress images about one edge on the array lines [k0, k1): odd normal stress (zero on the
    plane) where the normal traction vanishes, even elsewhere; the shear stress even beside a
    tangential velocity, odd otherwise."""
    nm, tm = mode[0], mode[1]
    snn = 2 + cn
    p = G if side == 0 else G + N - 1
    parity = 1.0 if tm == VELOCITY else -1.0
    if nm == TRACTION:
        for k in range(k0, k1):
            A[snn, k, p] = 0.0
    for m in range(1, G + 1):
        gh, sh = (G - m, G + m - 1) if side == 0 else (p + m - 1, p - m)
        gi, si = (G - m, G + m) if side == 0 else (p + m, p - m)
        for k in range(k0, k1):
            A[snn, k, gi] = -A[snn, k, si] if nm == TRACTION else A[snn, k, si]
            A[4, k, gh] = parity * A[4, k, sh]


@kernel()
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
        zs = S.transpose(0, 2, 1)
        width = S.shape[2]
        for side in range(2):  # images on every edge, then the free ghosts (Grid.velocity_bc's order)
            _velocity_images(S, 0, has_u, m[side], v[side], G, Nx, side, lo + G, hi + G)
        for side in range(2):
            if (bottom, top)[side]:
                _velocity_images(zs, 1, has_u, m[2 + side], v[2 + side], G, Nz, side, 0, width)
        for side in range(2):
            if m[side, 0] == TRACTION:
                _free_ghosts(S, 0, has_u, m[2, 0] == TRACTION, m[3, 0] == TRACTION, cz[0], cz[1],
                             fp[0], fp[1], fp[2], fp[3], G, Nx, Nz, side, glo + G, ghi + G)
        for side in range(2):
            if (bottom, top)[side] and m[2 + side, 0] == TRACTION:
                _free_ghosts(zs, 1, has_u, m[0, 0] == TRACTION, m[1, 0] == TRACTION, cx[0], cx[1],
                             fp[0], fp[1], fp[2], fp[3], G, Nz, Nx, side, G, G + Nx)
    else:
        m = modes[n]
        order2 = rp[2] == 0.0
        for kk in range(lo, hi):
            stress_row_2d(S[0], S[1], S[2], S[3], S[4], rp[3], rp[4], rp[5], cx[0], cx[1], cz[0], cz[1],
                          cx[2], cx[3], cz[2], cz[3], Nz, Nx, kk, order2)
        for side in range(2):
            _stress_images(S, 0, m[side], G, Nx, side, lo + G, hi + G)
        for side in range(2):
            if (bottom, top)[side]:
                _stress_images(S.transpose(0, 2, 1), 1, m[2 + side], G, Nz, side, 0, S.shape[2])


@kernel()
def _tile(S, has_u, a, b, first, last, n0, T, L, modes, vals, fcomp, frow, fcol, famp, cx, cz, rp, fp, G, Nz, Nx):
    """Tile rows [a, b) through T steps: half-step h on [a + hL, b - hL) (no shrink at the body's edges)."""
    for half in range(1, 2 * T + 1):
        lo = a if first else a + half * L
        hi = b if last else b - half * L
        glo = lo if first else lo + L
        ghi = hi if last else hi - L
        _half_step(S, has_u, half, n0 + (half - 1) // 2, lo, hi, glo, ghi, first, last, modes, vals,
                   fcomp, frow, fcol, famp, cx, cz, rp, fp, G, Nz, Nx)


@kernel()
def _seam(S, has_u, b, n0, T, L, modes, vals, fcomp, frow, fcol, famp, cx, cz, rp, fp, G, Nz, Nx):
    """The inverted trapezoid around the seam row b: half-step h on [b - hL, b + hL)."""
    for half in range(1, 2 * T + 1):
        _half_step(S, has_u, half, n0 + (half - 1) // 2, b - half * L, b + half * L, b - (half + 1) * L,
                   b + (half + 1) * L, False, False, modes, vals, fcomp, frow, fcol, famp, cx, cz, rp, fp, G, Nz, Nx)


@kernel(parallel=True)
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


@kernel()
def advance_whole_2d(S, has_u, n_steps, modes, vals, fcomp, frow, fcol, famp, cx, cz, rp, fp, G, Nz, Nx):
    """n_steps leapfrog steps of a grid small enough to stay in cache: one tile, one thread, no
    parallel start-up cost."""
    _tile(S, has_u, 0, Nz, True, True, 0, n_steps, 1, modes, vals, fcomp, frow, fcol, famp, cx, cz, rp, fp, G, Nz, Nx)
