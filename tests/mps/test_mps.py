"""MPS verification: invariances, conservation, dispersion, stability, 3D rotations, numpy twins."""
from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from stability_probe import noise_growth

from compare.speeds import line_phase_velocity, s0_dispersion
from fdm import FDMConfig
from fdm import solve as fdm_solve
from mps import MPSConfig, MPSRun, _kernels, _reference, solve, stable_dt
from mps._reference import build_bonds
from mps.bonds import lattice, lattice_bonds
from mps.dispersion import dynamical_matrix, phase_speeds
from mps.patch import uniform_strain_response
from mps.timestep import _omega_max, _omega_max_numeric, lattice_bound_holds
from scene import Boundaries, Boundary, Geometry, Layer, Material, Output, Receivers, Scene, load_scene

MAT = load_scene("uenishi2009").material


def free_block(dim=2, Lx=0.1, Lz=0.06, Ly=0.05, duration=1.0, **kw):
    b = Boundaries(front=Boundary() if dim == 3 else None, back=Boundary() if dim == 3 else None)
    return Scene(name="block", material=MAT, geometry=Geometry(Lx=Lx, Lz=Lz, Ly=Ly if dim == 3 else None),
                 duration=duration, boundaries=b, **kw)


def _rotate(run, angle, axis=(0, 1, 0)):
    c = run.x0.mean(0)
    if run.dim == 2:
        R = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        run.pos[:] = c + (run.x0 - c) @ R.T
        run.theta[:] = angle
    else:
        rot = Rotation.from_rotvec(angle * np.asarray(axis, float))
        run.pos[:] = c + rot.apply(run.x0 - c)
        run.quat[:] = rot.as_quat()  # scipy order (x, y, z, w) = the paper's (qx, qy, qz, s)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("angle", [0.0, 1e-3, 0.7, 2.5])
def test_rigid_motion_gives_no_force(dim, angle):
    """A rigid translation plus a rotation by `angle` (small and large) gives zero pressure, force
    and torque on every particle, edges and corners included (round-off: 1e-9 of the force a
    strain of 1e-3 would give)."""
    run = MPSRun(free_block(dim), MPSConfig(spacing=0.01))
    _rotate(run, angle, axis=(0.3, 0.5, 0.81) / np.linalg.norm((0.3, 0.5, 0.81)))
    run.pos += 0.37
    run.accelerations()
    scale = 1e-3 * MAT.mu / (MAT.rho * 0.01)
    assert np.abs(run.acc).max() < 1e-9 * scale
    assert np.abs(run.alpha).max() < 1e-9 * scale / 0.01
    assert np.abs(run.p).max() < 1e-9 * MAT.mu


def _momenta(run):
    m, I = run.mass, run.inertia
    P = m * run.vel.sum(0)
    if run.dim == 2:
        L = m * np.sum(run.pos[:, 0] * run.vel[:, 1] - run.pos[:, 1] * run.vel[:, 0]) + I * run.omega.sum()
    else:
        L = m * np.cross(run.pos, run.vel).sum(0) + I * run.omega.sum(0)
    return P, L


@pytest.mark.parametrize("dim", [2, 3])
def test_momentum_is_conserved_in_a_free_body(dim):
    """Random initial velocities in a free block: total linear momentum stays at its value and
    angular momentum (orbital + spin) drifts only at the O(dt) rate of symplectic Euler's
    staggering; both to 1e-10 of the momentum scale for linear, 1e-6 for angular, over 200 steps.
    With the printed p_j the linear momentum is not conserved (Newton's third law fails)."""
    run = MPSRun(free_block(dim), MPSConfig(spacing=0.01))
    rng = np.random.default_rng(0)
    run.vel[:] = 1e-5 * rng.standard_normal(run.vel.shape)
    P0, L0 = _momenta(run)
    for _ in range(200):
        run.step()
    P1, L1 = _momenta(run)
    scale = run.mass * 1e-5 * np.sqrt(len(run.x0))
    assert np.abs(P1 - P0).max() < 1e-10 * scale
    assert np.abs(np.asarray(L1) - np.asarray(L0)).max() < 1e-6 * scale * 0.1
    lit = MPSRun(free_block(dim), MPSConfig(spacing=0.01, pressure="pj"))
    lit.vel[:] = run.vel * 0 + 1e-5 * np.random.default_rng(0).standard_normal(lit.vel.shape)
    Pa, _ = _momenta(lit)
    for _ in range(200):
        lit.step()
    Pb, _ = _momenta(lit)
    assert np.abs(Pb - Pa).max() > 1e-3 * scale


@pytest.mark.parametrize("dim", [2, 3])
def test_phase_speeds_approach_continuum_at_second_order(dim):
    """P and S phase speeds from the linearised lattice equations at 8, 16, 32, 64 particles per
    wavelength along x: errors fall as (kh)^2 (fitted slope 2 +- 0.1) and at 64 ppw are below
    0.11 % (P) and 0.02 % (S), matching cp and cs of the continuum (Navier limit of p_ij)."""
    ppw = np.array([8, 16, 32, 64])
    l0 = 0.01
    lam = MAT.lam(dim)
    errs = []
    direction = (1, 0) if dim == 2 else (1, 0, 0)
    for n in ppw:
        cP, cS = phase_speeds(2 * np.pi / (n * l0), direction, dim, 2.1, l0, MAT.rho, lam, MAT.mu)
        errs.append((abs(cP / MAT.cp(dim) - 1), abs(cS / MAT.cs() - 1)))
    errs = np.array(errs)
    for col, ceiling in ((0, 1.1e-3), (1, 2e-4)):
        slope = -np.polyfit(np.log(ppw), np.log(errs[:, col]), 1)[0]
        assert abs(slope - 2) < 0.1
        assert errs[-1, col] < ceiling


def test_printed_pj_doubles_lambda():
    """The printed p_j gives cp^2 = (2 lam + 2 mu)/rho in the long-wave limit (derivation in
    mps.dispersion): at 256 ppw within 0.01 %."""
    cP, _ = phase_speeds(2 * np.pi / 2.56, (1, 0), 2, 2.1, 0.01, MAT.rho, MAT.lam(2), MAT.mu, literal_pj=True)
    assert cP == pytest.approx(np.sqrt((2 * MAT.lam(2) + 2 * MAT.mu) / MAT.rho), rel=1e-4)


@pytest.mark.parametrize("dim", [2, 3])
def test_kernels_match_the_linearised_analysis(dim):
    """The numba kernels' acceleration for a small plane wave on a large block equals the
    dispersion matrix M(k) of mps.dispersion at an interior particle (relative 1e-6: the
    nonlinear terms are O(amplitude) = 1e-7)."""
    L = 0.2 if dim == 2 else 0.1
    run = MPSRun(free_block(dim, Lx=L, Lz=L, Ly=L), MPSConfig(spacing=0.01))
    k = np.array([2 * np.pi / 0.13, 2 * np.pi / 0.29] + ([2 * np.pi / 0.17] if dim == 3 else []))
    rng = np.random.default_rng(3)
    nrot = 1 if dim == 2 else 3
    q = rng.standard_normal(dim + nrot) * 1e-7
    M = dynamical_matrix(k if dim == 2 else k, dim, 2.1, 0.01, MAT.rho, MAT.lam(dim), MAT.mu)
    phase = np.exp(1j * run.x0 @ k)
    run.pos[:] = run.x0 + np.real(phase[:, None] * q[:dim])
    if dim == 2:
        run.theta[:] = np.real(phase * q[2])
    else:
        run.quat[:] = Rotation.from_rotvec(np.real(phase[:, None] * q[3:])).as_quat()
    run.accelerations()
    c = int(np.argmin(np.linalg.norm(run.x0 - run.x0.mean(0), axis=1)))
    expect = np.real(phase[c] * (M @ q))
    got = np.concatenate([run.acc[c], np.atleast_1d(run.alpha[c])])
    np.testing.assert_allclose(got, expect, rtol=1e-5, atol=1e-6 * np.abs(expect).max())


@pytest.mark.parametrize("nu", [0.3, 0.49])
def test_stability_limit(nu):
    """Random velocities in the free paper plate: bounded at 0.99 of stable_dt, growing > 1e6 in
    400 steps at 1.02. At nu = 0.3 the limit is the rotational mode's 2/omega_max (interior
    analysis); at nu = 0.49 free-surface modes are 5.4 % faster than any interior mode and the
    block power iteration inside stable_dt sets it (with the interior value alone the plate grows
    at 0.99: the stability study found that)."""
    s = load_scene("uenishi2009")
    s = replace(s, material=replace(s.material, nu=nu), boundaries=replace(s.boundaries, left=Boundary("free")),
                receivers=Receivers(), output=Output())
    out = noise_growth(s, MPSConfig(spacing=0.01), (0.99, 1.02), spin=True)
    assert out[0.99] < 5 and out[1.02] > 1e6
    if nu == 0.3:
        assert stable_dt(s, MPSConfig()) * MAT.cs() / 0.01 == pytest.approx(2 / np.sqrt(24), rel=1e-6)


@pytest.mark.parametrize("layout", ["node", "cell"])
@pytest.mark.parametrize("pressure", ["pij", "pj"])
def test_the_lattice_bound_alone_is_the_limit_where_stable_dt_skips_the_block(layout, pressure):
    """Where stable_dt leaves out the free block's power iteration (mps.timestep.lattice_bound_holds:
    the paper scheme with the interior n0 at re = 2.1, nu <= 0.45), the block's highest mode lies
    below the lattice's Brillouin-zone bound, at nu from 0 to 0.45 on both layouts and pressures;
    at nu = 0.49 (p_ij) or with each particle's own n0 it does not, so there the block runs."""
    for nu in (0.0, 0.15, 0.3, 0.4, 0.45):
        m = Material(1000.0, 1000.0, nu)
        assert lattice_bound_holds(nu, MPSConfig(layout=layout, pressure=pressure))
        lattice = _omega_max(2, 2.1, 0.01, m.rho, m.lam(2), m.mu, pressure == "pj")
        assert _omega_max_numeric(m, 0.01, 2.1, "paper", "global", 1.0, pressure=pressure, layout=layout) < lattice
    m = Material(1000.0, 1000.0, 0.49)
    faster = [_omega_max_numeric(m, 0.01, 2.1, "paper", "global", 1.0, pressure="pij", layout=layout),
              _omega_max_numeric(Material(1000.0, 1000.0, 0.3), 0.01, 2.1, "paper", "local", 1.0, pressure=pressure,
                                 layout=layout)]
    lattices = [_omega_max(2, 2.1, 0.01, m.rho, m.lam(2), m.mu, False),
                _omega_max(2, 2.1, 0.01, 1000.0, Material(1000.0, 1000.0, 0.3).lam(2), MAT.mu, pressure == "pj")]
    assert all(f > lat for f, lat in zip(faster, lattices))
    assert not lattice_bound_holds(0.49, MPSConfig()) and not lattice_bound_holds(0.3, MPSConfig(n0="local"))


def test_energy_stays_bounded_in_a_closed_free_plate():
    """Closed all-free plate after the smooth drive is released, 1e4 steps: the energy of the
    p_ij model (bond potential + V p^2/(2 lam) + kinetic) oscillates by < 6 % (symplectic Euler
    evaluates kinetic and potential energy half a step apart, an O(dt) offset: measured 4.4 % at
    Courant 0.5), and the means of the first and last quarter differ by < 0.5 % (no secular drift).
    Regression pins: 6 % and 0.5 % are measured values with margin; only the absence of a secular
    drift is theory (symplectic Euler)."""
    s = load_scene("closed_plate")
    cfg = MPSConfig(spacing=0.01)
    dt = 0.5 * 0.01 / MAT.cp(2)
    s = replace(s, duration=10000 * dt, output=Output(energy=True, energy_interval=100 * dt))
    ds = solve(s, cfg)
    T = s.boundaries.left.wavelet.resolved_period(MAT.cp(2))
    E = (ds.kinetic_energy + ds.strain_energy).where(ds.energy_time > T + 0.05, drop=True).values
    assert ds.attrs["n_steps"] >= 10000
    assert (E.max() - E.min()) / E.mean() < 6e-2
    q = len(E) // 4
    assert abs(E[-q:].mean() - E[:q].mean()) / E.mean() < 5e-3


def test_rotation_matrix_and_quaternion_product_match_scipy():
    """Eq. 7 equals scipy's rotation matrix, and eq. 21 composes rotations as scipy's q' * q."""
    rng = np.random.default_rng(5)
    q = Rotation.random(50, random_state=1).as_quat()
    R = np.zeros((50, 9))
    _kernels.rotation_matrices(q, R)
    np.testing.assert_allclose(R.reshape(-1, 3, 3), Rotation.from_quat(q).as_matrix(), atol=1e-14)
    omega = rng.standard_normal((50, 3))
    dt = 0.3
    pos, vel, quat = np.zeros((50, 3)), np.zeros((50, 3)), q.copy()
    _kernels.advance_3d(pos, vel, quat, omega, np.zeros((50, 3)), np.zeros((50, 3)), dt)
    expect = (Rotation.from_rotvec(omega * dt) * Rotation.from_quat(q)).as_matrix()
    np.testing.assert_allclose(Rotation.from_quat(quat).as_matrix(), expect, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(quat, axis=1), 1.0, atol=1e-14)
    np.testing.assert_allclose(_reference.quaternion_step(q, omega, dt) @ np.diag([1, 1, 1, 1]),
                               quat * np.sign(quat[:, 3:] * _reference.quaternion_step(q, omega, dt)[:, 3:]), atol=1e-12)


def _paper_coefficients(dim, l0, re, E, nu, rho, n_particles):
    """The coefficients of eqs. 10, 13 and 17 from the paper's definitions, independently of the
    solver: n0 (eq. 11) summed over the infinite lattice's neighbours within re, lam and mu from
    E and nu (plane strain in 2D), m = rho l0^d and I = m l0^2/6 (the paper's square/cube)."""
    offsets = np.array(np.meshgrid(*[np.arange(-3, 4)] * dim)).reshape(dim, -1).T * l0
    r = np.linalg.norm(offsets, axis=1)
    n0 = np.sum(np.where((r > 0) & (r < re), re / np.where(r > 0, r, 1.0) - 1.0, 0.0))
    lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    m = rho * l0 ** dim
    coef_a = 2 * dim / (rho * n0)                  # eq. 13
    ones = np.ones(n_particles)
    return -lam * dim / n0 * ones, coef_a * ones, coef_a * mu * m / (m * l0 ** 2 / 6) * ones, mu


@pytest.mark.parametrize("dim, path", [(2, "stencil"), (2, "csr"), (3, "stencil"), (3, "csr")])
def test_kernels_match_all_pairs_numpy_twin(dim, path):
    """Pressure, acceleration, angular acceleration and bond energy of the numba kernels (2D: the
    lattice-stencil passes, mps._stencil, and the CSR ones, in 2D and 3D) equal the dense all-pairs numpy twin to
    round-off on a randomly deformed and rotated block. The twin's coefficients (n0, lam, mu, rho,
    the inertia) come from the paper's formulas (`_paper_coefficients`), not from the solver, so a
    wrong coefficient fails here."""
    run = MPSRun(free_block(dim, Lx=0.06, Lz=0.05, Ly=0.04), MPSConfig(spacing=0.01))
    assert run.stencil is not None
    if path == "csr":
        run.stencil = None
    rng = np.random.default_rng(6)
    run.pos += 1e-3 * rng.standard_normal(run.pos.shape)
    if dim == 2:
        run.theta[:] = 0.1 * rng.standard_normal(len(run.theta))
        state = run.theta
    else:
        run.quat[:] = Rotation.from_rotvec(0.1 * rng.standard_normal((len(run.x0), 3))).as_quat()
        state = run.quat
    run.accelerations()
    re = 2.1 * 0.01
    coef_p, coef_a, coef_r, mu = _paper_coefficients(dim, 0.01, re, 1000.0, 0.3, 1000.0, len(run.x0))
    f = getattr(_reference, f"pressure_{dim}d")
    p = f(run.pos, state, run.x0, re, coef_p)
    acc, alpha = getattr(_reference, f"force_{dim}d")(run.pos, state, p, run.x0, re, coef_a, coef_r, 2 * mu, False)
    np.testing.assert_allclose(run.p, p, rtol=1e-10, atol=1e-12 * np.abs(p).max())
    np.testing.assert_allclose(run.acc, acc, rtol=1e-10, atol=1e-12 * np.abs(acc).max())
    np.testing.assert_allclose(run.alpha, alpha, rtol=1e-10, atol=1e-12 * np.abs(alpha).max())
    b = run.bonds
    if dim == 2:
        _kernels.half_angles(run.theta, run.half)  # the stencil path keeps its own frame, not these
        bond = _kernels.bond_energy_2d(run.pos, run.half, b.indptr, b.indices, run.r0, run.dist, run.w, run.coef_a,
                                       run.kb, run.ks)
    else:
        _kernels.rotation_matrices(run.quat, run.R)
        bond = _kernels.bond_energy_3d(run.pos, run.R, b.indptr, b.indices, run.r0, run.dist, run.w, run.coef_a,
                                       run.kb, run.ks)
    twin = getattr(_reference, f"bond_energy_{dim}d")(run.pos, state, run.x0, re, coef_a)
    assert bond == pytest.approx(twin, rel=1e-10)


def test_paper_run_writes_the_shared_schema():
    """The paper's MPS run: 20 x 101 particles (100 free columns + the driven one), 270 steps,
    the same variables and coordinates as the FDM file; the driven column follows the drive."""
    s = load_scene("uenishi2009")
    ds = solve(s, MPSConfig())
    assert ds.attrs["n_steps"] == 270 and ds.sizes["z"] == 20 and ds.sizes["x"] == 101
    for v in ("ux", "uz", "trace_rotation", "trace_ux", "kinetic_energy"):
        assert v in ds and "units" in ds[v].attrs
    g, _ = s.boundaries.left.wavelet.evaluate(ds.time.values, MAT.cp(2))
    np.testing.assert_allclose(ds.ux.isel(x=0).values, np.repeat(g[:, None], 20, 1), atol=1e-15)


def _s0_speed_errors(ds, freqs):
    m = MAT
    mid = (ds.receiver_line == "middle").values
    dt = float(ds.trace_time[1] - ds.trace_time[0])
    c = line_phase_velocity(ds.trace_ux.values[mid], ds.receiver_x.values[mid], dt, freqs)
    return c / s0_dispersion(freqs, 0.19, m.cp(2), m.cs()) - 1


def test_guided_wave_travels_at_the_rayleigh_lamb_s0_speed():
    """The 0.19 m plate carries the S0 Lamb mode; its phase velocity at 1.6, 1.8, 2.0 Hz (the band of
    the 3-cycle burst, c = 0.96-1.01 m/s, dispersive: c_plate = 1.048, cR = 0.575) is measured along
    the mid-line at x = 1-2 m and compared with the Rayleigh-Lamb root (compare.speeds, scipy brentq).
    The measurement itself is checked on the order-4 FDM (converged: h = 0.01 and 0.005 agree to
    3e-4): within 0.5 % (measured 0.25 %). The paper's MPS scheme is slower, by 0.8-2.1 % at
    h = 0.01 (its free surfaces are too soft; see the mps-variants study): tolerance 3 %, and it must
    be slower than S0 at 1.8 and 2.0 Hz by > 1 %, a finding this test pins down. Regression pins,
    all three bounds: 0.5 % is the line measurement's floor (measured 0.25 %), not a derived
    bound; 3 % and the > 1 % slowdown pin the MPS measurement."""
    s = load_scene("plate_s0")
    freqs = np.array([1.6, 1.8, 2.0])
    fdm_err = _s0_speed_errors(fdm_solve(s, FDMConfig(spacing=0.01, order=4)), freqs)
    assert np.abs(fdm_err).max() < 5e-3, fdm_err
    mps_err = _s0_speed_errors(solve(s, MPSConfig(spacing=0.01)), freqs)
    assert np.abs(mps_err).max() < 3e-2, mps_err
    assert mps_err[1:].max() < -1e-2, mps_err


def test_uniform_strain_patch_check_of_the_paper_scheme():
    """Static patch check (mps.patch): under u = eps x the paper's scheme sees the exact volumetric
    strain in the interior (1e-10) and zero force from 2 re in; on a free edge and at a corner, for isotropic
    eps = e I, it sees e (d / n0) sum_j w over the neighbours that exist, i.e. the fraction
    n_i / n0 of the strain, which an independent count over the lattice offsets gives
    (half-disk: 0.676, quarter-disk: 0.426 at re = 2.1): the free-surface strain deficit of the
    paper, in its static form. With per-particle n0_i that ratio becomes 1 for isotropic strain."""
    s = load_scene("uenishi2009")
    eps = 1e-4 * np.eye(2)
    ds = uniform_strain_response(s, MPSConfig(), eps)
    interior = ~ds.on_boundary.values
    interior[1, :] = interior[-2, :] = False  # rows one in miss the neighbours at 2 l0
    interior[:, 1] = interior[:, -2] = False
    np.testing.assert_allclose(ds.volumetric_ratio.values[interior], 1.0, atol=1e-10)
    # the force uses neighbours' pressures, so it is exact from 2 re (5 rows) in
    assert ds.acceleration_norm.values[5:-5, 5:-5].max() < 1e-8
    assert ds.acceleration_norm.values[1:-1, 1:-1].max() > 1e-3  # ...and not nearer the edges
    r = np.arange(-2, 3)
    a, b = np.meshgrid(r, r, indexing="ij")
    d = np.hypot(a, b)
    w = np.where((d > 0) & (d < 2.1), 2.1 / np.where(d > 0, d, 1) - 1, 0)
    half, quarter = w[b <= 0].sum() / w.sum(), w[(a <= 0) & (b <= 0)].sum() / w.sum()
    assert float(ds.volumetric_ratio.isel(z=-1, x=50)) == pytest.approx(half, rel=1e-10)
    assert float(ds.volumetric_ratio.isel(z=-1, x=-1)) == pytest.approx(quarter, rel=1e-10)
    local = uniform_strain_response(s, MPSConfig(n0="local"), eps)
    np.testing.assert_allclose(local.volumetric_ratio.values, 1.0, atol=1e-10)


def test_layered_body_conserves_momentum_and_energy():
    """A free plate whose lower half is 10x stiffer and 2x denser (scene layers): with per-particle
    lam, rho and harmonic-mean bond moduli the pair forces stay equal and opposite, so linear
    momentum is constant to 1e-10 of its scale over 300 steps, and the energy (kinetic + strain)
    stays within 6 % with no drift over steps 300-3000 (the one-material bounds; the first steps of
    white noise carry the O(omega dt) offset of symplectic Euler's energy at its largest).
    Momentum is theory (equal and opposite pair forces); the 6 % is a regression pin."""
    s = replace(load_scene("uenishi2009"), layers=(Layer("z", 0.0, 0.09, Material(2000.0, 1e4, 0.3)),),
                boundaries=Boundaries(), receivers=Receivers(), output=Output(energy=True, energy_interval=0.0))
    run = MPSRun(s, MPSConfig())
    rng = np.random.default_rng(7)
    run.vel[:] = 1e-5 * rng.standard_normal(run.vel.shape)
    P0 = np.sum(run.mass_i[:, None] * run.vel, 0)
    E = []
    for n in range(3000):
        run.step()
        if n == 299:
            P1 = np.sum(run.mass_i[:, None] * run.vel, 0)
        if n >= 300 and n % 30 == 0:  # after the white noise has spread over the modes
            run.pressures()
            E.append(sum(run.energy()))
    assert np.abs(P1 - P0).max() < 1e-10 * run.mass * 1e-5 * np.sqrt(len(run.x0))
    E = np.array(E)
    assert (E.max() - E.min()) / E.mean() < 6e-2
    q = len(E) // 4
    assert abs(E[-q:].mean() - E[:q].mean()) / E.mean() < 5e-3


@pytest.mark.parametrize("axes,n", [(("z", "x"), {"z": 7, "x": 13}), (("z", "y", "x"), {"z": 5, "y": 6, "x": 7})])
@pytest.mark.parametrize("re", [1.5, 2.1, 3.0])
def test_lattice_bonds_equal_a_kdtree_search(axes, n, re):
    """The offset-based neighbour build (mps.bonds.lattice_bonds, numba) gives exactly the bonds of
    scipy's cKDTree search (mps._reference.build_bonds): the same CSR rows in the same order, and
    bitwise-equal r0, |r0| and weights; at re = 3 the pairs exactly 3 l0 apart stay out (r < re)."""
    a = lattice_bonds(n, 0.01, axes, re)
    b = build_bonds(lattice(n, 0.01, axes), re * 0.01)
    for name in ("indptr", "indices", "r0", "dist", "w"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def test_float32_costs_a_small_part_of_the_discretisation_error():
    """The smooth-drive paper plate at l0 = 0.01 m in float32 and float64 (the lattice passes
    accumulate in the state's dtype): the displacement fields differ by 0.1-1 % (L2, all
    snapshots), where the float64 run's own discretisation error at this spacing is 27 % (layouts
    study, node layout), so float32 costs under 4 % of the error budget. Regression pin: the band is
    the measured 0.57 % with margin; the lower bound shows that float32 really ran."""
    scene = load_scene("uenishi2009_smooth")
    a, b = (solve(scene, MPSConfig(spacing=0.01, dtype=d)) for d in ("float64", "float32"))
    assert b.attrs["dtype"] == "float32"
    for v in ("ux", "uz"):
        diff = float(np.linalg.norm(b[v].values - a[v].values) / np.linalg.norm(a[v].values))
        assert 1e-3 < diff < 1e-2, (v, diff)
