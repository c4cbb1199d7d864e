"""The studies' own measurements on inputs with known answers: time to a target error, the
stability criterion and its bisected limit."""
import json

import numpy as np
import pytest
import xarray as xr

import fdm
from mps.config import MPSConfig
from mps.strip import s0_phase_speed
from mps.timestep import stable_dt
from mpsfdm.shared.cf import cf_problems
from scene import load_scene
from studies import common, convergence, lamb, speed_error, stability, strips
from studies.common import LSMPS_COURANT, save_result, scene_cost
from studies.reproducibility import compare_results, main
from studies.speed_error import time_to_target


def test_time_to_target_measured_and_extrapolated():
    """Errors 0.2, 0.05, 0.0125 at costs 1, 8, 64 (cost ~ error^-1.5): 10 % lies between the first
    two runs, so it is their log-log interpolation, (0.1/0.2)^-1.5 = 2.828 (not flagged); 20 % is
    the coarsest run's own cost; 1 % lies beyond the finest run, so it is the log-log extrapolation
    along the last segment, 64 (0.01/0.0125)^-1.5 = 89.44, flagged; a run that stops improving gives
    no extrapolation."""
    e, c = np.array([0.2, 0.05, 0.0125]), np.array([1.0, 8.0, 64.0])
    cost, flag = time_to_target(e, c, 0.10)
    assert not flag and cost == pytest.approx(0.5 ** -1.5, rel=1e-12)
    assert time_to_target(e, c, 0.2) == (1.0, False)
    cost, flag = time_to_target(e, c, 0.01)
    assert flag and cost == pytest.approx(64 * 0.8 ** -1.5, rel=1e-12)
    cost, flag = time_to_target(np.array([0.2, 0.05, 0.06]), c, 0.01)
    assert np.isnan(cost) and not flag


def test_bisected_limit_brackets_a_known_threshold(monkeypatch):
    """With a growth that is unstable exactly above a threshold (1.0413, 2.3, 0.3 and 40 generated
    ones in 0.2-3 x the limit), the map's bracket (map_bracket over the full mode's factors) is the
    map's own neighbours of the threshold, and the bisection from it returns a factor above the
    threshold and within the stated resolution of it, without probing a factor the map ran, in no
    more probes than halving the bracket to that width takes (plus one per doubling above the map)."""
    facs = stability.FACTORS["full"]
    res = stability.RESOLUTION["full"]
    for threshold in (1.0413, 2.3, 0.3, *np.random.default_rng(1).uniform(0.2, 3.0, 40)):
        probes = []
        fake = lambda s, nu, f, steps, th=threshold: probes.append(f) or (np.inf if f > th else 0.0)
        monkeypatch.setattr(stability, "_growth", fake)
        lo, hi = stability.map_bracket(facs, np.array([fake("fdm", 0.3, f, 10) for f in facs]))
        above = [f for f in facs if f > threshold]
        assert (lo, hi) == ((max([f for f in facs if f <= threshold], default=0.0), min(above)) if above else (max(facs), None))
        probes.clear()
        lim = stability.measured_limit("fdm", 0.3, 10, res, lo, hi)
        assert threshold < lim <= threshold + res + 1e-12
        doublings = 0 if hi is not None else np.ceil(np.log2(threshold / lo))
        width = hi - lo if hi is not None else lo * 2 ** (doublings - 1)
        assert len(probes) <= doublings + np.ceil(np.log2(width / res)) and not set(probes) & set(facs), probes


def test_growth_criterion_separates_the_fdm_limit():
    """The study's criterion on the FDM plate, whose limit is sharp (tests/fdm/test_fdm.py): at 0.99 of
    the documented dt the growth over the second half of 400 steps is below the mark, at 1.01 it
    is far above it, the same seeded noise in both."""
    assert stability._growth("fdm", 0.3, 0.99, 400) < stability.GROWTH_LIMIT
    assert stability._growth("fdm", 0.3, 1.01, 400) > 10 * stability.GROWTH_LIMIT


def test_growth_criterion_separates_the_3d_fdm_limit(monkeypatch):
    """The 3D rows' map runs on the 3D box (11 x 6 x 6 nodes at 0.01 m, every face free), and there
    the FDM's documented 3D limit is the limit: stable at 0.99 of it, far above the mark at 1.05 over
    400 steps (at 1.01 the one growing mode of so small a box needs more steps than that)."""
    built = []
    monkeypatch.setattr(fdm, "Run", lambda scene, cfg, make=fdm.Run: built.append(scene) or make(scene, cfg))
    assert stability._growth("fdm 3D", 0.3, 0.99, 400) < stability.GROWTH_LIMIT
    assert stability._growth("fdm 3D", 0.3, 1.05, 400) > 10 * stability.GROWTH_LIMIT
    g = built[0].geometry
    assert (g.Lx, g.Lz, g.Ly) == (0.1, 0.05, stability.DEPTH_3D) and all(b.kind == "free" for _, b in built[0].edges())


def test_the_3d_bodies_are_the_2d_scenes_extruded():
    """extruded: the 2D scene as a body `depth` deep with free (or absorbing) front and back faces,
    its forces and receivers (points and lines) on the mid-plane y = depth / 2."""
    s = stability.extruded(load_scene("lamb_block"), 0.4, "absorbing")
    assert s.dim == 3 and s.geometry.Ly == 0.4 and s.boundaries.front.kind == s.boundaries.back.kind == "absorbing"
    assert all(f.y == 0.2 for f in s.forces) and all(p[2] == 0.2 for p in s.receivers.coordinates())
    plate = stability.extruded(load_scene("uenishi2009"), 0.05)
    assert plate.boundaries.front.kind == "free" and {p[2] for p in plate.receivers.coordinates()} == {0.025}


def _fake_results(folder, cost, verdict):
    sizes = {"speed_error": {"cpu_time_s": (("run",), cost), "time_to_target_s": (("run",), 2 * cost)},
             "paper": {"shows_head_wave": (("run",), [1, 0]), "too_little_focusing": (("run",), [verdict, 0])},
             "stability": {"stable": (("nu",), [1, 1]), "measured_limit": (("nu",), [1.003, 1.002])},
             "mps_variants": {"focus_shortfall": (("variant",), [0.3, 0.1]), "s0_worst_error": (("variant",), [0.02, 0.005])}}
    for study, data in sizes.items():
        (folder / study).mkdir(parents=True)
        xr.Dataset(data).to_netcdf(folder / study / "result.nc")


def test_reproducibility_compares_costs_and_verdicts(tmp_path):
    """Cost ratios are B/A over the runs longer than 0.3 s, and one differing verdict makes the
    command fail."""
    _fake_results(tmp_path / "a", np.array([0.1, 1.0, 10.0]), 1)
    _fake_results(tmp_path / "b", np.array([0.5, 1.1, 9.0]), 1)
    _fake_results(tmp_path / "c", np.array([0.1, 1.0, 10.0]), 0)
    r = compare_results(tmp_path / "a", tmp_path / "b")
    assert r["cost_ratio"] == pytest.approx((0.9, 1.0, 1.1))
    assert r["target_ratio"] == pytest.approx((0.9, 5.0))
    assert all(r["verdicts_equal"].values())
    assert main([str(tmp_path / "a"), str(tmp_path / "b")]) == 0
    assert main([str(tmp_path / "a"), str(tmp_path / "c")]) == 1


def test_a_saturated_blow_up_is_not_read_as_stable():
    """MPS at nu = 0.2 and 1.2 x its limit blows up within the first half of 800 steps and then
    saturates (large rotations), so its second half alone grows < 10x; the criterion's first-half
    term still marks it unstable (regression case: the quick stability map once read it stable)."""
    assert stability._growth("mps", 0.2, 1.2, 800) > stability.GROWTH_LIMIT


def test_study_results_are_written_cf_clean(tmp_path):
    """save_result gives a study's result.nc the CF-1.10 global attributes, describes the shared
    coordinates (scheme, spacing, ...) and the time axis, and writes no fill value on coordinates;
    a variable the study left undescribed is reported by the checker."""

    ds = xr.Dataset({"error": (("scheme", "spacing"), np.ones((2, 3)), {"units": "1", "long_name": "relative error"}),
                     "trace": (("time",), np.zeros(4), {"units": "m", "long_name": "a trace"})},
                    coords={"scheme": ["a", "b"], "spacing": [0.01, 0.005, 0.0025], "time": np.arange(4.0)})
    ds.time.attrs.update(units="s", long_name="time")
    path = save_result(ds.copy(), tmp_path, "demo")
    assert cf_problems(path) == []
    ds["bare"] = ("scheme", [1.0, 2.0])
    assert "bare: no units" in cf_problems(save_result(ds, tmp_path, "demo2"))


def test_a_half_models_cost_counts_twice():
    """studies.common.scene_cost prices a run of the scene's upper half (its key names the model) at
    twice its loop CPU, and any other run at its own; a file without a key is a whole run."""
    half = xr.Dataset(attrs={"cpu_time_s": 1.5, "study_key": json.dumps(["mps", "uenishi2009", {}, {}, "upper half", "t"])})
    whole = xr.Dataset(attrs={"cpu_time_s": 1.5, "study_key": json.dumps(["mps", "uenishi2009", {}, {}, "t"])})
    assert scene_cost(half) == 3.0 and scene_cost(whole) == 1.5
    assert scene_cost(xr.Dataset(attrs={"cpu_time_s": 2.0})) == 2.0


def test_a_quarter_models_cost_counts_four_times():
    """A 3D run of the scene's quarter (its key names both halves, scene.symmetry.PLANE_NAMES) is
    priced at four times its loop CPU, the whole slab having four times its points."""
    quarter = xr.Dataset(attrs={"cpu_time_s": 1.5, "study_key": json.dumps(
        ["fdm", "uenishi2009_3d_smooth", {}, {}, "upper half", "back half", "t"])})
    assert scene_cost(quarter) == 6.0


def test_strip_speeds_are_solved_once_per_inputs(tmp_path, monkeypatch):
    """studies.strips.strip_speeds: the S0 strip speeds equal mps.strip.s0_phase_speed's; the same
    node strip asked as the layouts study asks (layout named) and as the error budget does (the
    default layout, a numpy spacing) is solved once and read back equal; another layout or spacing
    is solved anew."""
    m = load_scene("plate_s0").material
    calls = []
    monkeypatch.setattr(strips, "s0_phase_speed", lambda *a: calls.append(a) or s0_phase_speed(*a))
    freqs = np.array(common.S0_FREQUENCIES)
    first = strips.strip_speeds(tmp_path, m, MPSConfig(spacing=0.02, layout="node"), 11, freqs)
    again = strips.strip_speeds(tmp_path, m, MPSConfig(spacing=float(np.float64(0.02))), 11, freqs)
    np.testing.assert_array_equal(first, again)
    np.testing.assert_allclose(first, s0_phase_speed(m, MPSConfig(spacing=0.02), 11, freqs), rtol=1e-14)
    assert len(calls) == 1
    strips.strip_speeds(tmp_path, m, MPSConfig(spacing=0.02, layout="cell"), 11, freqs)  # same rows, other layout
    strips.strip_speeds(tmp_path, m, MPSConfig(spacing=0.025), 9, freqs)
    assert len(calls) == 3 and len(list((tmp_path / "runs" / "strips").glob("*.nc"))) == 3
    for f in (tmp_path / "runs" / "strips").glob("*.nc"):  # a damaged file is solved again, not a stop
        f.write_bytes(f.read_bytes()[:40])
    np.testing.assert_array_equal(strips.strip_speeds(tmp_path, m, MPSConfig(spacing=0.02), 11, freqs), first)
    assert len(calls) == 4


def test_a_refused_poissons_ratio_is_not_modelled_in_the_map():
    """Where the scheme refuses the Poisson's ratio (lsmps in 3D at 0.49, mps.modes.corner_mode_zeta), the
    map's growth is NaN (not modelled) rather than a blow-up or a crash; at 0.3 it is a number."""
    assert np.isnan(stability._growth("mps lsmps 3D", 0.49, 1.0, 10))
    assert np.isfinite(stability._growth("mps lsmps 3D", 0.3, 1.0, 10))


def test_a_missed_cost_target_names_what_bounds_it(tmp_path):
    """speed_error.miss_bounds on a constructed ladder of known costs and errors (second-order
    errors, FDM o2 and MPS lsmps on Lamb's half block, target 5x): the particle runs cost 6x the
    FDM's at every spacing with the same error, so the cost at equal spacing alone exceeds the
    target, stated with the 6x and 1x ranges; with a 2x error and 3x cost, the two together. The
    numbers come from the ladder, not through the code under test."""
    h = np.array([0.0125, 0.00625, 0.003125])
    for cost_ratio, err_ratio, why in ((6.0, 1.0, "alone exceeds"), (3.0, 2.0, "together exceed")):
        err = np.stack([0.5 * (h / 0.0125) ** 2, 0.5 * err_ratio * (h / 0.0125) ** 2])
        cpu = np.stack([(0.0125 / h) ** 3, cost_ratio * (0.0125 / h) ** 3])
        conv = xr.Dataset({"error": (("scene", "scheme", "spacing"), err[None]),
                           **{v: (("scene", "scheme", "spacing"), cpu[None]) for v in speed_error.COSTS.values()}},
                          coords={"scene": ["lamb_half_block"], "scheme": ["FDM o2", "MPS lsmps"], "spacing": h,
                                  "solver": ("scheme", ["fdm", "mps"])})
        (tmp_path / "convergence").mkdir(exist_ok=True)
        conv.to_netcdf(tmp_path / "convergence" / "result.nc")
        (said,) = speed_error.miss_bounds(speed_error.compute(tmp_path))
        assert f"costs {cost_ratio:.2g}-{cost_ratio:.2g}x the FDM o2's" in said, said
        assert f"error is {err_ratio:.2g}-{err_ratio:.2g}x" in said and why in said, said


def test_lsmps_priced_runs_keep_inside_their_stable_step():
    """The convergence and Lamb studies run lsmps at LSMPS_COURANT (0.7) where they price it
    against the FDM: on every scene and layout they run it on, that step is at most 0.85 of the
    damped stable limit mps.timestep.stable_dt gives at the coarsest spacing (in 2D 0.70 of 1.00,
    in 3D 0.82 of 0.86), so no run rests on the limit's last digits; and each such job asks for it."""
    jobs = [j for j in convergence.runs("full") + lamb.runs("full") if j.config.get("scheme") == "lsmps"]
    assert jobs and all(j.config["courant"] == LSMPS_COURANT for j in jobs)
    for name in sorted({j.scene for j in jobs}):
        sc = load_scene(name)
        h = max(j.config["spacing"] for j in jobs if j.scene == name)
        limit = stable_dt(sc, MPSConfig(spacing=h, scheme="lsmps")) * sc.fastest_cp() / h
        assert LSMPS_COURANT <= 0.85 * limit, (name, limit)


def test_each_methods_time_step_is_stated_from_its_runs(tmp_path):
    """speed_error's text states each scheme's time step over its stable limit as the range of its
    runs' step_fraction (a constructed ladder: FDM o2 at 0.71 throughout, lsmps at 0.70 and 0.82)."""
    h = np.array([0.01, 0.005])
    frac = np.array([[0.71, 0.71], [0.70, 0.82]])
    conv = xr.Dataset({"error": (("scene", "scheme", "spacing"), np.full((1, 2, 2), 0.05)),
                       "step_fraction": (("scene", "scheme", "spacing"), frac[None]),
                       **{v: (("scene", "scheme", "spacing"), np.ones((1, 2, 2))) for v in speed_error.COSTS.values()}},
                      coords={"scene": ["plate_s0"], "scheme": ["FDM o2", "MPS lsmps"], "spacing": h,
                              "solver": ("scheme", ["fdm", "mps"])})
    (tmp_path / "convergence").mkdir()
    conv.to_netcdf(tmp_path / "convergence" / "result.nc")
    assert speed_error.step_fractions(speed_error.compute(tmp_path)) == ["FDM o2 0.71", "MPS lsmps 0.70-0.82"]
