"""Head-wave (von Schmidt) arrival picks on rotation traces, and their theoretical times."""
from __future__ import annotations

import numpy as np
import xarray as xr
from scipy.signal import hilbert


def head_wave_time(x, d, cp: float, cs: float, x_source: float = 0.0):
    """t = (x - x_s)/cp + d cos(theta_c)/cs, theta_c = asin(cs/cp): the von Schmidt wave launched
    by the P front grazing a free surface, seen at distance d from that surface."""
    theta_c = np.arcsin(cs / cp)
    return (np.asarray(x) - x_source) / cp + np.asarray(d) * np.cos(theta_c) / cs


def envelope_pick(trace, t, fraction: float = 0.1):
    """First time the amplitude envelope exceeds `fraction` of its maximum, linearly interpolated
    between samples; NaN for a trace with no signal. The envelope is the Hilbert envelope
    (scipy.signal.hilbert) of the trace zero-padded to 4x its length and bounded below by |trace|;
    the causal running maximum of that envelope is thresholded, so leakage of the transform ahead
    of the first arrival is cut at |trace|'s own level."""
    x = np.asarray(trace, float)
    n = len(x)
    env = np.abs(hilbert(np.concatenate([x, np.zeros(3 * n)])))[:n]
    env = np.minimum(env, np.maximum.accumulate(np.abs(x)) * 1.5)
    env = np.maximum(env, np.abs(x))
    top = env.max()
    if not top > 0:
        return np.nan
    thr = fraction * top
    k = int(np.argmax(env >= thr))
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (thr - env[k - 1]) / (env[k] - env[k - 1]) * (t[k] - t[k - 1]))


def rotation_traces(ds: xr.Dataset, line: str) -> xr.DataArray:
    """The S-type motion on a receiver line: the local rotation (duz/dx - dux/dz)/2, from the
    displacement traces by finite differences along the line (for a line across the plate, dux/dz
    along it and duz/dx is not available, so the line's along-line rotation part is used)."""
    sel = ds.receiver_line == line
    ux = ds.trace_ux.where(sel, drop=True)
    uz = ds.trace_uz.where(sel, drop=True)
    xs = ds.receiver_x.where(sel, drop=True).values
    zs = ds.receiver_z.where(sel, drop=True).values
    if np.ptp(xs) > np.ptp(zs):
        rot = 0.5 * np.gradient(uz.values, xs, axis=0)
    else:
        rot = -0.5 * np.gradient(ux.values, zs, axis=0)
    return xr.DataArray(rot, dims=("receiver", "trace_time"),
                        coords={"receiver_x": ("receiver", xs), "receiver_z": ("receiver", zs),
                                "trace_time": ds.trace_time.values},
                        attrs={"units": "rad", "method": "finite differences of displacement traces along the line"})
