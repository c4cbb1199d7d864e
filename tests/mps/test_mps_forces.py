"""Where a point force acts on the particles (mps.run.MPSRun._forces): shared by the lattice's
linear interpolation weights at its point, so that it is the traction of the faces it lies on."""
from dataclasses import replace

import numpy as np
import pytest

import mps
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
        np.testing.assert_allclose(a, run.scheme.S[i] @ (0.5 * np.array([0.0, -1.0])) / run.l0, rtol=1e-12)
