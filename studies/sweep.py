"""Sweeps of solver runs on dask.distributed.

By default a LocalCluster with one single-threaded worker per core (each task sets numba's threads
to one, so that two runs never share a core and each run's wall time is its own); an existing
cluster with `--scheduler ADDRESS` or the MPSFDM_SCHEDULER environment variable; in-process with
scheduler "serial". Each run writes its file as soon as it finishes (`common.run_cached`, named by
a hash of its parameters), so a rerun skips finished runs and a killed sweep loses nothing that
completed. A failing run is reported with its parameters and does not stop the others.
"""
from __future__ import annotations

import contextlib
import importlib.util
import json
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

import numpy as np
from numba.core import event as numba_event

from mpsfdm.shared.jit import numba_threads
from scene import load_scene, make_config
from scene.symmetry import mirror_model

from .common import SOLVERS, STUDY_VARIABLE, cached_path, cached_run_ok, run_cached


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


def _run(outdir: str, job: Job) -> tuple[str | None, str | None, float, float]:
    """(file, None, seconds, compiling) or (None, the error, seconds, compiling): seconds of this
    run's own time, and the part of them numba spent compiling (the first run of a kernel family
    on a cold cache; no later run pays it again)."""
    start, timer = time.monotonic(), CompileTimer()
    with numba_event.install_listener("numba:compile", timer):
        try:
            path, err = str(run_cached(Path(outdir), job.solver, job.scene, job.config, job.overrides, job.half)), None
        except Exception as exc:  # reported with the job's parameters; the sweep goes on
            path, err = None, f"{type(exc).__name__}: {exc}"
    return path, err, time.monotonic() - start, timer.seconds


def _one_thread(fn: Callable, *args: object) -> object:
    """fn(*args) with numba on one thread: a worker's task shares no core with the other workers."""
    with numba_threads(1):
        return fn(*args)


def scheduler_address(explicit: str | None = None) -> str | None:
    return explicit or os.environ.get("MPSFDM_SCHEDULER") or None


@contextlib.contextmanager
def cluster_client(scheduler: str | None, n_tasks: int) -> Iterator:
    """A dask Client (an existing cluster at the scheduler address, else a LocalCluster of
    single-threaded workers, one per core), or None to run in-process: scheduler "serial", or at
    most one task."""
    address = scheduler_address(scheduler)
    if address == "serial" or n_tasks <= 1:
        yield None
        return
    from dask.distributed import Client, LocalCluster
    if address:
        client, cluster = Client(address), None
    else:
        # no dashboard unless asked for (MPSFDM_DASHBOARD=:8787; it needs bokeh). The scheduler's
        # HTTP server binds a free port then (:0): at 8787, a second sweep beside the first would
        # warn that the port is taken
        dashboard = os.environ.get("MPSFDM_DASHBOARD") or None
        if dashboard and not importlib.util.find_spec("bokeh"):
            dashboard = None
        # memory_limit=0: a sweep's memory is checked against the whole machine before it starts
        # (mpsfdm.ladder, the solvers' work estimates), and dask's default share per worker
        # (memory / workers) would kill and restart a large run the machine holds. No
        # NUMBA_NUM_THREADS here: a worker the nanny restarts does not get it back, and numba
        # then refuses every kernel; every task sets its one thread itself (_one_thread)
        cluster = LocalCluster(n_workers=os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=dashboard or ":0", memory_limit=0,
                               env={"OMP_NUM_THREADS": "1"})
        client = Client(cluster)
    link = getattr(client, "dashboard_link", None) if (address or dashboard) else None
    print(f"  {n_tasks} runs on {len(client.scheduler_info()['workers'])} dask workers"
          + (f", dashboard {link}" if link else ""), flush=True)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def map_calls(fn: Callable, calls: list[tuple], scheduler: str | None = None) -> list:
    """[fn(*args) for args in calls], on the sweep's cluster (see cluster_client); fn must be a
    module-level function so that workers can import it."""
    start, n = time.monotonic(), len(calls)

    def report(k: int) -> None:
        elapsed = time.monotonic() - start
        print(f"  {fn.__name__} {k}/{n} done ({elapsed:.0f} s, about {elapsed * (n - k) / k:.0f} s left)", flush=True)

    with cluster_client(scheduler, n) as client:
        if client is None:
            out = []
            for k, args in enumerate(calls, 1):
                out.append(fn(*args))
                report(k)
            return out
        from dask.distributed import as_completed
        futures = [client.submit(_one_thread, fn, *args, pure=False) for args in calls]
        for k, _ in enumerate(as_completed(futures), 1):
            report(k)
        return client.gather(futures)


def job_work(job: Job) -> float:
    """A job's size for the time-left estimate: its memory estimate times its step count
    (the solver's work_estimate; 1 when the job cannot be sized)."""
    try:
        module = SOLVERS[job.solver]
        scene, cfg = load_scene(job.scene, job.overrides or {}), make_config(job.scene, module.Config, job.config)
        need, steps = module.work_estimate(mirror_model(scene, cfg.spacing)[0] if job.half else scene, cfg)
        return max(need * steps, 1.0)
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


def affine_price(done: list[tuple[float, float]]) -> tuple[float, float]:
    """(a, b) >= 0 of seconds = a + b work over finished runs (seconds, work), least squares of the
    relative misfit (a small run weighs as much as a large one); a rate alone (a = 0) while the
    runs do not span two sizes."""
    seconds, work = (np.array(v, float) for v in zip(*done))
    rate = seconds.sum() / max(work.sum(), 1e-300)
    if len(done) < 2 or work.max() <= 1.01 * work.min():
        return 0.0, rate
    rows = np.stack([np.ones_like(work), work], 1) / seconds[:, None]
    a, b = np.linalg.lstsq(rows, np.ones_like(work), rcond=None)[0]
    if a < 0 or b < 0:  # one term alone fits better than a negative one
        return (0.0, rate) if a < 0 else (float(np.median(seconds)), 0.0)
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


def run_jobs(outdir: Path, jobs: list[Job], scheduler: str | None = None) -> dict[Job, Path]:
    """Run every job (skipping finished ones), the largest first so that the last runs are short;
    returns job -> file for the runs that succeeded and prints one line per failure."""
    outdir = Path(outdir)
    todo = [j for j in dict.fromkeys(jobs) if not cached_run_ok(cached_path(outdir, j.solver, j.scene, j.config, j.overrides, j.half))]
    results: dict[Job, tuple] = {}
    with cluster_client(scheduler, len(todo)) as client:
        workers = 1 if client is None else len(client.scheduler_info()["workers"])
        progress = Progress(todo, workers)
        todo = schedule(todo, progress.work, progress.kind)
        if client is None:
            for j in todo:
                results[j] = _run(str(outdir), j)
                progress.finished(j, *results[j][2:])
        else:
            from dask.distributed import as_completed
            futures = {client.submit(_one_thread, _run, str(outdir), j, pure=False): j for j in todo}
            for fut in as_completed(futures):
                results[futures[fut]] = fut.result()
                progress.finished(futures[fut], *results[futures[fut]][2:])
    out = {}
    for j in dict.fromkeys(jobs):
        path, err = results.get(j, (str(cached_path(outdir, j.solver, j.scene, j.config, j.overrides, j.half)), None))[:2]
        if err:
            print(f"  FAILED {j.solver} {j.scene} config={j.config} overrides={j.overrides}: {err}", file=sys.stderr)
        else:
            out[j] = Path(path)
    record_requests(outdir, out)
    return out


def requests_path(outdir: Path, study: str) -> Path:
    """The list of run files a study read (studies.costs tabulates them)."""
    return Path(outdir) / "runs" / "requests" / f"{study}.json"


def record_requests(outdir: Path, files: dict[Job, Path]) -> None:
    """Add the run files of this call to the requesting study's list (STUDY_VARIABLE, set by python
    -m studies; nothing is recorded outside a study), so that the cost table can say which study
    read which run and which runs several studies share."""
    study = os.environ.get(STUDY_VARIABLE)
    if not study:
        return
    path = requests_path(outdir, study)
    known = json.loads(path.read_text()) if path.exists() else []
    names = sorted(set(known) | {p.name for p in files.values()})
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(names))
