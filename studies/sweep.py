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
from pathlib import Path
from typing import Callable, Iterator

from numba.core import event as numba_event

from mpsfdm.shared.jit import numba_threads

from .common import STUDY_VARIABLE, cached_path, cached_run_ok, run_cached
from .progress import CompileTimer, Job, Progress, schedule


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
