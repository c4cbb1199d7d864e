"""The FDM solve: scene -> staggered grid and its time loop (fdm.run) -> shared-schema Dataset,
through the one run protocol both solvers share (mpsfdm.shared.simulate)."""
from __future__ import annotations

import xarray as xr

from mpsfdm.shared.simulate import simulate
from scene import Scene

from .config import FDMConfig
from .run import FDMRun


def keeps_displacement(scene: Scene) -> bool:
    """Whether a run of the scene needs u: receiver traces, or displacement snapshots."""
    snapshots = bool(scene.output.snapshot_times or scene.output.snapshot_steps)
    return bool(scene.receivers.coordinates()) or (snapshots and any(f in ("ux", "uz", "uy") for f in scene.output.fields))


def make_run(scene: Scene, config: FDMConfig | None = None, backend: str = "numba") -> FDMRun:
    """The FDM run of `scene`, keeping u only where the scene's outputs need it."""
    return FDMRun(scene, config or FDMConfig(), backend, displacement=keeps_displacement(scene))


def solve(scene: Scene, config: FDMConfig | None = None, backend: str = "numba", show_progress: bool = False) -> xr.Dataset:
    """Run the FDM on `scene` and return the shared-schema xarray.Dataset."""
    return simulate(make_run(scene, config, backend), show_progress)
