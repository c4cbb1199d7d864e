"""FDM verification against exact solutions, conservation laws and the von Neumann limit."""
from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from compare.exact import lamb_misfits
from fdm import FDMConfig, FDMRun, solve, stable_dt
from fdm.grid import G
from scene import Boundaries, Boundary, ConfigError, Layer, Material, Output, PlaneWave, Receivers, SceneError, load_scene, paper_times


def _plane_wave_error(scene, h, order, courant, dtype="float64"):
    ds = solve(scene, FDMConfig(spacing=h, order=order, courant=courant, dtype=dtype))
    pw = scene.plane_waves[0]
    exact, _ = pw.profile(ds.x.values, float(ds.time[-1]), scene.material, scene.dim)
    var = "ux" if pw.component == "x" else "uz"
    field = ds[var].isel(time=-1).values
    return float(np.abs(field - exact).max() / pw.amplitude), ds


@pytest.mark.parametrize("order,expected", [(2, 2.0), (4, 4.0)])
def test_plane_wave_converges_at_design_order(order, expected):
    """Exact 1D solution u = f(x - cp t) between mirror walls: the max-norm error falls with the
    design order. For order 4 the Courant number shrinks with h so the O(dt^2) time error falls as
    h^4 too. Slope tolerance 0.15 (the fitted slopes are 1.98 and 4.01 on these grids; a first-order
    defect anywhere would give <= 1.5), plus a ceiling on the finest error. Regression pin: the
    ceilings 3e-3 and 5e-5 (measured 2.6e-3 and 3e-5); the slopes are theory."""
    scene = load_scene("plane_wave")
    hs = [0.02, 0.01, 0.005] if order == 2 else [0.02, 0.01, 0.005]
    errs = [_plane_wave_error(scene, h, order, 0.5 if order == 2 else 0.4 * h / 0.02)[0] for h in hs]
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert abs(slope - expected) < 0.15, (slope, errs)
    assert errs[-1] < (3e-3 if order == 2 else 5e-5)


def test_float32_costs_accuracy_only_near_its_rounding_floor():
    """The plane-wave problem in float32 and float64: the two solutions differ by ~1e-6 of the
    amplitude after 320-6400 steps (bound 5e-6), so at order 2 (error 2.6e-3) the float32 error is
    the float64 one within 0.1 %, while at order 4, h = 0.0025 (float64 error 1.6e-6) rounding is
    the floor: the float32 error is larger but below 3x. Regression pins, all: the bounds are
    measured values with margin, not derived from float32's epsilon."""
    scene = load_scene("plane_wave")
    for order, h, courant, ratio in ((2, 0.005, 0.5, (0.999, 1.001)), (4, 0.0025, 0.05, (1.0, 3.0))):
        (e64, d64), (e32, d32) = (_plane_wave_error(scene, h, order, courant, d) for d in ("float64", "float32"))
        diff = float(np.abs(d32.ux.isel(time=-1) - d64.ux.isel(time=-1)).max()) / scene.plane_waves[0].amplitude
        assert 1e-8 < diff < 5e-6, (order, diff)
        assert ratio[0] <= e32 / e64 <= ratio[1], (order, e32, e64)


@pytest.mark.parametrize("component,plane", [("x", "strain"), ("x", "stress"), ("z", "strain")])
def test_wave_speeds_match_theory(component, plane):
    """P speed sqrt((lam+2mu)/rho) in plane strain and sqrt(E/(rho (1-nu^2))) in plane stress, S
    speed sqrt(mu/rho): the best-fit shift of the numerical pulse (order 4, 50 points per pulse
    width) gives the speed within 0.05 % (the dispersion error at this resolution is ~1e-5). The
    S pulse (u_z, the FDM's shear initial state) runs in a strip 1.4 m tall and is measured on its
    mid-line, which the disturbance from the mirror planes (they force u_z = 0 there) reaches only
    after 0.7 m / cp = 0.6 s, later than the 0.48 s measured."""
    s = load_scene("plane_wave")
    s = replace(s, material=replace(s.material, plane=plane),
                plane_waves=(PlaneWave(x0=0.5, width=0.1, component=component),))
    m = s.material
    if component == "z":
        t_end = 0.3 / m.cs()
        s = replace(s, geometry=replace(s.geometry, Lz=1.4), duration=t_end, output=Output(snapshot_times=(t_end,)))
    _, ds = _plane_wave_error(s, 0.005, 4, 0.25)
    pw = s.plane_waves[0]
    t = float(ds.time[-1])
    field = ds["ux" if component == "x" else "uz"].isel(time=-1).sel(z=0.5 * s.geometry.Lz, method="nearest").values
    x = ds.x.values

    def misfit(c):
        return np.sum((field - pw.amplitude * np.exp(-((x - pw.x0 - c * t) / pw.width) ** 2)) ** 2)

    lam, mu = m.E * m.nu / ((1 + m.nu) * (1 - 2 * m.nu)), m.E / (2 * (1 + m.nu))
    theory = {"x": np.sqrt((lam + 2 * mu) / m.rho) if plane == "strain" else np.sqrt(m.E / (m.rho * (1 - m.nu ** 2))),
              "z": np.sqrt(mu / m.rho)}[component]
    assert theory == pytest.approx(m.cp(2) if component == "x" else m.cs(), rel=1e-12)
    fit = minimize_scalar(misfit, bounds=(0.5 * theory, 1.5 * theory), method="bounded",
                          options={"xatol": 1e-9}).x
    assert fit == pytest.approx(theory, rel=5e-4)


def test_paper_material_is_plane_strain():
    """The paper's plate is in plane strain: its snapshot times, dt = 0.5 l0/cp after 10, 30, ...,
    270 steps, match the published 0.043, 0.129, ..., 1.164 s to the printed millisecond (plane
    stress, cp 10 % lower, would put step 270 at 1.29 s)."""
    s = load_scene("uenishi2009")
    assert s.material.plane == "strain"
    published = (0.043, 0.129, 0.216, 0.302, 0.388, 0.474, 0.560, 0.646, 0.733, 1.164)
    np.testing.assert_allclose(paper_times(), published, atol=1.0e-3)
    lam, mu = 1000 * 0.3 / (1.3 * 0.4), 1000 / 2.6
    assert s.material.cp(2) == pytest.approx(np.sqrt((lam + 2 * mu) / 1000), rel=1e-12)


def test_energy_is_conserved_in_a_closed_free_plate():
    """After the smooth drive stops and the edge is released, the plate is closed and all-free:
    the leapfrog invariant 1/2 rho v^{n-1/2}.v^{n+1/2} + W(sigma^n) of the order-2 scheme stays
    constant to round-off (measured 1e-15 relative) through free edges and corners; order 4, whose
    boundary band breaks summation by parts, stays within 1 % (measured 0.4 %). The order-2 bound
    is theory (an exact discrete invariant); the order-4 1 % is a regression pin."""
    base = load_scene("closed_plate")
    scene = replace(base, duration=8.0)
    T = base.boundaries.left.wavelet.resolved_period(base.material.cp(2))
    for order, tol in ((2, 1e-11), (4, 1e-2)):
        ds = solve(scene, FDMConfig(spacing=0.01, order=order))
        E = (ds.kinetic_energy + ds.strain_energy).where(ds.energy_time > T + 0.02, drop=True).values
        assert E.size > 50 and E[0] > 0
        assert (E.max() - E.min()) / E.mean() < tol, order


def _growth(scene, order, factor, steps=600, spacing=0.01):
    cfg = FDMConfig(spacing=spacing, order=order, check_stability=False)
    cfg = replace(cfg, dt=factor * stable_dt(scene, cfg))
    run = FDMRun(scene, cfg)
    rng = np.random.default_rng(1)
    names = [n for n in run.F if n.startswith("v")]
    for name in names:
        run.F[name][:] = rng.standard_normal(run.F[name].shape)
    run.advance(50)
    a = max(np.abs(run.F[k]).max() for k in names)
    with np.errstate(all="ignore"):
        run.advance(steps)
    return max(np.abs(run.F[k]).max() for k in names) / a


@pytest.mark.parametrize("order", [2, 4])
def test_stability_limit(order):
    """Random velocities in the free-edged paper plate: at 0.99 of the documented dt (h/(cp sqrt(2)
    sum|c|)) the amplitude stays bounded (ratio < 2), at 1.01 the checkerboard mode grows (> 1e6
    in 600 steps; a 1 % overshoot gives growth ~e^{0.3} per step)."""
    s = load_scene("uenishi2009")
    s = replace(s, boundaries=replace(s.boundaries, left=Boundary("free")), receivers=Receivers(), output=Output())
    assert _growth(s, order, 0.99) < 2.0
    assert _growth(s, order, 1.01) > 1e6


@pytest.mark.parametrize("order", [2, 4])
def test_stability_limit_3d(order):
    """The same in a free 3D cube (0.3 m, h = 0.01 m, 31^3 points): bounded at 0.99 of
    h/(cp sqrt(3) sum|c|), growing > 1e6 in 600 steps at 1.01 (measured 1e66-1e67). The cube must
    be this large: its highest mode sits cos(pi/2N) below the Brillouin-zone corner, 1.5 % at
    N = 9, which would hide a 1 % overshoot. With sqrt(2) in place of sqrt(3) the 'limit' is 22 %
    too large and 0.99 of it blows up."""
    s = load_scene("uenishi2009_3d")
    free = Boundaries(left=Boundary("free"), right=Boundary("free"), bottom=Boundary("free"), top=Boundary("free"),
                      front=Boundary("free"), back=Boundary("free"))
    s = replace(s, geometry=replace(s.geometry, Lx=0.3, Ly=0.3, Lz=0.3), boundaries=free, receivers=Receivers(),
                output=Output())
    assert _growth(s, order, 0.99) < 2.0
    assert _growth(s, order, 1.01) > 1e6


def test_unstable_dt_is_refused():
    """The solver refuses a dt above the limit unless told otherwise."""
    with pytest.raises(ConfigError, match="config.dt"):
        solve(load_scene("uenishi2009"), FDMConfig(courant=0.75))


ABSORBING = Boundaries(left=Boundary("absorbing"), right=Boundary("absorbing"), bottom=Boundary("absorbing"),
                       top=Boundary("free"), front=Boundary("absorbing"), back=Boundary("fixed"))


@pytest.mark.parametrize("dim,order,absorbing", [(2, 2, False), (2, 4, False), (3, 2, False), (3, 4, False),
                                                 (2, 4, True), (3, 2, True), (2, 4, "layered"), (2, 2, "loaded"),
                                                 (2, 4, "loaded")])
def test_numba_kernels_match_numpy_twin(dim, order, absorbing):
    """Three steps of the numba kernels (updates and the edge rules of fdm/_edges.py) equal the
    numpy twin (fdm/_reference.py) to round-off on random fields (relative 1e-12): boundaries,
    bands, CPML strips (memory variables included), the per-point coefficients of a layered body,
    and a surface load on a free face (Lamb's scene, loaded while its wavelet is large)."""
    s = load_scene("uenishi2009" if dim == 2 else "uenishi2009_3d")
    if absorbing == "loaded":
        s = load_scene("lamb")
    if dim == 3:
        s = replace(s, geometry=replace(s.geometry, Lx=0.12, Ly=0.06, Lz=0.08), receivers=Receivers(), output=Output())
    if absorbing == "layered":
        s = replace(s, layers=(Layer("z", 0.0, 0.09, Material(2000.0, 1e4, 0.25)),))
    elif absorbing:
        b = ABSORBING if dim == 3 else replace(ABSORBING, front=None, back=None)
        s = replace(s, boundaries=b)
    cfg = FDMConfig(spacing=0.01 if dim == 2 else 0.02, order=order, courant=0.3, pml_width=5)
    if absorbing == "loaded":
        cfg = replace(cfg, spacing=0.05)
    runs = [FDMRun(s, cfg, backend=b) for b in ("numba", "numpy")]
    assert (runs[0].pml is not None) == (absorbing in (True, "loaded"))
    if absorbing == "loaded":
        f = s.forces[0]
        peak = 1.5 * f.wavelet.resolved_period(s.material.cp(2))  # the Ricker's centre
        for r in runs:
            assert r.loads
            r.n = int(round(peak / r.dt))
    rng = np.random.default_rng(2)
    for name in runs[0].F:
        a = rng.standard_normal(runs[0].F[name].shape)
        for r in runs:
            r.F[name][:] = a
    for _ in range(3):
        for r in runs:
            r.step()
    for name in runs[0].F:
        np.testing.assert_allclose(runs[0].F[name], runs[1].F[name], rtol=1e-12, atol=1e-12)
    if absorbing is True:
        for phase in ("velocity", "stress"):
            for t0, t1 in zip(runs[0].pml.terms[phase], runs[1].pml.terms[phase]):
                assert np.abs(t0.psi).max() > 0
                np.testing.assert_allclose(t0.psi, t1.psi, rtol=1e-12, atol=1e-12)


def test_3d_plane_wave_matches_exact_solution():
    """The 3D solver carries the exact plane P pulse between four mirror faces: order-2 max error
    at h = 0.02 m within 1.5x the 2D error (the solution is 1D, so both must agree). Regression
    pin: the 1.5x margin and the 0.06 ceiling are not derived."""
    s3 = load_scene("plane_wave_3d")
    s3 = replace(s3, geometry=replace(s3.geometry, Ly=0.04, Lz=0.04))
    e3, ds = _plane_wave_error(s3, 0.02, 2, 0.5)
    s2 = load_scene("plane_wave")
    e2, _ = _plane_wave_error(replace(s2, geometry=replace(s2.geometry, Lz=0.04)), 0.02, 2, 0.5 * np.sqrt(1.0))
    assert ds.ux.dims == ("time", "z", "y", "x")
    assert e3 < 1.5 * e2 + 1e-12 and e3 < 0.06


def test_driven_edge_reproduces_the_prescribed_displacement():
    """The driven edge's node displacement equals the wavelet value exactly (odd images about it)."""
    s = load_scene("uenishi2009")
    ds = solve(s, FDMConfig())
    g, _ = s.boundaries.left.wavelet.evaluate(ds.time.values, s.material.cp(2))
    np.testing.assert_allclose(ds.ux.isel(x=0).values, np.repeat(g[:, None], ds.sizes["z"], 1), atol=1e-15)


def _lamb_surface_misfits(h, order):
    """Relative L2 misfits of the three surface receivers (ux then uz) against the exact solution,
    with a CPML of fixed thickness 0.2 m (its cell count grows as h falls, so its reflections fall
    too; 20 cells at every h would leave a 0.2 % floor at h = 0.0025)."""
    m = lamb_misfits(solve(load_scene("lamb"), FDMConfig(spacing=h, order=order, courant=0.5, pml_width=round(0.2 / h))))
    return np.r_[m[:3], m[4:7]]


@pytest.mark.parametrize("order", [2, pytest.param(4, marks=pytest.mark.full)])
def test_lamb_problem_surface_traces_converge_at_second_order(order):
    """Lamb's problem: a 2 Hz Ricker line load on the free surface, applied as the normal traction
    s_zz = F/h on the surface stress plane (fdm.grid), CPML on the other three edges, against the
    discrete-wavenumber half-space solution (compare.exact, independent of the solvers, converged
    to < 1e-4). P, S, Rayleigh waves and CPML reflections are all inside the 2.6 s window. The
    worst surface-trace misfit falls at order >= 1.9 over h = 0.01, 0.005, 0.0025 m (measured 1.98
    at order 2 and 1.97 at order 4: the free-surface images are second order, and the order-4
    scheme falls back to order 2 next to the surface); at h = 0.0025 it is 0.24 % (order 2) and
    0.31 % (order 4), bound 0.4 %. The same load as a body force on the v_z node h/2 below the
    surface converges at order 1 and fails the slope. The slope bound is theory; the 0.4 % ceiling
    is a regression pin. Order 4 runs with make test-full (115 s); make test checks the order-4
    surface load on Lamb's block (tests/fdm/test_point_sources.py)."""
    hs = [0.01, 0.005, 0.0025]
    worst = [_lamb_surface_misfits(h, order).max() for h in hs]
    slope = np.polyfit(np.log(hs), np.log(worst), 1)[0]
    assert slope >= 1.9, (slope, worst)
    assert worst[-1] < 4e-3, worst


def test_a_force_on_a_free_face_is_a_surface_traction():
    """A point force on a free face sets s_nn = f_n F(t)/h on that face's stress plane (and takes
    the two-pass step); a force inside the body stays a body force; a tangential or corner load
    on a free face is refused."""
    s = load_scene("lamb")
    run = FDMRun(s, FDMConfig(spacing=0.02, pml_width=5))
    assert run.loads and not run.forces and not run.blocked
    run.advance(400)
    f = s.forces[0]
    g = run.grid
    T, _ = f.wavelet.evaluate(run.n * run.dt, s.material.cp(2))
    col = round(f.x / 0.02) + run.origin["x"] + 2
    assert run.F["szz"][G + g.n["z"] - 1, col] == pytest.approx(f.fz * float(T) / 0.02, rel=1e-12)
    buried = replace(s, forces=(replace(f, z=s.geometry.Lz - 0.1),))
    assert FDMRun(buried, FDMConfig(spacing=0.02, pml_width=5)).forces
    for bad in (replace(f, fx=0.5), replace(f, x=0.0, z=s.geometry.Lz)):
        free_box = replace(s, forces=(bad,), boundaries=Boundaries(left=Boundary("free"), right=Boundary("free"),
                                                                  bottom=Boundary("free"), top=Boundary("free")))
        with pytest.raises(SceneError, match="forces"):
            FDMRun(free_box, FDMConfig(spacing=0.02))


def test_cpml_reflections_are_small():
    """CPML (20 cells, R = 1e-4) against the same run in a domain large enough that nothing comes
    back in the window: the trace difference (the reflected energy) stays below 0.3 % of the peak
    (measured 0.07 %); the same box with rigid edges differs by 35 % or more, so the check bites.
    Regression pin: 0.3 % is a measured value with margin (the design R = 1e-4 is for normal
    incidence only, and the Rayleigh wave meets the CPML along the free surface)."""
    s = load_scene("lamb")
    shift_x, Lx_big, Lz_big = 2.0, 5.6, 3.0
    lift = Lz_big - s.geometry.Lz
    big = replace(s, geometry=replace(s.geometry, Lx=Lx_big, Lz=Lz_big),
                  forces=(replace(s.forces[0], x=s.forces[0].x + shift_x, z=Lz_big),),
                  receivers=Receivers(points=tuple((x + shift_x, z + lift) for x, z in s.receivers.points)),
                  boundaries=Boundaries(left=Boundary("fixed"), right=Boundary("fixed"), bottom=Boundary("fixed"),
                                        top=Boundary("free")))
    rigid = replace(s, boundaries=big.boundaries)
    cfg = FDMConfig(spacing=0.02, order=4, courant=0.5)
    ref, pml, box = solve(big, cfg), solve(s, cfg), solve(rigid, cfg)
    for var in ("trace_ux", "trace_uz"):
        peak = np.abs(ref[var].values).max()
        assert np.abs(pml[var].values - ref[var].values).max() < 3e-3 * peak
        assert np.abs(box[var].values - ref[var].values).max() > 0.3 * peak
    assert pml.attrs["pml_bytes"] > 0 and ref.attrs["pml_bytes"] == 0


def test_interface_reflection_and_transmission():
    """A P pulse meets a layer 10x stiffer (Layer x >= 1.2 m): the reflected and transmitted pulses
    have the amplitudes R = (Z1 - Z2)/(Z1 + Z2) = -0.519 and T = 2 Z1/(Z1 + Z2) = 0.481 of
    continuity of u and traction (Z = rho cp), within 0.1 % at h = 0.005 m; the whole field matches
    the exact piecewise solution with a max error falling at first order (0.038, 0.021, 0.011 at
    h = 0.01, 0.005, 0.0025: a node-aligned sharp interface with averaged staggered coefficients is
    first-order accurate, Graves 1996), slope 0.9 +- 0.15. R and T are theory; the slope's
    centre 0.9 and the 0.015 ceiling are regression pins of the measured errors."""
    base = load_scene("plane_wave")
    m = base.material
    stiff = Material(m.rho, 10 * m.E, m.nu)
    c1, c2, xi = m.cp(2), stiff.cp(2), 1.2
    ts = (xi - 0.5 + 0.3) / c1
    s = replace(base, geometry=replace(base.geometry, Lx=3.0), layers=(Layer("x", xi, 3.0, stiff),), duration=ts,
                output=Output(snapshot_times=(ts,)))
    Z1, Z2 = m.rho * c1, stiff.rho * c2
    R, T = (Z1 - Z2) / (Z1 + Z2), 2 * Z1 / (Z1 + Z2)
    pw = base.plane_waves[0]
    f = lambda x: pw.amplitude * np.exp(-((x - pw.x0) / pw.width) ** 2)
    errs, hs = [], [0.01, 0.005, 0.0025]
    for h in hs:
        ds = solve(s, FDMConfig(spacing=h, order=2, courant=0.5))
        x, t = ds.x.values, float(ds.time[-1])
        exact = np.where(x < xi, f(x - c1 * t) + R * f(2 * xi - x - c1 * t), T * f(xi + (x - xi) * c1 / c2 - c1 * t))
        u = ds.ux.isel(time=-1, z=0).values
        errs.append(np.abs(u - exact).max() / pw.amplitude)
        if h == 0.005:
            assert u[x < xi].min() / pw.amplitude == pytest.approx(R, rel=1e-3)
            assert u[x > xi].max() / pw.amplitude == pytest.approx(T, rel=1e-3)
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert abs(slope - 0.9) < 0.15 and errs[-1] < 0.015, errs
