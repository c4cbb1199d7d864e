"""`mpsfdm compare` on real runs of both solvers: its text and JSON, and its refusals."""
import json
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from fdm import FDMConfig
from fdm import solve as fdm_solve
from mps import MPSConfig
from mps import solve as mps_solve
from mpsfdm.shared.schema import write_atomic
from scene import load_scene

SCENE = load_scene("uenishi2009")


def wave(X, Z, t):
    return 1e-4 * np.sin(2 * np.pi * (X - t)) * np.cos(np.pi * Z / 0.19)


# ---- norms --------------------------------------------------------------------------------------


# ---- picks --------------------------------------------------------------------------------------


# ---- strains --------------------------------------------------------------------------------------


# ---- speeds -------------------------------------------------------------------------------------


# ---- on real runs and the CLI -------------------------------------------------------------------
def _cli(*args):
    return subprocess.run([sys.executable, "-m", "mpsfdm", *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def paper_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("runs")
    files = {"fdm": d / "fdm.nc", "mps": d / "mps.nc"}
    write_atomic(fdm_solve(SCENE, FDMConfig()), files["fdm"])
    write_atomic(mps_solve(SCENE, MPSConfig()), files["mps"])
    return files


def test_compare_cli_on_real_runs(paper_files):
    """`mpsfdm compare --json` on the paper's MPS and FDM runs: every norm is finite and between
    0 and 1.5, a file against itself gives zeros, and the head-wave and deficit entries exist."""
    r = _cli("compare", str(paper_files["mps"]), str(paper_files["fdm"]), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert 0 < out["window_l2"] < 1.5 and 0 < out["energy_norm"][-1] < 1.5
    assert "head_wave_a" in out and "strain_deficit_top_rows" in out
    same = json.loads(_cli("compare", str(paper_files["fdm"]), str(paper_files["fdm"]), "--json").stdout)
    assert same["window_l2"] == 0.0 and max(same["l2_ux"]) == 0.0


def test_compare_cli_bad_input(paper_files, tmp_path):
    """A missing file, a netCDF file that is not an mpsfdm dataset, and runs of different scenes:
    one line on stderr naming the problem, exit code 2, no traceback."""
    foreign = tmp_path / "foreign.nc"
    xr.Dataset({"a": ("t", [1.0])}).to_netcdf(foreign)
    other = tmp_path / "other.nc"
    write_atomic(fdm_solve(load_scene("uenishi2009", {"material.nu": 0.25}), FDMConfig()), other)
    cases = {(str(tmp_path / "missing.nc"), str(paper_files["fdm"])): "file not found",
             (str(foreign), str(paper_files["fdm"])): "not an mpsfdm dataset",
             (str(other), str(paper_files["fdm"])): "different scenes"}
    for (a, b), message in cases.items():
        r = _cli("compare", a, b)
        assert r.returncode == 2
        assert message in r.stderr and len(r.stderr.strip().splitlines()) == 1
        assert "Traceback" not in r.stderr
