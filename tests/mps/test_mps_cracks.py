"""Traction-free cracks in the MPS schemes, beside the FDM where both must agree: a crack along
the whole plate makes two plates; a zero-length crack opens nothing; a crack on the mid-plane
keeps the plate's mirror symmetry; cracks the solvers cannot model are refused."""
from dataclasses import replace

import numpy as np
import pytest
from cases import CRACK_PLATE as PLATE
from cases import plain as _plain

import fdm
import mps
from fdm.run import FDMRun
from mps.run import MPSRun
from scene import Crack, Geometry, InputError, Output, Receivers, load_scene

SCHEMES = ("paper", "n0_i", "corrected", "tlsph", "lsmps")


def _mps_config(scheme, spacing=0.01):
    extra = {"n0": "local"} if scheme == "n0_i" else {}
    return mps.MPSConfig(spacing=spacing, scheme="paper" if scheme == "n0_i" else scheme, **extra)


def test_zero_length_crack_changes_nothing():
    """A crack whose ends coincide opens no segment: both solvers' snapshots equal the uncracked
    plate's, to rounding (the FDM run takes the two-pass step instead of the blocked stepper)."""
    scene = _plain(PLATE, output=Output(snapshot_steps=(90,), fields=("ux", "uz")))
    cracked = replace(scene, cracks=(Crack((0.5, 0.1), (0.5, 0.1)),))
    for solve, cfg in ((fdm.solve, fdm.FDMConfig(spacing=0.01)), (mps.solve, mps.MPSConfig(spacing=0.01))):
        a, b = solve(scene, cfg), solve(cracked, cfg)
        for f in ("ux", "uz"):
            ref = a[f].values
            np.testing.assert_allclose(b[f].values, ref, atol=1e-13 * np.abs(ref).max(), err_msg=f)


def _mirror_error(ds):
    """Largest departure from the plate's mirror symmetry about z = Lz/2 (ux even, uz odd),
    relative to the field's peak."""
    worst = 0.0
    for f, parity in (("ux", 1.0), ("uz", -1.0)):
        u = ds[f].isel(time=-1).values
        worst = max(worst, np.abs(u - parity * u[::-1]).max() / np.abs(u).max())
    return worst


@pytest.mark.slow
@pytest.mark.parametrize("solver", ["fdm"] + list(SCHEMES))
def test_crack_on_the_mid_plane_keeps_the_symmetry(solver):
    """A horizontal crack on the mid-plane z = 0.095 m from x = 0.2 to 0.5 m (interior tips) in the
    plate driven uniformly from the left: ux stays even and uz odd about the mid-plane, to rounding,
    so the two faces and both tips are treated alike. The wave has passed the crack (0.6 s)."""
    scene = _plain(PLATE, duration=0.6, cracks=(Crack((0.2, 0.095), (0.5, 0.095)),),
                   output=Output(snapshot_times=(0.6,), fields=("ux", "uz")))
    if solver == "fdm":
        ds = fdm.solve(scene, fdm.FDMConfig(spacing=0.005))
    else:
        ds = mps.solve(scene, _mps_config(solver, 0.005))
    uncracked = (fdm.solve if solver == "fdm" else mps.solve)(
        replace(scene, cracks=()), fdm.FDMConfig(spacing=0.005) if solver == "fdm" else _mps_config(solver, 0.005))
    # the crack scatters: the fields differ from the uncracked plate's by far more than rounding
    assert np.abs(ds.uz.values - uncracked.uz.values).max() > 0.05 * np.abs(uncracked.ux.values).max()
    assert _mirror_error(ds) < 1e-10


@pytest.mark.parametrize("scheme", SCHEMES)
def test_mps_full_length_crack_is_two_plates(scheme):
    """MPS, every scheme: the plate cracked along its whole length at z = 0.1 m has the bonds of the
    two plates 0.10 m and 0.09 m thick, no more (the schemes that hold whole bond lists), and each particle moves as in the two plates run
    on their own, to rounding (the - face copies of the line take the lower plate's top row)."""
    cfg = _mps_config(scheme)
    cracked = MPSRun(_plain(PLATE, cracks=(Crack((0.0, 0.1), (1.0, 0.1)),)), cfg)
    lower = MPSRun(_plain(PLATE, geometry=Geometry(1.0, 0.1)), cfg)
    upper = MPSRun(_plain(PLATE, geometry=Geometry(1.0, 0.09)), cfg)
    if not cracked.scheme.stencil_rows:  # lsmps holds only the rows its stencil cannot apply
        assert cracked.bonds.n_bonds == lower.bonds.n_bonds + upper.bonds.n_bonds
    for run in (cracked, lower, upper):
        run.advance(150)
    u, z, n = cracked.displacement(), cracked.x0[:, 1], cracked.n_lattice
    below = np.r_[np.flatnonzero(z[:n] < 0.1 - 1e-9), np.arange(n, len(z))]
    above = np.flatnonzero(z[:n] > 0.1 - 1e-9)
    for part, plate, shift in ((below, lower, 0.0), (above, upper, 0.1)):
        mine = np.lexsort((cracked.x0[part, 0], cracked.x0[part, 1]))
        theirs = np.lexsort((plate.x0[:, 0], plate.x0[:, 1] + shift))
        scale = np.abs(plate.displacement()).max()
        assert scale > 0
        np.testing.assert_allclose(u[part][mine], plate.displacement()[theirs], atol=1e-9 * scale)


def test_solver_level_crack_checks():
    """Off the nodes, too close to another crack, a receiver on the faces, order 4, a crack ending on
    an absorbing edge: each refused with the field named before any stepping."""
    cases = [
        (replace(PLATE, cracks=(Crack((0.2, 0.105), (0.5, 0.105)),)), fdm.FDMConfig(spacing=0.01), "cracks[0].start"),
        (replace(PLATE, cracks=(Crack((0.2, 0.1), (0.5, 0.1)), Crack((0.2, 0.11), (0.5, 0.11)))),
         mps.MPSConfig(spacing=0.01), "cracks[1]"),
        (replace(PLATE, cracks=(Crack((0.0, 0.1), (0.6, 0.1)),)), fdm.FDMConfig(spacing=0.01), "receivers"),
        (replace(PLATE, cracks=(Crack((0.2, 0.1), (0.5, 0.1)),)), fdm.FDMConfig(spacing=0.01, order=4), "config.order"),
    ]
    lamb = load_scene("lamb")
    cases.append((replace(lamb, cracks=(Crack((0.0, 0.3), (0.5, 0.3)),), receivers=Receivers()),
                  fdm.FDMConfig(spacing=0.05), "cracks[0]"))
    for scene, cfg, field in cases:
        with pytest.raises(InputError) as err:
            (FDMRun if isinstance(cfg, fdm.FDMConfig) else MPSRun)(scene, cfg)
        assert err.value.field.startswith(field), (err.value.field, field)


