"""Displacement-error norms between two runs of one scene, on common reference points."""
from __future__ import annotations

import numpy as np
import xarray as xr

from mpsfdm.shared.schema import SchemaError
from scene import to_dict

from ._runs import run_scene
from .strain import strain_components


def _scene_dict(ds: xr.Dataset) -> dict:
    """The run's scene as a dict, without its name."""
    d = to_dict(run_scene(ds))
    d.pop("name", None)
    return d


def same_scene(a: xr.Dataset, b: xr.Dataset) -> None:
    """Refuse runs of different scenes (the scenes must match, apart from their names)."""
    sa, sb = _scene_dict(a), _scene_dict(b)
    if sa != sb:
        diff = sorted(k for k in set(sa) | set(sb) if sa.get(k) != sb.get(k))
        raise SchemaError(f"the two runs are of different scenes (they differ in {diff}); compare runs of one scene")


def sub_grid(fine: np.ndarray, coarse: np.ndarray) -> slice | None:
    """The slice of the coordinates `fine` (ascending, uniform) that are the coordinates `coarse`
    to 1e-9 of fine's spacing (a finer grid whose nodes include the coarser one's), or None."""
    if len(fine) < 2 or len(coarse) < 2:
        return None
    h = float(fine[1] - fine[0])
    start, step = round(float(coarse[0] - fine[0]) / h), round(float(coarse[1] - coarse[0]) / h)
    index = start + step * np.arange(len(coarse))
    if start < 0 or step < 1 or index[-1] >= len(fine) or not np.allclose(fine[index], coarse, rtol=0, atol=1e-9 * abs(h)):
        return None
    return slice(start, int(index[-1]) + 1, step)


def _nearest(times: np.ndarray, wanted: list[float]) -> np.ndarray | slice:
    """Indices of the times nearest each wanted one (slice(None) when that is every time, in order)."""
    index = np.array([int(np.argmin(np.abs(times - t))) for t in wanted], dtype=np.int64)
    return slice(None) if np.array_equal(index, np.arange(len(times))) else index


def common_points(a: xr.Dataset, b: xr.Dataset, var: str) -> tuple[xr.DataArray, xr.DataArray]:
    """Both runs' `var` on the coarser run's reference points and the snapshot times they share.

    The finer run is interpolated linearly (xarray.interp) onto the coarser run's nodes, or read at
    them where its grid holds them (sub_grid: what linear interpolation gives there, without its
    cost); times are matched to within half the larger time step."""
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
    fc = coarse[var].isel(time=_nearest(coarse.time.values, times))
    ff = fine[var].isel(time=_nearest(fine.time.values, times)).assign_coords(time=fc.time)
    if not all(fine.sizes[d] == coarse.sizes[d] and np.allclose(fine[d], coarse[d], rtol=0, atol=1e-12) for d in spatial):
        nodes = {d: sub_grid(fine[d].values, coarse[d].values) for d in spatial}
        if all(s is not None for s in nodes.values()):
            ff = ff.isel(nodes).assign_coords({d: coarse[d] for d in spatial})
        else:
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
    for v in ds.data_vars:
        ds[v].attrs = {"units": "1", "long_name": f"relative {v.split('_')[0]} error of {v.split('_', 1)[1]}"}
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


def energy_norm_error(run: xr.Dataset, reference: xr.Dataset) -> xr.DataArray:
    """Relative error in the strain-energy norm per snapshot (2D runs):

        ||e||_E / ||u_ref||_E,   ||v||_E^2 = sum_nodes (lam/2 (tr eps)^2 + mu eps:eps) h^2,  e = u - u_ref

    with eps(v) from `strain.strain_components` on the coarser run's nodes, applied to both
    displacement fields after `common_points`. Weighs gradients, so it sees boundary-strain errors
    that the L2 norm of u hides."""
    same_scene(run, reference)
    (ux, ux_r), (uz, uz_r) = common_points(run, reference, "ux"), common_points(run, reference, "uz")
    mat = run_scene(run).material
    lam, mu = mat.lam(2), mat.mu
    h = float(ux.x[1] - ux.x[0])
    iz, ix = ux.dims.index("z"), ux.dims.index("x")

    def energy(a, b):
        exx, ezz, exz = strain_components(a, b, h, iz, ix)
        dens = 0.5 * lam * (exx + ezz) ** 2 + mu * (exx ** 2 + ezz ** 2 + 2 * exz ** 2)
        return dens.sum(axis=(iz, ix)) * h * h

    err = energy(ux.values - ux_r.values, uz.values - uz_r.values)
    ref = energy(ux_r.values, uz_r.values)
    out = xr.DataArray(np.sqrt(err / ref), dims=("time",), coords={"time": ux.time.values}, name="energy_norm_error")
    out.attrs.update(units="1", method=energy_norm_error.__doc__.split("\n\n")[1].strip())
    return out


def trace_error(run: xr.Dataset, reference: xr.Dataset, var: str = "trace_ux",
                t_min: float = -np.inf, t_max: float = np.inf) -> xr.DataArray:
    """Relative L2 misfit per receiver over the time window [t_min, t_max]:
    ||d - d_ref||_2 / ||d_ref||_2, the reference trace linearly interpolated in time onto the run's
    trace times. Receivers are matched by their reference coordinates."""
    same_scene(run, reference)
    for ds in (run, reference):
        if var not in ds:
            raise SchemaError(f"variable {var!r} is missing from a {ds.attrs.get('solver', '?')} run; "
                              "give the scene receivers")
    if not (np.allclose(run.receiver_x, reference.receiver_x) and np.allclose(run.receiver_z, reference.receiver_z)):
        raise SchemaError("the two runs have different receivers; give both the same scene receivers")
    t = run.trace_time.values
    keep = (t >= t_min) & (t <= t_max)
    a = run[var].values[:, keep]
    b = np.array([np.interp(t[keep], reference.trace_time.values, tr) for tr in reference[var].values])
    den = np.linalg.norm(b, axis=1)
    out = xr.DataArray(np.linalg.norm(a - b, axis=1) / np.where(den > 0, den, np.nan), dims=("receiver",),
                       coords={"receiver_x": ("receiver", run.receiver_x.values),
                               "receiver_z": ("receiver", run.receiver_z.values)}, name=f"{var}_error")
    out.attrs.update(units="1", method=trace_error.__doc__.split("\n")[0] + f" window [{t_min}, {t_max}] s")
    return out
