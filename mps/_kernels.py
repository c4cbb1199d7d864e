"""MPS elastic-solid kernels (Uenishi 2009 eqs. 1-21, after Koshizuka, Chikazawa & Oka 1999).

Arrays: pos (n, d) current positions, half (n, 2) = (cos, sin) of half the rotation angle theta in
2D (theta positive from x towards z; see `half_angles`),
quat (n, 4) unit quaternions (qx, qy, qz, s) in 3D; bonds in CSR form (indptr, indices) with
reference vectors r0 (n_bonds, d), lengths dist and weights w = w(|r0|) (eq. 12). Every particle
sums over its own bonds, so the parallel loops write only their own entries (no races).
Per-particle coefficients carry n0 (global or each particle's own):
    coef_p[i] = -lam d / n0_i      (eq. 10)
    coef_a[i] = 2 d / (rho n0_i)   (eq. 13)
    coef_r[i] = coef_a[i] mu m / I (eqs. 15-17 with I = m l0^2 / 6)
Layered bodies: the shear springs and torques of bond b carry the factor kb[b * ks] = mu_ij / mu,
mu_ij the harmonic mean of the two particles' moduli (ks = 0 and kb = [1] for one material), and
coef_p, coef_a use each particle's lam and rho, so that pair forces stay equal and opposite.
"""
from __future__ import annotations

import math

import numba as nb
from numba import prange

from mpsfdm.shared.jit import kernel


@kernel(parallel=True)
def half_angles(theta, half):
    """half[i] = (cos(theta_i/2), sin(theta_i/2)): the bond loops then form the averaged rotation of
    eq. 3 by the angle-sum rule instead of two transcendental calls per bond."""
    for i in prange(theta.shape[0]):
        half[i, 0] = math.cos(0.5 * theta[i])
        half[i, 1] = math.sin(0.5 * theta[i])


@nb.njit(inline="always")
def _relative_2d(pos, half, i, j, r0, b):
    """u_ij = r_ij - R((theta_i + theta_j)/2) r0_ij (eqs. 2-3), r_ij, and cos, sin of the mean angle."""
    rx = pos[j, 0] - pos[i, 0]
    rz = pos[j, 1] - pos[i, 1]
    c = half[i, 0] * half[j, 0] - half[i, 1] * half[j, 1]
    s = half[i, 1] * half[j, 0] + half[i, 0] * half[j, 1]
    return rx - (c * r0[b, 0] - s * r0[b, 1]), rz - (s * r0[b, 0] + c * r0[b, 1]), rx, rz, c, s


@nb.njit(inline="always")
def _pressure_row_2d(pos, half, i, indptr, indices, r0, dist, w):
    """sum_j eps^n_ij w_ij over particle i's bond row (eqs. 9-10, without the coefficient)."""
    acc = 0.0
    for b in range(indptr[i], indptr[i + 1]):
        j = indices[b]
        ux, uz, rx, rz, _, _ = _relative_2d(pos, half, i, j, r0, b)
        rl = math.sqrt(rx * rx + rz * rz)
        acc += (ux * rx + uz * rz) / (rl * dist[b]) * w[b]
    return acc


@kernel(parallel=True)
def pressure_2d(pos, half, indptr, indices, r0, dist, w, coef_p, p):
    """p_i = -lam d/n0 sum_j eps^n_ij w_ij (eq. 10), eps^n_ij = u_ij . r_ij/|r_ij| / |r0_ij| (eq. 9),
    u_ij = r_ij - R((theta_i + theta_j)/2) r0_ij (eqs. 2-3)."""
    for i in prange(pos.shape[0]):
        p[i] = coef_p[i] * _pressure_row_2d(pos, half, i, indptr, indices, r0, dist, w)


@kernel(parallel=True)
def pressure_rows_2d(rows, pos, half, indptr, indices, r0, dist, w, coef_p, p):
    """pressure_2d for the listed particles only (the rows a lattice pass cannot apply: a crack's)."""
    for q in prange(rows.shape[0]):
        i = rows[q]
        p[i] = coef_p[i] * _pressure_row_2d(pos, half, i, indptr, indices, r0, dist, w)


@nb.njit(inline="always")
def _force_row_2d(pos, half, p, i, indptr, indices, r0, dist, w, two_mu, kb, ks, literal_pj):
    """(sum_j of a_i's bond terms along x and z, sum_j of the torque's) over particle i's bond row."""
    ax = 0.0
    az = 0.0
    tq = 0.0
    for b in range(indptr[i], indptr[i + 1]):
        j = indices[b]
        ux, uz, rx, rz, _, _ = _relative_2d(pos, half, i, j, r0, b)
        rl = math.sqrt(rx * rx + rz * rz)
        wr2 = kb[b * ks] * w[b] / (dist[b] * dist[b])
        pij = p[j] if literal_pj else 0.5 * (p[i] + p[j])
        pf = pij * w[b] / (dist[b] * rl)
        ax += two_mu * ux * wr2 - pf * rx
        az += two_mu * uz * wr2 - pf * rz
        tq += (ux * rz - uz * rx) * wr2
    return ax, az, tq


@kernel(parallel=True)
def force_2d(pos, half, p, indptr, indices, r0, dist, w, coef_a, coef_r, two_mu, kb, ks, literal_pj, acc, alpha):
    """Acceleration (eq. 13) and angular acceleration (eqs. 15-17):

    a_i = coef_a [sum_j 2 mu u_ij w/|r0|^2 - sum_j p_ij r_ij w/(|r0||r|)],  sigma^n + sigma^s = 2 mu u_ij/|r0|
    alpha_i = -coef_r sum_j (u_ij x r_ij) w/|r0|^2    (T_ij = F_ij x r_ij, only u^s contributes)
    p_ij = (p_i + p_j)/2, or p_j when literal_pj.
    """
    for i in prange(pos.shape[0]):
        ax, az, tq = _force_row_2d(pos, half, p, i, indptr, indices, r0, dist, w, two_mu, kb, ks, literal_pj)
        acc[i, 0] = coef_a[i] * ax
        acc[i, 1] = coef_a[i] * az
        alpha[i] = -coef_r[i] * tq


@kernel(parallel=True)
def force_rows_2d(rows, pos, half, p, indptr, indices, r0, dist, w, coef_a, coef_r, two_mu, kb, ks, literal_pj, acc, alpha):
    """force_2d for the listed particles only (the rows a lattice pass cannot apply: a crack's)."""
    for q in prange(rows.shape[0]):
        i = rows[q]
        ax, az, tq = _force_row_2d(pos, half, p, i, indptr, indices, r0, dist, w, two_mu, kb, ks, literal_pj)
        acc[i, 0] = coef_a[i] * ax
        acc[i, 1] = coef_a[i] * az
        alpha[i] = -coef_r[i] * tq


@kernel(parallel=True)
def advance_2d(pos, vel, theta, omega, acc, alpha, dt):
    """Symplectic Euler (eq. 14, eqs. 18-19 with the signed 2D angular velocity)."""
    for i in prange(pos.shape[0]):
        for c in range(2):
            vel[i, c] += acc[i, c] * dt
            pos[i, c] += vel[i, c] * dt
        omega[i] += alpha[i] * dt
        theta[i] += omega[i] * dt


@kernel(parallel=True)
def advance_translation(pos, vel, acc, dt):
    """Symplectic Euler (eq. 14) of the positions alone, any dimension: a scheme whose particles
    carry no rotation (lsmps) leaves the rotation arrays alone (0.30-0.58 against 0.65 ms at 2.8e5
    particles in 2D, one thread)."""
    for i in prange(pos.shape[0]):
        for c in range(pos.shape[1]):
            vel[i, c] += acc[i, c] * dt
            pos[i, c] += vel[i, c] * dt


@kernel(parallel=True)
def rotation_matrices(quat, R):
    """R(q) of eq. 7 for every particle, stored row-major in R (n, 9)."""
    for i in prange(quat.shape[0]):
        qx, qy, qz, s = quat[i, 0], quat[i, 1], quat[i, 2], quat[i, 3]
        R[i, 0] = 1 - 2 * qy * qy - 2 * qz * qz
        R[i, 1] = 2 * qx * qy - 2 * s * qz
        R[i, 2] = 2 * qx * qz + 2 * s * qy
        R[i, 3] = 2 * qx * qy + 2 * s * qz
        R[i, 4] = 1 - 2 * qx * qx - 2 * qz * qz
        R[i, 5] = 2 * qy * qz - 2 * s * qx
        R[i, 6] = 2 * qx * qz - 2 * s * qy
        R[i, 7] = 2 * qy * qz + 2 * s * qx
        R[i, 8] = 1 - 2 * qx * qx - 2 * qy * qy


@nb.njit(inline="always")
def _relative_3d(pos, R, i, j, r0, b):
    """u_ij = r_ij - (R(q_i) + R(q_j)) r0_ij / 2 (eq. 8) and r_ij; R(q) = R(-q), so q's sign is moot."""
    r = (pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], pos[j, 2] - pos[i, 2])
    a, bb, cc = r0[b, 0], r0[b, 1], r0[b, 2]
    u0 = r[0] - 0.5 * ((R[i, 0] + R[j, 0]) * a + (R[i, 1] + R[j, 1]) * bb + (R[i, 2] + R[j, 2]) * cc)
    u1 = r[1] - 0.5 * ((R[i, 3] + R[j, 3]) * a + (R[i, 4] + R[j, 4]) * bb + (R[i, 5] + R[j, 5]) * cc)
    u2 = r[2] - 0.5 * ((R[i, 6] + R[j, 6]) * a + (R[i, 7] + R[j, 7]) * bb + (R[i, 8] + R[j, 8]) * cc)
    return u0, u1, u2, r[0], r[1], r[2]


@kernel(parallel=True)
def pressure_3d(pos, R, indptr, indices, r0, dist, w, coef_p, p):
    """3D eq. 10 with u_ij of eq. 8."""
    for i in prange(pos.shape[0]):
        acc = 0.0
        for b in range(indptr[i], indptr[i + 1]):
            j = indices[b]
            u0, u1, u2, rx, ry, rz = _relative_3d(pos, R, i, j, r0, b)
            rl = math.sqrt(rx * rx + ry * ry + rz * rz)
            acc += (u0 * rx + u1 * ry + u2 * rz) / (rl * dist[b]) * w[b]
        p[i] = coef_p[i] * acc


@kernel(parallel=True)
def force_3d(pos, R, p, indptr, indices, r0, dist, w, coef_a, coef_r, two_mu, kb, ks, literal_pj, acc, alpha):
    """3D eq. 13 and eqs. 15-17: alpha_i = -coef_r sum_j (u_ij x r_ij) w/|r0|^2."""
    for i in prange(pos.shape[0]):
        a0 = a1 = a2 = 0.0
        t0 = t1 = t2 = 0.0
        for b in range(indptr[i], indptr[i + 1]):
            j = indices[b]
            u0, u1, u2, rx, ry, rz = _relative_3d(pos, R, i, j, r0, b)
            rl = math.sqrt(rx * rx + ry * ry + rz * rz)
            wr2 = kb[b * ks] * w[b] / (dist[b] * dist[b])
            pij = p[j] if literal_pj else 0.5 * (p[i] + p[j])
            pf = pij * w[b] / (dist[b] * rl)
            a0 += two_mu * u0 * wr2 - pf * rx
            a1 += two_mu * u1 * wr2 - pf * ry
            a2 += two_mu * u2 * wr2 - pf * rz
            t0 += (u1 * rz - u2 * ry) * wr2
            t1 += (u2 * rx - u0 * rz) * wr2
            t2 += (u0 * ry - u1 * rx) * wr2
        acc[i, 0] = coef_a[i] * a0
        acc[i, 1] = coef_a[i] * a1
        acc[i, 2] = coef_a[i] * a2
        alpha[i, 0] = -coef_r[i] * t0
        alpha[i, 1] = -coef_r[i] * t1
        alpha[i, 2] = -coef_r[i] * t2


@kernel(parallel=True)
def advance_3d(pos, vel, quat, omega, acc, alpha, dt):
    """Symplectic Euler for u (eq. 14) and omega (eq. 18); q <- q' q with q' the rotation by
    |omega| dt about omega/|omega| (eqs. 20-21), renormalised."""
    for i in prange(pos.shape[0]):
        for c in range(3):
            vel[i, c] += acc[i, c] * dt
            pos[i, c] += vel[i, c] * dt
            omega[i, c] += alpha[i, c] * dt
        wn = math.sqrt(omega[i, 0] ** 2 + omega[i, 1] ** 2 + omega[i, 2] ** 2)
        if wn == 0.0:
            continue
        half = 0.5 * wn * dt
        sh = math.sin(half) / wn
        px, py, pz, ps = omega[i, 0] * sh, omega[i, 1] * sh, omega[i, 2] * sh, math.cos(half)
        qx, qy, qz, s = quat[i, 0], quat[i, 1], quat[i, 2], quat[i, 3]
        nx = ps * qx + px * s + py * qz - pz * qy
        ny = ps * qy + py * s + pz * qx - px * qz
        nz = ps * qz + pz * s + px * qy - py * qx
        ns = ps * s - px * qx - py * qy - pz * qz
        norm = math.sqrt(nx * nx + ny * ny + nz * nz + ns * ns)
        quat[i, 0], quat[i, 1], quat[i, 2], quat[i, 3] = nx / norm, ny / norm, nz / norm, ns / norm


@kernel(parallel=True)
def bond_energy_2d(pos, half, indptr, indices, r0, dist, w, coef_a, kb, ks):
    """sum_i coef_a[i] sum_j w_ij |u_ij|^2 / |r0_ij|^2 (the bond part of the strain energy, times
    m 2 mu / 4 in `MPSRun.energy`); a parallel reduction, no writes."""
    total = 0.0
    for i in prange(pos.shape[0]):
        acc = 0.0
        for b in range(indptr[i], indptr[i + 1]):
            j = indices[b]
            ux, uz, _, _, _, _ = _relative_2d(pos, half, i, j, r0, b)
            acc += kb[b * ks] * w[b] * (ux * ux + uz * uz) / (dist[b] * dist[b])
        total += coef_a[i] * acc
    return total


@kernel(parallel=True)
def bond_energy_3d(pos, R, indptr, indices, r0, dist, w, coef_a, kb, ks):
    """3D twin of `bond_energy_2d` with u_ij of eq. 8."""
    total = 0.0
    for i in prange(pos.shape[0]):
        acc = 0.0
        for b in range(indptr[i], indptr[i + 1]):
            u0, u1, u2, _, _, _ = _relative_3d(pos, R, i, indices[b], r0, b)
            acc += kb[b * ks] * w[b] * (u0 * u0 + u1 * u1 + u2 * u2) / (dist[b] * dist[b])
        total += coef_a[i] * acc
    return total


@kernel()
def count_lattice_bonds(shape, offsets, counts):
    """counts[i] = the offsets of lattice particle i (3D index shape, 2D as (1, nz, nx)) whose other
    end lies on the lattice."""
    n0, n1, n2 = shape[0], shape[1], shape[2]
    for a in range(n0):
        for b in range(n1):
            for c in range(n2):
                k = 0
                for o in range(offsets.shape[0]):
                    p, q, r = a + offsets[o, 0], b + offsets[o, 1], c + offsets[o, 2]
                    if 0 <= p < n0 and 0 <= q < n1 and 0 <= r < n2:
                        k += 1
                counts[(a * n1 + b) * n2 + c] = k


@kernel(parallel=True)
def fill_lattice_bonds(shape, offsets, l0, re_abs, dim, indptr, indices, r0, dist, w):
    """Bond b of particle i: j, r0 = x0_j - x0_i with x0 = index * l0 (columns x, z or x, y, z),
    |r0| and w = re/|r0| - 1 (eq. 12), offsets taken in the order given (ascending flat offset)."""
    n0, n1, n2 = shape[0], shape[1], shape[2]
    for a in prange(n0):
        for b in range(n1):
            for c in range(n2):
                i = (a * n1 + b) * n2 + c
                k = indptr[i]
                for o in range(offsets.shape[0]):
                    p, q, r = a + offsets[o, 0], b + offsets[o, 1], c + offsets[o, 2]
                    if 0 <= p < n0 and 0 <= q < n1 and 0 <= r < n2:
                        indices[k] = (p * n1 + q) * n2 + r
                        dx = r * l0 - c * l0
                        if dim == 2:
                            dz = q * l0 - b * l0
                            r0[k, 0], r0[k, 1] = dx, dz
                            d = math.sqrt(dx * dx + dz * dz)
                        else:
                            dy, dz = q * l0 - b * l0, p * l0 - a * l0
                            r0[k, 0], r0[k, 1], r0[k, 2] = dx, dy, dz
                            d = math.sqrt(dx * dx + dy * dy + dz * dz)
                        dist[k] = d
                        w[k] = re_abs / max(d, 1e-300) - 1.0
                        k += 1
