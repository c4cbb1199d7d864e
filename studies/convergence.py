"""Error against resolution for MPS and FDM (order 2 and 4).

Scenes and references:
* uenishi2009 (the paper's kinked drive) and uenishi2009_smooth: relative L2 of u over all paper
  snapshots against the finest order-4 FDM run (for uenishi2009 the claims study's reference, the
  finest level of its ladder), whose own error is estimated from its run at twice the spacing;
* uenishi2009_3d_smooth (the 3D slab with the smooth drive, FDM o4 and lsmps only): the same
  measure over its three snapshots, against a 3D order-4 FDM run at half the finest spacing; the
  slab is its own mirror image about z = Lz/2 and y = Ly/2, so its runs at 5 mm and finer are its
  quarter (scene.symmetry.mirror_model), unfolded;
* plate_s0: the worst |c/c_S0 - 1| of the guided wave's phase velocity over 1.6, 1.8 and 2.0 Hz
  against the exact Rayleigh-Lamb root, for both methods;
* lamb (FDM only: its absorbing edges are a CPML 0.2 m thick at every spacing, which an MPS sponge
  cannot match, studies.absorbing; the MPS's Lamb runs are the Lamb study's): worst relative L2
  misfit of the surface traces against the exact half-space solution (compare.exact); the line
  load is a surface traction;
* plane_wave (both solvers: the MPS's mirror rows serve the corners where its fixed ends meet its
  symmetry edges, mps.edges): max error against u = f(x - cp t).
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from compare import guided_wave_speeds, window_error
from compare.exact import lamb_misfits
from scene import load_scene

from .claims import reference_jobs
from .common import (
    COST_MEASURE,
    LSMPS_COURANT,
    RANGE,
    S0_FREQUENCIES,
    PerMode,
    describe,
    loglog_order,
    open_result,
    scene_cost,
    slope_guides,
    step_fraction,
)
from .sweep import Job, run_jobs
from .text import figures_of, measured, order_text, orders_text, table
from .verdicts import Cell, ladder_cells

if TYPE_CHECKING:
    from matplotlib.figure import Figure

SPACINGS = PerMode(smoke=[0.02, 0.01], quick=[0.01, 0.005], full=[0.01, 0.005, 0.0025, 0.00125])
REFERENCE = PerMode(smoke=0.005, quick=0.0025, full=0.000625)
S0_SPACINGS = PerMode(quick=[0.01], full=[0.01, 0.005, 0.0025])  # quick: the S0 error at one spacing
PLANE_SPACINGS = PerMode(quick=[0.02, 0.01, 0.005], full=[0.02, 0.01, 0.005, 0.0025])
# from 0.01 m (11 points per Rayleigh wavelength at 2.5 f0): the asymptotic range (smoke: below it)
LAMB_SPACINGS = PerMode(smoke=[0.02, 0.01], quick=[0.01, 0.005], full=[0.01, 0.005, 0.0025])
METHODS = (("fdm", {"order": 2}, "FDM o2"), ("fdm", {"order": 4, "courant": 0.4}, "FDM o4"), ("mps", {}, "MPS"),
           ("mps", {"scheme": "lsmps", "courant": LSMPS_COURANT}, "MPS lsmps"))
# the 3D slab: the order-4 FDM and lsmps (the smoke mode leaves it out)
SLAB = "uenishi2009_3d_smooth"
SLAB_SPACINGS = PerMode(smoke=[], quick=[0.01, 0.005], full=[0.01, 0.005, 0.0025])
SLAB_REFERENCE = PerMode(smoke=None, quick=0.0025, full=0.00125)
SLAB_METHODS = ("FDM o4", "MPS lsmps")
PLATES = ("uenishi2009", "uenishi2009_smooth", SLAB)
SCENES = PLATES + ("plate_s0", "lamb", "plane_wave")
FDM_ONLY = ("lamb",)
LAMB_PML_THICKNESS = 0.2  # m


def _spacings(scene: str, mode: str):
    if scene == SLAB:
        return SLAB_SPACINGS[mode]
    if scene == "plate_s0":
        return S0_SPACINGS[mode]
    if scene == "plane_wave":
        return PLANE_SPACINGS[mode]
    if scene == "lamb":
        return LAMB_SPACINGS[mode]
    return SPACINGS[mode]


def _jobs(mode: str):
    jobs = {}
    for scene in SCENES:
        for solver, cfg, name in METHODS:
            if (solver == "mps" and scene in FDM_ONLY) or (scene == SLAB and name not in SLAB_METHODS):
                continue
            for h in _spacings(scene, mode):
                extra = {"courant": 0.4 * h / 0.02} if (scene == "plane_wave" and cfg.get("order") == 4) else {}
                if scene == "lamb":  # a CPML of fixed thickness, 0.2 m, so that its reflections fall with h
                    extra["pml_width"] = round(LAMB_PML_THICKNESS / h)
                jobs[(scene, name, h)] = Job(solver, scene, {**cfg, **extra, "spacing": h}, half=True)
    refs = {}
    for scene in PLATES:  # (the reference, its run at twice the spacing); the paper plate's is the claims study's
        finest = SLAB_REFERENCE[mode] if scene == SLAB else REFERENCE[mode]
        if finest is None:
            continue
        pair = reference_jobs(mode)[-1:-3:-1] if scene == "uenishi2009" else [
            Job("fdm", scene, {"order": 4, "courant": 0.4, "spacing": h}, half=True) for h in (finest, 2 * finest)]
        refs[(scene, "fine")], refs[(scene, "coarse")] = pair
    return jobs, refs


def _exact_error(scene: str, ds: xr.Dataset) -> float:
    sc = load_scene(scene)
    if scene == "plate_s0":
        g = guided_wave_speeds(ds, "middle", S0_FREQUENCIES, sc.geometry.Lz)
        return float(np.max(np.abs(g.phase_velocity / g.s0_phase_velocity - 1)))
    if scene == "lamb":  # the surface receivers: ux misfits first, then uz (compare.exact.lamb_misfits)
        m = lamb_misfits(ds)
        surface = np.isclose(ds.receiver_z.values, sc.geometry.Lz)
        return float(np.max(m[np.r_[surface, surface]]))
    pw = sc.plane_waves[0]
    exact, _ = pw.profile(ds.x.values, float(ds.time[-1]), sc.material, sc.dim)
    return float(np.abs(ds.ux.isel(time=-1).values - exact).max() / pw.amplitude)


ATTRS = {  # what each result variable is (units, long_name)
    "error": ("1", "error against the reference (see method)"),
    "reference_self_error": ("1", "the reference's own error, from its run at twice the spacing"),
    "slope": ("1", "log-log slope of the error against spacing"),
    "step_fraction": ("1", "the run's time step over its solver's stable limit"),
}


def ladder_jobs(mode: str) -> dict[tuple[str, str, float], Job]:
    """{(scene, scheme, spacing): job} of every ladder run (not the references)."""
    return _jobs(mode)[0]


def runs(mode: str) -> list[Job]:
    jobs, refs = _jobs(mode)
    return list(jobs.values()) + list(refs.values())


def compute(outdir: Path, mode: str = "full", scheduler: str | None = None) -> xr.Dataset:
    jobs, refs = _jobs(mode)
    files = run_jobs(outdir, runs(mode), scheduler)
    hs = sorted({h for (_, _, h) in jobs}, reverse=True)
    names = [m[2] for m in METHODS]
    err = np.full((len(SCENES), len(names), len(hs)), np.nan)
    cost = np.full_like(err, np.nan)
    cost_range = {m: np.full_like(err, np.nan) for m in RANGE}
    fraction = np.full_like(err, np.nan)
    ref_err = np.full(len(SCENES), np.nan)
    ref = {}
    for s, scene in enumerate(PLATES):
        if (scene, "fine") not in refs:
            continue
        fine, half = (files.get(refs[(scene, level)]) for level in ("fine", "coarse"))
        if fine is not None and half is not None:
            ref[scene] = open_result(fine)
            ref_err[s] = window_error(open_result(half), ref[scene])
    for (scene, name, h), job in jobs.items():
        if job not in files:
            continue
        run = open_result(files[job])
        s, m, k = SCENES.index(scene), names.index(name), hs.index(h)
        if scene in PLATES:
            if scene in ref:
                err[s, m, k] = window_error(run, ref[scene])
        else:
            err[s, m, k] = _exact_error(scene, run)
        cost[s, m, k], fraction[s, m, k] = scene_cost(run), step_fraction(run)
        for r in RANGE:
            cost_range[r][s, m, k] = scene_cost(run, r)
    ds = xr.Dataset({"error": (("scene", "scheme", "spacing"), err), "cpu_time_s": (("scene", "scheme", "spacing"), cost),
                     "step_fraction": (("scene", "scheme", "spacing"), fraction),
                     "reference_self_error": (("scene",), ref_err),
                     **{f"cpu_time_{r}_s": (("scene", "scheme", "spacing"), cost_range[r], {"units": "s", "long_name": RANGE[r]})
                        for r in RANGE}},
                    coords={"scene": list(SCENES), "scheme": names, "spacing": hs,
                            "solver": ("scheme", [m[0] for m in METHODS])})
    slope = np.array([[loglog_order(hs, err[s, m]) for m in range(len(names))] for s in range(len(SCENES))])
    ds["slope"] = (("scene", "scheme"), slope)
    ds.error.attrs["method"] = __doc__.split("\n\n")[1].strip()
    ds.reference_self_error.attrs["method"] = "the plate norm between the reference and its run at twice the spacing"
    ds.cpu_time_s.attrs.update(units="s", long_name="cost of the run", method=COST_MEASURE)
    ds.attrs["mode"] = mode
    return describe(ds, ATTRS)


def plot(ds: xr.Dataset) -> Figure:
    import matplotlib.pyplot as plt
    n = ds.sizes["scene"]
    cols = (n + 1) // 2
    fig, grid = plt.subplots(2, cols, figsize=(3.3 * cols, 8.4))
    axes = grid.ravel()
    for ax in axes[n:]:
        ax.set_axis_off()
    colours = {m: f"C{k}" for k, m in enumerate(ds.scheme.values)}  # one colour per method in every panel
    for ax, sc in zip(axes, ds.scene.values):
        for m in ds.scheme.values:
            e = ds.error.sel({"scene": sc, "scheme": m})
            if np.isfinite(e).sum() < 1:
                continue
            ax.loglog(ds.spacing, e, "o-", ms=4, color=colours[m],
                      label=f"{m} ({float(ds.slope.sel({'scene': sc, 'scheme': m})):.2f})")
        hs = ds.spacing.values
        E = ds.error.sel(scene=sc).values
        measured = hs[np.isfinite(E).any(axis=0)]
        if measured.size >= 2:  # below the data: slope 1 ends at half the smallest error
            x0, x1 = measured[0], measured[-1]
            slope_guides(ax, x0, x1, 0.5 * float(np.nanmin(E)) * x0 / x1, (1, 2, 4))
        ax.set_title(str(sc).replace("_", " "), fontsize=9)
        ax.set_xlabel("spacing h [m]")
        ax.xaxis.set_minor_formatter(plt.NullFormatter())
        ax.set_xticks(hs, [f"{h:g}" for h in hs], fontsize=7, rotation=30)
        ax.legend(fontsize=6.5, title="method (fitted order)", title_fontsize=6.5, loc="upper center",
                  bbox_to_anchor=(0.5, -0.32), ncol=2)
    axes[0].set_ylabel("error (each scene's own measure)")
    fig.tight_layout()
    return fig


# --- the study's report text: its section, findings and captions (read by report/) ---


def section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    rows = []
    for sc, m, at in measured(ds):
        e = ds.error.sel(at).values
        rows.append([sc, m] + list(e) + [float(ds.slope.sel(at))])
        if str(ds.solver.sel(scheme=m).values) == "mps":
            findings.append(f"{m} converges at order {order_text(float(ds.slope.sel(at)))} on {sc} "
                            f"(finest error {e[np.isfinite(e)][-1]:.3g}).")
        if sc == "lamb":
            h = ds.spacing.values[np.isfinite(e)][-1]
            findings.append(f"Lamb's problem ({m}; line load as a surface traction, CPML 0.2 m thick): the worst surface-trace "
                            f"misfit against the exact solution falls at order {order_text(float(ds.slope.sel(at)))}; "
                            f"{e[np.isfinite(e)][-1]:.2%} at h = {h:g} m.")
    scene = "uenishi2009_smooth" if "uenishi2009_smooth" in ds.scene.values else str(ds.scene.values[0])
    caption = (f"Error against spacing with slope-1 and slope-2 guides. Observed orders on {scene}: "
               + orders_text({str(m): float(ds.slope.sel(scene=scene, scheme=m)) for m in ds.scheme.values
                              if np.isfinite(ds.error.sel(scene=scene, scheme=m)).any()}) + ".")
    sections.append(dict(id="convergence", title="Convergence", text=ds.error.attrs.get("method", ""),
                         tables=[table(["scene", "scheme"] + [f"h={h:g}" for h in ds.spacing.values] + ["slope"], rows)],
                         images=figures_of(studies / "convergence", {"plot": caption})))


def matrix(ds: xr.Dataset) -> list[Cell]:
    """Bulk P wave (the smooth-drive plate, L2 of u over all snapshots) and the S0 guided wave."""
    out = []
    for scene, case, measure, what in (
            ("uenishi2009_smooth", "bulk P wave", "L2 of u against the reference FDM", "bulk P waves"),
            ("plate_s0", "S0 guided wave", "worst S0 phase-velocity error", "guided-wave speeds")):
        at = ds.sel(scene=scene)
        # the S0 estimator's floor: the smallest error any method reaches on it (a finite record of
        # a multi-mode field read by one phase fit; the exact curve is the infinite plate's)
        floor = float(np.nanmin(at.error.values)) if scene == "plate_s0" else 0.0
        out += ladder_cells(case, at.error.values, at.cpu_time_s.values, [str(m) for m in ds.scheme.values],
                            [str(s) for s in ds.solver.values], ds.spacing.values, load_scene(scene).shortest_wavelength(),
                            measure, what, "convergence", ds.attrs.get("mode", "?"), floor)
    return out
