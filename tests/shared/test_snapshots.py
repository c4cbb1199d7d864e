"""Snapshots at times off the time steps (mpsfdm.shared.timeloop.Schedule), against the exact
plane-wave solution."""
from dataclasses import replace

import numpy as np
import pytest

from fdm import FDMConfig
from fdm import solve as fdm_solve
from mps import MPSConfig
from mps import solve as mps_solve
from scene import load_scene

H = 0.005
SOLVERS = {"FDM o2": (fdm_solve, lambda dt: FDMConfig(spacing=H, order=2, dt=dt)),
           "FDM o4": (fdm_solve, lambda dt: FDMConfig(spacing=H, order=4, dt=dt)),
           "MPS lsmps": (mps_solve, lambda dt: MPSConfig(spacing=H, scheme="lsmps", dt=dt))}


@pytest.mark.parametrize("method", list(SOLVERS))
def test_a_snapshot_between_steps_is_as_accurate_as_one_on_a_step(method):
    """The plane P pulse u = f(x - cp t) between mirror walls, snapshots at a step and at 1/4, 1/2
    and 3/4 of the way to the next: each is recorded at the time asked for, and its max error
    against the exact profile at that time is within 1.3x the on-step snapshot's (measured
    0.98-1.14x: the linear interpolation between the two steps adds an O(dt^2) error well below the
    schemes'). The nearest step instead, or the two steps' weights swapped, gives 6-34x (seen)."""
    solve, config = SOLVERS[method]
    base = load_scene("plane_wave")
    dt = 0.4995 * H / base.fastest_cp()
    k = int(0.6 * base.duration / dt)
    times = tuple(dt * (k + f) for f in (0.0, 0.25, 0.5, 0.75))
    scene = replace(base, output=replace(base.output, snapshot_times=times))
    ds = solve(scene, config(dt))
    assert np.allclose(ds.time.values, times, rtol=1e-12, atol=0), (ds.time.values, times)
    pw = scene.plane_waves[0]
    errors = [float(np.abs(ds.ux.isel(time=i).values - pw.profile(ds.x.values, t, scene.material, scene.dim)[0]).max())
              / pw.amplitude for i, t in enumerate(times)]
    assert max(errors[1:]) <= 1.3 * errors[0], errors
