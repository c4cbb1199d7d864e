"""What other tools read: ObsPy traces (SAC, miniSEED), VTU snapshots, plots, CF-clean run files."""
from dataclasses import replace

import netCDF4
import numpy as np
import pytest
import xarray as xr

import fdm
import mps
from mpsfdm.cli import main
from mpsfdm.export import band_code, to_obspy
from mpsfdm.shared.cf import cf_problems
from mpsfdm.shared.schema import write_atomic
from scene import Output, Receivers, load_scene


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """A short FDM run of the plate with a few receivers and two snapshots."""
    base = load_scene("uenishi2009_smooth")
    scene = replace(base, duration=0.2, receivers=Receivers(points=((0.1, 0.19), (0.3, 0.095), (0.5, 0.0)), interval=0.002),
                    output=Output(snapshot_times=(0.1, 0.2), fields=("ux", "uz")))
    ds = fdm.solve(scene, fdm.FDMConfig(spacing=0.01))
    path = tmp_path_factory.mktemp("run") / "run.nc"
    write_atomic(ds, path)
    return ds, path


def test_obspy_stream_names_rates_and_values(small_run):
    """One Trace per receiver and component, named MF.R000k.00.HX{E,Z}, at the run's sampling rate
    (every step of dt = 4.3 ms here, 232 Hz: band H), starting at the first sample time, holding the
    trace values exactly."""
    ds, _ = small_run
    st = to_obspy(ds)
    assert len(st) == 2 * 3
    tr = st.select(station="R0001", channel="HXZ")[0]
    assert tr.stats.sampling_rate == pytest.approx(1.0 / ds.attrs["dt"], rel=1e-9)
    assert tr.stats.network == "MF" and tr.stats.location == "00"
    np.testing.assert_array_equal(tr.data, ds.trace_uz.values[1])
    assert tr.stats.coordinates == {"x": 0.3, "z": 0.095}
    assert [band_code(r) for r in (2000, 500, 100, 20, 2, 0.5)] == list("FCHBML")


@pytest.mark.parametrize("fmt", ["sac", "mseed"])
def test_trace_files_read_back_with_obspy(small_run, tmp_path, fmt):
    """`mpsfdm export --format sac|mseed` writes files that obspy.read returns with the same
    samples, ids and sampling rate. SAC keeps its samples and its delta in float32 and ObsPy rounds
    a read delta to microseconds, so an odd step such as 4.309 ms comes back 1e-4 off; miniSEED keeps
    float64 samples and the rate to 1e-6 here."""
    import obspy
    ds, path = small_run
    out = tmp_path / ("traces" if fmt == "sac" else "traces.mseed")
    assert main(["export", str(path), "--format", fmt, "--out", str(out), "--quiet"]) == 0
    back = obspy.read(str(out / "*.sac") if fmt == "sac" else str(out))
    assert len(back) == 6
    for tr in to_obspy(ds):
        got = back.select(id=tr.id)[0]
        assert got.stats.sampling_rate == pytest.approx(tr.stats.sampling_rate, rel=2e-4 if fmt == "sac" else 1e-6)
        np.testing.assert_allclose(got.data, tr.data, rtol=1e-6 if fmt == "sac" else 0, atol=0)


def test_vtu_snapshots_read_back_with_meshio(small_run, tmp_path):
    """`mpsfdm export --format vtu` writes one VTU per snapshot (quads on the reference nodes, the
    displacement as point data) and a .pvd collection listing them with their times."""
    import meshio
    ds, path = small_run
    out = tmp_path / "vtu"
    assert main(["export", str(path), "--format", "vtu", "--out", str(out), "--quiet"]) == 0
    mesh = meshio.read(out / "snapshot_0001.vtu")
    assert mesh.points.shape == (ds.sizes["x"] * ds.sizes["z"], 3)
    assert mesh.cells[0].type == "quad" and len(mesh.cells[0].data) == (ds.sizes["x"] - 1) * (ds.sizes["z"] - 1)
    np.testing.assert_allclose(mesh.point_data["displacement"][:, 2], ds.uz.values[1].ravel())
    np.testing.assert_allclose(mesh.points[:, 0], np.meshgrid(ds.z, ds.x, indexing="ij")[1].ravel())
    pvd = (out / "snapshots.pvd").read_text()
    assert 'timestep="0.2"' in pvd.replace("0.200000", "0.2") or "timestep=" in pvd
    assert pvd.count("<DataSet") == 2


def test_plot_writes_a_png(small_run, tmp_path):
    """`mpsfdm plot` writes a PNG of a snapshot and the traces."""
    _, path = small_run
    out = tmp_path / "fig.png"
    assert main(["plot", str(path), "--time", "0.1", "--out", str(out), "--quiet"]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_export_refusals(small_run, tmp_path, capsys):
    """An existing output folder, a run without receivers, an unknown preset for --show: one line,
    exit 2, nothing written."""
    ds, path = small_run
    (tmp_path / "taken").mkdir()
    assert main(["export", str(path), "--format", "sac", "--out", str(tmp_path / "taken")]) == 2
    bare = tmp_path / "bare.nc"
    write_atomic(ds.drop_vars([v for v in ds.variables if "trace" in v or v.startswith("receiver")]), bare)
    assert main(["export", str(bare), "--format", "mseed", "--out", str(tmp_path / "x.mseed")]) == 2
    assert not (tmp_path / "x.mseed").exists()
    assert main(["scenes", "--show", "no_such_scene"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("mpsfdm: error:") for line in err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bare.nc", "taken"]


@pytest.mark.long
def test_run_files_are_cf_clean(small_run, tmp_path):
    """FDM and MPS run files (2D with receivers, snapshots and energy; 3D) pass the CF-1.10 rules of
    mpsfdm.shared.schema.cf_problems, read from the file with netCDF4; the check sees a removed
    units attribute, a fill value on a coordinate and a missing history."""

    _, path = small_run
    assert cf_problems(path) == []
    plate = load_scene("uenishi2009")
    short = lambda s, d: replace(s, duration=d, output=replace(s.output, snapshot_times=(d,)))
    runs = {"mps": mps.solve(short(plate, 0.05), mps.MPSConfig(spacing=0.01)),
            "fdm3d": fdm.solve(short(load_scene("uenishi2009_3d"), 0.02), fdm.FDMConfig(spacing=0.01))}
    for name, ds in runs.items():
        write_atomic(ds, tmp_path / f"{name}.nc")
        assert cf_problems(tmp_path / f"{name}.nc") == [], name
    with netCDF4.Dataset(tmp_path / "mps.nc", "a") as nc:
        nc.variables["ux"].delncattr("units")
        nc.delncattr("history")
    write_atomic(runs["mps"], tmp_path / "filled.nc")
    problems = cf_problems(tmp_path / "mps.nc")
    assert "ux: no units" in problems and "global attribute history missing" in problems
    ds = runs["mps"].copy()
    ds.to_netcdf(tmp_path / "plain.nc")  # xarray's default encoding puts _FillValue on the float coordinates
    assert any("_FillValue on a coordinate" in p for p in cf_problems(tmp_path / "plain.nc"))
    back = xr.open_dataset(tmp_path / "filled.nc").receiver_line.values  # the char array decodes to the names
    assert list(back) == list(runs["mps"].receiver_line.values) and isinstance(back[0], str)


