"""The 2D lattice passes' own rules (mps._stencil, mps._stencil_remedies): the half angles of the
frame against libm, and a summation order that does not depend on the thread count. Their equality
with the bond-list passes is tests/mps/test_schemes.py's."""
from dataclasses import replace

import numba
import numpy as np
import pytest

from mps import MPSConfig, MPSRun
from mps._stencil import CHUNK_ROWS, lattice_frame_2d
from mpsfdm.shared.jit import numba_threads
from scene import Boundary, Output, Receivers, load_scene


@pytest.mark.parametrize("dtype, ulps", [("float64", 2), ("float32", 1)])
def test_the_frames_half_angles_equal_libms(dtype, ulps):
    """The frame's cos and sin of theta/2 (a Taylor series below SERIES_REACH, libm above it) equal
    numpy's within `ulps` units in the last place of the value, on a dense sweep through the series'
    reach and far beyond it (|theta| to 2 rad, where the series alone is off by 1e-10) and on small
    random angles. A wrong coefficient of the h^4 or h^5 term, or libm's redo of the larger angles
    left out, fails it (seen); the last terms (h^11, h^12) are below rounding at the reach, so no
    test can see them."""
    rng = np.random.default_rng(4)
    theta = np.concatenate([np.linspace(-2.0, 2.0, 80001), 1e-3 * rng.standard_normal(2000),
                            [3.0, -2.5, 1.0]]).astype(dtype)
    frame = np.zeros((4, len(theta)), dtype)
    pos = rng.standard_normal((len(theta), 2)).astype(dtype)
    lattice_frame_2d(pos, theta, frame)
    half = theta.astype(np.float64) / 2
    for row, exact in ((2, np.cos(half)), (3, np.sin(half))):
        ulp = np.spacing(np.abs(exact).astype(dtype)).astype(np.float64)
        err = np.abs(frame[row].astype(np.float64) - exact)
        assert np.all(err <= ulps * ulp + 0.5 * ulp), (row, float(np.max(err / ulp)))
    np.testing.assert_array_equal(frame[:2], pos.T)


def _passes(scene, config: MPSConfig, threads: int) -> list[np.ndarray]:
    """p, acc and alpha after one set of passes from a random deformation, on `threads` threads."""
    run = MPSRun(scene, config)
    assert run.stencil is not None
    rng = np.random.default_rng(8)
    run.pos += (1e-5 * rng.standard_normal(run.pos.shape)).astype(config.dtype)
    run.theta[:] = 1e-3 * rng.standard_normal(len(run.theta))
    with numba_threads(threads):
        run.accelerations()
    return [run.p.copy(), run.acc.copy(), run.alpha.copy()]


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two numba threads")
@pytest.mark.parametrize("variant", [{}, {"pressure": "pj"}, {"scheme": "corrected"}, {"scheme": "tlsph"}])
def test_the_lattice_passes_do_not_depend_on_the_thread_count(variant):
    """Each bond is evaluated once and added to both its ends, in chunks of CHUNK_ROWS rows whose
    even and odd ones run apart (mps._stencil): on 1 and on 2 threads the pressures, accelerations
    and angular accelerations are bit for bit the same, on a block of 4.5 chunks' rows (a chunk
    writing into its neighbour's rows while that one runs would show as a difference from run to
    run, an order set by the threads as a difference here)."""
    plate = load_scene("uenishi2009")
    h = 0.005
    nz = int(4.5 * CHUNK_ROWS)
    scene = replace(plate, geometry=replace(plate.geometry, Lx=40 * h, Lz=(nz - 1) * h),
                    boundaries=replace(plate.boundaries, left=Boundary("free")), receivers=Receivers(), output=Output())
    config = MPSConfig(spacing=h, **variant)
    one, two = _passes(scene, config, 1), _passes(scene, config, 2)
    for a, b in zip(one, two):
        np.testing.assert_array_equal(a, b)
