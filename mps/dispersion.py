"""Plane-wave analysis of the linearised MPS equations on the infinite lattice (derived here, not
taken from the kernels), giving phase speeds and the stability limit.

Linearising eqs. 2-17 about the stress-free lattice with q_j = (U, Theta) exp(i k . r0_j) and
phi_j = exp(i k . r0_ij):
    u_ij  = (phi_j - 1) U + B_j Theta,   B_j = -(1 + phi_j)/2 J r0_ij (2D, J the +90 deg rotation)
                                          B_j = (1 + phi_j)/2 [r0_ij]x (3D, eq. 8)
    p_i   = P exp(i k.r0_i),  P = -lam d/n0 sum_j (phi_j - 1) w_j/|r0_j| n_j . U            (eq. 10)
    a     = 2d/(rho n0) sum_j [2 mu w_j/|r0_j|^2 u_ij - c_j P n_j w_j/|r0_j|]                (eq. 13)
            c_j = (1 + phi_j)/2 for p_ij, phi_j for the printed p_j
    alpha = -(2d/(rho n0)) (mu m/I) sum_j w_j/|r0_j|^2 (u_ij x r0_j)                       (eqs. 15-17)
so that q'' = M(k) q and omega^2 are the eigenvalues of -M(k).

Long-wave limit (k -> 0): the rotation is slaved to the local rotation, Theta -> (curl u)/2, and the
translational equations become rho u'' = mu lap u + mu grad div u - grad p: the mu-terms give
mu (lap u + grad div u) because the rotation removes half of the curl-curl part, and p_ij gives
-grad p = lam grad div u, i.e. the Navier equation with cp^2 = (lam + 2 mu)/rho, cs^2 = mu/rho. The
printed p_j doubles the pressure gradient (it sums p_j - p_i and 2 p_i's symmetric part), giving
(2 lam + 2 mu)/rho for cp^2; it also breaks Newton's third law (p_i r_ji != -p_j r_ij).
Symplectic Euler is stable while omega_max dt <= 2 (trace of its step map 2 - omega^2 dt^2).
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def lattice_offsets(dim: int, re: float, l0: float = 1.0) -> np.ndarray:
    """Offsets r0 (n, d) of an interior particle's bonds, their lengths and weights (eq. 12)."""
    m = int(np.ceil(re))
    rng = np.arange(-m, m + 1)
    offs = np.stack(np.meshgrid(*([rng] * dim), indexing="ij"), -1).reshape(-1, dim).astype(float)
    r = np.linalg.norm(offs, axis=1)
    keep = (r > 0) & (r < re)
    offs, r = offs[keep] * l0, r[keep] * l0
    return offs, r, re * l0 / r - 1.0


def _cross_matrix(a):
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]], dtype=complex)


def dynamical_matrix(k: ArrayLike, dim: int, re: float, l0: float, rho: float, lam: float, mu: float,
                     literal_pj: bool = False) -> np.ndarray:
    """M(k) with q'' = M q, q = (U, Theta); k [rad/m] of length dim (x, z) or (x, y, z)."""
    return dynamical_matrices(np.asarray(k, float)[None], dim, re, l0, rho, lam, mu, literal_pj)[0]


def dynamical_matrices(ks: np.ndarray, dim: int, re: float, l0: float, rho: float, lam: float, mu: float,
                       literal_pj: bool = False) -> np.ndarray:
    """M(k) for each row of ks (n, dim), stacked (n, ndof, ndof): the bond sums of eqs. 10-17
    linearised about the lattice at rest, for a plane wave q exp(i k.x)."""
    offs, r, w = lattice_offsets(dim, re, l0)
    n0 = w.sum()
    nrot = 1 if dim == 2 else 3
    ca = 2 * dim / (rho * n0)
    cp_ = -lam * dim / n0
    cr = ca * mu * 6.0 / l0 ** 2
    phi = np.exp(1j * np.asarray(ks, float) @ offs.T)                 # (n, bonds)
    nhat = offs / r[:, None]
    Pvec = cp_ * ((phi - 1) * (w / r)) @ nhat                         # (n, dim)
    if dim == 2:
        B = -(1 + phi)[..., None, None] / 2 * np.stack([-offs[:, 1], offs[:, 0]], 1)[None, :, :, None]
        C = np.stack([offs[:, 1], -offs[:, 0]], 1)[:, None, :]         # u x r0 = c . u, (bonds, 1, 2)
    else:
        C = np.stack([_cross_matrix(o) for o in offs])                # (bonds, 3, 3)
        B = (1 + phi)[..., None, None] / 2 * C[None]
    U = np.concatenate([(phi - 1)[..., None, None] * np.eye(dim), B], -1)  # u_ij = U q, (n, bonds, dim, ndof)
    wr2 = w / r ** 2
    cj = phi if literal_pj else (1 + phi) / 2
    M = np.zeros((len(phi), dim + nrot, dim + nrot), complex)
    M[:, :dim] += ca * 2 * mu * np.einsum("b,nbij->nij", wr2, U)
    M[:, :dim, :dim] -= ca * np.einsum("nb,bi,nj->nij", cj * (w / r), nhat, Pvec)
    M[:, dim:] += (-cr if dim == 2 else cr) * np.einsum("b,bki,nbij->nkj", wr2, C, U)
    return M


def phase_speeds(kappa: float, direction: ArrayLike, dim: int, re: float, l0: float, rho: float, lam: float, mu: float,
                 literal_pj: bool = False) -> np.ndarray:
    """(cP, cS) phase speeds [m/s] of the acoustic branches at wavenumber kappa [rad/m] along the
    unit vector `direction`; P is the branch polarised along k."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    M = dynamical_matrix(kappa * d, dim, re, l0, rho, lam, mu, literal_pj)
    vals, vecs = np.linalg.eig(-M)
    om = np.sqrt(np.abs(vals.real))
    acoustic = np.argsort(om)[:dim]
    pol = [abs(vecs[:dim, a] @ d) / np.linalg.norm(vecs[:dim, a]) for a in acoustic]
    p = acoustic[int(np.argmax(pol))]
    s = [a for a in acoustic if a != p]
    return om[p] / kappa, float(np.mean(om[s])) / kappa


def max_frequency(dim: int, re: float, l0: float, rho: float, lam: float, mu: float, literal_pj: bool = False,
                  n: int = 24) -> float:
    """Largest |omega| [rad/s] over the Brillouin zone [0, pi/l0]^d (sampled n per axis)."""
    ks = np.linspace(0, np.pi / l0, n)
    grids = np.meshgrid(*([ks] * dim), indexing="ij")
    vals = np.linalg.eigvals(-dynamical_matrices(np.stack([g.ravel() for g in grids], 1), dim, re, l0, rho, lam, mu,
                                                  literal_pj))
    return float(np.max(np.sqrt(np.abs(vals))))
