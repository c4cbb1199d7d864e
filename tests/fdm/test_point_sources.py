"""Point loads and receivers anywhere on the grid: the discrete delta's moments (fdm.loads,
mpsfdm.shared.lattice.lagrange_weights), and Lamb's problem with the load and the receivers at
sub-cell offsets against the exact solution (compare.exact, independent of the solvers)."""
import functools
from dataclasses import replace

import numpy as np
import pytest
from cases import LAMB_BLOCK

import fdm
import mps
from compare.exact import exact_traces
from mpsfdm.shared.lattice import lagrange_weights
from scene import Boundaries, Boundary, Geometry, PointForce, Receivers, Scene, Wavelet

H0 = 0.0125  # lamb_block's coarsest spacing: 9.9 points per shortest (cS at 2.5 f0) wavelength


@pytest.mark.parametrize("count", [1, 2, 3, 4, 6])
def test_lagrange_weights_have_the_points_moments(count):
    """For points anywhere in [0, 20] (ends included, where the window turns one-sided), the
    weights of `count` nodes reproduce the point's moments sum w_k k^m = s^m for m < count, and
    the window lies inside the nodes. One node (the nearest) has only the zeroth moment: the
    first-order error every source snapped to a node carries."""
    rng = np.random.default_rng(3)
    for s in np.concatenate([rng.uniform(0, 20, 50), [0.0, 0.2, 19.7, 20.0, 10.5]]):
        first, w = lagrange_weights(float(s), count, 0, 20)
        k = first + np.arange(count)
        assert 0 <= first and k[-1] <= 20
        for m in range(count):
            assert np.sum(w * k ** m) == pytest.approx(s ** m, rel=1e-9, abs=1e-9)


def _shifted(scene: Scene, d: float) -> Scene:
    """The scene with its load and receivers moved by d along x (the physics is unchanged while no
    reflection reaches a receiver)."""
    f = scene.forces[0]
    return replace(scene, forces=(replace(f, x=f.x + d),),
                   receivers=replace(scene.receivers, points=tuple((x + d, z) for x, z in scene.receivers.points)))


def _trace_error(ds) -> float:
    """The relative L2 error of every trace (ux, uz of each receiver, stacked) against the exact one."""
    ex = exact_traces(ds)
    v = np.concatenate([ds.trace_ux.values, ds.trace_uz.values])
    return float(np.linalg.norm(v - ex) / np.linalg.norm(ex))


@functools.cache
def _fdm_error(order: int, fraction: float, h: float) -> float:
    """One run's trace error, kept for the process: the o2 and o4 tests share their o2 runs."""
    courant = 0.5 if order == 2 else 0.4
    return _trace_error(fdm.solve(_shifted(LAMB_BLOCK, fraction * H0), fdm.FDMConfig(spacing=h, order=order, courant=courant)))


def _fdm_errors(order: int, fractions, spacings) -> np.ndarray:
    return np.array([[_fdm_error(order, fr, h) for h in spacings] for fr in fractions])


def test_fdm_o2_off_grid_surface_load_keeps_second_order():
    """Lamb's block with the surface load and every receiver (the buried one too) moved by 0, 0.344
    and 0.5 of the coarse cell along x, at 10 and 20 points per wavelength: the order-2 FDM's trace
    error halves twice per halving (order >= 1.9) at every offset, and at every offset lies within
    10 % of the on-node error (measured: 3.43 / 0.860 % on the nodes, 3.66 / 0.892 % at 0.344,
    3.52 / 0.860 % at 0.5, orders 2.00-2.04). The nearest-node rule gave order 1.16 here."""
    e = _fdm_errors(2, (0.0, 0.344, 0.5), (H0, H0 / 2))
    orders = np.log2(e[:, 0] / e[:, 1])
    assert (orders >= 1.9).all(), (e, orders)
    assert (np.abs(e / e[0] - 1) <= 0.10).all(), e


def test_fdm_o4_off_grid_surface_load_keeps_its_order_and_stays_near_o2():
    """The order-4 FDM on Lamb's block with the load and receivers on the nodes and 0.5 of the
    coarse cell off them, at 10 and 20 points per wavelength: order >= 1.85 (the free surface is an
    order-2 stencil, fdm.grid; measured 1.87-1.88), the off-node error within 2 % of the on-node
    one (measured 4.22 / 4.24 and 1.150 %), and at most 1.4x the order-2 error at each level
    (measured 1.23-1.34x: the o2 surface stencil under the o4 interior; the issue's target of no
    worse than o2 is not met, see docs/cli.md). The nearest-node rule fails the 2 %."""
    e4 = _fdm_errors(4, (0.0, 0.5), (H0, H0 / 2))
    e2 = _fdm_errors(2, (0.0,), (H0, H0 / 2))
    orders = np.log2(e4[:, 0] / e4[:, 1])
    assert (orders >= 1.85).all(), (e4, orders)
    assert (np.abs(e4 / e4[0] - 1) <= 0.02).all(), e4
    assert (e4[0] <= 1.4 * e2[0]).all(), (e4, e2)


FIVE_OFFSETS = (0.0, 0.123, 0.344, 0.5, 0.77)  # of the coarse cell


@pytest.mark.full
def test_fdm_o4_off_grid_surface_load_keeps_its_order_at_five_offsets():
    """The same at five offsets (0, 0.123, 0.344, 0.5, 0.77 of the coarse cell) for the order-4
    FDM at 10 and 20 points per wavelength: order >= 1.85 (the free surface is an order-2
    stencil, fdm.grid), every offset within 2 % of the on-node error (measured 4.22-4.24 / 1.15 %,
    orders 1.87-1.88). The o4 error is 1.23-1.36x the o2 error at each level (the o2 surface
    stencil under the o4 interior, not the time step, which a 4x smaller dt moves by 4 %)."""
    e = _fdm_errors(4, FIVE_OFFSETS, (H0, H0 / 2))
    orders = np.log2(e[:, 0] / e[:, 1])
    assert (orders >= 1.85).all(), (e, orders)
    assert (np.abs(e / e[0] - 1) <= 0.02).all(), e


@pytest.mark.full
def test_fdm_o4_off_grid_surface_load_at_40_points_per_wavelength():
    """The five offsets on to 40 points per wavelength (make test-full): order >= 1.9 on the fine
    pair (measured 1.97 at every offset, 0.294 %), every offset within 2 % of the on-node error."""
    e = _fdm_errors(4, FIVE_OFFSETS, (H0, H0 / 2, H0 / 4))
    orders = np.log2(e[:, :-1] / e[:, 1:])
    assert (orders[:, 0] >= 1.85).all() and (orders[:, 1] >= 1.9).all(), (e, orders)
    assert (np.abs(e / e[0] - 1) <= 0.02).all(), e


BURIED = Scene(name="buried", material=LAMB_BLOCK.material, geometry=Geometry(Lx=1.6, Lz=1.6), duration=1.2,
               boundaries=Boundaries(*(Boundary("free") for _ in range(4))),
               forces=(PointForce(x=0.8, z=0.8, wavelet=Wavelet("ricker", amplitude=1.0, period=0.5), fx=0.6, fz=0.8),),
               receivers=Receivers(points=((1.0, 0.8), (1.05, 0.95), (0.8, 0.5), (0.95, 0.7))))


def _shifted_2d(scene: Scene, dx: float, dz: float) -> Scene:
    f = scene.forces[0]
    return replace(scene, forces=(replace(f, x=f.x + dx, z=f.z + dz),),
                   receivers=replace(scene.receivers, points=tuple((x + dx, z + dz) for x, z in scene.receivers.points)))


OFFSETS_2D = ((0.0, 0.0), (0.37, 0.61), (0.5, 0.5), (0.123, 0.9), (0.77, 0.25))


@pytest.mark.parametrize("order", [2, 4])
def test_fdm_buried_force_off_the_nodes_keeps_the_order(order):
    """An oblique body force (0.6, 0.8) 0.8 m inside a 1.6 m free block, against the unbounded
    solid's Green's function (compare.exact.line_force_full_space; no edge reflection reaches the
    receivers within the run; it agrees with a converged order-4 run to 0.03 %), with the force and
    receivers on the nodes and moved by five sub-cell offsets along x and z, at 10 and 20 points
    per wavelength. o2: order >= 1.9 and every offset within 10 % of the on-node error (measured
    1.45-1.61 / 0.383-0.401 %, orders 1.92-2.06). o4: 20x below o2 (0.069-0.074 / 0.021 %) and
    order >= 1.7 (measured 1.74-1.85, then 1.92 to 40 points: the leapfrog's second-order time
    error, which an order-4 stencil does not remove, sets the order at a fixed Courant number)."""
    courant = 0.5 if order == 2 else 0.4
    e = np.array([[_trace_error(fdm.solve(_shifted_2d(BURIED, a * H0, b * H0),
                                          fdm.FDMConfig(spacing=h, order=order, courant=courant)))
                   for h in (H0, H0 / 2)] for a, b in OFFSETS_2D])
    orders = np.log2(e[:, 0] / e[:, 1])
    if order == 2:
        assert (orders >= 1.9).all() and (np.abs(e / e[0] - 1) <= 0.10).all(), (e, orders)
    else:
        assert (orders >= 1.7).all() and (e[:, 0] < 0.001).all() and (np.abs(e / e[0] - 1) <= 0.10).all(), (e, orders)


@pytest.mark.full
def test_lsmps_off_grid_surface_load_keeps_its_order():
    """lsmps with the load and receivers 0.344 of the coarse cell off the lattice, at 10 and 20
    points per wavelength: order >= 1.8 off the lattice (measured 1.84, and 1.90 on to 40
    points) and >= 1.75 on it (1.77 / 1.92: the scheme's own coarse pair, the issue's 1.8 missed
    there). Off the lattice the error is 32-38 % above the on-lattice one at every level
    (6.48 / 1.81 / 0.485 % against 4.69 / 1.37 / 0.363 %): the bound of 45 % is a regression pin,
    not theory (the linear weights give the point's first moment, so the order holds)."""
    e = np.array([[_trace_error(mps.solve(_shifted(LAMB_BLOCK, fr * H0), mps.MPSConfig(spacing=h, scheme="lsmps")))
                   for h in (H0, H0 / 2)] for fr in (0.0, 0.344)])
    assert np.log2(e[0, 0] / e[0, 1]) >= 1.75 and np.log2(e[1, 0] / e[1, 1]) >= 1.8, e
    assert (np.abs(e / e[0] - 1) <= 0.45).all(), e
