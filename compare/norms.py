"""Displacement-error norms between two runs of one scene, on common reference points."""
from __future__ import annotations

import json

import numpy as np
import xarray as xr

from mpsfdm.schema import SchemaError


def same_scene(a: xr.Dataset, b: xr.Dataset) -> None:
    """Refuse runs of different scenes (the scene JSON must match, apart from its name)."""
    sa, sb = json.loads(a.attrs["scene"]), json.loads(b.attrs["scene"])
    sa.pop("name", None)
    sb.pop("name", None)
    if sa != sb:
        diff = sorted(k for k in set(sa) | set(sb) if sa.get(k) != sb.get(k))
        raise SchemaError(f"the two runs are of different scenes (they differ in {diff}); compare runs of one scene")


def common_points(a: xr.Dataset, b: xr.Dataset, var: str) -> tuple[xr.DataArray, xr.DataArray]:
    """Both runs' `var` on the coarser run's reference points and the snapshot times they share.

    The finer run is interpolated linearly (xarray.interp) onto the coarser run's nodes; times are
    matched to within half the larger time step."""
    for ds in (a, b):
        if var not in ds:
            raise SchemaError(f"variable {var!r} is missing from a {ds.attrs.get('solver', '?')} run; "
                              f"rerun with output.fields including {var}")
    spatial = [d for d in a[var].dims if d != "time"]
    coarse, fine = (a, b) if a.sizes[spatial[-1]] <= b.sizes[spatial[-1]] else (b, a)
    tol = 0.5 * max(float(a.attrs["dt"]), float(b.attrs["dt"]))
    times = [t for t in coarse.time.values if np.min(np.abs(fine.time.values - t)) <= tol]
    if not times:
        raise SchemaError("the two runs share no snapshot time; give both the same output.snapshot_times")
    fc = coarse[var].sel(time=times, method="nearest")
    ff = fine[var].sel(time=times, method="nearest").assign_coords(time=fc.time)
    ff = ff.interp({d: coarse[d] for d in spatial})
    return (fc, ff) if coarse is a else (ff, fc)


def error_norms(run: xr.Dataset, reference: xr.Dataset) -> xr.Dataset:
    """Relative L2 and max errors of ux, uz and |u| per snapshot time:

        L2 = ||u - u_ref||_2 / ||u_ref||_2,   max = max|u - u_ref| / max|u_ref|

    over the common points (see `common_points`); |u| compares the displacement magnitudes."""
    same_scene(run, reference)
    out = {}
    comps = [c for c in ("ux", "uz", "uy") if c in run and c in reference]
    pairs = {c: common_points(run, reference, c) for c in comps}
    spatial = [d for d in pairs[comps[0]][0].dims if d != "time"]
    for c, (u, r) in pairs.items():
        out[f"l2_{c}"] = np.sqrt(((u - r) ** 2).sum(spatial) / (r ** 2).sum(spatial))
        out[f"max_{c}"] = np.abs(u - r).max(spatial) / np.abs(r).max(spatial)
    mag = np.sqrt(sum(pairs[c][0] ** 2 for c in comps))
    mag_r = np.sqrt(sum(pairs[c][1] ** 2 for c in comps))
    out["l2_u"] = np.sqrt(sum(((pairs[c][0] - pairs[c][1]) ** 2).sum(spatial) for c in comps)
                          / sum((pairs[c][1] ** 2).sum(spatial) for c in comps))
    out["max_magnitude"] = np.abs(mag - mag_r).max(spatial) / mag_r.max(spatial)
    ds = xr.Dataset(out)
    ds.attrs.update(method="relative L2 and max norms on the coarser run's nodes; finer run linearly interpolated",
                    run=run.attrs["solver"], reference=reference.attrs["solver"])
    return ds


def window_error(run: xr.Dataset, reference: xr.Dataset) -> float:
    """Relative L2 error of the displacement vector over all shared snapshots together."""
    comps = [c for c in ("ux", "uz", "uy") if c in run and c in reference]
    num = den = 0.0
    for c in comps:
        u, r = common_points(run, reference, c)
        num += float(((u - r) ** 2).sum())
        den += float((r ** 2).sum())
    return float(np.sqrt(num / den))
