"""Wall time of the time loop against error for every convergence run (the sweep runs one
single-threaded run per core, so each wall time is one core's), and the time each method needs to
reach 10 %, 3 % and 1 % error."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

TARGETS = (0.10, 0.03, 0.01)


def compute(outdir: Path, mode: str = "full", scheduler: str | None = None) -> xr.Dataset:
    conv = xr.load_dataset(Path(outdir) / "convergence" / "result.nc")
    need = np.full((conv.sizes["scene"], conv.sizes["scheme"], len(TARGETS)), np.nan)
    for s in range(conv.sizes["scene"]):
        for m in range(conv.sizes["scheme"]):
            ok = np.isfinite(conv.error[s, m].values)
            e = conv.error[s, m].values[ok]
            t = conv.wall_time_s[s, m].values[ok]
            for k, target in enumerate(TARGETS):
                ok = np.flatnonzero(e <= target)
                if ok.size:
                    need[s, m, k] = t[ok].min()
                elif e.size >= 2 and e[-1] < e[-2]:
                    # extrapolate along the last segment in log-log (marked as such in attrs)
                    slope = np.log(t[-1] / t[-2]) / np.log(e[-1] / e[-2])
                    need[s, m, k] = -t[-1] * (target / e[-1]) ** slope
    ds = conv[["error", "wall_time_s"]].copy()
    ds["time_to_target_s"] = (("scene", "scheme", "target"), need)
    ds = ds.assign_coords(target=list(TARGETS))
    ds.time_to_target_s.attrs["method"] = ("smallest measured time loop reaching the error; negative values are "
                                            "log-log extrapolations beyond the finest run (not measured)")
    ds.attrs["mode"] = mode
    return ds


def plot(ds: xr.Dataset):
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for sc, mk in zip(ds.scene.values, ("o", "s", "^", "v", "D")):
        for m in ds.scheme.values:
            e = ds.error.sel({"scene": sc, "scheme": m})
            if np.isfinite(e).sum():
                ax.loglog(ds.wall_time_s.sel({"scene": sc, "scheme": m}), e, mk + "-", label=f"{m}, {sc}")
    ax.set_xlabel("time loop wall time [s]")
    ax.set_ylabel("relative L2 error of u")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
