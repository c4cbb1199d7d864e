"""The one run protocol both solvers' runs satisfy, and the function that runs any such run over
its scene's output schedule and returns the shared-schema Dataset (fdm.solve and mps.solve are
this function on their own run)."""
from __future__ import annotations

import json
from dataclasses import asdict
from typing import Callable, Protocol

import numba as nb
import numpy as np
import xarray as xr

from scene import Scene, to_json

from .schema import build_dataset
from .timeloop import Recorder, Schedule, drive


class Run(Protocol):
    """What `simulate`, the stability study and the bench need of a solver's run.

    solver: "fdm" or "mps"; scene, config: what it was built from; n: the step its state is at;
    dt and stable_dt: its time step and the documented stable limit, computed once;
    energy_lag: steps between `energy_start` and `energy_finish` (the FDM's kinetic energy pairs
    v^{n-1/2} with v^{n+1/2}: 1; the MPS's is immediate: 0)."""

    solver: str
    scene: Scene
    config: object
    n: int
    dt: float
    stable_dt: float
    energy_lag: int

    def advance(self, k: int) -> None:
        """k time steps."""

    def warm_up(self) -> None:
        """Compile or load the kernels and impose the state at t = 0; changes no field value."""

    def node_coords(self) -> dict[str, np.ndarray]:
        """Coordinates [m] of the body's nodes per axis (the Dataset's coordinates)."""

    def snapshot_fields(self) -> list[str]:
        """The scene's output fields this run gives as snapshots."""

    def node_field(self, name: str) -> np.ndarray:
        """A snapshot field on the body's nodes, shaped by node_coords' axes."""

    def receiver_traces(self, points: list[tuple[float, ...]]) -> tuple[list[str], Callable[[], dict]]:
        """(trace names, a function returning each trace's values at the points now)."""

    def energy_start(self) -> object:
        """Begin an energy sample at the current step."""

    def energy_finish(self, started: object) -> tuple[float, float]:
        """(kinetic, strain) energy of a sample begun energy_lag steps ago [J, per unit thickness in 2D]."""

    def guarded(self) -> list[np.ndarray]:
        """The arrays the blow-up guard checks."""

    def guard_limit(self) -> float:
        """The magnitude of the guarded arrays beyond which the run has blown up."""

    def seed_noise(self, rng: np.random.Generator) -> None:
        """Replace the velocities by seeded random ones (the stability probes)."""

    def max_speed(self) -> float:
        """max |v| over the state [m/s]."""

    def attributes(self) -> dict:
        """The solver's own Dataset attributes (spacing, stable_dt, sizes)."""


def simulate(run: Run, show_progress: bool = False) -> xr.Dataset:
    """Run `run` from step 0 over its scene's output schedule: snapshots, receiver traces and energy
    samples at their steps, the blow-up guard every mpsfdm.shared.timeloop.GUARD_EVERY steps, one
    call of `advance` per stretch between outputs; returns the shared-schema Dataset."""
    scene = run.scene
    sched = Schedule.from_scene(scene, run.dt)
    points = scene.receivers.coordinates()
    trace_names, traces = run.receiver_traces(points) if points else ([], None)
    record = Recorder(sched, run.snapshot_fields(), trace_names)
    esteps = set(sched.energy_steps().tolist())
    pending = []  # an energy sample begun at an earlier stop, when energy_lag > 0

    def on_stop(n):
        if pending:
            t, started = pending.pop()
            record.add_energy(t, *run.energy_finish(started))
        record.sample(n, run.dt, run.node_field, traces)
        if n in esteps and (run.energy_lag == 0 or n < sched.n_steps):
            started = run.energy_start()
            if run.energy_lag:
                pending.append((n * run.dt, started))
            else:
                record.add_energy(n * run.dt, *run.energy_finish(started))

    run.warm_up()
    stops = record.stops() | {e + run.energy_lag for e in esteps}
    wall, cpu, per_step = drive(run.solver, run, sched.n_steps, stops, on_stop, run.guarded, run.guard_limit(), show_progress)
    return build_dataset(
        run.solver, to_json(scene), json.dumps(asdict(run.config), sort_keys=True), run.node_coords(),
        *record.outputs(scene),
        {"n_steps": sched.n_steps, "dt": run.dt, "wall_time_s": wall, "cpu_time_s": cpu, "cpu_per_step_blocks_s": np.asarray(per_step),
         "threads": nb.get_num_threads(),
         **run.attributes()})
