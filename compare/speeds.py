"""Rayleigh-Lamb S0 dispersion of a plate and phase velocity measured from two traces."""
from __future__ import annotations

import numpy as np
from scipy.optimize import brentq


def s0_phase_velocity(freq: float, thickness: float, cp: float, cs: float) -> float:
    """Phase velocity [m/s] of the symmetric Lamb mode S0 at `freq` [Hz] in a traction-free plate
    of `thickness` [m] (plane strain): the root of the Rayleigh-Lamb relation (Achenbach 1973,
    eq. 6.124) tan(q b)/tan(p b) = -4 k^2 p q/(q^2 - k^2)^2, b the half thickness,
    p^2 = w^2/cp^2 - k^2, q^2 = w^2/cs^2 - k^2. For c < cp, p = i pb and the relation becomes
        F(c) = (q^2 - k^2)^2 sin(q b) cosh(pb b) - 4 k^2 pb q cos(q b) sinh(pb b) = 0
    (q = i qb below cs, with sin -> i sinh, cos -> cosh). The root is followed down from the
    low-frequency plate speed 2 cs sqrt(1 - cs^2/cp^2) with scipy's brentq."""
    w, b = 2 * np.pi * freq, thickness / 2

    def F(c):
        k = w / c
        pb = np.sqrt(k ** 2 - (w / cp) ** 2)
        q2 = (w / cs) ** 2 - k ** 2
        if q2 >= 0:
            q = np.sqrt(q2)
            return (q2 - k ** 2) ** 2 * np.sin(q * b) * np.cosh(pb * b) - 4 * k ** 2 * pb * q * np.cos(q * b) * np.sinh(pb * b)
        qb = np.sqrt(-q2)
        return (qb ** 2 + k ** 2) ** 2 * np.sinh(qb * b) * np.cosh(pb * b) - 4 * k ** 2 * pb * qb * np.cosh(qb * b) * np.sinh(pb * b)

    c_plate = 2 * cs * np.sqrt(1 - cs ** 2 / cp ** 2)
    grid = np.linspace(c_plate * (1 - 1e-9), 0.5 * cs, 2000)
    vals = np.array([F(c) for c in grid])
    change = np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))
    if change.size == 0:
        raise ValueError(f"no S0 root below the plate speed at f = {freq} Hz")
    k = change[0]
    return float(brentq(F, grid[k + 1], grid[k], xtol=1e-14))


def phase_velocity(trace_a, trace_b, dx: float, dt: float, freqs):
    """Phase velocity [m/s] at `freqs` [Hz] from two traces dx apart: c = 2 pi f dx / dphi, with
    dphi the unwrapped phase lag of b behind a in their Fourier transforms (zero-padded 8x)."""
    n = 8 * len(trace_a)
    fa, fb = np.fft.rfft(trace_a, n), np.fft.rfft(trace_b, n)
    f = np.fft.rfftfreq(n, dt)
    lag = np.unwrap(np.angle(fa) - np.angle(fb))
    return 2 * np.pi * np.asarray(freqs) * dx / np.interp(freqs, f, lag)
