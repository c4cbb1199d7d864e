"""The MPS switches side by side on the paper plate: p_ij vs the printed p_j (eq. 13), global n0
vs each particle's n0_i; speeds, head waves, boundary strain and error against the FDM."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from compare import boundary_deficit, window_error
from compare.report import head_wave_summary
from mps.dispersion import phase_speeds
from scene import load_scene

from .common import open_result, run_cached

VARIANTS = (("pij", "global"), ("pj", "global"), ("pij", "local"), ("pj", "local"))


def compute(outdir: Path, mode: str = "full") -> xr.Dataset:
    ref = open_result(run_cached(outdir, "fdm", "uenishi2009", {"order": 2}))
    mat = load_scene("uenishi2009").material
    rows = {k: [] for k in ("error", "pick_error", "top_deficit", "interior_deficit", "cp_ratio", "cs_ratio", "wall")}
    for pressure, n0 in VARIANTS:
        run = open_result(run_cached(outdir, "mps", "uenishi2009", {"pressure": pressure, "n0": n0}))
        rows["error"].append(window_error(run, ref))
        rows["pick_error"].append(head_wave_summary(run)["mean_abs_error_s"])
        dfc = boundary_deficit(run, ref)
        rows["top_deficit"].append(float(dfc.deficit.sel(face="top", row=0)))
        rows["interior_deficit"].append(float(dfc.interior_deficit))
        cP, cS = phase_speeds(2 * np.pi / 0.64, (1, 0), 2, 2.1, 0.01, mat.rho, mat.lam(2), mat.mu, pressure == "pj")
        rows["cp_ratio"].append(cP / mat.cp(2))
        rows["cs_ratio"].append(cS / mat.cs())
        rows["wall"].append(float(run.attrs["wall_time_s"]))
    names = [f"{p}/{n}" for p, n in VARIANTS]
    ds = xr.Dataset({k: ("variant", np.array(v)) for k, v in rows.items()}, coords={"variant": names})
    ds.error.attrs["method"] = "relative L2 of u over the paper snapshots against FDM order 2 on the same points"
    ds.cp_ratio.attrs["method"] = "interior lattice dispersion (mps.dispersion) at the paper's 0.64 m wavelength"
    ds.attrs["mode"] = mode
    return ds


def plot(ds: xr.Dataset):
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.5))
    for ax, var, label in zip(axes, ("error", "top_deficit", "cp_ratio"),
                              ("L2 error against FDM", "top-row strain deficit", "cp(MPS)/cp at 0.64 m")):
        ax.bar(ds.variant.values, ds[var].values)
        ax.set_title(label)
        ax.tick_params(axis="x", rotation=30)
    fig.tight_layout()
    return fig
