"""The one Dataset schema both solvers write (CF-style units and long names), and atomic netCDF I/O."""
from __future__ import annotations

import datetime
import json
import os
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import xarray as xr

from scene import SceneError, scene_from_json

from . import __version__  # mpsfdm.shared holds the version (pyproject reads it)
from ._writing import lazy_dask_array_test, remove_stale_temps, signals_deferred, temp_prefix, without_unloaded_dask
from .timeloop import available_memory

lazy_dask_array_test()

VARIABLES = {
    "ux": ("m", "horizontal displacement (along x)"),
    "uy": ("m", "displacement along y"),
    "uz": ("m", "vertical displacement (along z)"),
    "vx": ("m s-1", "velocity along x"),
    "vy": ("m s-1", "velocity along y"),
    "vz": ("m s-1", "velocity along z"),
    "rotation": ("rad", "particle rotation angle (MPS): in 2D about y, positive from x towards z; in 3D the rotation's angle, >= 0"),
    "trace_ux": ("m", "receiver displacement along x"),
    "trace_uy": ("m", "receiver displacement along y"),
    "trace_uz": ("m", "receiver displacement along z"),
    "trace_rotation": ("rad", "receiver particle rotation (MPS): in 2D about y; in 3D the rotation's angle, >= 0"),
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
    "receiver": ("1", "receiver index"),
}
# CF attributes of the coordinates beyond units and long_name (CF-1.10 sec. 4)
COORD_CF = {"x": {"axis": "X"}, "y": {"axis": "Y"}, "z": {"axis": "Z", "positive": "up"},
            "time": {"standard_name": "time", "axis": "T"}, "trace_time": {"standard_name": "time"},
            "energy_time": {"standard_name": "time"}}
CONVENTIONS = "CF-1.10"
COMPRESS_FROM = 4096  # values: variables at least this large are written zlib-compressed ...
# ... in a file of at least this many bytes of data: below it, compressing costs more time than the disk
# saves (a small plate run's 4.9 MB: 90-120 ms to write at level 1, 2.8 MB on disk; 20 ms uncompressed)
COMPRESS_FILES_FROM = 8 * 2 ** 20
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
                              trace_time=("trace_time", np.asarray(receivers["time"], float)),
                              receiver=("receiver", np.arange(len(receivers["line"]), dtype=np.int32)))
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
            ds[name].attrs.update(units=units, long_name=long_name, **COORD_CF.get(name, {}))
    created = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    scene_name = json.loads(scene_json).get("name", "?")
    ds.attrs.update(
        Conventions=CONVENTIONS, title=f"mpsfdm {solver} run of scene {scene_name}", solver=solver, scene=scene_json,
        config=config_json, mpsfdm_version=__version__, git_revision=git_revision(), created=created,
        history=f"{created} mpsfdm {__version__}: {solver} run of scene {scene_name}",
        **{k: (json.dumps(v) if isinstance(v, (dict, list, tuple, bool)) or v is None else v) for k, v in attrs.items()})
    return ds


def check_output_path(path: str | Path) -> bool:
    """Refuse, before any work, an output that cannot be written: an empty or over-long name, a
    directory, a path under a regular file, or a folder this process may not write (probed by
    creating and removing a file in the nearest folder that exists; no folder is made here, the
    writer makes them). Returns whether a file already stands at `path`."""
    text = str(path)
    if not text.strip() or text.endswith(os.sep):
        raise SchemaError(f"--out {text!r}: not a file name; give a path such as run.nc")
    p = Path(path)
    if len(p.name.encode()) > 255 - 40:  # NAME_MAX, less room for the temporary file's prefix and suffix
        raise SchemaError(f"--out: the file name is {len(p.name.encode())} bytes long; use a name under 215 bytes")
    if p.is_dir():
        raise SchemaError(f"--out {text}: is a directory; give a file name inside it, e.g. {p / 'run.nc'}")
    parent = p.parent
    existing = next(up for up in [parent, *parent.parents] if up.exists() or up == up.parent)
    if not existing.is_dir():
        raise SchemaError(f"--out {text}: {existing} is a file, not a folder; choose another --out")
    try:  # probe where the first missing folder would be made: a refusal leaves no folder behind
        fd, probe = tempfile.mkstemp(prefix=f".{p.name}.probe.", dir=existing)
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise SchemaError(f"--out {text}: cannot write in {existing} ({err.strerror}); choose a writable place") from None
    return p.exists()


def write_atomic(ds: xr.Dataset, path: str | Path) -> Path:
    """Write netCDF4 to a temporary file beside `path`, then rename: no partial file survives a
    failure or an interrupt (SIGINT, and SIGTERM where the caller turns it into an exception, as
    the CLI does); the temporary file carries the writer's pid, so one left by a killed writer is
    removed by the next write. The file gets the usual permissions (0666 less the umask).
    Concurrent writers of one path: the last rename wins."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temps(path)
    fd, tmp = tempfile.mkstemp(prefix=temp_prefix(path, os.getpid()), suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        with signals_deferred(), without_unloaded_dask(ds):
            ds.to_netcdf(tmp, format="NETCDF4", engine="netcdf4", encoding=cf_encoding(ds))
        pause = float(os.environ.get("MPSFDM_TEST_WRITE_PAUSE", "0"))  # tests: a window to signal the writer
        if pause > 0:
            time.sleep(pause)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def cf_encoding(ds: xr.Dataset) -> dict[str, dict]:
    """netCDF encoding for CF-clean files: no _FillValue on coordinates, strings as fixed-length
    character arrays (CF has no variable-length strings before 1.11 for most checkers), zlib on
    the large variables of a large file."""
    out = {}
    large = ds.nbytes >= COMPRESS_FILES_FROM
    for name, var in ds.variables.items():
        enc = {}
        if name in ds.coords:
            enc["_FillValue"] = None
        if var.dtype.kind in "US" or var.dtype == object:
            enc["dtype"] = "S1"
        elif var.size >= COMPRESS_FROM and large:
            # level 1 with the byte shuffle: the 3D slab's 173 MB of fields in 1.49 s to 45 MB, where
            # level 4 took 2.17 s for 44 MB (a run's write is part of every sweep's wall time)
            enc.update(zlib=True, complevel=1, shuffle=True)
        if enc:
            out[name] = enc
    return out


def _check_sizes(path: Path, ds: xr.Dataset, scene) -> None:
    """The file's dimensions must be those its own scene, spacing and step count imply."""
    h, n_steps = float(ds.attrs["spacing"]), int(ds.attrs["n_steps"])
    lengths = {"x": scene.geometry.Lx, "z": scene.geometry.Lz, "y": scene.geometry.Ly}
    expected = {a: round(lengths[a] / h) + 1 for a in ("x", "z", "y") if a in ds.dims}
    n_rec = len(scene.receivers.points) + sum(ln.n for ln in scene.receivers.lines)
    if "receiver" in ds.dims:
        expected["receiver"] = n_rec
    for dim, n in expected.items():
        if ds.sizes[dim] != n:
            raise SchemaError(f"{path}: dimension {dim} has {ds.sizes[dim]} entries, its scene and spacing give {n}; "
                              "the file is damaged or not written by mpsfdm run")
    for dim in ("time", "trace_time", "energy_time"):
        if ds.sizes.get(dim, 0) > n_steps + 1:
            raise SchemaError(f"{path}: dimension {dim} has {ds.sizes[dim]} entries for a run of {n_steps} steps; "
                              "the file is damaged or not written by mpsfdm run")


MAX_VARIABLE_SHARE = 0.5  # of the available memory: a file whose data would need more is refused unread


def open_run(path: str | Path, need_snapshots: bool = True) -> xr.Dataset:
    """Open an mpsfdm file, refusing anything that is not one: the attributes, the scene and the
    variables' sizes are checked lazily, before any data is read; then every value must be finite
    (a NaN would otherwise be skipped by the norms and compare as zero error). need_snapshots:
    refuse a run without the displacement field ux (comparisons need it; exports do not)."""
    path = Path(path)
    if not path.is_file():
        raise SchemaError(f"{path}: file not found; give the path of a .nc file written by mpsfdm run")
    try:
        lazy = xr.open_dataset(path, engine="netcdf4")
    except (OSError, ValueError, RuntimeError) as err:
        raise SchemaError(f"{path}: not a readable netCDF file ({err}); give a file written by mpsfdm run") from None
    with lazy:
        missing = [a for a in REQUIRED_ATTRS + ("spacing",) if a not in lazy.attrs]
        if missing:
            raise SchemaError(f"{path}: not an mpsfdm dataset (attributes {missing} missing); give a file written by mpsfdm run")
        try:
            scene = scene_from_json(lazy.attrs["scene"])
        except (json.JSONDecodeError, TypeError) as err:
            raise SchemaError(f"{path}: its scene attribute is not JSON ({err}); give a file written by mpsfdm run") from None
        except SceneError as err:
            raise SchemaError(f"{path}: its scene attribute is not a valid scene ({err})") from None
        grid = [d for d in ("z", "y", "x") if d in lazy.dims]
        if (need_snapshots and "ux" not in lazy) or len(grid) != scene.dim:
            raise SchemaError(f"{path}: no {scene.dim}D displacement field ux; give a run with snapshots")
        _check_sizes(path, lazy, scene)
        lazy = lazy.drop_vars([v for v in lazy.variables if v not in VARIABLES and v not in COORDS])
        need = sum(v.size * v.dtype.itemsize for v in lazy.variables.values())
        if need > MAX_VARIABLE_SHARE * available_memory():
            raise SchemaError(f"{path}: its variables declare {need / 2**30:.3g} GiB, more than half the available "
                              "memory; this is not a run file of this machine's size")
        ds = lazy.load()
    for name, var in ds.data_vars.items():
        if np.issubdtype(var.dtype, np.floating):
            bad = int(np.size(var.values) - np.count_nonzero(np.isfinite(var.values)))
            if bad:
                raise SchemaError(f"{path}: variable {name} holds {bad} non-finite values (NaN or inf); the run "
                                  "blew up or the file is damaged: rerun it")
    return ds
