"""`mpsfdm plot`: one run's snapshot (each stored field on its own colour scale, at the body's true
aspect ratio) and its receiver traces, in one figure."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from .shared.schema import SchemaError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

MAX_TRACES = 12  # receivers drawn, evenly picked from all


def run_figure(ds: xr.Dataset, time: float | None = None) -> Figure:
    """Snapshot panels (2D runs; a 3D run shows its y mid-plane) at the snapshot nearest `time`
    (default: the last), and a panel of receiver traces when the run has them."""
    import matplotlib.pyplot as plt
    fields = [v for v in ("ux", "uz", "uy", "vx", "vz", "vy", "rotation") if v in ds and "time" in ds[v].dims]
    has_snap = bool(fields) and ds.sizes.get("time", 0) > 0
    traces = [v for v in ("trace_ux", "trace_uz", "trace_uy") if v in ds]
    if not has_snap and not traces:
        raise SchemaError("the run has neither snapshots nor receiver traces: nothing to plot")
    rows = (1 if has_snap else 0) + (1 if traces else 0)
    fig = plt.figure(figsize=(10.0, 3.6 * rows + 0.4))
    grid = fig.add_gridspec(rows, max(len(fields), 1) if has_snap else 1)
    title = f"{ds.attrs.get('solver', '?')} run"
    if has_snap:
        times = ds.time.values
        k = len(times) - 1 if time is None else int(np.argmin(np.abs(times - time)))
        if time is not None and abs(times[k] - time) > 0.5 * float(ds.attrs.get("dt", 0)) + 1e-12:
            title += f" (snapshot nearest t = {time:g} s)"
        for j, name in enumerate(fields):
            field = ds[name].isel(time=k)
            if "y" in field.dims:
                field = field.isel(y=field.sizes["y"] // 2)
            ax = fig.add_subplot(grid[0, j])
            lim = float(np.nanmax(np.abs(field.values))) or 1.0
            im = ax.pcolormesh(ds.x.values, ds.z.values, field.transpose("z", "x").values, cmap="RdBu_r",
                               vmin=-lim, vmax=lim, shading="nearest")
            ax.set_aspect("equal")
            ax.set_xlabel("x [m]")
            ax.set_ylabel("z [m]")
            ax.set_title(f"{name} at t = {times[k]:.4g} s", fontsize=9)
            fig.colorbar(im, ax=ax, orientation="horizontal", pad=0.25, label=f"{name} [{ds[name].attrs.get('units', '')}]")
    if traces:
        ax = fig.add_subplot(grid[rows - 1, :])
        n = ds.sizes["receiver"]
        pick = np.unique(np.linspace(0, n - 1, min(n, MAX_TRACES)).round().astype(int))
        t = ds.trace_time.values
        scale = float(np.nanmax(np.abs(ds[traces[0]].values))) or 1.0
        for i, r in enumerate(pick):
            ax.plot(t, i + 0.45 * ds[traces[0]].values[r] / scale, "k", lw=0.8)
        ax.set_yticks(range(len(pick)), [f"({float(ds.receiver_x[r]):.3g}, {float(ds.receiver_z[r]):.3g})" for r in pick],
                      fontsize=7)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("receiver (x, z) [m]")
        ax.set_title(f"{traces[0]} at {len(pick)} of {n} receivers, each scaled by the largest |{traces[0]}| = "
                     f"{scale:.3g} {ds[traces[0]].attrs.get('units', '')}", fontsize=9)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
