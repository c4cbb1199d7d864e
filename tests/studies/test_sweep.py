"""The dask sweep: runs on a LocalCluster, skips finished runs, reports failures without stopping."""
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
