"""Guided waves of the particle strip: the S0 phase speed of a free MPS strip from its
Bloch-periodic eigenproblem, linearised from the scheme's own passes (so every scheme, switch and
remedy is covered without a derivation of its own).

A free strip `rows` particles thick is built `columns` particles long, in the config's layout (on
the nodes, (rows - 1) l0 thick; at the cell centres, rows l0 thick, the faces l0/2 beyond the outer
rows, where a scheme that imposes the faces' traction takes it). For a small displacement y
of the particles of the middle column c (translations and l0 theta), the accelerations of column
c + d are -K_d y (central differences at amplitude 1e-6 l0; the model is linear to that order).
Column c lies far enough from the strip's ends that K_d is the infinite strip's: accelerations
reach 2m columns (the pressure pass reaches m = floor(re) columns, the force pass m more), and
the strip is long enough that no end lies within 2m columns of a column that column c reaches. A
Bloch wave q_c = Q exp(i k c l0) along the infinite strip then obeys

    omega^2 Q = A(k) Q,     A(k) = sum_d K_d exp(-i k d l0).

The strip is symmetric about its mid-plane, so A(k) keeps the motions that are symmetric (ux
even, uz and theta odd) apart from the antisymmetric ones (A0 among them); of the symmetric modes,
S0 is the one most like a uniform ux across the thickness (S1 and the rotational branches lie far
above at these frequencies, and a scheme's spurious modes are not uniform). Its phase speed at
frequency f is 2 pi f / k with k the root of omega_S0(k) = 2 pi f.
This is the lattice's own S0, free of the receiver-line estimator's floor (compare.speeds).
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from scene import Boundaries, Geometry, Material, Scene

from .config import MPSConfig
from .run import MPSRun

AMPLITUDE = 1e-6  # of l0: the displacement of the finite differences


def column_blocks(material: Material, config: MPSConfig, rows: int) -> np.ndarray:
    """K[d + R] (3 rows x 3 rows, d = -R..R, R = 2 floor(re)): minus the accelerations of column
    c + d per unit displacement of column c, degrees of freedom ordered (ux, uz, l0 theta) per row."""
    reach = 2 * int(math.floor(config.re + 1e-9))
    columns = 4 * reach + 5
    l0 = config.spacing
    cell = config.layout == "cell"  # rows x l0 thick, its faces l0/2 beyond the outer rows
    strip = Scene(name="strip", material=material, duration=1.0, boundaries=Boundaries(),
                  geometry=Geometry(Lx=(columns - 1 + cell) * l0, Lz=(rows - 1 + cell) * l0))
    run = MPSRun(strip, replace(config, check_stability=False, dt=1.0, dtype="float64"))
    c = columns // 2
    index = np.arange(rows)[:, None] * columns + np.arange(columns)[None, :]  # particle of (row, column)
    amp = AMPLITUDE * l0
    K = np.zeros((2 * reach + 1, 3 * rows, 3 * rows))

    def response(i: int, q: int, s: float) -> np.ndarray:
        run.pos[:] = run.x0
        run.theta[:] = 0.0
        if q < 2:
            run.pos[i, q] += s * amp
        else:
            run.theta[i] += s * amp / l0
        run.accelerations()
        return np.concatenate([run.acc, (run.alpha * l0)[:, None]], 1)

    for r in range(rows):
        for q in range(3):
            i = index[r, c]
            d_acc = (response(i, q, 1.0) - response(i, q, -1.0)) / (2 * amp)
            for d in range(-reach, reach + 1):
                K[d + reach][:, 3 * r + q] = -d_acc[index[:, c + d]].reshape(-1)
    return K


def symmetric_basis(rows: int) -> np.ndarray:
    """Orthonormal columns spanning the motions symmetric about the strip's mid-plane: ux even,
    uz and l0 theta odd under row r -> rows - 1 - r."""
    out = []
    for r in range((rows + 1) // 2):
        mirror = rows - 1 - r
        for q, parity in ((0, 1.0), (1, -1.0), (2, -1.0)):
            v = np.zeros(3 * rows)
            if mirror == r:
                if parity < 0:
                    continue
                v[3 * r + q] = 1.0
            else:
                v[3 * r + q], v[3 * mirror + q] = 1.0, parity
                v /= math.sqrt(2.0)
            out.append(v)
    return np.array(out).T


def reduced_blocks(K: np.ndarray, basis: np.ndarray) -> np.ndarray:
    """basis.T K_d basis per column offset d: the blocks of A(k) on the symmetric motions, formed
    once per strip (A(k) is then a phase-weighted sum of small matrices)."""
    return np.einsum("ia,dij,jb->dab", basis, K, basis, optimize=True)


def bloch_matrix(Kb: np.ndarray, k: float, l0: float) -> np.ndarray:
    """A(k) = sum_d K_d exp(-i k d l0) on the symmetric motions."""
    reach = (Kb.shape[0] - 1) // 2
    return np.tensordot(np.exp(-1j * k * l0 * np.arange(-reach, reach + 1)), Kb, 1)


def uniform_ux(basis: np.ndarray) -> np.ndarray:
    """A uniform ux across the thickness in the symmetric basis: what S0 is most like (s0_mode)."""
    return basis.T @ np.tile([1.0, 0.0, 0.0], basis.shape[0] // 3)


def s0_mode(A: np.ndarray, uniform: np.ndarray) -> tuple[complex, np.ndarray]:
    """(eigenvalue, unit eigenvector) of A's S0 mode: of its eigenmodes, the one most like a uniform
    ux across the thickness (S0 at these frequencies; a scheme's spurious low modes, such as
    TLSPH's hourglass modes, are not)."""
    eig, vec = np.linalg.eig(A)
    vec /= np.linalg.norm(vec, axis=0)
    best = int(np.argmax(np.abs(uniform @ vec)))
    return complex(eig[best]), vec[:, best]


def matrix_scale(A: np.ndarray) -> float:
    """|A|_1, the scale of an eigenvalue's rounding."""
    return float(np.abs(A).sum(axis=0).max())


def followed_mode(A: np.ndarray, value: complex, vec: np.ndarray) -> tuple[complex, np.ndarray] | None:
    """The eigenpair of A nearest the pair (value, vec) of a nearby A, by Rayleigh-quotient inverse
    iteration (each step one linear solve, against the full eigendecomposition's ~10x), or None when
    it does not settle in 8 steps: to 1e-13 of |A|, the rounding any method leaves in an eigenvalue
    of A (S0's is ~1e-10 of |A| on the finest strips, so it carries ~1e-6 relative rounding
    whichever way it is found). It can settle on another mode; s0_phase_speed checks the root it
    finds against s0_mode."""
    eye, scale = np.eye(len(A)), matrix_scale(A)
    for _ in range(8):
        try:
            x = np.linalg.solve(A - value * eye, vec)
        except np.linalg.LinAlgError:  # value is an eigenvalue to rounding
            return value, vec
        vec = x / np.linalg.norm(x)
        new = complex(np.vdot(vec, A @ vec))
        if abs(new - value) <= 1e-13 * scale:
            return new, vec
        value = new
    return None


def s0_omega(K: np.ndarray, basis: np.ndarray, k: float, l0: float) -> float:
    """omega [rad/s] of the S0 branch at wavenumber k [rad/m] (s0_mode of A(k))."""
    uniform = uniform_ux(basis)
    value, _ = s0_mode(bloch_matrix(reduced_blocks(K, basis), k, l0), uniform)
    return math.sqrt(max(value.real, 0.0))


def s0_phase_speed(material: Material, config: MPSConfig, rows: int, freqs: ArrayLike) -> np.ndarray:
    """S0 phase speed [m/s] of a free strip of `rows` particle rows at `freqs` [Hz]. The root of
    omega_S0(k) = 2 pi f is found with the S0 mode followed from the last wavenumber tried
    (followed_mode) inside a bracket 10 % either side of the last speed (of S0's low-frequency limit
    at first; the whole range of speeds when that holds no root), s0_mode where nothing was
    followed and at the root: where the followed mode is not S0 there, the root is found again with
    s0_mode throughout."""
    K = column_blocks(material, config, rows)
    basis = symmetric_basis(rows)
    Kb = reduced_blocks(K, basis)
    uniform = uniform_ux(basis)
    cp, cs, l0 = material.cp(2), material.cs(), config.spacing
    last: list = []  # the last (k, value, vec, |A|) evaluated

    def omega2(k: float, follow: bool) -> float:
        A = bloch_matrix(Kb, k, l0)
        pair = followed_mode(A, *last[1:3]) if follow and last and abs(k - last[0]) < 0.25 * k else None
        last[:] = (k, *(pair or s0_mode(A, uniform)), matrix_scale(A))
        return last[1].real

    out = []
    speed = 2 * cs * math.sqrt(1 - (cs / cp) ** 2)  # S0's low-frequency limit: the first guess
    for f in np.atleast_1d(np.asarray(freqs, float)):
        w = 2 * math.pi * f
        near = (w / speed / 1.1, w / speed * 1.1)  # within 10 % of the guess, else the whole range
        wide = (w / (1.5 * cp), min(w / (0.3 * cs), 0.5 * math.pi / l0))
        for follow in (True, False):
            bracket = near if (omega2(near[0], follow) - w * w) * (omega2(near[1], follow) - w * w) < 0 else wide
            try:
                k = brentq(lambda k: omega2(k, follow) - w * w, *bracket, xtol=1e-10 * w / cs)
            except ValueError:  # no root in the whole range: the followed mode was not S0
                if follow:
                    continue
                raise
            if not follow or abs(omega2(k, True) - omega2(k, False)) <= 1e-11 * last[3]:  # followed, then s0_mode's
                break
        speed = w / k
        out.append(speed)
    return np.array(out)
