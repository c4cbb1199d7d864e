"""Sweeps of solver runs on dask.distributed.

By default a LocalCluster with one single-threaded worker per core (NUMBA_NUM_THREADS=1 in each
worker, so that two runs never share a core and each run's wall time is its own); an existing
cluster with `--scheduler ADDRESS` or the MPSFDM_SCHEDULER environment variable; in-process with
scheduler "serial". Each run writes its file as soon as it finishes (`common.run_cached`, named by
a hash of its parameters), so a rerun skips finished runs and a killed sweep loses nothing that
completed. A failing run is reported with its parameters and does not stop the others.
"""
from __future__ import annotations

import contextlib
import importlib.util
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

from scene import load_scene, make_config

from .common import SOLVERS, cached_path, cached_run_ok, run_cached


@dataclass(frozen=True)
class Job:
    solver: str
    scene: str
    config: dict = field(default_factory=dict)
    overrides: dict = field(default_factory=dict)

    def __hash__(self):
        return hash(repr(self))


def _run(outdir: str, job: Job):
    try:
        return str(run_cached(Path(outdir), job.solver, job.scene, job.config, job.overrides)), None
    except Exception as err:  # reported with the job's parameters; the sweep goes on
        return None, f"{type(err).__name__}: {err}"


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
        # the dashboard needs bokeh; without it the cluster runs without one
        dashboard = ":0" if importlib.util.find_spec("bokeh") else None
        cluster = LocalCluster(n_workers=os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=dashboard, env={"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"})
        client = Client(cluster)
    link = getattr(client, "dashboard_link", None) if (address or importlib.util.find_spec("bokeh")) else None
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
        futures = [client.submit(fn, *args, pure=False) for args in calls]
        for k, _ in enumerate(as_completed(futures), 1):
            report(k)
        return client.gather(futures)


def job_work(job: Job) -> float:
    """A job's size for the time-left estimate: its memory estimate times its step count
    (the solver's work_estimate; 1 when the job cannot be sized)."""
    try:
        module = SOLVERS[job.solver]
        scene = load_scene(job.scene, job.overrides or {})
        need, steps = module.work_estimate(scene, make_config(job.scene, module.Config, job.config))
        return max(need * steps, 1.0)
    except Exception:  # a job that cannot be sized still runs (and reports its own error)
        return 1.0


class Progress:
    """One line per finished run: runs done of total and the time left, the elapsed wall time
    scaled by the work (job_work) still to do over the work done."""

    def __init__(self, todo: list[Job]):
        self.work = {j: job_work(j) for j in todo}
        self.total, self.done, self.n = sum(self.work.values()), 0.0, 0
        self.start = time.monotonic()

    def finished(self, job: Job) -> None:
        self.n += 1
        self.done += self.work[job]
        elapsed = time.monotonic() - self.start
        left = elapsed * (self.total - self.done) / self.done if self.done else float("nan")
        print(f"  run {self.n}/{len(self.work)} done ({elapsed:.0f} s, about {left:.0f} s left): "
              f"{job.solver} {job.scene} {job.config}", flush=True)


def run_jobs(outdir: Path, jobs: list[Job], scheduler: str | None = None) -> dict[Job, Path]:
    """Run every job (skipping finished ones), the largest first so that the last runs are short;
    returns job -> file for the runs that succeeded and prints one line per failure."""
    outdir = Path(outdir)
    todo = [j for j in dict.fromkeys(jobs) if not cached_run_ok(cached_path(outdir, j.solver, j.scene, j.config, j.overrides))]
    progress = Progress(todo)
    todo.sort(key=lambda j: -progress.work[j])
    results: dict[Job, tuple] = {}
    with cluster_client(scheduler, len(todo)) as client:
        if client is None:
            for j in todo:
                results[j] = _run(str(outdir), j)
                progress.finished(j)
        else:
            from dask.distributed import as_completed
            futures = {client.submit(_run, str(outdir), j, pure=False): j for j in todo}
            for fut in as_completed(futures):
                results[futures[fut]] = fut.result()
                progress.finished(futures[fut])
    out = {}
    for j in dict.fromkeys(jobs):
        path, err = results.get(j, (str(cached_path(outdir, j.solver, j.scene, j.config, j.overrides)), None))
        if err:
            print(f"  FAILED {j.solver} {j.scene} config={j.config} overrides={j.overrides}: {err}", file=sys.stderr)
        else:
            out[j] = Path(path)
    return out
