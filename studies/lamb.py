"""Lamb's problem for both solvers: a vertical line load (Ricker, f0 = 2 Hz) on the free top face, run
on half the free block (`lamb_half_block`): the load line is a symmetry edge (the MPS mirrors its
particles across it, mps.edges; the FDM its grid), and the right and bottom edges lie so far that no
echo reaches a receiver before the run ends (scene.presets.lamb_block_reflection_margin), so both
solvers run the same scene, whose fields are the whole block's (tests/mps/test_edges.py) at 0.56 of
its particles. The load is a surface traction in the FDM (fdm.loads) and in the MPS lsmps scheme
(through the surface particle's constrained fit, mps.lsmps), a force on the surface particle in the
other MPS schemes.

Resolution is counted in points per minimum wavelength, cS / (2.5 f0) / h: at 2.5 f0 the
Ricker's amplitude spectrum is 3 % of its peak. Measures per run, against compare.exact (the
discrete-wavenumber solution, shared with nothing in the solvers): the peak-normalised misfit
max |d - d_exact| / max |d_exact| and the relative L2 misfit of ux and uz at every receiver; on
the surface uz traces, the Rayleigh pulse's peak (compare.picks.peak_pick within one period of
t0 + x/cR) against the same pick on the exact traces: the arrival error [s] and the amplitude
ratio; the cost (studies.common.COST_MEASURE); the order, the log-log slope of the worst surface
misfit against spacing.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from compare.exact import lamb_misfits, lamb_reference
from compare.picks import peak_pick
from scene import Scene, load_scene
from scene.parts import RICKER_CORNER

from .common import COST_MEASURE, LSMPS_COURANT, RANGE, PerMode, loglog_order, open_result, scene_cost, slope_guides, step_fraction
from .sweep import Job, run_jobs
from .text import figures_of, fmt, order_text, orders_text, table
from .verdicts import Cell, ladder_cells

if TYPE_CHECKING:
    from matplotlib.figure import Figure

SCENE = "lamb_half_block"
BLOCK = "lamb_block"  # the whole block, whose half SCENE is
CORNER = RICKER_CORNER  # the upper corner frequency in units of the Ricker's f0
SPACINGS = PerMode(smoke=[0.025, 0.0125], quick=[0.0125, 0.00625], full=[0.0125, 0.00625, 0.003125, 0.0015625])
# the MPS stops at 40 points per wavelength: at 80 (1.97 M particles x 3860 steps) one run would cost about
# eight times the 40-point run, some 45 min per scheme on one core
MPS_FINEST = PerMode(smoke=0.025, quick=0.0125, full=0.003125)  # the quick mode's MPS runs at 10 points only
PLOT_DT = 0.005  # s: the common time axis of the stored traces (each run samples at its own dt)
METHODS = (("fdm", {"order": 2}, "FDM o2"), ("fdm", {"order": 4, "courant": 0.4}, "FDM o4"),
           ("mps", {"scheme": "paper"}, "MPS paper"), ("mps", {"scheme": "corrected"}, "MPS corrected"),
           ("mps", {"scheme": "tlsph"}, "MPS tlsph"), ("mps", {"scheme": "lsmps", "courant": LSMPS_COURANT}, "MPS lsmps"))
COMPONENTS = ("ux", "uz")


def points_per_wavelength(sc: Scene, h: float) -> float:
    """The scene's shortest wavelength over h: cS / (CORNER f0) / h for a line-load scene."""
    return sc.shortest_wavelength() / h


def jobs(mode: str) -> dict[tuple[str, float], Job]:
    out = {}
    for solver, cfg, name in METHODS:
        for h in SPACINGS[mode]:
            if solver == "mps" and h < MPS_FINEST[mode]:
                continue
            out[(name, h)] = Job(solver, SCENE, {**cfg, "spacing": h})
    for solver, cfg, name in METHODS:  # the symmetry check: the whole block at the coarsest spacing
        out[(name, "block")] = Job(solver, BLOCK, {**cfg, "spacing": SPACINGS[mode][0]})
    return out


def rayleigh_picks(sc: Scene, ds: xr.Dataset, traces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(time, value) of the Rayleigh pulse's peak on each receiver's uz trace (NaN for buried
    receivers) of a run of the line-load scene sc: the largest |uz| within one period of t0 + x/cR."""
    f = sc.forces[0]
    m = sc.material
    cr = m.cR(2)
    period = f.wavelet.period
    t0 = 1.5 * period  # the Ricker's centre (scene.wavelets.ricker)
    t = ds.trace_time.values
    times, values = np.full(ds.sizes["receiver"], np.nan), np.full(ds.sizes["receiver"], np.nan)
    for r, (x, z) in enumerate(zip(ds.receiver_x.values, ds.receiver_z.values)):
        if np.isclose(z, sc.geometry.Lz):
            arrival = t0 + abs(x - f.x) / cr
            times[r], values[r] = peak_pick(traces[r], t, arrival - period, arrival + period)
    return times, values


def runs(mode: str) -> list[Job]:
    return list(jobs(mode).values())


def compute(outdir: Path, mode: str = "full", scheduler: str | None = None) -> xr.Dataset:
    todo = jobs(mode)
    files = run_jobs(outdir, runs(mode), scheduler)
    names = [m[2] for m in METHODS]
    hs = SPACINGS[mode]
    sc = load_scene(SCENE)
    receivers = sc.receivers.coordinates()
    shape = (len(names), len(hs), len(receivers))
    peak, l2 = np.full(shape + (2,), np.nan), np.full(shape + (2,), np.nan)
    t_err, amp = np.full(shape, np.nan), np.full(shape, np.nan)
    cost, fraction = np.full(shape[:2], np.nan), np.full(shape[:2], np.nan)
    cost_range = {r: np.full(shape[:2], np.nan) for r in RANGE}
    t_plot = np.arange(0.0, sc.duration + 1e-9, PLOT_DT)
    traces = np.full(shape + (len(t_plot),), np.nan)
    exact_trace = np.full((len(receivers), len(t_plot)), np.nan)
    exact_picks = None
    symmetry = np.full(len(names), np.nan)
    for (name, h), job in todo.items():
        if h == "block":
            half = todo[(name, hs[0])]
            if job in files and half in files:  # both misfits are against the same exact traces
                symmetry[names.index(name)] = float(np.max(np.abs(lamb_misfits(open_result(files[job]), "peak")
                                                                  - lamb_misfits(open_result(files[half]), "peak"))))
            continue
        if job not in files:
            continue
        run = open_result(files[job])
        m, k = names.index(name), hs.index(h)
        n = run.sizes["receiver"]
        peak[m, k] = lamb_misfits(run, "peak").reshape(2, n).T
        l2[m, k] = lamb_misfits(run, "l2").reshape(2, n).T
        traces[m, k] = [np.interp(t_plot, run.trace_time.values, u) for u in run.trace_uz.values]
        if exact_picks is None:
            exact_uz = lamb_reference(run)[1]
            exact_picks = rayleigh_picks(sc, run, exact_uz)
            exact_trace[:] = [np.interp(t_plot, run.trace_time.values, u) for u in exact_uz]
        times, values = rayleigh_picks(sc, run, run.trace_uz.values)
        t_err[m, k] = times - exact_picks[0]
        amp[m, k] = values / exact_picks[1]
        cost[m, k], fraction[m, k] = scene_cost(run), step_fraction(run)
        for r in RANGE:
            cost_range[r][m, k] = scene_cost(run, r)
    surface = np.isclose(np.array(receivers)[:, 1], sc.geometry.Lz)
    worst = np.nanmax(np.where(surface[None, None, :, None], peak, np.nan), axis=(2, 3)) if np.isfinite(peak).any() \
        else np.full(shape[:2], np.nan)
    slope = np.array([loglog_order(hs, worst[m]) for m in range(len(names))])
    rc = np.array(receivers)
    dims = ("scheme", "spacing", "receiver")
    ds = xr.Dataset(
        {"misfit_peak": (dims + ("component",), peak), "misfit_l2": (dims + ("component",), l2),
         "worst_surface_misfit": (("scheme", "spacing"), worst), "rayleigh_time_error": (dims, t_err),
         "rayleigh_amplitude_ratio": (dims, amp), "cpu_time_s": (("scheme", "spacing"), cost),
         "step_fraction": (("scheme", "spacing"), fraction, {"units": "1", "long_name": "time step over the solver's stable limit"}),
         **{f"cpu_time_{r}_s": (("scheme", "spacing"), cost_range[r], {"units": "s", "long_name": RANGE[r]}) for r in RANGE},
         "trace_uz": (dims + ("time",), traces), "exact_uz": (("receiver", "time"), exact_trace),
         "order": (("scheme",), slope), "symmetry_check": (("scheme",), symmetry)},
        coords={"scheme": names, "spacing": hs, "receiver": np.arange(len(receivers)), "component": list(COMPONENTS),
                "solver": ("scheme", [m[0] for m in METHODS]),
                "points_per_wavelength": ("spacing", [points_per_wavelength(sc, h) for h in hs]),
                "time": t_plot, "receiver_x": ("receiver", rc[:, 0]), "receiver_z": ("receiver", rc[:, 1]),
                "surface": ("receiver", surface.astype("int8"))})
    ds.misfit_peak.attrs.update(units="1", long_name="peak-normalised misfit max|d - d_exact| / max|d_exact|")
    ds.misfit_l2.attrs.update(units="1", long_name="relative L2 misfit ||d - d_exact|| / ||d_exact||")
    ds.worst_surface_misfit.attrs.update(units="1", long_name="worst peak-normalised misfit over the surface receivers")
    ds.rayleigh_time_error.attrs.update(units="s", long_name="Rayleigh pulse peak time minus the exact one")
    ds.rayleigh_amplitude_ratio.attrs.update(units="1", long_name="Rayleigh pulse peak value over the exact one")
    ds.cpu_time_s.attrs.update(units="s", long_name="cost of the run", method=COST_MEASURE)
    ds.trace_uz.attrs.update(units="m", long_name="vertical displacement at the receiver (interpolated to time)")
    ds.exact_uz.attrs.update(units="m", long_name="exact vertical displacement (compare.exact)")
    ds.time.attrs.update(units="s", long_name="time", standard_name="time")
    ds.order.attrs.update(units="1", long_name="log-log slope of the worst surface misfit against spacing")
    ds.symmetry_check.attrs.update(units="1", long_name=f"largest |misfit on {SCENE} - misfit on {BLOCK}| at the coarsest spacing",
                                   method="the half block with its symmetry edge against the whole block (peak-normalised misfits)")
    ds.points_per_wavelength.attrs.update(units="1", long_name=f"cS / ({CORNER:g} f0) / spacing")
    ds.receiver_x.attrs.update(units="m", long_name="receiver x")
    ds.receiver_z.attrs.update(units="m", long_name="receiver z")
    ds.surface.attrs.update(units="1", long_name="1: the receiver is on the free surface")
    ds.attrs.update(mode=mode, scene=SCENE, source_x=sc.forces[0].x, method=__doc__.split("\n\n")[1].replace("\n", " ").strip(),
                    mps_finest_spacing=MPS_FINEST[mode], rayleigh_speed=sc.material.cR(2))
    return ds


def plot(ds: xr.Dataset) -> Figure:
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ppw = ds.points_per_wavelength.values
    for i, m in enumerate(ds.scheme.values):
        e = ds.worst_surface_misfit.sel(scheme=m).values
        ok = np.isfinite(e)
        if ok.any():
            ax.loglog(ppw[ok], e[ok], "o-" if str(m).startswith("FDM") else "s--", color=f"C{i}",
                      label=f"{m} (order {float(ds.order.sel(scheme=m)):.2f})")
    slope_guides(ax, ppw[0], 4 * ppw[0], 0.02, falling=True)  # below the data
    ax.xaxis.set_minor_formatter(plt.NullFormatter())
    ax.set_xticks(ppw, [f"{p:.0f}" for p in ppw])
    ax.set_xlabel("points per minimum wavelength, cS / (2.5 f0) / h")
    ax.set_ylabel("worst surface misfit, peak-normalised")
    ax.set_title("Lamb's problem on a free block: misfit against the exact solution", fontsize=9)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    fig.tight_layout()
    return fig


def plot_traces(ds: xr.Dataset) -> Figure:
    import matplotlib.pyplot as plt
    surface = np.flatnonzero(ds.surface.values.astype(bool))
    h = ds.spacing.values[min(1, ds.sizes["spacing"] - 1)]
    ppw = float(ds.points_per_wavelength.sel(spacing=h))
    fig, axes = plt.subplots(len(surface), 1, figsize=(7.5, 1.9 * len(surface) + 0.6), sharex=True)
    t = ds.time.values
    for ax, r in zip(np.atleast_1d(axes), surface):
        ax.plot(t, 1e3 * ds.exact_uz.isel(receiver=r), "k", lw=2.2, label="exact")
        for i, m in enumerate(ds.scheme.values):
            u = ds.trace_uz.sel(scheme=m, spacing=h).isel(receiver=r).values
            if np.isfinite(u).any():
                ax.plot(t, 1e3 * u, color=f"C{i}", lw=1, label=str(m))
        offset = float(ds.receiver_x[r]) - float(ds.attrs["source_x"])
        ax.set_ylabel(f"uz [mm]\n{offset:.1f} m", fontsize=8)
    np.atleast_1d(axes)[0].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    np.atleast_1d(axes)[0].set_title(f"Surface traces at {ppw:.0f} points per wavelength (h = {h:g} m) against the exact "
                                     "solution; the large pulse is the Rayleigh wave", fontsize=9)
    np.atleast_1d(axes)[-1].set_xlabel("time [s]")
    fig.tight_layout()
    return fig


# --- the study's report text: its section, findings and captions (read by report/) ---


def section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    rows = []
    surface = ds.surface.values.astype(bool)
    for m in ds.scheme.values:
        for h, ppw in zip(ds.spacing.values, ds.points_per_wavelength.values):
            at = {"scheme": m, "spacing": h}
            worst = float(ds.worst_surface_misfit.sel(at))
            if not np.isfinite(worst):
                continue
            dt = ds.rayleigh_time_error.sel(at).values[surface]
            amp = ds.rayleigh_amplitude_ratio.sel(at).values[surface]
            l2 = float(np.nanmax(ds.misfit_l2.sel(at).values[surface]))
            buried = float(np.nanmax(ds.misfit_peak.sel(at).values[~surface])) if (~surface).any() else np.nan
            rows.append([m, f"{ppw:.1f}", f"{worst:.2%}", f"{l2:.2%}", f"{buried:.2%}",
                         f"{1e3 * np.nanmin(dt):+.1f} .. {1e3 * np.nanmax(dt):+.1f}",
                         f"{np.nanmin(amp):.3f} .. {np.nanmax(amp):.3f}", fmt(float(ds.cpu_time_s.sel(at)))])
        order = float(ds.order.sel(scheme=m))
        e = ds.worst_surface_misfit.sel(scheme=m).values
        ok = np.isfinite(e)
        if ok.any():
            findings.append(f"Lamb's problem ({ds.attrs.get('scene', 'lamb')}), {m}: worst surface misfit (peak-normalised) "
                            + ", ".join(f"{100 * x:.3g} %" for x in e[ok]) + " at "
                            + ", ".join(f"{p:.0f}" for p in ds.points_per_wavelength.values[ok])
                            + f" points per wavelength (order {order_text(order)}).")
    if "symmetry_check" in ds:
        checks = {str(m): float(ds.symmetry_check.sel(scheme=m)) for m in ds.scheme.values}
        findings.append(f"Lamb's problem, symmetry check: the half block ({ds.attrs.get('scene')}) and the whole block differ "
                        "in their misfits by at most " + ", ".join(f"{v:.1e} ({m})" for m, v in checks.items()
                                                                   if np.isfinite(v)) + " at the coarsest spacing.")
    text = (ds.attrs.get("method", "") + f" Rayleigh speed {float(ds.attrs.get('rayleigh_speed', np.nan)):.4f} m/s. "
            f"The MPS is run up to h = {float(ds.attrs.get('mps_finest_spacing', np.nan)):g} m.")
    sections.append(dict(id="lamb", title="Lamb's problem: near-surface waves in both solvers", text=text,
                         tables=[table(["method", "points/wavelength", "worst surface misfit (peak)", "worst surface L2",
                                         "buried misfit (peak)", "Rayleigh peak time error [ms]", "Rayleigh amplitude ratio",
                                         "CPU [s]"], rows)],
                         images=figures_of(studies / "lamb", {"plot": "Lamb's problem: worst surface misfit against the exact "
                                           "solution against points per wavelength. Observed orders: "
                                           + orders_text({str(m): float(ds.order.sel(scheme=m)) for m in ds.scheme.values})
                                           + "."})))


def matrix(ds: xr.Dataset) -> list[Cell]:
    """Rayleigh waves on Lamb's block: the worst peak-normalised surface misfit against the exact solution."""
    wavelength = float(ds.points_per_wavelength[0] * ds.spacing[0])
    return ladder_cells("Rayleigh waves on Lamb's block", ds.worst_surface_misfit.values, ds.cpu_time_s.values,
                        [str(m) for m in ds.scheme.values], [str(s) for s in ds.solver.values], ds.spacing.values,
                        wavelength, "worst surface misfit against the exact solution", "surface waves", "lamb",
                        ds.attrs.get("mode", "?"))
