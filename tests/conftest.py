import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


def pytest_collection_modifyitems(config: pytest.Config, items: list) -> None:
    """Tests marked `long` first: with pytest-xdist (make test runs -n auto) the longest test then
    starts at once on one worker while the others share the rest, instead of starting last."""
    items.sort(key=lambda item: item.get_closest_marker("long") is None)
