import os

import numba
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
if os.environ.get("PYTEST_XDIST_WORKER"):
    # one core's share of numba threads per xdist worker: with every worker on all cores, the
    # parallel kernels' threads outnumber the cores and wait on one another at each barrier
    numba.set_num_threads(max(1, (os.cpu_count() or 1) // int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))))


def pytest_collection_modifyitems(config: pytest.Config, items: list) -> None:
    """Tests marked `long` first: with pytest-xdist (make test runs -n auto) the longest test then
    starts at once on one worker while the others share the rest, instead of starting last."""
    items.sort(key=lambda item: item.get_closest_marker("long") is None)
