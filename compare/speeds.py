"""Rayleigh-Lamb S0 dispersion of a plate, and phase and group velocity measured along a receiver line."""
from __future__ import annotations

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike

from ._runs import line_mask, run_scene


def _sinc_b(q2, b):
    """sin(q b)/q for q^2 >= 0 and sinh(|q| b)/|q| for q^2 < 0 (continuous through q = 0)."""
    q = np.sqrt(abs(q2))
    if q * b < 1e-8:
        return b
    return np.sin(q * b) / q if q2 >= 0 else np.sinh(q * b) / q


def _cos_b(q2, b):
    q = np.sqrt(abs(q2))
    return np.cos(q * b) if q2 >= 0 else np.cosh(q * b)


def rayleigh_lamb_symmetric(c: float, freq: float, thickness: float, cp: float, cs: float) -> float:
    """The symmetric Rayleigh-Lamb function at phase velocity c < cp (Achenbach 1973, eq. 6.124,
    tan(q b)/tan(p b) = -4 k^2 p q/(q^2 - k^2)^2, b = thickness/2), multiplied out and divided by
    q cosh(|p| b) k^4 so that it is real, finite and has no trivial root at c = cs:

        G(c) = ((q^2 - k^2)/k^2)^2 sin(q b)/q - 4 |p|/k^2 tanh(|p| b) cos(q b)

    with k = w/c, |p|^2 = k^2 - w^2/cp^2, q^2 = w^2/cs^2 - k^2 (sin, cos -> sinh, cosh for q^2 < 0).
    """
    w, b = 2 * np.pi * freq, thickness / 2
    k = w / c
    pb = np.sqrt(k ** 2 - (w / cp) ** 2)
    q2 = (w / cs) ** 2 - k ** 2
    return ((q2 - k ** 2) / k ** 2) ** 2 * _sinc_b(q2, b) - 4 * pb / k ** 2 * np.tanh(pb * b) * _cos_b(q2, b)


def s0_dispersion(freqs: ArrayLike, thickness: float, cp: float, cs: float) -> np.ndarray:
    """S0 phase velocity [m/s] at ascending `freqs` [Hz], followed continuously from the
    low-frequency plate speed c_plate = 2 cs sqrt(1 - cs^2/cp^2): at each frequency the root of
    `rayleigh_lamb_symmetric` is bracketed just below the previous one and refined by brentq, so the
    branch is never confused with S1, S2, ... whose phase velocities lie above S0's."""
    from scipy import optimize  # on use: importing scipy.optimize costs the command line about half a second
    freqs = np.atleast_1d(np.asarray(freqs, float))
    if np.any(np.diff(freqs) < 0) or freqs[0] <= 0:
        raise ValueError("freqs must be positive and ascending")
    c_plate = 2 * cs * np.sqrt(1 - cs ** 2 / cp ** 2)
    # a frequency ramp fine enough that S0 moves by < 0.2 % between steps
    f_low = min(freqs[0], 1e-3 * cs / thickness)
    ramp = np.unique(np.concatenate([np.geomspace(f_low, freqs[-1], 400), freqs]))
    c_prev, out = c_plate * (1 - 1e-9), {}
    for f in ramp:
        g = lambda c: rayleigh_lamb_symmetric(c, f, thickness, cp, cs)
        hi = min(c_prev * (1 + 1e-6), c_plate * (1 - 1e-12))
        lo = hi
        for _ in range(2000):
            lo = hi * (1 - 2e-3)
            if np.sign(g(lo)) != np.sign(g(hi)):
                break
            hi = lo
        else:
            raise ValueError(f"lost the S0 branch at f = {f} Hz")
        c_prev = optimize.brentq(g, lo, hi, xtol=1e-14, rtol=1e-13)
        out[f] = c_prev
    return np.array([out[f] for f in freqs])


def s0_group_velocity(freqs: ArrayLike, thickness: float, cp: float, cs: float) -> np.ndarray:
    """S0 group velocity d omega / d k [m/s], by central differences of k(omega) = omega / c(omega)."""
    freqs = np.atleast_1d(np.asarray(freqs, float))
    df = 1e-4 * freqs
    c_lo = s0_dispersion(freqs - df, thickness, cp, cs)
    c_hi = s0_dispersion(freqs + df, thickness, cp, cs)
    k_lo, k_hi = 2 * np.pi * (freqs - df) / c_lo, 2 * np.pi * (freqs + df) / c_hi
    return 2 * np.pi * 2 * df / (k_hi - k_lo)


def line_phase_velocity(traces: np.ndarray, x: np.ndarray, dt: float, freqs: ArrayLike) -> np.ndarray:
    """Phase velocity [m/s] at `freqs` [Hz] along a receiver line: the phase of each trace's Fourier
    component at f, unwrapped along the line (receivers closer than half a wavelength, so each step
    is unambiguous) and fitted by least squares, phi(x) = phi0 - k x; c = 2 pi f / k. This avoids
    the 2 pi ambiguity of a two-trace phase lag. traces: (n_receivers, n_times); x ascending [m]."""
    traces = np.asarray(traces, float)
    x = np.asarray(x, float)
    t = np.arange(traces.shape[1]) * dt
    out = []
    for f in np.atleast_1d(freqs):
        spec = traces @ np.exp(2j * np.pi * f * t)   # e^{+i w t}: a wave e^{i(kx - wt)} gives phase k x
        phi = np.unwrap(np.angle(spec))
        k = np.polyfit(x, phi, 1)[0]
        out.append(2 * np.pi * f / k)
    return np.array(out)


def line_group_velocity(traces: np.ndarray, x: np.ndarray, dt: float, freq: float, rel_step: float = 0.05) -> float:
    """Group velocity d omega / d k [m/s] at `freq` along a receiver line: the wavenumbers
    k = 2 pi f / c of `line_phase_velocity` at f (1 -+ rel_step), centrally differenced. (An
    envelope-peak time fit was tried and rejected: on a 1 m line the band-pass it needs either
    averages cg over a band where S0 is strongly dispersive or rings longer than the record.)"""
    f_lo, f_hi = freq * (1 - rel_step), freq * (1 + rel_step)
    c_lo, c_hi = line_phase_velocity(traces, x, dt, [f_lo, f_hi])
    return 2 * np.pi * (f_hi - f_lo) / (2 * np.pi * f_hi / c_hi - 2 * np.pi * f_lo / c_lo)


def guided_wave_speeds(ds: xr.Dataset, line: str, freqs: ArrayLike, thickness: float) -> xr.Dataset:
    """Phase (`line_phase_velocity`) and group (`line_group_velocity`) velocity of ux along a
    receiver line of a run, beside the Rayleigh-Lamb S0 values for a plate of `thickness` made of
    the run's material (plane strain)."""
    mat = run_scene(ds).material
    sel = line_mask(ds, line)
    tr, x = ds.trace_ux.values[sel], ds.receiver_x.values[sel]
    dt = float(ds.trace_time[1] - ds.trace_time[0])
    freqs = np.asarray(freqs, float)
    cp, cs = mat.cp(2), mat.cs()
    out = xr.Dataset({
        "phase_velocity": ("frequency", line_phase_velocity(tr, x, dt, freqs)),
        "group_velocity": ("frequency", np.array([line_group_velocity(tr, x, dt, f) for f in freqs])),
        "s0_phase_velocity": ("frequency", s0_dispersion(freqs, thickness, cp, cs)),
        "s0_group_velocity": ("frequency", s0_group_velocity(freqs, thickness, cp, cs)),
    }, coords={"frequency": freqs})
    for v in out.data_vars:
        out[v].attrs["units"] = "m s-1"
    out.frequency.attrs["units"] = "Hz"
    out.attrs.update(line=line, solver=ds.attrs["solver"],
                     method="phase: Fourier phase unwrapped along the line, LSQ slope; group: central "
                            "difference of the measured k(omega); S0: Rayleigh-Lamb root (brentq)")
    return out
