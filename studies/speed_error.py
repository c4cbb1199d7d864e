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


def compute(outdir: Path, mode: str = "full", scheduler: str | None = None) -> xr.Dataset:
    conv = xr.load_dataset(Path(outdir) / "convergence" / "result.nc")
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
    ds.time_to_target_extrapolated.attrs.update(long_name="1: extrapolated beyond the finest run, not measured")
    ds.attrs.update(mode=mode, cost_measure=COST_MEASURE, machine=f"{platform.machine()}, {platform.processor() or '?'}, "
                    f"{platform.platform()}", threads=1)
    return ds


def plot(ds: xr.Dataset) -> Figure:
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for sc, mk in zip(ds.scene.values, ("o", "s", "^", "v", "D")):
        for m in ds.scheme.values:
            e = ds.error.sel({"scene": sc, "scheme": m})
            if np.isfinite(e).sum():
                ax.loglog(ds.cpu_time_s.sel({"scene": sc, "scheme": m}), e, mk + "-", label=f"{m}, {sc}")
    ax.set_xlabel("time loop CPU time on one thread [s]")
    ax.set_ylabel("error (convergence study measure)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
