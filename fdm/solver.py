"""The FDM solve: scene -> staggered grid and its time loop (fdm.run) -> shared-schema Dataset,
through the one run protocol both solvers share (mpsfdm.shared.simulate)."""
from __future__ import annotations

import xarray as xr

from mpsfdm.shared.simulate import simulate
from scene import Scene

from .config import FDMConfig
from .run import FDMRun
from .work import keeps_displacement


def make_run(scene: Scene, config: FDMConfig | None = None, backend: str = "numba") -> FDMRun:
    """The FDM run of `scene`, keeping u only where the scene's outputs need it."""
    return FDMRun(scene, config or FDMConfig(), backend, displacement=keeps_displacement(scene))


def solve(scene: Scene, config: FDMConfig | None = None, backend: str = "numba", show_progress: bool = False) -> xr.Dataset:
    """Run the FDM on `scene` and return the shared-schema xarray.Dataset."""
    return simulate(make_run(scene, config, backend), show_progress)
