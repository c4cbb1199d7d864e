"""The remedy schemes of mps/ ("corrected", "tlsph") beside the paper's: patch tests, invariance,
momentum, speeds, energy and stability, each against an independent reference."""
from dataclasses import replace

import numpy as np
import pytest
from stability_probe import noise_growth

from mps import MPSConfig, MPSRun, solve
from mps.patch import measured_phase_speeds, uniform_strain_response
from scene import Boundary, Crack, Output, Receivers, load_scene

PLATE = load_scene("uenishi2009")
MAT = PLATE.material
REMEDIES = ("corrected", "tlsph")
STRAINS = (1e-4 * np.eye(2), np.array([[1e-4, 0.0], [0.0, 0.0]]), np.array([[2e-5, 7e-5], [7e-5, -4e-5]]))


@pytest.mark.parametrize("scheme", REMEDIES)
def test_patch_test_exact_strain_everywhere(scheme):
    """Uniform strains (isotropic, uniaxial, general): both remedies see the exact volumetric
    strain at EVERY particle, edges and corners included (1e-9 of |eps|; the paper's scheme sees
    68 % on an edge and 43 % at a corner; TLSPH measures the Green-Lagrange strain, whose trace for
    u = eps x is tr(eps) + |eps|^2/2), the net force vanishes on every particle from 2 re in (1e-8 of
    lam |eps| l0), and the forces of the whole body sum to zero (momentum; 1e-10)."""
    for eps in STRAINS:
        ds = uniform_strain_response(PLATE, MPSConfig(scheme=scheme), eps)
        exact = np.trace(eps) + (0.5 * np.sum(eps ** 2) if scheme == "tlsph" else 0.0)
        np.testing.assert_allclose(ds.volumetric_strain.values, exact, rtol=0, atol=1e-9 * np.abs(eps).max())
        assert ds.acceleration_norm.values[5:-5, 5:-5].max() < 1e-8
        for c in ("x", "z"):
            assert abs(float(ds[f"acceleration_{c}"].sum())) < 1e-10 * ds.sizes["x"] * ds.sizes["z"]


def test_tlsph_deformation_gradient_is_exact_under_uniform_strain():
    """TLSPH's corrected kernel gradient reproduces F = I + eps at every particle to round-off."""
    eps = STRAINS[2]
    run = MPSRun(replace(PLATE, boundaries=replace(PLATE.boundaries, left=Boundary("free"))), MPSConfig(scheme="tlsph"))
    run.pos[:] = run.x0 + run.x0 @ eps.T
    run.accelerations()
    np.testing.assert_allclose(run.scheme.F, np.tile((np.eye(2) + eps).ravel(), (len(run.x0), 1)), atol=1e-12)


@pytest.mark.parametrize("scheme", REMEDIES)
@pytest.mark.parametrize("angle", [1e-3, 0.7, 2.5])
def test_rigid_motion_gives_no_force(scheme, angle):
    """A rigid rotation (small and large) plus translation: zero force everywhere (1e-9 of the
    force a strain of 1e-3 gives); TLSPH's F is then a pure rotation, so E = 0 and the hourglass
    error vector vanishes."""
    run = MPSRun(replace(PLATE, boundaries=replace(PLATE.boundaries, left=Boundary("free"))), MPSConfig(scheme=scheme))
    c = run.x0.mean(0)
    R = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    run.pos[:] = c + (run.x0 - c) @ R.T + 0.37
    run.theta[:] = angle
    run.accelerations()
    assert np.abs(run.acc).max() < 1e-9 * 1e-3 * MAT.mu / (MAT.rho * 0.01)


@pytest.mark.parametrize("scheme", REMEDIES)
def test_linear_momentum_is_conserved(scheme):
    """Random velocities in a free plate for 200 steps: total linear momentum constant to 1e-10 of
    its scale (both remedies use pair-symmetric forces)."""
    s = replace(PLATE, boundaries=replace(PLATE.boundaries, left=Boundary("free")), receivers=Receivers(), output=Output())
    run = MPSRun(s, MPSConfig(scheme=scheme))
    rng = np.random.default_rng(0)
    run.vel[:] = 1e-5 * rng.standard_normal(run.vel.shape)
    P0 = run.vel.sum(0)
    for _ in range(200):
        run.step()
    assert np.abs(run.vel.sum(0) - P0).max() < 1e-10 * 1e-5 * np.sqrt(len(run.x0))


def test_corrected_equals_the_paper_scheme_inside():
    """Inside (2 re from every edge) L_i = d/n0 I, so the corrected scheme's accelerations equal the
    paper's p_ij scheme's for any small field (1e-6 at amplitude 1e-8 l0: the two differ only in
    the O(strain) geometric terms, current r_ij/|r_ij| against R r0_ij/|r0_ij|): the remedy changes
    only the boundary layer, and the interior dispersion of mps.dispersion holds for it unchanged."""
    s = replace(PLATE, boundaries=replace(PLATE.boundaries, left=Boundary("free")))
    runs = [MPSRun(s, MPSConfig(scheme=sc)) for sc in ("paper", "corrected")]
    rng = np.random.default_rng(5)
    du, th = 1e-10 * rng.standard_normal(runs[0].pos.shape), 1e-8 * rng.standard_normal(len(runs[0].x0))
    for r in runs:
        r.pos[:] = r.x0 + du
        r.theta[:] = th
        r.accelerations()
    inner = ((runs[0].x0[:, 0] > 0.045) & (runs[0].x0[:, 0] < 0.955) & (runs[0].x0[:, 1] > 0.045)
             & (runs[0].x0[:, 1] < 0.145))
    scale = np.abs(runs[0].acc[inner]).max()
    np.testing.assert_allclose(runs[1].acc[inner], runs[0].acc[inner], atol=1e-6 * scale)
    np.testing.assert_allclose(runs[1].alpha[inner], runs[0].alpha[inner], atol=1e-6 * np.abs(runs[0].alpha).max())
    assert np.abs(runs[1].acc[~inner] - runs[0].acc[~inner]).max() > 1e-2 * scale  # ...and differ at the edges


def test_tlsph_phase_speeds_approach_continuum():
    """TLSPH P and S phase speeds along x from its own kernel (mps.patch.measured_phase_speeds)
    at 8, 16, 32, 64 particles per wavelength approach cp and cs at second order (fitted slope
    2 +- 0.2); at 64 ppw within 0.2 % (P) and 0.2 % (S)."""
    ppw = np.array([8, 16, 32, 64])
    errs = np.array([[abs(c / ref - 1) for c, ref in zip(measured_phase_speeds(MAT, MPSConfig(scheme="tlsph"), n * 0.01),
                                                          (MAT.cp(2), MAT.cs()))] for n in ppw])
    for col in (0, 1):
        slope = -np.polyfit(np.log(ppw), np.log(errs[:, col]), 1)[0]
        assert abs(slope - 2) < 0.2, (col, errs[:, col])
        assert errs[-1, col] < 2e-3


@pytest.mark.parametrize("scheme", REMEDIES)
def test_stability_limit_of_the_remedies(scheme):
    """The numerically found limit (2/omega_max of the block operator, power iteration): random
    velocities stay bounded at 0.97 of it for 400 steps and grow > 1e4 at 1.05 (the limit is
    found on a 16 x 16 block and applied to the 20 x 101 plate, hence the 3-5 % margins).
    Regression pin: the margins are measured, not derived."""
    s = replace(PLATE, boundaries=replace(PLATE.boundaries, left=Boundary("free")), receivers=Receivers(), output=Output())
    out = noise_growth(s, MPSConfig(scheme=scheme), (0.97, 1.05), spin=scheme == "corrected")
    assert out[0.97] < 5 and out[1.05] > 1e4, out


@pytest.mark.parametrize("scheme", REMEDIES)
def test_energy_stays_bounded(scheme):
    """Closed all-free plate after the smooth drive, 1e4 steps: kinetic + strain energy oscillates
    by < 8 % and the first and last quarters' means differ by < 1 % (no secular growth). TLSPH's
    hourglass force does work that its St Venant-Kirchhoff energy does not count, so its bound is
    the looser of the two measured values. Regression pins: 8 % and 1 %."""
    s = load_scene("closed_plate")
    dt = 0.5 * 0.01 / MAT.cp(2)
    s = replace(s, duration=10000 * dt, output=Output(energy=True, energy_interval=100 * dt))
    ds = solve(s, MPSConfig(scheme=scheme))
    T = s.boundaries.left.wavelet.resolved_period(MAT.cp(2))
    E = (ds.kinetic_energy + ds.strain_energy).where(ds.energy_time > T + 0.05, drop=True).values
    assert ds.attrs["n_steps"] >= 10000
    assert (E.max() - E.min()) / E.mean() < 8e-2, (E.max() - E.min()) / E.mean()
    q = len(E) // 4
    assert abs(E[-q:].mean() - E[:q].mean()) / E.mean() < 1e-2


def _lattice_and_bond_list_passes(scene, config: MPSConfig, seed: int) -> list[list[np.ndarray]]:
    """[p, acc, alpha (not tlsph's)] after one set of passes on the lattice and on the bond lists,
    from the same random deformation and rotations (a cracked scene's lattice run with its changed
    rows)."""
    out = []
    for lattice in (True, False):
        run = MPSRun(scene, config)
        assert run.stencil is not None and (not scene.cracks or len(run.particles.cut_rows) > 0)
        if not lattice:
            run.stencil = None
        rng = np.random.default_rng(seed)
        run.pos += (1e-5 * rng.standard_normal(run.pos.shape)).astype(config.dtype)
        run.theta[:] = 1e-3 * rng.standard_normal(len(run.theta))
        run.accelerations()
        rotations = [run.alpha.astype(float)] if config.scheme != "tlsph" else []  # tlsph: no particle rotations
        out.append([run.p.astype(float), run.acc.astype(float)] + rotations)
    return out


@pytest.mark.parametrize("scheme", ("paper",) + REMEDIES)
@pytest.mark.parametrize("dtype, rtol", [("float64", 1e-11), ("float32", 2e-4)])
def test_lattice_passes_equal_the_bond_list_passes(scheme, dtype, rtol):
    """The lattice passes of mps._stencil (row stencils over (4, n) frames, used whenever the bonds
    are the full lattice's) give the same pressures and accelerations as the CSR bond-list kernels
    that preceded them, on a randomly deformed and rotated free block with edges and corners
    (float64 to rounding; float32 to its own rounding, the error of F = I + grad u near 1 carried
    into the 1e-3 strains)."""
    scene = replace(PLATE, geometry=replace(PLATE.geometry, Lx=0.08, Lz=0.06),
                    boundaries=replace(PLATE.boundaries, left=Boundary("free")), receivers=Receivers(), output=Output())
    for a, b in zip(*_lattice_and_bond_list_passes(scene, MPSConfig(spacing=0.01, scheme=scheme, dtype=dtype), 3)):
        np.testing.assert_allclose(a, b, rtol=rtol, atol=rtol * np.abs(b).max())


def _cracked_cases():
    """The two cracked presets and 6 generated cracked blocks (a vertical or horizontal crack, an
    interior one or a notch from a face, at generated node positions, lengths and spacings)."""
    cases = [("crack_internal", load_scene("crack_internal"), 0.01), ("crack_notch", load_scene("crack_notch"), 0.01)]
    rng = np.random.default_rng(11)
    block = replace(PLATE, geometry=replace(PLATE.geometry, Lx=0.2, Lz=0.12), boundaries=replace(PLATE.boundaries, left=Boundary("free")),
                    receivers=Receivers(), output=Output())
    for k in range(6):
        h = (0.01, 0.005)[k % 2]
        nx, nz = round(0.2 / h), round(0.12 / h)
        if k % 3 == 0:   # vertical, interior
            x, z0 = int(rng.integers(3, nx - 3)), int(rng.integers(2, nz // 2))
            crack = Crack(start=(x * h, z0 * h), end=(x * h, (z0 + int(rng.integers(2, nz // 2 - 1))) * h))
        elif k % 3 == 1:  # horizontal, interior
            z, x0 = int(rng.integers(3, nz - 3)), int(rng.integers(2, nx // 2))
            crack = Crack(start=(x0 * h, z * h), end=((x0 + int(rng.integers(2, nx // 2 - 1))) * h, z * h))
        else:            # a notch down from the top face
            x = int(rng.integers(3, nx - 3))
            crack = Crack(start=(x * h, 0.12), end=(x * h, (nz - int(rng.integers(2, nz // 2))) * h))
        cases.append((f"block {k}", replace(block, cracks=(crack,)), h))
    return cases


@pytest.mark.parametrize("variant", [{}, {"pressure": "pj"}, {"n0": "local"}, {"scheme": "corrected"}, {"scheme": "tlsph"},
                                     {"scheme": "tlsph", "hourglass": 10.0}])
@pytest.mark.parametrize("dtype, rtol", [("float64", 1e-11), ("float32", 2e-4)])
def test_a_cracked_bodys_lattice_passes_equal_its_bond_list_passes(variant, dtype, rtol):
    """On a cracked body the paper, corrected and tlsph schemes run the lattice passes, then the bond passes of the rows
    the cracks changed (mps.cracks.changed_rows: cut bonds, bonds to the face copies, the copies
    themselves) over their result; its pressures, accelerations and angular accelerations equal
    the bond-list passes over the whole cracked bond list (float64 to rounding, float32 to its own)
    on the two cracked presets and 6 generated cracked blocks, randomly deformed and rotated. A
    changed row left out (the first one), or the rows' pass run before the lattice pass, breaks it
    (each seen failing)."""
    for name, scene, h in _cracked_cases():
        for a, b in zip(*_lattice_and_bond_list_passes(scene, MPSConfig(spacing=h, dtype=dtype, **variant), 5)):
            np.testing.assert_allclose(a, b, rtol=rtol, atol=rtol * np.abs(b).max(), err_msg=name)
