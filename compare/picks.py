"""Arrival picks: head-wave (von Schmidt) picks on rotation traces and their theoretical times,
the peak of a windowed pulse (the Rayleigh wave of Lamb's problem)."""
from __future__ import annotations

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike

from ._runs import line_mask, run_scene


def head_wave_time(x: ArrayLike, d: ArrayLike, cp: float, cs: float, x_source: float = 0.0) -> np.ndarray:
    """t = (x - x_s)/cp + d cos(theta_c)/cs, theta_c = asin(cs/cp): the von Schmidt wave launched
    by the P front grazing a free surface, seen at distance d from that surface."""
    theta_c = np.arcsin(cs / cp)
    return (np.asarray(x) - x_source) / cp + np.asarray(d) * np.cos(theta_c) / cs


def analytic_signal(x: np.ndarray) -> np.ndarray:
    """x + i H[x] by the FFT (Marple 1999), the algorithm of scipy.signal.hilbert: the spectrum's
    negative frequencies zeroed and its positive ones doubled. Written here because importing
    scipy.signal costs the command line about a second."""
    n = len(x)
    h = np.zeros(n)
    h[0] = 1.0
    if n % 2 == 0:
        h[n // 2] = 1.0
        h[1:n // 2] = 2.0
    else:
        h[1:(n + 1) // 2] = 2.0
    return np.fft.ifft(np.fft.fft(x) * h)


def envelope_pick(trace: np.ndarray, t: np.ndarray, fraction: float = 0.1) -> float:
    """First time the amplitude envelope exceeds `fraction` of its maximum, linearly interpolated
    between samples; NaN for a trace with no signal. The envelope is the Hilbert envelope
    (analytic_signal) of the trace zero-padded to 4x its length and bounded below by |trace|;
    the causal running maximum of that envelope is thresholded, so leakage of the transform ahead
    of the first arrival is cut at |trace|'s own level. Without that clamp the picks on the plate's
    curl traces come 11-39 ms early (the first lobe has a net area, whose transform leaks far
    ahead); with it the reference FDM's picks lie within 1-2 ms of the head-wave time. Known bias:
    on a burst with about one carrier cycle in its rise the clamp binds and the pick is late by up
    to a quarter period (7.6 samples for an 8 Hz burst with s = 0.08 s at some carrier phases)."""
    x = np.asarray(trace, float)
    n = len(x)
    env = np.abs(analytic_signal(np.concatenate([x, np.zeros(3 * n)])))[:n]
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
    """The S-type motion on a receiver line: the local rotation (duz/dx - dux/dz)/2. When the run
    recorded `trace_curl` (output field "curl": both solvers, one node operator) it is that;
    otherwise a fallback from the displacement traces by differences along the line only (half
    the curl: duz/dx/2 along a line, -dux/dz/2 across one), which the P wave also feeds near a
    free face, so picks from it come early."""
    sel = ds.receiver_line == line
    if "trace_curl" in ds:
        c = ds.trace_curl.where(sel, drop=True)
        return xr.DataArray(c.values, dims=("receiver", "trace_time"),
                            coords={"receiver_x": ("receiver", ds.receiver_x.where(sel, drop=True).values),
                                    "receiver_z": ("receiver", ds.receiver_z.where(sel, drop=True).values),
                                    "trace_time": ds.trace_time.values},
                            attrs={"units": "rad", "method": "trace_curl: (duz/dx - dux/dz)/2 from node displacements"})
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


def first_lobe_lag(trace: np.ndarray, t: np.ndarray, t_pick: float, t_end: float, level: float = 0.5) -> float:
    """Rise time of an arrival: from `t_pick` to the first local extremum of the trace after it
    whose |value| is at least `level` of the trace's max |value| in [t_pick, t_end] (the first
    lobe's peak, parabolically refined between samples); NaN if there is none."""
    x, t = np.asarray(trace, float), np.asarray(t, float)
    if not np.isfinite(t_pick):
        return np.nan
    inside = np.flatnonzero((t >= t_pick) & (t <= t_end))
    if inside.size < 3:
        return np.nan
    a = np.abs(x)
    top = a[inside].max()
    for k in inside[1:-1]:
        if a[k] >= level * top and a[k] >= a[k - 1] and a[k] >= a[k + 1]:
            den = a[k - 1] - 2 * a[k] + a[k + 1]
            shift = 0.5 * (a[k - 1] - a[k + 1]) / den if den != 0 else 0.0
            return float(t[k] + shift * (t[k + 1] - t[k]) - t_pick)
    return np.nan


def _window_max(traces, t, t0, t1):
    """max |trace| of each trace over its own window [t0_i, t1_i]."""
    inside = (t[None, :] >= np.asarray(t0)[:, None]) & (t[None, :] <= np.asarray(t1)[:, None])
    return np.max(np.where(inside, np.abs(traces), 0.0), axis=1)


def head_wave_picks(ds: xr.Dataset, line: str = "top_1", lo: float = 0.3, hi: float = 0.9,
                    fraction: float = 0.1, window: float | None = None) -> xr.Dataset:
    """Head-wave picks on a receiver line of a 2D plate run, against t = x/cp + d cos(theta_c)/cs.

    Along a line (x varies, d its distance from the nearer free face) the receivers with
    lo <= x <= hi are used; across a line (z varies) every receiver off the faces (d > 0). For
    each receiver: `pick` from `envelope_pick` (threshold `fraction` of
    the trace's envelope maximum) on the rotation from displacement differences
    (`rotation_traces`), `pick_particle` on the MPS particle rotation when the run has it,
    `theory`, `error` = pick - theory. Windows of length W (`window`, default the driven edge's
    period: one pulse) from a quarter W before an arrival to half a W after it isolate each
    event: `amplitude_ratio` is the head wave's size against the direct P wave's, both
    dimensionless, max |rotation| in the window around the head-wave time over the line divided
    by max |du_x/dx| (the P wave's strain) in the window around x/cp; `rise_lag` is the head
    wave's shape, the time from the pick to its first lobe's peak (`first_lobe_lag`), per
    receiver and as the line's median: an arrival on time but smeared out has a long rise."""
    scene = run_scene(ds)
    cp, cs = scene.material.cp(2), scene.material.cs()
    sel = line_mask(ds, line)
    rot = rotation_traces(ds, line)
    xs, zs = rot.receiver_x.values, rot.receiver_z.values
    Lz = scene.geometry.Lz
    d = np.minimum(zs, Lz - zs)
    along = np.ptp(xs) > np.ptp(zs)
    keep = (xs >= lo) & (xs <= hi) if along else (d > 1e-9)
    t = rot.trace_time.values
    picks = np.array([envelope_pick(tr, t, fraction) for tr in rot.values[keep]])
    theory = head_wave_time(xs[keep], d[keep], cp, cs)
    data = {"pick": ("receiver", picks), "theory": ("receiver", theory), "error": ("receiver", picks - theory),
            "direct_p_time": ("receiver", xs[keep] / cp)}
    if "trace_rotation" in ds:
        own = ds.trace_rotation.values[sel][keep]
        data["pick_particle"] = ("receiver", np.array([envelope_pick(tr, t, fraction) for tr in own]))
    if window is None:
        drives = [b.wavelet for _, b in scene.edges() if b.kind == "driven"]
        window = drives[0].resolved_period(cp) if drives else float(t[-1] - t[0])
    ux = ds.trace_ux.values[sel]
    head_max = _window_max(rot.values[keep], t, theory - window / 4, theory + window / 2)
    if along:
        exx = np.gradient(ux, xs, axis=0)[keep]
        p_time = xs[keep] / cp
        ratio = float(head_max.max() / _window_max(exx, t, p_time - window / 4, p_time + window / 2).max())
    else:
        ratio = np.nan  # du_x/dx is not available from a line across the plate
    lags = np.array([first_lobe_lag(tr, t, p, th + window / 2) for tr, p, th in zip(rot.values[keep], picks, theory)])
    data["rise_lag"] = ("receiver", lags)
    out = xr.Dataset(data, coords={"receiver_x": ("receiver", xs[keep]), "receiver_z": ("receiver", zs[keep]),
                                   "distance_to_face": ("receiver", d[keep])})
    for v in ("pick", "theory", "error", "direct_p_time", "rise_lag") + (("pick_particle",) if "pick_particle" in data else ()):
        out[v].attrs["units"] = "s"
    out["amplitude_ratio"] = ((), ratio, {"units": "1", "long_name": "max |rotation| near the head-wave time / "
                                          "max |du_x/dx| near the P time, on the line"})
    out["median_rise_lag"] = ((), float(np.nanmedian(lags)) if np.isfinite(lags).any() else np.nan,
                              {"units": "s", "long_name": "median time from the pick to the first lobe's peak"})
    out["mean_abs_error"] = ((), float(np.nanmean(np.abs(picks - theory))), {"units": "s"})
    out.attrs.update(line=line, solver=ds.attrs["solver"], picker=f"Hilbert-envelope threshold at {fraction:g} of the maximum",
                     window=window,
                     theory="t = x/cp + d cos(asin(cs/cp))/cs (von Schmidt head wave, source at x = 0)")
    return out


HEAD_WAVE_RULE = ("a run shows the von Schmidt wave on a line d below the face when its curl picks lie closer to the "
                  "head-wave time than a third of the head wave's lag behind the P front, d cos(theta_c)/cs, and the "
                  "curl in a window around the head-wave time carries > 10 % of the P wave's strain in a window "
                  "around the P time")


def shows_head_wave(picks: xr.Dataset, cp: float, cs: float) -> bool:
    """Whether `head_wave_picks` of a line show the head wave (HEAD_WAVE_RULE)."""
    lag = float(picks.distance_to_face[0]) * np.sqrt(1 - (cs / cp) ** 2) / cs
    return bool(float(picks.mean_abs_error) < lag / 3 and float(picks.amplitude_ratio) > 0.1)


def peak_pick(trace: np.ndarray, t: np.ndarray, t_lo: float, t_hi: float) -> tuple[float, float]:
    """(time, value) of the largest |trace| sample in [t_lo, t_hi], refined by the parabola through
    it and its two neighbours (exact for a parabolic peak); NaNs when the window holds fewer than
    three samples."""
    x, t = np.asarray(trace, float), np.asarray(t, float)
    inside = np.flatnonzero((t >= t_lo) & (t <= t_hi))
    if inside.size < 3:
        return np.nan, np.nan
    k = int(inside[np.argmax(np.abs(x[inside]))])
    if k == 0 or k == len(x) - 1:
        return float(t[k]), float(x[k])
    a, b, c = x[k - 1], x[k], x[k + 1]
    curv = a - 2 * b + c
    shift = 0.0 if curv == 0 else 0.5 * (a - c) / curv
    dt = t[k + 1] - t[k]
    return float(t[k] + shift * dt), float(b - 0.25 * (a - c) * shift)
