"""Error against resolution for MPS and FDM (order 2 and 4) on the paper plate, with the paper's
kinked drive and a smooth drive; the reference is the finest order-4 FDM run."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from compare import window_error

from .common import open_result, run_cached

SPACINGS = {"quick": [0.01, 0.005], "full": [0.01, 0.005, 0.0025]}
REFERENCE = {"quick": 0.0025, "full": 0.00125}
METHODS = (("fdm", {"order": 2}, "FDM o2"), ("fdm", {"order": 4, "courant": 0.4}, "FDM o4"), ("mps", {}, "MPS"))
SCENES = ("uenishi2009", "uenishi2009_smooth")


def compute(outdir: Path, mode: str = "full") -> xr.Dataset:
    hs = SPACINGS[mode]
    err = np.full((len(SCENES), len(METHODS), len(hs)), np.nan)
    wall = np.full_like(err, np.nan)
    ref_err = np.zeros(len(SCENES))
    for s, scene in enumerate(SCENES):
        ref = open_result(run_cached(outdir, "fdm", scene, {"order": 4, "courant": 0.4, "spacing": REFERENCE[mode]}))
        ref_half = open_result(run_cached(outdir, "fdm", scene, {"order": 4, "courant": 0.4, "spacing": 2 * REFERENCE[mode]}))
        ref_err[s] = window_error(ref_half, ref)
        for m, (solver, cfg, _) in enumerate(METHODS):
            for k, h in enumerate(hs):
                run = open_result(run_cached(outdir, solver, scene, {**cfg, "spacing": h}))
                err[s, m, k] = window_error(run, ref)
                wall[s, m, k] = float(run.attrs["wall_time_s"])
    ds = xr.Dataset({"error": (("scene", "scheme", "spacing"), err), "wall_time_s": (("scene", "scheme", "spacing"), wall),
                     "reference_self_error": (("scene",), ref_err)},
                    coords={"scene": list(SCENES), "scheme": [m[2] for m in METHODS], "spacing": hs})
    ds["slope"] = (("scene", "scheme"), np.array([[np.polyfit(np.log(hs), np.log(err[s, m]), 1)[0]
                                                   for m in range(len(METHODS))] for s in range(len(SCENES))]))
    ds.error.attrs["method"] = "relative L2 of u over all paper snapshots against the finest FDM order-4 run"
    ds.reference_self_error.attrs["method"] = "the same norm between the reference and its run at twice the spacing"
    ds.attrs["mode"] = mode
    return ds


def plot(ds: xr.Dataset):
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, ds.sizes["scene"], figsize=(11, 4), sharey=True)
    for ax, sc in zip(axes, ds.scene.values):
        for m in ds.scheme.values:
            e = ds.error.sel({"scene": sc, "scheme": m})
            ax.loglog(ds.spacing, e, "o-", label=f"{m} (slope {float(ds.slope.sel({'scene': sc, 'scheme': m})):.2f})")
        ax.set_title(sc)
        ax.set_xlabel("spacing [m]")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("relative L2 error of u")
    fig.tight_layout()
    return fig
