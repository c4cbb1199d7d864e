"""The memory guard (mpsfdm.shared.timeloop.check_work): a run may plan MEMORY_SHARE (80 %) of
the available memory, read from /proc/meminfo's MemAvailable."""
import pytest

from mpsfdm.shared import timeloop
from scene import SceneError

GIB = 2 ** 30


@pytest.fixture
def ten_gib_available(monkeypatch, tmp_path):
    """A fake /proc/meminfo with MemAvailable = 10 GiB, read through the guard's own parser."""
    meminfo = tmp_path / "meminfo"
    meminfo.write_text(f"MemTotal: {24 * GIB // 1024} kB\nMemFree: 1 kB\nMemAvailable: {10 * GIB // 1024} kB\n")
    real_open = open
    monkeypatch.setattr("builtins.open", lambda path, *a, **k: real_open(meminfo if path == "/proc/meminfo" else path, *a, **k))
    assert timeloop.available_memory() == 10 * GIB


def test_a_run_planned_at_70_percent_of_the_available_memory_runs(ten_gib_available):
    """7 GiB of a fake 10 GiB available is inside the 80 % share: no refusal."""
    timeloop.check_work("fdm", 7 * GIB, 1000, force=False)


def test_a_run_planned_at_90_percent_is_refused_with_the_estimate(ten_gib_available):
    """9 GiB of 10 GiB exceeds the share: refused naming the estimate and what is available."""
    with pytest.raises(SceneError) as err:
        timeloop.check_work("fdm", 9 * GIB, 1000, force=False)
    assert "9 GiB" in str(err.value) and "10 GiB available" in str(err.value)
    timeloop.check_work("fdm", 9 * GIB, 1000, force=True)  # force lifts it
