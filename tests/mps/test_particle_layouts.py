"""The MPS cell-centred layout (mps.layout): geometry, ghost rows, node outputs, cracks, convergence."""
from dataclasses import replace

import numpy as np
import pytest

import fdm
import mps
from compare import window_error
from mps.layout import cell_layout, to_nodes
from mps.run import MPSRun
from scene import Boundary, ConfigError, Crack, Geometry, InputError, Output, Receivers, load_scene

PLATE = load_scene("uenishi2009_smooth")


def _cell(**kw):
    return mps.MPSConfig(spacing=0.01, layout="cell", **kw)


def test_cell_particles_tile_the_body():
    """The particles inside the body have a total volume of exactly Lx Lz (19 x 100 cells of the
    0.19 m x 1 m plate), the node layout's 20 x 101 one spacing more per axis; the two ghost
    columns (re = 2.1: the first body column's neighbourhood reaches 2.1 l0) lie l0/2 and 3 l0/2
    outside the driven edge, each mirroring a body column."""
    run = MPSRun(PLATE, _cell())
    x, z = run.x0[:, 0], run.x0[:, 1]
    inside = (x > 0) & (x < 1.0) & (z > 0) & (z < 0.19)
    assert inside.sum() * 0.01 ** 2 == pytest.approx(1.0 * 0.19, rel=1e-12)
    assert np.all(np.isclose(x[~inside], -0.005) | np.isclose(x[~inside], -0.015)) and (~inside).sum() == 2 * 19
    for g in run.layout.ghosts:
        np.testing.assert_allclose(x[g.mirror], -x[g.index])
    assert len(MPSRun(PLATE, mps.MPSConfig(spacing=0.01)).x0) == 20 * 101


def test_node_operator_is_exact_for_linear_fields():
    """Cell-centre values of a linear field map onto the nodes exactly, inside (means) and on free
    edges (linear extrapolation), in 2D and 3D."""
    for scene in (replace(PLATE, boundaries=replace(PLATE.boundaries, left=Boundary("free"))), load_scene("uenishi2009_3d")):
        run = MPSRun(scene, _cell())
        f = lambda p: 0.3 + 2.0 * p[:, 0] - 1.5 * p[:, -1] + (0.7 * p[:, 1] if p.shape[1] == 3 else 0)
        nodes = np.stack(np.meshgrid(*(np.arange(run.body_n[a]) * 0.01 for a in run.axes), indexing="ij"), -1).reshape(-1, run.dim)
        cols = {"x": 0, "z": 1} if run.dim == 2 else {"x": 0, "y": 1, "z": 2}
        ordered = nodes[:, [run.axes.index(c) for c in sorted(cols, key=cols.get)]]
        np.testing.assert_allclose(to_nodes(f(run.x0), run.layout, run.axes), f(ordered), atol=1e-12)


def test_driven_edge_moves_as_prescribed_in_both_layouts():
    """On the driven edge the node output is the prescribed displacement at every snapshot, in the
    node layout (the driven column) and in the cell layout (the mean of the ghost column and its
    mirror), to rounding; a free edge is not held (its ux differs)."""
    scene = replace(PLATE, receivers=Receivers(), duration=0.4,
                    output=Output(snapshot_steps=tuple(range(5, 90, 10)), fields=("ux", "uz")))
    wav, cp = scene.boundaries.left.wavelet, scene.material.cp(2)
    for cfg in (mps.MPSConfig(spacing=0.01), _cell()):
        ds = mps.solve(scene, cfg)
        g = wav.evaluate(ds.time.values, cp)[0]
        edge = ds.ux.isel(x=0).values
        assert np.abs(g).max() > 1e-5
        np.testing.assert_allclose(edge, np.broadcast_to(g[:, None], edge.shape), atol=1e-12 * np.abs(g).max())


def test_cell_layout_full_length_crack_is_two_plates():
    """Cell layout: a crack along the whole plate on the node line z = 0.1 m lies between particle
    rows; cutting the bonds across it leaves exactly the two plates' particles and bonds, and each
    particle moves as in the two plates 0.10 m and 0.09 m thick run alone, to rounding."""
    plain = lambda **kw: replace(PLATE, receivers=Receivers(), output=Output(), duration=0.3, **kw)
    cracked = MPSRun(plain(cracks=(Crack((0.0, 0.1), (1.0, 0.1)),)), _cell())
    lower, upper = MPSRun(plain(geometry=Geometry(1.0, 0.1)), _cell()), MPSRun(plain(geometry=Geometry(1.0, 0.09)), _cell())
    assert len(cracked.x0) == len(lower.x0) + len(upper.x0)
    assert cracked.bonds.n_bonds == lower.bonds.n_bonds + upper.bonds.n_bonds
    for run in (cracked, lower, upper):
        run.advance(100)
    u, z = cracked.displacement(), cracked.x0[:, 1]
    for part, plate, shift in ((z < 0.1, lower, 0.0), (z > 0.1, upper, 0.1)):
        mine = np.lexsort((cracked.x0[part, 0], cracked.x0[part, 1]))
        theirs = np.lexsort((plate.x0[:, 0], plate.x0[:, 1] + shift))
        np.testing.assert_allclose(u[part][mine], plate.displacement()[theirs], atol=1e-9 * np.abs(u).max())


def test_cell_layout_refusals():
    """A driven edge released after its wavelet (its ghost row would have to vanish) and driven or
    fixed edges meeting at a corner are refused with the field named."""
    released = replace(PLATE, boundaries=replace(PLATE.boundaries, left=replace(PLATE.boundaries.left, after="free")))
    cornered = replace(PLATE, boundaries=replace(PLATE.boundaries, bottom=Boundary("fixed")))
    for scene, field in ((released, "boundaries.left.after"), (cornered, "config.layout")):
        with pytest.raises(InputError) as err:
            cell_layout(scene, {"x": 101, "z": 20}, 0.01, ("z", "x"), 2.1)
        assert err.value.field == field
    with pytest.raises(ConfigError):
        mps.MPSConfig(layout="staggered")


@pytest.mark.slow
def test_tlsph_converges_at_second_order_once_the_geometry_matches():
    """The paper plate (smooth drive) against the order-4 FDM at h = 0.00125 m: TLSPH in the cell
    layout converges at order 1.93 from l0 = 0.01 to 0.005 m (measured; bound > 1.7), the node layout
    at 1.17 (bound < 1.4), and the cell layout's error at 0.005 m is 4x smaller (bound > 3x). The
    paper's scheme stays first order in both (cell layout 1.24, bound < 1.4): its surface operator.
    Bounds are regression pins around the measured values, which the layouts study reports."""
    scene = replace(PLATE, receivers=Receivers(), output=Output(snapshot_times=PLATE.output.snapshot_times, fields=("ux", "uz")))
    ref = fdm.solve(scene, fdm.FDMConfig(spacing=0.00125, order=4, courant=0.4))
    err = {}
    for scheme in ("tlsph", "paper"):
        for layout in ("node", "cell"):
            err[scheme, layout] = [window_error(mps.solve(scene, mps.MPSConfig(spacing=h, scheme=scheme, layout=layout)), ref)
                                   for h in (0.01, 0.005)]
    order = {k: np.log2(e[0] / e[1]) for k, e in err.items()}
    assert order["tlsph", "cell"] > 1.7 and order["tlsph", "node"] < 1.4
    assert err["tlsph", "node"][1] > 3 * err["tlsph", "cell"][1]
    assert order["paper", "cell"] < 1.4
