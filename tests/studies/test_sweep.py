"""The dask sweep: runs on a LocalCluster, skips finished runs, reports failures without stopping."""
from studies import sweep
from studies.common import cached_path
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


def test_progress_estimates_the_time_left_from_the_work_left(monkeypatch, capsys):
    """The time left after a run is the elapsed time scaled by the work still to do over the work
    done (studies.sweep.Progress): with runs of work 3, 1 and 1 (made up) and 6 s elapsed after the
    first, 6 x 2 / 3 = 4 s are left; the line counts runs done of total."""
    jobs = [Job("fdm", "a"), Job("fdm", "b"), Job("fdm", "c")]
    monkeypatch.setattr(sweep, "job_work", lambda j: {"a": 3.0, "b": 1.0, "c": 1.0}[j.scene])
    clock = iter([100.0, 106.0])
    monkeypatch.setattr(sweep.time, "monotonic", lambda: next(clock))
    progress = sweep.Progress(jobs)
    progress.finished(jobs[0])
    assert "run 1/3 done (6 s, about 4 s left)" in capsys.readouterr().out
