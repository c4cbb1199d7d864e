"""The LSMPS scheme (mps.lsmps): its least-squares fits against exact polynomial fields, its
free-face constraint, its S0 guided wave against the Rayleigh-Lamb root, the stability of its
spectrum with the hyperviscosity, and the settings it refuses."""
import math
from dataclasses import replace
from functools import lru_cache

import numpy as np
import pytest
from modal import apply_blocks, damped_growth, lsmps_body, operator_eigenvalues

import mps
from compare.speeds import s0_dispersion
from mps.modes import MARGIN, ZETA_GRID, corner_mode_zeta, growth
from mps.strip import s0_phase_speed
from mps.timestep import damped_limit
from scene import Boundaries, Boundary, ConfigError, Crack, Layer, Material, Receivers, SceneError, load_scene

MAT = Material(1000.0, 1000.0, 0.3)
LAM, MU, RHO = MAT.lam(2), MAT.mu, MAT.rho


def _plate(nx, nz, l0=0.01, material=MAT, layout="node", **edges):
    """The operator of a plate nx x nz particles with the given edges (default free), and its
    particles: on the nodes of a (nx - 1) l0 x (nz - 1) l0 plate, or at the cell centres of an
    nx l0 x nz l0 plate (its faces l0/2 beyond the outer rows)."""
    return lsmps_body({"x": nx, "z": nz}, l0, material, layout, edges, "lsmps_plate")


_apply = apply_blocks


def _navier(Hx, Hz):
    """rho a of Navier's equations for constant Hessians (xx, xz, zz) of u_x and u_z."""
    return np.array([(LAM + 2 * MU) * Hx[0] + MU * Hx[2] + (LAM + MU) * Hz[1],
                     (LAM + 2 * MU) * Hz[2] + MU * Hz[0] + (LAM + MU) * Hx[1]]) / RHO


def test_unconstrained_fits_are_exact_for_quadratic_fields_on_every_particle():
    """With every edge prescribed (no traction rows), a linear field gives the exact gradient and
    zero acceleration, and a quadratic field the exact gradient and Navier acceleration, on every
    particle: inside, on the edges and at the corners, whose neighbourhoods are one-sided."""
    fixed = {e: Boundary("fixed") for e in ("left", "right", "bottom", "top")}
    _, b, x0, _, op = _plate(12, 9, **fixed)
    X, Z = x0[:, 0], x0[:, 1]
    lin = np.column_stack([0.1 * X - 0.3 * Z + 0.2, 0.4 * X + 0.05 * Z])
    np.testing.assert_allclose(_apply(b, op["D"], lin), np.tile([[0.1, -0.3], [0.4, 0.05]], (len(X), 1, 1)), atol=1e-12)
    np.testing.assert_allclose(_apply(b, op["B"], lin), 0.0, atol=1e-9)
    quad = np.column_stack([0.3 * X ** 2 - 0.2 * X * Z + 0.5 * Z ** 2 + 0.1 * X, -0.4 * X ** 2 + 0.7 * X * Z + 0.2 * Z ** 2])
    grad = np.stack([np.stack([0.6 * X - 0.2 * Z + 0.1, -0.2 * X + 1.0 * Z], -1),
                     np.stack([-0.8 * X + 0.7 * Z, 0.7 * X + 0.4 * Z], -1)], 1)
    np.testing.assert_allclose(_apply(b, op["D"], quad), grad, atol=1e-12)
    a = _navier((0.6, -0.2, 1.0), (-0.8, 0.7, 0.4))
    np.testing.assert_allclose(_apply(b, op["B"], quad), np.tile(a, (len(X), 1)), rtol=1e-10, atol=1e-10 * np.abs(a).max())


@pytest.mark.parametrize("layout", ["node", "cell"])
@pytest.mark.parametrize("face", ["top", "left"])
def test_constrained_fits_are_exact_for_quadratic_fields_that_free_the_face(face, layout):
    """With one free face (the others prescribed), a quadratic field whose traction vanishes on that
    face gives the exact gradient and Navier acceleration on every particle, the face's own and its
    two corners included (the constraint rows are consistent with the field). On the cell layout
    the face lies l0/2 beyond the outer row, and the fit's constraint is taken there."""
    fixed = {e: Boundary("fixed") for e in ("left", "right", "bottom", "top") if e != face}
    scene, b, x0, faces, op = _plate(12, 9, layout=layout, **fixed)
    assert sum(any(face.components == "nt" for face in f) for f in faces) == (12 if face == "top" else 9)
    X, Z = x0[:, 0], x0[:, 1]
    g, bb, c, e = 0.7, 0.4, 0.3, -0.5
    f = -LAM * c / (LAM + 2 * MU)
    if face == "top":  # s_xz = s_zz = 0 on z = Lz
        s = Z - scene.geometry.Lz
        u = np.column_stack([bb * s ** 2 + c * X + g * X * s, e * s ** 2 + f * s - 0.5 * g * X ** 2])
        Hx, Hz = (0.0, g, 2 * bb), (-g, 0.0, 2 * e)
    else:  # the same field turned to the face x = 0: s_xx = s_xz = 0 there
        s = X
        u = np.column_stack([e * s ** 2 + f * s - 0.5 * g * Z ** 2, bb * s ** 2 + c * Z + g * Z * s])
        Hx, Hz = (2 * e, 0.0, -g), (2 * bb, g, 0.0)
    a = _navier(Hx, Hz)
    np.testing.assert_allclose(_apply(b, op["B"], u), np.tile(a, (len(X), 1)), rtol=1e-9, atol=1e-9 * np.abs(a).max())


def test_free_face_fits_carry_zero_traction_for_any_field():
    """On a plate with every edge free, the gradient of every face particle's fit gives sigma n = 0
    exactly for a random displacement (both faces' at a corner), while interior gradients do not
    vanish: the traction-free condition is imposed inside the fit, not left to missing neighbours."""
    _, b, x0, faces, op = _plate(10, 7)
    G = _apply(b, op["D"], np.random.default_rng(1).standard_normal((len(x0), 2)))
    eps = 0.5 * (G + G.transpose(0, 2, 1))
    sigma = LAM * np.trace(eps, axis1=1, axis2=2)[:, None, None] * np.eye(2) + 2 * MU * eps
    on_face = 0
    for i, f in enumerate(faces):
        for normal, comps, _ in f:
            assert comps == "nt"
            np.testing.assert_allclose(sigma[i] @ np.array(normal), 0.0, atol=1e-9 * np.abs(sigma).max())
            on_face += 1
    assert on_face == 2 * (10 + 7) and np.abs(sigma).max() > 100


def test_s0_converges_at_second_order_on_the_free_strip():
    """The S0 phase speed of the free LSMPS strip (Bloch eigenproblem of the scheme's own
    accelerations, mps.strip) against the Rayleigh-Lamb root of the 0.19 m plate at 1.6-2.0 Hz:
    the worst relative error falls at order 2 (theory; >= 1.9 between 11, 21 and 41 rows) and is
    8.2e-4 at 21 rows (measured; bound 1e-3, a regression pin; the paper scheme's is percent-level)."""
    cp, cs = MAT.cp(2), MAT.cs()
    freqs = [1.6, 1.8, 2.0]
    exact = s0_dispersion(freqs, 0.19, cp, cs)
    errors = [np.abs(s0_phase_speed(MAT, mps.MPSConfig(spacing=0.19 / (rows - 1), scheme="lsmps"), rows, freqs) / exact - 1).max()
              for rows in (11, 21, 41)]
    orders = [math.log2(a / b) for a, b in zip(errors, errors[1:])]
    assert min(orders) >= 1.9, (errors, orders)
    assert errors[1] < 1e-3, errors


@lru_cache(maxsize=8)
def _eigenvalues(nu, nx, nz, l0):
    """The eigenvalues of K of a free nx x nz plate (computed once per plate)."""
    _, b, _, _, op = _plate(nx, nz, l0, material=Material(1000.0, 1000.0, nu))
    return operator_eigenvalues(b, op["B"])


def _growth(nu, zeta, nx=24, nz=10, l0=0.01):
    """max Re(s) l0 / cp over the modes of u'' = K u - zeta (l0/cp)^3 K^2 u' on a free plate (tests/helpers/modal.py)."""
    return damped_growth(_eigenvalues(nu, nx, nz, l0), zeta, l0, Material(1000.0, 1000.0, nu).cp(2))


@pytest.mark.parametrize("nu", [0.3, 0.45])
def test_the_scene_zeta_removes_the_corner_modes_growth_and_half_of_it_does_not(nu):
    """Without the hyperviscosity a free plate's spectrum holds weakly growing modes (Im omega of
    order 1e-3 cp/l0, at the corners). The rule's zeta (mps.modes.corner_mode_zeta, what an unset
    config.hyperviscosity takes) leaves none growing faster than the rounding of the three
    rigid-body modes (1e-6 cp/l0) on the analysed 24 x 10 plate and on a larger 36 x 16 one (the
    margin's claim), and half of it leaves the growth (the rule is the smallest value, not a
    safe large one): exact modal analysis built here from the operator's blocks, at nu = 0.3 and
    0.45 (where the values differ 27x)."""
    zeta = corner_mode_zeta(Material(1000.0, 1000.0, nu), "node", 2.1)
    assert mps.MPSConfig().hyperviscosity is None
    assert _growth(nu, 0.0) > 5e-4
    assert _growth(nu, zeta) < 1e-6 and _growth(nu, zeta, nx=36, nz=16) < 1e-6
    assert _growth(nu, zeta / 2) > 1e-6


def test_a_real_spectrum_has_no_growth():
    """A spectrum on the negative real axis (a symmetric operator's, which numpy returns as a real
    array) has no growing mode: growth 0 at zeta = 0 (the root of a negative real number, taken in
    real arithmetic, would be NaN and the rule would then take its largest zeta for a stable body)."""
    assert growth(np.array([-4.0, -1.0, 0.0]), 0.0) == 0.0
    assert growth(np.array([-4.0, -1.0, 0.0]), 0.05) == 0.0


@pytest.mark.parametrize("nu, served", [(0.45, True), (0.49, False)])
def test_a_poissons_ratio_whose_corner_modes_the_rule_cannot_damp_is_refused(nu, served):
    """The rule serves a material only where a zeta it may take (up to the config's limit over its
    margin) removes the analysed plate's growth: in 2D plane strain at nu = 0.45 it does (the
    exact modal analysis built here, of the 24 x 10 and the larger 36 x 16 plate, leaves no mode
    growing at the rule's zeta); at nu = 0.49 the analysis leaves a mode growing (> 1e-4 cp/l0)
    even at the largest zeta it may take, so the run is refused with one line naming
    material.nu, before any particle is built."""
    largest = ZETA_GRID[-1] / MARGIN
    if served:
        zeta = corner_mode_zeta(Material(1000.0, 1000.0, nu), "node", 2.1)
        assert zeta <= ZETA_GRID[-1] and _growth(nu, zeta) < 1e-6 and _growth(nu, zeta, nx=36, nz=16) < 1e-6
        return
    assert _growth(nu, largest) > 1e-4
    plate = load_scene("uenishi2009")
    with pytest.raises(SceneError, match="material.nu"):
        mps.MPSRun(replace(plate, material=replace(plate.material, nu=nu)), mps.MPSConfig(spacing=0.01, scheme="lsmps"))


def test_a_long_free_plate_run_stays_bounded():
    """The embedded plate released to free on every edge, from seeded noise, 4000 steps at the
    default Courant number: max |v| does not grow (the stability study's criterion)."""
    s = load_scene("uenishi2009")
    s = replace(s, geometry=replace(s.geometry, Lx=0.3), boundaries=Boundaries(), receivers=replace(s.receivers, lines=()))
    run = mps.MPSRun(s, mps.MPSConfig(spacing=0.01, scheme="lsmps"))
    run.seed_noise(np.random.default_rng(0))
    run.advance(2000)
    mid = run.max_speed()
    run.advance(2000)
    assert run.max_speed() <= 1.5 * mid


@pytest.mark.parametrize("change, cracked, field", [
    ({"layout": "cell"}, True, "config.layout"),
    ({"hyperviscosity": 0.5}, False, "config.hyperviscosity"),
    ({"hyperviscosity": -0.1}, False, "config.hyperviscosity"),
])
def test_settings_the_scheme_cannot_serve_are_refused_with_the_key_named(change, cracked, field):
    """A layout it refuses (the cell layout of a cracked plate) and a stabilisation out of range:
    one line naming the key."""
    scene = load_scene("uenishi2009")
    if cracked:
        scene = replace(scene, cracks=(Crack((0.3, 0.05), (0.3, 0.14)),), receivers=Receivers())
    with pytest.raises(ConfigError) as err:
        mps.MPSRun(scene, mps.MPSConfig(spacing=0.01, scheme="lsmps", **change))
    assert err.value.field == field


def test_scenes_the_scheme_cannot_serve_are_refused_with_the_key_named():
    """A layered body, 2D and 3D: refused naming config.scheme, before any work (a 3D crack the
    scene itself refuses)."""
    layer = (Layer("z", 0.0, 0.09, Material(2000.0, 1e4, 0.25)),)
    cases = [replace(load_scene(name), layers=layer) for name in ("uenishi2009", "uenishi2009_3d")]
    for scene in cases:
        with pytest.raises(ConfigError) as err:
            mps.MPSRun(scene, mps.MPSConfig(spacing=0.01, scheme="lsmps"))
        assert err.value.field == "config.scheme"


def test_crack_faces_carry_zero_traction_for_any_field():
    """In a plate with an internal vertical crack and a notch breaking the top face, every crack
    face particle (the lattice particle's + face and its copy's - face) gets a fit whose traction
    on the face vanishes for a random displacement; the fits of the tips (one particle each) are
    left unconstrained, as the material closes there."""
    plate = load_scene("uenishi2009")
    scene = replace(plate, cracks=(Crack((0.3, 0.05), (0.3, 0.14)), Crack((0.6, 0.1), (0.6, 0.19))),
                    receivers=Receivers())
    run = mps.MPSRun(scene, mps.MPSConfig(spacing=0.01, scheme="lsmps"))
    run.pos[:] = run.x0 + 1e-4 * np.random.default_rng(2).standard_normal(run.pos.shape)
    G = run.scheme.gradient(run.particles)
    eps = 0.5 * (G + G.transpose(0, 2, 1))
    sigma = run.lam * np.trace(eps, axis1=1, axis2=2)[:, None, None] * np.eye(2) + 2 * run.mu * eps
    crack_faces = 0
    for i, f in enumerate(run.particles.faces):
        for normal, comps, _ in f:
            if comps == "nt" and normal[0] != 0 and 0 < run.x0[i, 0] < 1.0:  # a vertical crack's face
                np.testing.assert_allclose(sigma[i] @ np.array(normal), 0.0, atol=1e-9 * np.abs(sigma).max())
                crack_faces += 1
    assert crack_faces == 2 * (8 + 9)  # the internal crack's 8 duplicated nodes, the notch's 9


def test_the_damped_stable_step_is_the_edge_of_the_step_stability():
    """mps.timestep.damped_limit against the amplification matrix of one symplectic Euler step of
    u'' = -omega^2 u - c u', c = zeta (l0/cp)^3 omega^4, built here from the update rule: its
    spectral radius is at most 1 at 0.999 of the limit and above 1 at 1.001, for modes from the
    lattice's top (omega l0/cp = 2) down, and zeta = 0 gives the undamped 2/omega."""
    for zeta in (0.0, 0.05, 0.2):
        for y in (2.0, 1.5):
            omega, l0_cp = y / 0.01, 0.01
            dt = damped_limit(omega, l0_cp, zeta)
            c = zeta * l0_cp ** 3 * omega ** 4
            radius = lambda h: max(abs(np.linalg.eigvals(np.array([[1 - h * h * omega ** 2, h * (1 - c * h)],
                                                                    [-h * omega ** 2, 1 - c * h]]))))
            assert radius(0.999 * dt) <= 1 + 1e-12 and radius(1.001 * dt) > 1 + 1e-6, (zeta, y)
        if zeta == 0.0:
            assert damped_limit(200.0, 0.01, 0.0) == pytest.approx(2.0 / 200.0)


def test_the_scheme_applies_its_hyperviscosity():
    """The lsmps passes give a = K u - zeta (l0/cp)^3 K (K v) with the configured zeta: from random
    displacements and velocities, the accelerations at zeta = 0.05 less those at zeta = 0 equal
    -zeta (l0/cp)^3 K (K v), K applied here by the scheme's operator alone (relative 1e-9)."""
    s = replace(load_scene("uenishi2009"), boundaries=Boundaries(), receivers=Receivers())
    rng = np.random.default_rng(3)
    runs = [mps.MPSRun(s, mps.MPSConfig(spacing=0.01, scheme="lsmps", hyperviscosity=z)) for z in (0.0, 0.05)]
    du, v = 1e-4 * rng.standard_normal(runs[0].pos.shape), 1e-3 * rng.standard_normal(runs[0].vel.shape)
    for run in runs:
        run.pos[:] = run.x0 + du
        run.vel[:] = v
        run.accelerations()
    op = runs[1].scheme.op

    def K(y):
        out = np.zeros_like(y)
        op.apply(np.ascontiguousarray(y.T), out)
        return out
    expected = -0.05 * (0.01 / s.material.cp(2)) ** 3 * K(K(v))
    np.testing.assert_allclose(runs[1].acc - runs[0].acc, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


@pytest.mark.parametrize("name", ["plane_wave", "plane_wave_3d"])
def test_a_travelling_plane_wave_carries_equal_kinetic_and_strain_energy(name):
    """A P pulse u = f(x - cp t) between mirror walls carries as much kinetic as strain energy at
    every instant (rho v^2 / 2 = (lambda + 2 mu) (du/dx)^2 / 2 pointwise): lsmps's strain energy (its
    fits' gradients, the nodes' volumes, lambda and mu) against its kinetic energy, at 10 instants
    while the pulse stays clear of the walls. Measured 0.3-0.5 % apart at 0.01 m (the fits'
    discretisation error); halving mu in the energy's sum gives 17 % (seen)."""
    s = load_scene(name)
    s = replace(s, output=replace(s.output, energy=True, energy_interval=s.duration / 10, snapshot_times=()))
    ds = mps.solve(s, mps.MPSConfig(spacing=0.01, scheme="lsmps"))
    ke, se = ds.kinetic_energy.values, ds.strain_energy.values
    assert len(ke) >= 10 and np.all(ke > 0)
    assert np.abs(se - ke).max() / (se + ke).min() < 1e-2, (se - ke) / (se + ke)


def _drawn_materials(seed: int = 2026, n: int = 12) -> list[tuple[float, str, str]]:
    """(nu, plane, layout) nobody tuned: plane strain or stress, node or cell, nu from 0.05-0.45 for
    the first half and from 0.45-0.49, where plane strain's rule turns to refusal, for the second."""
    rng = np.random.default_rng(seed)
    return [(round(float(rng.uniform(*((0.05, 0.45) if k < n // 2 else (0.45, 0.49)))), 3), str(rng.choice(["strain", "stress"])),
             str(rng.choice(["node", "cell"]))) for k in range(n)]


def test_the_rule_serves_a_drawn_material_where_the_modal_analysis_damps_it():
    """On drawn 2D materials (_drawn_materials: 12 of Poisson's ratio, plane and layout), each
    against the exact modal analysis built here (tests/helpers/modal.py, the 24 x 10 free plate of
    that material and layout): where the rule serves, no mode grows faster than 1e-6 cp/l0 at its
    zeta; where it refuses (naming material.nu, and the other layout when the rule serves that
    one), some mode grows faster than that at every zeta the rule may take. Coverage: both outcomes
    among the draws."""
    outcomes = []
    for nu, plane, layout in _drawn_materials():
        mat = Material(1000.0, 1000.0, nu, plane)
        _, b, _, _, op = _plate(24, 10, material=mat, layout=layout)
        lam = operator_eigenvalues(b, op["B"])
        grows = lambda zeta: damped_growth(lam, zeta, 0.01, mat.cp(2))
        try:
            zeta = corner_mode_zeta(mat, layout, 2.1)
        except SceneError as err:
            assert err.field == "material.nu", err
            assert min(grows(z) for z in ZETA_GRID[MARGIN * ZETA_GRID <= ZETA_GRID[-1]]) > 1e-6, (nu, plane, layout)
            other = "cell" if layout == "node" else "node"
            try:
                corner_mode_zeta(mat, other, 2.1)
                assert f"the {other} layout" in err.fix, err
            except SceneError:
                assert "layout" not in err.fix, err
            outcomes.append("refused")
            continue
        assert grows(zeta) < 1e-6, (nu, plane, layout, zeta)
        outcomes.append("served")
    assert set(outcomes) == {"served", "refused"}, outcomes
