"""Source time functions, in a registry filled by a decorator; each returns value and time derivative."""
from __future__ import annotations

from typing import Callable

import numpy as np
from numpy.typing import ArrayLike

WAVELETS: dict[str, Callable] = {}


def register(name: str) -> Callable[[Callable], Callable]:
    def deco(fn):
        WAVELETS[name] = fn
        return fn
    return deco


@register("sine")
def sine(t: ArrayLike, amplitude: float, period: float, cycles: float = 1.0, **_: object) -> tuple[np.ndarray, np.ndarray]:
    """A sin(2 pi t / T) for 0 <= t <= cycles T, zero after (the paper's drive).

    Its derivative jumps at t = 0 (a kink in the displacement), so any scheme driven by it
    converges at first order only.
    """
    t = np.asarray(t, dtype=float)
    on = (t >= 0) & (t <= cycles * period)
    w = 2 * np.pi / period
    return np.where(on, amplitude * np.sin(w * t), 0.0), np.where(on, amplitude * w * np.cos(w * t), 0.0)


@register("sine_hann4")
def sine_hann4(t: ArrayLike, amplitude: float, period: float, cycles: float = 1.0, **_: object) -> tuple[np.ndarray, np.ndarray]:
    """A sin(2 pi t/T) sin^4(pi t/(cycles T)) on [0, cycles T]: value and first four derivatives vanish
    at both ends, a smooth stand-in for the paper's drive in order tests."""
    t = np.asarray(t, dtype=float)
    D = cycles * period
    on = (t >= 0) & (t <= D)
    w, a = 2 * np.pi / period, np.pi / D
    s, c = np.sin(a * t), np.cos(a * t)
    win, dwin = s ** 4, 4 * a * s ** 3 * c
    val = amplitude * np.sin(w * t) * win
    der = amplitude * (w * np.cos(w * t) * win + np.sin(w * t) * dwin)
    return np.where(on, val, 0.0), np.where(on, der, 0.0)


@register("ricker")
def ricker(t: ArrayLike, amplitude: float, period: float, delay: float | None = None, **_: object) -> tuple[np.ndarray, np.ndarray]:
    """Ricker wavelet A (1 - 2 a) exp(-a), a = (pi f0 (t - t0))^2, f0 = 1/period, t0 = 1.5/f0 by default."""
    t = np.asarray(t, dtype=float)
    f0 = 1.0 / period
    t0 = 1.5 / f0 if delay is None else delay
    a = (np.pi * f0 * (t - t0)) ** 2
    val = amplitude * (1 - 2 * a) * np.exp(-a)
    da_dt = 2 * (np.pi * f0) ** 2 * (t - t0)
    der = amplitude * np.exp(-a) * da_dt * (2 * a - 3)
    return val, der
