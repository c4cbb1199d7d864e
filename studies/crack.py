"""The paper's plate with a crack across the incident P wave's path (presets crack_internal, an
internal crack at x = 0.4 m over z = 0.05-0.14 m, and crack_notch, a notch from the top face down to
z = 0.10 m), with the smooth drive; every MPS scheme against the converged FDM (order 2, the finest
spacing of the mode, which is the reference).

Measures per run: the displacement error, relative L2 over every shared snapshot
(compare.norms.window_error) on the coarser run's nodes; the scattered wave, the ux trace of the
cracked run minus that of the same method's uncracked run at the receivers behind the crack (x =
0.6 and 0.8 m; top face, mid-plane, bottom face): its arrival (compare.picks.envelope_pick at 10 %
of the envelope's peak) minus the reference's, and its peak |ux| over the reference's; the tip gauge
strain, the ux difference across the crack line (x = 0.39 and 0.41 m) a gauge length of 0.01 m
beyond each tip, over 0.02 m, and its peak over the reference's and over the same method's
uncracked value (the tip's strain concentration); the cost (studies.common.COST_MEASURE); the
order, the log-log slope of the L2 error against spacing; and the self order, the slope of each
method's difference from its own run at half the spacing, which favours no method (against the
finest FDM, the FDM's runs approach their own reference as h -> h_ref and their order is inflated).
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from compare.norms import window_error
from compare.picks import envelope_pick
from scene import load_scene
from scene.presets import GAUGE

from .common import COST_MEASURE, PerMode, loglog_order, open_result, scene_cost, slope_guides
from .sweep import Job, run_jobs
from .text import figures_of, fmt, order_text, orders_text, span, table
from .verdicts import Cell, ladder_cells

if TYPE_CHECKING:
    from matplotlib.figure import Figure

SCENES = ("crack_internal", "crack_notch")
SPACINGS = PerMode(smoke={"fdm": [0.01, 0.005], "mps": [0.01]}, quick={"fdm": [0.01, 0.005, 0.0025], "mps": [0.01]},
            full={"fdm": [0.01, 0.005, 0.0025, 0.00125, 0.000625], "mps": [0.01, 0.005, 0.0025, 0.00125]})
METHODS = (("fdm", {"order": 2}, "FDM o2"), ("mps", {"scheme": "paper"}, "MPS paper"),
           ("mps", {"scheme": "corrected"}, "MPS corrected"), ("mps", {"scheme": "tlsph"}, "MPS tlsph"),
           ("mps", {"scheme": "lsmps"}, "MPS lsmps"))
BEHIND = 3  # the first receiver behind the crack: three ahead (x = 0.2 m), then six behind
N_BEHIND = 6
PLOT_DT = 0.004  # s: the common time axis of the stored traces


def uncracked_overrides() -> dict:
    """The uncracked plate both cracked scenes compare with: the crack_internal preset without its
    crack, with the receivers of both scenes (the scenes differ only in the crack and its tip
    gauges), so that one run per method and spacing serves both (`plain_for`)."""
    points = list(dict.fromkeys(tuple(p) for s in SCENES for p in load_scene(s).receivers.points))
    return {"cracks": [], "receivers.points": [list(p) for p in points]}


def plain_for(plain: xr.Dataset, scene: str) -> xr.Dataset:
    """The shared uncracked run's receivers in the order of `scene`'s own."""
    at = {(round(float(x), 9), round(float(z), 9)): k for k, (x, z) in enumerate(zip(plain.receiver_x.values, plain.receiver_z.values))}
    return plain.isel(receiver=[at[(round(p[0], 9), round(p[1], 9))] for p in load_scene(scene).receivers.points])


def jobs(mode: str) -> dict[tuple[str, str, float, bool], Job]:
    out, uncracked = {}, uncracked_overrides()
    for scene in SCENES:
        for solver, cfg, name in METHODS:
            for h in SPACINGS[mode][solver]:
                out[(scene, name, h, True)] = Job(solver, scene, {**cfg, "spacing": h})
                # the uncracked plate is its own mirror image: its upper half serves (scene.symmetry)
                out[(scene, name, h, False)] = Job(solver, SCENES[0], {**cfg, "spacing": h}, uncracked, half=True)
    return out


def gauge_strain(ds: xr.Dataset, n_tips: int) -> np.ndarray:
    """exx traces [tip, time] of the gauge pairs after the ahead/behind receivers."""
    ux = ds.trace_ux.values
    first = BEHIND + N_BEHIND
    return np.stack([(ux[first + 2 * k + 1] - ux[first + 2 * k]) / (2 * GAUGE) for k in range(n_tips)])


def runs(mode: str) -> list[Job]:
    """Every run compute reads, each once (the uncracked runs serve both scenes; studies.prefetch
    computes the report's runs in one sweep)."""
    return list(dict.fromkeys(jobs(mode).values()))


def compute(outdir: Path, mode: str = "full", scheduler: str | None = None) -> xr.Dataset:
    todo = jobs(mode)
    files = run_jobs(outdir, runs(mode), scheduler)
    names = [m[2] for m in METHODS]
    hs = sorted({h for v in SPACINGS[mode].values() for h in v}, reverse=True)
    h_ref = min(SPACINGS[mode]["fdm"])
    n_tips = max(len(load_scene(s).cracks) * 2 for s in SCENES)
    t_plot = np.arange(0.0, load_scene(SCENES[0]).duration + 1e-9, PLOT_DT)
    shape = (len(SCENES), len(names), len(hs))
    err, cost = np.full(shape, np.nan), np.full(shape, np.nan)
    arrival, amp = np.full(shape + (N_BEHIND,), np.nan), np.full(shape + (N_BEHIND,), np.nan)
    tip_ratio, tip_conc = np.full(shape + (n_tips,), np.nan), np.full(shape + (n_tips,), np.nan)
    scattered = np.full(shape + (N_BEHIND, len(t_plot)), np.nan)
    tip_trace = np.full(shape + (n_tips, len(t_plot)), np.nan)
    opened = lambda key: (None if todo[key] not in files else open_result(files[todo[key]]) if key[3]
                          else plain_for(open_result(files[todo[key]]), key[0]))
    # each method against itself at half the spacing: a convergence measure that favours no method
    # (against the finest FDM, the FDM's own runs approach their reference as h -> h_ref)
    step_diff = np.full(shape, np.nan)
    for s, scene in enumerate(SCENES):
        ref, ref_plain = opened((scene, "FDM o2", h_ref, True)), opened((scene, "FDM o2", h_ref, False))
        if ref is None or ref_plain is None:
            continue
        tips = len(load_scene(scene).receivers.points) - BEHIND - N_BEHIND
        tips //= 2
        t_ref = ref.trace_time.values
        ref_scat = ref.trace_ux.values[BEHIND:BEHIND + N_BEHIND] - ref_plain.trace_ux.values[BEHIND:BEHIND + N_BEHIND]
        ref_pick = np.array([envelope_pick(x, t_ref) for x in ref_scat])
        ref_peak = np.abs(ref_scat).max(axis=1)
        ref_tip = np.abs(gauge_strain(ref, tips)).max(axis=1)
        for m, name in enumerate(names):
            coarser = None  # the same method's run at the previous (twice the) spacing
            for k, h in enumerate(hs):
                key = (scene, name, h, True)
                if key not in todo:
                    continue
                run, plain = opened(key), opened((scene, name, h, False))
                if run is None or plain is None:
                    continue
                if coarser is not None and coarser[0] == k - 1:
                    step_diff[s, m, k - 1] = window_error(coarser[1], run)
                coarser = (k, run)
                t = run.trace_time.values
                scat = run.trace_ux.values[BEHIND:BEHIND + N_BEHIND] - plain.trace_ux.values[BEHIND:BEHIND + N_BEHIND]
                arrival[s, m, k] = [envelope_pick(x, t) for x in scat] - ref_pick
                amp[s, m, k] = np.abs(scat).max(axis=1) / ref_peak
                scattered[s, m, k] = [np.interp(t_plot, t, x) for x in scat]
                g, g_plain = gauge_strain(run, tips), gauge_strain(plain, tips)
                tip_ratio[s, m, k, :tips] = np.abs(g).max(axis=1) / ref_tip
                tip_conc[s, m, k, :tips] = np.abs(g).max(axis=1) / np.abs(g_plain).max(axis=1)
                tip_trace[s, m, k, :tips] = [np.interp(t_plot, t, x) for x in g]
                cost[s, m, k] = scene_cost(run)
                if not (name == "FDM o2" and h == h_ref):
                    err[s, m, k] = window_error(run, ref)
    order = np.array([[loglog_order(hs, err[s, m]) for m in range(len(names))] for s in range(len(SCENES))])
    self_order = np.array([[loglog_order(hs, step_diff[s, m]) for m in range(len(names))] for s in range(len(SCENES))])
    dims = ("scene", "scheme", "spacing")
    ds = xr.Dataset(
        {"error_l2": (dims, err), "cpu_time_s": (dims, cost), "order": (("scene", "scheme"), order),
         "step_difference": (dims, step_diff), "self_order": (("scene", "scheme"), self_order),
         "scattered_arrival_error": (dims + ("behind",), arrival), "scattered_amplitude_ratio": (dims + ("behind",), amp),
         "tip_strain_ratio": (dims + ("tip",), tip_ratio), "tip_strain_concentration": (dims + ("tip",), tip_conc),
         "scattered_ux": (dims + ("behind", "time"), scattered), "tip_strain": (dims + ("tip", "time"), tip_trace)},
        coords={"scene": list(SCENES), "scheme": names, "spacing": hs, "behind": np.arange(N_BEHIND), "tip": np.arange(n_tips),
                "time": t_plot, "solver": ("scheme", [m[0] for m in METHODS])})
    pts = load_scene(SCENES[0]).receivers.points[BEHIND:BEHIND + N_BEHIND]
    ds = ds.assign_coords(behind_x=("behind", [p[0] for p in pts]), behind_z=("behind", [p[1] for p in pts]))
    ds.error_l2.attrs.update(units="1", long_name="relative L2 displacement error against the reference FDM, all snapshots")
    ds.cpu_time_s.attrs.update(units="s", long_name="cost of the cracked run", method=COST_MEASURE)
    ds.order.attrs.update(units="1", long_name="log-log slope of the L2 error against spacing")
    ds.step_difference.attrs.update(units="1", long_name="relative L2 difference of the run at h from the same method's at h/2")
    ds.self_order.attrs.update(units="1", long_name="log-log slope of step_difference against spacing (the method against "
                                                    "itself, favouring no method)")
    ds.scattered_arrival_error.attrs.update(units="s", long_name="scattered wave's pick minus the reference's")
    ds.scattered_amplitude_ratio.attrs.update(units="1", long_name="scattered wave's peak |ux| over the reference's")
    ds.tip_strain_ratio.attrs.update(units="1", long_name="peak tip gauge strain over the reference's")
    ds.tip_strain_concentration.attrs.update(units="1", long_name="peak tip gauge strain, cracked over uncracked plate")
    ds.scattered_ux.attrs.update(units="m", long_name="ux of the cracked minus the uncracked run (interpolated to time)")
    ds.tip_strain.attrs.update(units="1", long_name="tip gauge strain exx (interpolated to time)")
    ds.time.attrs.update(units="s", long_name="time", standard_name="time")
    ds.spacing.attrs.update(units="m", long_name="grid or particle spacing")
    ds.behind_x.attrs.update(units="m", long_name="x of the receiver behind the crack")
    ds.behind_z.attrs.update(units="m", long_name="z of the receiver behind the crack")
    ds.attrs.update(mode=mode, reference_spacing=h_ref, gauge_length=2 * GAUGE,
                    method=__doc__.split("\n\n")[1].replace("\n", " ").strip())
    return ds


def plot(ds: xr.Dataset) -> Figure:
    import matplotlib.pyplot as plt
    rows = (("error_l2", "order", "relative L2 error vs the finest FDM"),
            ("step_difference", "self_order", "relative L2 difference from\nthe same method at h/2"))
    rows = [r for r in rows if r[0] in ds]
    fig, axes = plt.subplots(len(rows), len(ds.scene), figsize=(9.0, 3.4 * len(rows) + 0.3), sharey="row", squeeze=False)
    hs = ds.spacing.values
    for (var, order, label), axrow in zip(rows, axes):
        for ax, scene in zip(axrow, ds.scene.values):
            for i, m in enumerate(ds.scheme.values):
                e = ds[var].sel(scene=scene, scheme=m).values
                ok = np.isfinite(e)
                if ok.any():
                    o = float(ds[order].sel(scene=scene, scheme=m))
                    ax.loglog(hs[ok], e[ok], "o-" if str(m).startswith("FDM") else "s--", color=f"C{i}",
                              label=f"{m} (order {o:.2f})" if np.isfinite(o) else f"{m} (one spacing)")
            slope_guides(ax, hs[0], hs[0] / 4, float(np.nanmax(ds[var].values)))  # above the data
            ax.set_xlabel("spacing h [m]")
            ax.set_title(str(scene).replace("_", " "), fontsize=9)
            ax.xaxis.set_minor_formatter(plt.NullFormatter())
            ax.set_xticks(hs, [f"{h:g}" for h in hs], fontsize=7, rotation=30)
            ax.legend(fontsize=6.5, loc="lower right")
        axrow[0].set_ylabel(label, fontsize=8)
    fig.suptitle("Cracked plate: displacement error against the converged FDM (top) and each method's own convergence "
                 "(bottom), all snapshots", fontsize=9)
    fig.tight_layout()
    return fig


def plot_scattered(ds: xr.Dataset) -> Figure:
    import matplotlib.pyplot as plt
    h = 0.01 if 0.01 in ds.spacing.values else float(ds.spacing.values[0])
    h_ref = float(ds.attrs["reference_spacing"])
    fig, axes = plt.subplots(len(ds.scene), 2, figsize=(9.5, 2.4 * len(ds.scene) + 0.6), sharex=True, squeeze=False)
    t = ds.time.values
    top_behind = 0  # x = 0.6 m on the top face
    for row, scene in zip(axes, ds.scene.values):
        sel = dict(scene=scene)
        row[0].plot(t, 1e6 * ds.scattered_ux.sel(sel | dict(scheme="FDM o2", spacing=h_ref)).isel(behind=top_behind),
                    "k", lw=2.2, label=f"FDM o2, h = {h_ref:g} m (reference)")
        row[1].plot(t, 1e3 * ds.tip_strain.sel(sel | dict(scheme="FDM o2", spacing=h_ref)).isel(tip=0), "k", lw=2.2)
        for i, m in enumerate(ds.scheme.values):
            u = ds.scattered_ux.sel(sel | dict(scheme=m, spacing=h)).isel(behind=top_behind).values
            if np.isfinite(u).any():
                row[0].plot(t, 1e6 * u, color=f"C{i}", lw=1, label=f"{m}, h = {h:g} m")
                row[1].plot(t, 1e3 * ds.tip_strain.sel(sel | dict(scheme=m, spacing=h)).isel(tip=0), color=f"C{i}", lw=1)
        row[0].set_ylabel(f"{str(scene).replace('_', ' ')}\nscattered ux [um]", fontsize=8)
        row[1].set_ylabel("tip gauge strain exx [1e-3]", fontsize=8)
    axes[0, 0].set_title(f"Scattered wave behind the crack (x = {float(ds.behind_x[top_behind]):g} m, top face)", fontsize=9)
    axes[0, 1].set_title("Strain 0.01 m beyond the (lower) crack tip", fontsize=9)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="lower center", ncol=3, frameon=False)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    return fig


# --- the study's report text: its section, findings and captions (read by report/) ---


def section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    rows = []
    for scene in ds.scene.values:
        for m in ds.scheme.values:
            for h in ds.spacing.values:
                at = {"scene": scene, "scheme": m, "spacing": h}
                cost = float(ds.cpu_time_s.sel(at))
                if not np.isfinite(cost):
                    continue
                err = float(ds.error_l2.sel(at))
                rows.append([str(scene).replace("_", " "), m, f"{h:g}", "reference" if not np.isfinite(err) else f"{err:.2%}",
                             span(ds.scattered_amplitude_ratio.sel(at).values),
                             span(ds.scattered_arrival_error.sel(at).values, 1e3, "{:+.1f}"),
                             span(ds.tip_strain_ratio.sel(at).values), span(ds.tip_strain_concentration.sel(at).values, 1, "{:.2f}"),
                             fmt(cost)])
            e = ds.error_l2.sel(scene=scene, scheme=m).values
            ok = np.isfinite(e)
            if ok.any():
                self_order = float(ds.self_order.sel(scene=scene, scheme=m)) if "self_order" in ds else np.nan
                findings.append(f"Cracked plate ({str(scene).replace('_', ' ')}), {m}: L2 error against the finest FDM "
                                + ", ".join(f"{100 * x:.3g} %" for x in e[ok]) + " at h = "
                                + ", ".join(f"{h:g}" for h in ds.spacing.values[ok])
                                + f" m (order {order_text(float(ds.order.sel(scene=scene, scheme=m)))}; against itself at "
                                  f"half the spacing {order_text(self_order)}).")
    text = (ds.attrs.get("method", "") + f" Reference: FDM o2 at h = {float(ds.attrs['reference_spacing']):g} m. "
            "Ranges are over the six receivers behind the crack (scattered wave) and over the tips.")
    sections.append(dict(id="crack", title="A plate with a crack: MPS against the converged FDM", text=text,
                         tables=[table(["scene", "method", "h [m]", "L2 error", "scattered amplitude ratio",
                                         "scattered arrival error [ms]", "tip strain ratio", "tip strain concentration",
                                         "CPU [s]"], rows)],
                         images=figures_of(studies / "crack", {"plot": "Cracked plate: L2 error against the finest FDM. "
                                           "Observed orders: " + "; ".join(
                                               f"{str(sc).replace('_', ' ')}: " + orders_text(
                                                   {str(m): float(ds.order.sel(scene=sc, scheme=m)) for m in ds.scheme.values
                                                    if np.isfinite(ds.error_l2.sel(scene=sc, scheme=m)).any()})
                                               for sc in ds.scene.values) + "."})))


def matrix(ds: xr.Dataset) -> list[Cell]:
    """The cracked plate (the surface notch): L2 error against the finest FDM."""
    scene = "crack_notch" if "crack_notch" in ds.scene.values else str(ds.scene.values[0])
    at = ds.sel(scene=scene)
    return ladder_cells("cracked plate", at.error_l2.values, at.cpu_time_s.values, [str(m) for m in ds.scheme.values],
                        [str(s) for s in ds.solver.values], ds.spacing.values, load_scene(scene).shortest_wavelength(),
                        f"L2 error on {scene.replace('_', ' ')} against the finest FDM", "cracked bodies", "crack",
                        ds.attrs.get("mode", "?"))
