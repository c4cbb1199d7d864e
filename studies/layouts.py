"""Every MPS variant in both particle layouts (mps.layout): on the nodes (the paper's, whose particle
volumes overhang every face by l0/2) and at the cell centres (whose volumes tile the body exactly),
to separate the geometric O(l0) error from the schemes' own.

Measures, each against something that shares no code with the MPS:
* the paper plate with the smooth drive (uenishi2009_smooth): relative L2 of u over all paper
  snapshots against the convergence study's reference, the finest order-4 FDM run;
* the S0 strip: the guided-wave speed of the particle strip from its Bloch-periodic eigenproblem
  (mps.strip) against the Rayleigh-Lamb root for the scene's 0.19 m, at 1.6, 1.8 and 2.0 Hz. The cell
  layout's strip has 0.19 m / l0 rows (the node layout's 0.19 m / l0 + 1), its faces l0/2 beyond
  the outer rows;
* Lamb's problem on half the free block (lamb_half_block, schemes paper, corrected, tlsph and lsmps):
  the worst peak-normalised surface misfit against compare.exact, as in the Lamb study (whose
  node-layout runs this study shares).
The order is the log-log slope of the error against spacing over the spacings run.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from compare import window_error
from compare.exact import lamb_misfits
from compare.speeds import s0_dispersion
from mps import MPSConfig
from scene import load_scene

from .common import S0_FREQUENCIES, PerMode, loglog_order, open_result, scene_cost, slope_guides
from .convergence import REFERENCE
from .lamb import SCENE as LAMB_SCENE
from .lamb import SPACINGS as LAMB_SPACINGS
from .lamb import points_per_wavelength
from .mps_variants import VARIANTS
from .strips import strip_speeds
from .sweep import Job, run_jobs
from .text import figures_of, order_text, table

if TYPE_CHECKING:
    from matplotlib.figure import Figure

LAYOUTS = ("node", "cell")
PLATE = "uenishi2009_smooth"
SPACINGS = PerMode(smoke=[0.02, 0.01], quick=[0.01, 0.005], full=[0.01, 0.005, 0.0025, 0.00125])
STRIP_SPACINGS = PerMode(smoke=[0.01, 0.005], quick=[0.01, 0.005, 0.0025], full=[0.01, 0.005, 0.0025, 0.00125])
# as the Lamb study configures them, so that the node-layout runs are its runs
LAMB_SCHEMES = {"paper p_ij, n0": {"scheme": "paper"}, "corrected": {"scheme": "corrected"}, "tlsph a=1": {"scheme": "tlsph"},
                "lsmps": {"scheme": "lsmps"}}
LAMB_MPS = PerMode(smoke=[0.025], quick=[0.0125], full=[0.0125, 0.00625, 0.003125])
QUICK_VARIANTS = ("paper p_ij, n0", "corrected", "tlsph a=1", "lsmps")  # the quick mode's plate runs


def variants(mode: str) -> list[str]:
    return [v for v in VARIANTS if mode == "full" or v in QUICK_VARIANTS]


def _cfg(base: dict, layout: str, h: float) -> dict:
    """A variant's config; the node layout is the default, so its runs are the other studies' runs."""
    return {**base, "spacing": h, **({"layout": "cell"} if layout == "cell" else {})}


def jobs(mode: str) -> tuple[dict, Job]:
    out = {}
    for v in variants(mode):
        for lay in LAYOUTS:
            for h in SPACINGS[mode]:
                out[("plate", v, lay, h)] = Job("mps", PLATE, _cfg(VARIANTS[v], lay, h), half=True)
    for v in LAMB_SCHEMES:
        for lay in LAYOUTS:
            for h in LAMB_MPS[mode]:
                out[("lamb", v, lay, h)] = Job("mps", LAMB_SCENE, _cfg(LAMB_SCHEMES[v], lay, h))
    reference = Job("fdm", PLATE, {"order": 4, "courant": 0.4, "spacing": REFERENCE[mode]}, half=True)
    return out, reference


def runs(mode: str) -> list[Job]:
    todo, reference = jobs(mode)
    return list(todo.values()) + [reference]


def compute(outdir: Path, mode: str = "full", scheduler: str | None = None) -> xr.Dataset:
    todo, reference = jobs(mode)
    files = run_jobs(outdir, runs(mode), scheduler)
    names, hs, lamb_hs = variants(mode), SPACINGS[mode], LAMB_MPS[mode]
    plate_err = np.full((len(names), len(LAYOUTS), len(hs)), np.nan)
    lamb_err = np.full((len(names), len(LAYOUTS), len(lamb_hs)), np.nan)
    cost = np.full((len(names), len(LAYOUTS), len(hs)), np.nan)
    ref = open_result(files[reference]) if reference in files else None
    lamb_scene = load_scene(LAMB_SCENE)
    surface = np.isclose([z for _, z in lamb_scene.receivers.coordinates()], lamb_scene.geometry.Lz)
    for (kind, v, lay, h), job in todo.items():
        if job not in files:
            continue
        run = open_result(files[job])
        i, j = names.index(v), LAYOUTS.index(lay)
        if kind == "plate" and ref is not None:
            plate_err[i, j, hs.index(h)] = window_error(run, ref)
            cost[i, j, hs.index(h)] = scene_cost(run)
        elif kind == "lamb":
            lamb_err[i, j, lamb_hs.index(h)] = float(np.max(lamb_misfits(run, "peak")[np.r_[surface, surface]]))
    sc = load_scene("plate_s0")
    m, T = sc.material, sc.geometry.Lz
    freqs = np.array(S0_FREQUENCIES)
    strip_hs = STRIP_SPACINGS[mode]
    exact = s0_dispersion(freqs, T, m.cp(2), m.cs())
    s0_err = np.full((len(names), len(LAYOUTS), len(strip_hs), len(freqs)), np.nan)
    for i, cfg in enumerate(VARIANTS[v] for v in names):
        for k, h in enumerate(strip_hs):
            cells = round(T / h)
            for j, rows in enumerate((cells + 1, cells)):  # node layout, cell layout
                s0_err[i, j, k] = strip_speeds(outdir, m, MPSConfig(spacing=h, layout=LAYOUTS[j], **cfg), rows, freqs) / exact - 1
    worst_s0 = np.max(np.abs(s0_err), axis=3)
    orders = {"plate": (plate_err, hs), "s0": (worst_s0, strip_hs), "lamb": (lamb_err, lamb_hs)}
    order = {k: np.array([[loglog_order(x, e[i, j]) for j in range(len(LAYOUTS))] for i in range(len(names))])
             for k, (e, x) in orders.items()}
    dims = ("variant", "layout")
    ds = xr.Dataset(
        {"plate_error": (dims + ("spacing",), plate_err), "plate_cpu_time_s": (dims + ("spacing",), cost),
         "s0_error": (dims + ("strip_spacing", "frequency"), s0_err), "s0_worst_error": (dims + ("strip_spacing",), worst_s0),
         "lamb_misfit": (dims + ("lamb_spacing",), lamb_err),
         **{f"order_{k}": (dims, o) for k, o in order.items()}},
        coords={"variant": names, "layout": list(LAYOUTS), "spacing": hs, "strip_spacing": strip_hs,
                "lamb_spacing": lamb_hs, "frequency": freqs,
                "lamb_points_per_wavelength": ("lamb_spacing", [points_per_wavelength(lamb_scene, h) for h in lamb_hs])})
    ds.plate_error.attrs.update(units="1", long_name="relative L2 error of u against the finest order-4 FDM, all snapshots")
    ds.plate_cpu_time_s.attrs.update(units="s", long_name="cost of the plate run")
    ds.s0_error.attrs.update(units="1", long_name="strip eigen S0 speed / Rayleigh-Lamb S0 at 0.19 m - 1")
    ds.s0_worst_error.attrs.update(units="1", long_name="worst |S0 speed error| over the frequencies")
    ds.lamb_misfit.attrs.update(units="1", long_name="worst peak-normalised surface misfit against the exact solution")
    for k in orders:
        ds[f"order_{k}"].attrs.update(units="1", long_name=f"log-log slope of the {k} error against spacing")
    for c, long in (("spacing", "particle spacing (plate)"), ("strip_spacing", "particle spacing (strip)"),
                    ("lamb_spacing", "particle spacing (Lamb block)")):
        ds[c].attrs.update(units="m", long_name=long)
    ds.frequency.attrs.update(units="Hz", long_name="frequency")
    ds.lamb_points_per_wavelength.attrs.update(units="1", long_name="cS / (2.5 f0) / spacing on the Lamb block")
    ds.attrs.update(mode=mode, method=" ".join(__doc__.split("\n\n")[:2]).replace("\n", " "),
                    reference_spacing=REFERENCE[mode], lamb_node_spacings_shared=str(LAMB_SPACINGS[mode]))
    return ds


def plot(ds: xr.Dataset) -> Figure:
    import matplotlib.pyplot as plt
    panels = (("plate_error", "spacing", "paper plate (smooth drive): L2 error vs FDM"),
              ("s0_worst_error", "strip_spacing", "S0 strip: worst |speed error| vs Rayleigh-Lamb"),
              ("lamb_misfit", "lamb_spacing", "Lamb block: worst surface misfit"))
    fig, axes = plt.subplots(1, 3, figsize=(12.5, 3.9))
    for ax, (var, coord, title) in zip(axes, panels):
        x = ds[coord].values
        for i, v in enumerate(ds.variant.values):
            for lay, style in (("node", "s--"), ("cell", "o-")):
                e = ds[var].sel(variant=v, layout=lay).values
                ok = np.isfinite(e) & (e > 0)
                if ok.any():
                    ax.loglog(x[ok], e[ok], style, color=f"C{i}", ms=4, lw=1,
                              label=f"{v}" if lay == "cell" else None)
        coarse = ds[var].values[..., 0]
        slope_guides(ax, x[0], x[0] / 2, 0.4 * float(np.nanmin(np.where(coarse > 0, coarse, np.nan))))  # below the data
        ax.set_xticks(x, [f"{h:g}" for h in x], fontsize=7, rotation=30)
        ax.xaxis.set_minor_formatter(plt.NullFormatter())
        ax.set_xlabel("spacing l0 [m]")
        ax.set_title(title, fontsize=8.5)
    axes[0].set_ylabel("error (solid: cell layout, dashed: node layout)")
    handles, labels = axes[0].get_legend_handles_labels()
    axes[-1].legend(handles, labels, fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    fig.tight_layout()
    return fig


# --- the study's report text: its section, findings and captions (read by report/) ---


def section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    rows = []
    for v in ds.variant.values:
        for lay in ds.layout.values:
            at = {"variant": v, "layout": lay}
            plate = ds.plate_error.sel(at).values
            s0 = ds.s0_worst_error.sel(at).values
            lamb = ds.lamb_misfit.sel(at).values
            fmt = lambda e: " / ".join("n/a" if not np.isfinite(x) else f"{x:.2%}" for x in e)
            rows.append([v, lay, fmt(plate), f"{float(ds.order_plate.sel(at)):.2f}", fmt(s0), f"{float(ds.order_s0.sel(at)):.2f}",
                         fmt(lamb) if np.isfinite(lamb).any() else "not run",
                         f"{float(ds.order_lamb.sel(at)):.2f}" if np.isfinite(lamb).sum() > 1 else "n/a"])
        node, cell = (ds.plate_error.sel(variant=v, layout=lay).values for lay in ("node", "cell"))
        if np.isfinite(node).all() and np.isfinite(cell).all() and node[0] < 0.5:
            order = {lay: order_text(float(ds.order_plate.sel(variant=v, layout=lay))) for lay in ("node", "cell")}
            findings.append(f"Particle layout, {v}: paper-plate L2 error node layout "
                            + ", ".join(f"{100 * x:.3g} %" for x in node) + f" (order {order['node']})"
                            + ", cell layout " + ", ".join(f"{100 * x:.3g} %" for x in cell)
                            + f" (order {order['cell']}) at l0 = "
                            + ", ".join(f"{h:g}" for h in ds.spacing.values) + " m.")
    s0 = lambda v, lay: float(ds.order_s0.sel(variant=v, layout=lay))
    pairwise = lambda v: ", ".join(f"{x:.2f}" for x in np.log2(ds.plate_error.sel(variant=v, layout="cell").values[:-1]
                                                                / ds.plate_error.sel(variant=v, layout="cell").values[1:]))
    second = [v for v in ds.variant.values if s0(v, "cell") >= 1.7]
    paper = ds.variant.values[0]
    if second:
        findings.insert(0, "Once the particle volumes tile the body (cell layout), "
                        + "; ".join(f"{v} converges at order {s0(v, 'cell'):.2f} in the S0 speed against Rayleigh-Lamb "
                                    f"(node layout {s0(v, 'node'):.2f}) and at {pairwise(v)} between successive spacings "
                                    "on the paper plate" for v in second)
                        + f". The paper's scheme stays first order in both layouts (S0 {s0(paper, 'cell'):.2f}, plate "
                          f"{float(ds.order_plate.sel(variant=paper, layout='cell')):.2f}): its first-order term is the "
                          "surface operator.")
    else:
        findings.insert(0, "No MPS variant converges at second order even when the particle volumes tile the "
                        f"body (best cell-layout S0 order {max(s0(v, 'cell') for v in ds.variant.values):.2f}).")
    hs = lambda c: ", ".join(f"{h:g}" for h in ds[c].values)
    text = (ds.attrs.get("method", "") + f" Plate spacings {hs('spacing')} m (reference: order-4 FDM at "
            f"{float(ds.attrs['reference_spacing']):g} m); strip spacings {hs('strip_spacing')} m; Lamb block spacings "
            f"{hs('lamb_spacing')} m (" + ", ".join(f"{p:.0f}" for p in ds.lamb_points_per_wavelength.values)
            + " points per wavelength).")
    sections.append(dict(id="layouts", title="Node or cell layout: how much of the MPS error is geometry", text=text,
                         tables=[table(["variant", "layout", "plate L2 error", "order", "S0 worst |error|", "order",
                                         "Lamb surface misfit", "order"], rows)],
                         images=figures_of(studies / "layouts", {"plot": "Node layout (dashed) against cell layout (solid). "
                                           "Plate orders, node / cell: " + ", ".join(
                                               f"{v} {order_text(float(ds.order_plate.sel(variant=v, layout='node')))} / "
                                               f"{order_text(float(ds.order_plate.sel(variant=v, layout='cell')))}"
                                               for v in ds.variant.values)
                                           + "."})))

