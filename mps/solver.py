"""The MPS time loop: scene -> particles and bonds (mps.run) -> kernels -> shared-schema Dataset."""
from __future__ import annotations

import json
from dataclasses import asdict

import numba as nb
import numpy as np
import xarray as xr

from mpsfdm.shared.lattice import lattice_interpolator, node_curl
from mpsfdm.shared.schema import build_dataset
from mpsfdm.shared.timeloop import Recorder, Schedule, drive
from scene import Scene, to_json

from .bonds import interior_n0
from .config import MPSConfig
from .run import MPSRun, stable_dt


def solve(scene: Scene, config: MPSConfig | None = None, show_progress: bool = False) -> xr.Dataset:
    """Run the MPS model on `scene` and return the shared-schema xarray.Dataset."""
    config = config or MPSConfig()
    run = MPSRun(scene, config)
    sched = Schedule.from_scene(scene, run.dt)
    shape = tuple(run.body_n[a] for a in run.axes)
    comp_names = {"ux": "x", "uz": "z", "uy": "y"}
    fields = [f for f in scene.output.fields if f in comp_names and comp_names[f] in run.axes or f == "rotation"]
    points = scene.receivers.coordinates()
    interp = lattice_interpolator(points, run.l0, run.body_n, run.axes) if points else None
    trace_names = [f for f in ("ux", "uz", "uy", "rotation") if f in comp_names and comp_names[f] in run.axes or f == "rotation"]
    if "curl" in scene.output.fields:
        trace_names.append("curl")
    record = Recorder(sched, fields, trace_names if interp is not None else [])
    esteps = set(sched.energy_steps().tolist())
    limit = 1e6 * scene.scale_displacement()

    def field(name):
        if name == "curl":
            return node_curl(field("ux").reshape(shape), field("uz").reshape(shape), run.l0).ravel()
        return run.node_values(run.rotation() if name == "rotation" else run.displacement()[:, run.column(comp_names[name])])

    def traces():
        idx, w = interp
        return {f: np.sum(w * field(f)[idx], axis=1) for f in record.traces}

    def on_stop(n):
        record.sample(n, run.dt, lambda f: field(f).reshape(shape), traces)
        if n in esteps:
            run.pressures()  # of the current state, for the strain energy
            record.add_energy(n * run.dt, *run.energy())

    run.accelerations()  # compile or load the kernels outside the timed loop
    run.update(0.0)
    run.apply_constraints(0.0)
    wall, cpu = drive("mps", run, sched.n_steps, record.stops(), on_stop, lambda: [run.displacement()], limit, show_progress)
    grid_coords = {a: np.arange(run.body_n[a]) * run.l0 for a in run.axes}
    return build_dataset(
        "mps", to_json(scene), json.dumps(asdict(config), sort_keys=True), grid_coords, *record.outputs(scene),
        {"n_steps": sched.n_steps, "dt": run.dt, "wall_time_s": wall, "cpu_time_s": cpu, "threads": nb.get_num_threads(),
         "spacing": run.l0,
         "stable_dt": stable_dt(scene, config), "n_particles": len(run.x0), "n_bonds": run.bonds.n_bonds,
         "n0": float(interior_n0(scene.dim, config.re)), "dtype": config.dtype,
         "bond_bytes_per_particle": run.bonds.nbytes() / len(run.x0)})

