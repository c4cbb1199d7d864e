"""The one Dataset schema both solvers write (CF-style units and long names), and atomic netCDF I/O."""
from __future__ import annotations

import datetime
import json
import os
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import xarray as xr

from . import __version__

VARIABLES = {
    "ux": ("m", "horizontal displacement (along x)"),
    "uy": ("m", "displacement along y"),
    "uz": ("m", "vertical displacement (along z)"),
    "vx": ("m s-1", "velocity along x"),
    "vy": ("m s-1", "velocity along y"),
    "vz": ("m s-1", "velocity along z"),
    "rotation": ("rad", "particle rotation angle in the x-z plane, positive from x towards z (MPS)"),
    "trace_ux": ("m", "receiver displacement along x"),
    "trace_uy": ("m", "receiver displacement along y"),
    "trace_uz": ("m", "receiver displacement along z"),
    "trace_rotation": ("rad", "receiver particle rotation about y (MPS)"),
    "trace_curl": ("rad", "receiver local rotation (du_z/dx - du_x/dz)/2 from node displacements"),
    "kinetic_energy": ("J m-1", "kinetic energy (per unit thickness in 2D)"),
    "strain_energy": ("J m-1", "strain energy (per unit thickness in 2D)"),
}
COORDS = {
    "x": ("m", "reference x coordinate"),
    "y": ("m", "reference y coordinate"),
    "z": ("m", "reference z coordinate"),
    "time": ("s", "snapshot time"),
    "trace_time": ("s", "receiver sampling time"),
    "energy_time": ("s", "energy sampling time"),
    "receiver_x": ("m", "receiver reference x coordinate"),
    "receiver_y": ("m", "receiver reference y coordinate"),
    "receiver_z": ("m", "receiver reference z coordinate"),
    "receiver_line": ("1", "name of the receiver line (empty for single points)"),
}
REQUIRED_ATTRS = ("solver", "scene", "config", "dt", "n_steps")


class SchemaError(ValueError):
    """A file is not an mpsfdm dataset, or misses what a comparison needs."""


def git_revision() -> str:
    try:
        here = Path(__file__).resolve().parent
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=here, capture_output=True,
                              text=True, timeout=5).stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def build_dataset(solver: str, scene_json: str, config_json: str, grid_coords: dict[str, np.ndarray],
                  snapshot_time: np.ndarray, snapshots: dict[str, np.ndarray],
                  receivers: dict | None, energy: dict | None, attrs: dict) -> xr.Dataset:
    """Assemble the shared schema.

    grid_coords : {"z": ..., "x": ...} (plus "y" in 3D), in array order
    snapshots : {name: array (time, *grid)}
    receivers : {"coords": {"receiver_x": ..., ...}, "line": names, "time": t, "traces": {name: (receiver, t)}}
    energy : {"time": t, "kinetic_energy": ..., "strain_energy": ...}
    """
    dims = tuple(grid_coords)
    ds = xr.Dataset(coords={**{d: (d, np.asarray(v, float)) for d, v in grid_coords.items()},
                            "time": ("time", np.asarray(snapshot_time, float))})
    for name, arr in snapshots.items():
        ds[name] = (("time",) + dims, np.asarray(arr))
    if receivers:
        ds = ds.assign_coords({k: ("receiver", np.asarray(v, float)) for k, v in receivers["coords"].items()})
        ds = ds.assign_coords(receiver_line=("receiver", np.asarray(receivers["line"], dtype=str)),
                              trace_time=("trace_time", np.asarray(receivers["time"], float)))
        for name, arr in receivers["traces"].items():
            ds["trace_" + name] = (("receiver", "trace_time"), np.asarray(arr))
    if energy:
        ds = ds.assign_coords(energy_time=("energy_time", np.asarray(energy["time"], float)))
        for name in ("kinetic_energy", "strain_energy"):
            ds[name] = (("energy_time",), np.asarray(energy[name], float))
    for name in ds.variables:
        table = VARIABLES if name in VARIABLES else COORDS
        if name in table:
            units, long_name = table[name]
            ds[name].attrs.update(units=units, long_name=long_name)
    ds.attrs.update(
        Conventions="CF-1.8", title=f"mpsfdm {solver} run", solver=solver, scene=scene_json,
        config=config_json, mpsfdm_version=__version__, git_revision=git_revision(),
        created=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        **{k: (json.dumps(v) if isinstance(v, (dict, list, tuple, bool)) or v is None else v) for k, v in attrs.items()})
    return ds


def write_atomic(ds: xr.Dataset, path: str | Path) -> Path:
    """Write netCDF4 to a temporary file beside `path`, then rename: no partial file survives."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        ds.to_netcdf(tmp, format="NETCDF4", engine="netcdf4")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def open_run(path: str | Path) -> xr.Dataset:
    """Open an mpsfdm file, refusing anything that is not one."""
    path = Path(path)
    if not path.is_file():
        raise SchemaError(f"{path}: file not found; give the path of a .nc file written by mpsfdm run")
    try:
        ds = xr.load_dataset(path, engine="netcdf4")
    except (OSError, ValueError) as err:
        raise SchemaError(f"{path}: not a netCDF file ({err}); give a file written by mpsfdm run") from None
    missing = [a for a in REQUIRED_ATTRS if a not in ds.attrs]
    if missing:
        raise SchemaError(f"{path}: not an mpsfdm dataset (attributes {missing} missing); give a file written by mpsfdm run")
    return ds
