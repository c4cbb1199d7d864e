"""Lamb's problem on the free block (scene lamb_block, study studies/lamb.py): the MPS's surface misfit."""

import pytest
from cases import LAMB_BLOCK as SCENE
from cases import worst_lamb_surface_misfit as _worst_surface

import mps


@pytest.mark.slow
def test_mps_lamb_block_at_20_points_per_wavelength():
    """MPS (the paper's scheme) on the free block at h = 0.00625 m: the worst peak-normalised
    surface misfit is 14.2 % (measured; 31.5 % at 10 points); bound 16 %, a regression pin. The
    published anchor, Takekawa et al. (2013), matches Lamb's problem at about 20 particles per
    wavelength with a different MPS solid; this model does not reach that here."""
    ds = mps.solve(SCENE, mps.MPSConfig(spacing=0.00625))
    worst = _worst_surface(ds)
    assert 0.10 < worst < 0.16
