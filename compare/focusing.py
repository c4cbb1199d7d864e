"""Wave focusing in a plate at late times (Uenishi 2009, sec. 3: "the wave focusing effect at later
stages, induced by the upper and lower (and right) boundaries, seems to be too little [in MPS]
(see e.g. 1.164 s)")."""
from __future__ import annotations

import numpy as np
import xarray as xr

from mpsfdm.shared.schema import SchemaError
from scene import paper_times

PAPER_TIME = paper_times()[-1]  # s, the paper's "1.164 s": step 270 of its dt, 1.16355 s
RIGHT_PART_X = 0.7    # m, where the plate's right part (near the right edge) begins


def focusing(ds: xr.Dataset, time: float = PAPER_TIME, x_min: float = RIGHT_PART_X) -> xr.Dataset:
    """Focusing measures on the snapshot nearest `time` [s] (within half a step), over the part of
    the plate with x >= x_min [m] (near the right edge), from |u| = sqrt(ux^2 + uz^2):

    * peak: max |u| in that region [m];
    * mid_peak, surface_peak: max |u| on the mid-plane row (the rows nearest Lz/2: two when it
      falls between rows, as on the paper's 20-row plate) and on the top and bottom rows there [m];
    * ratio = mid_peak / surface_peak: > 1 when the waves reflected by the two faces focus on the
      mid-plane, the effect the paper finds too weak in MPS."""
    for v in ("ux", "uz"):
        if v not in ds:
            raise SchemaError(f"variable {v!r} is missing from a {ds.attrs.get('solver', '?')} run; give the scene snapshots")
    k = int(np.argmin(np.abs(ds.time.values - time)))
    if abs(float(ds.time[k]) - time) > 0.5 * float(ds.attrs["dt"]) + 1e-9:
        raise SchemaError(f"the run has no snapshot at t = {time} s (nearest {float(ds.time[k]):.4g} s); add it to "
                          "output.snapshot_times")
    region = ds.x.values >= x_min - 1e-9
    mag = np.hypot(ds.ux.values[k], ds.uz.values[k])[:, region]
    z = ds.z.values
    off = np.abs(z - 0.5 * (z[0] + z[-1]))
    mid = off <= off.min() + 1e-6 * (z[1] - z[0])  # both rows when the mid-plane falls between two
    peak, mid_peak, surface_peak = float(mag.max()), float(mag[mid].max()), float(max(mag[0].max(), mag[-1].max()))
    out = xr.Dataset({"peak": ((), peak, {"units": "m", "long_name": f"max |u| for x >= {x_min} m"}),
                      "mid_peak": ((), mid_peak, {"units": "m", "long_name": "max |u| on the mid-plane row there"}),
                      "surface_peak": ((), surface_peak, {"units": "m", "long_name": "max |u| on the faces there"}),
                      "ratio": ((), mid_peak / surface_peak, {"units": "1", "long_name": "mid_peak / surface_peak"})})
    out.attrs.update(time=float(ds.time[k]), x_min=x_min, solver=ds.attrs.get("solver", "?"))
    return out
