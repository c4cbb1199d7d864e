"""Lamb's problem on the free block (scene lamb_block, study studies/lamb.py): the FDM's surface misfit."""

import pytest
from cases import LAMB_BLOCK as SCENE
from cases import worst_lamb_surface_misfit as _worst_surface

import fdm


@pytest.mark.slow
def test_fdm_lamb_block_at_20_points_per_wavelength():
    """FDM o2 on the free block at h = 0.00625 m (19.8 points per cS wavelength at 2.5 f0): the
    worst peak-normalised surface misfit against the exact solution is 1.50 % (measured); bound
    2 %, a regression pin. The order (1.98 from 10 to 20 points) is the study's measure."""
    ds = fdm.solve(SCENE, fdm.FDMConfig(spacing=0.00625, order=2))
    assert _worst_surface(ds) < 0.02


