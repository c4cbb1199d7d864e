import os

# each xdist worker gets its share of the cores, for numba's kernels and for OpenBLAS alike: with
# every worker's threads on all cores they outnumber the cores, and threads that spin at a barrier
# (libgomp's, OpenBLAS's) wait out another process's time slice at each parallel call; a 2 s test
# took 60-230 s beside a busy worker. OpenBLAS reads its count when numpy loads, hence before imports.
CORE_SHARE = max(1, (os.cpu_count() or 1) // int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")))
if os.environ.get("PYTEST_XDIST_WORKER"):
    os.environ.setdefault("OPENBLAS_NUM_THREADS", str(CORE_SHARE))

import numba  # noqa: E402
import pytest  # noqa: E402

os.environ.setdefault("MPLBACKEND", "Agg")
if os.environ.get("PYTEST_XDIST_WORKER"):
    numba.set_num_threads(CORE_SHARE)


def pytest_collection_modifyitems(config: pytest.Config, items: list) -> None:
    """Tests marked `long` first: with pytest-xdist (make test runs -n auto) the longest test then
    starts at once on one worker while the others share the rest, instead of starting last."""
    items.sort(key=lambda item: item.get_closest_marker("long") is None)


@pytest.fixture(autouse=True)
def _numba_threads_kept():
    """Every test leaves numba's thread count where it found it (mpsfdm.shared.jit.numba_threads):
    a count left above the worker's share slowed every later test on that worker 5-180x."""
    before = numba.get_num_threads()
    yield
    after = numba.get_num_threads()
    if after != before:
        numba.set_num_threads(before)
        pytest.fail(f"the test left numba on {after} threads (it found {before})")
