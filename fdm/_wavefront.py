"""Temporally blocked 3D stepping: T leapfrog steps per sweep of a wavefront through the z planes.

The two-pass 3D step streams all nine fields from memory twice per step. Here the 2T half-steps
of a block (odd: velocity, even: stress) move through the body together, half-step h lagging
LAG = 3 planes behind half-step h-1: at wavefront position p, half-step h updates plane
p - LAG (h - 1). A plane is then loaded from memory once per block, and the planes in between
(about 2 LAG T of them) stay in the shared L3 cache (wavefront or pipelined temporal blocking;
Wonnacott 2000, Wellein et al. 2009). The tasks of one position (each active half-step's plane,
cut into row chunks, one per thread) touch planes at least LAG apart, so they run in parallel
without races; a plane's update reads planes within 2 of its own.

Every plane is updated with the row kernels of the two-pass sweeps (`velocity_row_3d`,
`stress_row_3d`) and the edge kernels of fdm/_edges.py, in the two-pass order where it matters:

  phase A (parallel, one task per half-step and row chunk): the plane's rows, point forces and
          u += dt v; then the images of the x and y edges on the chunk's lines, which act within
          the plane, and the traction ghosts (x edges, then y edges) of the plane two behind,
          whose neighbours are done. The edge rules write ghost lines that no task of the same
          position reads (a stress plane reads the x and y ghosts of its own plane only, set one
          position or more before), so one parallel loop holds it all; a second loop for the
          edges, as in earlier rounds, cost a barrier per position;
  phase B (once a half-step has reached plane 2 or the last plane): the z edge's images and,
          for a velocity half-step, the traction ghosts of the two end planes in the two-pass
          order (images on every edge, then ghosts on the x, z and y edges), stage by stage, each
          stage a parallel loop over the row chunks: a stage reads other chunks' lines only where
          an earlier stage finished them. (Run serially, this phase left one thread idle.)

Why LAG = 3: the z edges' images need planes 0-2 of a half-step before the next half-step may
read its ghost planes, and a stress plane needs the velocity two planes above it (order 4) and the
traction ghosts of its own plane. Values on lines that are ghosts along two axes at once (the
box's edges) differ from the two-pass step's; no stencil reads them, and tests/fdm/test_steppers.py checks
that every body point equals the two-pass result.

Arguments as in fdm/_sweeps.py, plus: T steps per block, chunks (row chunks per plane), axes
(per edge: 0 x, 1 y, 2 z), and per force its velocity component (0 x, 1 y, 2 z) and data
plane, row and column.
"""
from __future__ import annotations

from numba import prange

from mpsfdm.shared.jit import kernel

from ._edges import SIDE, TRACTION, stress_images, traction_ghosts, velocity_images
from ._kernels import integrate_row, stress_row_3d, velocity_row_3d

LAG = 3  # planes between consecutive half-steps of the wavefront
X_EDGE, Y_EDGE, Z_EDGE = 0, 1, 2


@kernel()
def _plane_images(S, velocity, q, r0, r1, Ny, m, v, table, plane, perms, lines, axes, G):
    """The x edges' images on the rows [r0, r1) of plane q, and on the y ghost rows beside them (a
    prescribed tangential velocity there is read by the z edges' traction ghosts), then the y edges'
    on the plane where the chunk holds that edge."""
    for e in range(perms.shape[0]):
        if axes[e] == Z_EDGE:
            continue
        side = table[e, SIDE]
        if axes[e] == X_EDGE:
            k0 = 0 if r0 == 0 else G + r0
            k1 = lines[e, 1] if r1 == Ny else G + r1
        elif (side == 0 and r0 == 0) or (side == 1 and r1 == Ny):
            k0, k1 = 0, lines[e, 1]
        else:
            continue
        p = perms[e]
        A = S.transpose((p[0], p[1], p[2], p[3]))
        if velocity:
            velocity_images(A, table, e, m, v, G, q + G, q + G + 1, k0, k1)
        else:
            stress_images(A, table, e, m, plane, G, q + G, q + G + 1, k0, k1)


@kernel()
def _ghosts(S, g, axis, r0, r1, Ny, m, table, plane, perms, body, cjk, fp, axes, G):
    """The traction ghosts of the edges along `axis` on plane g's body lines: the x edges' on the
    rows [r0, r1), the y edges' where those rows hold that edge."""
    for e in range(perms.shape[0]):
        if axes[e] != axis or m[e, 0] != TRACTION:
            continue
        k0, k1 = body[e, 2], body[e, 3]
        if axis == X_EDGE:
            k0, k1 = max(k0, G + r0), min(k1, G + r1)
        elif not ((table[e, SIDE] == 0 and r0 == 0) or (table[e, SIDE] == 1 and r1 == Ny)):
            continue
        p = perms[e]
        A = S.transpose((p[0], p[1], p[2], p[3]))
        j0, j1 = max(body[e, 0], g + G), min(body[e, 1], g + G + 1)
        traction_ghosts(A, table, e, m, plane, cjk[e, 0], cjk[e, 1], fp[0], fp[1], j0, j1, k0, k1, G)


@kernel()
def _z_images(S, side, velocity, r0, r1, Ny, m, v, table, plane, perms, lines, axes, G):
    """The images on the ghost planes beyond z edge `side` on the y lines of the rows [r0, r1) (and
    the y ghost lines beside them), in the two-pass order: the x edges' images there, the z edge's,
    then the y edges' where the chunk holds that edge (the x and y edges' prescribed tangential
    velocity on those planes is read by the traction ghosts of the end planes). Each line's images
    read only that line, so the chunks run in parallel."""
    Nz = S.shape[1] - 2 * G
    g0 = 0 if side == 0 else G + Nz
    for axis in (X_EDGE, Z_EDGE, Y_EDGE):
        for e in range(perms.shape[0]):
            if axes[e] != axis or (axis == Z_EDGE and table[e, SIDE] != side):
                continue
            # the chunk's y lines: the view's k axis for an x edge, its j axis for the z edge
            y0 = 0 if r0 == 0 else G + r0
            y1 = lines[e, 1 if axis == X_EDGE else 0] if r1 == Ny else G + r1
            if axis == X_EDGE:
                j0, j1, k0, k1 = g0, g0 + G, y0, y1
            elif axis == Z_EDGE:
                j0, j1, k0, k1 = y0, y1, 0, lines[e, 1]
            elif (table[e, SIDE] == 0 and r0 == 0) or (table[e, SIDE] == 1 and r1 == Ny):
                j0, j1, k0, k1 = g0, g0 + G, 0, lines[e, 1]
            else:
                continue
            p = perms[e]
            A = S.transpose((p[0], p[1], p[2], p[3]))
            if velocity:
                velocity_images(A, table, e, m, v, G, j0, j1, k0, k1)
            else:
                stress_images(A, table, e, m, plane, G, j0, j1, k0, k1)


@kernel()
def _z_ghosts(S, side, r0, r1, m, table, plane, perms, body, cjk, fp, axes, G):
    """The traction ghosts of z edge `side` (where its normal traction is prescribed) on the body
    lines of the rows [r0, r1)."""
    for e in range(perms.shape[0]):
        if axes[e] == Z_EDGE and table[e, SIDE] == side and m[e, 0] == TRACTION:
            p = perms[e]
            A = S.transpose((p[0], p[1], p[2], p[3]))
            j0, j1 = max(body[e, 0], G + r0), min(body[e, 1], G + r1)
            traction_ghosts(A, table, e, m, plane, cjk[e, 0], cjk[e, 1], fp[0], fp[1], j0, j1, body[e, 2], body[e, 3], G)


@kernel(parallel=True)
def advance_wavefront_3d(S, vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, ux, uy, uz, n_steps, T, chunks, modes, vals,
                         table, plane, perms, lines, body, cjk, axes, famp, fcomp, fplane, frow, fcol, coef, real, fp,
                         order2, G):
    """n_steps leapfrog steps of a 3D run in blocks of T (S: [field, z, y, x], Nz >= 6).

    The fields come twice: stacked in S for the edge kernels, and as separate arrays for the row
    loops, whose bodies touch nothing else, so that LLVM vectorises them without runtime overlap
    tests, which exceed its limit on nine fields (folding the x edges' images into a row loop
    halved the rate: measured). ux, uy, uz are empty without displacement."""
    Nz, Ny, Nx = S.shape[1] - 2 * G, S.shape[2] - 2 * G, S.shape[3] - 2 * G
    s_v, c1, c2, dt_lam, dt_mu, inv_h, dt = real[0] * real[6], real[4], real[5], real[1], real[2], real[6], real[7]
    cx, cy, cz = coef[0], coef[1], coef[2]
    ax1, ax2, bx1, bx2 = cx[0, :Nx], cx[1, :Nx], cx[2, :Nx - 1], cx[3, :Nx - 1]
    ay1, ay2, by1, by2 = cy[0, :Ny], cy[1, :Ny], cy[2, :Ny - 1], cy[3, :Ny - 1]
    az1, az2, bz1, bz2 = cz[0, :Nz], cz[1, :Nz], cz[2, :Nz - 1], cz[3, :Nz - 1]
    has_u = ux.size > 0
    n_blocks = (n_steps + T - 1) // T
    for blk in range(n_blocks):
        n0 = blk * T
        H = 2 * min(T, n_steps - n0)
        for p in range(LAG * (H - 1) + Nz):
            h_lo = max(1, (p - Nz + LAG) // LAG + 1)  # the half-steps whose plane p - LAG (h - 1) is in the body
            h_hi = min(H, p // LAG + 1)
            nh = h_hi - h_lo + 1
            for t in prange(nh * chunks):  # phase A: the rows of each active half-step's plane
                c, h = t // nh, h_lo + t % nh
                q, n = p - LAG * (h - 1), n0 + (h - 1) // 2
                r0, r1 = c * Ny // chunks, (c + 1) * Ny // chunks
                if h % 2 == 1:
                    for jj in range(r0, r1):
                        velocity_row_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, s_v, c1, c2, Nz, Ny, Nx, q, jj, order2)
                    for f in range(fcomp.shape[0]):
                        if fplane[f] == q and r0 <= frow[f] < r1:
                            v = vx if fcomp[f] == 0 else (vy if fcomp[f] == 1 else vz)
                            v[q + G, frow[f] + G, fcol[f] + G] += famp[n, f]
                    if has_u:  # u += dt v on the valid points
                        k = q + G
                        for jj in range(r0, r1):
                            j = jj + G
                            integrate_row(ux[k, j], vx[k, j], dt, G, Nx - 1)
                            if jj < Ny - 1:
                                integrate_row(uy[k, j], vy[k, j], dt, G, Nx)
                            if q < Nz - 1:
                                integrate_row(uz[k, j], vz[k, j], dt, G, Nx)
                else:
                    for jj in range(r0, r1):
                        stress_row_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, dt_lam, dt_mu, inv_h, ax1, ax2, ay1, ay2,
                                      az1, az2, bx1, bx2, by1, by2, bz1, bz2, Nz, Ny, Nx, q, jj, order2)
                _plane_images(S, h % 2 == 1, q, r0, r1, Ny, modes[n], vals[n], table, plane, perms, lines, axes, G)
                g = q - 2  # its traction ghosts: planes g-2 ... g+1 are done (the end planes wait for phase B)
                if h % 2 == 1 and 2 <= g <= Nz - 3:
                    for axis in (X_EDGE, Y_EDGE):
                        _ghosts(S, g, axis, r0, r1, Ny, modes[n], table, plane, perms, body, cjk, fp, axes, G)
            for h in range(h_lo, h_hi + 1):  # phase B: the z edges, stage by stage, each over the row chunks
                q, n = p - LAG * (h - 1), n0 + (h - 1) // 2
                if q == 2 or q == Nz - 1:
                    side, velocity = (0 if q == 2 else 1), h % 2 == 1
                    m, v = modes[n], vals[n]
                    for c in prange(chunks):
                        _z_images(S, side, velocity, c * Ny // chunks, (c + 1) * Ny // chunks, Ny, m, v, table, plane,
                                  perms, lines, axes, G)
                    if velocity:  # the end planes' traction ghosts: x edges, the z edge, then y edges
                        g0 = 0 if side == 0 else Nz - 2
                        for c in prange(chunks):
                            for g in range(g0, g0 + 2):
                                _ghosts(S, g, X_EDGE, c * Ny // chunks, (c + 1) * Ny // chunks, Ny, m, table, plane,
                                        perms, body, cjk, fp, axes, G)
                        for c in prange(chunks):
                            _z_ghosts(S, side, c * Ny // chunks, (c + 1) * Ny // chunks, m, table, plane, perms, body,
                                      cjk, fp, axes, G)
                        for c in prange(chunks):
                            for g in range(g0, g0 + 2):
                                _ghosts(S, g, Y_EDGE, c * Ny // chunks, (c + 1) * Ny // chunks, Ny, m, table, plane,
                                        perms, body, cjk, fp, axes, G)
