"""The lsmps operator on the lattice (mps.lsmps_scheme, mps._lsmps: a constant stencil inside, own
rows at faces, corners, halos and cracks) against the bond-list operator over every particle's
whole bond list (mps._reference.use_bond_lists), on every scene of the solvers' catalogue that
lsmps models (2D and 3D), on Lamb's block and on a 3D box with absorbing faces, both layouts; and
the rows it builds against the whole list's."""
from dataclasses import replace

import numpy as np
import pytest
from cases import LAMB_BLOCK, plain
from catalogue import ABSORBING, CATALOGUE

import mps
from mps._reference import use_bond_lists
from mps.bonds import frame_bonds, lattice_bonds, own_rows
from scene import Boundary, ConfigError, SceneError

SCENES = [(label, scene) for label, scene, *_ in CATALOGUE if not scene.layers]
_released = next(s for label, s in SCENES if "released" in label)
_box = next(s for label, s in SCENES if label == "3D box, force")
# and a held drive meeting a symmetry edge, which the cell layout serves
SCENES += [("Lamb's block", plain(LAMB_BLOCK)),
           ("3D absorbing faces and a force", replace(_box, boundaries=replace(ABSORBING, back=Boundary("free")))),
           ("2D symmetry edge and a held drive", replace(_released, boundaries=replace(
               _released.boundaries, top=replace(_released.boundaries.top, after="hold"), right=Boundary("free"))))]


@pytest.mark.parametrize("n", [{"z": 9, "x": 13}, {"z": 4, "x": 7}, {"z": 30, "x": 5}, {"z": 6, "y": 7, "x": 8}])
def test_the_rows_built_without_the_whole_list_are_its_rows(n):
    """frame_bonds builds, without the whole list, exactly lattice_bonds' rows of the particles
    within reach of the box and empty rows elsewhere; own_rows of the whole list gives the same
    (every array equal, 2D and 3D, lattices thinner than two reaches included)."""
    axes = tuple(a for a in ("z", "y", "x") if a in n)
    whole = lattice_bonds(n, 0.01, axes, 2.1)
    frame, trimmed = frame_bonds(n, 0.01, axes, 2.1), own_rows(whole, n, axes, 2.1)
    counts = np.diff(frame.indptr)
    for name in ("indptr", "indices", "r0", "dist", "w"):
        np.testing.assert_array_equal(getattr(frame, name), getattr(trimmed, name), err_msg=name)
    for i in np.flatnonzero(counts):
        a, b = slice(whole.indptr[i], whole.indptr[i + 1]), slice(frame.indptr[i], frame.indptr[i + 1])
        np.testing.assert_array_equal(whole.indices[a], frame.indices[b])
        np.testing.assert_array_equal(whole.r0[a], frame.r0[b])
    inner = np.diff(whole.indptr) == np.diff(whole.indptr).max()
    assert not counts[inner].any() or min(n.values()) <= 4  # the complete rows are left to the stencil


def _runs(scene, layout, dtype):
    # absorbing layers 5 rows wide (the scene default, 1.75 wavelengths, would make the 3D box's halo 20x its body)
    config = mps.MPSConfig(spacing=0.01 if scene.geometry.Lx < 2 else 0.05, scheme="lsmps", layout=layout, dtype=dtype,
                           courant=0.3, absorbing_width=5)
    try:
        runs = [mps.MPSRun(scene, config) for _ in range(2)]
    except (ConfigError, SceneError):
        return None
    use_bond_lists(runs[1])
    rng = np.random.default_rng(5)
    du, v = rng.standard_normal(runs[0].pos.shape), rng.standard_normal(runs[0].vel.shape)
    for run in runs:
        run.pos[:] = run.x0 + 1e-5 * run.l0 * du
        run.vel[:] = 1e-3 * v
    return runs


@pytest.mark.parametrize("layout", ["node", "cell"])
def test_the_lattice_operator_gives_the_bond_lists_fields(layout):
    """After 9 steps from random displacements and velocities (drives, forces and releases acting
    through the run's own steps), positions, velocities, accelerations and the fits' strain and
    rotation of the lattice operator equal the bond-list operator's to rounding (relative 1e-10
    of each field's largest value, float64) on every catalogue scene lsmps models in this layout;
    at least five scenes per layout."""
    met = []
    for label, scene in SCENES:
        runs = _runs(scene, layout, "float64")
        if runs is None:
            continue
        for run in runs:
            run.n = 3
            run.advance(9)
        got, want = runs
        fields = {"pos": (got.pos, want.pos), "vel": (got.vel, want.vel), "acc": (got.acc, want.acc),
                  "strain": (got.scheme.volumetric_strain(got.particles), want.scheme.volumetric_strain(want.particles)),
                  "rotation": (got.scheme.rotation(got.particles), want.scheme.rotation(want.particles))}
        for name, (a, b) in fields.items():
            scale = float(np.abs(b - (want.x0 if name == "pos" else 0.0)).max())
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-10 * scale, err_msg=f"{label}: {name}")
        met.append(label)
    assert len(met) >= 5 and sum(label.startswith("3D") for label in met) >= 2, met


def test_the_lattice_operator_in_float32_stays_at_float32_rounding():
    """The float32 lattice operator against the bond-list operator in float32 on the plate with a
    released drive: the accelerations of one pass agree to 1e-5 of their largest value (float32's
    rounding over a dozen blocks, not an operator difference, which would be O(1))."""
    scene = next(s for label, s in SCENES if "released" in label)
    got, want = _runs(scene, "node", "float32")
    for run in (got, want):
        run.accelerations()
    scale = float(np.abs(want.acc).max())
    np.testing.assert_allclose(got.acc, want.acc, rtol=0, atol=1e-5 * scale)


def test_only_the_rows_the_stencil_cannot_apply_are_built():
    """On the 1 m plate at h = 5 mm (39 x 201 particles) the run holds own rows for the particles
    within two rows of the box alone, and a cracked plate adds the rows next to its crack."""
    run = mps.MPSRun(replace(plain(CATALOGUE[0][1])), mps.MPSConfig(spacing=0.005, scheme="lsmps"))
    nz, nx = run.stencil.nz, run.stencil.nx
    assert len(run.scheme.op.own) == nz * nx - (nz - 4) * (nx - 4)
    cracked = next(s for label, s in SCENES if "internal" in label)
    crun = mps.MPSRun(cracked, mps.MPSConfig(spacing=0.01, scheme="lsmps"))
    frame = crun.stencil.nz * crun.stencil.nx - (crun.stencil.nz - 4) * (crun.stencil.nx - 4)
    assert len(crun.scheme.op.own) > frame + len(crun.face_copies)


@pytest.mark.parametrize("dims, layout", [(2, "node"), (2, "cell"), (3, "node")])
def test_the_even_stencil_is_the_whole_stencil(dims, layout):
    """The interior operator holds only second derivatives, so on the lattice's symmetric
    neighbourhood its blocks are even (B_-k = B_k) and K applies them once per pair of offsets
    (mps._lsmps, `even`); that path is the one the runs take (B_even set), and it gives the whole
    stencil's K y to rounding (1e-12 of the largest value) on random fields, including where the
    own rows take over. The test above holds the runs to the bond lists through this path too.
    y_i counted once instead of twice in the even sum fails both (seen)."""
    scene = next(s for label, s in SCENES if label == ("3D box, force" if dims == 3 else "Lamb's block"))
    run = mps.MPSRun(scene, mps.MPSConfig(spacing=0.01 if scene.geometry.Lx < 2 else 0.05, scheme="lsmps", layout=layout))
    op = run.scheme.op
    assert op.B_even is not None and len(op.B_even) == len(op.off) // 2
    y = np.random.default_rng(2).standard_normal((dims, len(run.x0)))
    even, whole = np.zeros((len(run.x0), dims)), np.zeros((len(run.x0), dims))
    op.apply(y, even)
    op._blocks(y, op.B, op.B_own, whole)
    np.testing.assert_allclose(even, whole, rtol=0, atol=1e-12 * np.abs(whole).max())
