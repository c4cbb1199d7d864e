"""The atomic netCDF write's helpers (mpsfdm.shared.schema.write_atomic): the temporary file's name
and the removal of a killed writer's, signals deferred over the write, and dask's distributed
scheduler hidden from a plain-array write; xarray's test for dask arrays answered without
importing dask (lazy_dask_array_test)."""
from __future__ import annotations

import contextlib
import glob
import os
import signal
import sys
import threading
from pathlib import Path
from typing import Iterator

import xarray as xr
from xarray.namedarray import pycompat


def temp_prefix(path: Path, pid: int) -> str:
    return f".{path.name}.{pid}."


def remove_stale_temps(path: Path) -> None:
    """Temporary files that a killed writer (SIGKILL, power loss) left beside `path`: those whose
    writer's process no longer exists are removed."""
    for tmp in path.parent.glob(f".{glob.escape(path.name)}.*.tmp"):
        pid = tmp.name[len(path.name) + 2:].split(".", 1)[0]
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            tmp.unlink(missing_ok=True)
        except PermissionError:  # a live process of another user
            pass


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """SIGINT and SIGTERM wait until the block is done, then act as they would have: raised inside
    the netCDF library's write they would leave xarray's file lock held, and its own clean-up would
    wait on it for ever. (Blocking the signals would not do: numba's threads would take them.)
    Only the main thread can set handlers; elsewhere the block runs as it is."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    saved = {s: signal.signal(s, lambda signum, frame: caught.append(signum)) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in saved.items():
            signal.signal(s, handler)
    if caught:
        handler = saved[caught[0]]
        if callable(handler):
            handler(caught[0], None)
        elif handler != signal.SIG_IGN:
            os.kill(os.getpid(), caught[0])


@contextlib.contextmanager
def without_unloaded_dask(ds: xr.Dataset) -> Iterator[None]:
    """Hide dask's distributed scheduler, unless loaded, while plain arrays are written: to_netcdf
    imports it (0.15-0.35 s of a small run) only to ask whether a client is active."""
    hide = ("distributed", "dask.distributed") if "distributed" not in sys.modules and not ds.chunks else ()
    sys.modules.update(dict.fromkeys(hide))  # their import raises ImportError: dask and xarray take no client
    try:
        yield
    finally:
        for name in (n for n in hide if n in sys.modules and sys.modules[n] is None):
            del sys.modules[name]


class _DaskArraysOnceImported:
    """xarray's record of the dask duck-array module (xarray.namedarray.pycompat) until dask.array is
    imported: no object is a dask array before that, so its array type is the empty tuple; from
    then on xarray's own record, built at the first question."""

    def __getattr__(self, name: str):
        if "dask.array" in sys.modules or name not in ("type", "version"):
            real = pycompat.DuckArrayModule("dask")
            pycompat._cached_duck_array_modules["dask"] = real
            return getattr(real, name)
        return () if name == "type" else pycompat.Version("0.0.0")


def lazy_dask_array_test() -> None:
    """xarray imports dask.array the first time it builds a Variable, only to ask whether the data is
    a dask array (0.4 s of a small run); answered from whether dask.array is imported instead. Left
    alone where the xarray version keeps no such record, or has made it already."""
    cache = getattr(pycompat, "_cached_duck_array_modules", None)
    if isinstance(cache, dict) and hasattr(pycompat, "DuckArrayModule") and "dask" not in cache:
        cache["dask"] = _DaskArraysOnceImported()
