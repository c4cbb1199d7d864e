"""The S0 speed of the particle strip from its Bloch-periodic eigenproblem (mps/strip.py)."""
import numpy as np
import pytest
from scipy.optimize import brentq

import mps
from compare import guided_wave_speeds
from compare.speeds import s0_dispersion
from mps import MPSConfig, strip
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


def _eigen_root(cfg, rows, f):
    """The S0 root by the whole eigendecomposition at every wavenumber (strip.s0_omega) over the
    whole range of speeds: the reference for the followed mode."""
    K, basis, w = strip.column_blocks(MAT, cfg, rows), symmetric_basis(rows), 2 * np.pi * f
    k = brentq(lambda k: strip.s0_omega(K, basis, k, cfg.spacing) - w, w / (1.5 * MAT.cp(2)),
               min(w / (0.3 * MAT.cs()), 0.5 * np.pi / cfg.spacing), xtol=1e-13 * w / MAT.cs())
    return w / k


@pytest.mark.parametrize("scheme", ["paper", "corrected", "tlsph", "lsmps"])
def test_the_followed_s0_root_is_the_eigendecompositions_root(scheme):
    """s0_phase_speed follows the S0 mode by inverse iteration between wavenumbers; its speeds equal
    the roots found with the whole eigendecomposition at every wavenumber to 1e-9 (measured
    1e-13-2e-11 on the finest strips), each scheme, both layouts."""
    for layout, rows in (("node", 20), ("cell", 19)):
        cfg = MPSConfig(spacing=0.01, scheme=scheme, layout=layout)
        speeds = s0_phase_speed(MAT, cfg, rows, FREQS)
        np.testing.assert_allclose(speeds, [_eigen_root(cfg, rows, f) for f in FREQS], rtol=1e-9, atol=0)


def test_a_followed_mode_that_is_not_s0_is_caught_at_the_root(monkeypatch):
    """When the inverse iteration settles on another symmetric mode (forced here: it returns the
    eigenpair next above S0's), the check at the root against the whole eigendecomposition finds it
    and the root is found again: the speeds are still S0's. Without that check they are not (seen)."""
    def another_mode(A, value, vec):
        eig, vecs = np.linalg.eig(A)
        s0 = strip.s0_mode(A, strip.uniform_ux(strip.symmetric_basis(20)))[0]
        above = np.flatnonzero(eig.real > s0.real * (1 + 1e-6))
        j = above[np.argmin(eig.real[above])]
        return complex(eig[j]), vecs[:, j] / np.linalg.norm(vecs[:, j])

    cfg = MPSConfig(spacing=0.01)
    monkeypatch.setattr(strip, "followed_mode", another_mode)
    np.testing.assert_allclose(s0_phase_speed(MAT, cfg, 20, FREQS), [_eigen_root(cfg, 20, f) for f in FREQS], rtol=1e-9)
