"""Where a point force acts on the particles (mps.run.MPSRun._forces): shared by the lattice's
linear interpolation weights at its point, so that it is the traction of the faces it lies on."""
from dataclasses import replace

import numpy as np
import pytest
from exact_cases import lamb_case

import mps
from compare.exact import exact_traces
from mps.sources import force_shares
from scene import load_scene


def _shares(layout: str, x: float, scheme: str = "paper", spacing: float = 0.0125):
    """{particle: its share of the force} and the run, for Lamb's load moved to x."""
    scene = load_scene("lamb_block")
    scene = replace(scene, forces=(replace(scene.forces[0], x=x),))
    run = mps.MPSRun(scene, mps.MPSConfig(spacing=spacing, scheme=scheme, layout=layout))
    direction = np.array([scene.forces[0].fx, scene.forces[0].fz])
    direction = direction / np.linalg.norm(direction)
    return {i: float(np.dot(a * run.mass_i[i], direction)) for i, a, _ in run.forces}, run, scene


@pytest.mark.parametrize("layout, x, expected", [
    ("node", 1.55, 1),                # on a node: all of it on that particle
    ("cell", 1.55, 2),                # on the corner of two top faces: half on each
    ("cell", 1.55 + 0.00625, 1),      # at a face's middle: all on that face's particle
    ("cell", 1.55 + 0.003125, 2),     # a quarter along: 3/4 and 1/4
])
def test_a_surface_force_is_shared_by_the_faces_it_lies_on(layout, x, expected):
    """The shares sum to the force, fall on the top row's particles only (the face the load sits
    on, not a particle l0/2 off it), and are the linear weights of the load point between the
    particles' face centres; a force at the corner of two faces is split equally, as symmetry
    requires (the nearest particle alone, an arbitrary one of the two, is l0/2 off)."""
    shares, run, scene = _shares(layout, x)
    assert len(shares) == expected
    assert sum(shares.values()) == pytest.approx(1.0, rel=1e-12)
    top = run.x0[:, 1].max()
    for i, share in shares.items():
        assert run.x0[i, 1] == pytest.approx(top)
        assert share == pytest.approx(1.0 - abs(run.x0[i, 0] - x) / run.l0, rel=1e-12)


def test_the_lsmps_surface_force_is_the_traction_of_its_faces():
    """lsmps turns each share into a traction on its particle's face (its fit's S), so the
    acceleration of a share is S (w F) / l0: linear in the share."""
    shares, run, _ = _shares("cell", 1.55, scheme="lsmps")
    assert len(shares) == 2
    for i, a, _ in run.forces:
        np.testing.assert_allclose(a, run.scheme.op.traction_response(i) @ (0.5 * np.array([0.0, -1.0])) / run.l0, rtol=1e-12)


@pytest.mark.parametrize("scheme", ["paper", "corrected", "tlsph", "lsmps"])
@pytest.mark.parametrize("layout", ["node", "cell"])
@pytest.mark.parametrize("x", [1.55 + 0.0043, 0.0037, 3.1 - 0.0021])
def test_every_scheme_shares_a_force_with_the_points_first_moment(scheme, layout, x):
    """On every scheme and both layouts, a surface force off the lattice (mid-face, and within a
    spacing of the left and right corners): the shares sum to the force and their centre is the
    load point (sum w_i x_i = x_s, the first moment a second-order scheme needs of a discrete
    delta; mpsfdm.shared.lattice.lagrange_weights is the FDM's counterpart), on the top row only.
    A share snapped to the nearest particle fails the centre by up to l0 / 2."""
    _, run, scene = _shares(layout, x, scheme=scheme)
    idx, w = force_shares(run.x0, run.l0, scene.forces[0])
    xi = run.x0[idx, 0]
    top = run.x0[:, 1].max()
    assert w.sum() == pytest.approx(1.0, rel=1e-12)
    assert np.all(np.isclose(run.x0[idx, 1], top))
    assert [i for i, *_ in run.forces] == list(idx)  # every share acts, on its own particle
    inside = run.x0[:, 0].min() <= x <= run.x0[:, 0].max()  # the cell layout's first face centre is l0/2 in
    if inside:
        assert float(w @ xi) == pytest.approx(x, abs=1e-12)


@pytest.mark.slow
def test_lsmps_tangential_surface_load_converges_to_lambs_solution():
    """A tangential line load (fx = 1, fz = 0) on a free block's surface, off the lattice, with lsmps:
    the constrained fit's traction rows carry a shear component (the face traction S F / l0), and
    the traces converge to the exact half-space solution (compare.exact.lamb_line_load with its
    shear traction sigma_xd = -F_x) at order >= 1.85 from 10 to 20 points per wavelength
    (measured 5.76 / 1.51 %, order 1.93; the normal load on the same block 4.74 / 1.22 %, 1.95).
    A sign error in the shear traction, in the solver or in the exact solution, fails it."""
    sc = lamb_case("tangential", 0.25, 0.5, 0.0173, (0.15, 0.27), 0.15).scene
    sc = replace(sc, forces=(replace(sc.forces[0], fx=1.0, fz=0.0),))
    errs = []
    for h in (0.0125, 0.00625):
        ds = mps.solve(sc, mps.MPSConfig(spacing=h, scheme="lsmps"))
        ex = exact_traces(ds)
        v = np.concatenate([ds.trace_ux.values, ds.trace_uz.values])
        errs.append(np.linalg.norm(v - ex) / np.linalg.norm(ex))
    assert np.log2(errs[0] / errs[1]) >= 1.85 and errs[1] < 0.02, errs
