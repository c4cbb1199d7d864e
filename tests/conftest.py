import os
import subprocess
import sys

import numba
import pytest

from mpsfdm import warm

os.environ.setdefault("MPLBACKEND", "Agg")
if os.environ.get("PYTEST_XDIST_WORKER"):
    # one core's share of numba threads per xdist worker: with every worker on all cores, the
    # parallel kernels' threads outnumber the cores and wait on one another at each barrier
    numba.set_num_threads(max(1, (os.cpu_count() or 1) // int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))))


def pytest_sessionstart(session: pytest.Session) -> None:
    """Under pytest-xdist (make test), the controller compiles the common kernels before the
    workers start, one share per core side by side (mpsfdm.warm), when the keyed numba cache
    lacks them: each signature is compiled once, not once per worker and study process."""
    if hasattr(session.config, "workerinput") or not getattr(session.config.option, "numprocesses", None):
        return
    parts = max(1, min(len(warm.RUNS), os.cpu_count() or 1))
    cold = [k for k in range(1, parts + 1) if not warm.stamp(k, parts).exists()]
    procs = [subprocess.Popen([sys.executable, "-m", "mpsfdm.warm", f"{k}/{parts}"]) for k in cold]
    for p in procs:
        p.wait()

def pytest_collection_modifyitems(config: pytest.Config, items: list) -> None:
    """Tests marked `long` first: with pytest-xdist (make test runs -n auto) the longest test then
    starts at once on one worker while the others share the rest, instead of starting last."""
    items.sort(key=lambda item: item.get_closest_marker("long") is None)
