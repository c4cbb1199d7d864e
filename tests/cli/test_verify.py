"""`mpsfdm verify`: the ladder's error estimates bracket the true error where the scene has an exact
solution, the outputs keep their formats, and bad options are refused before any run."""
import json
import subprocess
import sys
import time

import pytest
import xarray as xr

from mpsfdm.shared.cf import cf_problems

USER_SCENE = '''# a scene written from docs/scenes.md: a line load on a small free block
name = "user_block"
duration = 0.6

[material]
rho = 1000.0
E = 1000.0
nu = 0.25

[geometry]
Lx = 0.4
Lz = 0.2

[boundaries.top]
kind = "free"

[[forces]]
x = 0.2
z = 0.2
fz = -1.0
wavelet = { kind = "ricker", amplitude = 1.0, period = 0.25, delay = 0.3 }

[receivers]
points = [[0.3, 0.2], [0.25, 0.1]]
'''


def _verify(*args):
    return subprocess.run([sys.executable, "-m", "mpsfdm", "verify", *args], capture_output=True, text=True)


def _result(out, scene, *extra):
    r = _verify(scene, "--scheduler", "serial", "--out", str(out), "--json", *extra)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout)


@pytest.mark.slow
def test_plane_wave_estimates_bracket_the_true_error(tmp_path):
    """The plane P pulse (exact: u = f(x - cp t)) with the FDM at orders 2 and 4 on 10, 20 and 40
    points per wavelength: each ladder is asymptotic, the order-2 FDM's observed order is 2 within
    0.1, the finest level's true error lies inside its GCI band, and the estimated error of every
    level is its true error within 25 % (Richardson's estimate is asymptotically exact). The
    result file keeps the CF rules, and the page exists."""
    res = _result(tmp_path, "plane_wave", "--methods", "fdm:o2,fdm:o4", "--levels", "3")
    for m in ("FDM o2", "FDM o4"):
        q = res["methods"][m]["quantities"]["snapshots"]
        assert q["asymptotic"] == 1 and q["bracketed"] == 1, (m, q)
        assert q["true_error"][-1] <= q["gci_fine"]
        for est, true in zip(q["estimated_error"], q["true_error"]):
            assert abs(est / true - 1) < 0.25, (m, q)
    assert abs(res["methods"]["FDM o2"]["quantities"]["snapshots"]["observed_order"] - 2) < 0.1
    assert cf_problems(tmp_path / "verify.nc") == []
    assert "Grid convergence on plane_wave" in (tmp_path / "verify.html").read_text()


@pytest.mark.slow
def test_lamb_traces_estimate_brackets_the_exact_solution(tmp_path):
    """Lamb's problem on the free half block (exact: the discrete-wavenumber solution, compare.exact;
    no edge reflection reaches a receiver within the run) with the order-2 FDM on 12, 25 and 50
    points per shortest wavelength: the traces' ladder is asymptotic at order 2 within 0.1 and the
    finest level's true misfit lies inside its GCI band. (On the `lamb` preset the CPML's and the
    MPS sponge's reflections, which do not fall with the spacing, put the true error outside the
    band: the estimate sees discretisation error only.)"""
    res = _result(tmp_path, "lamb_half_block", "--methods", "fdm:o2", "--levels", "3")
    q = res["methods"]["FDM o2"]["quantities"]["traces"]
    assert q["asymptotic"] == 1 and q["bracketed"] == 1, q
    assert abs(q["observed_order"] - 2) < 0.1, q  # measured 1.99


@pytest.mark.slow
def test_a_user_scene_file_is_verified(tmp_path):
    """A scene file written from docs/scenes.md runs through verify with both solvers: the table
    names each method and quantity, and every method has a cost per level."""
    scene = tmp_path / "user_block.toml"
    scene.write_text(USER_SCENE)
    r = _verify(str(scene), "--methods", "fdm:o2,mps:paper", "--scheduler", "serial", "--out", str(tmp_path / "v"),
                "--levels", "3")
    assert r.returncode == 0, r.stderr[-3000:]
    assert "traces" in r.stdout and "FDM o2" in r.stdout and "MPS paper" in r.stdout
    ds = xr.load_dataset(tmp_path / "v" / "verify.nc")
    assert ds.sizes["level"] == 3 and (ds.cpu_time_s > 0).all()
    assert "nan" not in r.stdout.lower()


@pytest.mark.slow
def test_the_plate_measures_converge_at_the_fdm_order(tmp_path):
    """The smooth-drive paper plate with the order-2 FDM (34, 68, 137 points per wavelength): the
    plate's own measures are taken (free-face strain, head-wave picks; no S0 speed, the plate is
    too short for it) and the traces, snapshots and face strain converge at order 2 within 0.15
    (measured 2.01, 2.03, 1.92)."""
    res = _result(tmp_path, "uenishi2009_smooth", "--methods", "fdm:o2", "--levels", "3")
    q = res["methods"]["FDM o2"]["quantities"]
    assert set(q) == {"traces", "snapshots", "face_strain", "head_wave_picks"}
    for name in ("traces", "snapshots", "face_strain"):
        assert q[name]["asymptotic"] == 1 and abs(q[name]["observed_order"] - 2) < 0.15, (name, q[name])


@pytest.mark.full
def test_the_3d_slab_converges_at_second_order_with_lsmps(tmp_path):
    """The 3D slab with the smooth drive (uenishi2009_3d_smooth; 34, 68, 137 points per wavelength)
    with the order-4 FDM and lsmps 3D: both ladders are asymptotic and lsmps's traces and snapshots
    converge at order >= 1.8 (measured 2.43 and 1.93; about 4 CPU minutes), and its finest
    snapshot error estimate lies within 25 % of the convergence study's error against the 1.25 mm
    FDM o4 run (0.0606 %; estimate 0.0626 %)."""
    res = _result(tmp_path, "uenishi2009_3d_smooth", "--methods", "fdm:o4,mps:lsmps", "--ppw", "8,16,32", "--budget", "600")
    q = res["methods"]["MPS lsmps"]["quantities"]
    for name in ("traces", "snapshots"):
        assert q[name]["asymptotic"] == 1 and q[name]["observed_order"] >= 1.8, (name, q[name])
    assert abs(q["snapshots"]["estimated_error"][-1] / 6.06e-4 - 1) < 0.25, q["snapshots"]


NO_OUTPUT = USER_SCENE.split("[receivers]")[0]  # the same block without its receivers


BAD = {
    "target zero": (["--target", "0%"], "--target"),
    "target 100": (["--target", "100"], "--target"),
    "target text": (["--target", "three"], "--target"),
    "two levels": (["--ppw", "10,20"], "--ppw"),
    "ratio not whole": (["--ppw", "10,15,22.5"], "--ppw"),
    "unknown method": (["--methods", "fdm:o3"], "--methods"),
    "budget": (["--methods", "fdm:o2", "--budget", "0.001"], "--budget"),
    "nan budget": (["--budget", "nan"], "--budget"),
    "config key": (["--set", "config.spacing=0.01"], "config.spacing"),
    "two levels asked": (["--levels", "2"], "--levels"),
    "levels text": (["--levels", "many"], "--levels"),
    "nan level": (["--ppw", "10,nan,40"], "--ppw"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_options_are_refused_in_one_line(case, tmp_path):
    """Each bad option: exit 2, one line naming the option, no traceback and no output written."""
    args, name = BAD[case]
    r = _verify("plane_wave", "--out", str(tmp_path / "v"), *args)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert lines[-1].startswith("mpsfdm: error:") and name in lines[-1] and "Traceback" not in r.stderr
    assert not (tmp_path / "v" / "verify.nc").exists()


def test_a_scene_without_receivers_or_snapshots_is_refused(tmp_path):
    scene = tmp_path / "mute.toml"
    scene.write_text(NO_OUTPUT)
    r = _verify(str(scene), "--out", str(tmp_path / "v"))
    assert r.returncode == 2 and "receiver" in r.stderr and "Traceback" not in r.stderr


REFUSALS = {  # each from an empty folder, with the default --out (build/verify/SCENE)
    "two levels": (["plane_wave", "--ppw", "10,20"], "--ppw"),
    "ratio not whole": (["plane_wave", "--ppw", "10,15,22.5"], "--ppw"),
    "nan level": (["plane_wave", "--ppw", "10,nan,40"], "--ppw"),
    "no receivers or snapshots": (["closed_plate"], "scene"),
    "unknown scene": (["nonexistent_scene"], "nonexistent_scene"),
    "over budget": (["plane_wave", "--methods", "fdm:o2", "--budget", "0.001"], "--budget"),
    "levels below three": (["plane_wave", "--levels", "2"], "--levels"),
    "far over memory": (["uenishi2009", "--ppw", "2000,4000,8000", "--budget", "1e12"], "--ppw"),
}


@pytest.mark.parametrize("case", sorted(REFUSALS))
def test_a_refusal_leaves_the_folder_as_it_found_it(case, tmp_path):
    """Each refusal a new user meets, run from an empty folder: exit 2, one line naming the key,
    and the folder lists the same before and after (no empty build/verify/SCENE tree); the
    memory refusal comes from the sizes alone, within 30 s (it used to time a level of 1e8 nodes
    first)."""
    args, name = REFUSALS[case]
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    start = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "mpsfdm", "verify", *args], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2, r.stderr[-2000:]
    assert name in r.stderr.strip().splitlines()[-1] and "Traceback" not in r.stderr
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before
    assert time.monotonic() - start < 30
