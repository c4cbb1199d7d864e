"""The half model of a mirror-symmetric scene (scene.symmetry.mirror_half) unfolded into the whole
scene's Dataset (mpsfdm.shared.unfold): every variable of the whole run, to rounding, for both
solvers; scenes that are not their own mirror image get no half."""
from dataclasses import replace

import numpy as np
import pytest

import fdm
import mps
from mpsfdm.shared.unfold import unfold_half, unfold_model
from scene import Boundary, Geometry, Line, Material, PointForce, Receivers, Scene, Wavelet, load_scene
from scene.symmetry import NEAR_PLANE, mirror_half, mirror_model

H = 0.005
PLATE = load_scene("uenishi2009_smooth", {"duration": 0.4, "output.snapshot_times": [0.2, 0.4]})
METHODS = {"fdm o2": (fdm, fdm.FDMConfig(spacing=H)), "fdm o4": (fdm, fdm.FDMConfig(spacing=H, order=4)),
           "mps paper node": (mps, mps.MPSConfig(spacing=H)),
           "mps tlsph cell": (mps, mps.MPSConfig(spacing=H, scheme="tlsph", layout="cell")),
           "mps lsmps node": (mps, mps.MPSConfig(spacing=H, scheme="lsmps"))}


def _slab() -> Scene:
    """The 3D smooth slab, shortened (0.4 x 0.08 x 0.16 m) so that 0.02 m puts a node plane on its
    mid-plane, with receiver lines on the top face, across the mid-plane and on the bottom face."""
    slab = load_scene("uenishi2009_3d_smooth", {"duration": 0.3, "output.snapshot_times": [0.15, 0.3]})
    lines = tuple(Line(start=(0.0, z, y), end=(0.4, z, y), n=21, name=name)
                  for name, z, y in (("top", 0.16, 0.04), ("middle", 0.08, 0.02), ("bottom", 0.0, 0.06)))
    return replace(slab, geometry=Geometry(Lx=0.4, Lz=0.16, Ly=0.08), receivers=Receivers(lines=lines, points=((0.2, 0.03, 0.05),)))


def _same_runs(whole, half) -> None:
    for c in whole.coords:
        assert np.array_equal(whole[c].values, half[c].values), c
    assert set(whole.data_vars) == set(half.data_vars)
    for v in whole.data_vars:
        peak = float(np.abs(whole[v]).max())
        assert peak > 0, v
        np.testing.assert_allclose(half[v].values, whole[v].values, atol=1e-9 * peak, rtol=0, err_msg=v)
    assert half.attrs["scene"] == whole.attrs["scene"] and "upper half" in half.attrs["model"]


@pytest.mark.parametrize("method", ["fdm o4", "mps lsmps node"])
def test_an_unfolded_half_run_equals_the_whole_run_in_3d(method):
    """Exact in 3D (mirror symmetry about z = Lz/2, the studies' 3D slab): the driven face meets the
    symmetry face along an edge, the free front and back faces meet it along edges and corners;
    run whole and as its upper half, unfolded, the same coordinates, receivers (lines on the top
    face, across the mid-plane, on the bottom face, a point below the plane) and every variable to
    1e-9 of its peak."""
    module, cfg = METHODS[method]
    cfg = replace(cfg, spacing=0.02)
    slab = _slab()
    _same_runs(module.solve(slab, cfg), unfold_half(module.solve(mirror_half(slab, 0.02), cfg), slab, 0.02))


@pytest.mark.parametrize("method", list(METHODS))
def test_an_unfolded_half_run_equals_the_whole_run(method):
    """Exact (mirror symmetry about z = Lz/2): the smooth paper plate run whole and as its upper half
    (the symmetry edge meets the driven edge), unfolded, gives the same coordinates, receiver lines
    and every variable: snapshots, the six receiver lines' ux, uz and curl traces (the curl and the
    FDM's staggered receivers on the mid-plane read the mirror images, as the whole run's central
    differences do), the particle rotation and both energies (the mid-plane row at half weight), to
    1e-9 of each variable's peak. An even uz in the unfolding, an odd ux image in the curl, the
    FDM's mirrored receiver weights without the normal component's sign, or the MPS's plane row
    counted whole in the energies breaks it (each seen failing)."""
    module, cfg = METHODS[method]
    _same_runs(module.solve(PLATE, cfg), unfold_half(module.solve(mirror_half(PLATE, H), cfg), PLATE, H))


def test_only_a_scene_that_is_its_own_mirror_image_has_a_half():
    """mirror_half gives a half only where it is exact: not where the mid-plane falls between node
    rows (the paper's h = 0.01 m on Lz = 0.19 m), not with a tangential drive, one force off the
    plane or different top and bottom edges; a mirrored pair of forces keeps the upper one, and the
    receivers map to their images in the whole scene's order."""
    assert mirror_half(PLATE, 0.01) is None
    tangential = replace(PLATE.boundaries.left, direction="tangential")
    assert mirror_half(replace(PLATE, boundaries=replace(PLATE.boundaries, left=tangential)), H) is None
    assert mirror_half(replace(PLATE, boundaries=replace(PLATE.boundaries, top=Boundary("fixed"))), H) is None
    ricker = Wavelet("ricker", amplitude=1.0, period=0.2)
    up = PointForce(x=0.5, z=0.15, wavelet=ricker, fx=0.3, fz=1.0)
    assert mirror_half(replace(PLATE, forces=(up,)), H) is None
    slab = _slab()  # 3D: a face driven tangentially (along z) breaks it, a symmetry face beside the plane does not
    assert mirror_half(slab, 0.02) is not None and mirror_half(slab, 0.03) is None
    tangential = replace(slab.boundaries.left, direction="tangential")
    assert mirror_half(replace(slab, boundaries=replace(slab.boundaries, front=tangential)), 0.02) is None
    assert mirror_half(replace(slab, boundaries=replace(slab.boundaries, front=Boundary("symmetry"))), 0.02) is not None
    pair = replace(PLATE, forces=(up, replace(up, z=0.04, fz=-1.0)))
    half = mirror_half(pair, H)
    assert len(half.forces) == 1 and half.forces[0].z == pytest.approx(0.15 - 0.095)
    points = PLATE.receivers.coordinates()
    assert [p[0] for p in half.receivers.points] == [p[0] for p in points]
    np.testing.assert_allclose([p[1] for p in half.receivers.points], [abs(p[1] - 0.095) for p in points])


def _box() -> Scene:
    """The 3D smooth slab shortened to 0.3 x 0.16 x 0.16 m (a node plane on both mid-planes at
    0.02 m, five rows in each quarter, as the MPS's mirror rows need), with energies, receiver lines
    in front of, on and behind the plane y = Ly/2, below and above z = Lz/2, and two points."""
    slab = load_scene("uenishi2009_3d_smooth", {"duration": 0.25, "output.snapshot_times": [0.12, 0.25]})
    lines = tuple(Line(start=(0.0, z, y), end=(0.3, z, y), n=16, name=name)
                  for name, z, y in (("top", 0.16, 0.08), ("front", 0.12, 0.0), ("back", 0.02, 0.14), ("inside", 0.09, 0.05)))
    return replace(slab, geometry=Geometry(Lx=0.3, Lz=0.16, Ly=0.16), receivers=Receivers(lines=lines, points=((0.15, 0.03, 0.11),)),
                   output=replace(slab.output, energy=True, energy_interval=0.05))


QUARTER_METHODS = {"fdm o2": (fdm, fdm.FDMConfig(spacing=0.02)), "fdm o4": (fdm, fdm.FDMConfig(spacing=0.02, order=4, courant=0.4)),
                   "mps paper node": (mps, mps.MPSConfig(spacing=0.02)),
                   "mps lsmps node": (mps, mps.MPSConfig(spacing=0.02, scheme="lsmps")),
                   "mps lsmps cell": (mps, mps.MPSConfig(spacing=0.02, scheme="lsmps", layout="cell"))}


@pytest.mark.parametrize("method", list(QUARTER_METHODS))
def test_an_unfolded_quarter_run_equals_the_whole_run_in_3d(method):
    """Exact in 3D about both mid-planes (mirror_model: the upper half, then its back half): the
    driven face meets both symmetry faces, the symmetry faces meet each other along a line; run
    whole and as its quarter, unfolded, the same coordinates, receivers (in front of, on and behind
    y = Ly/2, below and above z = Lz/2) and every variable to 1e-9 of its peak, the energies
    included (the line where the planes meet at a quarter of its weight). An even uy in the
    y-unfolding, or the MPS's plane rows at half weight where the planes meet, breaks it (each
    seen failing)."""
    module, cfg = QUARTER_METHODS[method]
    box = _box()
    quarter, steps = mirror_model(box, 0.02)
    assert [a for a, _ in steps] == ["z", "y"] and quarter.geometry.Ly == pytest.approx(0.08) and quarter.geometry.Lz == pytest.approx(0.08)
    unfolded = unfold_model(module.solve(quarter, cfg), steps, 0.02)
    _same_runs(module.solve(box, cfg), unfolded)
    assert "back half" in unfolded.attrs["model"] and "(upper half and back half, unfolded)" in unfolded.attrs["title"]


@pytest.mark.parametrize("method", ["fdm o2", "mps paper node", "mps tlsph node", "mps lsmps node"])
def test_a_half_whose_symmetry_edges_meet_equals_the_whole_run(method):
    """Exact in 2D where the half's mid-plane meets another symmetry edge at a corner: the smooth
    plate 0.3 m long, driven at its left edge, a symmetry right edge that the wave reaches, run
    whole and as its upper half, every variable to 1e-9 of its peak, the energies included (the
    corner particle at a quarter of its weight, tlsph's energy summed over every share). The
    corner at half weight, or tlsph's energy over the shares 1 and 1/2 only, breaks it (each seen
    failing)."""
    module, cfg = {**METHODS, "mps tlsph node": (mps, mps.MPSConfig(spacing=H, scheme="tlsph"))}[method]
    lines = tuple(Line(start=(0.0, z), end=(0.3, z), n=16, name=f"z{k}") for k, z in enumerate((0.19, 0.15, 0.095, 0.0)))
    plate = replace(PLATE, geometry=replace(PLATE.geometry, Lx=0.3), receivers=Receivers(lines=lines),
                    boundaries=replace(PLATE.boundaries, right=Boundary("symmetry")),
                    output=replace(PLATE.output, energy=True, energy_interval=0.05))
    half = mirror_half(plate, H)
    assert half.boundaries.right.kind == half.boundaries.bottom.kind == "symmetry"
    _same_runs(module.solve(plate, cfg), unfold_half(module.solve(half, cfg), plate, H))


def _generated_box(rng: np.random.Generator) -> Scene:
    """A free 3D box (a node plane on both mid-planes at 0.02 m) of a drawn material, with a drawn
    Ricker force and its three mirror images about y = Ly/2 and z = Lz/2, off the nodes and at least
    NEAR_PLANE spacings from the planes, and six receivers drawn anywhere in the box."""
    h = 0.02
    Lx, Lz, Ly = (2 * h * int(rng.integers(5, 8)) for _ in range(3))
    mat = Material(rho=float(rng.uniform(800, 3000)), E=float(rng.uniform(500, 3000)), nu=float(rng.uniform(0.15, 0.4)))
    x, z, y = rng.uniform(0.2, 0.8) * Lx, Lz / 2 + rng.uniform(NEAR_PLANE + 0.2, 4.5) * h, Ly / 2 + rng.uniform(NEAR_PLANE + 0.2, 4.5) * h
    f = PointForce(x=x, z=z, y=y, wavelet=Wavelet("ricker", amplitude=1.0, period=float(rng.uniform(0.15, 0.3))),
                   fx=float(rng.uniform(-1, 1)), fz=float(rng.uniform(-1, 1)), fy=float(rng.uniform(-1, 1)))
    forces = (f, replace(f, y=Ly - y, fy=-f.fy), replace(f, z=Lz - z, fz=-f.fz), replace(f, y=Ly - y, z=Lz - z, fy=-f.fy, fz=-f.fz))
    points = tuple((float(a), float(b), float(c)) for a, b, c in rng.uniform(0, 1, (6, 3)) * [Lx, Lz, Ly])
    box = _box()
    return replace(box, material=mat, geometry=Geometry(Lx=Lx, Lz=Lz, Ly=Ly), forces=forces, duration=0.3,
                   boundaries=replace(box.boundaries, left=Boundary("free")), receivers=Receivers(points=points),
                   output=replace(box.output, snapshot_times=(0.3,)))


@pytest.mark.parametrize("method", ["fdm o2", "mps paper node", "mps lsmps node"])
def test_unfolded_quarters_equal_whole_runs_on_generated_boxes(method):
    """Coverage beyond the pinned box: 4 generated free boxes (drawn sizes, materials, a drawn Ricker
    force off the nodes with its three mirror images, drawn receivers between the nodes): each run
    whole and as its quarter, unfolded, every variable to 1e-9 of its peak, energies included. A
    half-spacing error in the y-half's force shift fails all three methods here and none of the
    pinned box's cases (which have no force)."""
    module, cfg = QUARTER_METHODS[method]
    rng = np.random.default_rng(17)
    for _ in range(4):
        box = _generated_box(rng)
        quarter, steps = mirror_model(box, 0.02)
        assert [a for a, _ in steps] == ["z", "y"] and len(quarter.forces) == 1
        _same_runs(module.solve(box, cfg), unfold_model(module.solve(quarter, cfg), steps, 0.02))


def test_the_mirror_model_takes_only_the_halves_a_scene_has():
    """mirror_model halves a scene only across the planes it is its own image about at that spacing:
    the 2D plate once (z), the 3D box twice, once (z) where its front and back faces differ, once
    (y) where its top is fixed and its bottom free, not at all where neither plane is a node plane;
    a force pair mirrored in y keeps its back force; the y-half's receivers are |y - Ly/2|."""
    assert [a for a, _ in mirror_model(PLATE, H)[1]] == ["z"]
    box = _box()
    assert [a for a, _ in mirror_model(box, 0.02)[1]] == ["z", "y"] and mirror_model(box, 0.03)[1] == []
    fixed_back = replace(box, boundaries=replace(box.boundaries, back=Boundary("fixed")))
    assert [a for a, _ in mirror_model(fixed_back, 0.02)[1]] == ["z"]
    fixed_top = replace(box, boundaries=replace(box.boundaries, top=Boundary("fixed")))
    assert [a for a, _ in mirror_model(fixed_top, 0.02)[1]] == ["y"]
    w = Wavelet("ricker", amplitude=1.0, period=0.2)
    f = PointForce(x=0.15, z=0.08, y=0.15, wavelet=w, fx=0.3, fz=0.0, fy=1.0)
    pair = replace(box, forces=(f, replace(f, y=0.01, fy=-1.0)))
    half = mirror_half(pair, 0.02, "y")
    assert len(half.forces) == 1 and half.forces[0].y == pytest.approx(0.07)
    assert mirror_half(replace(box, forces=(f,)), 0.02, "y") is None
    np.testing.assert_allclose([p[2] for p in mirror_half(box, 0.02, "y").receivers.coordinates()],
                               [abs(p[2] - 0.08) for p in box.receivers.coordinates()])


def test_a_force_pair_near_the_plane_runs_whole():
    """A mirrored pair of forces 1.6 spacings from the plane: the order-4 FDM's spread of each force
    crosses it and the half differed from the whole run by 3 %, so mirror_half gives no half there;
    at 3.2 spacings the half is exact (1e-9 of the peak)."""
    w = Wavelet("ricker", amplitude=1.0, period=0.25)
    def pair(dz):
        up = PointForce(x=0.048, z=0.1 + dz, wavelet=w, fx=0.3, fz=1.0)
        return replace(PLATE, geometry=Geometry(Lx=0.2, Lz=0.2), boundaries=replace(PLATE.boundaries, left=Boundary("free")),
                       forces=(up, replace(up, z=0.1 - dz, fz=-1.0)), receivers=Receivers(), duration=0.4)
    assert mirror_half(pair(1.6 * 0.02), 0.02) is None
    cfg = fdm.FDMConfig(spacing=0.02, order=4, courant=0.4)
    whole, s = fdm.solve(pair(3.2 * 0.02), cfg), pair(3.2 * 0.02)
    half = unfold_half(fdm.solve(mirror_half(s, 0.02), cfg), s, 0.02)
    for v in ("ux", "uz"):
        np.testing.assert_allclose(half[v].values, whole[v].values, atol=1e-9 * float(np.abs(whole[v]).max()), rtol=0)
