"""The S0 speed of the particle strip from its Bloch-periodic eigenproblem (mps/strip.py)."""
import numpy as np
import pytest

import mps
from compare import guided_wave_speeds
from compare.speeds import s0_dispersion
from mps import MPSConfig
from mps.strip import s0_phase_speed, symmetric_basis
from scene import load_scene

SCENE = load_scene("plate_s0")
MAT, T = SCENE.material, SCENE.geometry.Lz
FREQS = (1.6, 1.8, 2.0)


def _errors(cfg, hs, thickness):
    return np.array([s0_phase_speed(MAT, MPSConfig(spacing=h, **cfg), round(T / h) + 1, FREQS)
                     / s0_dispersion(FREQS, thickness(h), MAT.cp(2), MAT.cs()) - 1 for h in hs])


def _slopes(hs, err):
    return np.polyfit(np.log(hs), np.log(np.abs(err)), 1)[0]


def test_symmetric_basis_is_orthonormal_and_mirror_invariant():
    """Each basis vector is unit, orthogonal to the others, and unchanged by the mid-plane mirror
    (row r -> rows-1-r, ux -> ux, uz -> -uz, theta -> -theta); odd and even row counts."""
    for rows in (6, 7):
        B = symmetric_basis(rows)
        np.testing.assert_allclose(B.T @ B, np.eye(B.shape[1]), atol=1e-14)
        P = np.zeros((3 * rows, 3 * rows))
        for r in range(rows):
            for q, s in ((0, 1), (1, -1), (2, -1)):
                P[3 * (rows - 1 - r) + q, 3 * r + q] = s
        np.testing.assert_allclose(P @ B, B, atol=1e-14)
        assert B.shape[1] == (3 * rows - (1 if rows % 2 else 0)) // 2


def test_first_order_term_is_geometry_for_tlsph_and_surface_for_the_paper_scheme():
    """Against Rayleigh-Lamb at the scene's 0.19 m every scheme's eigen S0 error falls at first
    order (slopes 1.0-1.2 measured, bound 0.85-1.35): the particles fill 0.19 m + l0. Against that
    filled thickness TLSPH (a = 1) falls at second order (2.02-2.11, bound >= 1.85), while the
    paper's scheme stays first order (1.03-1.14): its first-order term is the surface operator.
    Measured slopes over l0 = 0.01, 0.005, 0.0025 m; the bounds are regression pins around them."""
    hs = np.array([0.01, 0.005, 0.0025])
    for cfg in ({}, {"scheme": "tlsph"}):
        scene_slopes = [_slopes(hs, e) for e in _errors(cfg, hs, lambda h: T).T]
        assert all(0.85 < s < 1.35 for s in scene_slopes), (cfg, scene_slopes)
    paper = [_slopes(hs, e) for e in _errors({}, hs, lambda h: T + h).T]
    tlsph = [_slopes(hs, e) for e in _errors({"scheme": "tlsph"}, hs, lambda h: T + h).T]
    assert all(0.85 < s < 1.35 for s in paper), paper
    assert all(s >= 1.85 for s in tlsph), tlsph


@pytest.mark.slow
def test_eigen_s0_agrees_with_the_line_measurement_of_a_transient_run():
    """End to end: the paper scheme's eigen S0 speed at l0 = 0.01 m agrees with the phase velocity
    measured along the middle line of a driven transient run (compare.speeds, through the time
    loop and every kernel) to within 0.6 % at each frequency: the line estimator's floor and the
    drive (measured differences 0.40-0.51 %; the bound is a pin around them)."""
    eigen = s0_phase_speed(MAT, MPSConfig(spacing=0.01), round(T / 0.01) + 1, FREQS)
    line = guided_wave_speeds(mps.solve(SCENE, MPSConfig(spacing=0.01)), "middle", FREQS, T).phase_velocity.values
    assert np.all(np.abs(line / eigen - 1) < 6e-3), line / eigen - 1
