"""Temporally blocked 2D stepping: many leapfrog steps per call, each grid row loaded once per block.

The two-pass step (velocity sweep, stress sweep, boundary images) reads every field twice per
step from memory. Here the rows are cut into tiles a few hundred kB long; each tile advances
T steps (2T half-steps) while it sits in cache, its updated row range shrinking by L = order/2
rows per half-step on each inner side (the stencil radius); a second sweep fills the inverted
trapezoids around the tile seams (trapezoidal time skewing; Frigo & Strumpen 2005, Wonnacott
2000). Both sweeps run in parallel over tiles (seams) without races: tiles and seams touch
disjoint rows. Every row is updated once per half-step, in the same arithmetic as the two-pass
kernels (`velocity_row_2d`, `stress_row_2d`), so results are unchanged (tests/fdm/test_steppers.py).

The edge rules are the kernels of fdm/_edges.py, applied row range by row range on the x edges
and on whole rows at the z edges (only the first and last tile touch them), in the order the
two-pass step uses: images on every edge, then the traction ghosts.

Edge slots 0..3 are left, right, bottom, top (fdm.edges.EdgeRules' edge table and plane arrays); per
step and edge `modes` holds the (normal, tangential) condition codes and `vals` the offsets
(2 vn, 2 un, vt, ut) in the fields' precision. State S stacks vx, vz, sxx, szz, sxz[, ux, uz] on
its first axis; rp = (dt/(rho h), c1, c2, dt lam, dt mu, 1/h, dt) in the fields' precision,
fp = (h, dt) in double, as the two-pass code has them; order2 selects the order-2 row kernels.
"""
from __future__ import annotations

from numba import prange

from mpsfdm.shared.jit import kernel

from ._edges import TRACTION, stress_images, traction_ghosts, velocity_images
from ._kernels import integrate_row, stress_row_2d, velocity_row_2d


@kernel()
def _half_step(S, has_u, half, n, lo, hi, glo, ghi, bottom, top, modes, vals, table, plane, fcomp, frow, fcol, famp,
               cx, cz, rp, fp, order2, G, Nz, Nx):
    """Half-step `half` (1-based within the block; odd: velocity of step n, even: stress) on rows
    [lo, hi), traction-free ghosts on rows [glo, ghi), the z edges' conditions if bottom / top."""
    S4 = S.reshape((S.shape[0], 1, S.shape[1], S.shape[2]))  # the edge kernels' view, normal last
    Z4 = S4.transpose(0, 1, 3, 2)
    width = S.shape[2]
    m = modes[n]
    if half % 2 == 1:
        v = vals[n]
        for kk in range(lo, hi):
            velocity_row_2d(S[0], S[1], S[2], S[3], S[4], rp[0], rp[1], rp[2], Nz, Nx, kk, order2)
        for f in range(fcomp.shape[0]):
            if lo <= frow[f] - G < hi:
                S[fcomp[f], frow[f], fcol[f]] += famp[n, f]
        if has_u:
            dt = rp[6]
            for kk in range(lo, hi):
                k = kk + G
                integrate_row(S[5, k], S[0, k], dt, G, Nx - 1)
                if kk < Nz - 1:
                    integrate_row(S[6, k], S[1, k], dt, G, Nx)
        for side in range(2):  # images on every edge, then the traction ghosts (the two-pass order)
            velocity_images(S4, table, side, m, v, G, 0, 1, lo + G, hi + G)
        for side in range(2):
            if (bottom, top)[side]:
                velocity_images(Z4, table, 2 + side, m, v, G, 0, 1, 0, width)
        for side in range(2):
            if m[side, 0] == TRACTION:
                traction_ghosts(S4, table, side, m, plane, cz, cz, fp[0], fp[1], 0, 1, glo + G, ghi + G, G)
        for side in range(2):
            if (bottom, top)[side] and m[2 + side, 0] == TRACTION:
                traction_ghosts(Z4, table, 2 + side, m, plane, cx, cx, fp[0], fp[1], 0, 1, G, G + Nx, G)
    else:
        for kk in range(lo, hi):
            stress_row_2d(S[0], S[1], S[2], S[3], S[4], rp[3], rp[4], rp[5], cx[0], cx[1], cz[0], cz[1],
                          cx[2], cx[3], cz[2], cz[3], Nz, Nx, kk, order2)
        for side in range(2):
            stress_images(S4, table, side, m, plane, G, 0, 1, lo + G, hi + G)
        for side in range(2):
            if (bottom, top)[side]:
                stress_images(Z4, table, 2 + side, m, plane, G, 0, 1, 0, width)


@kernel()
def _tile(S, has_u, a, b, first, last, n0, T, L, modes, vals, table, plane, fcomp, frow, fcol, famp, cx, cz, rp, fp, order2, G, Nz, Nx):
    """Tile rows [a, b) through T steps: half-step h on [a + hL, b - hL) (no shrink at the body's edges)."""
    for half in range(1, 2 * T + 1):
        lo = a if first else a + half * L
        hi = b if last else b - half * L
        glo = lo if first else lo + L
        ghi = hi if last else hi - L
        _half_step(S, has_u, half, n0 + (half - 1) // 2, lo, hi, glo, ghi, first, last, modes, vals,
                   table, plane, fcomp, frow, fcol, famp, cx, cz, rp, fp, order2, G, Nz, Nx)


@kernel()
def _seam(S, has_u, b, n0, T, L, modes, vals, table, plane, fcomp, frow, fcol, famp, cx, cz, rp, fp, order2, G, Nz, Nx):
    """The inverted trapezoid around the seam row b: half-step h on [b - hL, b + hL)."""
    for half in range(1, 2 * T + 1):
        _half_step(S, has_u, half, n0 + (half - 1) // 2, b - half * L, b + half * L, b - (half + 1) * L,
                   b + (half + 1) * L, False, False, modes, vals, table, plane, fcomp, frow, fcol, famp, cx, cz, rp, fp, order2, G, Nz, Nx)


@kernel(parallel=True)
def advance_tiles_2d(S, has_u, n_steps, T, tiles, L, modes, vals, table, plane, fcomp, frow, fcol, famp, cx, cz, rp, fp,
                     order2, G, Nz, Nx):
    """n_steps leapfrog steps in blocks of T: the tiles (rows tiles[t] ... tiles[t+1]) in parallel,
    then the seams in parallel."""
    n_tiles = tiles.shape[0] - 1
    n_blocks = (n_steps + T - 1) // T
    for blk in range(n_blocks):
        n0 = blk * T
        tb = min(T, n_steps - n0)
        for t in prange(n_tiles):
            _tile(S, has_u, tiles[t], tiles[t + 1], t == 0, t == n_tiles - 1, n0, tb, L, modes, vals,
                  table, plane, fcomp, frow, fcol, famp, cx, cz, rp, fp, order2, G, Nz, Nx)
        for j in prange(n_tiles - 1):
            _seam(S, has_u, tiles[j + 1], n0, tb, L, modes, vals, table, plane, fcomp, frow, fcol, famp, cx, cz, rp, fp, order2, G, Nz, Nx)


@kernel()
def advance_whole_2d(S, has_u, n_steps, modes, vals, table, plane, fcomp, frow, fcol, famp, cx, cz, rp, fp, order2, G, Nz, Nx):
    """n_steps leapfrog steps of a grid small enough to stay in cache: one tile, one thread, no
    parallel start-up cost."""
    _tile(S, has_u, 0, Nz, True, True, 0, n_steps, 1, modes, vals, table, plane, fcomp, frow, fcol, famp, cx, cz, rp, fp,
          order2, G, Nz, Nx)
