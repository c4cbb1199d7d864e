"""Why MPS converges at first order: the S0 guided wave of the paper's plate section (0.19 m)
measured without the receiver line's floor, and its error split into parts.

The S0 phase speed of every MPS variant comes from the Bloch-periodic strip eigenproblem
(mps.strip: the scheme's own passes linearised), at spacings down to 1.25 mm, against the exact
Rayleigh-Lamb root (compare.speeds) for two thicknesses: the scene's 0.19 m, which the FDM's nodes
span, and the thickness the scheme's body spans: rows x l0 = 0.19 m + l0 for the schemes whose
particle volumes fill it (each overhangs the face by l0/2), the scene's 0.19 m for those that put
the free faces' traction on the face particles themselves (lsmps, mps.schemes.Scheme.faces). The
order of each is the log-log slope over spacings <= 0.01 m.

Budget at the paper's l0 = 0.01 m, per frequency, each part isolated as follows:
* geometry: RL(the spanned thickness) / RL(0.19 m) - 1, exact (no particle model involved);
* bulk operator: RL(0.19 m + l0) with the lattice's own bulk phase speeds at the S0 wavenumber
  (mps.dispersion, the analytic plane-wave analysis of the paper's scheme and its p_j switch)
  against RL(0.19 m + l0) with the exact speeds; not available for the remedy schemes;
* surface operator: what remains of the eigen speed's error against RL(0.19 m), the part that
  only the strip's free faces can carry;
* drive and estimator: the line measurement of a driven transient run (compare.speeds along the
  plate_s0 middle line, the end-to-end check) minus the eigen speed.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from compare import guided_wave_speeds
from compare.speeds import s0_dispersion
from mps import MPSConfig
from mps.dispersion import phase_speeds
from mps.schemes import SCHEMES
from scene import load_scene

from .common import S0_FREQUENCIES, PerMode, loglog_order, open_result, slope_guides
from .mps_variants import VARIANTS
from .strips import strip_speeds
from .sweep import Job, run_jobs
from .text import figures_of, table

if TYPE_CHECKING:
    from matplotlib.figure import Figure

SCENE = "plate_s0"
SPACINGS = PerMode(smoke=[0.02, 0.01, 0.005], quick=[0.02, 0.01, 0.005, 0.0025], full=[0.02, 0.01, 0.005, 0.0025, 0.00125])
PAPER_L0 = 0.01
ORDER_FROM = 0.01  # the order is fitted over spacings at or below this one
PARTS = ("geometry", "bulk_operator", "surface_operator", "drive_and_estimator")


def _order(hs: np.ndarray, err: np.ndarray) -> float:
    fine = hs <= ORDER_FROM * (1 + 1e-9)
    return loglog_order(hs[fine], err[fine])


def _bulk_speeds(cfg: dict, material, k: float, l0: float) -> tuple[float, float]:
    """The lattice's (cP, cS) along x at wavenumber k, for the schemes mps.dispersion analyses."""
    if cfg.get("scheme", "paper") != "paper":
        return np.nan, np.nan
    re = MPSConfig().re
    return phase_speeds(k, (1.0, 0.0), 2, re, l0, material.rho, material.lam(2), material.mu, cfg.get("pressure") == "pj")


def variant_jobs() -> dict[str, Job]:
    """Each MPS variant's run on the S0 line at the paper's spacing."""
    return {name: Job("mps", SCENE, {**cfg, "spacing": PAPER_L0}) for name, cfg in VARIANTS.items()}


def runs(mode: str) -> list[Job]:
    return list(variant_jobs().values())


def compute(outdir: Path, mode: str = "full", scheduler: str | None = None) -> xr.Dataset:
    sc = load_scene(SCENE)
    m, T = sc.material, sc.geometry.Lz
    cp, cs = m.cp(2), m.cs()
    freqs = np.array(S0_FREQUENCIES)
    hs = np.array(SPACINGS[mode])
    names = list(VARIANTS)
    speed = np.full((len(names), len(hs), len(freqs)), np.nan)
    for v, cfg in enumerate(VARIANTS.values()):
        for k, h in enumerate(hs):
            speed[v, k] = strip_speeds(outdir, m, MPSConfig(spacing=float(h), **cfg), round(T / h) + 1, freqs)
    exact_scene = s0_dispersion(freqs, T, cp, cs)
    overhang = np.array([0.0 if SCHEMES[cfg.get("scheme", "paper")].faces else 1.0 for cfg in VARIANTS.values()])
    exact_filled = np.array([[s0_dispersion(freqs, T + o * h, cp, cs) for h in hs] for o in overhang])
    err_scene = speed / exact_scene - 1
    err_filled = speed / exact_filled - 1
    order_scene = np.array([[_order(hs, err_scene[v, :, f]) for f in range(len(freqs))] for v in range(len(names))])
    order_filled = np.array([[_order(hs, err_filled[v, :, f]) for f in range(len(freqs))] for v in range(len(names))])

    jobs = variant_jobs()
    files = run_jobs(outdir, runs(mode), scheduler)
    kp = int(np.argmin(np.abs(hs - PAPER_L0)))
    budget = np.full((len(names), len(PARTS), len(freqs)), np.nan)
    line_err = np.full((len(names), len(freqs)), np.nan)
    for v, (name, cfg) in enumerate(VARIANTS.items()):
        total = err_scene[v, kp]
        filled = exact_filled[v, kp]
        budget[v, 0] = filled / exact_scene - 1
        for f, freq in enumerate(freqs):
            cP, cS = _bulk_speeds(cfg, m, 2 * np.pi * freq / speed[v, kp, f], PAPER_L0)
            if np.isfinite(cP):
                budget[v, 1, f] = s0_dispersion([freq], T + overhang[v] * PAPER_L0, cP, cS)[0] / filled[f] - 1
        budget[v, 2] = total - budget[v, 0] - np.nan_to_num(budget[v, 1])
        if jobs[name] in files:
            g = guided_wave_speeds(open_result(files[jobs[name]]), "middle", S0_FREQUENCIES, T)
            line_err[v] = g.phase_velocity.values / exact_scene - 1
            budget[v, 3] = line_err[v] - total
    ds = xr.Dataset(
        {"s0_eigen_speed": (("variant", "spacing", "frequency"), speed),
         "error_vs_scene_thickness": (("variant", "spacing", "frequency"), err_scene),
         "error_vs_filled_thickness": (("variant", "spacing", "frequency"), err_filled),
         "order_vs_scene_thickness": (("variant", "frequency"), order_scene),
         "order_vs_filled_thickness": (("variant", "frequency"), order_filled),
         "budget": (("variant", "part", "frequency"), budget),
         "line_error": (("variant", "frequency"), line_err)},
        coords={"variant": names, "spacing": hs, "frequency": freqs, "part": list(PARTS)})
    ds.s0_eigen_speed.attrs.update(units="m s-1", long_name="S0 phase speed of the particle strip (mps.strip)")
    ds.error_vs_scene_thickness.attrs.update(units="1", long_name="eigen S0 speed / Rayleigh-Lamb S0 at 0.19 m - 1")
    ds.error_vs_filled_thickness.attrs.update(units="1", long_name="eigen S0 speed / Rayleigh-Lamb S0 at the thickness the "
                                              "scheme's body spans (0.19 m + l0, or 0.19 m for lsmps) - 1")
    ds.order_vs_scene_thickness.attrs.update(units="1", long_name=f"log-log slope of |error| vs spacing, h <= {ORDER_FROM} m")
    ds.order_vs_filled_thickness.attrs.update(units="1", long_name=f"log-log slope of |error| vs spacing, h <= {ORDER_FROM} m")
    ds.budget.attrs.update(units="1", long_name=f"parts of the S0 speed error at l0 = {PAPER_L0} m",
                           method=__doc__.split("\n\n")[2].replace("\n", " "))
    ds.line_error.attrs.update(units="1", long_name=f"line-measured S0 speed error of the transient run at l0 = {PAPER_L0} m")
    ds.frequency.attrs.update(units="Hz", long_name="frequency")
    ds.spacing.attrs.update(units="m", long_name="particle spacing l0")
    ds.attrs.update(mode=mode, method=" ".join(__doc__.split("\n\n")[:2]).replace("\n", " "), paper_spacing=PAPER_L0)
    return ds


def plot(ds: xr.Dataset) -> Figure:
    import matplotlib.pyplot as plt
    f = ds.frequency.values[-1]
    fig, axes = plt.subplots(1, 2, figsize=(10.5, 4.0), sharey=True)
    hs = ds.spacing.values
    for ax, var, title in ((axes[0], "error_vs_scene_thickness", "against 0.19 m (the scene, the FDM's nodes)"),
                           (axes[1], "error_vs_filled_thickness", "against the thickness each scheme spans")):
        for i, v in enumerate(ds.variant.values):
            e = np.abs(ds[var].sel(variant=v, frequency=f).values)
            ax.loglog(hs, np.where(e > 0, e, np.nan), "o-", color=f"C{i}", ms=4, label=str(v))
        slope_guides(ax, hs[1], hs[-1], 2e-2)
        ax.set_title(f"|S0 speed error| at {f:g} Hz, {title}", fontsize=8)
        ax.set_xlabel("particle spacing l0 [m]")
        ax.xaxis.set_minor_formatter(plt.NullFormatter())
        ax.set_xticks(hs, [f"{h:g}" for h in hs], fontsize=7)
    axes[0].set_ylabel("|c / c_RL - 1| (strip eigenproblem)")
    axes[1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    fig.tight_layout()
    return fig


# --- the study's report text: its section, findings and captions (read by report/) ---


def section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    pct = lambda x: "n/a" if not np.isfinite(x) else f"{100 * x:+.3f} %"
    orders = []
    for v in ds.variant.values:
        o_scene = ds.order_vs_scene_thickness.sel(variant=v).values
        o_filled = ds.order_vs_filled_thickness.sel(variant=v).values
        orders.append([v] + [f"{x:.2f}" for x in o_scene] + [f"{x:.2f}" for x in o_filled])
    fine = ds.spacing.values <= ds.attrs["paper_spacing"] * (1 + 1e-9)
    worst_filled = lambda v: float(np.nanmax(np.abs(ds.error_vs_filled_thickness.sel(variant=v).values[fine])))
    tiny = [str(v) for v in ds.variant.values if worst_filled(v) < 2e-4]
    second = [str(v) for v in ds.variant.values
              if str(v) not in tiny and np.nanmin(ds.order_vs_filled_thickness.sel(variant=v).values) >= 1.8]
    first = [str(v) for v in ds.variant.values
             if str(v) not in tiny and 0.8 <= np.nanmin(ds.order_vs_filled_thickness.sel(variant=v).values) < 1.3]
    second_scene = [str(v) for v in ds.variant.values if np.nanmin(ds.order_vs_scene_thickness.sel(variant=v).values) >= 1.8]
    caption = ("S0 speed error of the particle strip against Rayleigh-Lamb for the scene's and the filled thickness. "
               + (f"Second order against the filled thickness: {', '.join(second)}; " if second else "")
               + (f"within 2e-4 at every spacing: {', '.join(tiny)}; " if tiny else "")
               + f"first order: {', '.join(first) or 'none'}.")
    if second or tiny:
        findings.insert(0, "Once the geometry matches (against the thickness each scheme's body spans), "
                           + (f"{', '.join(second)} converge(s) at second order in the S0 speed (strip eigenproblem); " if second else "")
                           + (f"{', '.join(tiny)} stay(s) within {max(worst_filled(v) for v in tiny):.1e} of it at every "
                              f"l0 <= {ds.attrs['paper_spacing']:g} m; " if tiny else "")
                           + f"{', '.join(first) or 'none of the others'} stay first order: their first-order term is the "
                           "surface operator. Against the scene's 0.19 m "
                           + (f"{', '.join(second_scene)} converge(s) at second order; every other variant is first order "
                              "(the geometry)." if second_scene else "every variant is first order (the geometry)."))
    else:
        findings.insert(0, "No MPS variant converges at second order in the S0 speed even against the thickness its "
                           "particles fill; the first-order term lives in the surface operator.")
    rows = []
    for v in ds.variant.values:
        for f in ds.frequency.values:
            b = ds.budget.sel(variant=v, frequency=f).values
            total = float(ds.error_vs_scene_thickness.sel(variant=v, frequency=f, spacing=ds.attrs["paper_spacing"]))
            rows.append([v, f"{f:g}", pct(total)] + [pct(x) for x in b] + [pct(float(ds.line_error.sel(variant=v, frequency=f)))])
    paper = ds.budget.sel(variant=ds.variant.values[0])
    findings.append(f"S0 error budget of the paper's scheme at l0 = {ds.attrs['paper_spacing']:g} m (1.6/1.8/2.0 Hz): geometry "
                    + "/".join(pct(x) for x in paper.sel(part="geometry").values) + ", bulk operator "
                    + "/".join(pct(x) for x in paper.sel(part="bulk_operator").values) + ", surface operator "
                    + "/".join(pct(x) for x in paper.sel(part="surface_operator").values) + "; drive and estimator "
                    + "/".join(pct(x) for x in paper.sel(part="drive_and_estimator").values) + ".")
    f_hdr = [f"{f:g} Hz" for f in ds.frequency.values]
    sections.append(dict(id="budget", title="Why MPS converges at first order: the S0 error budget", text=ds.attrs.get("method", ""),
                         tables=[table(["variant"] + [f"order vs 0.19 m, {h}" for h in f_hdr]
                                        + [f"order vs 0.19 m + l0, {h}" for h in f_hdr], orders),
                                 table(["variant", "f [Hz]", "eigen error vs 0.19 m", "geometry", "bulk operator",
                                         "surface operator", "drive and estimator", "line-measured error"], rows)],
                         text_after=ds.budget.attrs.get("method", ""),
                         images=figures_of(studies / "error_budget", {"plot": caption})))

