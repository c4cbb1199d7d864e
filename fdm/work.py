"""What an FDM run will take, from the scene's sizes alone (nothing is allocated): its grid's node
counts, memory and step count, for the work check before a run and for the command line's
refusals (mpsfdm.cli names the setting that drives them)."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from mpsfdm.shared.lattice import node_counts
from mpsfdm.shared.timeloop import output_bytes
from scene import EDGES, Scene

from .config import FDMConfig, time_step
from .grid import G


def work_bytes(scene: Scene, config: FDMConfig, n: dict, absorbing: list, displacement: bool, dt: float) -> float:
    """Memory a run will allocate [bytes]: the padded fields, the CPML memory variables on their
    strips (two per field, an upper bound), layered coefficients, and the outputs."""
    points = math.prod(n[a] + 2 * G for a in n)
    fields = (5 if scene.dim == 2 else 9) + (scene.dim if displacement else 0)
    strips = sum(config.pml_width * points / (n[a] + 2 * G) for a, _ in absorbing)
    itemsize = np.dtype(config.dtype).itemsize
    body = math.prod(n.values())
    return (itemsize * (fields * points + 2 * fields * strips + 5 * points * bool(scene.layers))
            + output_bytes(scene, dt, body, math.ceil(scene.duration / dt)))


def absorbing_edges(scene: Scene) -> list[tuple[str, int]]:
    return [EDGES[name] for name, b in scene.edges() if b.kind == "absorbing"]


def grid_counts(body_n: dict, absorbing: list, pml_width: int) -> tuple[dict, dict]:
    """(origin, n): the grid is the body plus pml_width cells beyond every absorbing edge;
    origin[a] is the array node (before ghosts) of the body's first node, n[a] the nodes per axis."""
    origin = {a: pml_width * ((a, 0) in absorbing) for a in body_n}
    n = {a: body_n[a] + pml_width * (((a, 0) in absorbing) + ((a, 1) in absorbing)) for a in body_n}
    return origin, n


def keeps_displacement(scene: Scene) -> bool:
    """Whether a run of the scene needs u: receiver traces, or displacement snapshots."""
    snapshots = bool(scene.output.snapshot_times or scene.output.snapshot_steps)
    return bool(scene.receivers.coordinates()) or (snapshots and any(f in ("ux", "uz", "uy") for f in scene.output.fields))


def work_estimate(scene: Scene, config: FDMConfig, displacement: bool | None = None,
                  dt: float | None = None) -> tuple[float, float]:
    """(bytes, steps) a run of the scene would take, from its sizes alone (nothing is allocated);
    displacement None: u is kept where the scene's outputs need it, as fdm.make_run keeps it."""
    if displacement is None:
        displacement = keeps_displacement(scene)
    dt = dt if dt is not None else time_step(scene, replace(config, check_stability=False))
    absorbing = absorbing_edges(scene)
    _, n = grid_counts(node_counts(scene, config.spacing), absorbing, config.pml_width)
    return work_bytes(scene, config, n, absorbing, displacement, dt), math.ceil(scene.duration / dt)
