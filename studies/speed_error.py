"""Cost against error for every convergence run, and the cost each method needs to reach 10 %, 3 %
and 1 % error. Cost is the time loop's thread CPU time on one numba thread (studies.common:
the minimum of repeats for short runs), which time-slicing by other processes on a shared machine
does not inflate the way wall time in a sweep is inflated."""
from __future__ import annotations

import platform
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from .common import COST_MEASURE

if TYPE_CHECKING:
    from matplotlib.figure import Figure

TARGETS = (0.10, 0.03, 0.01)


def time_to_target(error: np.ndarray, cost: np.ndarray, target: float) -> tuple[float, bool]:
    """(cost, extrapolated): the cheapest measured run with error <= target; otherwise, when the
    finest two runs still improve, the log-log extrapolation along their segment (flagged);
    otherwise NaN."""
    ok = np.isfinite(error) & np.isfinite(cost)
    e, t = error[ok], cost[ok]
    hit = np.flatnonzero(e <= target)
    if hit.size:
        return float(t[hit].min()), False
    if e.size >= 2 and e[-1] < e[-2] and t[-1] > t[-2]:
        slope = np.log(t[-1] / t[-2]) / np.log(e[-1] / e[-2])
        return float(t[-1] * (target / e[-1]) ** slope), True
    return float("nan"), False


def errors_and_costs(outdir: Path) -> xr.Dataset:
    """error and cpu_time_s [scene, scheme, spacing] of every run the convergence study measured,
    and of the Lamb study's runs (its scene, studies.lamb.SCENE: the worst peak-normalised surface misfit),
    on the union of their schemes and spacings (coarse to fine)."""
    conv = xr.load_dataset(Path(outdir) / "convergence" / "result.nc")
    parts = [conv[["error", "cpu_time_s"]]]
    solver = dict(zip(conv.scheme.values.tolist(), conv.solver.values.tolist()))
    lamb_file = Path(outdir) / "lamb" / "result.nc"
    if lamb_file.exists():
        lamb = xr.load_dataset(lamb_file)
        solver.update(zip(lamb.scheme.values.tolist(), lamb.solver.values.tolist()))
        parts.append(xr.Dataset({"error": lamb.worst_surface_misfit, "cpu_time_s": lamb.cpu_time_s})
                     .expand_dims(scene=[str(lamb.attrs["scene"])]))
    parts = [p.drop_vars([c for c in ("solver", "points_per_wavelength") if c in p.coords]) for p in parts]
    merged = xr.concat(parts, dim="scene", join="outer")
    schemes = list(dict.fromkeys(sum((p.scheme.values.tolist() for p in parts), [])))
    merged = merged.reindex(scheme=schemes, spacing=sorted(merged.spacing.values.tolist(), reverse=True))
    return merged.assign_coords(solver=("scheme", [solver[m] for m in schemes]))


def compute(outdir: Path, mode: str = "full", scheduler: str | None = None) -> xr.Dataset:
    conv = errors_and_costs(outdir)
    shape = (conv.sizes["scene"], conv.sizes["scheme"], len(TARGETS))
    need, extrapolated = np.full(shape, np.nan), np.zeros(shape, dtype="int8")
    for s in range(shape[0]):
        for m in range(shape[1]):
            for k, target in enumerate(TARGETS):
                need[s, m, k], extrapolated[s, m, k] = time_to_target(conv.error[s, m].values,
                                                                      conv.cpu_time_s[s, m].values, target)
    ds = conv[["error", "cpu_time_s"]].copy()
    ds["time_to_target_s"] = (("scene", "scheme", "target"), need)
    ds["time_to_target_extrapolated"] = (("scene", "scheme", "target"), extrapolated)
    ds = ds.assign_coords(target=list(TARGETS))
    ds.time_to_target_s.attrs.update(units="s", long_name="cost to reach the target error",
                                     method="cheapest measured run reaching the error, else a log-log "
                                            "extrapolation beyond the finest run (time_to_target_extrapolated = 1)")
    ds.time_to_target_extrapolated.attrs.update(units="1", long_name="1: extrapolated beyond the finest run, not measured")
    ds.error.attrs.setdefault("units", "1")
    ds.error.attrs.setdefault("long_name", "error of the run (each scene's own measure, see method)")
    ds.attrs.update(mode=mode, cost_measure=COST_MEASURE, machine=f"{platform.machine()}, {platform.processor() or '?'}, "
                    f"{platform.platform()}", threads=1)
    return ds


def plot(ds: xr.Dataset) -> Figure:
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8.4, 4.8))
    markers = dict(zip(ds.scene.values, "osv^DPX*"))
    colours = {m: f"C{i}" for i, m in enumerate(ds.scheme.values)}
    for sc in ds.scene.values:
        for m in ds.scheme.values:
            e, c = ds.error.sel({"scene": sc, "scheme": m}).values, ds.cpu_time_s.sel({"scene": sc, "scheme": m}).values
            ok = np.isfinite(e) & np.isfinite(c)
            if ok.any():
                ax.loglog(c[ok], e[ok], markers[sc] + "-", color=colours[m], ms=5, lw=1)
    for t in ds.target.values:
        ax.axhline(t, color="0.7", lw=0.6, ls=":")
    handles = [plt.Line2D([], [], color=colours[m], lw=2, label=str(m)) for m in ds.scheme.values]
    handles += [plt.Line2D([], [], color="0.3", marker=markers[sc], ls="", label=str(sc)) for sc in ds.scene.values]
    ax.legend(handles=handles, fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5), title="colour: method; marker: scene",
              title_fontsize=7)
    ax.set_xlabel("time loop CPU time on one thread [s]")
    ax.set_ylabel("error (each scene's measure; dotted: the 10/3/1 % targets)")
    ax.set_title("Cost against error, every run of the convergence and Lamb studies", fontsize=9)
    fig.tight_layout()
    return fig
