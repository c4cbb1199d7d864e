"""Every MPS scheme side by side on the paper plate: the paper's switches (p_ij vs the printed p_j
of eq. 13, global n0 vs each particle's n0_i) and the remedies ("corrected", "tlsph"): error
against the FDM reference, head waves, boundary strain, S0 speed, the static patch check,
stability limit and cost per particle-step.

The lsmps scheme's hyperviscosity zeta (its control of the corner modes, mps.lsmps) is swept on the
smooth-drive plate (uenishi2009_smooth) over a spacing ladder: the relative L2 error of u over the
paper snapshots against the convergence study's reference (the finest order-4 FDM run), the order
as the log-log slope over the ladder, the stable Courant number the damping allows, and the energy
drift of the stability study's long run of the closed plate (what the damping costs over time)."""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

import mps
from compare import boundary_deficit, energy_norm_error, guided_wave_speeds, head_wave_picks, window_error
from compare.focusing import focusing
from mps import MPSConfig, stable_dt
from mps.modes import corner_mode_zeta
from mps.patch import surface_ratios, uniform_strain_response
from scene import load_scene

from .claims import reference_jobs
from .common import S0_FREQUENCIES, PerMode, describe, loglog_order, open_result
from .convergence import REFERENCE as SMOOTH_REFERENCE
from .stability import LONG, long_run_drift
from .sweep import Job, run_jobs
from .text import figures_of, order_text, table

if TYPE_CHECKING:
    from matplotlib.figure import Figure

PAPER_VARIANT, PRINTED_VARIANT = "paper p_ij, n0", "printed p_j, n0"
VARIANTS = {
    "paper p_ij, n0": {},
    "printed p_j, n0": {"pressure": "pj"},
    "p_ij, n0_i": {"n0": "local"},
    "p_j, n0_i": {"pressure": "pj", "n0": "local"},
    "corrected": {"scheme": "corrected"},
    "tlsph a=1": {"scheme": "tlsph"},
    "tlsph a=10": {"scheme": "tlsph", "hourglass": 10.0},
    "lsmps": {"scheme": "lsmps"},
}
ZETAS = (0.0, 0.01, 0.05, 0.1, 0.15)  # lsmps hyperviscosity; above 0.15 the stable step falls below the runs' courant 0.5
ZETA_SPACINGS = PerMode(smoke=[0.02, 0.01], quick=[0.01, 0.005], full=[0.01, 0.005, 0.0025])
ZETA_SCENE = "uenishi2009_smooth"


def sweep_zetas() -> tuple[list[float], float]:
    """(the sweep's zetas ascending, the scene's own: mps.modes' rule for ZETA_SCENE, which runs with
    the hyperviscosity unset)."""
    rule = corner_mode_zeta(load_scene(ZETA_SCENE).material, "node", MPSConfig().re)
    return sorted(set(ZETAS) | {rule}), rule


def zeta_jobs(mode: str) -> tuple[dict[tuple[float, float], Job], Job]:
    """The lsmps runs of the hyperviscosity sweep and their reference; the scene's own zeta is left
    out of the config, so that its runs are the convergence and layouts studies' runs."""
    zetas, rule = sweep_zetas()
    out = {(z, h): Job("mps", ZETA_SCENE, {"scheme": "lsmps", **({} if z == rule else {"hyperviscosity": z}), "spacing": h}, half=True)
           for z in zetas for h in ZETA_SPACINGS[mode]}
    return out, Job("fdm", ZETA_SCENE, {"order": 4, "courant": 0.4, "spacing": SMOOTH_REFERENCE[mode]}, half=True)
COLUMNS = ("error", "energy_error_top", "pick_error_top_5", "amplitude_top_5", "rise_lag_top_5", "focus_ratio",
           "focus_shortfall", "top_deficit", "top_1_deficit", "interior_deficit", "s0_worst_error",
           "static_edge_ratio", "static_corner_ratio", "stable_courant", "ns_per_particle_step")


ATTRS = {  # what each result variable is (units, long_name)
    "error": ("1", "relative L2 of u over the paper snapshots against the reference FDM"),
    "energy_error_top": ("1", "strain-energy-norm error against the reference, mean over snapshots"),
    "pick_error_top_5": ("s", "mean |curl pick - head-wave time|, five rows below the top face"),
    "amplitude_top_5": ("1", "head wave's size over the direct P wave's, five rows in"),
    "rise_lag_top_5": ("s", "median time from the curl pick to the head wave's first lobe peak"),
    "focus_ratio": ("1", "peak |u| on the mid-plane over that on the faces at 1.164 s"),
    "focus_shortfall": ("1", "1 - focus_ratio / the reference FDM's"),
    "top_deficit": ("1", "1 - |eps_MPS| / |eps_FDM| on the top face row"),
    "top_1_deficit": ("1", "the same one row below the top face"),
    "interior_deficit": ("1", "the same inside the plate"),
    "s0_worst_error": ("1", "worst |c / c_S0 - 1| over the frequencies"),
    "s0_error": ("1", "c / c_S0 - 1 per frequency"),
    "static_edge_ratio": ("1", "volumetric strain seen / imposed on the top edge (mps.patch)"),
    "static_corner_ratio": ("1", "the same at a corner"),
    "stable_courant": ("1", "stable time step as cp dt / l0"),
    "ns_per_particle_step": ("ns", "thread CPU time per particle and step"),
    "zeta_error": ("1", "lsmps error on the smooth plate against the reference FDM, per hyperviscosity and spacing"),
    "zeta_order": ("1", "log-log slope of zeta_error over the spacings"),
    "zeta_stable_courant": ("1", "lsmps stable time step as cp dt / l0 at the paper's spacing, per hyperviscosity"),
    "zeta_energy_drift": ("1", "lsmps (E_end - E_start)/E_start of the closed plate's long run (the stability study's), "
                               "per hyperviscosity; NaN: blew up"),
}


def variant_jobs() -> tuple[dict[str, Job], dict[str, Job]]:
    """Each variant on the paper plate and on the S0 line (their upper halves)."""
    return ({name: Job("mps", "uenishi2009", cfg, half=True) for name, cfg in VARIANTS.items()},
            {name: Job("mps", "plate_s0", cfg, half=True) for name, cfg in VARIANTS.items()})


def runs(mode: str) -> list[Job]:
    plate, guided = variant_jobs()
    zeta_runs, zeta_ref = zeta_jobs(mode)
    return [reference_jobs(mode)[-1], zeta_ref] + list(plate.values()) + list(guided.values()) + list(zeta_runs.values())


def compute(outdir: Path, mode: str = "full", scheduler: str | None = None) -> xr.Dataset:
    plate, guided = variant_jobs()
    zeta_runs, zeta_ref = zeta_jobs(mode)
    reference = reference_jobs(mode)[-1]  # the claims study's reference (the finest level of its ladder)
    files = run_jobs(outdir, runs(mode), scheduler)
    ref = open_result(files[reference])
    scene = load_scene("uenishi2009")
    thickness = load_scene("plate_s0").geometry.Lz
    rows = {c: [] for c in COLUMNS}
    s0 = np.full((len(VARIANTS), len(S0_FREQUENCIES)), np.nan)
    ref_focus = float(focusing(ref).ratio)
    for v, (name, cfg) in enumerate(VARIANTS.items()):
        if plate[name] not in files:
            for c in COLUMNS:
                rows[c].append(np.nan)
            continue
        run = open_result(files[plate[name]])
        rows["error"].append(window_error(run, ref))
        hw = head_wave_picks(run, "top_5")
        rows["pick_error_top_5"].append(float(hw.mean_abs_error))
        rows["amplitude_top_5"].append(float(hw.amplitude_ratio))
        rows["rise_lag_top_5"].append(float(hw.median_rise_lag))
        rows["focus_ratio"].append(float(focusing(run).ratio))
        rows["focus_shortfall"].append(1 - rows["focus_ratio"][-1] / ref_focus)
        dfc = boundary_deficit(run, ref)
        rows["top_deficit"].append(float(dfc.deficit.sel(face="top", row=0)))
        rows["top_1_deficit"].append(float(dfc.deficit.sel(face="top", row=1)))
        rows["interior_deficit"].append(float(dfc.interior_deficit))
        rows["energy_error_top"].append(float(energy_norm_error(run, ref).mean()))
        if guided[name] in files:
            g = guided_wave_speeds(open_result(files[guided[name]]), "middle", S0_FREQUENCIES, thickness)
            s0[v] = (g.phase_velocity / g.s0_phase_velocity - 1).values
        rows["s0_worst_error"].append(float(np.max(np.abs(s0[v]))))
        patch = uniform_strain_response(scene, MPSConfig(**cfg), 1e-4 * np.eye(2))
        edge, corner = surface_ratios(patch)
        rows["static_edge_ratio"].append(edge)
        rows["static_corner_ratio"].append(corner)
        rows["stable_courant"].append(stable_dt(scene, MPSConfig(**cfg)) * scene.material.cp(2) / 0.01)
        rows["ns_per_particle_step"].append(1e9 * float(run.attrs["cpu_time_s"]) / (run.attrs["n_steps"] * run.attrs["n_particles"]))
    ds = xr.Dataset({k: ("variant", np.array(v, float)) for k, v in rows.items()}, coords={"variant": list(VARIANTS)})
    ds["s0_error"] = (("variant", "frequency"), s0, {"units": "1", "method": "c/c_S0 - 1 per frequency on the plate_s0 "
                                                     "mid-line (phase velocity against Rayleigh-Lamb)"})
    ds = ds.assign_coords(frequency=("frequency", list(S0_FREQUENCIES), {"units": "Hz"}))
    ds.error.attrs["method"] = "relative L2 of u over the paper snapshots against FDM order 4 at h = 0.005 m"
    ds.energy_error_top.attrs["method"] = "strain-energy-norm error against the same reference, mean over snapshots"
    ds.top_deficit.attrs["method"] = "1 - |eps_MPS|/|eps_FDM| on the top face row (negative: MPS strains too large)"
    ds.s0_worst_error.attrs["method"] = "max over 1.6, 1.8, 2.0 Hz of |c/c_S0 - 1| on the plate_s0 mid-line"
    ds.rise_lag_top_5.attrs["method"] = "median time from the curl pick to the head wave's first lobe peak, 5 rows in"
    ds.focus_ratio.attrs["method"] = "peak |u| on the mid-plane over that on the faces at 1.164 s, x >= 0.7 m"
    ds.focus_shortfall.attrs["method"] = "1 - focus_ratio / the reference FDM's"
    ds.static_edge_ratio.attrs["method"] = "volumetric strain seen / imposed, isotropic uniform strain, top edge (mps.patch)"
    ds.stable_courant.attrs["method"] = "stable_dt cp / l0"
    ds.ns_per_particle_step.attrs["method"] = "thread CPU time of the paper run's time loop on one thread per particle and step"
    ds.attrs.update(mode=mode, paper_variant=PAPER_VARIANT, printed_variant=PRINTED_VARIANT)
    ds = xr.merge([ds, _zeta_sweep(files, zeta_runs, zeta_ref, mode)], combine_attrs="override")
    return describe(ds, ATTRS)


def _zeta_sweep(files: dict, runs: dict, reference: Job, mode: str) -> xr.Dataset:
    """zeta_error [zeta, zeta_spacing], zeta_order and zeta_stable_courant [zeta] of the lsmps sweep."""
    hs = ZETA_SPACINGS[mode]
    zetas, rule = sweep_zetas()
    ref = open_result(files[reference]) if reference in files else None
    err = np.full((len(zetas), len(hs)), np.nan)
    for (z, h), job in runs.items():
        if ref is not None and job in files:
            err[zetas.index(z), hs.index(h)] = window_error(open_result(files[job]), ref)
    scene = load_scene(ZETA_SCENE)
    courant = [stable_dt(scene, MPSConfig(scheme="lsmps", hyperviscosity=z)) * scene.material.cp(2) / MPSConfig().spacing
               for z in zetas]
    drift = [long_run_drift(mps, MPSConfig(scheme="lsmps", hyperviscosity=z), LONG[mode]) for z in zetas]
    out = xr.Dataset({"zeta_error": (("zeta", "zeta_spacing"), err),
                      "zeta_order": ("zeta", [loglog_order(hs, e) for e in err]),
                      "zeta_stable_courant": ("zeta", courant),
                      "zeta_energy_drift": ("zeta", drift)},
                     coords={"zeta": ("zeta", zetas, {"units": "1", "long_name": "lsmps hyperviscosity",
                                                      "scene_rule": rule}),
                             "zeta_spacing": ("zeta_spacing", hs, {"units": "m", "long_name": "particle spacing of the sweep"})})
    out.zeta_error.attrs["method"] = (f"relative L2 of u over the paper snapshots of {ZETA_SCENE}, lsmps, against FDM "
                                      f"order 4 at h = {SMOOTH_REFERENCE[mode]} m")
    return out


def plot(ds: xr.Dataset) -> Figure:
    import matplotlib.pyplot as plt
    cols = ("error", "top_deficit", "s0_worst_error", "pick_error_top_5", "focus_shortfall")
    labels = ("L2 error vs FDM o4", "top-row strain deficit", "worst |S0 phase speed error|", "head-wave pick error [s]",
              "focusing shortfall at 1.164 s")
    fig, axes = plt.subplots(1, len(cols), figsize=(18, 3.8))
    for ax, var, label in zip(axes, cols, labels):
        ax.bar(ds.variant.values, ds[var].values)
        ax.axhline(0, color="k", lw=0.5)
        ax.set_title(label, fontsize=9)
        ax.tick_params(axis="x", rotation=60, labelsize=7)
    fig.tight_layout()
    return fig


def plot_zeta(ds: xr.Dataset) -> Figure:
    import matplotlib.pyplot as plt
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.8))
    hs = ds.zeta_spacing.values
    for z in ds.zeta.values:
        e = ds.zeta_error.sel(zeta=z).values
        ax.loglog(hs, e, "o-", label=f"zeta = {z:g} (order {float(ds.zeta_order.sel(zeta=z)):.2f})")
    ax.set_xlabel("spacing [m]")
    ax.set_ylabel("relative L2 error of u")
    ax.set_title("lsmps on the smooth-drive plate", fontsize=9)
    ax.legend(fontsize=7)
    bx.plot(ds.zeta.values, ds.zeta_stable_courant.values, "o-", label="stable limit")
    bx.axhline(MPSConfig().courant, color="0.5", ls=":", label="the sweep's courant")
    bx.legend(fontsize=7)
    bx.set_xlabel("hyperviscosity zeta")
    bx.set_ylabel("stable cp dt / l0")
    bx.set_title("lsmps stable time step", fontsize=9)
    fig.tight_layout()
    return fig


# --- the study's report text: its section, findings and captions (read by report/) ---


def section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    cols = [c for c in ds.data_vars if ds[c].dims == ("variant",)]
    rows = [[v] + [float(ds[c].sel(variant=v)) for c in cols] for v in ds.variant.values]
    best = str(ds.variant.values[int(np.nanargmin(ds.error.values))])
    paper, printed = ds.attrs["paper_variant"], ds.attrs["printed_variant"]
    s0 = lambda v: ", ".join(f"{x:+.4f}" for x in ds.s0_error.sel(variant=v).values)
    freqs = "/".join(f"{f:g}" for f in ds.frequency.values)
    findings.append(f"MPS schemes: lowest error against the FDM reference with '{best}' ({float(ds.error.min()):.3f}; the paper's "
                    f"scheme {float(ds.error.sel(variant=paper)):.3f}); S0 speed error at {freqs} Hz {s0(best)} (worst "
                    f"{float(ds.s0_worst_error.sel(variant=best)):.4f}) against the paper scheme's {s0(paper)} (worst "
                    f"{float(ds.s0_worst_error.sel(variant=paper)):.4f}); the printed p_j is "
                    f"{float(ds.error.sel(variant=printed)):.3f} off.")
    for v in ds.variant.values:
        if v == paper:
            continue
        better = [c for c in ("error", "top_deficit", "s0_worst_error", "pick_error_top_5", "focus_shortfall")
                  if abs(float(ds[c].sel(variant=v))) < abs(float(ds[c].sel(variant=paper)))]
        findings.append(f"'{v}' against the paper scheme: improves {', '.join(better) if better else 'nothing'} "
                        f"(error {float(ds.error.sel(variant=v)):.3f}, top deficit {float(ds.top_deficit.sel(variant=v)):+.3f}, "
                        f"worst |S0| {float(ds.s0_worst_error.sel(variant=v)):.4f}, "
                        f"pick {float(ds.pick_error_top_5.sel(variant=v)):.4f} s, "
                        f"focusing shortfall {float(ds.focus_shortfall.sel(variant=v)):+.2f}, "
                        f"stable Courant {float(ds.stable_courant.sel(variant=v)):.3f}).")
    s0_rows = [[v] + list(ds.s0_error.sel(variant=v).values) + [float(ds.s0_worst_error.sel(variant=v))] for v in ds.variant.values]
    tables = [table(["variant"] + cols, rows),
              table(["variant"] + [f"S0 c/c-1 at {f:g} Hz" for f in ds.frequency.values] + ["worst |error|"], s0_rows)]
    if "zeta_error" in ds:
        tables.append(_zeta_table(ds, findings))
    sections.append(dict(id="variants", title="MPS schemes and remedies",
                         text="; ".join(f"{c}: {ds[c].attrs['method']}" for c in ds.data_vars if "method" in ds[c].attrs),
                         tables=tables, images=figures_of(studies / "mps_variants")))


def _drift_text(drift: float) -> str:
    """An energy drift as a signed percentage, a growth beyond 10x as a factor, or 'blew up'."""
    if not np.isfinite(drift):
        return "blew up"
    return f"grew {1 + drift:.3g}x" if drift > 9 else f"{drift:+.1%}"


def _zeta_table(ds: xr.Dataset, findings: list[str]) -> list[list[str]]:
    """The lsmps hyperviscosity sweep: its table, and a finding on how far the error and the order move."""
    err, order = ds.zeta_error.values, ds.zeta_order.values
    hs = ds.zeta_spacing.values
    spread = lambda a: f"{a[np.isfinite(a)].min():.3g}-{a[np.isfinite(a)].max():.3g}" if np.isfinite(a).any() else "-"
    orders = order[np.isfinite(order)]
    order_range = f"{order_text(orders.min())}-{order_text(orders.max())}" if orders.size else order_text(np.nan)
    findings.append(f"lsmps hyperviscosity zeta = {', '.join(f'{z:g}' for z in ds.zeta.values)}: smooth-plate error "
                    + "; ".join(f"{spread(err[:, k])} at h = {h:g} m" for k, h in enumerate(hs))
                    + f"; order {order_range}; stable Courant number "
                    f"{np.nanmax(ds.zeta_stable_courant.values):.3f} down to {np.nanmin(ds.zeta_stable_courant.values):.3f}"
                    + ("; long-run energy drift of the closed plate " + ", ".join(
                        _drift_text(d) for d in ds.zeta_energy_drift.values)
                       if "zeta_energy_drift" in ds else "") + ".")
    drift = ds.zeta_energy_drift.values if "zeta_energy_drift" in ds else np.full(len(ds.zeta), np.nan)
    return table(["zeta"] + [f"error at h={h:g}" for h in hs] + ["order", "stable cp dt / l0", "long-run energy drift"],
                  [[f"{z:g}"] + list(err[i]) + [order_text(order[i]), float(ds.zeta_stable_courant.values[i]),
                                                _drift_text(drift[i])]
                   for i, z in enumerate(ds.zeta.values)])

