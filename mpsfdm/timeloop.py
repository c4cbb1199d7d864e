"""What both solvers share around their kernels: the output schedule and the blow-up guard."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


class SolverDiverged(RuntimeError):
    """The run blew up; says at which step and time."""

    def __init__(self, solver: str, step: int, time: float, what: str):
        self.step, self.time = step, time
        super().__init__(f"{solver}: the run blew up at step {step} (t = {time:.6g} s): {what}; "
                         f"lower the time step (config.courant) or check the scene")


@dataclass
class Schedule:
    """Steps at which snapshots, receiver samples and energy samples are taken."""

    n_steps: int
    snapshot_steps: list[int]
    receiver_every: int
    energy_every: int | None

    @classmethod
    def from_scene(cls, scene, dt: float) -> "Schedule":
        n_steps = int(math.ceil(scene.duration / dt - 1e-6))
        snaps = {int(round(t / dt)) for t in scene.output.snapshot_times} | set(scene.output.snapshot_steps)
        snaps = sorted(s for s in snaps if 0 <= s <= n_steps)
        rec = max(1, int(round(scene.receivers.interval / dt))) if scene.receivers.interval > 0 else 1
        energy = None
        if scene.output.energy:
            energy = max(1, int(round(scene.output.energy_interval / dt))) if scene.output.energy_interval > 0 else 1
        return cls(n_steps, snaps, rec, energy)

    def receiver_steps(self) -> np.ndarray:
        return np.arange(0, self.n_steps + 1, self.receiver_every)

    def energy_steps(self) -> np.ndarray:
        return np.arange(0, self.n_steps + 1, self.energy_every) if self.energy_every else np.array([], int)


def check_finite(solver: str, arrays, step: int, dt: float, limit: float):
    """Raise SolverDiverged if any array holds a non-finite value or one above `limit`."""
    for a in arrays:
        m = float(np.max(np.abs(a)))
        if not math.isfinite(m) or m > limit:
            raise SolverDiverged(solver, step, step * dt, f"|u| reached {m:.3g} m (limit {limit:.3g} m)")


def progress(total: int, enabled: bool, desc: str):
    """A tqdm bar that only shows on runs longer than about 2 s."""
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=total, desc=desc, unit="step", delay=2.0, leave=False)
