"""compare/ on synthetic data with known answers: norms, picks, speeds, strain deficits, focusing, energy drift."""

import numpy as np
import pytest
import xarray as xr

from compare import energy_drift, envelope_pick, error_norms, head_wave_picks, head_wave_time
from compare.focusing import focusing
from compare.norms import common_points, energy_norm_error, sub_grid, trace_error, window_error
from compare.picks import first_lobe_lag, peak_pick
from compare.speeds import line_group_velocity, line_phase_velocity, rayleigh_lamb_symmetric, s0_dispersion, s0_group_velocity
from compare.strain import boundary_deficit
from mpsfdm.shared.schema import SchemaError, build_dataset
from scene import load_scene, to_json

SCENE = load_scene("uenishi2009")
MAT = SCENE.material
H = 0.01


def synthetic_run(ux, uz, solver="fdm", scene=SCENE, times=(0.1, 0.2), traces=None, trace_time=None, extra_traces=None):
    """A shared-schema Dataset on the paper plate's nodes (20 x 101) holding given fields; `traces`
    serve as ux and uz traces unless `extra_traces` ({name: traces}) overrides them."""
    z, x = np.arange(20) * H, np.arange(101) * H
    Z, X = np.meshgrid(z, x, indexing="ij")
    snaps = {"ux": np.array([ux(X, Z, t) for t in times]), "uz": np.array([uz(X, Z, t) for t in times])}
    receivers = None
    if traces is not None:
        receivers = {"coords": {"receiver_x": np.linspace(0.1, 0.9, len(traces)), "receiver_z": np.full(len(traces), 0.18)},
                     "line": ["top_1"] * len(traces), "time": trace_time,
                     "traces": {"ux": traces, "uz": traces, **(extra_traces or {})}}
    return build_dataset(solver, to_json(scene), "{}", {"z": z, "x": x}, np.array(times), snaps, receivers, None,
                         {"dt": 0.004, "n_steps": 100, "wall_time_s": 0.0, "spacing": H})


def wave(X, Z, t):
    return 1e-4 * np.sin(2 * np.pi * (X - t)) * np.cos(np.pi * Z / 0.19)


# ---- norms --------------------------------------------------------------------------------------
def test_norms_are_zero_against_itself_and_scale_exactly():
    """A run against itself gives 0 in every norm; a run equal to (1 + d) times the reference gives
    exactly d in the relative L2, max and energy norms (all are homogeneous of degree 1)."""
    ref = synthetic_run(wave, lambda X, Z, t: 0.5 * wave(Z, X, t))
    for v in error_norms(ref, ref).data_vars:
        assert float(np.abs(error_norms(ref, ref)[v]).max()) == 0.0
    assert float(energy_norm_error(ref, ref).max()) == 0.0
    d = 0.037
    run = synthetic_run(lambda *a: (1 + d) * wave(*a), lambda X, Z, t: (1 + d) * 0.5 * wave(Z, X, t), solver="mps")
    e = error_norms(run, ref)
    for v in ("l2_ux", "l2_uz", "l2_u", "max_ux", "max_magnitude"):
        np.testing.assert_allclose(e[v].values, d, rtol=1e-10)
    np.testing.assert_allclose(energy_norm_error(run, ref).values, d, rtol=1e-10)
    assert window_error(run, ref) == pytest.approx(d, rel=1e-10)
    assert window_error(ref, ref) == 0.0
    # the window norm pools the snapshots: 1 + d at one time and 1 - 2d at the other give
    # sqrt((d^2 |u1|^2 + 4 d^2 |u2|^2) / (|u1|^2 + |u2|^2)), not a mean of per-time errors
    t1, t2 = 0.1, 0.2
    scale = lambda t: 1 + d if t == t1 else 1 - 2 * d
    mixed = synthetic_run(lambda X, Z, t: scale(t) * wave(X, Z, t), lambda X, Z, t: scale(t) * 0.5 * wave(Z, X, t))
    n1, n2 = (sum(float((c.sel(time=t) ** 2).sum()) for c in (ref.ux, ref.uz)) for t in (t1, t2))
    assert window_error(mixed, ref) == pytest.approx(np.sqrt((d ** 2 * n1 + 4 * d ** 2 * n2) / (n1 + n2)), rel=1e-10)


def _grid_run(h, nz, nx, z0=0.0, x0=0.0, times=(0.1, 0.2)):
    """A shared-schema run of ux = wave, uz = wave(Z, X) on nz x nx nodes of spacing h from (z0, x0)."""
    z, x = z0 + np.arange(nz) * h, x0 + np.arange(nx) * h
    Z, X = np.meshgrid(z, x, indexing="ij")
    snaps = {"ux": np.array([wave(X, Z, t) for t in times]), "uz": np.array([wave(Z, X, t) for t in times])}
    return build_dataset("fdm", to_json(SCENE), "{}", {"z": z, "x": x}, np.array(times), snaps, None, None,
                         {"dt": 0.004, "n_steps": 100, "wall_time_s": 0.0, "spacing": h})


def test_a_finer_grid_is_read_at_the_coarser_grids_nodes():
    """common_points on a finer grid whose nodes hold the coarser one's (h/2, h/4, and a finer grid
    reaching past the coarse one on both sides) gives the field at the coarse nodes exactly, as
    linear interpolation would, at the snapshot times both hold (the finer run has one more); a
    finer grid offset by a third of its spacing (no common nodes) is interpolated, as xarray.interp
    gives it. An off-by-one in the nodes' start, or a stride of one, fails it (seen)."""
    coarse = _grid_run(H, 20, 101)
    for fine in (_grid_run(H / 2, 39, 201, times=(0.1, 0.15, 0.2)), _grid_run(H / 4, 77, 401),
                 _grid_run(H / 2, 43, 205, z0=-2 * H / 2, x0=-2 * H / 2)):
        for var in ("ux", "uz"):
            c, f = common_points(coarse, fine, var)
            assert f.shape == c.shape and list(f.time.values) == [0.1, 0.2]
            np.testing.assert_allclose(f.values, c.values, rtol=0, atol=1e-15)
    shifted = _grid_run(H / 2, 38, 200, z0=H / 6, x0=H / 6)
    assert sub_grid(shifted.x.values, coarse.x.values) is None
    c, f = common_points(coarse, shifted, "ux")
    interior = {"z": coarse.z[1:-1], "x": coarse.x[1:-1]}
    np.testing.assert_allclose(f.sel(interior).values, shifted.ux.interp(interior).values, rtol=0, atol=1e-18)
    assert window_error(_grid_run(H / 4, 77, 401), coarse) == 0.0


def test_energy_norm_sees_a_gradient_error_that_l2_underweights():
    """A short-wavelength perturbation (k = 20 pi / m, 1 % of the field's amplitude) is a ~1 % L2
    error but a several times larger energy-norm error. The expected energy-norm error comes from the
    analytic strains integrated on a fine grid (W = (lam/2 + mu) exx^2 + mu/2 (dux/dz)^2 for
    uz = 0); it matches within 10 % (the central differences see the perturbation with 10 points
    per wavelength, which lowers its strain by sin(kh)/kh = 0.94)."""
    A, Lz, kp = 1e-4, 0.19, 20 * np.pi
    ref = synthetic_run(wave, lambda X, Z, t: 0 * X)
    run = synthetic_run(lambda X, Z, t: wave(X, Z, t) + 0.01 * A * np.sin(kp * X) * np.cos(np.pi * Z / Lz),
                        lambda X, Z, t: 0 * X)
    l2 = float(error_norms(run, ref).l2_ux.mean())
    en = energy_norm_error(run, ref).values
    x, z = np.linspace(0, 1, 4001), np.linspace(0, Lz, 801)
    X, Z = np.meshgrid(x, z, indexing="ij")
    lam, mu = MAT.lam(2), MAT.mu

    def energy(dudx, dudz):
        return np.trapezoid(np.trapezoid((lam / 2 + mu) * dudx ** 2 + mu / 2 * dudz ** 2, z, axis=1), x)

    e_pert = energy(0.01 * A * kp * np.cos(kp * X) * np.cos(np.pi * Z / Lz),
                    -0.01 * A * np.pi / Lz * np.sin(kp * X) * np.sin(np.pi * Z / Lz))
    for t, e in zip((0.1, 0.2), en):
        e_ref = energy(A * 2 * np.pi * np.cos(2 * np.pi * (X - t)) * np.cos(np.pi * Z / Lz),
                       -A * np.pi / Lz * np.sin(2 * np.pi * (X - t)) * np.sin(np.pi * Z / Lz))
        assert e == pytest.approx(np.sqrt(e_pert / e_ref), rel=0.1)
    assert 0.005 < l2 < 0.015 and en.min() > 3 * l2


def test_different_scenes_and_missing_variables_are_refused():
    """Runs of different scenes (nu differs) and runs without a compared variable are refused
    with a SchemaError naming the problem."""
    other = load_scene("uenishi2009", {"material.nu": 0.25})
    a = synthetic_run(wave, wave)
    b = synthetic_run(wave, wave, scene=other)
    with pytest.raises(SchemaError, match="different scenes"):
        error_norms(a, b)
    with pytest.raises(SchemaError, match="trace_ux"):
        trace_error(a, a)


def test_trace_error_on_shifted_traces():
    """Receiver-trace misfit: a sine against the cosine (a quarter-period shift) over whole periods
    has relative L2 misfit ||sin - cos|| / ||cos|| = sqrt(1 / (1/2)) = sqrt(2)."""
    t = np.linspace(0, 4, 4001)
    base = np.sin(2 * np.pi * t)[None, :].repeat(3, 0)
    shifted = np.cos(2 * np.pi * t)[None, :].repeat(3, 0)
    a = synthetic_run(wave, wave, traces=base, trace_time=t)
    b = synthetic_run(wave, wave, traces=shifted, trace_time=t)
    np.testing.assert_allclose(trace_error(a, b).values, np.sqrt(2), rtol=1e-3)
    assert float(trace_error(a, a).max()) == 0.0


# ---- picks --------------------------------------------------------------------------------------
def test_envelope_pick_recovers_known_onsets_and_shifts():
    """A Gaussian-windowed 8 Hz burst exp(-((t - tc)/s)^2) sin(2 pi f t), sampled every 2 ms like
    the plate's receivers: its envelope first reaches 10 % of the peak at tc - s sqrt(ln 10); the
    pick equals that within half a sample (measured 0.08 samples), so a picker one sample late
    fails; moving the burst by one carrier period plus a quarter sample (0.1255 s) moves the pick
    by the same amount within half a sample. (The picker's envelope is clamped at 1.5 x the
    running max of |trace| to cut the transform's leakage ahead of an arrival; on a burst this
    short that clamp makes the pick late by up to 7.6 samples at other carrier phases, a known
    bias stated in compare.picks.)"""
    dt = 0.002
    t = np.arange(0, 2, dt)
    s, f = 0.08, 8.0

    def burst(tc):
        return np.exp(-((t - tc) / s) ** 2) * np.sin(2 * np.pi * f * t)

    p0, p1 = envelope_pick(burst(0.7), t), envelope_pick(burst(0.7 + 0.1255), t)
    assert p0 == pytest.approx(0.7 - s * np.sqrt(np.log(10)), abs=0.5 * dt)
    assert p1 - p0 == pytest.approx(0.1255, abs=0.5 * dt)
    assert np.isnan(envelope_pick(np.zeros_like(t), t))


def test_first_lobe_lag_of_a_known_lobe():
    """A trace zero until t0 and then sin(2 pi f (t - t0)): its first lobe peaks a quarter period
    after t0, off the sample grid; the lag from t0 equals 1/(4f) within 2 % of a sample (the
    parabolic refinement; without it the error reaches half a sample). Small wiggles below half
    the lobe's height before the peak are passed over."""
    dt, f, t0 = 0.002, 3.0, 0.4013
    t = np.arange(0, 2, dt)
    x = np.where(t > t0, np.sin(2 * np.pi * f * (t - t0)), 0.0)
    assert first_lobe_lag(x, t, t0, t0 + 1 / f) == pytest.approx(1 / (4 * f), abs=0.02 * dt)
    wiggle = x + np.where((t > t0) & (t < t0 + 0.02), 0.05 * np.sin(2 * np.pi * 200 * (t - t0)), 0.0)
    assert first_lobe_lag(wiggle, t, t0, t0 + 1 / f) == pytest.approx(1 / (4 * f), abs=0.02 * dt)
    assert np.isnan(first_lobe_lag(x, t, np.nan, 1.0))


def test_peak_pick_of_known_pulses():
    """peak_pick finds the largest |value| inside its window only, exactly for a parabolic peak
    between samples, and to 2e-4 of a sample and 1e-5 in value for a Gaussian 20 samples wide
    (the parabola's own error there is 7e-5 of a sample); a window with under three samples
    gives NaN."""
    t = np.arange(0.0, 1.0, 0.01)
    parabola = np.where(np.abs(t - 0.4237) < 0.02, 2.0 - ((t - 0.4237) / 0.01) ** 2, 0.0)
    tp, vp = peak_pick(parabola, t, 0.3, 0.5)
    assert tp == pytest.approx(0.4237, abs=1e-12) and vp == pytest.approx(2.0, abs=1e-12)
    gauss = -3.0 * np.exp(-((t - 0.6153) / 0.2) ** 2) + 5.0 * np.exp(-((t - 0.1) / 0.02) ** 2)
    tg, vg = peak_pick(gauss, t, 0.4, 0.9)  # the larger pulse at 0.1 s lies outside the window
    assert tg == pytest.approx(0.6153, abs=2e-6) and vg == pytest.approx(-3.0, rel=1e-5)
    assert np.isnan(peak_pick(gauss, t, 0.5, 0.51)[0])


def test_head_wave_amplitude_is_windowed_around_the_arrivals():
    """Synthetic top_1 line (d = 0.01 m): ux = eps (x - 0.5) q(t) gives du_x/dx = eps q(t) exactly,
    a bump at 0.5 s inside every P window of the receivers with x/cp near it; the curl carries a
    head pulse of amplitude a at each receiver's head-wave time and a late event 10 a one drive
    period W after it, outside the window [t_h - W/4, t_h + W/2]. The ratio must be a / (eps max q),
    not the whole record's 10 a / (eps max q)."""
    cp, cs = MAT.cp(2), MAT.cs()
    t = np.arange(0, 3, 0.002)
    n = 81
    xs = np.linspace(0.1, 0.9, n)
    W = SCENE.boundaries.left.wavelet.resolved_period(cp)
    eps, a = 1e-3, 2e-4
    q = np.exp(-((t - 0.5) / 0.03) ** 2)
    ux = eps * (xs[:, None] - 0.5) * q[None, :]
    th = head_wave_time(xs, 0.01, cp, cs)[:, None]
    pulse = lambda tc, w: np.exp(-((t[None, :] - tc) / w) ** 2)
    curl = a * pulse(th + 0.05, 0.02) + 10 * a * pulse(th + W, 0.02)
    run = synthetic_run(wave, wave, traces=ux, trace_time=t, extra_traces={"curl": curl})
    hw = head_wave_picks(run, "top_1")
    assert float(hw.amplitude_ratio) == pytest.approx(a / eps, rel=1e-3)


def test_focusing_of_a_known_field():
    """A field with |u| = 1 on the mid-plane row and 0.5 on the faces for x >= 0.7 m, and 3 on
    the mid-plane further left: peak 1, mid/face ratio 2 (the left part is outside the region);
    a run without a snapshot at the asked time is refused."""
    mid = 10  # z = 0.10 m, the row nearest Lz/2 = 0.095 m on the 20-row plate

    def ux(X, Z, t):
        rows = np.rint(Z / H).astype(int)
        right = X >= 0.7 - 1e-9
        return np.where(rows == mid, np.where(right, 1.0, 3.0), np.where((rows == 0) | (rows == 19), 0.5, 0.1))

    run = synthetic_run(ux, lambda X, Z, t: 0 * X, times=(0.5, 1.164))
    f = focusing(run)
    assert float(f.peak) == 1.0 and float(f.ratio) == pytest.approx(2.0, rel=1e-12)
    assert float(f.surface_peak) == 0.5
    with pytest.raises(SchemaError, match="no snapshot"):
        focusing(synthetic_run(ux, lambda X, Z, t: 0 * X, times=(0.5, 1.0)))


@pytest.mark.parametrize("larger", ["top", "bottom"])
def test_the_focusing_face_peak_is_the_larger_of_the_two_faces(larger):
    """A field with |u| = 0.8 on one face and 0.4 on the other (mid-plane 1.0, x >= 0.7 m): the
    face peak is 0.8 whichever face carries it, so the ratio is 1.25 (a measure that read one
    face only would give 2.5 for one of the two cases)."""
    mid = 10
    face = {"top": 19, "bottom": 0}[larger]

    def ux(X, Z, t):
        rows = np.rint(Z / H).astype(int)
        return np.where(rows == mid, 1.0, np.where(rows == face, 0.8, np.where((rows == 0) | (rows == 19), 0.4, 0.1)))

    f = focusing(synthetic_run(ux, lambda X, Z, t: 0 * X, times=(0.5, 1.164)))
    assert float(f.surface_peak) == 0.8 and float(f.ratio) == pytest.approx(1.25, rel=1e-12)


def test_head_wave_time_equals_the_ray_path_time():
    """t = x/cp + d cos(theta_c)/cs equals the ray time along the surface at cp to x - d tan(theta_c)
    and then down to depth d along the critical ray at cs (Snell: sin theta_c = cs/cp)."""
    cp, cs = MAT.cp(2), MAT.cs()
    th = np.arcsin(cs / cp)
    x, d = np.array([0.4, 0.7, 0.9]), 0.05
    ray = (x - d * np.tan(th)) / cp + d / (np.cos(th) * cs)
    np.testing.assert_allclose(head_wave_time(x, d, cp, cs), ray, rtol=1e-12)


# ---- strains --------------------------------------------------------------------------------------
def test_boundary_deficit_of_an_analytic_field():
    """Reference ux = a x (uniform exx = a); run ux = a x (1 - c (z - zm)^2 / zm^2), exact for the
    second-order difference operator, so the deficit at each row is known in closed form:
    1 - sqrt(sum_x (exx^2 + 2 exz^2)) / sqrt(sum_x a^2) with exx = a (1 - c s^2), exz = -a c x s/zm.
    Matches to 1e-10 on every face row, in the interior (rows 4-15 together) and at the corners."""
    a, c, zm = 1e-3, 0.2, 0.095
    ref = synthetic_run(lambda X, Z, t: a * X, lambda X, Z, t: 0 * X)
    run = synthetic_run(lambda X, Z, t: a * X * (1 - c * (Z - zm) ** 2 / zm ** 2), lambda X, Z, t: 0 * X)
    dfc = boundary_deficit(run, ref, rows=3)
    x = np.arange(101) * H
    for face in ("bottom", "top"):
        for k in range(4):
            z = k * H if face == "bottom" else 0.19 - k * H
            sn = (z - zm) / zm
            exx, exz = a * (1 - c * sn ** 2), -a * c * x * sn / zm
            expected = 1 - np.sqrt(np.sum(exx ** 2 + 2 * exz ** 2)) / np.sqrt(101 * a ** 2)
            assert float(dfc.deficit.sel(face=face, row=k)) == pytest.approx(expected, abs=1e-10)
    z = np.arange(4, 16) * H
    sn = ((z - zm) / zm)[:, None]
    exx, exz = a * (1 - c * sn ** 2), -a * c * x[None, :] * sn / zm
    expected = 1 - np.sqrt(np.sum(exx ** 2 + 2 * exz ** 2) / (12 * 101 * a ** 2))
    assert float(dfc.interior_deficit) == pytest.approx(expected, abs=1e-10)
    sn = (0.19 - zm) / zm  # top and bottom corners at x = 1 m (|s| = 1 on both faces)
    corner = 1 - np.sqrt((a * (1 - c)) ** 2 + 2 * (a * c * 1.0 / zm) ** 2) / a
    np.testing.assert_allclose(dfc.corner_deficit.values, corner, atol=1e-10)


# ---- speeds -------------------------------------------------------------------------------------
def test_s0_dispersion_limits_and_root():
    """S0 starts at the plate speed 2 cs sqrt(1 - cs^2/cp^2) = sqrt(E/(rho (1 - nu^2))) (plane strain)
    and tends to the Rayleigh speed at short wavelength; every returned c is a root of the
    Rayleigh-Lamb function in the original tan form."""
    cp, cs = MAT.cp(2), MAT.cs()
    f = np.array([1e-3, 0.5, 1.8, 4.0, 40.0])
    c = s0_dispersion(f, 0.19, cp, cs)
    assert c[0] == pytest.approx(np.sqrt(MAT.E / (MAT.rho * (1 - MAT.nu ** 2))), rel=1e-6)
    assert c[-1] == pytest.approx(MAT.cR(), rel=1e-4)
    assert np.all(np.diff(c) < 0)
    for fi, ci in zip(f[1:4], c[1:4]):
        w, b = 2 * np.pi * fi, 0.095
        k = w / ci
        p = np.sqrt(complex((w / cp) ** 2 - k ** 2))
        q = np.sqrt(complex((w / cs) ** 2 - k ** 2))
        lhs = np.tan(q * b) / np.tan(p * b)
        rhs = -4 * k ** 2 * p * q / (q ** 2 - k ** 2) ** 2
        assert abs(lhs - rhs) < 1e-8 * abs(rhs)
        assert abs(rayleigh_lamb_symmetric(ci, fi, 0.19, cp, cs)) < 1e-9


def test_known_dispersion_is_recovered_from_synthetic_traces():
    """Traces synthesised from a known dispersion curve (the S0 curve, a Gaussian band around
    1.8 Hz, the continuum of frequencies sampled every 0.01 Hz) along a 1 m line: the phase velocity
    comes back within 0.1 % and the group velocity within 1 % of d omega / d k (its central
    difference over f (1 -+ 5 %) has a truncation error of 0.7 % at 2 Hz, where S0 bends most)."""
    cp, cs = MAT.cp(2), MAT.cs()
    t = np.arange(0, 12, 0.005)
    x = np.linspace(1.0, 2.0, 11)
    fs = np.linspace(0.8, 3.0, 221)
    cs0 = s0_dispersion(fs, 0.19, cp, cs)
    amp = np.exp(-((fs - 1.8) / 0.35) ** 2)
    k = 2 * np.pi * fs / cs0
    tr = np.sum(amp[None, None, :] * np.cos(2 * np.pi * fs[None, None, :] * (t[None, :, None] - 3.0)
                                            - k[None, None, :] * x[:, None, None]), axis=2)
    freqs = np.array([1.6, 1.8, 2.0])
    c = line_phase_velocity(tr, x, 0.005, freqs)
    np.testing.assert_allclose(c, s0_dispersion(freqs, 0.19, cp, cs), rtol=1e-3)
    cg = np.array([line_group_velocity(tr, x, 0.005, f) for f in freqs])
    np.testing.assert_allclose(cg, s0_group_velocity(freqs, 0.19, cp, cs), rtol=1e-2)


def test_energy_drift_of_a_known_history():
    """energy_drift = (E_last - E_first)/E_first over the times after `after`."""
    ds = xr.Dataset({"kinetic_energy": ("energy_time", [1.0, 2.0, 1.0, 1.5]),
                     "strain_energy": ("energy_time", [1.0, 0.0, 1.0, 0.7])},
                    coords={"energy_time": [0.0, 1.0, 2.0, 3.0]})
    assert energy_drift(ds, after=0.5) == pytest.approx((2.2 - 2.0) / 2.0)


# ---- on real runs and the CLI -------------------------------------------------------------------






