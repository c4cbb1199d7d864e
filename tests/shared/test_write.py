"""mpsfdm.shared.schema.write_atomic's write of a plain-array Dataset in a process without dask's
distributed scheduler: the file is whole, distributed is not imported for it (xarray asks dask
for an active client, 0.15-0.35 s of a small run), and no placeholder is left in sys.modules."""
import subprocess
import sys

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
