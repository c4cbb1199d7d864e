"""Strains from node displacements with one operator for both methods, and boundary deficits."""
from __future__ import annotations

import numpy as np
import xarray as xr


def strain_components(ux: np.ndarray, uz: np.ndarray, h: float, iz: int, ix: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(exx, ezz, exz), exz = (du_x/dz + du_z/dx)/2, from node displacements with spacing h (iz, ix
    the z and x axes): second-order central differences inside and second-order one-sided
    differences on the edges (numpy.gradient, edge_order=2)."""
    exx = np.gradient(ux, h, axis=ix, edge_order=2)
    ezz = np.gradient(uz, h, axis=iz, edge_order=2)
    exz = 0.5 * (np.gradient(ux, h, axis=iz, edge_order=2) + np.gradient(uz, h, axis=ix, edge_order=2))
    return exx, ezz, exz


def strains(ds: xr.Dataset) -> xr.Dataset:
    """exx, ezz, exz from ux, uz on the nodes (`strain_components`), the same operator whichever
    solver made the file."""
    h = float(ds.x[1] - ds.x[0])
    exx, ezz, exz = strain_components(ds.ux.values, ds.uz.values, h, ds.ux.dims.index("z"), ds.ux.dims.index("x"))
    out = xr.Dataset({n: (ds.ux.dims, v) for n, v in (("exx", exx), ("ezz", ezz), ("exz", exz))}, coords=ds.ux.coords)
    for n in out.data_vars:
        out[n].attrs.update(units="1", method="numpy.gradient, edge_order=2, on node displacements")
    return out


def boundary_deficit(run: xr.Dataset, reference: xr.Dataset, rows: int = 3) -> xr.Dataset:
    """Deficit 1 - ||eps_run|| / ||eps_ref|| of the strain norm |eps| = sqrt(exx^2 + ezz^2 + 2 exz^2)
    (L2 over x and the shared snapshots) on the top and bottom surface rows (row 0) and `rows` rows
    in, plus the plate interior (rows >= rows+1 from either face) for contrast. Positive values:
    the run underestimates the strain. Both runs must share nodes (same spacing)."""
    def norm_field(ds):
        s = strains(ds)
        return np.sqrt(s.exx ** 2 + s.ezz ** 2 + 2 * s.exz ** 2)

    times = [t for t in run.time.values if np.min(np.abs(reference.time.values - t)) < 0.5 * float(run.attrs["dt"])]
    a = norm_field(run).sel(time=times)
    b = norm_field(reference).sel(time=times, method="nearest").assign_coords(time=a.time)
    b = b.interp(x=a.x, z=a.z)
    nz = a.sizes["z"]

    def deficit(**at):
        return 1 - float(np.sqrt((a.isel(**at) ** 2).sum() / (b.isel(**at) ** 2).sum()))

    data = {(face, k): deficit(z=zi) for k in range(rows + 1) for face, zi in (("bottom", k), ("top", nz - 1 - k))}
    interior = deficit(z=slice(rows + 1, nz - rows - 1))
    corners = {name: deficit(z=zi, x=xi) for name, (zi, xi) in {"top_right": (nz - 1, -1), "bottom_right": (0, -1)}.items()}
    ds = xr.Dataset(
        {"deficit": (("face", "row"), np.array([[data[(f, k)] for k in range(rows + 1)] for f in ("bottom", "top")])),
         "interior_deficit": ((), interior),
         "corner_deficit": (("corner",), np.array(list(corners.values())))},
        coords={"face": ["bottom", "top"], "row": np.arange(rows + 1), "corner": list(corners)})
    ds.attrs["method"] = boundary_deficit.__doc__.split("\n")[0]
    return ds


def row_strain_norm(ds: xr.Dataset, z: float, x: np.ndarray, times: np.ndarray | None = None) -> float:
    """sqrt(sum |eps|^2) of the strain norm |eps| = sqrt(exx^2 + ezz^2 + 2 exz^2) on the node row at
    height z [m], over the nodes at `x` [m] and the snapshots at `times` (all when None): each run's
    strain from its own node displacements at its own spacing (`strains`, one operator for both
    solvers), sampled on points every run of a nested ladder holds (such as the coarsest level's
    nodes), so that runs at different spacings compare on the same points."""
    s = strains(ds)
    norm = np.sqrt(s.exx ** 2 + s.ezz ** 2 + 2 * s.exz ** 2)
    h = float(ds.x[1] - ds.x[0])
    iz = int(np.argmin(np.abs(ds.z.values - z)))
    ix = np.rint(np.asarray(x, float) / h).astype(int)
    if abs(float(ds.z[iz]) - z) > 1e-6 * h or np.any(np.abs(ix * h - np.asarray(x)) > 1e-6 * h):
        raise ValueError(f"the points (z = {z} m, x on a {h:g} m grid?) are not nodes of this run")
    k = (np.arange(ds.sizes["time"]) if times is None else
         np.array([int(np.argmin(np.abs(ds.time.values - t))) for t in times]))
    return float(np.sqrt(np.sum(norm.values[k][:, iz][:, ix] ** 2)))
