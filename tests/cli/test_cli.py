"""The `mpsfdm` command line: runs write the shared schema; bad input fails cleanly."""
import subprocess
import sys

import pytest
import xarray as xr

from mpsfdm import __version__


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "mpsfdm", *args], capture_output=True, text=True, cwd=cwd)


@pytest.mark.parametrize("solver", ["fdm", "mps"])
def test_run_writes_the_paper_snapshots(solver, tmp_path):
    """`mpsfdm run uenishi2009 --solver S --out F` writes the ten paper snapshots (steps 10..170
    and 270, t = 0.0431 ... 1.1636 s) with the shared variables and exits 0."""
    out = tmp_path / f"{solver}.nc"
    r = _cli("run", "uenishi2009", "--solver", solver, "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    ds = xr.load_dataset(out)
    assert ds.sizes["time"] == 10 and ds.attrs["solver"] == solver
    assert abs(float(ds.time[0]) - 0.0431) < 1e-4 and abs(float(ds.time[-1]) - 1.1636) < 1e-4
    for v in ("ux", "uz", "trace_ux", "trace_curl", "kinetic_energy"):
        assert "units" in ds[v].attrs


BAD = {
    "unknown key": (["--set", "material.colour=3"], "material.colour"),
    "wrong type": (["--set", "material.rho=\"heavy\""], "material.rho"),
    "negative density": (["--set", "material.rho=-1"], "material.rho"),
    "nu at 0.5": (["--set", "material.nu=0.5"], "material.nu"),
    "receiver outside": (["--set", "receivers.points=[[2.0, 0.1]]"], "receivers"),
    "unstable dt": (["--set", "courant=0.9"], "config.dt"),
    "unknown solver setting": (["--set", "config.colour=1"], "config.colour"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_fails_with_one_line_and_no_file(case, tmp_path):
    """Each bad input: exit code 2, one line on stderr that names the field, no traceback, no file."""
    extra, field = BAD[case]
    out = tmp_path / "out.nc"
    r = _cli("run", "uenishi2009", "--solver", "fdm", "--out", str(out), "--quiet", *extra)
    assert r.returncode == 2, (case, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and "Traceback" not in r.stderr, r.stderr
    assert not out.exists() and not list(tmp_path.iterdir())


def test_missing_scene_file(tmp_path):
    """A TOML path that does not exist: one line naming the file, exit 2."""
    r = _cli("run", str(tmp_path / "nope.toml"), "--solver", "mps", "--out", str(tmp_path / "o.nc"))
    assert r.returncode == 2 and "nope.toml" in r.stderr and len(r.stderr.strip().splitlines()) == 1


TOML_SCENE = """
name = "block"
duration = 0.2

[material]
rho = 1000.0
E = 1000.0
nu = 0.3

[geometry]
Lx = 0.3
Lz = 0.1

[boundaries.left]
kind = "driven"
wavelet = { kind = "sine", amplitude = 1e-4, wavelength = 0.64 }

[receivers]
points = [[0.15, 0.05]]

[output]
snapshot_times = [0.1]
"""


def test_toml_scene_file(tmp_path):
    """A scene written by hand in TOML runs with both solvers and keeps its name and receivers."""
    path = tmp_path / "block.toml"
    path.write_text(TOML_SCENE)
    for solver in ("fdm", "mps"):
        out = tmp_path / f"{solver}.nc"
        r = _cli("run", str(path), "--solver", solver, "--out", str(out), "--quiet")
        assert r.returncode == 0, r.stderr
        ds = xr.load_dataset(out)
        assert '"name": "block"' in ds.attrs["scene"] and ds.sizes["receiver"] == 1 and ds.sizes["time"] == 1


def test_blow_up_stops_with_step_and_time(tmp_path):
    """An unstable run (dt 5 % above the limit, checks off): warned of before it starts (one line),
    then stops with a line giving the step and the time of the blow-up, exit 2, no file."""
    out = tmp_path / "boom.nc"
    r = _cli("run", "uenishi2009", "--solver", "fdm", "--out", str(out), "--quiet", "--set", "check_stability=false",
             "--set", "courant=0.745", "--set", "duration=20.0")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 2 and "exceeds the stable limit" in lines[0]
    assert "blew up at step" in lines[1] and "t = " in lines[1]
    assert not out.exists()


def test_version():
    """`mpsfdm --version` prints the package version and exits 0 (no subcommand needed)."""
    r = _cli("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"mpsfdm {__version__}", (r.stdout, r.stderr)
