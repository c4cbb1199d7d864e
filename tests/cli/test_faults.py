"""Bad input and faults: one line naming the field, exit code 2, no traceback, no output or
temporary file, nothing allocated beyond the check; kills during the write; a damaged sweep cache."""
import errno
import json
import os
import signal
import subprocess
import sys
import time
import tracemalloc
from dataclasses import replace
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import xarray as xr

import fdm
from fdm import FDMConfig, solve
from mps import MPSConfig, MPSRun
from mpsfdm import cli
from mpsfdm.shared import schema
from mpsfdm.shared.schema import write_atomic
from scene import load_scene
from studies.common import run_cached

LONG_NAME = "a" * 300 + ".nc"
# (arguments after "run SCENE --solver fdm --out OUT", text the one line must contain); OUT is
# replaced by the test's output path
RUN_CASES = {
    "infinite density": (["--set", "material.rho=inf"], "material.rho"),
    "infinite modulus": (["--set", "material.E=inf"], "material.E"),
    "infinite length": (["--set", "geometry.Lx=inf"], "geometry.Lx"),
    "NaN duration": (["--set", "duration=nan"], "duration"),
    "absurd modulus": (["--set", "material.E=1e300"], "material.E = 1e+300 makes the run too large"),
    "datetime for a number": (["--set", "material.E=1979-05-27T07:32:00Z"], "material.E"),
    "spacing too fine for memory": (["--set", "spacing=2e-5"], "config.spacing = 2e-05 makes the run too large"),
    "body too long": (["--set", "geometry.Lx=1e9"], "geometry.Lx = 1000000000.0 makes the run too large"),
    "duration too long": (["--set", "duration=1e12"], "duration = 1000000000000.0 makes the run too large"),
    "time step too small": (["--set", "dt=1e-12"], "config.dt = 1e-12 makes the run too large"),
    "receiver line too long": (["--set", "receivers.lines.0.n=100000000"], "receivers"),
    "path through a number": (["--set", "geometry.Lx.foo=1"], "geometry.Lx.foo"),
    "index into an empty list": (["--set", "forces.0.x=1"], "forces.0.x"),
    "non-numeric list index": (["--set", "forces.a.x=1"], "forces.a.x"),
    "index beyond a list": (["--set", "receivers.points.7=1"], "receivers.points.7"),
    "empty key": (["--set", "=3"], "--set"),
    "negative receiver interval": (["--set", "receivers.interval=-1"], "receivers.interval"),
    "negative energy interval": (["--set", "output.energy_interval=-1"], "output.energy_interval"),
    "negative snapshot step": (["--set", "output.snapshot_steps=[-3]"], "output.snapshot_steps"),
    "snapshot step beyond the end": (["--set", "output.snapshot_steps=[100000]"], "output.snapshot_steps"),
    "NaN drive amplitude": (["--set", "boundaries.left.wavelet.amplitude=nan"], "amplitude"),
}
OUT_CASES = {
    "a directory": (lambda d: str(d), "is a directory"),
    "under a regular file": (lambda d: str(d / "plain.txt" / "run.nc"), "is a file, not a folder"),
    "an empty name": (lambda d: "", "not a file name"),
    "a name too long": (lambda d: str(d / LONG_NAME), "bytes long"),
    "an unwritable place": (lambda d: "/proc/mpsfdm_run.nc", "cannot write"),
}


def _main(argv, capsys):
    """cli.main in-process (a traceback would propagate and fail the test): (code, stderr lines)."""
    code = cli.main(argv)
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    return code, err


def _left_files(folder: Path, keep=("plain.txt",)):
    return sorted(p.name for p in folder.iterdir() if p.name not in keep)


def test_a_force_without_direction_is_refused(tmp_path, capsys):
    """A point force is a direction times its wavelet (PointForce.components normalises it): all
    components zero (Lamb's load is vertical, so fz = 0 leaves none) is refused for both solvers
    in one line naming forces[0].fz, before any run and without a file."""
    out = tmp_path / "run.nc"
    for solver in ("fdm", "mps"):
        code, err = _main(["run", "lamb", "--solver", solver, "--out", str(out), "--quiet", "--set", "forces.0.fz=0"], capsys)
        assert code == 2 and len(err) == 1 and "forces[0].fz" in err[0] and "no direction" in err[0], err
        assert _left_files(tmp_path) == []


@pytest.mark.parametrize("case", sorted(RUN_CASES))
def test_bad_run_input_is_refused_before_any_work(case, tmp_path, capsys):
    """Each bad scene or config value: exit 2, one line naming the field, no file of any kind, and
    at most 50 MB allocated on the way (the memory and step estimates come before any array)."""
    args, field = RUN_CASES[case]
    out = tmp_path / "run.nc"
    tracemalloc.start()
    code, err = _main(["run", "uenishi2009", "--solver", "fdm", "--out", str(out), "--quiet", *args], capsys)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert code == 2 and len(err) == 1 and field in err[0] and err[0].startswith("mpsfdm: error:"), err
    assert _left_files(tmp_path) == []
    assert peak < 50e6, peak


@pytest.mark.parametrize("case", sorted(OUT_CASES))
def test_unwritable_output_is_refused_before_solving(case, tmp_path, capsys, monkeypatch):
    """An output that cannot be created is refused before the solver runs (the solver is replaced
    by one that fails the test if called)."""
    make, text = OUT_CASES[case]
    (tmp_path / "plain.txt").write_text("x")
    monkeypatch.setattr(fdm, "solve", lambda *a, **k: pytest.fail("solved before checking the output"))
    code, err = _main(["run", "uenishi2009", "--solver", "fdm", "--out", make(tmp_path), "--quiet"], capsys)
    assert code == 2 and len(err) == 1 and text in err[0], err
    assert _left_files(tmp_path) == []


def test_bad_scene_files(tmp_path, capsys):
    """Invalid UTF-8 (the byte named), arrays nested 100,000 deep, and a 50 MB file are refused in
    one line each, the big one without being read."""
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b'name = "x"\nduration = 1.0\n# \xff\xfe\n')
    deep = tmp_path / "deep.toml"
    deep.write_text("x = " + "[" * 100_000 + "]" * 100_000 + "\n")
    big = tmp_path / "big.toml"
    with open(big, "wb") as f:
        f.truncate(50 << 20)
    for path, text in ((bad, "byte 28"), (deep, "nests"), (big, "over the")):
        t0 = time.perf_counter()
        code, err = _main(["run", str(path), "--solver", "fdm", "--out", str(tmp_path / "o.nc"), "--quiet"], capsys)
        assert code == 2 and len(err) == 1 and text in err[0] and str(path) in err[0], err
        assert time.perf_counter() - t0 < 5
    assert not (tmp_path / "o.nc").exists()


@pytest.mark.parametrize("scene, solver, setting, named", [
    ("uenishi2009", "mps", "geometry.Lx=1e9", "geometry.Lx = 1000000000.0 makes"),
    ("uenishi2009", "mps", "dt=1e-12", "config.dt = 1e-12 makes"),
    ("uenishi2009", "mps", "material.E=1e300", "material.E = 1e+300 makes"),
    ("lamb", "fdm", "pml_width=1000000", "config.pml_width = 1000000 makes"),
    ("lamb_half", "mps", "absorbing_width=100000", "config.absorbing_width = 100000 makes"),
])
def test_a_run_too_large_names_the_key_that_makes_it_so(scene, solver, setting, named, tmp_path, capsys):
    """The refusal of a run too large for the machine names the --set key whose value drives the
    estimate (memory or steps), with the estimate, in one line, exit 2, no file, before the MPS's
    stable-dt eigenvalue work (no numpy overflow warning on stderr)."""
    code, err = _main(["run", scene, "--solver", solver, "--out", str(tmp_path / "r.nc"), "--quiet", "--set", setting,
                       "--set", "geometry.Lz=0.19" if scene == "uenishi2009" else "duration=2.6"], capsys)
    assert code == 2 and len(err) == 1 and named in err[0] and ("GiB" in err[0] or "time steps" in err[0]), err
    assert _left_files(tmp_path) == []


def test_bench_arguments(capsys):
    """Zero threads, a zero size and a size that cannot fit are refused, each naming its option."""
    for args, field in ((["--threads", "0"], "--threads"), (["--size", "0"], "--size"),
                        (["--size", "200000"], "--size 200000 makes the run too large")):
        code, err = _main(["bench", "fdm", *args], capsys)
        assert code == 2 and len(err) == 1 and field in err[0], err


def test_bench_measures_the_fdm(capsys):
    """`mpsfdm bench fdm` (2D, order 2, the kernels the other tests compile) runs, with a positive rate."""
    assert cli.main(["bench", "fdm", "--size", "64", "--steps", "4", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["mpts_per_s"] > 0


def test_bench_measures_every_mps_scheme(capsys):
    """`mpsfdm bench mps --scheme S` runs every registered 2D scheme, lsmps on its lattice operator
    (the stencil passes, its assembly timed), with a positive rate."""
    for scheme in ("paper", "corrected", "tlsph", "lsmps"):
        assert cli.main(["bench", "mps", "--scheme", scheme, "--size", "40", "--steps", "4", "--json"]) == 0
        r = json.loads(capsys.readouterr().out)
        assert r["scheme"] == scheme and r["mparticle_steps_per_s"] > 0
        assert r["passes"] == "lattice" and (r["assembly_s"] is not None) == (scheme == "lsmps")


def test_valid_but_unusual_runs(tmp_path, capsys):
    """A negative drive amplitude is a valid run (the blow-up guard uses |A|); a huge amplitude,
    a scene without a source and an unstable dt with check_stability = false run with a warning
    line each; a replaced output is announced; files get 0666 less the umask."""
    out = tmp_path / "run.nc"
    base = ["run", "uenishi2009", "--solver", "fdm", "--out", str(out), "--quiet"]
    code, err = _main(base + ["--set", "boundaries.left.wavelet.amplitude=-1e-4"], capsys)
    assert code == 0 and err == [] and out.exists()
    old = os.umask(0o027)
    try:
        code, err = _main(base + ["--set", "boundaries.left.wavelet.amplitude=1e-2"], capsys)
    finally:
        os.umask(old)
    assert code == 0 and any("exists and will be replaced" in e for e in err) and any("1 %" in e for e in err)
    assert out.stat().st_mode & 0o777 == 0o640
    code, err = _main(base + ["--set", 'boundaries.left.kind="free"'], capsys)
    assert code == 0 and any("no source" in e for e in err)
    code, err = _main(base + ["--set", "courant=1.2", "--set", "check_stability=false", "--set", "duration=0.05",
                              "--set", "output.snapshot_times=[]"], capsys)
    assert code == 0 and any("exceeds the stable limit" in e for e in err)


# ---- comparison of bad files -------------------------------------------------------------------
@pytest.fixture(scope="module")
def good_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("good") / "good.nc"
    write_atomic(solve(load_scene("uenishi2009"), FDMConfig()), path)
    return path


def _variant(good: Path, folder: Path, name: str, edit) -> Path:
    path = folder / name
    path.write_bytes(good.read_bytes())
    with netCDF4.Dataset(path, "a") as nc:
        edit(nc)
    return path


def _set_nan(nc):
    nc["ux"][3, 5, 7:10] = np.nan


def _huge_variable(nc):
    """A schema variable declared on a 2.7 GB time axis (the file stays a few MB)."""
    nc.renameDimension("trace_time", "trace_time_old")
    nc.renameVariable("trace_time", "trace_time_old")
    nc.renameVariable("trace_ux", "trace_ux_old")
    nc.createDimension("trace_time", 2_700_000_000 // 8 // len(nc.dimensions["receiver"]))
    nc.createVariable("trace_ux", "f8", ("receiver", "trace_time"))


COMPARE_CASES = {
    "NaN in a field": (_set_nan, "ux holds 3 non-finite"),
    "a variable far larger than its run": (_huge_variable, "dimension trace_time"),
    "a scene that is not JSON": (lambda nc: nc.setncattr("scene", "{not json"), "not JSON"),
    "a JSON scene that is not a scene": (lambda nc: nc.setncattr("scene", '{"foo": 1}'), "not a valid scene"),
    "no spacing attribute": (lambda nc: nc.delncattr("spacing"), "spacing"),
    "no ux": (lambda nc: nc.renameVariable("ux", "ux_old"), "ux"),
}


@pytest.mark.parametrize("case", sorted(COMPARE_CASES))
def test_bad_files_are_refused_by_compare(case, good_run, tmp_path, capsys):
    """Each damaged file: exit 2, one line naming the file (and the variable and count for
    non-finite values), for text and JSON output alike; the huge declared variable is refused
    without being read (well under a second, little memory)."""
    edit, text = COMPARE_CASES[case]
    bad = _variant(good_run, tmp_path, "bad.nc", edit)
    for extra in ([], ["--json"]):
        tracemalloc.start()
        t0 = time.perf_counter()
        code, err = _main(["compare", str(bad), str(good_run), *extra], capsys)
        elapsed, peak = time.perf_counter() - t0, tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert code == 2 and len(err) == 1 and text in err[0] and "bad.nc" in err[0], err
        assert peak < 200e6 and elapsed < 10


def test_compare_json_is_valid_json_and_survives_a_closed_pipe(good_run, tmp_path):
    """--json output parses with a strict parser (no bare NaN: an undefined number is null), and
    `mpsfdm compare ... --json | head -c 10` ends without a traceback."""
    r = subprocess.run([sys.executable, "-m", "mpsfdm", "compare", str(good_run), str(good_run), "--json"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    json.loads(r.stdout, parse_constant=lambda c: pytest.fail(f"bare {c} in JSON"))
    r = subprocess.run(f"{sys.executable} -m mpsfdm compare {good_run} {good_run} --json | head -c 10",
                       shell=True, capture_output=True, text=True)
    assert "Traceback" not in r.stderr and "BrokenPipe" not in r.stderr, r.stderr


# ---- faults during the write -------------------------------------------------------------------
def _writer(out: Path, pause: float):
    env = {**os.environ, "MPSFDM_TEST_WRITE_PAUSE": str(pause)}
    # a shell's background job inherits SIGINT ignored, and Python then installs no Ctrl-C handler:
    # give the child the default disposition, as a terminal would
    return subprocess.Popen([sys.executable, "-m", "mpsfdm", "run", "uenishi2009", "--solver", "fdm", "--out", str(out),
                             "--quiet"], env=env, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _wait_for_temp(folder: Path, timeout: float = 60.0) -> list[Path]:
    t0 = time.time()
    while time.time() - t0 < timeout:
        temps = list(folder.glob(".*.tmp"))
        if temps:
            return temps
        time.sleep(0.05)
    pytest.fail("the writer never created its temporary file")


@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_during_the_write_leaves_no_file(sig, code, tmp_path):
    """SIGTERM (like Ctrl-C) while the netCDF file is being written: exit 143 (130), one line on
    stderr, neither the output nor its temporary file left behind."""
    out = tmp_path / "run.nc"
    p = _writer(out, pause=30)
    _wait_for_temp(tmp_path)
    time.sleep(0.3)
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == code, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert sorted(x.name for x in tmp_path.iterdir()) == []


def test_a_killed_writer_is_cleaned_up_by_the_next_write(tmp_path):
    """SIGKILL cannot be handled: the temporary file stays. The next write beside it removes it
    (its writer's pid is dead) and leaves only the output; a live writer's temp is not touched."""
    out = tmp_path / "run.nc"
    p = _writer(out, pause=30)
    temps = _wait_for_temp(tmp_path)
    p.kill()
    p.wait(timeout=30)
    assert all(t.exists() for t in temps)
    live = tmp_path / f".run.nc.{os.getpid()}.keep.tmp"
    live.write_text("a live writer's file")
    r = subprocess.run([sys.executable, "-m", "mpsfdm", "run", "uenishi2009", "--solver", "fdm", "--out", str(out),
                        "--quiet"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert sorted(x.name for x in tmp_path.iterdir()) == sorted(["run.nc", live.name])
    xr.load_dataset(out)


def test_a_damaged_cached_run_is_recomputed(tmp_path, capsys):
    """A truncated file in the sweep cache is not reused: it is reported and computed again."""
    cfg = {"spacing": 0.01}
    path = run_cached(tmp_path, "fdm", "uenishi2009", cfg)
    good = xr.load_dataset(path)
    path.write_bytes(path.read_bytes()[:2000])
    capsys.readouterr()
    again = run_cached(tmp_path, "fdm", "uenishi2009", cfg)
    assert "damaged or stale" in capsys.readouterr().out
    np.testing.assert_array_equal(xr.load_dataset(again).ux.values, good.ux.values)


def test_a_failed_write_is_one_line_and_leaves_nothing(tmp_path, capsys, monkeypatch):
    """A write that fails after the checks passed (the disk fills up during it): one line naming
    the problem, exit 2, neither the output nor the temporary file left."""

    def full_disk(self, path, *args, **kwargs):
        Path(path).write_bytes(b"partial")
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(xr.Dataset, "to_netcdf", full_disk)
    code, err = _main(["run", "uenishi2009", "--solver", "fdm", "--out", str(tmp_path / "run.nc"), "--quiet"], capsys)
    assert code == 2 and len(err) == 1 and "No space left on device" in err[0], err
    assert _left_files(tmp_path) == []


def test_a_signal_inside_the_library_write_waits_until_it_has_finished(tmp_path, monkeypatch):
    """SIGTERM arriving inside the netCDF write (here sent by the write itself) is held until the
    write has returned and then raised as the process's handler says: the library never sees the
    exception (raised inside it, xarray's clean-up deadlocked on its own file lock), and no
    temporary file is left."""

    class Stop(Exception):
        pass

    finished = []
    real = xr.Dataset.to_netcdf

    def write_and_signal(self, path, *args, **kwargs):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.2)  # the handler would run here if it were not deferred
        real(self, path, *args, **kwargs)
        finished.append(path)

    def stop(signum, frame):
        raise Stop()

    monkeypatch.setattr(xr.Dataset, "to_netcdf", write_and_signal)
    old = signal.signal(signal.SIGTERM, stop)
    try:
        with pytest.raises(Stop):
            schema.write_atomic(xr.Dataset({"a": ("x", np.arange(3.0))}), tmp_path / "out.nc")
    finally:
        signal.signal(signal.SIGTERM, old)
    assert finished and sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_poissons_ratio_a_scheme_does_not_serve_is_refused(tmp_path, capsys):
    """lsmps's corner modes outgrow the hyperviscosity its rule may take above a Poisson's ratio
    (mps.modes.corner_mode_zeta, from the exact modal analysis): a 3D lsmps run at 0.45 and a 2D
    plane-strain one at 0.49 are refused with one line naming material.nu, exit 2 and no file,
    before any work; at 0.4 in 3D and 0.45 in 2D the same runs are served."""
    out = tmp_path / "run.nc"
    for scene, nu in (("uenishi2009_3d_smooth", 0.45), ("uenishi2009", 0.49)):
        code, err = _main(["run", scene, "--solver", "mps", "--out", str(out), "--quiet",
                           "--set", "scheme=lsmps", "--set", f"material.nu={nu}"], capsys)
        assert code == 2 and len(err) == 1 and "material.nu" in err[0] and "smaller nu" in err[0], err
        assert _left_files(tmp_path) == []
    slab, plate = load_scene("uenishi2009_3d_smooth"), load_scene("uenishi2009")
    MPSRun(replace(slab, material=replace(slab.material, nu=0.4)), MPSConfig(spacing=0.01, scheme="lsmps"))
    MPSRun(replace(plate, material=replace(plate.material, nu=0.45)), MPSConfig(spacing=0.01, scheme="lsmps"))
