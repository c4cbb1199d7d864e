"""The time left of a sweep (studies.sweep): the runs' work and kinds, the order that prices every
kind early, the price of a kind fitted to its finished runs, and the seconds numba spent compiling
in a run, which no later run pays again."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from numba.core import event as numba_event

from mpsfdm.shared.lattice import node_counts
from mpsfdm.shared.timeloop import output_bytes
from scene import load_scene, make_config
from scene.symmetry import mirror_model

from .common import SOLVERS


@dataclass(frozen=True)
class Job:
    solver: str
    scene: str
    config: dict = field(default_factory=dict)
    overrides: dict = field(default_factory=dict)
    half: bool = False  # the scene's mirror model (its upper half; in 3D its quarter) where it has one (common.run_cached)

    def __hash__(self):
        return hash(repr(self))


class CompileTimer(numba_event.Listener):
    """The seconds numba spends compiling while installed (`with numba_event.install_listener(
    "numba:compile", timer)`): the outermost compile events only, since a kernel's compile holds
    those of the functions it calls. Cache loads are not compiles and are not counted."""

    def __init__(self) -> None:
        self.depth, self.seconds, self._start = 0, 0.0, 0.0

    def on_start(self, event: numba_event.Event) -> None:
        if self.depth == 0:
            self._start = time.perf_counter()
        self.depth += 1

    def on_end(self, event: numba_event.Event) -> None:
        self.depth -= 1
        if self.depth == 0:
            self.seconds += time.perf_counter() - self._start


def job_work(job: Job) -> float:
    """A job's size for the time-left estimate: its state's memory (the solver's work_estimate less
    the snapshots and traces it keeps, which cost memory but next to no time) times its step count;
    1 when the job cannot be sized. With the outputs counted, the paper plate's runs (snapshots
    of the whole body) seemed 3x cheaper per unit of work than Lamb's block of the same kind."""
    try:
        module = SOLVERS[job.solver]
        scene, cfg = load_scene(job.scene, job.overrides or {}), make_config(job.scene, module.Config, job.config)
        model = mirror_model(scene, cfg.spacing)[0] if job.half else scene
        need, steps = module.work_estimate(model, cfg)
        outputs = output_bytes(model, model.duration / steps, math.prod(node_counts(model, cfg.spacing).values()), steps)
        return max((need - outputs) * steps, 1.0)
    except Exception:  # a job that cannot be sized still runs (and reports its own error)
        return 1.0


def job_kind(job: Job) -> tuple:
    """Runs whose cost per unit of work (job_work) is alike: one solver and scheme or order, the
    dimension, and whether the body has cracks (the MPS's cracked runs take its bond-list passes,
    2-3x the lattice passes' cost per particle-step: priced as one kind, the full prefetch's first
    cracked paper-scheme run raised its estimate from 2802 to 4287 s left; a 3D run costs 7-12x a
    2D one per unit of work, FDM o4 and lsmps alike, in the clean build of c8cc18a)."""
    try:
        scene = load_scene(job.scene, job.overrides or {})
        cracked, dim = ("cracked" if scene.cracks else ""), f"{scene.dim}D"
    except Exception:  # a job that cannot be loaded still runs (and reports its own error)
        cracked, dim = "", ""
    return (job.solver, job.config.get("scheme", "paper") if job.solver == "mps" else job.config.get("order", 2),
            job.config.get("layout", ""), job.config.get("dtype", ""), cracked, dim)


def schedule(todo: list[Job], work: dict[Job, float], kind: dict[Job, tuple] | None = None) -> list[Job]:
    """The order to run: the largest run of each kind (job_kind, or the kinds given, as Progress
    holds them) first, so that every kind is priced early (Progress), then the rest largest first,
    so that the last runs are short."""
    kind = kind if kind is not None else {j: job_kind(j) for j in todo}
    ordered = sorted(todo, key=lambda j: -work[j])
    firsts = list({kind[j]: j for j in reversed(ordered)}.values())[::-1]
    firsts.sort(key=lambda j: -work[j])
    first = set(firsts)
    return firsts + [j for j in ordered if j not in first]


SPAN = 3.0  # the spread of work over which a fixed part per run is fitted (affine_price)


def affine_price(done: list[tuple[float, float]]) -> tuple[float, float]:
    """(a, b) >= 0 of seconds = a + b work over finished runs (seconds, work), least squares of the
    relative misfit (a small run weighs as much as a large one); a rate alone (a = 0) while the
    runs' work spans less than a factor SPAN, or where the fit's slope is negative (noise: a fixed
    part fitted to two large runs, or a flat price from a smaller run that took longer, priced every
    small run left like a large one: build C's prefetch said 871 s left with 297 s to go)."""
    seconds, work = (np.array(v, float) for v in zip(*done))
    rate = seconds.sum() / max(work.sum(), 1e-300)
    if len(done) < 2 or work.max() < SPAN * work.min():
        return 0.0, rate
    rows = np.stack([np.ones_like(work), work], 1) / seconds[:, None]
    a, b = np.linalg.lstsq(rows, np.ones_like(work), rcond=None)[0]
    if a < 0 or b < 0:  # one term alone: the rate
        return 0.0, rate
    return float(a), float(b)


class Progress:
    """One line per finished run: runs done of total, and the time left once it can be measured.

    The time left is the work still to do (job_work) priced by the finished runs of the same kind
    (job_kind), over the workers: a particle run costs many times an FDM run of the same size, so
    sizes alone cannot price it. A kind's price is seconds = a + b work, fitted to its finished
    runs in relative terms (`affine_price`): a run's set-up, kernel loading and file write cost
    seconds whatever its size, so a rate per unit work taken from the large runs, which the sweep
    runs first, priced the small last runs at a third of their time. A run is priced without the
    seconds numba spent compiling in it: on a cold cache the first run of each kind compiles its
    kernels, which no later run does again (priced with them, a clean build's prefetch overshot
    by up to 82 %). Until every kind still to run has had a run finish, the line says which kinds
    it waits for instead of a guess."""

    def __init__(self, todo: list[Job], workers: int = 1, work: dict | None = None):
        self.work = work if work is not None else {j: job_work(j) for j in todo}
        self.kind = {j: job_kind(j) for j in todo}
        self.left = set(todo)
        self.workers = max(1, workers)
        self.spent: dict[tuple, list[tuple[float, float]]] = {}   # kind -> (seconds, work) of its finished runs
        self.seconds: dict[Job, float] = {}                        # each finished run's priced seconds
        self.n, self.start = 0, time.monotonic()

    def estimate(self) -> float | None:
        """Seconds left, or None while a kind still to run has no finished run to price it. A run
        left is priced by the finished runs of its kind on the same scene where there are any (their
        own fit, or with one run its kind's fixed part and the rest per unit of work), else by its
        kind's fit: a scene can cost per unit of work what its size does not say (the receivers
        sampled every step that keep the FDM from blocking its steps cost the Lamb scenes 3-25x the
        plate's per unit of work)."""
        if any(self.kind[j] not in self.spent for j in self.left):
            return None
        price = {kind: affine_price(done) for kind, done in self.spent.items()}  # one fit per kind, not per run left
        own: dict[tuple, list[tuple[float, float]]] = {}
        for j, seconds in self.seconds.items():
            own.setdefault((self.kind[j], j.scene), []).append((seconds, self.work[j]))
        for (kind, scene), done in own.items():
            if len(done) == 1:
                a = min(price[kind][0], done[0][0])
                own[kind, scene] = (a, (done[0][0] - a) / done[0][1])
            else:
                own[kind, scene] = affine_price(done)
        cost = sum(a + b * self.work[j] for j in self.left for a, b in [own.get((self.kind[j], j.scene), price[self.kind[j]])])
        return cost / min(self.workers, max(1, len(self.left)))

    def finished(self, job: Job, seconds: float, compiling: float = 0.0) -> None:
        """`job` finished after `seconds` of its own (its worker's) time, `compiling` of them in
        numba's compiler."""
        self.n += 1
        self.left.discard(job)
        self.seconds[job] = max(seconds - compiling, 1e-3)
        self.spent.setdefault(self.kind[job], []).append((self.seconds[job], self.work[job]))
        elapsed = time.monotonic() - self.start
        left = self.estimate()
        if not self.left:
            tail = "the last"
        elif left is None:
            waiting = sorted({" ".join(str(k) for k in self.kind[j] if k != "") for j in self.left
                              if self.kind[j] not in self.spent})
            tail = "time left known once a run of each kind has finished (waiting for " + ", ".join(waiting) + ")"
        else:
            tail = f"about {left:.0f} s left"
        print(f"  run {self.n}/{len(self.work)} done ({elapsed:.0f} s, {tail}): {job.solver} {job.scene} {job.config}",
              flush=True)
