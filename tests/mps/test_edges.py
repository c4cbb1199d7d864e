"""The MPS's symmetry and absorbing edges (mps.edges): a half model equals the full model's half, the
sponge absorbs, the refusals name their key."""
from dataclasses import replace

import numpy as np
import pytest
from cases import LAMB_BLOCK
from cases import worst_lamb_surface_misfit as worst_surface

import fdm
import mps
from compare.exact import lamb_misfits
from mps.run import MPSRun
from scene import Boundaries, Boundary, Crack, Geometry, Output, PointForce, Receivers, Scene, SceneError, Wavelet, load_scene
from studies import absorbing

MATERIAL = LAMB_BLOCK.material
RICKER = Wavelet("ricker", amplitude=1.0, period=0.2)


def _box(Lx, Lz, forces, **edges):
    kinds = {"left": "free", "right": "free", "bottom": "free", "top": "free", **edges}
    return Scene(name="box", material=MATERIAL, geometry=Geometry(Lx=Lx, Lz=Lz), duration=0.5,
                 boundaries=Boundaries(**{k: Boundary(v) for k, v in kinds.items()}), forces=tuple(forces))


def _fields(scene, cfg, steps):
    run = MPSRun(scene, cfg)
    run.warm_up()
    run.advance(steps)
    return run.node_field("ux"), run.node_field("uz")


@pytest.mark.parametrize("layout", ["node", "cell"])
@pytest.mark.parametrize("scheme", ["paper", "corrected", "tlsph", "lsmps"])
def test_half_model_with_a_symmetry_edge_equals_the_full_model(scheme, layout):
    """Exact (mirror symmetry): a vertical surface load at the centre of a free block, run whole and
    run as its right half with a symmetry edge through the load, gives the same displacements on
    the shared half to rounding (1e-10 of the peak) after 120 steps, for every scheme in both
    layouts. A mirrored tangential component of the wrong sign, or an even rotation, breaks it."""
    h, Lx, Lz = 0.02, 0.8, 0.3
    load = lambda x: PointForce(x=x, z=Lz, wavelet=RICKER, fz=-1.0)
    full = _box(Lx, Lz, [load(Lx / 2)])
    half = _box(Lx / 2, Lz, [load(0.0)], left="symmetry")
    cfg = mps.MPSConfig(spacing=h, scheme=scheme, layout=layout, courant=0.3)
    (ux_f, uz_f), (ux_h, uz_h) = _fields(full, cfg, 120), _fields(half, cfg, 120)
    mid = ux_f.shape[1] // 2
    peak = np.abs(uz_f).max()
    assert peak > 0
    np.testing.assert_allclose(uz_h, uz_f[:, mid:], atol=1e-10 * peak, rtol=0)
    np.testing.assert_allclose(ux_h, ux_f[:, mid:], atol=1e-10 * peak, rtol=0)


@pytest.mark.parametrize("layout", ["node", "cell"])
@pytest.mark.parametrize("scheme", ["paper", "corrected", "tlsph", "lsmps"])
def test_half_plate_with_a_driven_corner_equals_the_whole_plate(scheme, layout):
    """Exact (mirror symmetry about the mid-plane): the smooth paper plate, driven normally on its
    whole left edge, run whole and as its upper half with a symmetry edge at the bottom (the
    symmetry edge meets the driven edge at a corner: mirror rows of the driven column, or of the
    cell layout's ghost rows), gives the same displacements on the half to 1e-10 of the peak after
    300 steps, for every scheme in both layouts. Leaving the driven column's mirror particles
    unconstrained (node layout) breaks it for tlsph and lsmps; the cell layout's corner particles
    are set both as mirrors and as ghost images, so dropping either one alone leaves it exact."""
    plate = load_scene("uenishi2009_smooth")
    plate = replace(plate, receivers=Receivers(), output=Output())
    half = replace(plate, geometry=replace(plate.geometry, Lz=plate.geometry.Lz / 2),
                   boundaries=replace(plate.boundaries, bottom=Boundary("symmetry")))
    cfg = mps.MPSConfig(spacing=0.005, scheme=scheme, layout=layout, courant=0.3)
    (ux_f, uz_f), (ux_h, uz_h) = _fields(plate, cfg, 300), _fields(half, cfg, 300)
    mid = ux_f.shape[0] // 2
    peak = np.abs(ux_f).max()
    assert np.abs(uz_f).max() > 0.5 * peak  # the drive has reached the faces and the corner's rows
    np.testing.assert_allclose(ux_h, ux_f[mid:], atol=1e-10 * peak, rtol=0)
    np.testing.assert_allclose(uz_h, uz_f[mid:], atol=1e-10 * peak, rtol=0)


def test_half_model_in_3d_equals_the_full_model():
    """Exact, 3D (the paper scheme, quaternion rotations): a vertical load on the top face of a free
    box at x = Lx/2, run whole and as the half x >= Lx/2 with a symmetry edge, gives the same
    displacements on the half to 1e-10 of the peak after 60 steps; an in-plane rotation that did
    not flip under the mirror would break it."""
    h, L = 0.02, 0.2
    box = lambda Lx, x, left: Scene(name="box3", material=MATERIAL, geometry=Geometry(Lx=Lx, Lz=0.1, Ly=0.1), duration=0.5,
                                    boundaries=Boundaries(left=Boundary(left), right=Boundary("free"), bottom=Boundary("free"),
                                                          top=Boundary("free"), front=Boundary("free"), back=Boundary("free")),
                                    forces=(PointForce(x=x, z=0.1, y=0.04, wavelet=RICKER, fz=-1.0),))
    cfg = mps.MPSConfig(spacing=h, courant=0.3)
    (ux_f, uz_f), (ux_h, uz_h) = _fields(box(L, L / 2, "free"), cfg, 60), _fields(box(L / 2, 0.0, "symmetry"), cfg, 60)
    mid = ux_f.shape[2] // 2
    peak = np.abs(uz_f).max()
    np.testing.assert_allclose(uz_h, uz_f[..., mid:], atol=1e-10 * peak, rtol=0)
    np.testing.assert_allclose(ux_h, ux_f[..., mid:], atol=1e-10 * peak, rtol=0)


@pytest.mark.parametrize("scheme", ["paper", "lsmps"])
def test_quarter_model_with_two_symmetry_edges_equals_the_full_model(scheme):
    """Exact: two horizontal forces +-fx at (+-a, 0) in the middle of a block symmetric about x = 0
    and z = 0, run whole and as its quarter x, z >= 0 with symmetry edges left and bottom (so the
    corner's mirror particles are images of images): the same displacements on the quarter to
    1e-10 of the peak."""
    h, L, a = 0.02, 0.4, 0.1
    push = lambda x, s: PointForce(x=x, z=0.0, wavelet=RICKER, fx=s, fz=0.0)
    full = _box(2 * L, 2 * L, [PointForce(x=L - a, z=L, wavelet=RICKER, fx=-1.0, fz=0.0),
                       PointForce(x=L + a, z=L, wavelet=RICKER, fx=1.0, fz=0.0)])
    quarter = _box(L, L, [push(a, 1.0)], left="symmetry", bottom="symmetry")
    cfg = mps.MPSConfig(spacing=h, scheme=scheme, courant=0.3)
    (ux_f, uz_f), (ux_q, uz_q) = _fields(full, cfg, 100), _fields(quarter, cfg, 100)
    m = ux_f.shape[0] // 2
    peak = np.abs(ux_f).max()
    np.testing.assert_allclose(ux_q, ux_f[m:, m:], atol=1e-10 * peak, rtol=0)
    np.testing.assert_allclose(uz_q, uz_f[m:, m:], atol=1e-10 * peak, rtol=0)


def test_lamb_half_block_equals_the_block():
    """Lamb's load on the symmetry edge of half the free block (lamb_half_block, the Lamb study's
    scene) against the whole block (lamb_block, no edge echo inside the run): the misfits against
    the exact solution agree to 1e-6 for the FDM and both MPS schemes at 5 points per wavelength
    (the equality is the symmetry's, at any spacing), and the half costs fewer particles (0.57 of
    the block's plus the mirror columns)."""
    half = load_scene("lamb_half_block")
    h = 0.025
    for module, cfg in ((fdm, fdm.FDMConfig(spacing=h)), (mps, mps.MPSConfig(spacing=h)),
                        (mps, mps.MPSConfig(spacing=h, scheme="lsmps"))):
        a, b = module.solve(LAMB_BLOCK, cfg), module.solve(half, cfg)
        np.testing.assert_allclose(lamb_misfits(b, "peak"), lamb_misfits(a, "peak"), atol=1e-6, rtol=0)
    assert MPSRun(half, mps.MPSConfig(spacing=h)).particles.inside.sum() / len(MPSRun(LAMB_BLOCK, mps.MPSConfig(spacing=h)).x0) < 0.58


@pytest.mark.slow
def test_lsmps_lamb_half_block_at_20_points_per_wavelength():
    """LSMPS on the Lamb study's scene at h = 0.00625 m: the worst peak-normalised surface misfit is
    2.20 % (measured, as on the whole block; 7.54 % at 10 points, so order 1.78); bound 2.5 %, a
    regression pin, inside the 3 % that Takekawa et al. report as acceptable for a particle method at
    about 20 points per wavelength."""
    assert worst_surface(mps.solve(load_scene("lamb_half_block"), mps.MPSConfig(spacing=0.00625, scheme="lsmps"))) < 0.025


def test_sponge_absorbs_a_p_pulse():
    """The reflection protocol of studies.absorbing (P pulse, normal incidence, h = 0.025 m, the
    reference a far free edge): the default layer (1.75 dominant P wavelengths, 41 rows) reflects
    at most 1 % (measured 0.77 % at 40 rows), a 10-row layer more than 5 % (measured 8.6 %): the
    bound bites. A regression pin on measured values (the grading's reflection has no closed form
    here; the design round trip through the layer is 1 %)."""
    ref = mps.solve(load_scene("lamb_block", absorbing.overrides("P", True, "quick")), mps.MPSConfig(spacing=0.025))
    test = lambda w: mps.solve(load_scene("lamb_block", absorbing.overrides("P", False, "quick")),
                               mps.MPSConfig(spacing=0.025, absorbing_width=w))
    default = absorbing.mps_default_width("quick")
    assert absorbing.reflection("P", test(0), ref, default * 0.025) < 0.01
    assert absorbing.reflection("P", test(10), ref, 10 * 0.025) > 0.05


@pytest.mark.parametrize("scheme", ["paper", "lsmps"])
def test_energy_inside_an_absorbing_box_falls(scheme):
    """Conservation with a sink: a Ricker force inside a box with four absorbing edges, run for 60
    P-wave crossings of the box after the force ends: the energy inside the body never rises above
    1.001 times an earlier value plus 1e-4 of its peak (paper scheme: its operator is symmetric, the
    energy its invariant), and ends below 1e-3 of its peak; the same box with free edges keeps
    > 50 % of it with the paper scheme (the check bites; lsmps's hyperviscosity drains a closed box
    too, mps_variants' zeta sweep). lsmps's operator is not symmetric, so its energy measure is not
    an invariant of the discrete system: with the scene's own zeta (mps.modes, 0.0027 here) it
    rises by up to 1.25e-3 of its peak late in the decay (measured; the body and its layers
    together by 1.0e-3, so it is not energy coming back from the layer); bound 2e-3, a regression
    pin, beside the end-state bound that a layer which did not absorb would fail."""
    def energy(kind):
        s = _box(0.4, 0.4, [PointForce(x=0.2, z=0.2, wavelet=RICKER, fz=-1.0)],
                 **{e: kind for e in ("left", "right", "bottom", "top")})
        s = replace(s, duration=30.0, output=replace(s.output, energy=True, energy_interval=0.1))
        ds = mps.solve(s, mps.MPSConfig(spacing=0.02, scheme=scheme, absorbing_width=12))
        E = (ds.kinetic_energy + ds.strain_energy).values
        return E[ds.energy_time.values > 0.6]  # after the force
    E = energy("absorbing")
    peak = E.max()
    running_min = np.minimum.accumulate(E)
    assert np.all(E <= 1.001 * running_min + (1e-4 if scheme == "paper" else 2e-3) * peak)
    assert E[-1] < 1e-3 * peak
    if scheme == "paper":
        closed = energy("free")
        assert closed[-1] > 0.5 * closed.max()


def test_refusals_name_the_key():
    """A driven edge meeting an absorbing edge at a corner, a drive or a force across a symmetry plane
    and a crack with a halo are refused before any work, each naming its key; the drive and the
    force across the plane by the scene itself (Scene._check_symmetric_drives, _forces), so that the
    FDM refuses them as the MPS does."""
    plate = load_scene("uenishi2009_smooth")
    with pytest.raises(SceneError, match="boundaries.top.kind"):
        MPSRun(replace(plate, boundaries=replace(plate.boundaries, top=Boundary("absorbing"))), mps.MPSConfig())
    with pytest.raises(SceneError, match="boundaries.left.direction"):
        replace(plate, boundaries=replace(plate.boundaries, top=Boundary("symmetry"),
                                          left=replace(plate.boundaries.left, direction="tangential")))
    with pytest.raises(SceneError, match=r"forces\[0\].fx"):
        _box(0.4, 0.3, [PointForce(x=0.0, z=0.3, wavelet=RICKER, fx=1.0, fz=0.0)], left="symmetry")
    along = _box(0.4, 0.3, [PointForce(x=0.0, z=0.3, wavelet=RICKER, fx=0.0, fz=-1.0)], left="symmetry")
    assert along.forces[0].fz == -1.0  # a force along the plane is its own mirror image: allowed
    cracked = replace(_box(0.4, 0.3, [], right="absorbing"), cracks=(Crack((0.2, 0.1), (0.2, 0.2)),))
    with pytest.raises(SceneError, match="cracks"):
        MPSRun(cracked, mps.MPSConfig(spacing=0.02))


@pytest.mark.parametrize("layout", ["node", "cell"])
def test_a_body_thinner_than_its_mirror_rows_is_refused_with_the_edge_named(layout):
    """A symmetry edge's mirror rows take their partners from the body (2 reach rows, and the node
    layout's plane row): a half block 3 spacings deep along the mirror's normal is refused naming
    boundaries.left.kind (it failed with an IndexError in the halo's build), 4 spacings run."""
    s = load_scene("lamb_half_block")
    thin = lambda Lx: replace(s, geometry=replace(s.geometry, Lx=Lx), receivers=replace(s.receivers, points=()),
                              boundaries=replace(s.boundaries, right=Boundary("free")))
    with pytest.raises(SceneError, match="boundaries.left.kind"):
        mps.MPSRun(thin(0.0375), mps.MPSConfig(spacing=0.0125, layout=layout))
    mps.MPSRun(thin(0.05), mps.MPSConfig(spacing=0.0125, layout=layout))
