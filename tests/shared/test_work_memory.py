"""The work guard's memory estimate (fdm.work_estimate, mps.work_estimate: what a run is refused
by) against the memory the run takes: the rise of peak resident memory over the process before
the run, each size in a fresh process (mpsfdm.scaling.measure_in_child). Within 20 % at two
sizes per case, so that an oversized run is refused neither too early nor too late. The MPS
schemes' bytes per particle are measured constants (mps.schemes.Scheme.bytes_per_particle):
this is a regression pin on them, not theory."""
import pytest

from mpsfdm.scaling import measure_in_child

CASES = {
    "fdm 2D": ("fdm", 2, {"order": 2}, (2000, 3000)),
    "fdm 3D": ("fdm", 3, {"order": 2}, (120, 180)),
    "mps 2D paper": ("mps", 2, {"scheme": "paper"}, (400, 700)),
    "mps 2D lsmps": ("mps", 2, {"scheme": "lsmps"}, (600, 1400)),
    "mps 3D lsmps": ("mps", 3, {"scheme": "lsmps"}, (50, 90)),  # 3D: the frame rows counted apart
}


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_the_work_estimate_is_the_memory_a_run_takes(case):
    solver, dim, config, ns = CASES[case]
    for n in ns:
        r = measure_in_child(solver, dim, n, config, 1)
        ratio = r["estimate_bytes"] / r["run_rss_bytes"]
        assert 0.8 <= ratio <= 1.2, (case, n, ratio, r["estimate_bytes"] / 2**20, r["run_rss_bytes"] / 2**20)
