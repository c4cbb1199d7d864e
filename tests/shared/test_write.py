"""mpsfdm.shared.schema.write_atomic's write of a plain-array Dataset in a process without dask's
distributed scheduler: the file is whole, distributed is not imported for it (xarray asks dask
for an active client, 0.15-0.35 s of a small run), and no placeholder is left in sys.modules; nor is
dask.array imported to build one, while dask arrays stay dask arrays."""
import subprocess
import sys

import netCDF4
import numpy as np
import xarray as xr

from mpsfdm.shared.schema import COMPRESS_FILES_FROM, COMPRESS_FROM, write_atomic

SCRIPT = """
import sys
import numpy as np, xarray as xr
from mpsfdm.shared.schema import write_atomic
ds = xr.Dataset({"u": (("t",), np.arange(4.0))})
write_atomic(ds, sys.argv[1])
assert "distributed" not in sys.modules, "distributed was imported"
assert "dask.distributed" not in sys.modules and "distributed" not in sys.modules
np.testing.assert_array_equal(xr.load_dataset(sys.argv[1]).u.values, np.arange(4.0))
import dask.distributed  # importable again after the write
print("ok")
"""


def test_a_plain_write_imports_no_distributed_scheduler_and_leaves_none_hidden(tmp_path):
    r = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path / "a.nc")], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr[-2000:]


DASK_TEST = """
import sys
import numpy as np, xarray as xr
from mpsfdm.shared.schema import write_atomic
ds = xr.Dataset({"u": (("t",), np.arange(4.0)), "m": (("t",), np.ma.masked_array(np.arange(4.0), [0, 1, 0, 0]))})
write_atomic(ds, sys.argv[1])
assert "dask.array" not in sys.modules, "dask.array was imported"
assert np.isnan(ds.m.values[1]) and ds.chunks == {}
import dask.array as da
lazy = xr.DataArray(da.ones(4, chunks=2), dims="t")
assert isinstance(lazy.data, da.Array) and lazy.chunks == ((2, 2),), "a dask array was not seen as one"
masked = xr.DataArray(da.ma.masked_array(da.ones(4, chunks=2), mask=[0, 1, 0, 0]), dims="t")
assert np.isnan(masked.values[1]), "a masked dask array was not filled"
print("ok")
"""


def test_a_plain_dataset_imports_no_dask_array_and_dask_arrays_stay_dask(tmp_path):
    """mpsfdm.shared.schema answers xarray's dask-array test lazily (_writing.lazy_dask_array_test):
    building and writing a plain Dataset (a masked array included, whose test reads the record)
    does not import dask.array (0.4 s of a small run), and once dask.array is imported a dask
    array, masked or not, is still seen as one (kept lazy, its mask filled)."""
    r = subprocess.run([sys.executable, "-c", DASK_TEST, str(tmp_path / "a.nc")], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr[-2000:]


def test_only_a_large_file_is_written_compressed(tmp_path):
    """write_atomic compresses (zlib, read back from the file's own variable filters) the large
    variables of a file holding at least COMPRESS_FILES_FROM bytes of data, and nothing in a
    smaller file, whose values come back equal either way."""
    for n, compressed in ((COMPRESS_FROM, False), (COMPRESS_FILES_FROM // 8 + 1, True)):
        values = np.linspace(0.0, 1.0, n)
        path = write_atomic(xr.Dataset({"u": (("t",), values)}), tmp_path / f"{n}.nc")
        with netCDF4.Dataset(path) as nc:
            assert bool(nc["u"].filters()["zlib"]) is compressed, (n, nc["u"].filters())
        np.testing.assert_array_equal(xr.load_dataset(path).u.values, values)
