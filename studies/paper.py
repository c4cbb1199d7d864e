"""The paper's Figs. 4 (MPS) and 5 (FDM) on the paper plate, with difference maps, head-wave
picks and boundary-strain deficits (Uenishi 2009, sec. 3)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import xarray as xr

from compare import boundary_deficit, error_norms
from compare.report import head_wave_summary

from .common import open_result, run_cached


def compute(outdir: Path, mode: str = "full") -> xr.Dataset:
    f = run_cached(outdir, "fdm", "uenishi2009", {"order": 2})
    m = run_cached(outdir, "mps", "uenishi2009", {})
    a, b = open_result(m), open_result(f)
    norms = error_norms(a, b)
    dfc = boundary_deficit(a, b)
    hw = {"mps": head_wave_summary(a), "fdm": head_wave_summary(b)}
    ds = xr.merge([norms, dfc.rename({"deficit": "strain_deficit"})])
    ds["head_wave_pick_mps"] = ("hw_x", np.array(hw["mps"]["pick"]))
    ds["head_wave_pick_fdm"] = ("hw_x", np.array(hw["fdm"]["pick"]))
    ds["head_wave_theory"] = ("hw_x", np.array(hw["mps"]["theory"]))
    ds = ds.assign_coords(hw_x=np.array(hw["mps"]["x"]))
    ds.attrs.update(fdm_file=str(f), mps_file=str(m), mode=mode,
                    head_wave=json.dumps({k: {kk: v[kk] for kk in ("mean_abs_error_s", "amplitude_ratio")} for k, v in hw.items()}),
                    mps_wall_time_s=float(a.attrs["wall_time_s"]), fdm_wall_time_s=float(b.attrs["wall_time_s"]))
    return ds


def plot(ds: xr.Dataset):
    import matplotlib.pyplot as plt
    a, b = open_result(Path(ds.attrs["mps_file"])), open_result(Path(ds.attrs["fdm_file"]))
    nt = a.sizes["time"]
    fig, axes = plt.subplots(nt, 6, figsize=(16, 1.2 * nt + 1), sharex=True, sharey=True)
    lim = {c: float(max(np.abs(a[c]).max(), np.abs(b[c]).max())) for c in ("ux", "uz")}
    for k in range(nt):
        for col, (src, c) in enumerate([(a, "ux"), (b, "ux"), (None, "ux"), (a, "uz"), (b, "uz"), (None, "uz")]):
            ax = axes[k, col]
            field = (a[c][k] - b[c][k]) if src is None else src[c][k]
            ax.pcolormesh(a.x, a.z, field, cmap="RdBu_r", vmin=-lim[c], vmax=lim[c], shading="auto")
            ax.set_aspect("equal")
            if k == 0:
                ax.set_title({0: "MPS ux", 1: "FDM ux", 2: "MPS - FDM ux", 3: "MPS uz", 4: "FDM uz", 5: "MPS - FDM uz"}[col], fontsize=9)
            if col == 0:
                ax.set_ylabel(f"{float(a.time[k]):.3f} s", fontsize=8)
    fig.suptitle(f"Paper plate: both methods on one colour scale per component (|ux| <= {lim['ux']:.2e} m, |uz| <= {lim['uz']:.2e} m)")
    fig.tight_layout()
    return fig


def plot_picks(ds: xr.Dataset):
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(ds.hw_x, ds.head_wave_theory, "k-", label="theory x/cp + d cos(theta_c)/cs")
    ax.plot(ds.hw_x, ds.head_wave_pick_fdm, "o", ms=3, label="FDM pick")
    ax.plot(ds.hw_x, ds.head_wave_pick_mps, "x", ms=3, label="MPS pick")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("arrival of rotation, one row below the top face [s]")
    ax.legend()
    fig.tight_layout()
    return fig
