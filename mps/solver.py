"""The MPS solve: scene -> particles, bonds and the scheme's passes (mps.run) -> shared-schema
Dataset, through the one run protocol both solvers share (mpsfdm.shared.simulate)."""
from __future__ import annotations

import xarray as xr

from mpsfdm.shared.simulate import simulate
from scene import Scene

from .config import MPSConfig
from .run import MPSRun


def make_run(scene: Scene, config: MPSConfig | None = None) -> MPSRun:
    """The MPS run of `scene`."""
    return MPSRun(scene, config or MPSConfig())


def solve(scene: Scene, config: MPSConfig | None = None, show_progress: bool = False) -> xr.Dataset:
    """Run the MPS model on `scene` and return the shared-schema xarray.Dataset."""
    return simulate(make_run(scene, config), show_progress)
