"""Run files to the formats other tools read: receiver traces as an ObsPy Stream (and through it SAC
or miniSEED files), field snapshots as VTU files with a ParaView collection (.pvd), via meshio.

ObsPy and meshio are the optional `export` extra; both are imported only when an export is made.

Trace naming (one Trace per receiver and component): network "MF", station "R" + the receiver's
index (R0000 ...), location "00", channel = SEED band code of the sampling rate (F >= 1000 Hz,
C >= 250, H >= 80, B >= 10, M >= 1, L below) + "X" (a synthetic, not an instrument) + the
component: E for ux (the x axis), N for uy, Z for uz, R for the MPS particle rotation, C for the
curl. Start time: the epoch (1970-01-01) plus the first sample time, so a trace's times are the
run's. The receiver's reference coordinates are kept in stats.coordinates (x, z[, y] in m) and
the units in stats.units.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING
from xml.sax.saxutils import quoteattr

import numpy as np
import xarray as xr

from .shared.schema import SchemaError

if TYPE_CHECKING:
    import obspy

NETWORK, LOCATION = "MF", "00"
COMPONENT_CODES = {"trace_ux": "E", "trace_uy": "N", "trace_uz": "Z", "trace_rotation": "R", "trace_curl": "C"}
BANDS = ((1000.0, "F"), (250.0, "C"), (80.0, "H"), (10.0, "B"), (1.0, "M"), (0.0, "L"))
FORMATS = ("sac", "mseed", "vtu")


def band_code(rate: float) -> str:
    return next(code for low, code in BANDS if rate >= low)


def _require(module: str) -> object:
    try:
        return __import__(module)
    except ImportError:
        raise SchemaError(f"exporting needs {module}: install the export extra (pip install -e '.[export]')") from None


def to_obspy(ds: xr.Dataset) -> obspy.Stream:
    """An obspy.Stream of the run's receiver traces (see the module docstring for the names)."""
    obspy = _require("obspy")
    if "trace_time" not in ds.dims:
        raise SchemaError("the run has no receiver traces; give the scene receivers")
    t = ds.trace_time.values
    if len(t) < 2:
        raise SchemaError("the run has fewer than two trace samples; nothing to export")
    dt = np.diff(t)
    if not np.allclose(dt, dt[0], rtol=1e-9, atol=0):
        raise SchemaError("the traces are not evenly sampled; ObsPy traces need one sampling rate")
    rate = 1.0 / dt[0]
    stream = obspy.Stream()
    axes = [a for a in ("x", "z", "y") if f"receiver_{a}" in ds.coords]
    for var, code in COMPONENT_CODES.items():
        if var not in ds:
            continue
        for r in range(ds.sizes["receiver"]):
            header = {"network": NETWORK, "station": f"R{r:04d}", "location": LOCATION,
                      "channel": band_code(rate) + "X" + code, "sampling_rate": rate,
                      "starttime": obspy.UTCDateTime(float(t[0]))}
            trace = obspy.Trace(np.ascontiguousarray(ds[var].values[r], dtype=np.float64), header=header)
            trace.stats.coordinates = {a: float(ds[f"receiver_{a}"].values[r]) for a in axes}
            trace.stats.units = ds[var].attrs.get("units", "")
            stream.append(trace)
    return stream


def write_traces(ds: xr.Dataset, fmt: str, out: Path) -> list[Path]:
    """SAC: one file per trace in the folder `out` (NET.STA.LOC.CHA.sac); miniSEED: the file `out`."""
    stream = to_obspy(ds)
    if fmt == "mseed":
        stream.write(str(out), format="MSEED", encoding="FLOAT64")
        return [Path(out)]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for trace in stream:
        path = out / f"{trace.id}.sac"
        trace.write(str(path), format="SAC")
        files.append(path)
    return files


def write_snapshots(ds: xr.Dataset, out: Path) -> list[Path]:
    """One VTU file per snapshot time in the folder `out` (points at the reference node positions,
    quadrilateral or hexahedral cells, the displacement vector and each stored field as point
    data) and `out`/snapshots.pvd, the time collection ParaView opens."""
    meshio = _require("meshio")
    if "time" not in ds.dims or ds.sizes["time"] == 0:
        raise SchemaError("the run has no snapshots; give the scene output.snapshot_times")
    grid = [a for a in ("z", "y", "x") if a in ds.dims]
    fields = [v for v in ("ux", "uy", "uz", "vx", "vy", "vz", "rotation") if v in ds and ds[v].dims[1:] == tuple(grid)]
    if not fields:
        raise SchemaError("the run's snapshots hold no field; give the scene output.fields")
    mesh = np.meshgrid(*(ds[a].values for a in grid), indexing="ij")
    coord = dict(zip(grid, (m.ravel() for m in mesh)))
    points = np.stack([coord["x"], coord.get("y", np.zeros_like(coord["x"])), coord["z"]], axis=1)
    shape = tuple(ds.sizes[a] for a in grid)
    index = np.arange(points.shape[0]).reshape(shape)
    if len(grid) == 2:  # (z, x): counter-clockwise quads in the x-z plane
        a = index[:-1, :-1]
        cells = [("quad", np.stack([a, index[:-1, 1:], index[1:, 1:], index[1:, :-1]], -1).reshape(-1, 4))]
    else:
        c = lambda dz, dy, dx: index[dz:shape[0] - 1 + dz, dy:shape[1] - 1 + dy, dx:shape[2] - 1 + dx]
        corners = [c(0, 0, 0), c(0, 0, 1), c(0, 1, 1), c(0, 1, 0), c(1, 0, 0), c(1, 0, 1), c(1, 1, 1), c(1, 1, 0)]
        cells = [("hexahedron", np.stack(corners, -1).reshape(-1, 8))]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files, entries = [], []
    for k, t in enumerate(ds.time.values):
        data = {f: ds[f].values[k].ravel() for f in fields}
        zero = np.zeros(points.shape[0])
        data["displacement"] = np.stack([data.get("ux", zero), data.get("uy", zero), data.get("uz", zero)], axis=1)
        path = out / f"snapshot_{k:04d}.vtu"
        meshio.write(str(path), meshio.Mesh(points, cells, point_data=data))
        files.append(path)
        entries.append(f'    <DataSet timestep="{float(t):.9g}" file={quoteattr(path.name)}/>')
    pvd = out / "snapshots.pvd"
    pvd.write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
                   + "\n".join(entries) + "\n  </Collection>\n</VTKFile>\n")
    return files + [pvd]
