"""What both solvers share around their kernels: the output schedule and the blow-up guard."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np

from scene import Scene, SceneError

from .lattice import receiver_block


class Stepper(Protocol):
    """What `drive` needs of a solver's run: the step count and a k-step advance."""

    n: int

    def advance(self, k: int) -> None: ...

MAX_STEPS = 100_000_000  # time steps of one run before it is refused (config.force lifts it)
MEMORY_SHARE = 0.8       # share of the available memory one run may plan to use


def available_memory() -> int:
    """MemAvailable of /proc/meminfo [bytes] (the physical memory where that is unreadable)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    import os
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def check_work(solver: str, need_bytes: float, n_steps: float, force: bool) -> None:
    """Refuse, before anything is allocated, a run whose planned memory exceeds MEMORY_SHARE of the
    available memory or whose step count exceeds MAX_STEPS, naming the estimate and the fix."""
    if force:
        return
    have = available_memory()
    fix = "use a coarser spacing, a smaller body or a shorter duration, or force = true (--force) if you know it fits"
    if need_bytes > MEMORY_SHARE * have:
        raise SceneError("work", f"the {solver} run needs about {need_bytes / 2**30:.3g} GiB, the machine has "
                         f"{have / 2**30:.3g} GiB available", fix)
    if n_steps > MAX_STEPS:
        raise SceneError("work", f"the {solver} run takes {n_steps:.3g} time steps, more than {MAX_STEPS:.0e}", fix)


def output_bytes(scene: Scene, dt: float, body_points: int, n_steps: float) -> float:
    """Snapshots and receiver traces kept in memory [bytes], twice (lists, then the Dataset)."""
    n_rec = len(scene.receivers.points) + sum(ln.n for ln in scene.receivers.lines)
    every = max(1, round(scene.receivers.interval / dt)) if scene.receivers.interval > 0 else 1
    n_snap = len(scene.output.snapshot_times) + len(scene.output.snapshot_steps)
    comps = len(scene.output.fields) + 1
    return 2 * 8.0 * comps * (n_snap * body_points + n_rec * (n_steps / every + 1))


class SolverDiverged(RuntimeError):
    """The run blew up; says at which step and time."""

    def __init__(self, solver: str, step: int, time: float, what: str):
        self.step, self.time = step, time
        super().__init__(f"{solver}: the run blew up at step {step} (t = {time:.6g} s): {what}; "
                         f"lower the time step (config.courant) or check the scene")


@dataclass
class Schedule:
    """Steps at which snapshots, receiver samples and energy samples are taken. A snapshot time
    between two steps n and n + 1 is their linear interpolation (1 - s) F_n + s F_(n+1), s the
    time's fraction of the step: second order in dt, as the schemes are (the nearest step would
    be off by up to dt / 2, a first-order error in every snapshot of a run whose dt does not
    divide the snapshot times)."""

    n_steps: int
    snapshots: list[tuple[int, float, float]]  # (step n, fraction s in [0, 1), time) in time order
    receiver_every: int
    energy_every: int | None

    @classmethod
    def from_scene(cls, scene: Scene, dt: float) -> "Schedule":
        n_steps = int(math.ceil(scene.duration / dt - 1e-6))
        late = [s for s in scene.output.snapshot_steps if s > n_steps]
        if late:
            raise SceneError("output.snapshot_steps", f"steps {late} lie beyond the run's last step {n_steps}",
                             "drop them or extend duration")
        snaps = {(int(s), 0.0, s * dt) for s in scene.output.snapshot_steps}
        for t in scene.output.snapshot_times:
            q = t / dt
            on_step = abs(q - round(q)) < 1e-6  # on a step to the times' rounding: that step, at its own time
            n = int(round(q)) if on_step else int(math.floor(q))
            snaps.add((n, 0.0, n * dt) if on_step else (n, q - n, t))
        snaps = sorted((s for s in snaps if 0 <= s[0] and s[0] + (s[1] > 0) <= n_steps), key=lambda s: (s[2], s[0]))
        rec = max(1, int(round(scene.receivers.interval / dt))) if scene.receivers.interval > 0 else 1
        energy = None
        if scene.output.energy:
            energy = max(1, int(round(scene.output.energy_interval / dt))) if scene.output.energy_interval > 0 else 1
        return cls(n_steps, snaps, rec, energy)

    def snapshot_steps(self) -> set[int]:
        """The steps a snapshot reads: its own, and the next one for a time between them."""
        return {n for n, _, _ in self.snapshots} | {n + 1 for n, s, _ in self.snapshots if s > 0}

    def receiver_steps(self) -> np.ndarray:
        return np.arange(0, self.n_steps + 1, self.receiver_every)

    def energy_steps(self) -> np.ndarray:
        return np.arange(0, self.n_steps + 1, self.energy_every) if self.energy_every else np.array([], int)


class Recorder:
    """What a run keeps at its stops, by its Schedule: field snapshots, receiver traces and energy
    samples, handed to schema.build_dataset by `outputs`. Both solvers record through one."""

    def __init__(self, sched: Schedule, fields: list[str], trace_names: list[str]):
        self.sched = sched
        self.snap_times: list[float] = []
        self.snaps: dict[str, list] = {f: [] for f in fields}
        self.trace_times: list[float] = []
        self.traces: dict[str, list] = {f: [] for f in trace_names}
        self.energy: dict[str, list] = {"time": [], "kinetic_energy": [], "strain_energy": []}
        # per step, the snapshots it completes and those it begins (held to the next step); both lists
        # are filled in the snapshots' time order, so a step completes them in that order
        self._completes: dict[int, list[int]] = {}
        self._begins: dict[int, list[int]] = {}
        for k, (n, s, _) in enumerate(sched.snapshots):
            (self._begins if s > 0 else self._completes).setdefault(n, []).append(k)
            if s > 0:
                self._completes.setdefault(n + 1, []).append(k)
        self._held: dict[int, dict[str, np.ndarray]] = {}

    def stops(self) -> set[int]:
        """The steps the time loop must stop at for this record."""
        out = self.sched.snapshot_steps() | set(self.sched.energy_steps().tolist())
        if self.traces:
            out |= set(self.sched.receiver_steps().tolist())
        return out

    def sample(self, n: int, dt: float, field: Callable[[str], np.ndarray],
               traces: Callable[[], dict[str, np.ndarray]]) -> None:
        """At step n: the snapshots due (`Schedule`: a time between steps blends the field held from
        the step before it with field(name) now), the receiver values traces() when a sample is due."""
        for k in self._completes.get(n, ()):
            _, s, t = self.sched.snapshots[k]
            held = self._held.pop(k, None)
            self.snap_times.append(t)
            for f in self.snaps:
                self.snaps[f].append(field(f) if held is None else (1.0 - s) * held[f] + s * field(f))
        for k in self._begins.get(n, ()):
            self._held[k] = {f: np.array(field(f), copy=True) for f in self.snaps}
        if self.traces and n % self.sched.receiver_every == 0:
            self.trace_times.append(n * dt)
            for f, v in traces().items():
                self.traces[f].append(v)

    def add_energy(self, t: float, kinetic: float, strain: float) -> None:
        self.energy["time"].append(t)
        self.energy["kinetic_energy"].append(kinetic)
        self.energy["strain_energy"].append(strain)

    def outputs(self, scene: Scene) -> tuple[np.ndarray, dict, dict | None, dict | None]:
        """(snapshot times, snapshots, receivers, energy) as schema.build_dataset takes them."""
        return (np.array(self.snap_times), {f: np.array(v) for f, v in self.snaps.items() if v},
                receiver_block(scene, self.trace_times, self.traces), self.energy if self.energy["time"] else None)


def check_finite(solver: str, arrays: list[np.ndarray], step: int, dt: float, limit: float) -> None:
    """Raise SolverDiverged if any array holds a non-finite value or one above `limit`."""
    for a in arrays:
        m = float(np.max(np.abs(a)))
        if not math.isfinite(m) or m > limit:
            raise SolverDiverged(solver, step, step * dt, f"|u| reached {m:.3g} m (limit {limit:.3g} m)")


GUARD_EVERY = 50  # steps between blow-up checks (and always at the last step)


COST_BLOCKS = 5  # the loop's steps in this many equal blocks, each timed: the cost measure's repeats


def drive(solver: str, run: Stepper, n_steps: int, stops: set[int], on_stop: Callable[[int], None],
          guarded: Callable[[], list], limit: float, show_progress: bool) -> tuple[float, float, list[float]]:
    """The time loop both solvers use: advance `run` (attributes n and dt, method advance(k)) from
    its step 0 to n_steps in stretches that end at every step in `stops` and every GUARD_EVERY
    steps; call on_stop(n) at step 0 and at the end of each stretch (samples, energy); check the
    arrays of guarded() with `check_finite` every GUARD_EVERY steps and at the end. Returns the
    loop's (wall time, thread CPU time) [s], on_stop(0) included, and the thread CPU per step of
    each of COST_BLOCKS equal blocks of steps (fewer for a shorter loop): the same work timed
    again in each, so that their median prices the loop however the machine varied meanwhile."""
    blocks = sorted({round(b * n_steps / COST_BLOCKS) for b in range(1, COST_BLOCKS + 1)} - {0})
    ends = set(range(GUARD_EVERY, n_steps, GUARD_EVERY)) | {int(s) for s in stops} | {n_steps} | set(blocks)
    ends = np.array(sorted(e for e in ends if 0 < e <= n_steps))
    bar = progress(n_steps, show_progress, solver)
    t0, cpu0 = time.perf_counter(), time.thread_time()
    marks = [(0, cpu0)]  # (step, thread CPU) at each block's end
    on_stop(0)
    while run.n < n_steps:
        n = run.n
        run.advance(int(ends[np.searchsorted(ends, n, side="right")]) - n)
        on_stop(run.n)
        if run.n % GUARD_EVERY == 0 or run.n == n_steps:
            check_finite(solver, guarded(), run.n, run.dt, limit)
        if run.n == blocks[len(marks) - 1]:
            marks.append((run.n, time.thread_time()))
        if bar is not None:
            bar.update(run.n - n)
    wall, cpu = time.perf_counter() - t0, time.thread_time() - cpu0
    if bar is not None:
        bar.close()
    return wall, cpu, [(c1 - c0) / (n1 - n0) for (n0, c0), (n1, c1) in zip(marks, marks[1:])] or [0.0]


def progress(total: int, enabled: bool, desc: str) -> object | None:
    """A tqdm bar that only shows on runs longer than about 2 s."""
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=total, desc=desc, unit="step", delay=2.0, leave=False)
