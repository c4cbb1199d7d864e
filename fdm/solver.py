"""The FDM time loop: scene -> staggered grid (fdm.run) -> kernels -> shared-schema Dataset."""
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

from .config import FDMConfig, stable_dt
from .energy import kinetic_energy, strain_energy
from .grid import DISPLACEMENT_NAME, VELOCITY_NAME
from .run import FDMRun


def solve(scene: Scene, config: FDMConfig | None = None, backend: str = "numba", show_progress: bool = False) -> xr.Dataset:
    """Run the FDM on `scene` and return the shared-schema xarray.Dataset."""
    config = config or FDMConfig()
    snapshots = bool(scene.output.snapshot_times or scene.output.snapshot_steps)
    wants_u = (bool(scene.receivers.coordinates())
               or (snapshots and any(f in ("ux", "uz", "uy") for f in scene.output.fields)))
    run = FDMRun(scene, config, backend, displacement=wants_u)
    sched = Schedule.from_scene(scene, run.dt)
    fields = [f for f in scene.output.fields if f in run.F]  # u only when kept, v when asked
    points = scene.receivers.coordinates()
    rec_op = run.receiver_operator(points) if points else None
    curl_op = (lattice_interpolator(points, run.h, run.body_n, run.grid.axes)
               if points and "curl" in scene.output.fields else None)
    trace_names = list(rec_op or {}) + (["curl"] if curl_op is not None else [])
    record = Recorder(sched, fields, trace_names)
    esteps = set(sched.energy_steps().tolist())
    limit = 1e6 * scene.scale_displacement()

    def traces():
        out = {name: np.sum(w * run.F[name].ravel()[idx], axis=1) for name, (idx, w) in rec_op.items()}
        if curl_op is not None:
            idx, w = curl_op
            out["curl"] = np.sum(w * node_curl(run.node_field("ux"), run.node_field("uz"), run.h).ravel()[idx], axis=1)
        return out

    pending = {}  # an energy sample begun at step n: strain energy of sigma^n and v^{n-1/2}

    def on_stop(n):
        if pending:  # kinetic energy 1/2 rho v^{n-1/2} . v^{n+1/2}, one step after it began
            record.add_energy(pending["time"], kinetic_energy(run, pending["v"]), pending["strain"])
            pending.clear()
        record.sample(n, run.dt, run.node_field, traces)
        if n in esteps and n < sched.n_steps:
            v = {VELOCITY_NAME[a]: run.F[VELOCITY_NAME[a]].copy() for a in run.grid.axes}
            if run.cracks is not None:
                v["crack_vt"] = run.cracks.old_velocities()
            pending.update(time=n * run.dt, strain=strain_energy(run), v=v)

    run.warm_up()
    run.n = 0
    if "ux" in run.F:
        guard = [run.F[DISPLACEMENT_NAME[a]] for a in run.grid.axes]
    else:  # no displacement kept: guard the velocities (|v| ~ cp |u| / h at the grid scale)
        guard = [run.F[VELOCITY_NAME[a]] for a in run.grid.axes]
        limit *= scene.material.cp(scene.dim) / run.h
    # one stepper call per stretch between outputs (samples, energy and the step after it, the guard)
    stops = record.stops() | {e + 1 for e in esteps}
    wall, cpu = drive("fdm", run, sched.n_steps, stops, on_stop, lambda: guard, limit, show_progress)
    grid_coords = {a: np.arange(run.body_n[a]) * run.h for a in run.grid.axes}
    return build_dataset(
        "fdm", to_json(scene), json.dumps(asdict(config), sort_keys=True), grid_coords, *record.outputs(scene),
        {"n_steps": sched.n_steps, "dt": run.dt, "wall_time_s": wall, "cpu_time_s": cpu, "threads": nb.get_num_threads(),
         "spacing": run.h, "order": config.order,
         "stable_dt": stable_dt(scene, config), "backend": backend, "dtype": config.dtype,
         "grid_points": int(np.prod([run.grid.n[a] for a in run.grid.axes])),
         "pml_bytes": run.pml.nbytes() if run.pml is not None else 0})
