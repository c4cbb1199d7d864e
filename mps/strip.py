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


def s0_omega(K: np.ndarray, basis: np.ndarray, k: float, l0: float) -> float:
    """omega [rad/s] of the S0 branch at wavenumber k [rad/m]: of the symmetric eigenmodes of A(k),
    the one most like a uniform ux across the thickness (S0 at these frequencies; a scheme's
    spurious low modes, such as TLSPH's hourglass modes, are not)."""
    reach = (K.shape[0] - 1) // 2
    A = sum(K[d + reach] * np.exp(-1j * k * d * l0) for d in range(-reach, reach + 1))
    eig, vec = np.linalg.eig(basis.T @ A @ basis)
    uniform = basis.T @ np.tile([1.0, 0.0, 0.0], basis.shape[0] // 3)
    likeness = np.abs(uniform @ vec) / np.linalg.norm(vec, axis=0)
    return math.sqrt(max(float(eig[np.argmax(likeness)].real), 0.0))


def s0_phase_speed(material: Material, config: MPSConfig, rows: int, freqs: ArrayLike) -> np.ndarray:
    """S0 phase speed [m/s] of a free strip of `rows` particle rows at `freqs` [Hz]."""
    K = column_blocks(material, config, rows)
    basis = symmetric_basis(rows)
    cp, cs, l0 = material.cp(2), material.cs(), config.spacing
    out = []
    for f in np.atleast_1d(np.asarray(freqs, float)):
        w = 2 * math.pi * f
        g = lambda k: s0_omega(K, basis, k, l0) - w
        k = brentq(g, w / (1.5 * cp), min(w / (0.3 * cs), 0.5 * math.pi / l0), xtol=1e-13 * w / cs)
        out.append(w / k)
    return np.array(out)
