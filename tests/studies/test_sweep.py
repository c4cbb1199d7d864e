"""The dask sweep: runs on a LocalCluster, skips finished runs, reports failures without stopping."""
import os
import time
import warnings
from pathlib import Path

import numba
import numpy as np
import pytest
import xarray as xr
from numba.core import event

from studies import progress as time_left
from studies import sweep
from studies.common import cached_path, scene_cost
from studies.costs import cost_rows
from studies.sweep import Job, run_jobs


def test_sweep_runs_skips_and_survives_a_failure(tmp_path, capsys):
    """Two good runs and one with an unstable dt on a LocalCluster of single-threaded workers:
    both good files are written, the bad one is reported with its parameters and writes nothing;
    a rerun finds the finished files and submits nothing."""
    good = [Job("fdm", "uenishi2009", {"order": 2}), Job("mps", "uenishi2009", {})]
    bad = Job("fdm", "uenishi2009", {"courant": 0.9})
    out = run_jobs(tmp_path, good + [bad])
    assert set(out) == set(good) and all(p.exists() for p in out.values())
    assert not cached_path(tmp_path, bad.solver, bad.scene, bad.config).exists()
    err = capsys.readouterr().err
    assert "FAILED fdm uenishi2009 config={'courant': 0.9}" in err and "config.dt" in err
    stamp = {j: p.stat().st_mtime_ns for j, p in out.items()}
    again = run_jobs(tmp_path, good)
    assert {j: p.stat().st_mtime_ns for j, p in again.items()} == stamp


def test_progress_prices_the_work_left_by_the_runs_that_finished(monkeypatch, capsys):
    """A sweep of runs of known cost (studies.time_left.Progress): FDM runs at 1 s and particle runs at
    20 s per unit of work, sizes 1-8, run in the sweep's order (the largest of each kind first,
    then largest first) on one worker with a clock that advances
    by each run's cost. Before a particle run has finished the line says it waits for one instead
    of a guess; once half the true cost is spent the estimate is within 30 % of the true time left
    (pricing by sizes alone, as before, was off by up to 8x here)."""
    rng = np.random.default_rng(5)
    jobs = [Job("fdm", f"f{k}", {"order": 2}) for k in range(8)] + [Job("mps", f"m{k}", {"scheme": "lsmps"}) for k in range(8)]
    work = {j: float(rng.uniform(1, 8)) for j in jobs}
    cost = {j: work[j] * (20.0 if j.solver == "mps" else 1.0) for j in jobs}
    now = [0.0]
    monkeypatch.setattr(time_left.time, "monotonic", lambda: now[0])
    progress = time_left.Progress(jobs, workers=1, work=work)
    order = time_left.schedule(jobs, work)
    total, spent, checked = sum(cost.values()), 0.0, False
    for k, j in enumerate(order):
        now[0] += cost[j]
        spent += cost[j]
        progress.finished(j, cost[j])
        line = capsys.readouterr().out
        kinds_left = {x.solver for x in order[k + 1:]}
        if kinds_left and not all(any(y.solver == s for y in order[:k + 1]) for s in kinds_left):
            assert "waiting for" in line and progress.estimate() is None
        if not checked and spent >= 0.5 * total:
            truth = total - spent
            assert abs(progress.estimate() / truth - 1) <= 0.3, (progress.estimate(), truth)
            checked = True
    assert checked


def _replayed_errors(jobs, work, cost, monkeypatch, start_share: float, stop_share: float) -> list[float]:
    """Progress over `jobs` on one worker with a clock that advances by each run's cost: the
    estimate's relative error at each finished run while the true time left lies between
    stop_share and start_share of the total."""
    now = [0.0]
    monkeypatch.setattr(time_left.time, "monotonic", lambda: now[0])
    progress = time_left.Progress(jobs, workers=1, work=work)
    total, spent, errors = sum(cost.values()), 0.0, []
    for j in time_left.schedule(jobs, work):
        now[0] += cost[j]
        spent += cost[j]
        progress.finished(j, cost[j])
        if stop_share * total <= total - spent <= start_share * total:
            errors.append(progress.estimate() / (total - spent) - 1)
    return errors


def test_cracked_runs_are_their_own_kind():
    """A cracked plate's MPS run is priced apart from the uncracked plate's of the same scheme (its
    bond-list passes cost 2-3x per particle-step); the same scene without its cracks is not."""
    cracked, plain = Job("mps", "crack_notch", {"scheme": "paper"}), Job("mps", "crack_notch", {"scheme": "paper"}, {"cracks": []})
    kind = time_left.job_kind
    assert kind(cracked) != kind(plain) == kind(Job("mps", "uenishi2009_smooth", {"scheme": "paper"}))


def test_3d_runs_are_their_own_kind():
    """A 3D run is priced apart from the 2D runs of the same solver and scheme or order (7-12x their
    cost per unit of work in a clean build)."""
    for solver, config in (("fdm", {"order": 4}), ("mps", {"scheme": "lsmps"})):
        kind = time_left.job_kind
        assert kind(Job(solver, "uenishi2009_3d_smooth", config)) != kind(Job(solver, "uenishi2009_smooth", config))


def test_progress_prices_each_scene_of_a_kind_by_its_own_runs(monkeypatch, capsys):
    """Two scenes of one kind, one costing 10x the other per unit of work (as the FDM's Lamb scenes,
    whose receivers sampled every step keep it from blocking its steps, against the plate), 15
    runs each of sizes 1-8 and 0.5 s fixed: from half the true cost spent until a tenth is left,
    every estimate is within 30 % of the true time left. Priced by the kind's fit alone (each
    scene's own runs left out), the same sweep is off by more than 30 % there (seen: up to 267 %)."""
    rng = np.random.default_rng(11)
    jobs = [Job("fdm", scene, {"order": 2, "spacing": k}) for scene in ("fast_scene", "slow_scene") for k in range(15)]
    work = {j: float(rng.uniform(1, 8)) for j in jobs}
    cost = {j: 0.5 + work[j] * (10.0 if j.scene == "slow_scene" else 1.0) for j in jobs}
    assert len({time_left.job_kind(j) for j in jobs}) == 1
    errors = _replayed_errors(jobs, work, cost, monkeypatch, 0.5, 0.1)
    capsys.readouterr()
    assert errors and max(abs(e) for e in errors) <= 0.3, errors


def test_a_runs_work_leaves_out_its_outputs():
    """job_work sizes a run by its state, not by the snapshots and traces it keeps: the paper
    plate's run with 40 more whole-body snapshots has the same work as without them (to 1e-9),
    while its work estimate's memory grows by their bytes; a 4x finer spacing has about 4^2 x 4
    the work. Counting the outputs (as before) fails the first (seen)."""
    plain = Job("mps", "uenishi2009", {"spacing": 0.005})
    snapshots = Job("mps", "uenishi2009", {"spacing": 0.005}, {"output.snapshot_steps": list(range(1, 41))})
    assert time_left.job_work(snapshots) == pytest.approx(time_left.job_work(plain), rel=1e-9)
    fine = time_left.job_work(Job("mps", "uenishi2009", {"spacing": 0.00125}))
    assert 40 < fine / time_left.job_work(plain) < 90


def test_a_kinds_price_has_no_fixed_part_it_cannot_measure():
    """affine_price fits a fixed part per run only over runs whose work spans a factor SPAN or more,
    and never a flat price: two large runs (the first two of MPS paper 2D in build C's prefetch,
    the smaller one slower by noise, or faster by a little, and a 3.7x smaller one that took
    longer) price a run 700x smaller at their rate, not at ~30 s or at a 14 s fixed part as the old
    fit did (its flat median and the fit over any spread, each seen failing); runs
    of 0.5 s fixed and 1 s per unit over sizes 0.01-8 give the fixed part back."""
    for smaller in ((40.0, 6.51e11), (25.0, 6.51e11), (30.0, 2.0e11)):
        a, b = time_left.affine_price([(26.6, 7.48e11), smaller])
        assert a == 0.0 and a + b * 1e9 < 0.1, (smaller, a, b)
    a, b = time_left.affine_price([(0.5 + w, w) for w in (8.0, 3.0, 0.5, 0.01)])
    assert a == pytest.approx(0.5, rel=1e-9) and b == pytest.approx(1.0, rel=1e-9)


def test_progress_prices_the_runs_fixed_costs(monkeypatch, capsys):
    """Runs that cost a fixed part beside their size (set-up, kernel loading, the file's write: 3 s
    an FDM run, 5 s a particle run, plus 1 and 20 s per unit of work), sizes log-uniform over
    0.001-50, so that the sweep's last runs are small: from half the true cost spent until a
    twentieth is left, every estimate is within 30 % of the true time left. (Priced by a rate per
    unit of work alone, as before, the same sweep's estimate fell to 0.22 of the truth; the full
    report's prefetch said "about 103 s left" with 304 s to go.)"""
    rng = np.random.default_rng(7)
    jobs = [Job("fdm", f"f{k}", {"order": 2}) for k in range(40)] + [Job("mps", f"m{k}", {"scheme": "lsmps"}) for k in range(40)]
    work = {j: float(np.exp(rng.uniform(np.log(0.001), np.log(50)))) for j in jobs}
    cost = {j: (5.0 + 20.0 * work[j]) if j.solver == "mps" else (3.0 + work[j]) for j in jobs}
    errors = _replayed_errors(jobs, work, cost, monkeypatch, 0.5, 0.05)
    capsys.readouterr()
    assert errors and max(abs(e) for e in errors) <= 0.3, errors


def test_progress_prices_runs_without_their_compiling(monkeypatch, capsys):
    """On a cold cache the first run of each kind compiles its kernels (here 60 s for the particle
    kind, 40 s for the FDM one: runs of 1 and 20 s per unit of work, sizes 1-8, as above), which
    no later run pays again. Told the compile seconds, every estimate from the moment each kind has
    been priced until a tenth is left is within 30 % of the true time left; priced with the compile
    (Progress.finished without it) the same sweep is off by more than 30 % there (seen)."""
    rng = np.random.default_rng(3)
    jobs = [Job("fdm", f"f{k}", {"order": 2}) for k in range(10)] + [Job("mps", f"m{k}", {"scheme": "lsmps"}) for k in range(10)]
    work = {j: float(rng.uniform(1, 8)) for j in jobs}
    order = time_left.schedule(jobs, work)
    compiling = {next(j for j in order if j.solver == s): c for s, c in (("mps", 60.0), ("fdm", 40.0))}
    cost = {j: work[j] * (20.0 if j.solver == "mps" else 1.0) + compiling.get(j, 0.0) for j in jobs}
    errors = {}
    for told in (True, False):
        now, spent, total = [0.0], 0.0, sum(cost.values())
        monkeypatch.setattr(time_left.time, "monotonic", lambda: now[0])
        progress = time_left.Progress(jobs, workers=1, work=work)
        errors[told] = []
        for j in order:
            now[0] += cost[j]
            spent += cost[j]
            progress.finished(j, cost[j], compiling.get(j, 0.0) if told else 0.0)
            left = progress.estimate()
            if left is not None and total - spent >= 0.1 * total:
                errors[told].append(left / (total - spent) - 1)
    capsys.readouterr()
    assert errors[True] and max(abs(e) for e in errors[True]) <= 0.3, errors[True]
    assert max(abs(e) for e in errors[False]) > 0.3, errors[False]


def test_the_compile_timer_counts_compiles_once_and_not_cache_loads():
    """time_left.CompileTimer, as _run installs it: a new kernel that calls another new one is counted
    once (its compile holds its callee's), within the first call's time; a second call, which
    compiles nothing, adds nothing."""
    @numba.njit
    def inner(x):
        return np.sin(x) * 2.0

    @numba.njit
    def outer(x):
        return inner(x) + np.cos(x).sum()

    timer = time_left.CompileTimer()
    with event.install_listener("numba:compile", timer):
        t0 = time.perf_counter()
        outer(np.ones(3))
        first = time.perf_counter() - t0
        counted = timer.seconds
        outer(np.ones(3))
    assert 0.05 < counted <= first, (counted, first)
    assert timer.seconds == counted and timer.depth == 0


def test_a_sweep_cluster_has_no_dashboard_unless_asked(monkeypatch, capsys):
    """Two sweeps side by side: neither starts a dashboard (so neither warns that port 8787 is
    taken) unless MPSFDM_DASHBOARD asks for one."""
    monkeypatch.delenv("MPSFDM_DASHBOARD", raising=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with sweep.cluster_client(None, 2) as a, sweep.cluster_client(None, 2) as b:
            assert a is not None and b is not None
    assert not [w for w in caught if "8787" in str(w.message) or "Port" in str(w.message)]
    assert "dashboard" not in capsys.readouterr().out


def _numba_threads_after_a_run(outdir: str) -> int:
    """In a worker: the first call kills its worker process (as dask's nanny does when a run
    exceeds its memory cap), so that the task is retried on the restarted worker; there, one
    run, then the worker's numba thread count (module level: workers import it)."""
    first = Path(outdir) / "killed-once"
    if not first.exists():
        first.touch()
        os._exit(1)
    sweep._run(outdir, Job("fdm", "uenishi2009", {"order": 2}))
    return numba.get_num_threads()


def test_a_restarted_worker_still_runs_and_no_worker_has_a_memory_cap(tmp_path):
    """The sweep's LocalCluster: no worker carries dask's default memory cap (memory / workers),
    which killed a 12 GB lsmps run of `make coverage` on a 24 GB machine that the ladder had
    checked, and whose restarted workers then refused every kernel ('Cannot set
    NUMBA_NUM_THREADS to a different value once the threads have been launched': the cluster
    passed NUMBA_NUM_THREADS through its env, which a restarted worker receives only after
    numba has started its threads); a worker restarted after its process died runs a solver
    and each task runs on one numba thread. (A planted cap fails the first assertion; the env
    race itself does not show with a restart as fast as this one, so the fix is to pass no
    NUMBA_NUM_THREADS at all: sweep._one_thread sets the threads per task.)"""
    with sweep.cluster_client(None, 2) as client:
        assert all(w["memory_limit"] == 0 for w in client.scheduler_info()["workers"].values())
        threads = client.gather(client.submit(sweep._one_thread, _numba_threads_after_a_run, str(tmp_path), pure=False))
    assert threads == 1 and (tmp_path / "killed-once").exists()


def test_a_half_job_writes_the_whole_scenes_run_at_half_the_work(tmp_path):
    """A job with half=True on the smooth paper plate (serial): at h = 0.005 m the file holds the
    upper half's run unfolded, equal to the whole run's traces to 1e-9 of their peak, and its
    work (the progress line's size) is sized on the half; at the paper's h = 0.01 m, where the
    mid-plane falls between node rows, the job runs the whole plate."""
    short = {"duration": 0.3, "output.snapshot_times": [0.3]}
    whole = Job("fdm", "uenishi2009_smooth", {"spacing": 0.005}, short)
    half = Job("fdm", "uenishi2009_smooth", {"spacing": 0.005}, short, True)
    files = run_jobs(tmp_path, [whole, half], "serial")
    a, b = (xr.load_dataset(files[j]) for j in (whole, half))
    assert "upper half" in b.attrs["model"] and "model" not in a.attrs
    for v in ("trace_ux", "trace_uz", "trace_curl", "ux", "uz"):
        np.testing.assert_allclose(b[v].values, a[v].values, atol=1e-9 * float(np.abs(a[v]).max()), rtol=0)
    assert time_left.job_work(half) < time_left.job_work(whole)  # the traces' memory is the same, the grid's half
    paper = Job("fdm", "uenishi2009_smooth", {"spacing": 0.01}, short, True)
    assert "model" not in xr.load_dataset(run_jobs(tmp_path, [paper], "serial")[paper]).attrs


def test_the_cost_table_counts_each_studys_runs_and_the_shared_ones_once(tmp_path, monkeypatch):
    """Two studies (by the variable python -m studies sets) read an FDM run each and one MPS run
    both: each study's row has two runs, one of them shared, with the CPU of its own runs; the total
    counts the three distinct runs once; a run outside any study records nothing; the set-up column
    sums each run's job CPU beyond its loop."""
    shared, a, b = Job("mps", "uenishi2009", {}), Job("fdm", "uenishi2009", {"order": 2}), Job("fdm", "uenishi2009", {"order": 4})
    for study, jobs in (("paper", [a, shared]), ("claims", [b, shared])):
        monkeypatch.setenv("MPSFDM_STUDY", study)
        run_jobs(tmp_path, jobs, "serial")
    monkeypatch.delenv("MPSFDM_STUDY")
    run_jobs(tmp_path, [Job("fdm", "uenishi2009", {"order": 2, "courant": 0.4})], "serial")
    rows = {r[0]: r for r in cost_rows(tmp_path)}
    cpu = {j: float(xr.load_dataset(cached_path(tmp_path, j.solver, j.scene, j.config)).attrs["cpu_time_loop_s"]) for j in (a, b, shared)}
    assert rows["paper"][1:4] == [2, pytest.approx(cpu[a] + cpu[shared], rel=1e-9), 1]
    assert rows["claims"][1:4] == [2, pytest.approx(cpu[b] + cpu[shared], rel=1e-9), 1]
    assert rows["all (each run once)"][1] == 3 and rows["all (each run once)"][3] == 1
    assert rows["pickers"][1] == 0
    setup = {j: (lambda a: float(a["job_cpu_s"]) - float(a["cpu_time_loop_s"]))(
        xr.load_dataset(cached_path(tmp_path, j.solver, j.scene, j.config)).attrs) for j in (a, b, shared)}
    assert all(v > 0 for v in setup.values())  # at least the scene's load and the grid or particles
    assert rows["paper"][-1] == pytest.approx(setup[a] + setup[shared], rel=1e-9)
    assert rows["all (each run once)"][-1] == pytest.approx(sum(setup.values()), rel=1e-9)


def test_scene_cost_prices_a_run_by_its_blocks(tmp_path):
    """A run file's cost (studies.common.scene_cost) is its loop's median block per step times its
    steps, its low and high ends the fastest and slowest block's, each twice that for the scene's
    upper half; the reference is the file's own block times, not loop_cost."""
    whole, half = Job("fdm", "uenishi2009_smooth", {"spacing": 0.005}), Job("fdm", "uenishi2009_smooth", {"spacing": 0.005}, half=True)
    files = run_jobs(tmp_path, [whole, half], "serial")
    for job, factor in ((whole, 1.0), (half, 2.0)):
        ds = xr.load_dataset(files[job])
        blocks, n = np.asarray(ds.attrs["cpu_per_step_blocks_s"]), int(ds.attrs["n_steps"])
        assert len(blocks) == 5 and blocks.min() < blocks.max()
        for measure, want in (("median", np.median(blocks)), ("low", blocks.min()), ("high", blocks.max())):
            assert scene_cost(ds, measure) == pytest.approx(factor * want * n, rel=1e-12), measure
