"""Lamb's problem on the free block both solvers run (scene lamb_block, study studies/lamb.py)."""
from dataclasses import replace

import numpy as np
import pytest

import fdm
import mps
from compare.exact import lamb_misfits
from scene import load_scene
from scene.presets import lamb_block_reflection_margin

SCENE = load_scene("lamb_block")
SURFACE = np.isclose([z for _, z in SCENE.receivers.coordinates()], SCENE.geometry.Lz)


def _worst_surface(ds):
    return float(np.max(lamb_misfits(ds, "peak")[np.r_[SURFACE, SURFACE]]))


def test_no_edge_reflection_reaches_a_receiver_within_the_run():
    """Theory (image sources): the first P wave reflected by the left, right or bottom edge
    reaches the nearest receiver after the run ends, by 0.049 s; a block 0.2 m shallower would
    let the bottom reflection in, and the margin sees it."""
    margin = lamb_block_reflection_margin(SCENE)
    assert 0.0 < margin == pytest.approx(0.0495, abs=1e-3)
    lower = lambda z: z - 0.2
    shallow = replace(SCENE, geometry=replace(SCENE.geometry, Lz=lower(SCENE.geometry.Lz)),
                      forces=(replace(SCENE.forces[0], z=lower(SCENE.forces[0].z)),),
                      receivers=replace(SCENE.receivers, points=tuple((x, lower(z)) for x, z in SCENE.receivers.points)))
    assert lamb_block_reflection_margin(shallow) < 0.0


@pytest.mark.slow
def test_fdm_lamb_block_at_20_points_per_wavelength():
    """FDM o2 on the free block at h = 0.00625 m (19.8 points per cS wavelength at 2.5 f0): the
    worst peak-normalised surface misfit against the exact solution is 1.50 % (measured); bound
    2 %, a regression pin. The order (1.98 from 10 to 20 points) is the study's measure."""
    ds = fdm.solve(SCENE, fdm.FDMConfig(spacing=0.00625, order=2))
    assert _worst_surface(ds) < 0.02


@pytest.mark.slow
def test_mps_lamb_block_at_20_points_per_wavelength():
    """MPS (the paper's scheme) on the free block at h = 0.00625 m: the worst peak-normalised
    surface misfit is 14.2 % (measured; 31.5 % at 10 points); bound 16 %, a regression pin. The
    published anchor, Takekawa et al. (2013), matches Lamb's problem at about 20 particles per
    wavelength with a different MPS solid; this model does not reach that here."""
    ds = mps.solve(SCENE, mps.MPSConfig(spacing=0.00625))
    worst = _worst_surface(ds)
    assert 0.10 < worst < 0.16
